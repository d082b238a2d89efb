"""Servo tasks: a feature's error against its desired value and its interaction matrix.

As in ViSP's features (vpBasicFeature) a task knows its value, error and interaction matrix and
nothing of the law or the robot: the controller block gives it the measured features and the
Kinematics it evaluated from the (estimated) model (it reads legs, G12, M); it returns the error e
and L with ė = L V, and the controller applies V = −λ L̂⁺ e (3.59, 3.73).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.features.limbs import (
    LIMBS_PER_LEG,
    leg_directions_from_limbs,
    limb_error,
    limb_servo_matrix,
)
from drake_servo.features.pose import (
    target_pose_error,
    target_pose_interaction,
    target_twist_matrix,
)
from drake_servo.math.limb_features import LimbFeatures
from drake_servo.math.rotation import skew
from drake_servo.math.scalar import cross, dot, matvec, value_of
from drake_servo.robots.kinematics import Kinematics


@dc.dataclass(frozen=True)
class Measurements:
    """What the extraction block measured: image limbs (legs, 2, 3), leg directions (legs, 3)
    and the target pose (R_CP, p_CP); None for what the reader does not use (a task's
    ``reads``)."""

    limbs: np.ndarray | None
    directions: np.ndarray | None
    R_CP: np.ndarray | None
    p_CP: np.ndarray | None


@dc.dataclass(frozen=True)
class LimbTask:
    """Leg-limb servo: eᵢʲ = ⁱᵐnᵢʲ × ⁱᵐnᵢʲ* (3.55), ė = N V with N of (3.72); with a unified
    camera's sphere normals, eᵢʲ = ᶜnᵢʲ × ᶜnᵢʲ* and N = −[ᶜnᵢʲ*]× ᶜLᵢʲ (features.limbs)."""

    desired_limbs: np.ndarray  # (legs, 2, 3), or (samples, legs, 2, 3)
    limb_features: LimbFeatures  # the estimated camera's, with the K̂ it believes in

    name = "limbs"
    reads = ("limbs",)
    rows_per_leg = 3 * LIMBS_PER_LEG

    @property
    def error_size(self) -> int:
        return 3 * LIMBS_PER_LEG * self.desired_limbs.shape[-3]

    def error(self, measured: Measurements) -> np.ndarray:
        e = limb_error(measured.limbs, self.desired_limbs)
        return e.reshape(*e.shape[:-3], -1)

    def interaction(self, measured: Measurements, kinematics: Kinematics) -> np.ndarray:
        legs = kinematics.legs
        return limb_servo_matrix(
            measured.limbs,
            self.desired_limbs,
            self.limb_features,
            legs.u_F,
            legs.p_FA2,
            kinematics.G12,
            kinematics.M,
        )


@dc.dataclass(frozen=True)
class DirectionTask:
    """Leg-direction servo: eᵢ = ᶜuᵢ × ᶜuᵢ* (3.54), ė = L V with Lᵢ = −[ᶜuᵢ*]× Mᵢ (3.57–3.58)."""

    desired_directions: np.ndarray  # (legs, 3), or (samples, legs, 3) for a batch

    name = "directions"
    reads = ("directions",)
    rows_per_leg = 3

    @classmethod
    def from_limbs(cls, desired_limbs: np.ndarray, limb_features: LimbFeatures) -> DirectionTask:
        """The directions the extraction block measures from the desired limb features with the
        estimated camera's ``limb_features`` (its K̂)."""
        return cls(leg_directions_from_limbs(desired_limbs, limb_features))

    @property
    def error_size(self) -> int:
        return 3 * self.desired_directions.shape[-2]

    def error(self, measured: Measurements) -> np.ndarray:
        e = cross(measured.directions, self.desired_directions)
        return e.reshape(*e.shape[:-2], -1)

    def interaction(self, measured: Measurements, kinematics: Kinematics) -> np.ndarray:
        L = -skew(self.desired_directions) @ kinematics.M
        return L.reshape(*L.shape[:-3], -1, L.shape[-1])


@dc.dataclass(frozen=True)
class PoseTask:
    """3D pose servo: s = (ᶜp_P* − ᶜp_P, θu) (2.6), ṡ = L_s A V ((2.9)–(2.10) composed with the
    target's twist from V); the controller's V = −λ (L_s A)⁺ s is then u_c = λ s (2.24), a linear
    feedback everywhere (features.pose).

    Args:
        R_CP_desired, p_CP_desired: the target pose taught at the goal.
        R_EP, p_EP: the (estimated) pose of the target on the tool.
        dof: the controlled DOF; z_C: the base z axis in the (estimated) camera frame (one per
            sample for a batch);
        tool_rotation_ratio: κ of 4-DOF nacelles.
    """

    R_CP_desired: np.ndarray
    p_CP_desired: np.ndarray
    R_EP: np.ndarray
    p_EP: np.ndarray
    dof: int
    z_C: np.ndarray
    tool_rotation_ratio: float

    name = "pose"
    reads = ("target_pose",)
    error_size = 6
    rows_per_leg = 0  # the target's error does not come from the legs

    def error(self, measured: Measurements) -> np.ndarray:
        return target_pose_error(measured.R_CP, measured.p_CP, self.R_CP_desired, self.p_CP_desired)

    def interaction(self, measured: Measurements, kinematics: Kinematics) -> np.ndarray:
        R_CE = measured.R_CP @ self.R_EP.T
        p_CE = measured.p_CP - matvec(R_CE, self.p_EP)
        A = target_twist_matrix(
            measured.R_CP, measured.p_CP, p_CE, self.dof, self.z_C, self.tool_rotation_ratio
        )
        return target_pose_interaction(self.error(measured)) @ A


@dc.dataclass(frozen=True)
class AdaptiveGain:
    """λ(‖e‖) = λ∞ + (λ0 − λ∞) exp(−k ‖e‖) (docs/conventions.md §Adaptive gain; the thesis's
    Fig. 2.21 used λ0 = 8, λ∞ = 0.8, k = 200). A constant gain λ is λ0 = λ∞ = λ.

    At e = 0 the gain is λ0 with no derivative: the term (dλ/de) e of the linearization vanishes
    there, and ‖e‖ has none.
    """

    at_zero: float
    at_infinity: float
    slope: float = 0.0

    @classmethod
    def constant(cls, gain: float) -> AdaptiveGain:
        return cls(gain, gain, 0.0)

    def __call__(self, error: np.ndarray):
        """λ of an error (size,), or of each sample's error (S..., size) of a float batch."""
        if self.slope == 0.0:
            return self.at_zero
        squared = dot(error, error)
        if squared.ndim == 0 and value_of(squared) == 0.0:
            return self.at_zero
        return self.at_infinity + (self.at_zero - self.at_infinity) * np.exp(
            -self.slope * np.sqrt(squared)
        )
