"""Inverse kinematics block: platform twist to actuated joint velocities (3.27)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_servo.math.scalar import matvec
from drake_servo.systems import sample_axes, template_system
from drake_servo.systems.controller import TWIST_PORT
from drake_servo.systems.estimation import ESTIMATED_KINEMATICS_PORT, kinematics_model_value


@template_system("InverseKinematics_", __name__)
def InverseKinematics_(T):
    class Impl(LeafSystem_[T]):
        """q̇ = D̂_inv V with the ESTIMATED geometry and camera pose, rows (3.30) (and (3.34) for
        second actuators). Three ways to evaluate D̂_inv, as in the thesis:

        - from the legs (leg laws): MEASURED directions ᶜûᵢ (vision) and joint positions q (joint
          sensors), Â1i = A1i(q), Â2i = Â1i + L ûᵢ; for the Gough-Stewart, row i = [ûᵢᵀ,
          (Â2i × ûᵢ)ᵀ] (Tab. 4.1, (4.11); (4.12) with Â1i × ûᵢ = Â2i × ûᵢ);
        - from the target pose (pose law): the pose x̂ MEASURED by vision, with the joint sensors
          (2.40) or without them (2.43);
        - by vision alone (leg laws without joint sensors): the configuration fitted to the limbs
          (§4.2.2.2).

        Inputs ``platform_twist_at_Co_in_C`` V and ``estimated_kinematics`` (the estimation
        block's output, systems.estimation, which evaluates D̂_inv in one of those ways). Output
        ``actuated_joint_velocities`` q̇.

        Args:
            actuator_count: the number of actuated joints.
            dof: the size of the reduced twist V.
            samples: for a batch of independent loops (float only, stacked_setup), their
                number; every port then holds all samples, sample-major.
        """

        def _construct(self, actuator_count, dof, samples=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.actuator_count = actuator_count
            self.dof = dof
            self.batch_size = samples
            self.samples = sample_axes(samples)
            count = samples or 1
            self._twist = self.DeclareVectorInputPort(TWIST_PORT, count * dof)
            self._kinematics = self.DeclareAbstractInputPort(
                ESTIMATED_KINEMATICS_PORT, kinematics_model_value()
            )
            self.DeclareVectorOutputPort(
                "actuated_joint_velocities",
                count * actuator_count,
                self._calc_q_dot,
                prerequisites_of_calc={self._twist.ticket(), self._kinematics.ticket()},
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self, other.actuator_count, other.dof, other.batch_size, converter=converter
            )

        def inverse_kinematic_matrix(self, context) -> np.ndarray:
            """D̂_inv at the current measurements."""
            return self._kinematics.Eval(context).D_inv

        def _calc_q_dot(self, context, output):
            V = self._twist.Eval(context).reshape(*self.samples, self.dof)
            output.SetFromVector(matvec(self.inverse_kinematic_matrix(context), V).reshape(-1))

    return Impl


InverseKinematics = InverseKinematics_[None]
