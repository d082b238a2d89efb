"""The visual servo law V = −λ L̂⁺ e on the leg features (thesis (3.59), (3.73))."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.features.tasks import AdaptiveGain, Measurements
from drake_servo.math.scalar import condition_number, left_pseudo_inverse, values_of
from drake_servo.robots.model import SINGULAR_CONDITION_NUMBER
from drake_servo.systems import SCALARS, declare_cached_value
from drake_servo.systems.estimation import ESTIMATED_KINEMATICS_PORT, measurements_from_ports

# The controller's twist: the platform's reduced twist V (6 DOF: [v; ω], 4 DOF: [v; ω_z] with ω_z
# about the base z axis, 3 DOF: v), measured in B (= C, the camera is fixed), v and ω expressed in
# C, v of the platform point that coincides with the camera's optical centre Co (ᶜτ_c of (4.7)).
TWIST_PORT = "platform_twist_at_Co_in_C"


@TemplateSystem.define("ServoController_", T_list=SCALARS)
def ServoController_(T):
    class Impl(LeafSystem_[T]):
        """V = −λ L̂⁺ e for a task (features.tasks): the leg-limb law (3.73) with a LimbTask,
        the leg-direction law (3.59) with a DirectionTask, the 3D pose law (2.24) with a PoseTask.

        MEASURES the image limbs ⁱᵐnᵢʲ and leg directions ᶜuᵢ (extraction block). L̂ is evaluated
        at the ESTIMATED kinematics of the ``estimation`` block (systems.estimation): with joint
        sensors Â1i = A1i(q) from the geometry, Â2i = Â1i + L ûᵢ ((4.23)), the nacelle's
        internal configuration fitted to the Â2i.

        Inputs ``limbs`` (legs × 2 × 3), ``leg_directions_C`` (legs × 3), ``target_pose_C`` (the
        measured target pose), ``estimated_kinematics`` (the estimation block's output),
        ``leg_validity`` (1 where a leg's features are valid) and, optionally,
        ``target_validity`` (1 when the target's pose was measured; unconnected: always).
        Outputs ``platform_twist_at_Co_in_C`` V (see TWIST_PORT), ``servo_status`` (1, or 0 when
        it stopped the robot) and ``feature_error`` e.

        Lost features: the rows of legs whose features are invalid are left out of L̂ and e; if
        the remaining ones no longer determine the twist, or the pose law's target is not seen,
        V = 0 (the robot stops) and ``stop_reason`` says why.

        Args:
            model: the ParallelRobotModel with the ESTIMATED geometry.
            task: the task, with its desired features (and the estimated intrinsics K̂).
            gain: λ, 1/s: a number or an AdaptiveGain λ(‖e‖).
        """

        def _construct(self, model, task, gain, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.model = model
            self.task = task
            self.gain = gain if isinstance(gain, AdaptiveGain) else AdaptiveGain.constant(gain)
            n = model.leg_count
            self._limbs = self.DeclareVectorInputPort("limbs", 3 * LIMBS_PER_LEG * n)
            self._u = self.DeclareVectorInputPort("leg_directions_C", 3 * n)
            self._target = self.DeclareVectorInputPort("target_pose_C", 12)
            self._kinematics = self.DeclareAbstractInputPort(
                ESTIMATED_KINEMATICS_PORT, Value[object]()
            )
            self._validity = self.DeclareVectorInputPort("leg_validity", n)
            self._target_validity = self.DeclareVectorInputPort("target_validity", 1)
            tickets = {
                self._target_validity.ticket(),
                self._limbs.ticket(),
                self._u.ticket(),
                self._target.ticket(),
                self._kinematics.ticket(),
                self._validity.ticket(),
            }
            # (valid rows, L̂ on them, why they do not determine the twist): once per input.
            self._valid = declare_cached_value(
                self,
                "interaction matrix of the valid features",
                self._evaluate_valid_interaction,
                tickets,
            )
            valid_ticket = {self._valid.ticket()}
            self.DeclareVectorOutputPort(
                TWIST_PORT, model.dof, self._calc_twist, prerequisites_of_calc=valid_ticket
            )
            self.DeclareVectorOutputPort(
                "servo_status", 1, self._calc_status, prerequisites_of_calc=valid_ticket
            )
            self.DeclareVectorOutputPort(
                "feature_error",
                task.error_size,
                self._calc_error,
                prerequisites_of_calc={
                    self._limbs.ticket(),
                    self._u.ticket(),
                    self._target.ticket(),
                },
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.model, other.task, other.gain, converter=converter)

        def _measurements(self, context) -> Measurements:
            return measurements_from_ports(
                self._limbs.Eval(context),
                self._u.Eval(context),
                self._target.Eval(context),
                self.model.leg_count,
            )

        def interaction_matrix(self, context) -> np.ndarray:
            """L̂ (ė = L̂ V) at the current measurements."""
            legs, _, G12, _, M = self._kinematics.Eval(context)
            return self.task.interaction(self._measurements(context), legs, G12, M)

        def _valid_rows(self, context) -> np.ndarray:
            """The rows of L and e that come from legs whose features are valid."""
            valid = values_of(self._validity.Eval(context)) > 0.5
            per_leg = self.task.rows_per_leg
            if per_leg == 0:
                return np.ones(self.task.error_size, dtype=bool)
            return np.repeat(valid, per_leg)

        def _valid_interaction(self, context):
            """(rows of the valid legs, L̂ on them, '' or why they do not determine the twist)."""
            return self._valid.Eval(context)

        def _evaluate_valid_interaction(self, context):
            rows = self._valid_rows(context)
            L = self.interaction_matrix(context)[rows]
            if self.task.name == "pose" and not self._target_seen(context):
                return rows, L, "the target is not fully seen: its pose is not measured"
            validity = values_of(self._validity.Eval(context))
            lost = [i + 1 for i, v in enumerate(validity) if v < 0.5]
            if L.shape[0] < self.model.dof:
                return rows, L, f"features of legs {lost} lost: too few left"
            cond = condition_number(L)
            if cond > SINGULAR_CONDITION_NUMBER:
                because = f" (features of legs {lost} lost)" if lost else ""
                return (
                    rows,
                    L,
                    (
                        f"the {self.task.name} interaction matrix is rank-deficient{because}, "
                        f"cond = {cond:.3g}: the features do not determine the platform twist"
                    ),
                )
            return rows, L, ""

        def _target_seen(self, context) -> bool:
            port = self._target_validity
            return not port.HasValue(context) or values_of(port.Eval(context))[0] > 0.5

        def _calc_twist(self, context, output):
            rows, L, reason = self._valid_interaction(context)
            if reason:  # stop the robot; the ``servo_status`` output says why
                output.SetFromVector(np.zeros(self.model.dof))
                return
            error = self.task.error(self._measurements(context))[rows]
            output.SetFromVector(-self.gain(error) * (left_pseudo_inverse(L) @ error))

        def _calc_status(self, context, output):
            output.SetFromVector([0.0 if self.stop_reason(context) else 1.0])

        def stop_reason(self, context) -> str:
            """Why the controller stopped the robot ('' when it did not)."""
            return self._valid_interaction(context)[2]

        def _calc_error(self, context, output):
            output.SetFromVector(self.task.error(self._measurements(context)))

    return Impl


ServoController = ServoController_[None]
