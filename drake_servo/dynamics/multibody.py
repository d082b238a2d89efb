"""A robot file's robot as a Drake MultibodyPlant: rigid bodies, joints, actuators, closed chains.

The tree (docs/dynamics.md):

- each leg is a chain from the base: the actuated body (a "leg_length" leg's jack cylinder,
  hinged at A1i; a "base_slide" leg's slider on a prismatic joint along axis_B; a
  "base_revolute" leg's arm on a revolute joint about axis_B), a two-revolute hinge at A1i
  (x then y of its frame F, whose z is the leg's direction at the robot file's goal; for the
  Space, x is the motorised axis and z its zero direction, (3.31)–(3.34)) and the observed
  element (the jack's rod on a prismatic joint, whose coordinate is the leg length; or the
  forearm, of length L);
- the nacelle hangs from the base by joints whose coordinates are the robot's: a floating
  joint with x, y, z, roll, pitch, yaw (rigid), three prismatic joints (translating), and for
  the 4-DOF nacelles the rotating element (link or pinion) on a revolute joint about z of the
  translating carrier, with one part per lever λ_i ≠ 0 that a coupler constraint keeps at
  λ_i R_z(θ) y_B (rotating link) or −λ_i θ x_B (rack and pinion) from the carrier;
- a ball constraint closes each leg: the observed element's far end on its nacelle joint.

The parallelograms of the forearms are not modelled bar by bar: the nacelle's joints to the base
keep its orientation instead. They are ideal (they do no work), so the motion of the actuated
joints under given efforts is that of the real mechanism with the same masses (d'Alembert); only
the internal forces differ. A parallelogram's two bars are one body of their total mass.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    JacobianWrtVariable,
    Joint,
    ModelInstanceIndex,
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
    RotationalInertia,
    RpyFloatingJoint,
    SpatialInertia,
)

from drake_servo.errors import InputError
from drake_servo.robots.description import (
    DynamicsDescription,
    FrictionDescription,
    JointLoopDescription,
)
from drake_servo.robots.model import ParallelRobotModel, UnreachablePoseError

Z_AXIS = np.array([0.0, 0.0, 1.0])
# Newton's method of :meth:`RobotMultibody.assemble`: residual norm (m) and iterations.
ASSEMBLY_TOLERANCE = 1e-13
ASSEMBLY_ITERATIONS = 50


class DynamicsError(InputError):
    """A robot that has no dynamic model, or one the MultibodyPlant cannot be built from."""


def _frame_of_direction(z: np.ndarray, x_hint: np.ndarray | None = None) -> np.ndarray:
    """R_WF with z_F = z and x_F = x_hint (⊥ z) or a horizontal axis ⊥ z."""
    z = z / np.linalg.norm(z)
    if x_hint is None:
        x_hint = np.cross(Z_AXIS, z)
        if np.linalg.norm(x_hint) < 1e-6:
            x_hint = np.array([1.0, 0.0, 0.0])
    x = x_hint - (x_hint @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    return RotationMatrix(AngleAxis(angle, np.asarray(axis, dtype=float))).matrix()


def _rod(mass: float, radius: float, length: float, direction=Z_AXIS) -> SpatialInertia:
    """A uniform solid cylinder from the body's origin along ``direction``."""
    unit = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    return SpatialInertia.SolidCylinderWithMassAboutEnd(mass, radius, length, unit)


def _central(mass: float, moments) -> SpatialInertia:
    return SpatialInertia.MakeFromCentralInertia(mass, np.zeros(3), RotationalInertia(*moments))


def _disc_moments(mass: float, radius: float, thickness: float) -> list[float]:
    transverse = mass * (3.0 * radius**2 + thickness**2) / 12.0
    return [transverse, transverse, 0.5 * mass * radius**2]


class PlantElement:
    """A joint, body or frame of a MultibodyPlant, held by its index and looked up in the plant
    at each use (its attributes are the element's). pydrake's element objects keep their plant
    alive through a reference that Python's collector cannot see, so a RobotMultibody holding
    them would keep its plant, and the diagram that owns it (dynamics.plant.DynamicPlant), for
    ever (tests/test_memory.py)."""

    __slots__ = ("_index", "_lookup")

    def __init__(self, plant: MultibodyPlant, element) -> None:
        if isinstance(element, PlantElement):
            element = element.element()
        kind = (
            "joint"
            if isinstance(element, Joint)
            else "body"
            if isinstance(element, RigidBody)
            else "frame"
        )
        self._lookup = getattr(plant, f"get_{kind}")
        self._index = element.index()

    def element(self):
        """The pydrake element itself (to pass to pydrake; do not keep it)."""
        return self._lookup(self._index)

    def __getattr__(self, name: str):
        if name.startswith("_"):  # not the element's (and not yet set while copied)
            raise AttributeError(name)
        return getattr(self.element(), name)

    def __eq__(self, other) -> bool:
        return isinstance(other, PlantElement) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def _key(self) -> tuple:
        return self._lookup.__name__, int(self._index)


@dc.dataclass
class RobotMultibody:
    """The robot's bodies and joints in a MultibodyPlant, and the maps between its state and the
    robot's coordinates x and joints q (ParallelRobotModel).

    Attributes:
        plant: the MultibodyPlant (finalized by :func:`robot_multibody`).
        model: the kinematic model of the same robot file (true geometry).
        instance: the robot's model instance.
        actuated: the actuated joints in the model's order (per leg q0i, then q1i if any).
        joint_loops: their velocity loops (robots.description.JointLoopDescription).
        hinges: per leg, the two revolute joints at A1i (x, then y).
        hinge_frames: per leg, the hinge's frame F on its parent body.
        nacelle_joints: the joints whose positions are the coordinates x, in x's order.
        rpy_joint: a rigid nacelle's floating joint (its positions are x reordered), or None.
        couplers: (joint, of_joint, ratio): joint's position = ratio × of_joint's.
        closures: per leg, (element body, p at its far end, nacelle body, p of the joint).
        frictions: per actuated joint, its FrictionDescription or None ([] without friction).
        brakes: the actuated joints with a friction brake, in their actuators' order (after
            the drives').
    """

    plant: MultibodyPlant
    model: ParallelRobotModel
    instance: ModelInstanceIndex
    actuated: list = dc.field(default_factory=list)
    joint_loops: list = dc.field(default_factory=list)
    hinges: list = dc.field(default_factory=list)
    hinge_frames: list = dc.field(default_factory=list)
    nacelle_joints: list = dc.field(default_factory=list)
    rpy_joint: PlantElement | None = None
    couplers: list = dc.field(default_factory=list)
    closures: list = dc.field(default_factory=list)
    frictions: list = dc.field(default_factory=list)
    brakes: list = dc.field(default_factory=list)

    # Indices into the plant's generalized positions --------------------------------------------
    def actuated_position_indices(self) -> np.ndarray:
        return np.array([joint.position_start() for joint in self.actuated])

    def pose_position_indices(self) -> np.ndarray:
        """Where x lives in the plant's positions (for a rigid nacelle's floating joint, whose
        positions are [roll, pitch, yaw, x, y, z], in x's order)."""
        if self.rpy_joint is not None:
            start = self.rpy_joint.position_start()
            return start + np.array([3, 4, 5, 0, 1, 2])
        return np.array([joint.position_start() for joint in self.nacelle_joints])

    # Maps -----------------------------------------------------------------------------------------
    def pose(self, plant_context) -> np.ndarray:
        """The robot's coordinates x in a plant state."""
        return self.plant.GetPositions(plant_context)[self.pose_position_indices()]

    def joint_positions(self, plant_context) -> np.ndarray:
        """The actuated joints q in a plant state (the joint sensors)."""
        return self.plant.GetPositions(plant_context)[self.actuated_position_indices()]

    def set_pose(self, plant_context, x) -> None:
        """The plant state of the robot at coordinates x, at rest: actuated joints from the
        inverse model, hinge angles from the leg directions, coupled parts from θ."""
        x = np.asarray(x, dtype=float)
        legs, q = self.model.legs(x), self.model.joint_positions(x)
        positions = np.zeros(self.plant.num_positions())
        positions[self.actuated_position_indices()] = q
        positions[self.pose_position_indices()] = x
        self.plant.SetPositions(plant_context, positions)
        self.plant.SetVelocities(plant_context, np.zeros(self.plant.num_velocities()))
        for joint, of_joint, ratio in self.couplers:
            positions[joint.position_start()] = ratio * positions[of_joint.position_start()]
        # The hinge frames hang from the actuated bodies: they are placed now.
        self.plant.SetPositions(plant_context, positions)
        for (first, second), frame, u_B in zip(
            self.hinges, self.hinge_frames, legs.u_F, strict=True
        ):
            R_WF = frame.CalcPoseInWorld(plant_context).rotation().matrix()
            u_F = R_WF.T @ u_B  # = Rx(α) Ry(β) z = [sin β, −sin α cos β, cos α cos β]
            if first not in self.actuated:  # the Space's α is actuated: set from q already
                positions[first.position_start()] = np.arctan2(-u_F[1], u_F[2])
            positions[second.position_start()] = np.arcsin(np.clip(u_F[0], -1.0, 1.0))
        self.plant.SetPositions(plant_context, positions)

    def closure_residuals(self, plant_context) -> np.ndarray:
        """(legs, 3): each observed element's far end minus its nacelle joint, in the base, m."""
        world = self.plant.world_frame()
        return np.array(
            [
                self.plant.CalcPointsPositions(plant_context, a.body_frame(), p_A, world)[:, 0]
                - self.plant.CalcPointsPositions(plant_context, b.body_frame(), p_B, world)[:, 0]
                for a, p_A, b, p_B in self.closures
            ]
        )

    def _constraint_residuals_and_jacobian(self, plant_context, wrt=JacobianWrtVariable.kQDot):
        """The closure and coupler residuals and their Jacobian with respect to q̇ (``wrt``
        kQDot) or v (kV); the couplers' joints have q̇ = v."""
        plant, world = self.plant, self.plant.world_frame()
        rows, residual = [], [self.closure_residuals(plant_context).reshape(-1)]
        for a, p_A, b, p_B in self.closures:
            J = [
                plant.CalcJacobianTranslationalVelocity(
                    plant_context, wrt, body.body_frame(), p, world, world
                )
                for body, p in ((a, p_A), (b, p_B))
            ]
            rows.append(J[0] - J[1])
        q = plant.GetPositions(plant_context)
        columns = (
            plant.num_positions() if wrt == JacobianWrtVariable.kQDot else plant.num_velocities()
        )
        start = "position_start" if wrt == JacobianWrtVariable.kQDot else "velocity_start"
        for joint, of_joint, ratio in self.couplers:
            row = np.zeros((1, columns))
            row[0, getattr(joint, start)()] = 1.0
            row[0, getattr(of_joint, start)()] -= ratio
            rows.append(row)
            residual.append([q[joint.position_start()] - ratio * q[of_joint.position_start()]])
        return np.concatenate(residual), np.vstack(rows)

    def holding_efforts(self, plant_context) -> np.ndarray:
        """The actuator efforts that hold the robot at rest in its state against gravity (the
        static balance B τ + g(q) + J_cᵀ λ = 0 of the closed chains, least squares), N or N·m,
        in the order of :attr:`actuated`."""
        plant = self.plant
        J = self._constraint_residuals_and_jacobian(plant_context, JacobianWrtVariable.kV)[1]
        B = plant.MakeActuationMatrix()[:, : len(self.actuated)]  # the drives, not the brakes
        gravity = plant.CalcGravityGeneralizedForces(plant_context)
        unknowns = np.linalg.lstsq(np.hstack([B, J.T]), -gravity, rcond=None)[0]
        return unknowns[: B.shape[1]]  # B's columns: the actuators, added as :attr:`actuated`

    def _close_positions(self, plant_context) -> bool:
        """Newton's method on the closure and coupler constraints over every position but the
        actuated joints', from the plant state's; True when they hold to ASSEMBLY_TOLERANCE."""
        positions = self.plant.GetPositions(plant_context)
        actuated = self.actuated_position_indices()
        free = np.setdiff1d(np.arange(self.plant.num_positions()), actuated)
        for _ in range(ASSEMBLY_ITERATIONS):
            self.plant.SetPositions(plant_context, positions)
            residual, J = self._constraint_residuals_and_jacobian(plant_context)
            if np.linalg.norm(residual) < ASSEMBLY_TOLERANCE:
                return True
            positions[free] -= np.linalg.lstsq(J[:, free], residual, rcond=None)[0]
        return False

    def close_chains(self, plant_context) -> None:
        """Project a plant state onto its constraints: the positions (:meth:`_close_positions`),
        then the velocities onto the null space of the constraint Jacobian (least-squares
        change)."""
        self._close_positions(plant_context)
        J = self._constraint_residuals_and_jacobian(plant_context, JacobianWrtVariable.kV)[1]
        v = self.plant.GetVelocities(plant_context)
        self.plant.SetVelocities(plant_context, v - np.linalg.pinv(J) @ (J @ v))

    def assemble(self, plant_context, q, x_guess) -> np.ndarray:
        """Close the chains with the actuated joints at q: Newton's method on the closure and
        coupler constraints over every other position, from the robot at ``x_guess``; returns
        the coordinates x (the multibody plant's forward kinematics)."""
        self.set_pose(plant_context, x_guess)
        positions = self.plant.GetPositions(plant_context)
        positions[self.actuated_position_indices()] = q
        self.plant.SetPositions(plant_context, positions)
        if not self._close_positions(plant_context):
            raise UnreachablePoseError(
                f"the multibody model's chains do not close at joints {np.round(q, 6).tolist()}"
            )
        return self.pose(plant_context)


def robot_multibody(
    model: ParallelRobotModel,
    dynamics: DynamicsDescription | None,
    plant: MultibodyPlant | None = None,
    friction: bool = True,
) -> RobotMultibody:
    """Add the robot to ``plant`` (a new discrete MultibodyPlant with ``dynamics.time_step`` when
    None), with the joint friction of ``dynamics`` unless ``friction`` is False, finalize it and
    return the handles. The SAP solver is selected: closure constraints, the actuators' implicit
    velocity loops and the friction brakes need it."""
    if dynamics is None:
        raise DynamicsError(f"the {model.name} robot file has no 'dynamics' section")
    if plant is None:
        plant = MultibodyPlant(dynamics.time_step)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    robot = RobotMultibody(plant, model, plant.AddModelInstance(model.name))
    parts = _add_nacelle(robot, dynamics)
    home_legs, home_q = model.legs(model.home), model.joint_positions(model.home)
    for i in range(model.leg_count):
        _add_leg(robot, dynamics, i, home_legs, home_q, parts[i])
    if friction:
        _add_friction(robot, dynamics)
    plant.Finalize()
    _hold_by_index(robot)
    return robot


def _hold_by_index(robot: RobotMultibody) -> None:
    """Replace the robot's pydrake elements by PlantElement handles (see there why)."""

    def held(element):
        return PlantElement(robot.plant, element)

    robot.actuated = [held(j) for j in robot.actuated]
    robot.hinges = [(held(a), held(b)) for a, b in robot.hinges]
    robot.hinge_frames = [held(f) for f in robot.hinge_frames]
    robot.nacelle_joints = [held(j) for j in robot.nacelle_joints]
    robot.rpy_joint = None if robot.rpy_joint is None else held(robot.rpy_joint)
    robot.couplers = [(held(j), held(of), ratio) for j, of, ratio in robot.couplers]
    robot.closures = [(held(a), p_A, held(b), p_B) for a, p_A, b, p_B in robot.closures]
    robot.brakes = [held(j) for j in robot.brakes]


# Coulomb friction and its breakaway are a brake on the joint: an actuator with Drake's implicit
# PD gains (0, BRAKE_DAMPING), desired velocity 0 and effort limit F_s. SAP solves it with the
# step, so at rest it gives any force up to F_s (the joint creeps by a few µm/s at 0.9 F_s: SAP's
# regularization) and sliding exactly F_s: no regularization velocity to choose, no chattering.
# The fall from F_s to F_c with speed is an explicit generalized force
# (dynamics.plant.StribeckRelief); viscous friction is Drake's joint damping, implicit too.
BRAKE_DAMPING = 1e7


def add_joint_friction(plant: MultibodyPlant, joint, friction: FrictionDescription) -> bool:
    """Give ``joint`` (before Finalize) its viscous friction (joint damping) and, when F_s > 0,
    its brake; True when it got a brake (whose desired velocity must then be set to 0)."""
    joint.set_default_damping(friction.viscous)
    if friction.static <= 0.0:
        return False
    brake = plant.AddJointActuator(f"{joint.name()}_friction", joint, friction.static)
    brake.set_controller_gains(PdControllerGains(p=0.0, d=BRAKE_DAMPING))
    return True


def _add_friction(robot: RobotMultibody, dynamics: DynamicsDescription) -> None:
    per_leg = [dynamics.friction]
    if robot.model.has_second_actuator:
        per_leg.append(dynamics.second_friction)
    robot.frictions = per_leg * robot.model.leg_count
    for joint, friction in zip(robot.actuated, robot.frictions, strict=True):
        if friction is not None and add_joint_friction(robot.plant, joint, friction):
            robot.brakes.append(joint)


def _add_nacelle(robot: RobotMultibody, dynamics: DynamicsDescription) -> list:
    """The nacelle's bodies and joints; per leg, (body, point of its joint in the body)."""
    plant, model = robot.plant, robot.model
    nacelle = model.nacelle
    offsets = model.bar_offsets_B
    body = dynamics.platform
    radius = float(np.max(np.linalg.norm(nacelle.platform_points, axis=1)))
    moments = body.inertia or _disc_moments(body.mass, radius, 2.0 * model.leg_radius)
    if model.dof == 6:
        platform = plant.AddRigidBody("platform", robot.instance, _central(body.mass, moments))
        robot.rpy_joint = plant.AddJoint(
            RpyFloatingJoint("platform_pose", plant.world_frame(), platform.body_frame())
        )
        return [(platform, nacelle.platform_points[i]) for i in range(model.leg_count)]
    levers = np.asarray(nacelle.levers) if model.dof == 4 else np.zeros(model.leg_count)
    distinct = sorted({float(lever) for lever in levers if lever != 0.0})
    carries_legs = bool(np.any(levers == 0.0))
    solids = int(carries_legs) + len(distinct) + (1 if model.dof == 4 else 0)
    share = body.mass / solids
    carrier = _add_translating_carrier(
        robot, share if carries_legs else 0.0, moments if model.dof == 3 else None
    )
    if model.dof == 3:
        return [(carrier, nacelle.platform_points[i] + offsets[i]) for i in range(model.leg_count)]
    spin_moments = body.inertia or _disc_moments(share, max(abs(v) for v in levers), 0.01)
    rotor = plant.AddRigidBody("nacelle_rotor", robot.instance, _central(share, spin_moments))
    spin = plant.AddJoint(
        RevoluteJoint("nacelle_theta", carrier.body_frame(), rotor.body_frame(), Z_AXIS)
    )
    robot.nacelle_joints.append(spin)
    halves = {}
    for lever in distinct:
        half = plant.AddRigidBody(
            f"nacelle_part_{len(halves) + 1}", robot.instance, _central(share, [1e-4] * 3)
        )
        if nacelle.kind == "rotating_link":  # D21 = D24 + λ R_z(θ) y_B, turned back by −θ
            pivot = plant.AddFrame(
                FixedOffsetFrame(
                    f"nacelle_pivot_{len(halves) + 1}",
                    rotor.body_frame(),
                    RigidTransform([0.0, lever, 0.0]),
                )
            )
            joint = plant.AddJoint(
                RevoluteJoint(f"nacelle_part_{len(halves) + 1}", pivot, half.body_frame(), Z_AXIS)
            )
            ratio = -1.0
        else:  # rack and pinion: the part slides by −λ θ along x_B
            joint = plant.AddJoint(
                PrismaticJoint(
                    f"nacelle_part_{len(halves) + 1}",
                    carrier.body_frame(),
                    half.body_frame(),
                    [1.0, 0.0, 0.0],
                )
            )
            ratio = -lever
        robot.couplers.append((joint, spin, ratio))
        plant.AddCouplerConstraint(joint, spin, ratio, 0.0)
        halves[lever] = half
    return [
        (halves.get(float(levers[i]), carrier), nacelle.platform_points[i] + offsets[i])
        for i in range(model.leg_count)
    ]


def _add_translating_carrier(robot: RobotMultibody, mass: float, moments) -> RigidBody:
    """A body at the nacelle's point p on three prismatic joints (x, y, z of the base)."""
    plant = robot.plant
    parent = plant.world_frame()
    for k, name in enumerate("xyz"):
        last = k == 2
        inertia = (
            _central(mass, moments or [1e-4 * max(mass, 1e-6)] * 3)
            if last and mass > 0.0
            else SpatialInertia.Zero()
        )
        child = plant.AddRigidBody(
            "nacelle" if last else f"nacelle_slide_{name}", robot.instance, inertia
        )
        axis = np.eye(3)[k]
        robot.nacelle_joints.append(
            plant.AddJoint(PrismaticJoint(f"nacelle_{name}", parent, child.body_frame(), axis))
        )
        parent = child.body_frame()
    return child


def _joint_gains(loop: JointLoopDescription) -> PdControllerGains:
    """Drake's implicit PD ũ = −Kp(q − q_d) − Kd(q̇ − q̇_d) is the velocity PI when q_d = ∫q̇*:
    its Kp is the PI's integral gain, its Kd the proportional gain."""
    return PdControllerGains(p=loop.integral_gain, d=loop.proportional_gain)


def _add_actuator(robot: RobotMultibody, joint, loop: JointLoopDescription) -> None:
    actuator = robot.plant.AddJointActuator(f"{joint.name()}_drive", joint, loop.effort_limit)
    actuator.set_controller_gains(_joint_gains(loop))
    robot.actuated.append(joint)
    robot.joint_loops.append(loop)


def _add_leg(robot, dynamics: DynamicsDescription, i: int, home_legs, home_q, part) -> None:
    plant, model = robot.plant, robot.model
    radius = model.leg_radius
    world = plant.world_frame()
    leg = f"leg_{i + 1}"
    u_home = home_legs.u_F[i]
    A1_home = home_legs.p_FA1[i]
    actuated = dynamics.actuated_body
    if model.actuator_kind == "leg_length":
        parent, X_parent_A1 = world, RigidTransform(A1_home)
        R_parent_world = np.eye(3)
    elif model.actuator_kind == "base_slide":
        axis = model.axes_B[i]
        anchor = plant.AddFrame(
            FixedOffsetFrame(f"{leg}_rail", world, RigidTransform(model.base_points_B[i]))
        )
        slider = plant.AddRigidBody(
            f"{leg}_slider",
            robot.instance,
            SpatialInertia.SolidSphereWithMass(actuated.mass, radius),
        )
        main = plant.AddJoint(PrismaticJoint(f"{leg}_slide", anchor, slider.body_frame(), axis))
        _add_actuator(robot, main, dynamics.joint_loop)
        parent, X_parent_A1 = slider.body_frame(), RigidTransform(model.bar_offsets_B[i])
        R_parent_world = np.eye(3)
    else:  # base_revolute: the arm turns about axis_B through A0i
        axis, offset = model.axes_B[i], model.bar_offsets_B[i]
        if np.linalg.norm(np.cross(axis, offset)) > 1e-9:
            raise DynamicsError(
                f"leg {i + 1}: a 'base_revolute' leg's bar_offset_B must lie along its motor "
                "axis for the dynamic model (it turns with the arm)"
            )
        anchor = plant.AddFrame(
            FixedOffsetFrame(f"{leg}_motor", world, RigidTransform(model.base_points_B[i]))
        )
        arm_B = model.arm_lengths[i] * model.arm_zero_B[i]
        arm = plant.AddRigidBody(
            f"{leg}_arm", robot.instance, _rod(actuated.mass, radius, model.arm_lengths[i], arm_B)
        )
        main = plant.AddJoint(RevoluteJoint(f"{leg}_motor", anchor, arm.body_frame(), axis))
        _add_actuator(robot, main, dynamics.joint_loop)
        parent, X_parent_A1 = arm.body_frame(), RigidTransform(arm_B + offset)
        R_parent_world = _rotation_about(axis, float(model.main_joints(home_q)[i])).T
    # The hinge at A1i: F's z along the leg at the goal (the Space: x the motorised axis, z its
    # zero direction).
    if model.has_second_actuator:
        R_WF = _frame_of_direction(model.second_zero_B[i], model.second_axes_B[i])
    else:
        R_WF = _frame_of_direction(u_home)
    hinge_frame = plant.AddFrame(
        FixedOffsetFrame(
            f"{leg}_hinge",
            parent,
            RigidTransform(RotationMatrix(R_parent_world @ R_WF), X_parent_A1.translation()),
        )
    )
    yoke = plant.AddRigidBody(f"{leg}_yoke", robot.instance, SpatialInertia.Zero())
    first = plant.AddJoint(
        RevoluteJoint(f"{leg}_hinge_x", hinge_frame, yoke.body_frame(), [1, 0, 0])
    )
    element = dynamics.observed_element
    if model.actuator_kind == "leg_length":
        cylinder_length, rod_length = dynamics.jack_lengths
        cylinder = plant.AddRigidBody(
            f"{leg}_cylinder", robot.instance, _rod(actuated.mass, radius, cylinder_length)
        )
        second = plant.AddJoint(
            RevoluteJoint(f"{leg}_hinge_y", yoke.body_frame(), cylinder.body_frame(), [0, 1, 0])
        )
        # The rod's frame is at its far end A2i, so the prismatic coordinate is the leg length.
        rod = plant.AddRigidBody(
            f"{leg}_rod", robot.instance, _rod(element.mass, 0.7 * radius, rod_length, -Z_AXIS)
        )
        main = plant.AddJoint(
            PrismaticJoint(f"{leg}_length", cylinder.body_frame(), rod.body_frame(), Z_AXIS)
        )
        _add_actuator(robot, main, dynamics.joint_loop)
        if model.has_second_actuator:
            _add_actuator(robot, first, dynamics.second_joint_loop)
        end_body, end_point = rod, np.zeros(3)
    else:
        length = float(model.lengths[i])
        bar = plant.AddRigidBody(
            f"{leg}_forearm", robot.instance, _rod(element.mass, radius, length)
        )
        second = plant.AddJoint(
            RevoluteJoint(f"{leg}_hinge_y", yoke.body_frame(), bar.body_frame(), [0, 1, 0])
        )
        end_body, end_point = bar, length * Z_AXIS
    robot.hinges.append((first, second))
    robot.hinge_frames.append(hinge_frame)
    nacelle_body, nacelle_point = part
    plant.AddBallConstraint(end_body, end_point, nacelle_body, nacelle_point)
    robot.closures.append((end_body, end_point, nacelle_body, np.asarray(nacelle_point)))
