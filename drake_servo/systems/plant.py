"""The robot as a kinematic plant: actuated joint velocities in, platform pose out."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_servo.math.pose import coordinate_rates
from drake_servo.math.scalar import (
    condition_numbers,
    ill_conditioned,
    inv,
    is_float_array,
    solve,
)
from drake_servo.robots.model import SINGULAR_CONDITION_NUMBER, SingularConfigurationError
from drake_servo.systems import declare_cached_value, template_system


@template_system("KinematicPlant_", __name__)
def KinematicPlant_(T):
    class Impl(LeafSystem_[T]):
        """A parallel robot whose joints follow their velocity set-points exactly (TRUE geometry).

        State: the platform's minimal coordinates x (6 DOF: x, y, z, roll, pitch, yaw; 4 DOF:
        x, y, z, θ; 3 DOF: x, y, z). Dynamics: V = D_inv(x)⁻¹ q̇ (reduced twist of E at E, in
        B), then ẋ from V (drake_servo.math.pose.coordinate_rates).

        Input ``actuated_joint_velocities`` q̇. Outputs ``platform_pose`` x and
        ``joint_positions`` q (what the joint sensors read).

        Args:
            model: the ParallelRobotModel with the true geometry.
            initial_pose: default x at t = 0; (samples, dof) for a batch of independent robots
                (float only, stacked_setup), every port then holding all samples, sample-major.
        """

        def _construct(self, model, initial_pose, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.model = model
            self.initial_pose = np.asarray(initial_pose, dtype=float)
            self.samples = self.initial_pose.shape[:-1]
            count = int(np.prod(self.samples))
            self.DeclareContinuousState(BasicVector_[T](self.initial_pose.reshape(-1)))
            self._q_dot = self.DeclareVectorInputPort(
                "actuated_joint_velocities", count * model.actuator_count
            )
            # The Kinematics at the state (without M), once for the joints and ẋ.
            self._kinematics = declare_cached_value(
                self,
                "kinematics at the state",
                self._joint_kinematics,
                {self.xc_ticket()},
            )
            self.DeclareVectorOutputPort(
                "platform_pose",
                count * model.dof,
                self._calc_pose,
                prerequisites_of_calc={self.xc_ticket()},
            )
            self.DeclareVectorOutputPort(
                "joint_positions",
                count * model.actuator_count,
                self._calc_joint_positions,
                prerequisites_of_calc={self._kinematics.ticket()},
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.model, other.initial_pose, converter=converter)

        def _pose(self, context):
            x = context.get_continuous_state_vector().CopyToVector()
            return x.reshape(*self.samples, self.model.dof)

        def _joint_kinematics(self, context):
            return self.model.joint_kinematics(self._pose(context))

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = self._pose(context)
            D = self._kinematics.Eval(context).D_inv
            q_dot = self._q_dot.Eval(context).reshape(*self.samples, -1)
            if is_float_array(D):
                if ill_conditioned(D, SINGULAR_CONDITION_NUMBER).any():
                    cond = condition_numbers(D)
                    worst = np.unravel_index(np.argmax(cond), cond.shape)
                    raise SingularConfigurationError(
                        f"the plant reached a singular configuration at t = "
                        f"{context.get_time():.4g} s, pose {np.round(x[worst], 6).tolist()}: "
                        f"cond(D_inv) = {cond[worst]:.3g}",
                        sample=int(np.ravel_multi_index(worst, cond.shape)) if worst else None,
                    )
                twist = solve(D, q_dot)
            else:
                twist = inv(D) @ q_dot
            derivatives.get_mutable_vector().SetFromVector(
                coordinate_rates(x, twist, self.model.dof).reshape(-1)
            )

        def _calc_pose(self, context, output):
            output.SetFromVector(self._pose(context).reshape(-1))

        def _calc_joint_positions(self, context, output):
            output.SetFromVector(self._kinematics.Eval(context).q.reshape(-1))

    return Impl


KinematicPlant = KinematicPlant_[None]
