"""The dynamic plant: the MultibodyPlant robot behind velocity-controlled joints, with the
kinematic plant's ports (systems.plant.KinematicPlant), so the servo loop swaps one block."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import MatrixGain

from drake_servo.dynamics.multibody import DynamicsError, robot_multibody
from drake_servo.robots.model import ParallelRobotModel


class JointVelocityReference(LeafSystem):
    """The integral state of the joints' velocity loops: q_d[n+1] = q_d[n] + h q̇*[n], every
    time step h of the MultibodyPlant. Output ``desired_state`` [q_d; q̇*] feeds the plant's
    implicit PD actuators, whose −Kp(q − q_d) − Kd(q̇ − q̇*) is then the PI velocity loop
    Kd(q̇* − q̇) + Kp ∫(q̇* − q̇) dt (dynamics.multibody._joint_gains).

    The drives take set-points of at most their velocity limits: a command beyond one is scaled
    down with all the others, q̇* ← s q̇*, s = min(1, minᵢ limitᵢ / |q̇*ᵢ|). This is ours: it
    keeps the direction of the commanded motion, which clipping each joint alone would not.

    The friction brakes (dynamics.multibody.BRAKE_DAMPING) follow the drives in the plant's
    desired state, with desired velocity 0.

    Args:
        initial: q_d at t = 0: the joints plus the offsets that hold the robot at rest (the
            loops in their steady state, RobotMultibody.holding_efforts / Kp).
        time_step: h, s.
        brakes: the number of friction brakes.
        velocity_limits: each drive's largest set-point (inf: none).
    """

    def __init__(
        self,
        initial: np.ndarray,
        time_step: float,
        brakes: int = 0,
        velocity_limits: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        n = len(initial)
        self._limits = np.full(n, np.inf) if velocity_limits is None else velocity_limits
        self._brakes = np.zeros(brakes)
        self._command = self.DeclareVectorInputPort("actuated_joint_velocities", n)
        state = self.DeclareDiscreteState(BasicVector(np.asarray(initial, dtype=float)))
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._integrate)
        self._time_step = time_step
        self._state = state
        self.DeclareVectorOutputPort(
            "desired_state",
            2 * (n + brakes),
            self._desired_state,
            prerequisites_of_calc={self.xd_ticket(), self._command.ticket()},
        )

    def set_point(self, context) -> np.ndarray:
        """The drives' velocity set-points: the command within the velocity limits."""
        command = self._command.Eval(context)
        ratio = np.abs(command) / self._limits
        largest = ratio.max(initial=0.0)
        return command / largest if largest > 1.0 else command

    def _integrate(self, context, discrete_state) -> None:
        q_d = context.get_discrete_state(self._state).get_value()
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            q_d + self._time_step * self.set_point(context)
        )

    def _desired_state(self, context, output) -> None:
        q_d = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(
            np.concatenate([q_d, self._brakes, self.set_point(context), self._brakes])
        )


class StribeckRelief(LeafSystem):
    """The fall of a joint's friction from its breakaway F_s (held by its brake,
    dynamics.multibody.add_joint_friction) to the Coulomb level F_c as it slides: the
    generalized force (F_s − F_c) sign(q̇) (1 − exp(−(q̇/v_s)²)) on each joint, from the plant's
    state (explicit: one step behind; the factor's slope is 0 at rest and at most
    0.86 (F_s − F_c)/v_s).

    Args:
        plant: the MultibodyPlant.
        joints: (joint, FrictionDescription) pairs; those with F_s > F_c get the force.
    """

    def __init__(self, plant, joints) -> None:
        super().__init__()
        self._nv, self._nq = plant.num_velocities(), plant.num_positions()
        falling = [(joint, f) for joint, f in joints if f is not None and f.static > f.coulomb]
        self.velocity_indices = np.array([joint.velocity_start() for joint, _ in falling], int)
        self._drop = np.array([f.static - f.coulomb for _, f in falling])
        self._scale = np.array([f.stribeck_velocity for _, f in falling])
        self._state = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self.DeclareVectorOutputPort("generalized_force", self._nv, self._force)

    def _force(self, context, output) -> None:
        v = self._state.Eval(context)[self._nq + self.velocity_indices]
        force = np.zeros(self._nv)
        force[self.velocity_indices] = (
            self._drop * np.sign(v) * -np.expm1(-((v / self._scale) ** 2))
        )
        output.SetFromVector(force)


def _selection(indices: np.ndarray, size: int) -> np.ndarray:
    D = np.zeros((len(indices), size))
    D[np.arange(len(indices)), indices] = 1.0
    return D


class DynamicPlant(Diagram):
    """The robot as a Diagram of its MultibodyPlant (``multibody``, discrete, SAP), the joints'
    velocity loops (``joint_velocity_loops``) and read-outs, with the KinematicPlant's ports:
    input ``actuated_joint_velocities`` q̇*, outputs ``platform_pose`` x (the nacelle joints'
    positions) and ``joint_positions`` q, and ``drive_efforts`` (the drives' forces or torques,
    in q's order, of the plant's last step: 0 before the first). It starts at rest at
    ``initial_pose`` with the loops holding it against gravity (in their steady state). With
    ``friction``, the actuated joints have the robot file's friction (RobotMultibody.frictions,
    ``stribeck_relief``).

    Attributes: ``robot`` (dynamics.multibody.RobotMultibody), ``model``.
    """

    def __init__(self, model: ParallelRobotModel, initial_pose, friction: bool = True) -> None:
        super().__init__()
        initial_pose = np.asarray(initial_pose, dtype=float)
        if initial_pose.ndim != 1:
            raise DynamicsError("the dynamic plant runs one robot, not a batch of samples")
        self.model = model
        self.robot = robot = robot_multibody(model, model.dynamics, friction=friction)
        plant = robot.plant
        context = plant.CreateDefaultContext()
        robot.set_pose(context, initial_pose)
        plant.SetDefaultPositions(plant.GetPositions(context))
        # The integrals hold the robot at rest; a drive without one (Ki = 0: a P velocity loop,
        # only in studies, robot files require Ki > 0) leaves that to friction.
        integral_gains = np.array([loop.integral_gain for loop in robot.joint_loops])
        holding = robot.holding_efforts(context)
        offsets = np.divide(
            holding, integral_gains, out=np.zeros_like(holding), where=integral_gains > 0
        )
        q_d = robot.joint_positions(context) + offsets

        builder = DiagramBuilder()
        builder.AddNamedSystem("multibody", plant)
        reference = builder.AddNamedSystem(
            "joint_velocity_loops",
            JointVelocityReference(
                q_d,
                plant.time_step(),
                len(robot.brakes),
                np.array([loop.velocity_limit for loop in robot.joint_loops]),
            ),
        )
        # (robot.frictions is empty without friction)
        relief = StribeckRelief(plant, list(zip(robot.actuated, robot.frictions, strict=False)))
        if relief.velocity_indices.size:  # a joint whose friction falls as it slides
            builder.AddNamedSystem("stribeck_relief", relief)
            builder.Connect(plant.get_state_output_port(), relief.GetInputPort("state"))
            builder.Connect(
                relief.GetOutputPort("generalized_force"),
                plant.get_applied_generalized_force_input_port(),
            )
        builder.Connect(
            reference.GetOutputPort("desired_state"),
            plant.get_desired_state_input_port(robot.instance),
        )
        size = plant.num_positions() + plant.num_velocities()
        for name, indices in (
            ("platform_pose", robot.pose_position_indices()),
            ("joint_positions", robot.actuated_position_indices()),
        ):
            gain = builder.AddNamedSystem(name, MatrixGain(_selection(indices, size)))
            builder.Connect(plant.get_state_output_port(), gain.get_input_port())
            builder.ExportOutput(gain.get_output_port(), name)
        # The drives' efforts (the first actuators; the brakes come after them).
        drives = builder.AddNamedSystem(
            "drive_efforts",
            MatrixGain(np.eye(len(robot.actuated), plant.num_actuated_dofs())),
        )
        builder.Connect(plant.get_net_actuation_output_port(), drives.get_input_port())
        builder.ExportOutput(drives.get_output_port(), "drive_efforts")
        builder.ExportInput(
            reference.GetInputPort("actuated_joint_velocities"), "actuated_joint_velocities"
        )
        builder.BuildInto(self)
        self.set_name("dynamic_plant")
