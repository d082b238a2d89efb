"""The Gough-Stewart leg-limb servo loop: convergence, linearization, failures (issue 2)."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from drake_servo.analysis.linearization import (
    linearize_at_goal,
    predicted_closed_loop_matrix,
    sorted_eigenvalues,
)
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import (
    LawConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    check_pose,
    resolve,
)
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.math.pose import pose_error, pose_from_xyz_rpy, xyz_rpy_from_pose
from drake_servo.math.rotation import rotation_from_theta_u, theta_u_from_rotation
from drake_servo.math.twist import pose_increment
from drake_servo.robots.camera import camera_pose_looking_at
from drake_servo.robots.description import (
    load_robot_description,
    robot_file_path,
    with_shifted_base_points,
)
from drake_servo.robots.kinematics import Kinematics
from drake_servo.robots.model import (
    ParallelRobotModel,
    SingularConfigurationError,
    UnreachablePoseError,
)
from drake_servo.systems.plant import KinematicPlant


def log_slope_near_goal(result) -> float:
    """Least-squares slope of log‖e‖ once ‖e‖ has fallen a hundredfold (above the 1e-12 floor)."""
    log = result.logs["feature_error_log"]
    norms = np.linalg.norm(log.values, axis=1)
    keep = (norms < norms[0] / 100.0) & (norms > 1e-12)
    return float(np.polyfit(log.times[keep], np.log(norms[keep]), 1)[0])


@pytest.mark.parametrize("gain", [1.0, 2.5])
def test_default_start_converges_exponentially(gain):
    result = simulate(Scenario(law=LawConfig(gain=gain)))
    s = result.summary
    assert s["failure"] is None
    assert s["simulated_time_s"] == pytest.approx(15.0 / gain)
    assert s["final_translation_error_m"] < 1e-6
    assert s["final_rotation_error_rad"] < 1e-6
    assert s["converged"]
    assert 0.0 < s["time_to_converge_s"] <= 15.0 / gain
    assert log_slope_near_goal(result) == pytest.approx(-gain, rel=0.02)


def random_starts(setup, count: int, seed: int) -> list[np.ndarray]:
    """Reachable start poses with every leg visible, within 15 cm and 20° of the goal."""
    rng = np.random.default_rng(seed)
    X_goal = pose_from_xyz_rpy(setup.goal)
    starts = []
    while len(starts) < count:
        direction = rng.normal(size=3)
        p = setup.goal[:3] + rng.uniform(0.0, 0.15) * direction / np.linalg.norm(direction)
        axis = rng.normal(size=3)
        theta_u = rng.uniform(0.0, np.deg2rad(20.0)) * axis / np.linalg.norm(axis)
        R = rotation_from_theta_u(theta_u) @ X_goal.rotation().matrix()
        x = xyz_rpy_from_pose(RigidTransform(RotationMatrix(R), p))
        try:
            check_pose(setup, x, "start")
        except (UnreachablePoseError, SingularConfigurationError, ScenarioError):
            continue
        starts.append(x)
    return starts


def test_random_starts_converge(gough_setup):
    starts = random_starts(gough_setup, count=10, seed=7)
    for x in starts:
        goal = pose_from_xyz_rpy(gough_setup.goal)
        translation, rotation = pose_error(pose_from_xyz_rpy(x), goal)
        assert translation <= 0.15 + 1e-12 and rotation <= np.deg2rad(20.0) + 1e-12
        result = simulate(Scenario(start=x.tolist()))
        s = result.summary
        assert s["failure"] is None, s["failure"]
        assert s["final_translation_error_m"] < 1e-6, x
        assert s["final_rotation_error_rad"] < 1e-6, x
        assert log_slope_near_goal(result) == pytest.approx(-1.0, rel=0.02)


@pytest.mark.parametrize("gain", [0.5, 1.0, 3.0])
def test_linearization_with_exact_estimates_is_minus_gain(gain):
    setup = resolve(Scenario(law=LawConfig(gain=gain)))
    result = linearize_at_goal(setup)
    assert result.state_dimension == 6
    assert len(result.eigenvalues) == 6
    np.testing.assert_allclose(result.eigenvalues.real, -gain, atol=1e-6)
    np.testing.assert_allclose(result.eigenvalues.imag, 0.0, atol=1e-6)
    assert result.stable


def perturbed_base_points(setup, scale: float, seed: int):
    rng = np.random.default_rng(seed)
    description = load_robot_description(setup.robot)
    offsets = rng.normal(0.0, scale, size=(len(description.legs), 3))
    return setup.with_estimates(ParallelRobotModel(with_shifted_base_points(description, offsets)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_linearization_matches_model_prediction_with_wrong_base_points(gough_setup, seed):
    setup = perturbed_base_points(gough_setup, scale=0.03, seed=seed)
    linear = linearize_at_goal(setup)
    predicted = sorted_eigenvalues(predicted_closed_loop_matrix(setup))
    np.testing.assert_allclose(linear.eigenvalues, predicted, atol=1e-6)
    # The estimates change the spectrum: it is no longer −λ everywhere.
    assert np.max(np.abs(linear.eigenvalues + 1.0)) > 1e-3


def test_simulation_agrees_with_linear_verdict(gough_setup):
    """A stable perturbed loop converges (within the time its margin predicts); an unstable one
    does not."""
    stable = perturbed_base_points(gough_setup, scale=0.02, seed=3)
    margin = linearize_at_goal(stable).margin
    assert margin < -0.2
    s = simulate(stable.updated({"run.duration": 15.0 / -margin})).summary
    assert s["failure"] is None
    assert s["final_translation_error_m"] < 1e-5 and s["final_rotation_error_rad"] < 1e-5

    candidates = [perturbed_base_points(gough_setup, scale=0.15, seed=seed) for seed in range(30)]
    linearizations = [linearize_at_goal(c) for c in candidates]
    worst = int(np.argmax([lin.margin for lin in linearizations]))
    unstable, linear = candidates[worst], linearizations[worst]
    assert linear.margin > 0.05, "no clearly unstable estimate found"
    # Start on the unstable eigenvector, 0.1 mm / mrad from the goal: the error must grow.
    z, vectors = np.linalg.eig(linear.A)
    k = int(np.argmax(z.real))
    direction = np.real(
        vectors[:, k] if abs(z[k].imag) < 1e-12 else vectors[:, k] + vectors[:, k].conj()
    )
    start = unstable.goal + 1e-4 * direction / np.linalg.norm(direction)
    duration = min(3.0 / linear.margin, 60.0)
    s = simulate(unstable.updated({"run.duration": duration, "start": start.tolist()})).summary
    assert not s["converged"]
    initial = s["initial_translation_error_m"] + s["initial_rotation_error_rad"]
    final = s["final_translation_error_m"] + s["final_rotation_error_rad"]
    assert s["failure"] is not None or final > 5.0 * initial


def test_unreachable_start_is_a_clear_error():
    with pytest.raises(UnreachablePoseError, match=r"start .* unreachable: leg"):
        resolve(Scenario(start=[0.0, 0.0, 0.9, 0.0, 0.0, 0.0]))


def test_bad_pose_vectors_and_laws_are_clear_errors():
    with pytest.raises(ScenarioError, match="expected 6 finite numbers"):
        resolve(Scenario(start=[0.0, 0.0, 0.45]))
    with pytest.raises(ScenarioError, match="unknown law"):
        resolve(Scenario(law=LawConfig(name="pose-fast")))
    with pytest.raises(ScenarioError, match="gain: expected a finite number > 0"):
        resolve(Scenario(law=LawConfig(gain=0.0)))


def test_singular_goal_is_a_clear_error(tmp_path):
    """A platform identical to the base: all legs parallel at zero rotation (D_inv of rank 3)."""
    lines = robot_file_path("gough-stewart").read_text().splitlines()
    for i, line in enumerate(lines):  # platform_point := base_point_B, leg by leg
        if "base_point_B:" in line:
            lines[i + 1] = line.replace("- base_point_B:", "  platform_point:")
    robot = tmp_path / "parallel-legs.yaml"
    robot.write_text("\n".join(lines).replace("range: [0.36, 0.64]", "range: [0.3, 0.7]"))
    with pytest.raises(SingularConfigurationError, match="singular configuration"):
        resolve(Scenario(robot=str(robot)))


def test_plant_refuses_a_singular_configuration(gough_setup):
    description = load_robot_description("gough-stewart")
    legs = [dc.replace(leg, platform_point=leg.base_point_B) for leg in description.legs]
    parallel = ParallelRobotModel(dc.replace(description, legs=legs))
    plant = KinematicPlant(parallel, [0.0, 0.0, 0.45, 0.0, 0.0, 0.0])
    context = plant.CreateDefaultContext()
    plant.get_input_port().FixValue(context, np.ones(6))
    with pytest.raises(SingularConfigurationError, match="singular configuration"):
        plant.EvalTimeDerivatives(context)


def with_principal_point_shifted(setup, pixels: float, left: float = 0.0):
    """The same camera (true and estimated) seeing everything ``pixels`` higher and ``left``
    pixels further left in the image. Unchecked on purpose (dc.replace, not with_camera): the
    tests want poses whose legs leave that image."""
    K = setup.camera.K.copy()
    K[1, 2] -= pixels
    K[0, 2] -= left
    camera = dc.replace(setup.camera, K=K)
    return dc.replace(setup, camera=camera, estimated_camera=camera)


def test_a_leg_leaving_the_image_mid_run_is_dropped_and_the_loop_converges():
    """Legs 3 and 4's platform ends leave the top of the image as the platform goes down to
    z = 0.42 m: the controller goes on with the other four legs (issue 4, lost features)."""
    scenario = Scenario(goal=[0.0, 0.0, 0.42, 0.0, 0.0, 0.0])
    setup = with_principal_point_shifted(resolve(scenario), 225.0, 200.0)
    result = simulate(setup)
    visibility = result.logs["visibility_log"].values
    assert visibility[0].all() and not visibility[-1, [2, 3]].any()
    assert visibility[-1, [0, 1, 4, 5]].all()
    s = result.summary
    assert s["failure"] is None and s["converged"], s


@pytest.mark.parametrize(
    ("law", "shift", "reason"),
    [("limbs", 400.0, "too few left"), ("directions", 300.0, "rank-deficient")],
)
def test_too_many_lost_features_stop_the_robot_and_say_why(gough_setup, law, shift, reason):
    setup = with_principal_point_shifted(gough_setup.updated({"law.name": law}), shift)
    s = simulate(setup).summary
    assert not s["converged"]
    assert "the robot was stopped" in s["failure"] and reason in s["failure"]
    assert s["final_translation_error_m"] == pytest.approx(s["initial_translation_error_m"])


class ConstantBodyTwist(LeafSystem):
    """q̇ = D_inv(x) τ_E: drives the plant so that E moves with a constant body twist."""

    def __init__(self, model, v_E, w_E):
        super().__init__()
        self.model, self.v_E, self.w_E = model, np.asarray(v_E), np.asarray(w_E)
        self.DeclareVectorInputPort("platform_pose", 6)
        self.DeclareVectorOutputPort("q_dot", 6, self.calc)

    def calc(self, context, output: BasicVector):
        x = self.get_input_port().Eval(context)
        R = pose_from_xyz_rpy(x).rotation().matrix()
        twist_B = np.r_[R @ self.v_E, R @ self.w_E]  # at E, expressed in B
        D = self.model.joint_kinematics(x).D_inv
        output.SetFromVector(D @ twist_B)


def test_plant_integration_matches_the_exponential_map_of_4_2(gough_setup):
    """The continuous plant against the source's discrete simulator (4.1–4.2)."""
    model = gough_setup.model
    v_E, w_E, duration = np.array([0.02, -0.01, 0.015]), np.array([0.1, -0.05, 0.2]), 1.5
    builder = DiagramBuilder()
    plant = builder.AddSystem(KinematicPlant(model, gough_setup.goal))
    drive = builder.AddSystem(ConstantBodyTwist(model, v_E, w_E))
    builder.Connect(plant.GetOutputPort("platform_pose"), drive.get_input_port())
    builder.Connect(drive.get_output_port(), plant.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    simulator.AdvanceTo(duration)
    x = plant.GetOutputPort("platform_pose").Eval(
        plant.GetMyContextFromRoot(simulator.get_context())
    )

    X0 = pose_from_xyz_rpy(gough_setup.goal)
    dR, dp = pose_increment(v_E, w_E, duration)
    R_expected = X0.rotation().matrix() @ dR
    p_expected = X0.translation() + X0.rotation().matrix() @ dp
    X = pose_from_xyz_rpy(x)
    np.testing.assert_allclose(X.translation(), p_expected, atol=1e-9)
    np.testing.assert_allclose(
        theta_u_from_rotation(X.rotation().matrix().T @ R_expected), 0, atol=1e-9
    )


def test_every_block_converts_to_autodiff_and_agrees_with_float(gough_setup):
    diagram = build_servo_diagram(gough_setup, with_loggers=False)
    diagram_ad = diagram.ToAutoDiffXd()
    x = gough_setup.start
    context = diagram.CreateDefaultContext()
    context_ad = diagram_ad.CreateDefaultContext()
    context.SetContinuousState(x)
    context_ad.SetContinuousState(np.array([AutoDiffXd(v) for v in x]))
    xdot = diagram.EvalTimeDerivatives(context).CopyToVector()
    xdot_ad = diagram_ad.EvalTimeDerivatives(context_ad).CopyToVector()
    np.testing.assert_allclose([v.value() for v in xdot_ad], xdot, rtol=1e-8, atol=1e-12)


def test_the_estimated_kinematics_port_carries_a_kinematics_for_both_scalars(gough_setup):
    """The estimation block's output and the controller's and IK's inputs are declared with a
    Kinematics model value, and the value on the port is a Kinematics of the block's scalar whose
    D_inv is what the IK block applies."""
    diagram = build_servo_diagram(gough_setup, with_loggers=False)
    for system in (diagram, diagram.ToAutoDiffXd()):
        estimation = system.GetSubsystemByName("estimation")
        ports = [estimation.GetOutputPort("estimated_kinematics")] + [
            system.GetSubsystemByName(name).GetInputPort("estimated_kinematics")
            for name in ("controller", "inverse_kinematics")
        ]
        for port in ports:
            assert isinstance(port.Allocate().get_value(), Kinematics), port.GetFullDescription()
        context = system.CreateDefaultContext()
        kinematics = ports[0].Eval(estimation.GetMyContextFromRoot(context))
        assert isinstance(kinematics, Kinematics)
        assert kinematics.M.shape == (6, 3, 6) and kinematics.q.shape == (6,)
        ik = system.GetSubsystemByName("inverse_kinematics")
        assert ik.inverse_kinematic_matrix(ik.GetMyContextFromRoot(context)) is kinematics.D_inv
    assert isinstance(kinematics.D_inv[0, 0], AutoDiffXd)


def test_camera_inside_a_leg_cylinder_is_a_clear_error(gough_setup):
    """A camera placed on a leg's axis sees no limbs: rejected before the run."""
    legs = gough_setup.model.legs(gough_setup.goal)
    on_axis = legs.p_FA1[0] - 0.2 * legs.u_F[0]  # below base point 1, on the axis of leg 1
    camera = dc.replace(
        gough_setup.camera,
        X_BC=camera_pose_looking_at(on_axis, legs.p_FA2[0], [0.0, 1.0, 0.0]),
        width=100_000,
        height=100_000,
    )
    with pytest.raises(ScenarioError, match="optical centre"):
        check_pose(dc.replace(gough_setup, camera=camera), gough_setup.goal, "goal")


def test_a_run_over_its_wall_time_limit_stops_and_says_why():
    s = simulate(Scenario(run=RunConfig(max_wall_time_s=1e-9))).summary
    assert not s["converged"] and "s of wall time" in s["failure"], s
    assert s["simulated_time_s"] < 1.0
