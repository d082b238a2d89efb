"""Rotations: skew matrices, the θu (axis-angle) map and its kinematics (thesis §2.1.2).

All functions accept float arrays and AutoDiffXd object arrays, and stay differentiable at
the identity (θ = 0), where the naive formulas divide by zero. Float stacks (..., 3) and
(..., 3, 3) give one result per sample of a batch.
"""

from __future__ import annotations

import numpy as np

from drake_servo.math.angle_series import (
    one_minus_cos_over_theta2,
    one_minus_half_cot_over_theta2,
    sinc,
    theta_minus_sin_over_theta3,
)
from drake_servo.math.scalar import dot, value_of, values_of

# Below this sin²θ, log(R) uses θ/sin θ = 1 + sin²θ/6 + O(θ⁴) (error < 1e-20).
_SMALL_SIN_SQUARED = 1e-10


def skew(v: np.ndarray) -> np.ndarray:
    """The matrix [v]× with [v]× w = v × w; a stack (..., 3) gives (..., 3, 3)."""
    v = np.asarray(v)
    S = np.zeros((*v.shape[:-1], 3, 3), dtype=v.dtype)
    if v.dtype == object:
        S[...] = 0.0 * v[..., :1, None]  # zeros of the same scalar type
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def vee(S: np.ndarray) -> np.ndarray:
    """Inverse of :func:`skew` applied to the skew part of ``S``."""
    return 0.5 * np.stack(
        [S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]],
        axis=-1,
    )


def _per_sample(coefficient) -> np.ndarray:
    """A coefficient (scalar, or one per sample) ready to scale (stacks of) 3 × 3 matrices."""
    return np.asarray(coefficient)[..., None, None]


def rotation_from_theta_u(theta_u: np.ndarray) -> np.ndarray:
    """Rodrigues' formula R = I + sinθ [u]× + (1 − cosθ) [u]²× (cf. (4.2))."""
    theta2 = dot(theta_u, theta_u)
    W = skew(theta_u)
    return (
        np.eye(3)
        + _per_sample(sinc(theta2)) * W
        + _per_sample(one_minus_cos_over_theta2(theta2)) * (W @ W)
    )


def _theta_u_near_identity(w, sin2):
    # θ/sinθ = 1 + θ²/6 + O(θ⁴) and θ² = sin²θ + O(θ⁴).
    return np.asarray(1.0 + sin2 / 6.0)[..., None] * w


def _theta_u_general(w, sin2, cos_theta):
    sin_theta = np.sqrt(sin2)
    return np.asarray(np.arctan2(sin_theta, cos_theta) / sin_theta)[..., None] * w


def theta_u_from_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation vector θu of R, θ ∈ [0, π] (the log map, inverse of Rodrigues)."""
    R = np.asarray(R)
    cos_theta = np.asarray(0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0))
    w = vee(R)  # = sinθ u
    sin2 = dot(w, w)
    near_identity = (values_of(cos_theta) > 0.0) & (values_of(sin2) < _SMALL_SIN_SQUARED)
    general = ~near_identity & (values_of(cos_theta) > -0.9)
    if R.ndim > 2:  # a float stack: each regime where it applies
        out = np.where(
            near_identity[..., None],
            _theta_u_near_identity(w, sin2),
            _theta_u_general(w, np.where(general, sin2, 1.0), cos_theta),
        )
        for sample in zip(*np.nonzero(~near_identity & ~general), strict=True):
            out[sample] = theta_u_from_rotation(R[sample])
        return out
    if near_identity:
        return _theta_u_near_identity(w, sin2)
    if general:
        return _theta_u_general(w, sin2, cos_theta)
    # Near θ = π, sinθ is small: read the axis from the symmetric part uuᵀ.
    sin_theta = np.sqrt(sin2)
    theta = np.arctan2(sin_theta, cos_theta)
    uuT = (0.5 * (R + R.T) - cos_theta * np.eye(3)) / (1.0 - cos_theta)
    k = int(np.argmax([value_of(uuT[i, i]) for i in range(3)]))
    u = uuT[:, k] / np.sqrt(uuT[k, k])
    if value_of(u @ w) < 0.0:
        u = -u
    return theta * u


def angular_interaction_matrix(theta_u: np.ndarray) -> np.ndarray:
    """L_w (2.8): d(θu)/dt = L_w ω, for Ṙ = [ω]× R (ω expressed in R's parent frame).

    L_w = I − (θ/2)[u]× + (1 − sinc θ / sinc²(θ/2)) [u]²×.
    """
    theta2 = dot(theta_u, theta_u)
    W = skew(theta_u)
    return np.eye(3) - 0.5 * W + _per_sample(one_minus_half_cot_over_theta2(theta2)) * (W @ W)


def angular_interaction_matrix_inverse(theta_u: np.ndarray) -> np.ndarray:
    """L_w⁻¹ (2.12) = I + (θ/2) sinc²(θ/2) [u]× + (1 − sinc θ) [u]²×."""
    theta2 = dot(theta_u, theta_u)
    W = skew(theta_u)
    # (θ/2) sinc²(θ/2) [u]× = ((1 − cos θ)/θ²) [θu]×; (1 − sinc θ)[u]²× = ((θ − sin θ)/θ³) [θu]²×.
    return (
        np.eye(3)
        + _per_sample(one_minus_cos_over_theta2(theta2)) * W
        + _per_sample(theta_minus_sin_over_theta3(theta2)) * (W @ W)
    )
