"""The rendered closed loop (issue 4): the target's pose from pixels (dots + PnP), the loops
servoed on features measured in rendered images, and lost features in the rendered loop.

Ground truth: the analytic target pose at the true configuration, and the analytic-camera run of
the same scenario (the extraction itself never reads the renderer's label or depth images).
"""

from __future__ import annotations

import dataclasses as dc
import json
import os

import numpy as np
import pytest

from drake_servo.analysis.simulation import simulate
from drake_servo.cli import main
from drake_servo.diagrams.rendered import rendered_goal_features
from drake_servo.diagrams.scenario import (
    CAMERAS,
    AnalyticCameraConfig,
    LawConfig,
    NoiseConfig,
    RenderedCameraConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    ScenarioError,
    load_scenario,
    resolve,
)
from drake_servo.features.target_detection import TargetStatus, estimate_target_pose
from drake_servo.math.pose import pose_error, pose_from_coordinates
from drake_servo.robots.camera import PinholeCamera, camera_pose_looking_at
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.camera_frames import FrameRecording
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.rendered_camera import build_rendered_camera

# The rendered loops: gain and duration so that a 10 cm start error falls below 1 mm.
GAIN, DURATION, FRAME_RATE = 2.5, 3.0, 30.0
# How far the rendered run may stray from the analytic one (m, rad).
TRAJECTORY_TRANSLATION, TRAJECTORY_ROTATION = 2e-3, np.radians(0.25)


def rotation_angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


@pytest.fixture(scope="module")
def close_target_camera():
    """The Gough-Stewart seen by a camera 0.45 m from its target (the thesis's distance)."""
    d = load_robot_description("gough-stewart")
    model = ParallelRobotModel(d)
    camera = PinholeCamera.from_description(d.camera)
    _, p_BP = model.target_pose(np.asarray(d.goal))
    offset = np.array([0.25, -0.15, 0.34])
    camera = dc.replace(camera, X_BC=camera_pose_looking_at(p_BP + offset, p_BP, [0, 0, 1]))
    assert np.linalg.norm(offset) == pytest.approx(0.45, abs=0.01)
    return model, camera, np.asarray(d.goal)


def test_target_pose_from_pixels_is_accurate_at_the_thesis_distance(close_target_camera):
    """Acceptance 2: over random poses, predicted from a pose 4 mm and 0.6° away (one frame of
    motion), median errors < 1 mm and < 0.1°."""
    model, camera, goal = close_target_camera
    renderer = build_rendered_camera(model, camera)
    context = renderer.CreateDefaultContext()
    rng = np.random.default_rng(4)
    translation, rotation = [], []
    for _ in range(40):
        x = goal + np.r_[rng.uniform(-0.04, 0.04, 3), rng.uniform(-0.15, 0.15, 3)]
        renderer.GetInputPort("platform_pose").FixValue(context, x)
        grey = grey_image(renderer.GetOutputPort("color_image").Eval(context))
        R_CP, p_CP = analytic_target_pose(model, camera, x)
        guess = x + np.r_[rng.uniform(-0.004, 0.004, 3), rng.uniform(-0.01, 0.01, 3)]
        estimate = estimate_target_pose(
            grey,
            camera.K,
            model.target_points_P,
            model.target_dot_radius,
            *analytic_target_pose(model, camera, guess),
        )
        assert estimate.status == TargetStatus.VALID
        translation.append(np.linalg.norm(estimate.p_CP - p_CP))
        rotation.append(rotation_angle(estimate.R_CP.T @ R_CP))
    assert np.median(translation) < 1e-3 and np.median(rotation) < np.radians(0.1)
    assert np.max(translation) < 3e-3 and np.max(rotation) < np.radians(0.3)


def test_a_partly_seen_target_is_reported_not_measured(close_target_camera):
    """Part of the pattern out of the image: no pose is returned as measured."""
    model, camera, goal = close_target_camera
    K = camera.K.copy()
    R_CP, p_CP = analytic_target_pose(model, camera, goal)
    u = camera.pixels(model.target_points_P @ R_CP.T + p_CP)[:, 0]
    K[0, 2] -= np.min(u) - 5.0  # the leftmost dot's centre 5 px from the left border
    shifted = dc.replace(camera, K=K)
    renderer = build_rendered_camera(model, shifted)
    context = renderer.CreateDefaultContext()
    renderer.GetInputPort("platform_pose").FixValue(context, goal)
    grey = grey_image(renderer.GetOutputPort("color_image").Eval(context))
    estimate = estimate_target_pose(
        grey,
        K,
        model.target_points_P,
        model.target_dot_radius,
        *analytic_target_pose(model, shifted, goal),
    )
    assert estimate.status == TargetStatus.OUT_OF_IMAGE
    np.testing.assert_array_equal(estimate.R_CP, analytic_target_pose(model, shifted, goal)[0])


def loop_scenario(robot: str, law: str, camera: str) -> Scenario:
    return Scenario(
        robot=robot,
        law=LawConfig(name=law, gain=GAIN),
        camera=CAMERAS[camera](),
        sampling=SamplingConfig(frame_rate_hz=FRAME_RATE),
        run=RunConfig(duration=DURATION, tolerance=1e-3),
    )


@pytest.mark.parametrize(
    ("robot", "law"), [("gough-stewart", "limbs"), ("gough-stewart", "pose"), ("par4", "limbs")]
)
def test_rendered_loops_converge_near_the_analytic_run(robot, law, tmp_path):
    """Acceptance 3: from the default start, final errors < 1 mm and < 0.1°, the trajectory
    within 2 mm and 0.25° of the analytic camera's run sampled at the same frame rate (so that
    the difference is what the pixels measure, not the sampling); frames and a video are
    written."""
    analytic = simulate(
        loop_scenario(robot, law, "analytic").updated(
            {"camera": AnalyticCameraConfig(sampled=True)}
        )
    )
    recording = FrameRecording(tmp_path, (0.0, DURATION / 2, DURATION), tmp_path / "run.avi")
    rendered = simulate(loop_scenario(robot, law, "rendered"), recording=recording)
    s = rendered.summary
    assert s["failure"] is None, s
    assert s["final_translation_error_m"] < 1e-3, s
    assert s["final_rotation_error_rad"] < np.radians(0.1), s
    assert rendered.logs["visibility_log"].values.all()

    dof = rendered.setup.model.dof
    a, b = analytic.logs["pose_log"], rendered.logs["pose_log"]
    deviations = []
    for t, x in zip(b.times, b.values, strict=True):
        x_analytic = np.array([np.interp(t, a.times, a.values[:, k]) for k in range(dof)])
        deviations.append(
            pose_error(pose_from_coordinates(x, dof), pose_from_coordinates(x_analytic, dof))
        )
    deviations = np.array(deviations)
    assert deviations[:, 0].max() < TRAJECTORY_TRANSLATION
    assert deviations[:, 1].max() < TRAJECTORY_ROTATION

    frames = sorted(tmp_path.glob("camera_frame_*.png"))
    assert len(frames) == 3 and all(f.stat().st_size > 10_000 for f in frames)
    assert (tmp_path / "run.avi").stat().st_size > 100_000
    assert s["camera_frames"] == [str(f) for f in frames]


def test_a_leg_leaving_the_image_mid_run_is_dropped_in_the_rendered_loop():
    """Acceptance 4: the image shifted 325 px to the right, most of leg 2 leaves it as the
    platform moves to (6, 6, 52) cm: the extractor reports it OUT_OF_IMAGE, the controller goes
    on with the other five legs (its desired limbs, not measurable at the goal, are the
    predicted ones) and the loop converges."""
    scenario = loop_scenario("gough-stewart", "limbs", "rendered").updated(
        {"goal": [0.06, 0.06, 0.52, 0, 0, 0]}
    )
    setup = resolve(scenario)
    K = setup.camera.K.copy()
    K[0, 2] += 325.0
    camera = dc.replace(setup.camera, K=K)
    # Unchecked on purpose (dc.replace, not with_camera): leg 2 leaves this camera's image.
    setup = dc.replace(setup, camera=camera, estimated_camera=camera)
    taught = rendered_goal_features(setup)
    assert taught.measured_legs.tolist() == [True, False, True, True, True, True]

    result = simulate(setup)
    validity = result.logs["visibility_log"].values
    assert validity[0].all(), "every leg is measured at the start"
    assert not validity[-1, 1] and validity[-1, [0, 2, 3, 4, 5]].all()
    lost = result.logs["visibility_log"].times[np.flatnonzero(validity[:, 1] < 0.5)[0]]
    assert 0.0 < lost < DURATION / 2
    s = result.summary
    assert s["failure"] is None, s
    assert s["final_translation_error_m"] < 1e-3 and s["final_rotation_error_rad"] < np.radians(0.2)


def test_rendered_camera_refuses_analytic_noise():
    with pytest.raises(ScenarioError, match="noise comes from its pixels"):
        resolve(Scenario(camera=RenderedCameraConfig(), noise=NoiseConfig(limb_noise_deg=0.2)))
    with pytest.raises(ScenarioError, match="camera"):
        load_scenario(data="camera: !StereoCameraConfig {}")


def test_teaching_a_pose_law_without_the_target_in_the_goal_image_is_a_clear_error():
    setup = resolve(Scenario(law=LawConfig(name="pose"), camera=RenderedCameraConfig()))
    X_BC = camera_pose_looking_at(setup.camera.X_BC.translation(), [5.0, 5.0, 0.0], [0, 0, 1])
    camera = dc.replace(setup.camera, X_BC=X_BC)  # looking away from the robot
    with pytest.raises(ScenarioError, match="target is not measured in the goal image"):
        # Unchecked on purpose (dc.replace): with_camera would refuse this camera at once.
        rendered_goal_features(dc.replace(setup, camera=camera, estimated_camera=camera))


def test_cli_rendered_run_writes_frames_and_a_video(tmp_path, capsys):
    """``simulate --camera rendered --out DIR --video FILE``: five frames with the features
    drawn, an MJPEG video, the summary naming them; ``linearize`` refuses the rendered camera."""
    video = tmp_path / "run.avi"
    argv = ["simulate", "--robot", "par4", "--camera", "rendered", "--duration", "0.3"]
    assert main([*argv, "--out", str(tmp_path), "--video", str(video), "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["camera"] == "rendered" and summary["failure"] is None
    assert summary["exit_reason"] == "did not converge within the tolerance"  # 0.3 s
    assert summary["tolerance"] == 2e-3  # the rendered camera's default
    frames = summary["camera_frames"]
    assert len(frames) == 5 and all(os.path.getsize(f) > 10_000 for f in frames)
    assert summary["video"] == str(video) and video.stat().st_size > 50_000
    assert main(["linearize", "--camera", "rendered"]) == 2
    assert "cannot be linearized" in capsys.readouterr().err
