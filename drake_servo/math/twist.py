"""Twists τ = [v; ω] (linear first, docs/conventions.md §Twists): change of point and frame,
and the exponential-map pose update of the thesis's simulator (4.1–4.2)."""

from __future__ import annotations

import numpy as np

from drake_servo.math.angle_series import one_minus_cos_over_theta2, theta_minus_sin_over_theta3
from drake_servo.math.rotation import rotation_from_theta_u, skew


def twist_shift_matrix(p_PQ: np.ndarray) -> np.ndarray:
    """6×6 matrix mapping the twist at point P to the twist at point Q (2.34).

    v_Q = v_P + ω × p_PQ, so τ_Q = [[I, −[p_PQ]×], [0, I]] τ_P; both in the same frame.
    """
    T = np.zeros((6, 6), dtype=np.asarray(p_PQ).dtype)
    T[:3, :3] = np.eye(3)
    T[3:, 3:] = np.eye(3)
    T[:3, 3:] = -skew(p_PQ)
    return T


def twist_rotation_matrix(R_AB: np.ndarray) -> np.ndarray:
    """6×6 block-diagonal diag(R_AB, R_AB): re-expresses a twist from frame B in frame A."""
    T = np.zeros((6, 6), dtype=np.asarray(R_AB).dtype)
    T[:3, :3] = R_AB
    T[3:, 3:] = R_AB
    return T


def pose_increment(v_E: np.ndarray, w_E: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(δR, δp) of (4.2): the motion of frame E over ``dt`` under a constant twist [v_E; w_E]
    measured in the base and expressed in E (a body twist), so that X(t0+dt) = X(t0)·δX.

    δR = exp([w_E dt]×), δp = (I + (1 − cos θ)/θ² [φ]× + (θ − sin θ)/θ³ [φ]²×) v_E dt,
    with φ = w_E dt and θ = ‖φ‖ — (4.2) written without dividing by θ at θ = 0.
    """
    phi = w_E * dt
    theta2 = phi @ phi
    W = skew(phi)
    b = one_minus_cos_over_theta2(theta2)
    c = theta_minus_sin_over_theta3(theta2)
    dR = rotation_from_theta_u(phi)
    dp = (np.eye(3) + b * W + c * (W @ W)) @ (v_E * dt)
    return dR, dp
