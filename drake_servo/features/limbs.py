"""Leg limbs as visual features (thesis §3.3.3 and §3.6).

Each leg i is a cylinder whose two limbs j = 1, 2 are image lines ⁱᵐnᵢʲ. For a platform twist τ
(at a reference point R, expressed in the camera frame C):

- camera-frame limb rates ᶜṅᵢʲ = ᶜLᵢʲ τ, ᶜLᵢʲ = R₁ᵢʲ G^1_2i + R₂ᵢʲ Mᵢ (3.51–3.52),
- image limb rates ⁱᵐṅᵢʲ = ⁱᵐJ_c ᶜLᵢʲ τ (3.62, 3.69),
- the error eᵢʲ = ⁱᵐnᵢʲ × ⁱᵐnᵢʲ* (3.55) moves as ėᵢʲ = Nᵢʲ τ, Nᵢʲ = −[ⁱᵐnᵢʲ*]× ⁱᵐLᵢʲ (3.72).
"""

from __future__ import annotations

import functools

import numpy as np

from drake_servo.math.lines import (
    camera_line_and_scale,
    camera_line_from_image_line,
    cylinder_limbs,
    direction_from_limbs,
    image_line_from_camera_line,
    image_line_jacobian,
)
from drake_servo.math.rotation import rotation_from_theta_u, skew
from drake_servo.math.scalar import cross, dot, outer

LIMBS_PER_LEG = 2


def leg_image_limbs(p_CA: np.ndarray, u_C: np.ndarray, radius, K: np.ndarray) -> np.ndarray:
    """Image limbs (..., 2, 3) of cylinders of axis (A, u) and radius R: (3.9) then (3.7)."""
    return image_line_from_camera_line(cylinder_limbs(p_CA, u_C, radius), K)


def leg_direction_from_image_limbs(n_im: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Leg directions (..., 3) in the camera frame from image limbs (..., 2, 3): (3.7), (3.10)."""
    n_C = camera_line_from_image_line(n_im, K)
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


def limb_servo_matrix(
    n_im: np.ndarray,
    n_im_desired: np.ndarray,
    K: np.ndarray,
    u_C: np.ndarray,
    p_CA2: np.ndarray,
    G12: np.ndarray,
    M: np.ndarray,
) -> np.ndarray:
    """Stacked N (3.72) of all limbs, shape (3·m, dof), m = LIMBS_PER_LEG · legs, rows in the
    order leg, limb, component (the order of :func:`limb_error` flattened); (S..., 3·m, dof)
    for a batch (leading sample axes of every argument but n_im_desired).

    Args:
        n_im: current image limbs, (legs, 2, 3).
        n_im_desired: desired image limbs, (legs, 2, 3).
        K: intrinsic matrix (2.4) used to go between image and camera normals.
        u_C: leg directions in C, (legs, 3).
        p_CA2: a point of each leg axis in C, (legs, 3), whose velocity is G12[i] τ.
        G12: G^1_2i per leg, (legs, 3, dof).
        M: direction interaction M_i per leg (3.41), (legs, 3, dof).
    """
    n_C, scale = camera_line_and_scale(n_im, K)
    L_C = limb_velocity_matrix(
        n_C,
        u_C[..., None, :],
        p_CA2[..., None, :],
        G12[..., None, :, :],
        M[..., None, :, :],
    )
    L_im = image_line_jacobian(n_im, K, scale) @ L_C
    N = -skew(n_im_desired) @ L_im
    return N.reshape(*N.shape[:-4], -1, N.shape[-1])
