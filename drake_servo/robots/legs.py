"""Generic leg relations of the kinematic model (thesis §3.3), shared by every robot.

Notation of Fig. 3.4: leg i runs from A1i to A2i (reference element, direction u_i from A1i to
A2i, length L_i). A twist τ = [v; ω] of the platform is given at a reference point R and
expressed in the frame F of the points. G^1_2i maps τ to the velocity of A2i (3.19–3.26);
G_1i is the column of the actuated joint in the leg closure (3.28–3.29). Every function takes
one leg or a stack of legs (leading axes).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.math.rotation import skew
from drake_servo.math.scalar import IDENTITY_3, batch_kernels_for, dot, kernels_for, norm, outer


@dc.dataclass(frozen=True)
class LegGeometry:
    """Leg axes expressed in one frame F: points A1i, A2i, unit directions u_i, lengths L_i."""

    p_FA1: np.ndarray  # (n, 3)
    p_FA2: np.ndarray  # (n, 3)
    u_F: np.ndarray  # (n, 3), from A1i to A2i
    length: np.ndarray  # (n,)

    @classmethod
    def between(cls, p_FA1: np.ndarray, p_FA2: np.ndarray) -> LegGeometry:
        """Legs joining each A1i to A2i (closure (3.15): L u = A2 − A1)."""
        if compiled := kernels_for(p_FA1, p_FA2, ndim=2):
            return cls(p_FA1, p_FA2, *compiled.directions_between(p_FA1, p_FA2))
        d = p_FA2 - p_FA1
        length = norm(d)
        return cls(p_FA1, p_FA2, d / length[..., None], length)

    @classmethod
    def from_measured_directions(
        cls, p_FA1: np.ndarray, u_F: np.ndarray, length: np.ndarray
    ) -> LegGeometry:
        """Legs of known base points, measured directions and measured lengths: A2 = A1 + L u."""
        return cls(p_FA1, p_FA1 + length[..., None] * u_F, u_F, length)


def rigid_nacelle_point_velocity_matrix(p_FA2: np.ndarray, p_FR: np.ndarray) -> np.ndarray:
    """G^1_2i for a rigid nacelle (Tab. 4.1, (4.6)–(4.7)): Ȧ2i = [I, −[A2i − R]×] τ_R.

    (4.9), (4.10) and (4.12) print A1i in place of A2i; only A2i gives the right M_i
    (docs/conventions.md §Print corrections).
    """
    p_FR = np.asarray(p_FR)
    compiled = kernels_for(p_FA2, ndim=2) and kernels_for(p_FR, ndim=p_FR.ndim)
    if compiled and p_FR.ndim <= 2 and p_FR.size in (3, p_FA2.size):  # one R, or one per leg
        return compiled.rigid_nacelle_point_velocity_matrix(p_FA2, p_FR.reshape(-1, 3))
    if batch := batch_kernels_for((p_FA2, 2), (p_FR.reshape(-1, 3) if p_FR.ndim == 1 else p_FR, 2)):
        return batch[0].batch_rigid_nacelle_point_velocity_matrix(*batch[1])
    S = -skew(p_FA2 - p_FR)
    G12 = np.empty((*S.shape[:-1], 6), dtype=S.dtype)
    G12[..., :3] = IDENTITY_3
    G12[..., 3:] = S
    return G12


def actuated_joint_rate_row(u: np.ndarray, G1: np.ndarray, G12: np.ndarray) -> np.ndarray:
    """q̇0i = −(u_iᵀ G^1_2i τ)/(u_iᵀ G_1i) (3.30): the row of D_inv for a one-actuator leg."""
    if (compiled := kernels_for(u, G1, ndim=2)) and kernels_for(G12, ndim=3):
        return compiled.actuated_joint_rate_rows(u, G1, G12)
    if batch := batch_kernels_for((u, 2), (G1, 2), (G12, 3)):
        return batch[0].batch_actuated_joint_rate_rows(*batch[1])
    return -(u[..., None, :] @ G12)[..., 0, :] / dot(u, G1)[..., None]


def direction_interaction(u: np.ndarray, length, G1: np.ndarray, G12: np.ndarray) -> np.ndarray:
    """M_i of (3.41): u̇_i = M_i τ, M_i = (1/L)(I − G_1i u_iᵀ/(u_iᵀ G_1i)) G^1_2i."""
    if (compiled := kernels_for(u, G1, ndim=2)) and kernels_for(G12, ndim=3):
        lengths = np.broadcast_to(np.asarray(length, dtype=float), u.shape[:1])
        return compiled.direction_interaction(u, lengths, G1, G12)
    if batch := batch_kernels_for((u, 2), (G1, 2), (G12, 3)):
        compiled, (u, G1, G12) = batch
        lengths = np.broadcast_to(np.asarray(length, dtype=float), u.shape[:2])
        return compiled.batch_direction_interaction(u, lengths, G1, G12)
    projector = IDENTITY_3 - outer(G1, u) / dot(u, G1)[..., None, None]
    return projector @ G12 / np.asarray(length)[..., None, None]
