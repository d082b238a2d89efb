"""How fast a robot can be servoed (issue 16, docs/servo_speed.md): one run of a sampled loop at a
gain λ and a frame rate, on the kinematic or the dynamic plant, and what limits it.

A camera sampled at 1/T measures its features once per frame, and the rendered pipeline's
trackers look for each feature near where the previous frame saw it: a limb's edges within
± ``search_range`` px of its previous line (features.limb_tracking), a dot inside a window
``search_margin`` px around its previous rim (features.target_detection). A feature that moves
farther between two frames is lost, however good the law. Whether it is comes from the
trackers' geometric acceptance (limb_tracking.tracking_reach, target_detection.dot_reach),
applied to the true features at consecutive frames of the run. So a run is *servoable* when it
converges and no feature is lost that way; the other limits (the drives' velocity and effort,
the loop's stability) show in how it converges.
"""

from __future__ import annotations

import itertools

import numpy as np

from drake_servo.analysis.simulation import (
    pose_errors,
    simulate,
    time_to_converge,
)
from drake_servo.diagrams.scenario import (
    AnalyticCameraConfig,
    DynamicPlantConfig,
    KinematicPlantConfig,
    LawConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    resolve,
)
from drake_servo.features.limb_tracking import DEFAULT_PARAMETERS, tracking_reach
from drake_servo.features.target_detection import (
    DotDetectionParameters,
    dot_reach,
    predicted_dot_ellipses,
)
from drake_servo.systems.camera import analytic_leg_visibility, analytic_target_pose
from drake_servo.systems.limb_extractor import predicted_limb_tracks

# Converged: within 0.1 mm and 1e-3 rad (0.057°) of the goal (ours: a real robot's precision;
# the dynamic plant's friction leaves a few hundredths of a mm, docs/friction.md).
SPEED_TOLERANCE = np.array([1e-4, 1e-3])
MIN_DURATION = 1.0  # s: runs last 15/λ, at least this
DOT_PARAMETERS = DotDetectionParameters()
# The trackers' nominal reach between two frames (px), for the docs.
FEATURE_REACH_PX = {
    "limbs": DEFAULT_PARAMETERS.search_range,
    "directions": DEFAULT_PARAMETERS.search_range,
    "pose": DOT_PARAMETERS.search_margin,
}


def resampled(log, step: float) -> np.ndarray:
    """A logged signal at the instants 0, step, 2 step, … of its run (interpolated): the pose at
    the camera's frames, or at the dynamic plant's steps."""
    times = np.arange(0.0, log.times[-1] + 1e-12, step)
    return np.column_stack([np.interp(times, log.times, column) for column in log.values.T])


def limbs_across_frames(model, camera, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per frame after the first: whether a leg seen in both frames and reachable at rest was
    lost by the motion (tracking_reach), and the largest site offset (px) of those legs."""
    frames = [
        (predicted_limb_tracks(model, camera, x), analytic_leg_visibility(model, camera, x))
        for x in poses
    ]
    lost, motion = [], []
    for (before, was_seen), (now, seen) in itertools.pairwise(frames):
        reached, offsets, _ = tracking_reach(before, now)
        kept = seen & was_seen & tracking_reach(before, before)[0]
        lost.append(bool(np.any(kept & ~reached)))
        motion.append(float(offsets[kept].max(initial=0.0)))
    return np.array(lost, dtype=bool), np.array(motion)


def dots_across_frames(model, camera, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per frame after the first: whether a target dot was lost (dot_reach), and the largest
    motion (px) of a dot's image centre."""
    rims = []
    for x in poses:
        R_CP, p_CP = analytic_target_pose(model, camera, x)
        rims.append(
            predicted_dot_ellipses(
                camera.K, R_CP, p_CP, model.target_points_P, model.target_dot_radius
            )[0]
        )
    lost, motion = [], []
    for before, now in itertools.pairwise(rims):
        found, moved = dot_reach(before, now, DOT_PARAMETERS)
        lost.append(not found.all())
        motion.append(float(moved.max()))
    return np.array(lost, dtype=bool), np.array(motion)


def features_across_frames(setup, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The law's features between consecutive frames: limbs, or the pose law's dots."""
    if setup.law == "pose":
        return dots_across_frames(setup.model, setup.camera, poses)
    return limbs_across_frames(setup.model, setup.camera, poses)


def speed_run(
    robot: str,
    law: str,
    frame_rate_hz: float,
    gain_period: float,
    plant: str,
    latency_frames: int = 1,
    friction: bool = True,
) -> dict:
    """The sampled loop of ``robot`` and ``law`` at λ = ``gain_period`` × frame rate, from the
    robot file's start for max(15/λ, MIN_DURATION) s, on ``plant`` ("kinematic" or "dynamic",
    with the file's friction, drive limits and loops): its summary, whether and when a feature
    was lost between two frames (:func:`features_across_frames`) and their largest motion, the
    drives' use of their limits and (dynamic plant) the nacelle's largest speed and
    acceleration."""
    gain = gain_period * frame_rate_hz
    scenario = Scenario(
        robot=robot,
        law=LawConfig(name=law, gain=gain),
        plant=DynamicPlantConfig(friction=friction)
        if plant == "dynamic"
        else KinematicPlantConfig(),
        camera=AnalyticCameraConfig(sampled=True),
        sampling=SamplingConfig(frame_rate_hz=frame_rate_hz, latency_frames=latency_frames),
        run=RunConfig(duration=max(15.0 / gain, MIN_DURATION)),
    )
    setup = resolve(scenario)
    result = simulate(setup)
    summary = result.summary
    log = result.logs["pose_log"]
    errors = pose_errors(log.values, setup.goal, setup.model.dof)
    converged = summary["failure"] is None and bool(np.all(errors[-1] <= SPEED_TOLERANCE))
    lost_at, motion = features_across_frames(setup, resampled(log, 1.0 / frame_rate_hz))
    lost = np.flatnonzero(lost_at)
    dynamics = setup.model.dynamics
    limits = _drive_limits(setup.model, dynamics, "velocity_limit")
    commanded = np.abs(result.logs["joint_velocity_log"].values).max(axis=0)
    report = {
        "robot": robot,
        "law": law,
        "plant": plant,
        "frame_rate_hz": frame_rate_hz,
        "latency_frames": latency_frames,
        "gain_period": gain_period,
        "gain": gain,
        "converged": converged,
        "time_to_converge_s": (
            time_to_converge(log.times, errors, SPEED_TOLERANCE) if converged else None
        ),
        "final_translation_error_m": summary["final_translation_error_m"],
        "final_rotation_error_rad": summary["final_rotation_error_rad"],
        "failure": summary["failure"],
        "feature_motion_px": float(motion.max(initial=0.0)),
        "feature_reach_px": FEATURE_REACH_PX[law],
        "features_lost_at_frame": int(lost[0]) + 1 if lost.size else None,
        "servoable": bool(converged and not lost.size),
        "commanded_velocity_ratio": float(np.max(commanded / limits)),
    }
    if plant == "dynamic":
        h = dynamics.time_step
        positions = resampled(log, h)[:, :3]
        velocity = np.diff(positions, axis=0) / h
        acceleration = np.diff(velocity, axis=0) / h
        efforts = _drive_limits(setup.model, dynamics, "effort_limit")
        report |= {
            "effort_ratio": float(np.max(np.abs(result.logs["effort_log"].values) / efforts)),
            "peak_speed_m_s": float(np.linalg.norm(velocity, axis=1).max()),
            "peak_acceleration_m_s2": float(np.linalg.norm(acceleration, axis=1).max()),
        }
    return report


def _drive_limits(model, dynamics, field: str) -> np.ndarray:
    """A joint-loop limit per drive, in q's order (a second actuator after its leg's first)."""
    per_leg = [getattr(dynamics.joint_loop, field)]
    if model.has_second_actuator:
        per_leg.append(getattr(dynamics.second_joint_loop, field))
    return np.tile(per_leg, model.leg_count)


def fastest(runs: list[dict]) -> dict | None:
    """Of runs at increasing gains, the servoable one with the largest gain below the first
    that is not servoable (None: not even the lowest)."""
    best = None
    for run in sorted(runs, key=lambda r: r["gain_period"]):
        if not run["servoable"]:
            break
        best = run
    return best


def what_stops(run: dict) -> str:
    """Why a run is not servoable, in a few words."""
    if run["features_lost_at_frame"] is not None:
        return (
            f"features lost at frame {run['features_lost_at_frame']} "
            f"(up to {run['feature_motion_px']:.0f} px per frame)"
        )
    if run["failure"]:
        return "stopped: " + run["failure"].split(": ", 1)[-1][:60]
    left = f"{1e3 * run['final_translation_error_m']:.2g} mm"
    if run["final_rotation_error_rad"] > SPEED_TOLERANCE[1]:
        left += f", {np.degrees(run['final_rotation_error_rad']):.2g}°"
    return f"not converged: {left} left"
