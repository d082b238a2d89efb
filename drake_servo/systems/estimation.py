"""What the controller and IK blocks believe: the kinematics evaluated from measurements.

One function, evaluated once per measurement by the ``estimation`` block for both blocks, so
that they evaluate L̂ and D̂_inv at the same estimated configuration. The variants are the thesis's:

- leg laws with joint sensors (§4.1, §4.2.2.1): A1i from the joints, u_i from vision,
  A2i = A1i + L u_i (4.23);
- leg laws by vision alone (§4.2.2.2): the configuration fitted to the limbs ((4.26) generalised);
- pose law with joint sensors (2.40) or without (2.43): the configuration from the target pose.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_

from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.features.tasks import Measurements
from drake_servo.math.scalar import matvec
from drake_servo.robots.kinematics import Kinematics
from drake_servo.robots.legs import LegGeometry
from drake_servo.robots.model import frame_arrays
from drake_servo.systems import sample_axes, template_system, unowned

# The twist between controller and IK: see controller.TWIST_PORT.
TWIST_ORIGIN_C = np.zeros(3)

# The estimation block's output, read by the controller and the IK blocks: a Kinematics.
ESTIMATED_KINEMATICS_PORT = "estimated_kinematics"


def kinematics_model_value() -> AbstractValue:
    """The model value of the ESTIMATED_KINEMATICS_PORT ports: a Kinematics of no legs (pydrake
    holds a Python object as a ``Value[object]``, so the port's type is not checked beyond
    that)."""
    none = np.empty((0, 3))
    legs = LegGeometry(none, none, none, np.empty(0))
    return AbstractValue.Make(Kinematics(legs, np.empty(0), none, np.empty((0, 3, 0)), none, None))


def declare_measurement_ports(system, leg_count: int, samples: int | None):
    """The input ports ``limbs``, ``leg_directions_C`` and ``target_pose_C`` of a block that
    reads the extraction block's measurements (all samples of a batch)."""
    count = samples or 1
    return (
        system.DeclareVectorInputPort("limbs", count * 3 * LIMBS_PER_LEG * leg_count),
        system.DeclareVectorInputPort("leg_directions_C", count * 3 * leg_count),
        system.DeclareVectorInputPort("target_pose_C", count * 12),
    )


def measurements_from_ports(
    context, ports, reads: tuple[str, ...], leg_count: int, samples: tuple = ()
) -> Measurements:
    """The measurements named in ``reads`` ("limbs", "directions", "target_pose") from the
    extraction block's flattened outputs (sample-major for a batch) on ``ports`` (those of
    :func:`declare_measurement_ports`); the others are None and not evaluated, so that the
    blocks upstream compute only what a law uses."""
    limbs_port, directions_port, target_port = ports
    limbs = directions = R_CP = p_CP = None
    if "limbs" in reads:
        limbs = limbs_port.Eval(context).reshape(*samples, leg_count, LIMBS_PER_LEG, 3)
    if "directions" in reads:
        directions = directions_port.Eval(context).reshape(*samples, leg_count, 3)
    if "target_pose" in reads:
        target_pose = target_port.Eval(context).reshape(*samples, 12)
        R_CP, p_CP = target_pose[..., 3:].reshape(*samples, 3, 3), target_pose[..., :3]
    return Measurements(limbs, directions, R_CP, p_CP)


def estimation_reads(from_target_pose: bool, joint_sensors: bool) -> tuple[str, ...]:
    """The measurements :func:`estimated_kinematics` reads."""
    if from_target_pose:
        return ("target_pose",)
    return ("directions",) if joint_sensors else ("limbs",)


def estimated_kinematics(
    model,
    camera,
    measured: Measurements,
    q,
    from_target_pose: bool,
    joint_sensors: bool,
    observed: tuple[int, ...] = (),
) -> Kinematics:
    """The kinematics in the estimated camera frame, twist at its origin; with joint sensors,
    from the directions of the ``observed`` legs only (0-based; (): every leg)."""
    X_CB = camera.X_CB_arrays
    if from_target_pose:
        R_BC, p_BC = frame_arrays(camera.X_BC)
        x_hat = model.coordinates_from_target_pose(
            R_BC @ measured.R_CP, matvec(R_BC, measured.p_CP) + p_BC
        )
        return model.kinematics_from_pose(x_hat, X_CB, TWIST_ORIGIN_C, q if joint_sensors else None)
    if joint_sensors:
        return model.kinematics_from_measurements(
            q, measured.directions, X_CB, TWIST_ORIGIN_C, observed
        )
    n_C = camera.limb_features.camera_normals(measured.limbs)
    x_hat = model.coordinates_from_limbs(n_C, X_CB)
    return model.kinematics_from_pose(x_hat, X_CB, TWIST_ORIGIN_C)


@template_system("KinematicsEstimation_", __name__)
def KinematicsEstimation_(T):
    class Impl(LeafSystem_[T]):
        """The kinematics the controller and IK believe, evaluated once per measurement for both
        (:func:`estimated_kinematics`), with the ESTIMATED geometry and camera.

        Inputs ``limbs`` (legs × 2 × 3), ``leg_directions_C`` (legs × 3), ``joint_positions``
        and ``target_pose_C`` (12), from the extraction block and the joint sensors. Output
        ``estimated_kinematics``: a Kinematics (robots.kinematics: legs, q, G1, G12, D̂_inv, M)
        in the estimated camera frame, twist at its origin (an abstract value).

        Args:
            model: the ParallelRobotModel with the ESTIMATED geometry.
            camera: the ESTIMATED camera (K̂, X̂_BC).
            from_target_pose: evaluate at the measured target pose (pose law).
            joint_sensors: use the joint sensors, or estimate by vision alone.
            samples: for a batch of independent loops (float only, stacked_setup), their
                number: ``model`` and ``camera`` are then stacked estimates
                (ParallelRobotModel.stacked, CameraStack) and every port holds all samples.
            observed: the legs (0-based) whose directions it reads; (): every leg.
        """

        def _construct(
            self,
            model,
            camera,
            from_target_pose=False,
            joint_sensors=True,
            samples=None,
            observed=(),
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self.model = model
            self.camera = camera
            self.from_target_pose = from_target_pose
            self.joint_sensors = joint_sensors
            self.batch_size = samples
            self.samples = sample_axes(samples)
            self.observed = tuple(observed)
            self._reads = estimation_reads(from_target_pose, joint_sensors)
            self._limbs, self._u, self._target = declare_measurement_ports(
                self, model.leg_count, samples
            )
            self._q = self.DeclareVectorInputPort(
                "joint_positions", (samples or 1) * model.actuator_count
            )
            self.DeclareAbstractOutputPort(
                ESTIMATED_KINEMATICS_PORT,
                kinematics_model_value,
                unowned(self._calc_kinematics),
                prerequisites_of_calc={
                    port.ticket() for port in (self._limbs, self._u, self._q, self._target)
                },
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self,
                other.model,
                other.camera,
                other.from_target_pose,
                other.joint_sensors,
                other.batch_size,
                other.observed,
                converter=converter,
            )

        def _calc_kinematics(self, context, value):
            measured = measurements_from_ports(
                context,
                (self._limbs, self._u, self._target),
                self._reads,
                self.model.leg_count,
                self.samples,
            )
            value.set_value(
                estimated_kinematics(
                    self.model,
                    self.camera,
                    measured,
                    self._q.Eval(context).reshape(*self.samples, -1),
                    self.from_target_pose,
                    self.joint_sensors,
                    self.observed,
                )
            )

    return Impl


KinematicsEstimation = KinematicsEstimation_[None]
