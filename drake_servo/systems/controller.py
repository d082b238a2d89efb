"""The visual servo law V = −λ L̂⁺ e on the leg features (thesis (3.59), (3.73))."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_servo.features.tasks import AdaptiveGain, Measurements
from drake_servo.math.scalar import (
    condition_numbers,
    ill_conditioned,
    least_squares_solution,
    values_of,
)
from drake_servo.robots.model import SINGULAR_CONDITION_NUMBER
from drake_servo.systems import declare_cached_value, sample_axes, template_system
from drake_servo.systems.estimation import (
    ESTIMATED_KINEMATICS_PORT,
    declare_measurement_ports,
    kinematics_model_value,
    measurements_from_ports,
)

# The controller's twist: the platform's reduced twist V (6 DOF: [v; ω], 4 DOF: [v; ω_z] with ω_z
# about the base z axis, 3 DOF: v), measured in B (= C, the camera is fixed), v and ω expressed in
# C, v of the platform point that coincides with the camera's optical centre Co (ᶜτ_c of (4.7)).
TWIST_PORT = "platform_twist_at_Co_in_C"


@template_system("ServoController_", __name__)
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
        V = 0 (the robot stops) and ``stop_reason`` says why. Legs the law does not observe
        (``observed``) are left out the same way, always, and their rows of e are 0.

        Args:
            model: the ParallelRobotModel with the ESTIMATED geometry.
            task: the task, with its desired features (and the estimated intrinsics K̂).
            gain: λ, 1/s: a number or an AdaptiveGain λ(‖e‖).
            samples: for a batch of independent loops (float only, stacked_setup), their
                number: the task then holds one K̂ per sample and every port all samples.
            observed: (legs,) booleans, the legs the law observes; None: every leg.
        """

        def _construct(self, model, task, gain, samples=None, observed=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.model = model
            self.observed = (
                np.ones(model.leg_count, dtype=bool) if observed is None else np.asarray(observed)
            )
            self.task = task
            self.gain = gain if isinstance(gain, AdaptiveGain) else AdaptiveGain.constant(gain)
            self.batch_size = samples
            self.samples = sample_axes(samples)
            count = samples or 1
            n = model.leg_count
            # The row weights when every leg's features are valid (shared, read-only).
            self._all_rows = np.ones((*self.samples, task.error_size))
            self._all_rows.flags.writeable = False
            self._count = count
            self._limbs, self._u, self._target = declare_measurement_ports(self, n, samples)
            self._kinematics = self.DeclareAbstractInputPort(
                ESTIMATED_KINEMATICS_PORT, kinematics_model_value()
            )
            self._validity = self.DeclareVectorInputPort("leg_validity", count * n)
            self._target_validity = self.DeclareVectorInputPort("target_validity", 1)
            tickets = {
                self._target_validity.ticket(),
                self._limbs.ticket(),
                self._u.ticket(),
                self._target.ticket(),
                self._kinematics.ticket(),
                self._validity.ticket(),
            }
            # (row weights, L̂ on the valid rows, why they do not determine the twist, per
            # sample): once per input.
            self._valid = declare_cached_value(
                self,
                "interaction matrix of the valid features",
                self._evaluate_valid_interaction,
                tickets,
            )
            valid_ticket = {self._valid.ticket()}
            self.DeclareVectorOutputPort(
                TWIST_PORT, count * model.dof, self._calc_twist, prerequisites_of_calc=valid_ticket
            )
            self.DeclareVectorOutputPort(
                "servo_status", count, self._calc_status, prerequisites_of_calc=valid_ticket
            )
            self.DeclareVectorOutputPort(
                "feature_error",
                count * task.error_size,
                self._calc_error,
                prerequisites_of_calc={
                    self._limbs.ticket(),
                    self._u.ticket(),
                    self._target.ticket(),
                },
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self,
                other.model,
                other.task,
                other.gain,
                other.batch_size,
                other.observed,
                converter=converter,
            )

        def _measurements(self, context) -> Measurements:
            return measurements_from_ports(
                context,
                (self._limbs, self._u, self._target),
                self.task.reads,
                self.model.leg_count,
                self.samples,
            )

        def interaction_matrix(self, context) -> np.ndarray:
            """L̂ (ė = L̂ V) at the current measurements ((samples, rows, dof) for a batch)."""
            kinematics = self._kinematics.Eval(context)
            return self.task.interaction(self._measurements(context), kinematics)

        def _leg_validity(self, context) -> np.ndarray:
            validity = values_of(self._validity.Eval(context))
            return (validity.reshape(*self.samples, self.model.leg_count) > 0.5) & self.observed

        def _row_weights(self, valid: np.ndarray) -> np.ndarray:
            """1 for the rows of L and e that come from legs whose features are ``valid``, else
            0."""
            per_leg = self.task.rows_per_leg
            if per_leg == 0:
                return np.ones((*self.samples, self.task.error_size))
            return np.repeat(valid, per_leg, axis=-1).astype(float)

        def _valid_interaction(self, context):
            """(row weights, L̂ with the rows of invalid legs zeroed, and per sample '' or why
            the valid rows do not determine the twist)."""
            return self._valid.Eval(context)

        def _evaluate_valid_interaction(self, context):
            # Zeroed rows leave (L̂ᵀL̂)⁻¹L̂ᵀ e and the singular values of the valid rows unchanged.
            valid = self._leg_validity(context)
            every_row = valid.all()
            weights = self._all_rows if every_row else self._row_weights(valid)
            L = self.interaction_matrix(context)
            if not every_row:
                L = L * weights[..., None]
            if self.task.name == "pose" and not self._target_seen(context):
                reason = "the target is not fully seen: its pose is not measured"
                return weights, L, [reason] * int(np.prod(self.samples))
            too_few = weights.sum(axis=-1) < self.model.dof
            singular = ill_conditioned(L, SINGULAR_CONDITION_NUMBER)
            if not too_few.any() and not singular.any():
                return weights, L, [""] * self._count
            cond = condition_numbers(L)
            reasons = np.full(self.samples, "", dtype=object)
            for sample in np.ndindex(self.samples):
                if not too_few[sample] and not singular[sample]:
                    continue
                lost = [int(i) + 1 for i in np.flatnonzero(self.observed & ~valid[sample])]
                if too_few[sample]:
                    reasons[sample] = f"features of legs {lost} lost: too few left"
                else:
                    because = f" (features of legs {lost} lost)" if lost else ""
                    reasons[sample] = (
                        f"the {self.task.name} interaction matrix is rank-deficient{because}, "
                        f"cond = {cond[sample]:.3g}: the features do not determine the platform "
                        "twist"
                    )
            return weights, L, list(reasons.reshape(-1))

        def _target_seen(self, context) -> bool:
            port = self._target_validity
            return not port.HasValue(context) or values_of(port.Eval(context))[0] > 0.5

        def _calc_twist(self, context, output):
            weights, L, reasons = self._valid_interaction(context)
            error = self.task.error(self._measurements(context))
            if weights is not self._all_rows:
                error = error * weights
            if not self.samples:  # stop the robot on a reason; ``servo_status`` says why
                stopped = bool(reasons[0])
                V = np.zeros(self.model.dof)
                if not stopped:
                    V = -self.gain(error) * least_squares_solution(L, error)
            else:
                active = np.array([not reason for reason in reasons]).reshape(self.samples)
                V = np.zeros((*self.samples, self.model.dof))
                L, error = L[active], error[active]
                gain = np.asarray(self.gain(error))[..., None]
                V[active] = -gain * least_squares_solution(L, error)
            output.SetFromVector(V.reshape(-1))

        def _calc_status(self, context, output):
            output.SetFromVector([0.0 if reason else 1.0 for reason in self.stop_reasons(context)])

        def stop_reasons(self, context) -> list[str]:
            """Per sample, why the controller stopped the robot ('' when it did not)."""
            return self._valid_interaction(context)[2]

        def stop_reason(self, context) -> str:
            """Why the controller stopped the robot ('' when it did not; the first sample's for a
            batch)."""
            return self.stop_reasons(context)[0]

        def _calc_error(self, context, output):
            error = self.task.error(self._measurements(context))
            if not self.observed.all():
                error = error * self._row_weights(
                    np.broadcast_to(self.observed, (*self.samples, self.model.leg_count))
                )
            output.SetFromVector(error.reshape(-1))

    return Impl


ServoController = ServoController_[None]
