"""The unified central projection model of omnidirectional cameras (issue 19): Geyer and
Daniilidis's sphere model, as parametrised by Barreto and by Mei and Rives.

A point P of the camera frame goes to the unit sphere, s = P/‖P‖, then through a pinhole
shifted by ξ along the optical axis: the normalised image point is m = (s_x, s_y)/(s_z + ξ),
and its pixels K m. ξ = 0 is the pinhole; ξ = 1 a parabolic mirror with an orthographic camera;
0 < ξ < 1 hyperbolic mirrors, and fisheye lenses close to them. The model sees the points with
s_z + ξ > 0.

A line of space is seen through its interpretation plane, of camera-frame unit normal n (the
``n_C`` of math.lines): on the sphere its image is the great circle n · s = 0, in the image a
conic (:func:`great_circle_conic`), which for ξ = 0 is the pinhole's line n counted twice.

Vector arguments may be stacks (..., 3), scalar-generic (float or AutoDiffXd) like the rest of
math (docs/conventions.md §Scalar types).
"""

from __future__ import annotations

import numpy as np

from drake_servo.math.scalar import IDENTITY_3, norm, outer, smallest_value, values_of


def sphere_point(p_CP: np.ndarray) -> np.ndarray:
    """s = P/‖P‖: the point's projection on the unit sphere centred at the optical centre."""
    rho = norm(p_CP)
    if smallest_value(rho) < 1e-12:
        raise ValueError("a point at the optical centre has no projection")
    return p_CP / rho[..., None]


def _shifted_depth(p_CP: np.ndarray, xi) -> np.ndarray:
    """d = P_z + ξ ‖P‖ (= ‖P‖ (s_z + ξ)): positive for the points the model sees."""
    depth = p_CP[..., 2] + xi * norm(p_CP)
    if smallest_value(depth) <= 0.0:
        raise ValueError(
            f"a point with s_z + ξ ≤ 0 (ξ = {values_of(xi)}) is outside the camera's field of "
            "view: it has no image"
        )
    return depth


def unified_normalized(p_CP: np.ndarray, xi) -> np.ndarray:
    """The normalised image point m = (x, y, 1), x = P_x/(P_z + ξ‖P‖), y = P_y/(P_z + ξ‖P‖)
    (the sphere point s through the pinhole shifted by ξ)."""
    depth = _shifted_depth(p_CP, xi)
    x, y = p_CP[..., 0] / depth, p_CP[..., 1] / depth
    return np.stack([x, y, np.ones_like(x)], axis=-1)


def unified_pixels(p_CP: np.ndarray, xi, K: np.ndarray) -> np.ndarray:
    """Pixel coordinates (..., 2) of camera-frame points: K m (:func:`unified_normalized`)."""
    m = unified_normalized(p_CP, xi)
    return (m @ np.asarray(K).T)[..., :2]


def unified_projection_jacobian(p_CP: np.ndarray, xi) -> np.ndarray:
    """∂(x, y)/∂P (..., 2, 3) of :func:`unified_normalized`: with d = P_z + ξ‖P‖,
    ∂x/∂P = (e_x − x (e_z + ξ P/‖P‖))/d and ∂y/∂P = (e_y − y (e_z + ξ P/‖P‖))/d."""
    depth = _shifted_depth(p_CP, xi)[..., None]
    grad_depth = IDENTITY_3[2] + xi * sphere_point(p_CP)  # ∂d/∂P
    return (IDENTITY_3[:2] - outer(p_CP[..., :2] / depth, grad_depth)) / depth[..., None]


def sphere_point_rate_matrix(p_CP: np.ndarray) -> np.ndarray:
    """ṡ = (I − s sᵀ) Ṗ / ‖P‖ (..., 3, 3): how the sphere point moves with the point."""
    s = sphere_point(p_CP)
    return (IDENTITY_3 - outer(s, s)) / norm(p_CP)[..., None, None]


def lifted_to_sphere(m: np.ndarray, xi) -> np.ndarray:
    """The sphere point s of a normalised image point m = (x, y, 1) (the inverse of
    :func:`unified_normalized`, Mei and Rives's lifting): s = (η x, η y, η − ξ) with
    η = (ξ + √(1 + (1 − ξ²) r²)) / (1 + r²), r² = x² + y²."""
    r2 = m[..., 0] * m[..., 0] + m[..., 1] * m[..., 1]
    discriminant = 1.0 + (1.0 - xi * xi) * r2
    if smallest_value(discriminant) < 0.0:
        raise ValueError(f"an image point beyond the model's image disc (ξ = {values_of(xi)})")
    eta = (xi + np.sqrt(discriminant)) / (1.0 + r2)
    return np.stack([eta * m[..., 0], eta * m[..., 1], eta - xi], axis=-1)


def great_circle_conic(n_C: np.ndarray, xi) -> np.ndarray:
    """The image conic Ω (..., 3, 3), mᵀ Ω m = 0 in normalised coordinates, of the great circle
    n · s = 0 (a line of interpretation-plane normal n): with e_z the optical axis,

    Ω = (1 − ξ²) n nᵀ + ξ² n_z (n e_zᵀ + e_z nᵀ) − ξ² n_z² I,

    from n · s = 0 and ‖s‖ = 1 on the lifted point (Barreto's conic of a line). Its pixel form
    is K⁻ᵀ Ω K⁻¹. For ξ = 0 it is n nᵀ: the pinhole's image line, twice."""
    n_z = n_C[..., 2][..., None, None]
    e_z = np.broadcast_to(IDENTITY_3[2], n_C.shape)
    xi2 = xi * xi
    return (
        (1.0 - xi2) * outer(n_C, n_C)
        + xi2 * n_z * (outer(n_C, e_z) + outer(e_z, n_C))
        - xi2 * n_z * n_z * IDENTITY_3
    )
