"""The dynamic plant (issue 16): every robot file's MultibodyPlant against the kinematic model,
at rest under gravity, and in the servo loop against the kinematic plant."""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource

from drake_servo.analysis.dynamic_plant import (
    both_plants,
    configurations_about_goal,
    friction_run,
    rest_run,
)
from drake_servo.analysis.dynamic_stability import stability_check
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import (
    AnalyticCameraConfig,
    DynamicPlantConfig,
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    ScenarioError,
    resolve,
)
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.dynamics.multibody import DynamicsError, add_joint_friction, robot_multibody
from drake_servo.dynamics.plant import DynamicPlant, JointVelocityReference, StribeckRelief
from drake_servo.robots.description import (
    FrictionDescription,
    RobotFileError,
    available_robots,
    load_robot_description,
    robot_file_path,
)
from drake_servo.robots.model import ParallelRobotModel

ROBOTS = available_robots()
PAIRS = [
    (r, law)
    for r in ROBOTS
    for law in ("limbs", "directions", "pose")
    if (r, law) != ("i4l", "directions")  # the direction law cannot observe the I4L (§3.5.2)
]
CONFIGURATIONS = 50
FORWARD_KINEMATICS_TOLERANCE = 1e-9  # m and rad (acceptance 1)
CLOSURE_TOLERANCE = 1e-6  # m, along a run (acceptance 1)
DRIFT_TOLERANCE = 1e-4  # m (and rad), at rest for 10 s (acceptance 1)
FOLLOW_TOLERANCE = 1e-3  # m: the dynamic loop's trajectory about the kinematic one (acceptance 2)
FOLLOW_ROTATION_TOLERANCE = np.radians(0.2)  # rad, on the angle coordinates (ours)
LOW_GAIN = 0.5  # 1/s, against joint loops of a few hundred rad/s
FOLLOW_DURATION = 6.0  # s: the error down by e⁻³, most of the motion


def model_of(name: str) -> ParallelRobotModel:
    return ParallelRobotModel(load_robot_description(name))


@pytest.mark.parametrize("name", ROBOTS)
def test_multibody_forward_kinematics_is_the_models(name):
    """The MultibodyPlant, its actuated joints set to q(x) and its chains closed by Newton's
    method from the goal, puts the nacelle at x: its joints, bodies and constraints are the
    kinematic model's robot. The state made from x directly closes every chain."""
    model = model_of(name)
    robot = robot_multibody(model, model.dynamics)
    context = robot.plant.CreateDefaultContext()
    for x in configurations_about_goal(model, CONFIGURATIONS, zlib.crc32(name.encode())):
        robot.set_pose(context, x)
        assert np.abs(robot.closure_residuals(context)).max() < 1e-12
        np.testing.assert_allclose(robot.joint_positions(context), model.joint_positions(x))
        assembled = robot.assemble(context, model.joint_positions(x), model.home)
        np.testing.assert_allclose(assembled, x, atol=FORWARD_KINEMATICS_TOLERANCE, rtol=0)
        np.testing.assert_allclose(
            assembled,
            model.forward_kinematics(model.joint_positions(x), model.home),
            atol=FORWARD_KINEMATICS_TOLERANCE,
            rtol=0,
        )


@pytest.mark.parametrize("name", ROBOTS)
def test_the_constraint_jacobians_are_the_residuals_derivatives(name):
    """The closure and coupler constraints' Jacobians (RobotMultibody, used by the assembly, the
    holding efforts and the projection of perturbed states) against central differences of the
    residuals, at seeded configurations moved off the constraints: with respect to q̇ column
    by column, and with respect to v along random velocities (q̇ = N(q) v)."""
    model = model_of(name)
    robot = robot_multibody(model, model.dynamics)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(zlib.crc32(name.encode()) + 1)
    step = 1e-6
    for x in configurations_about_goal(model, 10, zlib.crc32(name.encode())):
        robot.set_pose(context, x)
        q = plant.GetPositions(context) + 0.01 * rng.normal(size=plant.num_positions())

        def residual(positions):
            plant.SetPositions(context, positions)
            return robot._constraint_residuals_and_jacobian(context)[0]

        numeric = np.column_stack(
            [(residual(q + step * e) - residual(q - step * e)) / (2 * step) for e in np.eye(len(q))]
        )
        plant.SetPositions(context, q)
        J_q = robot._constraint_residuals_and_jacobian(context)[1]
        J_v = robot._constraint_residuals_and_jacobian(context, JacobianWrtVariable.kV)[1]
        assert np.abs(J_q - numeric).max() <= 1e-6 * max(1.0, np.abs(J_q).max())
        v = rng.normal(size=plant.num_velocities())
        q_dot = plant.MapVelocityToQDot(context, v)
        along = (residual(q + step * q_dot) - residual(q - step * q_dot)) / (2 * step)
        assert np.abs(J_v @ v - along).max() <= 1e-6 * max(1.0, np.abs(along).max())


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_stands_still_under_gravity_with_its_joint_loops_holding(name):
    report = rest_run(model_of(name), 10.0)
    assert report.drift < DRIFT_TOLERANCE
    assert report.closure_m < CLOSURE_TOLERANCE


# CI time (15 s a pair): the default run takes every robot once, the laws in turn; the other
# pairs are slow-marked (the dynamics study runs them all, docs/dynamics.md).
FOLLOWED_BY_DEFAULT = {
    (r, law if (r, law) in PAIRS else "limbs")
    for k, r in enumerate(ROBOTS)
    for law in [("limbs", "directions", "pose")[k % 3]]
}


@pytest.mark.parametrize(
    ("robot", "law"),
    [
        pytest.param(*pair, marks=[] if pair in FOLLOWED_BY_DEFAULT else pytest.mark.slow)
        for pair in PAIRS
    ],
)
def test_dynamic_loop_follows_the_kinematic_loop_at_a_low_gain(robot, law):
    """Without friction, at λ = 0.5, the same law on the two plants: within 1 mm and 0.2°."""
    scenario = Scenario(
        robot=robot,
        law=LawConfig(name=law, gain=LOW_GAIN),
        plant=DynamicPlantConfig(friction=False),
        run=RunConfig(duration=FOLLOW_DURATION),
    )
    report = both_plants(scenario)
    assert report["dynamic"]["failure"] is None, report["dynamic"]["failure"]
    assert report["deviation_m"] < FOLLOW_TOLERANCE
    assert report["deviation_rad"] < FOLLOW_ROTATION_TOLERANCE


@pytest.mark.parametrize(
    ("robot", "law"),
    [
        pytest.param(*pair, marks=[] if pair == ("gough-stewart", "limbs") else pytest.mark.slow)
        for pair in PAIRS
    ],
)
def test_dynamic_loop_converges_to_the_kinematic_tolerance(robot, law):
    summary = simulate(
        Scenario(robot=robot, law=LawConfig(name=law), plant=DynamicPlantConfig(friction=False))
    ).summary
    assert summary["failure"] is None, summary["failure"]
    assert summary["converged"]
    assert summary["final_translation_error_m"] < 1e-6
    assert summary["final_rotation_error_rad"] < 1e-6


def test_closure_holds_along_a_servo_run():
    setup = resolve(Scenario(plant=DynamicPlantConfig()))
    diagram = build_servo_diagram(setup, with_loggers=False)
    plant = diagram.GetSubsystemByName("plant")
    multibody = plant.GetSubsystemByName("multibody")
    simulator = Simulator(diagram)
    worst = 0.0
    for t in np.linspace(0.1, 3.0, 30):
        simulator.AdvanceTo(t)
        context = multibody.GetMyContextFromRoot(simulator.get_context())
        worst = max(worst, float(np.abs(plant.robot.closure_residuals(context)).max()))
    assert worst < CLOSURE_TOLERANCE


@pytest.mark.parametrize("push_over_breakaway", [0.9, 2.0])
def test_a_braked_joint_sticks_below_its_breakaway_and_slides_at_the_coulomb_level(
    push_over_breakaway,
):
    """A 1 kg slider on a horizontal prismatic joint with the robot files' friction model,
    pushed by a constant force: below F_s it stays (within 10 µm in 1 s); above, it slides
    against F_c + b q̇, so q̇(t) = (F − F_c)/b (1 − exp(−b t/m))."""
    friction = FrictionDescription(viscous=2.0, coulomb=10.0, static=15.0, stribeck_velocity=0.01)
    push, mass, duration = push_over_breakaway * friction.static, 1.0, 1.0
    plant = MultibodyPlant(1e-3)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    body = plant.AddRigidBody("slider", SpatialInertia.SolidSphereWithMass(mass, 0.05))
    joint = plant.AddJoint(
        PrismaticJoint("slide", plant.world_frame(), body.body_frame(), [1, 0, 0])
    )
    assert add_joint_friction(plant, joint, friction)
    plant.Finalize()
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    relief = builder.AddSystem(StribeckRelief(plant, [(joint, friction)]))
    forces = builder.AddSystem(Adder(2, 1))
    builder.Connect(plant.get_state_output_port(), relief.GetInputPort("state"))
    builder.Connect(relief.GetOutputPort("generalized_force"), forces.get_input_port(0))
    pushing = builder.AddSystem(ConstantVectorSource([push]))
    builder.Connect(pushing.get_output_port(), forces.get_input_port(1))
    builder.Connect(forces.get_output_port(), plant.get_applied_generalized_force_input_port())
    brake_target = builder.AddSystem(ConstantVectorSource([0.0, 0.0]))  # [q_d; q̇_d] of the brake
    builder.Connect(
        brake_target.get_output_port(),
        plant.get_desired_state_input_port(plant.GetModelInstanceByName("DefaultModelInstance")),
    )
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    context = plant.GetMyContextFromRoot(simulator.get_context())
    position, velocity = plant.GetPositions(context)[0], plant.GetVelocities(context)[0]
    if push < friction.static:  # stuck: the brake's regularization lets it creep, µm/s
        assert abs(position) < 1e-5
    else:
        b = friction.viscous
        expected = (push - friction.coulomb) / b * (1.0 - np.exp(-b * duration / mass))
        assert velocity == pytest.approx(expected, rel=0.02)


@pytest.mark.slow  # CI time (1 min); the friction study runs the same loops (docs/friction.md)
def test_with_friction_low_gains_stall_where_high_and_adaptive_gains_do_not():
    """The thesis's Tab. 2.5 ordering on the dynamic Gough-Stewart with the file's friction and
    a proportional velocity loop (docs/friction.md): the pose law without joint sensors stalls
    millimetres from the goal at λ = 1, several times farther than at λ = 8 or with the thesis's
    adaptive gain."""
    final = {}
    for gain in (1.0, 8.0, "adaptive"):
        run = friction_run("gough-stewart", "pose", gain, "P velocity loop")
        summary = simulate(run).summary
        assert summary["failure"] is None, summary["failure"]
        final[gain] = summary["final_translation_error_m"]
    assert final[1.0] > 2e-3  # a millimetre-level stall
    assert final[1.0] > 4.0 * final[8.0]
    assert final[1.0] > 4.0 * final["adaptive"]


def test_the_rendered_camera_servoes_the_dynamic_plant():
    """Pixels in the loop of the dynamic plant: 0.5 s at λ = 2 brings the error down by about
    e⁻¹, as the analytic loop would."""
    scenario = Scenario(
        law=LawConfig(gain=2.0),
        camera=RenderedCameraConfig(supersampling=1),
        plant=DynamicPlantConfig(),
    )
    summary = simulate(scenario.updated({"run.duration": 0.5})).summary
    assert summary["failure"] is None, summary["failure"]
    ratio = summary["final_translation_error_m"] / summary["initial_translation_error_m"]
    assert 0.3 < ratio < 0.45


@pytest.mark.parametrize(
    ("latency", "kinematic_gain_period"),
    # latency 1 slow-marked (CI time, 45 s; the dynamics study runs both, docs/dynamics.md)
    [(0, 2.0), pytest.param(1, 1.0, marks=pytest.mark.slow)],
)
def test_the_predicted_stability_limit_of_the_dynamic_sampled_loop_holds_in_simulation(
    latency, kinematic_gain_period
):
    """Acceptance 4: the largest stable λ of the Gough-Stewart limb loop on the dynamic plant
    with a 30 Hz camera and a latency of 0 or 1 frame, from the frame map's spectrum
    (analysis.dynamic_stability), is within 10 % of simulation's: an offset decays at 0.9 λ*
    and grows at 1.1 λ*. The joint loops' lag brings it below the kinematic loop's λ·T."""
    setup = resolve(
        Scenario(
            camera=AnalyticCameraConfig(sampled=True),
            sampling=SamplingConfig(latency_frames=latency),
        )
    )
    check = stability_check(setup)
    assert check["growth_below"] < 1.0
    assert check["growth_above"] > 1.0
    assert check["kinematic_gain_period"] == pytest.approx(kinematic_gain_period, rel=1e-4)
    assert check["dynamic_gain_period"] < check["kinematic_gain_period"]


# Refusals -----------------------------------------------------------------------------------------
def _robot_file(tmp_path, edit) -> str:
    text = edit(robot_file_path("gough-stewart").read_text())
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return str(path)


def _without_dynamics(text: str) -> str:
    start = text.index("\ndynamics:\n")
    end = text.index("\n\n", start + 1)
    return text[:start] + text[end:]


def test_drive_set_points_beyond_a_velocity_limit_are_scaled_down_together():
    reference = JointVelocityReference(np.zeros(3), 1e-3, 0, np.array([1.0, 2.0, np.inf]))
    context = reference.CreateDefaultContext()
    for command, set_point in (
        ([0.5, -1.5, 9.0], [0.5, -1.5, 9.0]),  # within the limits
        ([3.0, -2.0, 6.0], [1.0, -2.0 / 3.0, 2.0]),  # 3× the first limit: all divided by 3
        ([0.5, -8.0, 4.0], [0.125, -2.0, 1.0]),  # 4× the second
    ):
        reference.get_input_port().FixValue(context, command)
        np.testing.assert_allclose(reference.set_point(context), set_point, rtol=1e-15)
        desired = reference.GetOutputPort("desired_state").Eval(context)
        np.testing.assert_allclose(desired[3:], set_point, rtol=1e-15)


def test_a_run_on_the_dynamic_plant_logs_its_drive_efforts_within_their_limits():
    result = simulate(
        Scenario(
            law=LawConfig(name="limbs", gain=6.0),
            plant=DynamicPlantConfig(),
            run=RunConfig(duration=1.0),
        )
    )
    efforts = result.logs["effort_log"].values
    model = result.setup.model
    assert efforts.shape[1] == model.actuator_count
    assert 0.5 < np.abs(efforts).max() <= model.dynamics.joint_loop.effort_limit
    commanded = np.abs(result.logs["joint_velocity_log"].values).max()
    assert commanded > model.dynamics.joint_loop.velocity_limit  # λ = 6: the drives saturate


def test_a_robot_without_dynamics_runs_the_kinematic_plant_only(tmp_path):
    path = _robot_file(tmp_path, _without_dynamics)
    resolve(Scenario(robot=path))
    with pytest.raises(ScenarioError, match="no 'dynamics' section"):
        resolve(Scenario(robot=path, plant=DynamicPlantConfig()))
    with pytest.raises(DynamicsError, match="no 'dynamics' section"):
        robot_multibody(ParallelRobotModel(load_robot_description(path)), None)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("platform: {mass: 1.5}", "platform: {mass: -1.5}", "dynamics.platform.mass"),
        ("platform: {mass: 1.5}", "platform: {mass: 1.5, inertia: [1, 1, 3]}", "inertia"),
        ("jack_lengths: [0.40, 0.40]", "jack_lengths: [0.20, 0.20]", "jack_lengths"),
        ("integral_gain: 40000.0", "integral_gain: 0.0", "joint_loop.integral_gain"),
        ("velocity_limit: 0.3", "velocity_limit: 0.0", "joint_loop.velocity_limit"),
        ("velocity_limit: 0.3", "velocity_limit: .nan", "joint_loop.velocity_limit"),
        ("time_step: 0.001", "time_step: 0.5", "time_step"),
        ("time_step: 0.001", "time_step: 0.001\n  mass: 3", "unknown field 'dynamics.mass'"),
    ],
)
def test_bad_dynamics_fields_are_refused_by_name(tmp_path, old, new, message):
    path = _robot_file(tmp_path, lambda text: text.replace(old, new, 1))
    with pytest.raises(RobotFileError, match=message):
        load_robot_description(path)


def test_the_dynamic_plant_is_not_batched_or_linearized():
    setup = resolve(Scenario(plant=DynamicPlantConfig()))
    with pytest.raises(ScenarioError, match="not linearized"):
        linearize_at_goal(setup)
    with pytest.raises(DynamicsError, match="batch"):
        DynamicPlant(setup.model, np.stack([setup.start, setup.start]))
