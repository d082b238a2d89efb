"""Lines, cylinders and their images (thesis §3.1).

A line of the image is the unit normal n of its interpretation plane (3.4): the plane through
the optical centre that contains the line. Camera-frame normals ``n_C`` and image (pixel)
normals ``n_im`` are related by (3.7). Vector arguments may be stacks (..., 3); an intrinsic
matrix K is (3, 3), or one per sample (S..., 3, 3) for stacks (S..., ..., 3) of a batch.
"""

from __future__ import annotations

import functools

import numpy as np

from drake_servo.math.scalar import (
    IDENTITY_3,
    aligned,
    cross,
    kernels_for,
    matrix_from_entries,
    norm,
    outer,
    row_times,
    smallest_value,
    transposed,
    values_of,
)


def plucker_normal(p_CA: np.ndarray, u_C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Binormalised Plücker coordinates of the line through A with direction u (3.8).

    Returns the unit normal n = (A × u)/‖A × u‖ of the interpretation plane and the distance
    ‖A × u‖ from the optical centre to the line (u must be a unit vector).
    """
    n_bar = cross(p_CA, u_C)
    distance = norm(n_bar)
    if smallest_value(distance) < 1e-12:
        raise ValueError("a line passes through the optical centre: its image is a point")
    return n_bar / distance[..., None], distance


def cylinder_limbs(p_CA: np.ndarray, u_C: np.ndarray, radius) -> np.ndarray:
    """The two limbs (apparent edges) of a cylinder of axis (A, u) and radius R (3.9).

    n¹ = cos φ n − sin φ u × n,  n² = −cos φ n − sin φ u × n,  sin φ = R/d, d the distance of the
    axis to the optical centre. Both satisfy A·nʲ = −R ("outgoing" limbs, (3.11) with λ = −1;
    docs/conventions.md §Limb signs), and n¹ × n² is anti-parallel to u. Returns shape
    (..., 2, 3): [n¹, n²].
    """
    if isinstance(radius, float | int) and (compiled := kernels_for(p_CA, u_C, ndim=2)):
        limbs, distance = compiled.cylinder_limbs(p_CA, u_C, float(radius))
        _check_limbs_exist(distance, radius)
        return limbs
    n, distance = plucker_normal(p_CA, u_C)
    _check_limbs_exist(distance, radius)
    sin_phi = np.asarray(radius / distance)[..., None]
    cos_phi = np.asarray(np.sqrt(distance * distance - radius * radius) / distance)[..., None]
    u_cross_n = cross(u_C, n)
    return np.stack(
        [cos_phi * n - sin_phi * u_cross_n, -cos_phi * n - sin_phi * u_cross_n], axis=-2
    )


def _check_limbs_exist(distance, radius) -> None:
    """Raises unless every axis passes outside the optical centre by more than R."""
    if (
        isinstance(radius, float)
        and distance.dtype == np.float64
        and distance.min() > max(radius, 1e-12)
    ):
        return
    if smallest_value(distance) < 1e-12:
        raise ValueError("a line passes through the optical centre: its image is a point")
    clearance = values_of(distance) - values_of(radius)
    if np.min(clearance) <= 0.0:
        raise ValueError(
            f"the optical centre is inside a cylinder (axis distance "
            f"{np.min(values_of(distance)):.4g} m ≤ radius {values_of(radius)} m): it has no limbs"
        )


def limb_ends(p_CA1: np.ndarray, p_CA2: np.ndarray, n_C: np.ndarray, radius) -> np.ndarray:
    """The ends (..., legs, 2, 2, 3) of the generators along which the limb planes touch the
    cylinders, A1i + R nᵢʲ and A2i + R nᵢʲ (A · nʲ = −R, (3.9)): per leg, limb, then end."""
    axis_ends = np.stack([p_CA1, p_CA2], axis=-2)[..., None, :, :]
    return axis_ends + radius * n_C[..., None, :]


def direction_from_limbs(n1_C: np.ndarray, n2_C: np.ndarray) -> np.ndarray:
    """Cylinder direction from its two limbs: u = −(n¹ × n²)/‖n¹ × n²‖.

    This is (3.10) with the sign that the limb convention (3.9) implies (the printed (3.10) has
    the opposite sign: docs/conventions.md §Print corrections).
    """
    if compiled := kernels_for(n1_C, n2_C, ndim=2):
        u, length = compiled.direction_from_limbs(n1_C, n2_C)
        _check_direction_defined(length)
        return u
    c = cross(n1_C, n2_C)
    length = norm(c)
    _check_direction_defined(length)
    return -c / length[..., None]


def _check_direction_defined(length) -> None:
    if smallest_value(length) < 1e-12:
        raise ValueError("the two limbs are the same plane: the direction is undefined")


def intrinsic_matrix_inverse(K: np.ndarray) -> np.ndarray:
    """Closed-form inverse of the upper-triangular intrinsic matrix K (2.4) (of each, for one
    per sample); of one float K, computed once (a loop's K is constant) and read-only."""
    K = np.asarray(K)
    if K.dtype == np.float64 and K.ndim == 2:
        return _float_intrinsic_matrix_inverse(K.tobytes())
    return _intrinsic_matrix_inverse(K)


@functools.lru_cache(maxsize=16)
def _float_intrinsic_matrix_inverse(K_bytes: bytes) -> np.ndarray:
    inverse = _intrinsic_matrix_inverse(np.frombuffer(K_bytes).reshape(3, 3))
    inverse.flags.writeable = False
    return inverse


def _intrinsic_matrix_inverse(K: np.ndarray) -> np.ndarray:
    au, auv, u0 = K[..., 0, 0], K[..., 0, 1], K[..., 0, 2]
    av, v0 = K[..., 1, 1], K[..., 1, 2]
    zero = 0.0 * au
    return matrix_from_entries(
        [
            [1.0 / au, -auv / (au * av), (auv * v0 - av * u0) / (au * av)],
            [zero, 1.0 / av, -v0 / av],
            [zero, zero, zero + 1.0],
        ]
    )


def image_line_from_camera_line(n_C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """ⁱᵐn = K⁻ᵀ ᶜn / ‖K⁻ᵀ ᶜn‖ (3.7)."""
    if (compiled := kernels_for(K, ndim=2)) and kernels_for(n_C, ndim=np.ndim(n_C)):
        K_inverse = intrinsic_matrix_inverse(K)
        lines = compiled.normalized_row_products(n_C.reshape(-1, 3), K_inverse)[0]
        return lines.reshape(n_C.shape)
    m = row_times(n_C, intrinsic_matrix_inverse(K))  # row form of K⁻ᵀ n
    return m / norm(m)[..., None]


def camera_line_from_image_line(n_im: np.ndarray, K: np.ndarray) -> np.ndarray:
    """ᶜn = Kᵀ ⁱᵐn / ‖Kᵀ ⁱᵐn‖ (3.7)."""
    return camera_line_and_scale(n_im, K)[0]


def camera_line_and_scale(n_im: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ᶜn, ‖Kᵀ ⁱᵐn‖) of (3.7): the camera line and the scale of :func:`image_line_jacobian`."""
    if (compiled := kernels_for(K, ndim=2)) and kernels_for(n_im, ndim=np.ndim(n_im)):
        n_C, scale = compiled.normalized_row_products(n_im.reshape(-1, 3), K)
        return n_C.reshape(n_im.shape), scale.reshape(n_im.shape[:-1])
    m = row_times(n_im, K)  # row form of Kᵀ n
    scale = norm(m)
    return m / scale[..., None], scale


def image_line_jacobian(n_im: np.ndarray, K: np.ndarray, scale=None) -> np.ndarray:
    """ⁱᵐJ_c = ‖Kᵀ ⁱᵐn‖ (I − ⁱᵐn ⁱᵐnᵀ) K⁻ᵀ (3.69): ⁱᵐṅ = ⁱᵐJ_c ᶜṅ for unit ᶜn (``scale``:
    ‖Kᵀ ⁱᵐn‖ when the caller has it, :func:`camera_line_and_scale`)."""
    if scale is None:
        scale = camera_line_and_scale(n_im, K)[1]
    scale = scale[..., None, None]
    K_inverse_T = aligned(transposed(intrinsic_matrix_inverse(K)), n_im, 2)
    return scale * (IDENTITY_3 - outer(n_im, n_im)) @ K_inverse_T


def segment_distances(p0, p1, q0, q1) -> np.ndarray:
    """The distances between segments [p0, p1] and [q0, q1] (stacks (..., 3) that broadcast;
    float only): the closest points' parameters clamped to the segments (Ericson, Real-Time
    Collision Detection, §5.1.9)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = np.sum(d1 * d1, axis=-1), np.sum(d2 * d2, axis=-1)
    b, c, f = np.sum(d1 * d2, axis=-1), np.sum(d1 * r, axis=-1), np.sum(d2 * r, axis=-1)
    denominator = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denominator > 1e-15 * a * e, (b * f - c * e) / denominator, 0.0)
    s = np.clip(s, 0.0, 1.0)
    t = np.clip((b * s + f) / e, 0.0, 1.0)
    s = np.clip((b * t - c) / a, 0.0, 1.0)  # s again for the clamped t
    return np.linalg.norm(p0 + s[..., None] * d1 - q0 - t[..., None] * d2, axis=-1)
