"""Simulate a servo loop and summarise it (the ``drake-servo simulate`` JSON)."""

from __future__ import annotations

import collections
import dataclasses as dc
import time
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, EventStatus

from drake_servo.analysis.observability import require_observable
from drake_servo.diagrams.scenario import Scenario, ServoSetup, resolve, stacked_setup
from drake_servo.diagrams.servo import build_servo_diagram, logged_signals
from drake_servo.math.pose import pose_error, pose_from_coordinates, rotation_of_coordinates
from drake_servo.math.rotation import theta_u_from_rotation
from drake_servo.robots.model import SingularConfigurationError
from drake_servo.systems.camera_frames import FrameRecording


@dc.dataclass
class SignalLog:
    """Samples of one logged signal: times (k,) and values (k, size)."""

    times: np.ndarray
    values: np.ndarray


@dc.dataclass
class SimulationResult:
    """What a run produced: the summary (JSON-ready), the logs, and the set-up it ran."""

    summary: dict
    logs: dict[str, SignalLog]
    setup: ServoSetup


def pose_errors(poses: np.ndarray, goal: np.ndarray, dof: int) -> np.ndarray:
    """(k, 2) translation (m) and rotation (rad) errors of logged poses (k, dof) to the goal:
    :func:`~drake_servo.math.pose.pose_error` of each, for the whole log at once."""
    poses, goal = np.asarray(poses, dtype=float), np.asarray(goal, dtype=float)
    translation = np.linalg.norm(poses[..., :3] - goal[:3], axis=-1)
    if dof == 3:
        return np.stack([translation, np.zeros_like(translation)], axis=-1)
    R, R_goal = rotation_of_coordinates(poses, dof), rotation_of_coordinates(goal, dof)
    rotation = np.linalg.norm(theta_u_from_rotation(R_goal.T @ R), axis=-1)
    return np.stack([translation, rotation], axis=-1)


OUTCOMES = ("converged", "wrong pose", "failed")


def outcome(
    converged: bool, failure: str | None, feature_error: float, feature_tolerance: float
) -> str:
    """How a run ended: "converged" (the pose within the tolerance of the goal), "wrong pose"
    (not stopped, the observed features at their goal — ‖e‖ ≤ the feature tolerance — but the
    pose not: another pose with the same features, an assembly mode of the hidden robot, or an
    estimation bias), "failed" (stopped, or the features not at their goal either)."""
    if converged:
        return "converged"
    if failure is None and feature_error <= feature_tolerance:
        return "wrong pose"
    return "failed"


def time_to_converge(
    times: np.ndarray, errors: np.ndarray, tolerance: float | np.ndarray
) -> float | None:
    """First logged time from which both pose errors stay ≤ tolerance to the end (else None);
    ``tolerance``: one for both, or (translation, rotation)."""
    inside = np.all(errors <= tolerance, axis=1)
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(times[0] if outside.size == 0 else times[outside[-1] + 1])


def failure_monitor(
    diagram,
    setup: ServoSetup,
    failure: list[str],
    wall_limit_s: float | None = None,
    progress: Callable[[float], None] | None = None,
):
    """A Simulator monitor for a diagram holding the loop's ``controller`` and ``plant`` blocks
    (diagrams.servo.add_servo_loop): it stops the run when the controller stops the robot
    (features lost, rank deficiency), a joint leaves its range, or the run has taken more than
    ``wall_limit_s`` of wall time (an integrator crawling near a singularity), and appends the
    reason to ``failure``. A leg leaving the image alone does not: the controller goes on with
    the others while they determine the twist. Reports the simulated time to ``progress`` at
    every step. ``simulate`` sets it; a hand-run Simulator can too:
    ``simulator.set_monitor(failure_monitor(diagram, setup, reasons))``."""
    controller = diagram.GetSubsystemByName("controller")
    plant = diagram.GetSubsystemByName("plant")
    wall_start = time.perf_counter()

    def monitor(root_context):
        context = controller.GetMyContextFromRoot(root_context)
        q = plant.GetOutputPort("joint_positions").Eval(plant.GetMyContextFromRoot(root_context))
        t = root_context.get_time()
        if progress is not None:
            progress(t)
        limits = setup.model.joint_limit_violations(q)
        if controller.GetOutputPort("servo_status").Eval(context)[0] < 0.5:
            failure.append(
                f"at t = {t:.4g} s the robot was stopped: {controller.stop_reason(context)}"
            )
        elif limits:
            failure.append(f"at t = {t:.4g} s, {'; '.join(limits)}")
        elif wall_limit_s is not None and time.perf_counter() - wall_start > wall_limit_s:
            failure.append(
                f"at t = {t:.4g} s the run was stopped after {wall_limit_s:g} s of wall time "
                "(the integrator's steps had become tiny)"
            )
        else:
            return EventStatus.Succeeded()
        return EventStatus.ReachedTermination(controller, failure[-1])

    return monitor


def simulate(
    loop: Scenario | ServoSetup,
    *,
    diagram: Diagram | None = None,
    meshcat=None,
    recording: FrameRecording | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """Run the closed loop of a scenario (resolved first) or of a set-up and summarise it: the
    loop build_servo_diagram makes, or ``diagram``, one a user built around the set-up's loop
    (diagrams.servo.add_servo_loop with its loggers: the same stop conditions, logs and summary;
    ``meshcat`` and ``recording`` are then the diagram's own business). With a ``meshcat``, draw
    it live and keep the recording there; with a ``recording`` (rendered camera), keep frames
    with the measured features (systems.camera_frames); with a ``progress``, call it with
    (simulated time, duration) at every step (drake_servo.progress).

    A run that meets a singular configuration, loses a leg from the image or leaves a stroke
    stops there; the summary then says why (``failure``) and keeps the logs up to that time.
    """
    setup = resolve(loop) if isinstance(loop, Scenario) else loop
    scenario = setup.scenario
    require_observable(setup)
    duration = setup.duration
    if diagram is None:
        diagram = build_servo_diagram(setup, meshcat=meshcat, recording=recording)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.run.simulator, simulator)
    failure: list[str] = []
    report = None if progress is None else (lambda t: progress(t, duration))
    simulator.set_monitor(
        failure_monitor(diagram, setup, failure, scenario.run.max_wall_time_s, report)
    )

    wall_start = time.perf_counter()
    if meshcat is not None:
        meshcat.StartRecording(30.0)
    simulator.Initialize()
    try:
        simulator.AdvanceTo(duration)
    except (SingularConfigurationError, ValueError) as error:
        failure.append(str(error))
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    recorded = {}
    if recording is not None and diagram.HasSubsystemNamed("frame_recorder"):
        recorder = diagram.GetSubsystemByName("frame_recorder")
        recorder.close()
        recorded = {
            "camera_frames": [str(path) for path in recorder.written],
            "video": str(recording.video) if recording.video is not None else None,
        }
    wall_time = time.perf_counter() - wall_start
    context = simulator.get_context()
    run = _Run(
        context.get_time(),
        wall_time,
        simulator.get_num_steps_taken(),
        failure[-1] if failure else None,
    )
    return _result(setup, _logs(diagram, context, setup), run, recorded)


@dc.dataclass
class _Run:
    """How a simulation went: simulated and wall time, steps, and the failure if any."""

    simulated_time_s: float
    wall_time_s: float
    integrator_steps: int
    failure: str | None


def _logs(diagram, context, setup: ServoSetup) -> dict[str, SignalLog]:
    logs = {}
    for name in logged_signals(setup):
        log = diagram.GetSubsystemByName(name).FindLog(context)
        logs[name] = SignalLog(log.sample_times().copy(), log.data().T.copy())
    return logs


def _result(
    setup: ServoSetup, logs: dict[str, SignalLog], run: _Run, recorded: dict
) -> SimulationResult:
    scenario = setup.scenario
    pose_log = logs["pose_log"]
    dof = setup.model.dof
    errors = pose_errors(pose_log.values, setup.goal, dof)
    initial = pose_error(
        pose_from_coordinates(setup.start, dof), pose_from_coordinates(setup.goal, dof)
    )
    final = errors[-1]
    tolerance = setup.tolerance
    converged = run.failure is None and bool(np.all(final <= tolerance))
    feature_error = float(np.linalg.norm(logs["feature_error_log"].values[-1]))
    summary = {
        "robot": setup.robot,
        "law": setup.law,
        "camera": "rendered" if setup.rendered_camera else "analytic",
        "renderer": setup.renderer if setup.rendered_camera else None,
        "supersampling": setup.supersampling if setup.rendered_camera else None,
        "supersampling_region": setup.supersampling_region if setup.rendered_camera else None,
        "shading": setup.shading if setup.rendered_camera else None,
        "antialiasing": setup.antialiasing if setup.rendered_camera else None,
        "gain": setup.gain,
        "adaptive_gain": list(setup.adaptive_gain) or None,
        "joint_sensors": setup.joint_sensors,
        "legs": [i + 1 for i in setup.observed_legs] or None,
        "trial": scenario.trial or None,
        "limb_noise_deg": setup.limb_noise_deg,
        "noise_seed": setup.noise_seed,
        "start": setup.start.tolist(),
        "goal": setup.goal.tolist(),
        "converged": converged,
        "tolerance": tolerance,
        "initial_translation_error_m": initial[0],
        "initial_rotation_error_rad": initial[1],
        "final_translation_error_m": float(final[0]),
        "final_rotation_error_rad": float(final[1]),
        "final_feature_error": feature_error,
        "outcome": outcome(
            converged,
            run.failure,
            feature_error,
            tolerance if scenario.run.feature_tolerance is None else scenario.run.feature_tolerance,
        ),
        "time_to_converge_s": (
            time_to_converge(pose_log.times, errors, tolerance) if converged else None
        ),
        "simulated_time_s": float(run.simulated_time_s),
        "wall_time_s": run.wall_time_s,
        "integrator_steps": run.integrator_steps,
        "failure": run.failure,
        **recorded,
    }
    return SimulationResult(summary=summary, logs=logs, setup=setup)


# A batch crawls when its last CRAWL_STEPS steps together cover less than CRAWL_FRACTION of its
# duration (a healthy ten-second batch takes about 20 steps in all): one loop holds them down (a
# leg at the border of the image, a near-singular configuration). That loop is taken out to run
# alone and the others start again as a batch, as after a loop's singular configuration or a loop
# whose joints left their range; after MAX_BATCH_RESTARTS restarts, every loop left runs alone.
# The criteria count steps, not seconds: the batches stay reproducible.
CRAWL_FRACTION = 1e-2
CRAWL_STEPS = 50
MAX_BATCH_RESTARTS = 8
# The trial step, as a fraction of the duration, by which _step_holder finds the loop to blame.
HOLDER_TRIAL_STEP = 1e-3


def simulate_batch(setups: list[ServoSetup]) -> list[SimulationResult]:
    """Run the loops of set-ups that differ only in their estimates, starts and noise seeds
    together: one diagram whose blocks evaluate every loop at once (diagrams.scenario.
    stacked_setup), integrated with their scenario's simulator; one result per set-up, as
    :func:`simulate` gives it within the integrator's accuracy (the batch takes the steps of its
    most demanding loop, so each loop is integrated at least as accurately as alone).

    A loop that its controller stopped is run again alone with :func:`simulate`: its result and
    failure are then simulate's. So is a loop whose joints left their range, that met a singular
    configuration or that held the batch's steps down (CRAWL_STEPS), the others starting again
    without it; and every loop of a batch that met another error or the wall-time limit.
    """
    if len(setups) == 1:
        return [simulate(setups[0])]
    require_observable(setups[0])  # the true geometry's property, shared by the batch
    wall_start = time.perf_counter()
    members = list(range(len(setups)))
    together: list[SimulationResult | None] = []
    for _ in range(MAX_BATCH_RESTARTS + 1):
        ran = _simulate_together([setups[k] for k in members], wall_start)
        if ran is None:  # no loop to blame: every loop alone
            break
        if isinstance(ran, list):
            together = ran
            break
        members = [k for i, k in enumerate(members) if i not in ran]
        if len(members) <= 1:
            break
    by_member = dict(zip(members, together, strict=False))
    return [by_member.get(k) or simulate(setups[k]) for k in range(len(setups))]


def _simulate_together(
    setups: list[ServoSetup], wall_start: float
) -> list[SimulationResult | None] | set[int] | None:
    """One batched run of ``setups``: per loop its result, or None where it must run alone (its
    controller stopped it); or the loops to take out (joints out of range, a singular
    configuration, the steps held down); or None when the batch failed otherwise."""
    count = len(setups)
    diagram = build_servo_diagram(stacked_setup(setups))
    simulator = Simulator(diagram)
    scenario = setups[0].scenario
    ApplySimulatorConfig(scenario.run.simulator, simulator)
    limit = scenario.run.max_wall_time_s
    duration = setups[0].duration
    model = setups[0].model  # the true robot, shared by the batch
    plant = diagram.GetSubsystemByName("plant")
    joints = plant.GetOutputPort("joint_positions")
    step_times: collections.deque[float] = collections.deque(maxlen=CRAWL_STEPS + 1)
    taken_out: set[int] = set()

    def monitor(root_context):
        if limit is not None and time.perf_counter() - wall_start > limit:
            return EventStatus.ReachedTermination(diagram, "wall-time limit")
        q = joints.Eval(plant.GetMyContextFromRoot(root_context)).reshape(count, -1)
        taken_out.update(np.flatnonzero(~model.joints_in_range(q)).tolist())
        step_times.append(root_context.get_time())
        crawling = (
            len(step_times) == step_times.maxlen
            and step_times[-1] - step_times[0] < CRAWL_FRACTION * duration
        )
        if crawling and not taken_out:
            holder = _step_holder(diagram, root_context, count, HOLDER_TRIAL_STEP * duration)
            taken_out.update([] if holder is None else [holder])
        if taken_out or crawling:
            return EventStatus.ReachedTermination(diagram, "loops to take out of the batch")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    try:
        simulator.AdvanceTo(duration)
    except SingularConfigurationError as error:  # a loop met a singular configuration
        return None if error.sample is None else {error.sample}
    except ValueError:  # a loop met an unreachable configuration, …
        return None
    context = simulator.get_context()
    if context.get_time() < duration:  # stopped by the monitor
        return taken_out or None
    logs = _logs(diagram, context, setups[0])
    wall_time = (time.perf_counter() - wall_start) / count
    run = _Run(context.get_time(), wall_time, simulator.get_num_steps_taken(), None)
    results: list[SimulationResult | None] = []
    for k, setup in enumerate(setups):
        own = {
            name: SignalLog(log.times, log.values.reshape(len(log.times), count, -1)[:, k])
            for name, log in logs.items()
        }
        stopped = np.any(own["status_log"].values < 0.5)
        results.append(None if stopped else _result(setup, own, run, {}))
    return results


def _step_holder(diagram, context, count: int, step: float) -> int | None:
    """The loop of a batch that holds its steps down: the one whose Euler step of ``step`` s
    errs most, by the change of its ẋ over that step (per loop, max |f(x + h f(x)) − f(x)|);
    None when the trial state cannot be evaluated."""
    rates = diagram.EvalTimeDerivatives(context).CopyToVector()
    trial = context.Clone()
    trial.SetContinuousState(context.get_continuous_state_vector().CopyToVector() + step * rates)
    try:
        change = diagram.EvalTimeDerivatives(trial).CopyToVector() - rates
    except SingularConfigurationError as error:
        return error.sample
    except ValueError:
        return None
    return int(np.argmax(np.abs(change).reshape(count, -1).max(axis=1)))
