"""Leg limbs as visual features (thesis §3.3.3 and §3.6).

Each leg i is a cylinder whose two limbs j = 1, 2 are image lines ⁱᵐnᵢʲ. For a platform twist τ
(at a reference point R, expressed in the camera frame C):

- camera-frame limb rates ᶜṅᵢʲ = ᶜLᵢʲ τ, ᶜLᵢʲ = R₁ᵢʲ G^1_2i + R₂ᵢʲ Mᵢ (3.51–3.52),
- image limb rates ⁱᵐṅᵢʲ = ⁱᵐJ_c ᶜLᵢʲ τ (3.62, 3.69),
- the error eᵢʲ = ⁱᵐnᵢʲ × ⁱᵐnᵢʲ* (3.55) moves as ėᵢʲ = Nᵢʲ τ, Nᵢʲ = −[ⁱᵐnᵢʲ*]× ⁱᵐLᵢʲ (3.72).

The limb feature depends on the camera (math.limb_features): a pinhole's is the image line ⁱᵐn,
the thesis's; an omnidirectional camera's is the normal ᶜn of the limb's great circle on the unit
sphere itself, with the same error form eᵢʲ = ᶜnᵢʲ × ᶜnᵢʲ* and Nᵢʲ = −[ᶜnᵢʲ*]× ᶜLᵢʲ (ours: one
formulation for any central camera, docs/conventions.md §Camera).
"""

from __future__ import annotations

import functools

import numpy as np

from drake_servo.math.limb_features import ImageLineLimbs, LimbFeatures
from drake_servo.math.lines import (
    direction_from_limbs,
    intrinsic_matrix_inverse,
)
from drake_servo.math.rotation import rotation_from_theta_u, skew
from drake_servo.math.scalar import (
    batch_kernels_for,
    cross,
    dot,
    kernels_for,
    outer,
)

LIMBS_PER_LEG = 2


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
        limb_features: the camera's (math.limb_features: ImageLineLimbs with the K used to go
            between image and camera normals, or SphereLimbs).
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
