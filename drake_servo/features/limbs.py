"""Leg limbs as visual features (thesis §3.3.3 and §3.6).

Each leg i is a cylinder whose two limbs j = 1, 2 are image lines ⁱᵐnᵢʲ. For a platform twist τ
(at a reference point R, expressed in the camera frame C):

- camera-frame limb rates ᶜṅᵢʲ = ᶜLᵢʲ τ, ᶜLᵢʲ = R₁ᵢʲ G^1_2i + R₂ᵢʲ Mᵢ (3.51–3.52),
- image limb rates ⁱᵐṅᵢʲ = ⁱᵐJ_c ᶜLᵢʲ τ (3.62, 3.69),
- the error eᵢʲ = ⁱᵐnᵢʲ × ⁱᵐnᵢʲ* (3.55) moves as ėᵢʲ = Nᵢʲ τ, Nᵢʲ = −[ⁱᵐnᵢʲ*]× ⁱᵐLᵢʲ (3.72).

The limb feature depends on the camera (:class:`ImageLineLimbs`, :class:`SphereLimbs`): a pinhole's
is the image line ⁱᵐn, the thesis's; an omnidirectional camera's is the normal ᶜn of the limb's
great circle on the unit sphere itself, with the same error form eᵢʲ = ᶜnᵢʲ × ᶜnᵢʲ* and
Nᵢʲ = −[ᶜnᵢʲ*]× ᶜLᵢʲ (ours: one formulation for any central camera, docs/conventions.md §Camera).
"""

from __future__ import annotations

import dataclasses as dc
import functools

import numpy as np

from drake_servo.math.lines import (
    camera_line_and_scale,
    camera_line_from_image_line,
    direction_from_limbs,
    image_line_from_camera_line,
    image_line_jacobian,
    intrinsic_matrix_inverse,
)
from drake_servo.math.rotation import rotation_from_theta_u, skew
from drake_servo.math.scalar import (
    batch_kernels_for,
    cross,
    dot,
    kernels_for,
    normalized,
    outer,
    row_times,
    transposed,
)
from drake_servo.math.unified import lifted_to_sphere, unified_normalized

LIMBS_PER_LEG = 2


def limb_ends(p_CA1: np.ndarray, p_CA2: np.ndarray, n_C: np.ndarray, radius) -> np.ndarray:
    """The ends (..., legs, 2, 2, 3) of the generators along which the limb planes touch the
    cylinders, A1i + R nᵢʲ and A2i + R nᵢʲ (A · nʲ = −R, (3.9)): per leg, limb, then end."""
    axis_ends = np.stack([p_CA1, p_CA2], axis=-2)[..., None, :, :]
    return axis_ends + radius * n_C[..., None, :]


def leg_directions_from_limbs(limbs: np.ndarray, limb_features: LimbFeatures) -> np.ndarray:
    """Leg directions (..., 3) in the camera frame from each leg's limb features (..., 2, 3) of
    a camera's ``limb_features``: their camera normals ((3.7) for a pinhole), then (3.10)."""
    n_C = limb_features.camera_normals(limbs)
    return direction_from_limbs(n_C[..., 0, :], n_C[..., 1, :])


@functools.lru_cache(maxsize=64)
def limb_noise_rotations(seed: int, frame: int, count: int, amplitude_rad: float) -> np.ndarray:
    """The thesis's simulated limb noise, a random rotation of each limb vector of amplitude 0.2°
    (§4.3.3; Annexes A, B): ``count`` rotations (count, 3, 3) about uniformly random axes by angles
    uniform in [−amplitude, amplitude] (the distribution is the project's choice: the thesis gives
    none, docs/conventions.md §Camera), a pure function of (seed, frame) so that runs are
    reproducible."""
    rng = np.random.default_rng([seed, frame])
    axes = rng.normal(size=(count, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(-amplitude_rad, amplitude_rad, size=count)
    return np.array([rotation_from_theta_u(a * axis) for a, axis in zip(angles, axes, strict=True)])


def limb_velocity_matrix(
    n_C: np.ndarray, u_C: np.ndarray, p_CA2: np.ndarray, G12: np.ndarray, M: np.ndarray
) -> np.ndarray:
    """ᶜLᵢʲ of (3.51–3.52): ᶜṅᵢʲ = ᶜLᵢʲ τ = R₁ G12 τ + R₂ M τ, shape (..., 3, dof), with

    R₁ = −(u × n) nᵀ / (A2ᵀ(u × n)),  R₂ = −(I − (u × n) A2ᵀ / (A2ᵀ(u × n))) u nᵀ,

    A2 any point of the leg axis whose velocity is G12 τ (the thesis takes A2i). Both are rank
    one, so they are applied as w (nᵀG12)/a and c (nᵀM) (w = u × n, a = A2ᵀw,
    c = u − w (A2ᵀu)/a), without forming them.
    """
    w = cross(u_C, n_C)
    a = dot(p_CA2, w)[..., None]
    c = u_C - w * dot(p_CA2, u_C)[..., None] / a
    n_row = n_C[..., None, :]
    return -outer(w / a, (n_row @ G12)[..., 0, :]) - outer(c, (n_row @ M)[..., 0, :])


@dc.dataclass(frozen=True)
class ImageLineLimbs:
    """The limb features of a pinhole camera of intrinsics K (one, or one per sample (S, 3, 3)):
    the image lines ⁱᵐnᵢʲ (3.7), as the thesis's leg-limb servo uses them (§3.6).

    The camera's image of a limb (:meth:`image`) is its line ⁱᵐn; :meth:`measured` makes it the
    feature, :meth:`camera_normals` the camera-frame normal ᶜn (3.7), and
    :meth:`camera_normals_and_rate` turns ᶜṅ = ᶜL τ into the feature's rate ⁱᵐṅ = ⁱᵐJ_c ᶜL τ
    (3.69).
    """

    K: np.ndarray

    values_per_limb = 3

    def image(self, n_C: np.ndarray, legs_C, radius) -> np.ndarray:
        """The image lines (..., legs, 2, 3) of limbs of camera-frame normals n_C (3.7)."""
        return image_line_from_camera_line(n_C, self.K)

    def measured(self, image: np.ndarray) -> np.ndarray:
        """The features (..., legs, 2, 3) of the image's limbs: the lines, renormalised."""
        return normalized(image)

    def camera_normals(self, features: np.ndarray) -> np.ndarray:
        """ᶜn (..., 3) of features (..., 3), (3.7)."""
        return camera_line_from_image_line(features, self.K)

    def from_camera_normals(self, n_C: np.ndarray) -> np.ndarray:
        """The features of camera-frame normals (..., 3), (3.7)."""
        return image_line_from_camera_line(n_C, self.K)

    def camera_normals_and_rate(self, features: np.ndarray):
        """(ᶜn, a function taking ᶜL (..., 3, dof) to the features' rate matrix ⁱᵐJ_c ᶜL)."""
        n_C, scale = camera_line_and_scale(features, self.K)
        jacobian = image_line_jacobian(features, self.K, scale)
        return n_C, lambda L_C: jacobian @ L_C


@dc.dataclass(frozen=True)
class SphereLimbs:
    """The limb features of a central omnidirectional camera (math.unified; intrinsics K, one or
    one per sample, and ξ): the unit normals ᶜnᵢʲ of the limbs' great circles, the planes through
    the sphere's centre tangent to the leg, with the sign of docs/conventions.md §Limb signs.

    The camera's image of a limb (:meth:`image`, the analytic stand-in of the edge points of its
    conic) is the pixels of its two ends, the limb's points at the leg's ends A1 and A2
    (A + R ᶜn: the tangent plane touches the cylinder there); :meth:`measured` lifts them to the
    sphere with this camera's K and ξ and takes the plane through them and the centre (ours:
    with the true K and ξ it is the limb's plane exactly; with estimated ones the plane through
    the two mis-lifted ends stands for the plane a tracker would fit to the whole lifted edge).
    ᶜn moves as ᶜṅ = ᶜL τ (3.51–3.52) itself.
    """

    K: np.ndarray
    xi: float

    values_per_limb = 4

    def image(self, n_C: np.ndarray, legs_C, radius) -> np.ndarray:
        """(..., legs, 2, 2, 2): per limb the pixels of its ends at A1 and at A2."""
        ends = limb_ends(legs_C.p_FA1, legs_C.p_FA2, n_C, radius)
        m = unified_normalized(ends, self.xi)
        return row_times(m, transposed(np.asarray(self.K)))[..., :2]

    def measured(self, image: np.ndarray) -> np.ndarray:
        """ᶜn (..., legs, 2, 3) of the limbs whose ends' pixels are ``image``: n¹ ∥ s(A1) × s(A2)
        and n² ∥ s(A2) × s(A1) for the ends lifted to the sphere (the order of §Limb signs)."""
        s = self.lifted(image)
        plane = cross(s[..., 0, :], s[..., 1, :])
        sign = np.array([1.0, -1.0])[:, None]
        return normalized(plane * sign)

    def lifted(self, pixels: np.ndarray) -> np.ndarray:
        """The sphere points (..., 3) of pixels (..., 2): K⁻¹, then the unified lifting."""
        homogeneous = np.concatenate([pixels, np.ones_like(pixels[..., :1])], axis=-1)
        m = row_times(homogeneous, transposed(intrinsic_matrix_inverse(self.K)))
        return lifted_to_sphere(m, self.xi)

    def camera_normals(self, features: np.ndarray) -> np.ndarray:
        """ᶜn: the features themselves."""
        return features

    def from_camera_normals(self, n_C: np.ndarray) -> np.ndarray:
        """The features of camera-frame normals: the normals themselves."""
        return n_C

    def camera_normals_and_rate(self, features: np.ndarray):
        """(ᶜn, the identity on ᶜL): the features move as ᶜṅ = ᶜL τ."""
        return features, lambda L_C: L_C


LimbFeatures = ImageLineLimbs | SphereLimbs


def limb_error(n_im: np.ndarray, n_im_desired: np.ndarray) -> np.ndarray:
    """eᵢʲ = ⁱᵐnᵢʲ × ⁱᵐnᵢʲ* (3.55), for stacks of limbs (..., 3)."""
    return cross(n_im, n_im_desired)


def _kernel_intrinsics(limb_features: LimbFeatures) -> tuple[np.ndarray, np.ndarray, bool]:
    """(K, K⁻¹, whether the features are image lines) as the limb servo kernels take them (K
    twice for sphere normals, which do not use it)."""
    image_lines = isinstance(limb_features, ImageLineLimbs)
    K = np.asarray(limb_features.K, dtype=float)
    return K, intrinsic_matrix_inverse(K) if image_lines else K, image_lines


def limb_servo_matrix(
    limbs: np.ndarray,
    desired_limbs: np.ndarray,
    limb_features: LimbFeatures,
    u_C: np.ndarray,
    p_CA2: np.ndarray,
    G12: np.ndarray,
    M: np.ndarray,
) -> np.ndarray:
    """Stacked N of all limbs, shape (3·m, dof), m = LIMBS_PER_LEG · legs, rows in the order
    leg, limb, component (the order of :func:`limb_error` flattened); (S..., 3·m, dof) for a
    batch (leading sample axes of every argument). For a pinhole's image lines it is (3.72),
    N = −[ⁱᵐn*]× ⁱᵐJ_c ᶜL; for sphere normals N = −[ᶜn*]× ᶜL.

    Args:
        limbs: current limb features, (legs, 2, 3).
        desired_limbs: desired limb features, (legs, 2, 3).
        limb_features: the camera's (:class:`ImageLineLimbs` with the K used to go between image
            and camera normals, or :class:`SphereLimbs`).
        u_C: leg directions in C, (legs, 3).
        p_CA2: a point of each leg axis in C, (legs, 3), whose velocity is G12[i] τ.
        G12: G^1_2i per leg, (legs, 3, dof).
        M: direction interaction M_i per leg (3.41), (legs, 3, dof).
    """
    compiled = kernels_for(limbs, desired_limbs, ndim=3) and kernels_for(u_C, p_CA2, ndim=2)
    if compiled and kernels_for(G12, M, ndim=3):
        K, K_inverse, image_lines = _kernel_intrinsics(limb_features)
        return compiled.limb_servo_matrix(
            limbs, desired_limbs, K, K_inverse, image_lines, u_C, p_CA2, G12, M
        )
    batch = batch_kernels_for(
        (limbs, 3), (desired_limbs, 3), (u_C, 2), (p_CA2, 2), (G12, 3), (M, 3)
    )
    if batch:
        compiled, (limbs, desired_limbs, u_C, p_CA2, G12, M) = batch
        K, K_inverse, image_lines = _kernel_intrinsics(limb_features)
        intrinsics = (len(limbs), 3, 3)
        return compiled.batch_limb_servo_matrix(
            limbs,
            desired_limbs,
            np.broadcast_to(K, intrinsics),
            np.broadcast_to(K_inverse, intrinsics),
            image_lines,
            u_C,
            p_CA2,
            G12,
            M,
        )
    n_C, feature_rate = limb_features.camera_normals_and_rate(limbs)
    L_C = limb_velocity_matrix(
        n_C,
        u_C[..., None, :],
        p_CA2[..., None, :],
        G12[..., None, :, :],
        M[..., None, :, :],
    )
    N = -skew(desired_limbs) @ feature_rate(L_C)
    return N.reshape(*N.shape[:-4], -1, N.shape[-1])
