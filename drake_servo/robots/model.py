"""The generic kinematic model of a parallel robot (thesis ch. 3), read from a robot file.

One class serves every robot of the thesis: the legs' actuators ("leg_length", "base_slide",
"base_revolute", optionally a second actuator at A1i) and the nacelle (rigid, translating,
articulated) are data. Inverse kinematics is closed-form per actuator kind; the differential
model follows (3.28)–(3.41) with G_1i and G^1_2i from the actuators and the nacelle.

Coordinates x and reduced twists V: drake_servo.math.pose (6, 4 or 3 DOF). All methods are
scalar-generic (float and AutoDiffXd) unless they say otherwise.
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from drake_servo.errors import SingularConfigurationError, UnreachablePoseError
from drake_servo.math.pose import (
    rotation_from_rpy,
    rpy_from_rotation_matrix,
    twist_from_coordinate_rates_matrix,
)
from drake_servo.math.scalar import (
    IDENTITY_3,
    batch_kernels_for,
    condition_number,
    cross,
    dot,
    kernels_for,
    least_squares_solution,
    matvec,
    norm,
    normalized,
    row_times,
    transposed,
    values_of,
)
from drake_servo.robots.description import NACELLE_KINDS, RobotDescription
from drake_servo.robots.kinematics import Kinematics
from drake_servo.robots.legs import LegGeometry, actuated_joint_rate_row, direction_interaction
from drake_servo.robots.nacelles import NACELLES

_ORIGIN = np.zeros(3)
_ORIGIN.flags.writeable = False

# Above this condition number of D_inv a configuration is treated as singular.
SINGULAR_CONDITION_NUMBER = 1e6


def frame_arrays(X_FB) -> tuple[np.ndarray, np.ndarray]:
    """(R_FB, p_FB) of a RigidTransform, of None (the identity), or of a pair of arrays (one
    frame per sample of a batch: (S..., 3, 3) and (S..., 3))."""
    if X_FB is None:
        return IDENTITY_3, _ORIGIN
    if isinstance(X_FB, tuple):
        return X_FB
    return X_FB.rotation().matrix(), X_FB.translation()


def _in_frame(p_B: np.ndarray, R_FB: np.ndarray, p_FB: np.ndarray) -> np.ndarray:
    """Points (S..., legs, 3) of B expressed in F."""
    if (compiled := kernels_for(p_B, R_FB, ndim=2)) and kernels_for(p_FB, ndim=1):
        return compiled.points_in_frame(p_B, R_FB, p_FB)
    if batch := batch_kernels_for((p_B, 2), (R_FB, 2), (p_FB, 1)):
        return batch[0].batch_points_in_frame(*batch[1])
    return p_B @ transposed(R_FB) + p_FB[..., None, :]


def _same(a, b) -> bool:
    """Equal attributes of two models: arrays by value, transforms by matrix, nacelles by their
    arrays."""
    if isinstance(a, RigidTransform):
        return np.array_equal(a.GetAsMatrix4(), b.GetAsMatrix4())
    if hasattr(a, "platform_points"):  # a nacelle
        return type(a) is type(b) and _same(vars(a), vars(b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return np.array_equal(a, b)


def _unit_rows(rows) -> np.ndarray:
    rows = np.asarray(rows, dtype=float)
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)


class ParallelRobotModel:
    """Kinematics of one robot file's robot.

    Attributes: ``name``, ``dof`` (controlled DOF), ``leg_count``, ``actuator_count``,
    ``leg_radius``, ``actuator_kind``, ``nacelle`` and the per-leg arrays of the description.

    Batches (diagrams.scenario.stacked_setup): coordinates x (S..., dof), joints
    (S..., actuators) and legs (S..., legs, 3) may carry leading sample axes, frames X_FB may be
    one per sample (:func:`frame_arrays`), and :meth:`stacked` makes one model of several
    estimates whose per-leg arrays differ (S, legs, ...).
    """

    def __init__(self, description: RobotDescription) -> None:
        d = description
        legs = d.legs
        self.name = d.name
        self.home = np.asarray(d.goal, dtype=float)  # the file's goal: a regular reference pose
        self.dof = NACELLE_KINDS[d.nacelle.kind]
        self.leg_count = len(legs)
        self.leg_radius = float(d.leg_radius)
        self.actuator_kind = legs[0].actuator.kind
        self.tool_rotation_ratio = float(d.nacelle.tool_rotation_ratio)
        self.base_points_B = np.array([leg.base_point_B for leg in legs], dtype=float)
        self.lengths = np.array([leg.length for leg in legs], dtype=float)
        self.bar_offsets_B = np.array([leg.bar_offset_B for leg in legs], dtype=float)
        self.assembly = np.array([leg.actuator.assembly for leg in legs], dtype=float)
        self.ranges = np.array([leg.actuator.range for leg in legs], dtype=float)
        if self.actuator_kind in ("base_slide", "base_revolute"):
            self.axes_B = _unit_rows([leg.actuator.axis_B for leg in legs])
        if self.actuator_kind == "base_revolute":
            arms = np.array([leg.actuator.arm_B for leg in legs], dtype=float)
            self.arm_lengths = np.linalg.norm(arms, axis=1)
            self.arm_zero_B = arms / self.arm_lengths[:, None]
            self.arm_normal_B = np.cross(self.axes_B, self.arm_zero_B)
        self.has_second_actuator = legs[0].second_actuator is not None
        if self.has_second_actuator:
            self.second_axes_B = _unit_rows([leg.second_actuator.axis_B for leg in legs])
            zero = _unit_rows([leg.second_actuator.zero_direction_B for leg in legs])
            self.second_zero_B = zero
            self.second_normal_B = np.cross(self.second_axes_B, zero)
            self.second_ranges = np.array([leg.second_actuator.range for leg in legs], dtype=float)
        self.actuator_count = self.leg_count * (2 if self.has_second_actuator else 1)
        target = d.target
        self.X_EP = RigidTransform(RollPitchYaw(target.rpy_E), np.asarray(target.position_E))
        rows, columns = np.meshgrid(
            np.arange(target.rows) - 0.5 * (target.rows - 1),
            np.arange(target.columns) - 0.5 * (target.columns - 1),
            indexing="ij",
        )
        self.target_points_P = np.column_stack(
            [target.pitch * columns.ravel(), target.pitch * rows.ravel(), np.zeros(rows.size)]
        )
        self.target_dot_radius = float(target.dot_radius)
        self.dynamics = d.dynamics  # masses, inertias, joint loops (drake_servo.dynamics)
        self.nacelle = NACELLES[d.nacelle.kind](
            [leg.platform_point for leg in legs], [leg.nacelle_lever for leg in legs]
        )
        self._last_joint_ends: tuple = (None, None)  # see _joint_ends_B

    # Per-leg arrays that a batch of estimated models may stack (see :meth:`stacked`).
    PER_LEG_ARRAYS = ("base_points_B", "lengths", "bar_offsets_B")

    @classmethod
    def stacked(cls, models: list[ParallelRobotModel]) -> ParallelRobotModel:
        """One model for a batch of samples: models[0] with its per-leg arrays of
        ``PER_LEG_ARRAYS`` stacked over the models (S, legs, ...). The models must differ in
        those arrays only (as estimates with shifted base points do)."""
        reference = models[0]
        for other in models[1:]:
            different = [
                name
                for name, value in vars(reference).items()
                if name not in cls.PER_LEG_ARRAYS
                and not name.startswith("_")  # caches (_joint_ends_B)
                and not _same(value, vars(other)[name])
            ]
            if different:
                raise ValueError(
                    f"models of a batch may differ in {', '.join(cls.PER_LEG_ARRAYS)} only, "
                    f"not in {', '.join(different)}"
                )
        model = copy.copy(reference)
        model._last_joint_ends = (None, None)
        for name in cls.PER_LEG_ARRAYS:
            setattr(model, name, np.stack([getattr(m, name) for m in models]))
        return model

    # Geometry ------------------------------------------------------------------------------------
    def _nacelle_points_B(self, x) -> np.ndarray:
        return self.nacelle.attachment_points(np.asarray(x))

    def arm_ends_B(self, q0) -> np.ndarray:
        """A1i of the observed elements for the main joint values q0 (legs,), in B."""
        if self.actuator_kind == "leg_length":
            return self.base_points_B + 0.0 * q0[..., None]
        if self.actuator_kind == "base_slide":
            arm = q0[..., None] * self.axes_B
        else:  # base_revolute: A1i = A0i + l (cos q a + sin q b), (2.47), (A.2)
            arm = self.arm_lengths[:, None] * (
                np.cos(q0)[..., None] * self.arm_zero_B + np.sin(q0)[..., None] * self.arm_normal_B
            )
        return self.base_points_B + arm + self.bar_offsets_B

    def _main_joint_positions(self, p_BA2_nacelle: np.ndarray) -> np.ndarray:
        """Closed-form inverse kinematics of the main joints q0i (raises when unreachable)."""
        d = p_BA2_nacelle - self.base_points_B
        if self.actuator_kind == "leg_length":
            return norm(d)
        if self.actuator_kind == "base_slide":
            along = dot(d, self.axes_B)
            discriminant = along * along - dot(d, d) + self.lengths**2
            self._require(discriminant, "no slider position puts the forearm on its joint")
            return along + self.assembly * np.sqrt(discriminant)
        arm = self.arm_lengths
        a, b = dot(d, self.arm_zero_B), dot(d, self.arm_normal_B)
        K = (arm * arm + dot(d, d) - self.lengths**2) / (2.0 * arm)
        rho = np.sqrt(a * a + b * b)
        self._require(rho - np.abs(K), "the forearm cannot reach its nacelle joint")
        return np.arctan2(b, a) - self.assembly * np.arccos(K / rho)

    @staticmethod
    def _require(margin, what: str) -> None:
        bad = np.flatnonzero(
            np.any(values_of(np.atleast_1d(margin)) < 0.0, axis=tuple(range(np.ndim(margin) - 1)))
        )
        if bad.size:
            legs = ", ".join(str(i + 1) for i in bad)
            raise UnreachablePoseError(f"leg(s) {legs}: {what}")

    def joint_positions(self, x) -> np.ndarray:
        """Inverse geometric model: actuated joints q (actuator_count,), per leg [q0i, q1i]."""
        return self._legs_and_joints(x, None)[1]

    def main_joints(self, q: np.ndarray) -> np.ndarray:
        """The q0i of a joint vector (every joint for one-actuator legs)."""
        return q[..., 0::2] if self.has_second_actuator else q

    def legs(self, x, X_FB: RigidTransform | None = None) -> LegGeometry:
        """The observed elements [A1i A2i] at coordinates x, expressed in F (B by default)."""
        return self._legs_and_joints(x, X_FB)[0]

    def _legs_and_joints(self, x, X_FB: RigidTransform | None):
        """(legs, q) at coordinates x, with one inverse-kinematics solve."""
        p_BA1, p_BA2, q = self._joint_ends_B(x)
        if X_FB is not None:
            R_FB, p_FB = frame_arrays(X_FB)
            p_BA1, p_BA2 = _in_frame(p_BA1, R_FB, p_FB), _in_frame(p_BA2, R_FB, p_FB)
        return LegGeometry.between(p_BA1, p_BA2), q

    def _joint_ends_B(self, x):
        """(A1i, A2i, q) in B at coordinates x. For one loop's float x (math.scalar.kernels_for)
        the last result is kept, read-only: the camera and the plant ask for the same pose in
        turn at each evaluation of the loop."""
        key = x.tobytes() if kernels_for(x, ndim=1) else None
        if key is not None and self._last_joint_ends[0] == key:
            return self._last_joint_ends[1]
        p_BA2_nacelle = self._nacelle_points_B(x)
        q0 = self._main_joint_positions(p_BA2_nacelle)
        p_BA1 = self.arm_ends_B(q0)
        p_BA2 = p_BA2_nacelle + self.bar_offsets_B
        if self.has_second_actuator:
            u = (p_BA2_nacelle - self.base_points_B) / q0[..., None]
            alpha = np.arctan2(dot(u, self.second_normal_B), dot(u, self.second_zero_B))
            q = np.stack([q0, alpha], axis=-1).reshape(*q0.shape[:-1], -1)
        else:
            q = q0
        if key is not None:
            for a in (p_BA1, p_BA2, q):
                a.flags.writeable = False
            self._last_joint_ends = (key, (p_BA1, p_BA2, q))
        return p_BA1, p_BA2, q

    def legs_from_joints(
        self, q, u_F: np.ndarray, X_FB: RigidTransform, observed: tuple[int, ...] = ()
    ) -> LegGeometry:
        """Legs rebuilt from measurements (the controller's view): A1i from the joint sensors
        and this model's geometry, u_i from vision, A2i = A1i + L u_i ((4.23)). With only the
        legs ``observed`` (0-based) seen, the others' A2i are those of the nacelle pose that the
        observed A2i fit (Nacelle.attachment_points_fitted) and u_i points from A1i to them."""
        q0 = self.main_joints(np.asarray(q))
        R_FB, p_FB = frame_arrays(X_FB)
        p_FA1 = _in_frame(self.arm_ends_B(q0), R_FB, p_FB)
        length = q0 if self.actuator_kind == "leg_length" else self.lengths + 0.0 * q0
        if observed and len(observed) < self.leg_count:
            seen = list(observed)
            p_FA2 = p_FA1[..., seen, :] + length[..., seen, None] * u_F[..., seen, :]
            p_BA2 = (p_FA2 - p_FB[..., None, :]) @ R_FB - self.bar_offsets_B[..., seen, :]
            fitted = self.nacelle.attachment_points_fitted(p_BA2, observed) + self.bar_offsets_B
            from_pose = normalized(_in_frame(fitted, R_FB, p_FB) - p_FA1)
            mask = np.zeros(self.leg_count, dtype=bool)
            mask[seen] = True
            u_F = np.where(mask[:, None], u_F, from_pose)
        return LegGeometry.from_measured_directions(p_FA1, u_F, length)

    def tool_pose(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(R_BE, p_BE) of the tool frame E, which carries the target: the platform's pose
        (6 DOF), or the controlled point turned by κθ about z_B (4 DOF), or translated (3 DOF)."""
        x = np.asarray(x)
        if self.dof == 6:
            return rotation_from_rpy(x[..., 3:6]), x[..., :3]
        angle = self.tool_rotation_ratio * x[..., 3] if self.dof == 4 else 0.0 * x[..., 0]
        return rotation_from_rpy(np.stack([0.0 * angle, 0.0 * angle, angle], axis=-1)), x[..., :3]

    def target_pose(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(R_BP, p_BP) of the target frame P."""
        R_BE, p_BE = self.tool_pose(x)
        return R_BE @ self.X_EP.rotation().matrix(), p_BE + matvec(R_BE, self.X_EP.translation())

    def coordinates_from_target_pose(self, R_BP, p_BP) -> np.ndarray:
        """Inverse of :meth:`target_pose`: the coordinates x whose target pose this is."""
        R_BE = R_BP @ self.X_EP.rotation().matrix().T
        p_BE = p_BP - matvec(R_BE, self.X_EP.translation())
        if self.dof == 6:
            return np.concatenate([p_BE, rpy_from_rotation_matrix(R_BE)], axis=-1)
        if self.dof == 4:
            angle = np.arctan2(R_BE[..., 1, 0], R_BE[..., 0, 0]) / self.tool_rotation_ratio
            return np.concatenate([p_BE, np.asarray(angle)[..., None]], axis=-1)
        return p_BE

    # Differential model --------------------------------------------------------------------------
    def actuated_joint_columns(self, legs: LegGeometry, q, X_FB: RigidTransform | None = None):
        """G_1i = −∂A1i/∂q0i (legs, 3) in F: −u_i (4.5), −x_pi (B.4, A.6), −l y_pi (4.16, A.4)."""
        if self.actuator_kind == "leg_length":
            return -legs.u_F
        R_FB = frame_arrays(X_FB)[0]
        if self.actuator_kind == "base_slide":
            return -(self.axes_B @ transposed(R_FB)) + 0.0 * legs.u_F
        q0 = self.main_joints(np.asarray(q))
        y_p = -np.sin(q0)[..., None] * self.arm_zero_B + np.cos(q0)[..., None] * self.arm_normal_B
        return -(self.arm_lengths[:, None] * y_p) @ transposed(R_FB)

    def point_velocity_matrices(
        self, legs: LegGeometry, p_FR, X_FB: RigidTransform | None = None, x=None
    ) -> np.ndarray:
        """G^1_2i (legs, 3, dof) in F for the reduced twist at R (3.24–3.26, Tab. 4.1–4.3, A.1–A.2,
        B.1). At the coordinates x when given, else at those fitted to the legs' A2i (measured)."""
        R_FB, p_FB = frame_arrays(X_FB)
        if self.dof == 6:
            return self.nacelle.point_velocity_matrices(legs.p_FA2, None, None, R_FB, p_FR)
        if x is None:
            p_BA2 = (legs.p_FA2 - p_FB[..., None, :]) @ R_FB - self.bar_offsets_B
            x = self.nacelle.fit_coordinates(p_BA2)
        p_FE = matvec(R_FB, np.asarray(x)[..., :3]) + p_FB
        return self.nacelle.point_velocity_matrices(legs.p_FA2, p_FE, np.asarray(x), R_FB, p_FR)

    def direction_interaction_matrices(self, legs: LegGeometry, G1, G12) -> np.ndarray:
        """M_i with u̇_i = M_i V (3.41), (legs, 3, dof)."""
        return direction_interaction(legs.u_F, legs.length, G1, G12)

    def inverse_kinematic_matrix(self, legs: LegGeometry, G1, G12, X_FB=None) -> np.ndarray:
        """D_inv with q̇ = D_inv V ((3.27), rows (3.30); second actuators (3.34) as below)."""
        rows = actuated_joint_rate_row(legs.u_F, G1, G12)
        if not self.has_second_actuator:
            return rows
        # u = Rot(a, α1) Rot(b, β1) z0 ⇒ u̇ = (a × u) α̇1 + (b × u) β̇1 with (a × u) ⊥ (b × u):
        # α̇1 = (a × u)ᵀ M V / ‖a × u‖² — (4.44)–(4.46) without their missing 1/cos β1.
        R_FB = frame_arrays(X_FB)[0]
        a_cross_u = cross(self.second_axes_B @ transposed(R_FB), legs.u_F)
        M = self.direction_interaction_matrices(legs, G1, G12)
        second = (a_cross_u[..., None, :] @ M)[..., 0, :] / dot(a_cross_u, a_cross_u)[..., None]
        return np.stack([rows, second], axis=-2).reshape(*rows.shape[:-2], -1, self.dof)

    def singularity_factors(self, legs: LegGeometry, G1, G12, X_FB=None):
        """The two factors of D_inv (3.27)–(3.30) whose degeneracies are the robot's own
        singularities: per actuator, how much it moves its leg — |u_iᵀ G_1i|/‖G_1i‖, and
        ‖a_i × u_i‖ for a second actuator (Type 1, serial, at 0) — and the rows whose null space
        is the platform's motion with every actuator locked, u_iᵀ G^1_2i, and
        (a_i × u_i)ᵀ G^1_2i/‖a_i × u_i‖ for a second actuator (Type 2, parallel, where they lose
        rank). D_inv is these rows times a block-diagonal matrix, one block per leg."""
        u = legs.u_F
        moves = np.abs(dot(u, G1)) / norm(G1)
        rows = (u[..., None, :] @ G12)[..., 0, :]
        if not self.has_second_actuator:
            return moves, rows
        R_FB = frame_arrays(X_FB)[0]
        a_cross_u = cross(self.second_axes_B @ transposed(R_FB), u)
        second_moves = norm(a_cross_u)
        second_rows = (a_cross_u[..., None, :] @ G12)[..., 0, :] / second_moves[..., None]
        moves = np.stack([moves, second_moves], axis=-1).reshape(*moves.shape[:-1], -1)
        rows = np.stack([rows, second_rows], axis=-2).reshape(*rows.shape[:-2], -1, self.dof)
        return moves, rows

    def kinematics(self, x, X_FB: RigidTransform | None = None, p_FR=None) -> Kinematics:
        """The kinematics at the coordinates x, in F, twist at R (default E)."""
        joints = self.joint_kinematics(x, X_FB, p_FR)
        M = self.direction_interaction_matrices(joints.legs, joints.G1, joints.G12)
        return dc.replace(joints, M=M)

    def joint_kinematics(self, x, X_FB: RigidTransform | None = None, p_FR=None) -> Kinematics:
        """:meth:`kinematics` without the direction interaction M (None): what the plant
        needs."""
        legs, q = self._legs_and_joints(x, X_FB)
        if p_FR is None:
            R_FB, p_FB = frame_arrays(X_FB)
            p_FR = (matvec(R_FB, np.asarray(x)[..., :3]) + p_FB)[..., None, :]
        G1 = self.actuated_joint_columns(legs, q, X_FB)
        G12 = self.point_velocity_matrices(legs, p_FR, X_FB, x)
        D_inv = self.inverse_kinematic_matrix(legs, G1, G12, X_FB)
        return Kinematics(legs, q, G1, G12, D_inv, M=None)

    def twist_from_coordinate_rates(self, x, X_FB: RigidTransform, p_FR) -> np.ndarray:
        """S (dof, dof) with V = S ẋ: the reduced twist at R, in F, of coordinate rates ẋ."""
        x = np.asarray(x, dtype=float)
        R_FB, p_FB = X_FB.rotation().matrix(), X_FB.translation()
        V_E_B = twist_from_coordinate_rates_matrix(x, self.dof)  # columns: V at E in B
        r_F = R_FB @ x[:3] + p_FB - p_FR  # from R to E, in F
        S = np.zeros((self.dof, self.dof))
        S[:3] = R_FB @ V_E_B[:3]
        if self.dof == 6:
            S[3:] = R_FB @ V_E_B[3:]
            S[:3] -= np.cross(S[3:].T, r_F).T  # v_R = v_E − ω × (E − R)
        elif self.dof == 4:
            S[3] = V_E_B[3]
            S[:3] -= np.outer(np.cross(R_FB[:, 2], r_F), S[3])
        return S

    def kinematics_from_measurements(
        self, q, u_F, X_FB: RigidTransform, p_FR, observed: tuple[int, ...] = ()
    ) -> Kinematics:
        """The kinematics from joint sensors q and measured directions u_F, with this model's
        (estimated) geometry: what the controller and IK blocks evaluate; only the ``observed``
        legs' directions are read when given (legs_from_joints)."""
        legs = self.legs_from_joints(q, u_F, X_FB, observed)
        G1 = self.actuated_joint_columns(legs, q, X_FB)
        G12 = self.point_velocity_matrices(legs, p_FR, X_FB)
        D_inv = self.inverse_kinematic_matrix(legs, G1, G12, X_FB)
        M = self.direction_interaction_matrices(legs, G1, G12)
        return Kinematics(legs, q, G1, G12, D_inv, M)

    def coordinates_from_limbs(self, n_C: np.ndarray, X_CB: RigidTransform) -> np.ndarray:
        """The configuration seen by vision alone ((4.26) generalised): every limb plane is
        tangent to its cylinder, nᵢʲᵀ A2i = −R (3.11), with A2i = p + a_i + offset + f_i(θ) linear
        in the nacelle's unknowns; least squares over all limbs (translating and 4-DOF
        nacelles). n_C: camera-frame limb normals (legs, 2, 3)."""
        R_CB, p_CB = frame_arrays(X_CB)
        m_B = row_times(n_C, R_CB)  # (R_CBᵀ n)ᵀ, the plane normals in B
        extra = self.nacelle.limb_constraint_rows(m_B)
        samples = n_C.shape[:-3]
        A = np.concatenate([m_B, extra], axis=-1).reshape(*samples, -1, 3 + extra.shape[-1])
        known = self.nacelle.platform_points + self.bar_offsets_B
        distances = dot(n_C, p_CB[..., None, None, :])
        b = -self.leg_radius - distances - (m_B * known[..., None, :]).sum(-1)
        unknowns = least_squares_solution(A, b.reshape(*samples, -1))
        return self.nacelle.coordinates_from_linear_unknowns(unknowns[..., :3], unknowns[..., 3:])

    def kinematics_from_pose(self, x_hat, X_FB: RigidTransform, p_FR, q=None) -> Kinematics:
        """The kinematics at a pose measured by vision (the pose law's IK).

        With joint sensors q (2.40): A1i from q, A2i from the pose, u_i = (A2i − A1i)/L with the
        measured length. Without (2.43): everything from the pose, u_i normalised.
        """
        x_hat = np.asarray(x_hat)
        if q is None:
            legs, q = self._legs_and_joints(x_hat, X_FB)
        else:
            q0 = self.main_joints(np.asarray(q))
            R_FB, p_FB = frame_arrays(X_FB)
            p_FA1 = _in_frame(self.arm_ends_B(q0), R_FB, p_FB)
            p_FA2 = _in_frame(self._nacelle_points_B(x_hat) + self.bar_offsets_B, R_FB, p_FB)
            length = q0 if self.actuator_kind == "leg_length" else self.lengths + 0.0 * q0
            legs = LegGeometry(p_FA1, p_FA2, (p_FA2 - p_FA1) / length[..., None], length)
        G1 = self.actuated_joint_columns(legs, q, X_FB)
        G12 = self.point_velocity_matrices(legs, p_FR, X_FB, x_hat)
        D_inv = self.inverse_kinematic_matrix(legs, G1, G12, X_FB)
        M = self.direction_interaction_matrices(legs, G1, G12)
        return Kinematics(legs, q, G1, G12, D_inv, M)

    # Checks and forward kinematics ---------------------------------------------------------------
    def joint_limit_violations(self, q) -> list[str]:
        """One message per joint of q (float) outside its range; empty when all are inside."""
        q = np.asarray(q, dtype=float)
        problems = []
        checks = [(self.main_joints(q), self.ranges, "joint")]
        if self.has_second_actuator:
            checks.append((q[1::2], self.second_ranges, "second joint"))
        for values, ranges, name in checks:
            for i, (value, (low, high)) in enumerate(zip(values, ranges, strict=True)):
                if not low <= value <= high:
                    problems.append(f"leg {i + 1}: {name} {value:.4f} outside [{low}, {high}]")
        return problems

    def joints_in_range(self, q) -> np.ndarray:
        """Whether every joint of q (float, (..., actuators)) is inside its range, per leading
        index."""
        q = np.asarray(q, dtype=float)
        inside = (self.ranges[:, 0] <= self.main_joints(q)) & (
            self.main_joints(q) <= self.ranges[:, 1]
        )
        if self.has_second_actuator:
            second = q[..., 1::2]
            inside &= (self.second_ranges[:, 0] <= second) & (second <= self.second_ranges[:, 1])
        return np.all(inside, axis=-1)

    def check_reachable(self, x, what: str = "pose") -> None:
        """Raise :class:`UnreachablePoseError` when a joint is outside its range (float x)."""
        x = np.asarray(x, dtype=float)
        try:
            q = self.joint_positions(x)
        except UnreachablePoseError as error:
            raise UnreachablePoseError(f"{what} {np.round(x, 6).tolist()}: {error}") from None
        problems = self.joint_limit_violations(q)
        if problems:
            raise UnreachablePoseError(
                f"{what} {np.round(x, 6).tolist()} is unreachable: {'; '.join(problems)}"
            )

    def check_regular(self, x, what: str = "pose") -> None:
        """Raise :class:`SingularConfigurationError` where D_inv is (nearly) singular."""
        cond = condition_number(self.joint_kinematics(np.asarray(x, dtype=float)).D_inv)
        if cond > SINGULAR_CONDITION_NUMBER:
            raise SingularConfigurationError(
                f"{what} {np.round(np.asarray(x, dtype=float), 6).tolist()} is a singular "
                f"configuration: cond(D_inv) = {cond:.3g} > {SINGULAR_CONDITION_NUMBER:.0e}"
            )

    def forward_kinematics(
        self, q, x_guess, tolerance: float = 1e-12, max_iterations: int = 50
    ) -> np.ndarray:
        """Coordinates x with joint values q, by Newton's method on the inverse model from a
        guess (float). The Jacobian of q(x) is D_inv(at E, in B) · W(x) (pose.py)."""
        q = np.asarray(q, dtype=float)
        problems = self.joint_limit_violations(q)
        if problems:
            raise UnreachablePoseError(f"joint values outside their ranges: {'; '.join(problems)}")
        x = np.asarray(x_guess, dtype=float).copy()
        for _ in range(max_iterations):
            try:
                residual = self.joint_positions(x) - q
            except UnreachablePoseError:
                break
            if np.max(np.abs(residual)) < tolerance:
                return x
            J = self.joint_kinematics(x).D_inv @ twist_from_coordinate_rates_matrix(x, self.dof)
            if condition_number(J) > SINGULAR_CONDITION_NUMBER:
                raise SingularConfigurationError(
                    f"forward kinematics met a singular configuration at {np.round(x, 6).tolist()}"
                )
            x = x - np.linalg.solve(J, residual)
            if np.linalg.norm(x[:3] - np.asarray(x_guess)[:3]) > 10.0:
                break  # Newton left the workspace: no pose near the guess has these joints
        raise UnreachablePoseError(
            f"forward kinematics did not converge to joint values {np.round(q, 6).tolist()}"
        )
