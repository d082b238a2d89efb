"""A robot file's trials (the thesis's experiments, ``trials:`` in the file) run in simulation
and set beside the errors the thesis reports for them (docs/robots/<robot>.md)."""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, Scenario, ServoSetup, resolve
from drake_servo.features.pose import target_pose_error
from drake_servo.robots.camera import PinholeCamera, UnifiedCamera
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose

PATH_POINTS = 6


def path_image_margin(
    model: ParallelRobotModel, camera: PinholeCamera, start, goal, points: int = PATH_POINTS
) -> float:
    """The smallest distance (px) of a leg end to the image border along the straight path from
    ``start`` to ``goal`` in coordinates; −inf when one is outside the field of view (for a
    pinhole: behind the camera, or within 5 cm of its plane)."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    worst = np.inf
    for s in np.linspace(0.0, 1.0, points):
        legs = model.legs(start + s * (goal - start), X_FB=camera.X_CB)
        for ends in (legs.p_FA1, legs.p_FA2):
            pinhole = not isinstance(camera, UnifiedCamera)
            uv = camera.pixels(ends)
            if np.any(np.isnan(uv)) or (pinhole and np.any(ends[:, 2] <= 0.05)):
                return -np.inf
            u, v = uv.T
            worst = min(worst, float(np.min([u, camera.width - u, v, camera.height - v])))
    return worst


def target_error(setup: ServoSetup, x) -> tuple[float, np.ndarray]:
    """The pose law's error s (2.6) at coordinates x against the goal: ‖ᶜp_P* − ᶜp_P‖ (m, the
    norm of the thesis's ᵐt_m*) and θu of ᴾR_P* (rad, in the target frame)."""
    model, camera = setup.model, setup.camera
    s = target_pose_error(
        *analytic_target_pose(model, camera, np.asarray(x, dtype=float)),
        *analytic_target_pose(model, camera, setup.goal),
    )
    return float(np.linalg.norm(s[:3])), s[3:]


@dc.dataclass
class TrialRun:
    """One law run on one trial, exact geometry, analytic camera."""

    law: str
    gain: float
    converged: bool
    outcome: str
    final_translation_m: float
    final_rotation_rad: float
    final_feature_error: float
    final_twist: float
    failure: str | None


@dc.dataclass
class TrialReport:
    """A trial: its poses, the pose law's initial error, the image margin along its path, and
    runs of the laws."""

    name: str
    start: list[float]
    goal: list[float]
    source: str
    reported: dict | None
    initial_translation_m: float
    initial_theta_u_rad: list[float]
    image_margin_px: float
    runs: list[TrialRun]


def run_trial(robot: str, name: str, laws: tuple[str, ...] = ()) -> TrialReport:
    """Run a trial with its own law and gain, then with each of ``laws`` at λ = 1."""
    setup = resolve(Scenario(robot=robot, trial=name, law=LawConfig(name="pose")))
    trial = load_robot_description(robot).trials[name]
    translation, theta_u = target_error(setup, setup.start)
    runs = []
    for law, gain in [(trial.law, trial.gain), *((law, 1.0) for law in laws)]:
        result = simulate(Scenario(robot=robot, trial=name, law=LawConfig(name=law, gain=gain)))
        summary = result.summary
        twist = result.logs["twist_log"].values[-1]
        runs.append(
            TrialRun(
                law=law,
                gain=gain,
                converged=summary["converged"],
                outcome=summary["outcome"],
                final_translation_m=summary["final_translation_error_m"],
                final_rotation_rad=summary["final_rotation_error_rad"],
                final_feature_error=summary["final_feature_error"],
                final_twist=float(np.linalg.norm(twist)),
                failure=summary["failure"],
            )
        )
    return TrialReport(
        name=name,
        start=setup.start.tolist(),
        goal=setup.goal.tolist(),
        source=trial.source,
        reported=dc.asdict(trial.reported) if trial.reported else None,
        initial_translation_m=translation,
        initial_theta_u_rad=theta_u.tolist(),
        image_margin_px=path_image_margin(setup.model, setup.camera, setup.start, setup.goal),
        runs=runs,
    )
