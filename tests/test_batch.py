"""Batches of loops (diagrams.scenario.stacked_setup, analysis.simulation.simulate_batch): the
same blocks evaluating several independent loops at once give each loop what it gives alone."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from drake_servo.analysis import simulation
from drake_servo.analysis.montecarlo import (
    MonteCarloStudy,
    ParameterErrors,
    sample_inputs,
    sample_setup,
)
from drake_servo.analysis.simulation import simulate, simulate_batch
from drake_servo.diagrams.scenario import (
    LawConfig,
    NoiseConfig,
    RenderedCameraConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    ScenarioError,
    ServoSetup,
    resolve,
    stacked_setup,
)
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.features.laws import LAW_NAMES
from drake_servo.robots.description import (
    available_robots,
    load_robot_description,
    with_shifted_base_points,
)
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.controller import TWIST_PORT

BATCH = 4


def estimated(setup, rng):
    """The set-up with random estimates (base points, camera pose, focal, principal point) and
    a random start near the goal."""
    description = load_robot_description(setup.robot)
    offsets = 0.004 * rng.normal(size=(len(description.legs), 3))
    model_hat = ParallelRobotModel(with_shifted_base_points(description, offsets))
    K = setup.camera.K.copy()
    K[:2, :2] *= 1.0 + 0.01 * rng.normal()
    K[:2, 2] += rng.normal(size=2)
    dX = RigidTransform(RollPitchYaw(0.004 * rng.normal(size=3)), 0.003 * rng.normal(size=3))
    camera_hat = dc.replace(setup.camera, K=K, X_BC=setup.camera.X_BC.multiply(dX))
    dof = setup.model.dof
    start = setup.goal + np.r_[0.01 * rng.normal(size=3), 0.02 * rng.normal(size=dof - 3)]
    return setup.with_estimates(model_hat, camera_hat).with_start(start)


def evaluated(setup) -> dict[str, np.ndarray]:
    """ẋ and the blocks' outputs at the set-up's start, after the initialization events."""
    diagram = build_servo_diagram(setup, with_loggers=False)
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = simulator.get_context()
    outputs = {"derivatives": diagram.EvalTimeDerivatives(context).CopyToVector()}
    for system, port in (
        ("controller", TWIST_PORT),
        ("controller", "feature_error"),
        ("controller", "servo_status"),
        ("inverse_kinematics", "actuated_joint_velocities"),
        ("plant", "joint_positions"),
        ("camera", "leg_visibility"),
        ("extraction", "leg_directions_C"),
    ):
        block = diagram.GetSubsystemByName(system)
        outputs[port] = block.GetOutputPort(port).Eval(block.GetMyContextFromRoot(context))
    return outputs


@pytest.mark.parametrize("joint_sensors", [True, False])
@pytest.mark.parametrize("law", LAW_NAMES)
@pytest.mark.parametrize("robot", available_robots(variants=True))
def test_a_batch_evaluates_every_loop_as_it_is_alone(robot, law, joint_sensors):
    rng = np.random.default_rng([len(robot), LAW_NAMES.index(law), joint_sensors])
    try:
        reference = resolve(
            Scenario(robot=robot, law=LawConfig(name=law, joint_sensors=joint_sensors))
        )
    except ScenarioError as refused:  # e.g. vision alone on a rigid 6-DOF nacelle
        pytest.skip(str(refused))
    setups = [estimated(reference, rng) for _ in range(BATCH)]
    together = evaluated(stacked_setup(setups))
    for k, setup in enumerate(setups):
        for name, alone in evaluated(setup).items():
            mine = together[name].reshape(BATCH, -1)[k]
            scale = max(1.0, np.max(np.abs(alone)))
            np.testing.assert_allclose(mine, alone, rtol=0, atol=1e-11 * scale, err_msg=name)


def test_a_noisy_sampled_batch_draws_each_loops_own_noise():
    """Limb noise (sampled camera, one latency frame): each loop of the batch gets the frames
    and the noise of its own seed."""
    reference = resolve(
        Scenario(noise=NoiseConfig(limb_noise_deg=0.2), sampling=SamplingConfig(latency_frames=1))
    )
    rng = np.random.default_rng(7)
    setups = [estimated(reference, rng).updated({"noise.seed": k}) for k in range(BATCH)]
    together = evaluated(stacked_setup(setups))
    for k, setup in enumerate(setups):
        for name, alone in evaluated(setup).items():
            np.testing.assert_allclose(
                together[name].reshape(BATCH, -1)[k], alone, rtol=0, atol=1e-11, err_msg=name
            )


def test_batch_results_agree_with_single_runs():
    """Ten-second loops at the Monte Carlo settings: same verdicts, final errors within 2 %,
    times to converge within 0.05 s (the batch's steps are those of its hardest loop)."""
    scenario = Scenario(run=RunConfig(duration=10.0))
    reference = resolve(scenario)
    rng = np.random.default_rng(3)
    setups = [estimated(reference, rng) for _ in range(BATCH)]
    for together, setup in zip(simulate_batch(setups), setups, strict=True):
        alone = simulate(setup).summary
        mine = together.summary
        assert mine["converged"] == alone["converged"] and mine["failure"] is None
        for key in ("final_translation_error_m", "final_rotation_error_rad"):
            assert mine[key] == pytest.approx(alone[key], rel=0.02)
        assert mine["time_to_converge_s"] == pytest.approx(alone["time_to_converge_s"], abs=0.05)
        assert mine["start"] == alone["start"]
        assert together.logs["pose_log"].values.shape[1] == reference.model.dof


def test_loops_the_controller_stops_are_run_alone_and_say_why():
    """Too many legs out of the image (principal point 400 px off): the batch's controller stops
    every loop; each is run again alone, with simulate's result and reason."""
    scenario = Scenario()
    reference = resolve(scenario)
    K = reference.camera.K.copy()
    K[1, 2] -= 400.0
    camera = dc.replace(reference.camera, K=K)
    nudge = np.array([0.002, 0.0, 0.0, 0.0, 0.0, 0.0])
    # Unchecked on purpose (dc.replace, not with_camera): the legs leave this camera's image.
    setups = [
        dc.replace(
            reference.with_start(reference.start + k * nudge),
            camera=camera,
            estimated_camera=camera,
        )
        for k in (0, 1)
    ]
    for together, setup in zip(simulate_batch(setups), setups, strict=True):
        alone = simulate(setup).summary
        assert "too few left" in together.summary["failure"]
        assert together.summary["failure"] == alone["failure"]
        assert together.summary["final_translation_error_m"] == alone["final_translation_error_m"]


def test_a_batch_over_its_wall_time_limit_runs_its_loops_alone():
    scenario = Scenario(run=RunConfig(duration=10.0, max_wall_time_s=1e-9))
    reference = resolve(scenario)
    rng = np.random.default_rng(5)
    for result in simulate_batch([estimated(reference, rng) for _ in range(2)]):
        assert "s of wall time" in result.summary["failure"]


def alone_counted(monkeypatch) -> list[ServoSetup]:
    """The set-ups that simulate_batch runs alone from now on."""
    ran: list[ServoSetup] = []

    def counted(setup, *arguments, _simulate=simulation.simulate, **options):
        ran.append(setup)
        return _simulate(setup, *arguments, **options)

    monkeypatch.setattr(simulation, "simulate", counted)
    return ran


def assert_as_alone(results, scenario, setups):
    for together, setup in zip(results, setups, strict=True):
        alone = simulate(setup).summary
        mine = together.summary
        assert (mine["outcome"], mine["failure"]) == (alone["outcome"], alone["failure"])
        for key in ("final_translation_error_m", "final_rotation_error_rad"):
            assert mine[key] == pytest.approx(alone[key], rel=0.02)


def test_a_loop_whose_joints_leave_their_range_runs_alone_and_the_others_stay_batched(
    monkeypatch,
):
    """Samples 160–165 of a study with 3 cm base-point and 0.02 rad camera errors: sample 162
    drives a joint out of its range at t = 1.48 s (the batch went on past it and crawled there,
    until its wall-time limit sent every loop alone). It is taken out at that step and run alone;
    the five others run again as a batch; every result is the one its loop gives alone."""
    study = MonteCarloStudy(
        samples=256, seed=1, duration=10.0, errors=ParameterErrors(0.03, camera_rotation_rad=0.02)
    )
    setups = [sample_setup(study, sample_inputs(study, i)) for i in range(160, 166)]
    ran = alone_counted(monkeypatch)
    results = simulate_batch(setups)
    assert ran == [setups[2]]
    assert "outside" in results[2].summary["failure"]
    assert_as_alone(results, study.scenario(), setups)


def test_a_loop_that_holds_the_batchs_steps_down_is_taken_out(monkeypatch):
    """With the crawl criterion made to hold at once (any 4 steps), the batch takes out the loop
    whose Euler step errs most, the one started farthest from its goal, restarts without it, and
    after MAX_BATCH_RESTARTS runs the last loops alone: every result as alone."""
    monkeypatch.setattr(simulation, "CRAWL_STEPS", 3)
    monkeypatch.setattr(simulation, "CRAWL_FRACTION", 10.0)
    monkeypatch.setattr(simulation, "MAX_BATCH_RESTARTS", 1)
    scenario = Scenario(run=RunConfig(duration=10.0))
    reference = resolve(scenario)
    offsets = (0.002, 0.03, 0.005)
    setups = [
        reference.with_start(reference.goal + np.r_[offset, 0.0, 0.0, 0.0, 0.0, 0.0])
        for offset in offsets
    ]
    holders = []

    def recorded(*arguments, _holder=simulation._step_holder):
        holders.append(_holder(*arguments))
        return holders[-1]

    monkeypatch.setattr(simulation, "_step_holder", recorded)
    ran = alone_counted(monkeypatch)
    results = simulate_batch(setups)
    assert holders == [1, 1]  # the farthest start, then the farther of the two left
    assert len(ran) == len(setups)  # one restart allowed, and it crawled too: all alone
    assert_as_alone(results, scenario, setups)


def test_a_rendered_camera_does_not_batch():
    setup = resolve(Scenario(camera=RenderedCameraConfig(renderer="vtk")))
    with pytest.raises(ScenarioError, match="rendered camera does not run in batches"):
        stacked_setup([setup, setup])


def test_a_batch_of_set_ups_that_differ_in_more_than_estimates_is_refused():
    setup = resolve(Scenario())
    with pytest.raises(ScenarioError, match="differ in scenario"):
        stacked_setup([setup, setup.updated({"law.gain": 2.0})])
    with pytest.raises(ScenarioError, match="differ in model, camera"):
        stacked_setup([setup, resolve(Scenario())])


def test_estimated_models_that_differ_in_more_than_per_leg_arrays_do_not_stack():
    description = load_robot_description("gough-stewart")
    thicker = dc.replace(description, leg_radius=2 * description.leg_radius)
    models = [ParallelRobotModel(description), ParallelRobotModel(thicker)]
    with pytest.raises(ValueError, match="not in leg_radius"):
        ParallelRobotModel.stacked(models)


def test_an_adaptive_gain_is_evaluated_per_loop():
    """λ(‖e‖) of each loop's own error (Fig. 2.21's 0.8, 8, 200), one of them at its goal."""
    reference = resolve(Scenario(law=LawConfig(adaptive_gain=[8.0, 0.8, 200.0])))
    rng = np.random.default_rng(11)
    setups = [estimated(reference, rng) for _ in range(BATCH - 1)]
    setups.append(reference.with_start(reference.goal))
    together = evaluated(stacked_setup(setups))
    for k, setup in enumerate(setups):
        for name, alone in evaluated(setup).items():
            np.testing.assert_allclose(
                together[name].reshape(BATCH, -1)[k], alone, rtol=0, atol=1e-11, err_msg=name
            )
