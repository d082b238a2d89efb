"""Nacelles (Fig. 3.6): where the platform joints A2i are for a pose, and how fast they move.

A nacelle maps the robot's minimal coordinates x (drake_servo.math.pose) to the attachment
points A2i in the base frame B, and gives G^1_2i (3.19–3.26): Ȧ2i = G^1_2i V for the reduced
twist V of the controlled point E. All functions are scalar-generic and take every leg at once,
and a batch of samples (leading axes of x (S..., dof) and of the legs (S..., legs, 3)).
"""

from __future__ import annotations

import numpy as np

from drake_servo.math.pose import rotation_from_rpy
from drake_servo.math.scalar import (
    batch_kernels_for,
    cross,
    kernels_for,
    left_pseudo_inverse,
    matvec,
    normalized,
    transposed,
)
from drake_servo.robots.legs import rigid_nacelle_point_velocity_matrix

Z_AXIS = np.array([0.0, 0.0, 1.0])


class Nacelle:
    """Base class. Args: kind (DESCRIPTION kind), dof, platform_points a_i (legs, 3), levers λ_i."""

    kind = ""
    dof = 0

    def __init__(self, platform_points: np.ndarray, levers: np.ndarray) -> None:
        self.platform_points = np.asarray(platform_points, dtype=float)
        self.levers = np.asarray(levers, dtype=float)

    def attachment_points(self, x: np.ndarray) -> np.ndarray:
        """A2i(x) in B, (legs, 3)."""
        raise NotImplementedError

    def point_velocity_matrices(
        self, p_FA2: np.ndarray, p_FE: np.ndarray, x: np.ndarray, R_FB: np.ndarray, p_FR
    ) -> np.ndarray:
        """G^1_2i (legs, 3, dof) for the reduced twist at the point R expressed in F, at the
        configuration x whose attachment points and controlled point are p_FA2 and p_FE in F."""
        raise NotImplementedError

    def fit_coordinates(self, p_BA2: np.ndarray) -> np.ndarray:
        """The coordinates x whose attachment points best match measured ones (least squares):
        the linear model of :meth:`limb_constraint_rows` with the planes ⊥ x_B, y_B, z_B."""
        m = np.broadcast_to(np.eye(3), (p_BA2.shape[-2], 3, 3))
        extra = self.limb_constraint_rows(m)
        A = np.concatenate([m, extra], axis=-1).reshape(-1, 3 + extra.shape[-1])
        b = (p_BA2 - self.platform_points).reshape(*p_BA2.shape[:-2], -1)
        unknowns = b @ transposed(left_pseudo_inverse(A))
        return self.coordinates_from_linear_unknowns(unknowns[..., :3], unknowns[..., 3:])

    def restricted(self, legs) -> Nacelle:
        """The same nacelle with the legs ``legs`` (0-based) only."""
        legs = list(legs)
        return type(self)(self.platform_points[legs], self.levers[legs])

    def attachment_points_fitted(self, p_BA2: np.ndarray, legs) -> np.ndarray:
        """Every leg's A2i (S..., legs, 3) at the pose that the measured points ``p_BA2`` of the
        legs ``legs`` (0-based; (S..., len(legs), 3)) fit: least squares on the linear model
        (:meth:`fit_coordinates` of the nacelle of those legs)."""
        return self.attachment_points(self.restricted(legs).fit_coordinates(p_BA2))

    def limb_constraint_rows(self, m_B: np.ndarray) -> np.ndarray:
        """Rows of the linear model mᵀ A2i(y) = mᵀ (p + a_i) + (rows) · y for a plane normal m_B
        (legs, k, 3) through A2i, where y are the nacelle's linear unknowns beyond p (see
        coordinates_from_linear_unknowns); (legs, k, extra). Only nacelles whose A2i are linear in
        their unknowns support it."""
        raise NotImplementedError(f"the {self.kind} nacelle's joints are not linear in its pose")

    def coordinates_from_linear_unknowns(self, p, y) -> np.ndarray:
        raise NotImplementedError


class RigidNacelle(Nacelle):
    """One solid: A2i = p + R a_i, a_i in E; 6 DOF; G^1_2i = [I, −[A2i − R]×] ((3.24), Tab. 4.1)."""

    kind, dof = "rigid", 6

    def attachment_points(self, x):
        if compiled := kernels_for(x, ndim=1):
            return compiled.rigid_attachment_points(self.platform_points, x)
        if batch := batch_kernels_for((x, 1), (self.platform_points, 2)):
            compiled, (x, platform_points) = batch
            return compiled.batch_rigid_attachment_points(platform_points, x)
        R = rotation_from_rpy(x[..., 3:6])
        return self.platform_points @ transposed(R) + x[..., None, :3]

    def point_velocity_matrices(self, p_FA2, p_FE, x, R_FB, p_FR):
        return rigid_nacelle_point_velocity_matrix(p_FA2, p_FR)

    def attachment_points_fitted(self, p_BA2, legs):
        """Every A2i = p + R a_i for the solid through the first three of the measured points
        (a triangle: the frame of its first side and its normal, in E and in B)."""
        if len(legs) < 3:
            raise ValueError(f"a rigid nacelle's pose needs three legs' points, got legs {legs}")

        def frame(points):
            e1 = normalized(points[..., 1, :] - points[..., 0, :])
            e3 = normalized(cross(e1, points[..., 2, :] - points[..., 0, :]))
            return np.stack([e1, cross(e3, e1), e3], axis=-1)

        a = self.platform_points[list(legs[:3])]
        R = frame(p_BA2[..., :3, :]) @ transposed(frame(a))
        p = p_BA2[..., 0, :] - matvec(R, a[0])
        return self.platform_points @ transposed(R) + p[..., None, :]


class TranslatingNacelle(Nacelle):
    """A platform that only translates: A2i = p + a_i; 3 DOF; G^1_2i = I (B.7)."""

    kind, dof = "translating", 3

    def attachment_points(self, x):
        return self.platform_points + x[..., None, :3]

    def point_velocity_matrices(self, p_FA2, p_FE, x, R_FB, p_FR):
        return np.broadcast_to(np.eye(3), (*p_FA2.shape[:-1], 3, 3)).astype(np.result_type(p_FA2))

    def limb_constraint_rows(self, m_B):
        return np.zeros((*m_B.shape[:-1], 0), dtype=m_B.dtype)

    def coordinates_from_linear_unknowns(self, p, y):
        return p


class _FourDofNacelle(Nacelle):
    """Halves that translate, joined to the solid of E that turns by θ about z_B (3.25):
    A2i = p + a_i + f_i(θ), G^1_2i = [I, z × (E − R) + f_i'(θ)] at R, in any frame F."""

    dof = 4

    def _offsets(self, theta):
        raise NotImplementedError

    def _offset_rates(self, theta):
        raise NotImplementedError

    def attachment_points(self, x):
        return self.platform_points + x[..., None, :3] + self._offsets(x[..., 3])

    def point_velocity_matrices(self, p_FA2, p_FE, x, R_FB, p_FR):
        z_F = (R_FB @ Z_AXIS)[..., None, :]
        arm = p_FE[..., None, :] - p_FR
        column = cross(z_F, arm) + self._offset_rates(x[..., 3]) @ transposed(R_FB)
        identity = np.broadcast_to(np.eye(3), (*column.shape[:-1], 3, 3)).astype(column.dtype)
        return np.concatenate([identity, column[..., None]], axis=-1)


class RotatingLinkNacelle(_FourDofNacelle):
    """Par4 (Fig. 2.40, (2.49)), H4 (Fig. A.3, (A.8)): f_i = λ_i R_z(θ) y_B, f_i' = −λ_i x_e(θ)."""

    kind = "rotating_link"

    def _offsets(self, theta):
        y_e = np.stack([-np.sin(theta), np.cos(theta), 0.0 * theta], axis=-1)
        return self.levers[:, None] * y_e[..., None, :]

    def _offset_rates(self, theta):
        x_e = np.stack([np.cos(theta), np.sin(theta), 0.0 * theta], axis=-1)
        return -self.levers[:, None] * x_e[..., None, :]

    def limb_constraint_rows(self, m_B):
        # mᵀ λ_i (−s, c, 0) = (λ_i m_y) c + (−λ_i m_x) s: unknowns y = (c, s).
        lever = self.levers[:, None]
        return np.stack([lever * m_B[..., 1], -lever * m_B[..., 0]], axis=-1)

    def coordinates_from_linear_unknowns(self, p, y):
        return np.concatenate([p, np.asarray(np.arctan2(y[..., 1], y[..., 0]))[..., None]], axis=-1)


class RackAndPinionNacelle(_FourDofNacelle):
    """I4R (Fig. A.4) and I4L (Fig. A.5), (A.11)–(A.13): f_i = −λ_i θ x_B, f_i' = −λ_i x_B."""

    kind = "rack_and_pinion"

    def _offsets(self, theta):
        return (
            -self.levers[:, None] * np.array([1.0, 0.0, 0.0]) * np.asarray(theta)[..., None, None]
        )

    def _offset_rates(self, theta):
        zero = 0.0 * np.asarray(theta)[..., None, None]
        return -self.levers[:, None] * np.array([1.0, 0.0, 0.0]) + zero

    def limb_constraint_rows(self, m_B):
        # mᵀ (−λ_i θ x_B) = (−λ_i m_x) θ: unknown y = (θ,).
        return (-self.levers[:, None] * m_B[..., 0])[..., None]

    def coordinates_from_linear_unknowns(self, p, y):
        return np.concatenate([p, y], axis=-1)


NACELLES = {
    cls.kind: cls
    for cls in (RigidNacelle, TranslatingNacelle, RotatingLinkNacelle, RackAndPinionNacelle)
}
