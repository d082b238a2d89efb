"""The target pose as a visual feature: the 3D pose servo of chapter 2 ((2.6)–(2.12), (2.24)).

The camera measures the pose X_CP of the target frame P (a dot pattern on the tool). The error is
s = (t, θu) with t = ᴾp_PP* (the translation to the desired target frame, in P) and θu the
rotation ᴾR_P* (2.6). For the twist τ_P = [v; ω] of P at its origin, expressed in P,
ṡ = L_s τ_P with L_s = [[−I, [t]×], [0, −L_w]] ((2.7)–(2.10); the printed −I of the upper-left
block holds for v taken at the point of P that coincides with P*'s origin, i.e. at the goal).
"""

from __future__ import annotations

import numpy as np

from drake_servo.math.rotation import angular_interaction_matrix, skew, theta_u_from_rotation
from drake_servo.math.scalar import cross, matvec, transposed


def target_pose_error(R_CP, p_CP, R_CP_desired, p_CP_desired) -> np.ndarray:
    """s = (ᴾp_PP*, θu of ᴾR_P*) (2.6); one per sample for stacks of measured poses."""
    R_PC = transposed(R_CP)
    t = matvec(R_PC, p_CP_desired - p_CP)
    return np.concatenate([t, theta_u_from_rotation(R_PC @ R_CP_desired)], axis=-1)


def target_pose_interaction(s: np.ndarray) -> np.ndarray:
    """L_s (6 × 6) with ṡ = L_s τ_P, τ_P the target's twist at its origin, in P ((2.7)–(2.10));
    (..., 6, 6) for a stack of errors."""
    s = np.asarray(s)
    L = np.zeros((*s.shape[:-1], 6, 6), dtype=s.dtype)
    L[..., :3, :3] = -np.eye(3)
    L[..., :3, 3:] = skew(s[..., :3])
    L[..., 3:, 3:] = -angular_interaction_matrix(s[..., 3:])
    return L


def target_twist_matrix(R_CP, p_CP, p_CE, dof: int, z_C, tool_rotation_ratio: float):
    """A (6 × dof) with τ_P = A V: the target's twist (at P, in P) from the platform's reduced
    twist V at the camera origin in C (controller.TWIST_PORT).

    6 DOF: τ = [v + ω × p_CP; ω]. 4 DOF: the platform turns by ω_z about z (z_C in C) and the tool
    by κ ω_z: v_P = v + ω_z z × p_CE + κ ω_z z × (p_CP − p_CE). 3 DOF: v_P = v.
    """
    dtype = np.result_type(R_CP, p_CP, p_CE)
    A_C = np.zeros((*np.shape(p_CP)[:-1], 6, dof), dtype=dtype)
    A_C[..., :3, :3] = np.eye(3)
    if dof == 6:
        A_C[..., :3, 3:] = -skew(p_CP)
        A_C[..., 3:, 3:] = np.eye(3)
    elif dof == 4:
        kappa = tool_rotation_ratio
        A_C[..., :3, 3] = cross(z_C, p_CE) + kappa * cross(z_C, p_CP - p_CE)
        A_C[..., 3:, 3] = kappa * z_C
    R_PC = transposed(R_CP)
    return np.concatenate([R_PC @ A_C[..., :3, :], R_PC @ A_C[..., 3:, :]], axis=-2)
