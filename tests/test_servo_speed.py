"""How fast a robot can be servoed (issue 16, study (b), docs/servo_speed.md): the trackers'
geometric reach between two frames (limb_tracking.tracking_reach, target_detection.dot_reach)
checked against the real trackers on rendered images, and the runs the study is made of."""

from __future__ import annotations

import os

import numpy as np
import pytest

from drake_servo.analysis.servo_speed import DOT_PARAMETERS, fastest, speed_run
from drake_servo.features.limb_tracking import DEFAULT_PARAMETERS, track_limbs, tracking_reach
from drake_servo.features.target_detection import dot_reach, find_dot, predicted_dot_ellipses
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.limb_extractor import grey_image, predicted_limb_tracks
from drake_servo.systems.rendered_camera import build_rendered_camera

RENDERER = os.environ.get("DRAKE_SERVO_TEST_RENDERER", "vtk")
ON_TRUTH_PX = 0.5  # a feature found within this of the truth is measured (px)
DIRECTIONS = 12  # seeded directions of motion
FRACTIONS = (0.5, 0.8, 1.2, 1.6, 2.5)  # of the tracker's nominal reach, at the fastest feature


def _rendered_at_goal(name: str):
    d = load_robot_description(name)
    model, camera = ParallelRobotModel(d), PinholeCamera.from_description(d.camera)
    goal = np.asarray(d.goal)
    rendered = build_rendered_camera(model, camera, renderer=RENDERER)
    context = rendered.CreateDefaultContext()
    rendered.GetInputPort("platform_pose").FixValue(context, goal)
    return model, camera, goal, grey_image(rendered.GetOutputPort("color_image").Eval(context))


def _motions(model, goal, seed: int):
    """Seeded unit directions of the platform's coordinates (angles counted double)."""
    rng = np.random.default_rng(seed)
    for _ in range(DIRECTIONS):
        direction = rng.normal(size=model.dof)
        direction[3:] *= 2.0
        yield direction / np.linalg.norm(direction)


def _distance_to_lines(limbs: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Per leg: the largest distance (px) from the lines ``limbs`` to the ``segments``' ends."""
    ends = np.concatenate([segments, np.ones((*segments.shape[:-1], 1))], -1)
    scale = np.linalg.norm(limbs[..., :2], axis=-1)[..., None]
    return (np.abs(np.einsum("ljk,ljek->lje", limbs, ends)) / scale).max(axis=(1, 2))


def test_the_limb_trackers_reach_is_its_geometric_acceptance():
    """The Gough-Stewart rendered at its goal, tracked from where it was a frame before, the
    platform moved in seeded directions by up to 2.5 times the search's inner range at the
    fastest limb: on every leg clear of the others, the real tracker measures the true lines exactly
    when tracking_reach says it can (a limb split by another leg can fail sooner)."""
    model, camera, goal, gray = _rendered_at_goal("gough-stewart")
    truth = predicted_limb_tracks(model, camera, goal)
    compared, outcomes = 0, set()
    for direction in _motions(model, goal, seed=1):
        step = 0.01 * direction
        per_cm = tracking_reach(predicted_limb_tracks(model, camera, goal - step), truth)[1].max()
        for fraction in FRACTIONS:
            shift = fraction * (np.ceil(DEFAULT_PARAMETERS.search_range) - 1.0) / per_cm
            before = predicted_limb_tracks(model, camera, goal - shift * step)
            reached, _, unoccluded = tracking_reach(before, truth)
            tracks = track_limbs(gray, before)
            measured = tracks.valid & (
                _distance_to_lines(tracks.limbs, truth.segments) < ON_TRUTH_PX
            )
            assert np.array_equal(measured[unoccluded], reached[unoccluded]), (
                fraction,
                tracks.status,
                reached,
            )
            compared += int(unoccluded.sum())
            outcomes |= set(reached[unoccluded].tolist())
    assert compared >= 100 and outcomes == {True, False}


def test_the_dot_detectors_reach_is_its_geometric_acceptance():
    """The Par4's target rendered at its goal, each dot searched in the window of where it was a
    frame before (moved by up to 2.5 times the search margin at the fastest dot): find_dot
    finds it on its true centre when dot_reach says it does, in at least 99 % of the cases
    (measured with 30 directions and 6 fractions: 1616 of 1620; the rest lie at the window's
    edge)."""
    model, camera, goal, gray = _rendered_at_goal("par4")

    def rims(x):
        R_CP, p_CP = analytic_target_pose(model, camera, x)
        points, radius = model.target_points_P, model.target_dot_radius
        return predicted_dot_ellipses(camera.K, R_CP, p_CP, points, radius)[0]

    truth = rims(goal)
    agree, total, outcomes = 0, 0, set()
    for direction in _motions(model, goal, seed=2):
        step = 0.005 * direction
        per_step = dot_reach(rims(goal - step), truth, DOT_PARAMETERS)[1].max()
        for fraction in FRACTIONS:
            before = rims(goal - fraction * DOT_PARAMETERS.search_margin / per_step * step)
            found, _ = dot_reach(before, truth, DOT_PARAMETERS)
            for k, rim in enumerate(before):
                centre, _ = find_dot(gray, rim, DOT_PARAMETERS)
                measured = (
                    centre is not None
                    and np.linalg.norm(centre - truth[k].mean(axis=0)) < ON_TRUTH_PX
                )
                agree += measured == found[k]
                total += 1
            outcomes |= set(found.tolist())
    assert agree >= 0.99 * total and outcomes == {True, False}


def test_the_feature_motion_per_frame_grows_with_the_gain_until_the_features_are_lost():
    """Kinematic Gough-Stewart at 30 Hz with one frame of latency: at λ·T = 0.1 the limbs stay
    within the tracker's reach and the loop converges; at 0.3 they jump out of it at the
    first frame, three times as far."""
    slow = speed_run("gough-stewart", "limbs", 30.0, 0.1, "kinematic")
    fast = speed_run("gough-stewart", "limbs", 30.0, 0.3, "kinematic")
    assert slow["servoable"] and slow["converged"]
    assert slow["feature_motion_px"] <= slow["feature_reach_px"] < fast["feature_motion_px"]
    assert fast["features_lost_at_frame"] == 1 and not fast["servoable"]
    assert fast["feature_motion_px"] == pytest.approx(3.0 * slow["feature_motion_px"], rel=0.1)


def test_the_dynamic_plant_reports_its_drives_and_the_nacelles_motion():
    """A dynamic Par4 pose run at 500 Hz: servoable, its drives within their effort limits
    (Drake's actuator limit), with the nacelle's peak speed and acceleration recorded."""
    run = speed_run("par4", "pose", 500.0, 0.02, "dynamic")
    assert run["servoable"], run
    assert 0.0 < run["effort_ratio"] <= 1.0 + 1e-2
    assert run["peak_speed_m_s"] > 0.1 and run["peak_acceleration_m_s2"] > 10.0


def test_the_fastest_servoable_gain_is_below_the_first_that_is_not():
    runs = [
        {"gain_period": g, "servoable": ok}
        for g, ok in ((0.3, False), (0.1, True), (0.2, True), (0.5, True))
    ]
    assert fastest(runs)["gain_period"] == 0.2
    assert fastest([{"gain_period": 0.1, "servoable": False}]) is None
