"""The target pose as a visual feature: the 3D pose servo of chapter 2 ((2.6)–(2.12), (2.24)).

The camera measures the pose X_CP of the target frame P (a dot pattern on the tool). The error is
s = (t, θu) (2.6): t = ᶜp_P* − ᶜp_P, the translation from the target's origin to its desired
origin, expressed in the camera frame C, and θu the rotation ᴾR_P* between the current and the
desired target frames ((2.6) writes ᵐt_m*, the same translation expressed in the moving target
frame R_m; docs/laws.md). The camera is fixed (eye-to-hand), so C is a fixed frame and t changes
only with the velocity v_P of P's origin: with the target's twist τ_P = (v_P in C, ω_P in P),

    ṡ = L_s τ_P,   L_s = diag(−I, −L_w)   ((2.7)–(2.10)),

exactly, not only at the goal. Then L_s⁻¹ s = −s (L_w⁻¹ θu = θu, (2.12)), and the law
u_c = τ_P = −λ L̂_s⁻¹ s is the linear feedback u_c = λ s of (2.24): with exact geometry
ṡ = −λ s, the target's origin goes to its goal along a straight line of the camera frame and
the rotation about a fixed axis (docs/laws.md).
"""

from __future__ import annotations

import numpy as np

from drake_servo.math.rotation import angular_interaction_matrix, skew, theta_u_from_rotation
from drake_servo.math.scalar import cross, transposed


def target_pose_error(R_CP, p_CP, R_CP_desired, p_CP_desired) -> np.ndarray:
    """s = (ᶜp_P* − ᶜp_P, θu of ᴾR_P*) (2.6); one per sample for stacks of measured poses."""
    R_PC = transposed(R_CP)
    t = p_CP_desired - p_CP
    return np.concatenate([t, theta_u_from_rotation(R_PC @ R_CP_desired)], axis=-1)


def target_pose_interaction(s: np.ndarray) -> np.ndarray:
    """L_s = diag(−I, −L_w(θu)) (6 × 6) with ṡ = L_s τ_P, τ_P = (v_P in C, ω_P in P)
    ((2.7)–(2.10)); (..., 6, 6) for a stack of errors."""
    s = np.asarray(s)
    L = np.zeros((*s.shape[:-1], 6, 6), dtype=s.dtype)
    L[..., :3, :3] = -np.eye(3)
    L[..., 3:, 3:] = -angular_interaction_matrix(s[..., 3:])
    return L


def target_twist_matrix(R_CP, p_CP, p_CE, dof: int, z_C, tool_rotation_ratio: float):
    """A (6 × dof) with τ_P = A V: the target's twist (the velocity of its origin in C, its
    angular velocity in P) from the platform's reduced twist V at the camera origin in C
    (controller.TWIST_PORT).

    6 DOF: τ = [v + ω × p_CP; ᴾR_C ω]. 4 DOF: the platform turns by ω_z about z (z_C in C) and the
    tool by κ ω_z: v_P = v + ω_z z × p_CE + κ ω_z z × (p_CP − p_CE). 3 DOF: v_P = v.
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
    return np.concatenate([A_C[..., :3, :], transposed(R_CP) @ A_C[..., 3:, :]], axis=-2)
