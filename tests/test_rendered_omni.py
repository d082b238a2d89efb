"""The rendered omnidirectional camera (issue 19): the cube of perspective renders remapped to the
unified model, the limbs' great circles measured in its images, and the rendered omni loop."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from drake_servo.analysis.simulation import simulate
from drake_servo.analysis.visibility import workspace_sample
from drake_servo.diagrams.rendered import measure_target
from drake_servo.diagrams.scenario import LawConfig, RenderedCameraConfig, RunConfig, Scenario
from drake_servo.features.limb_tracking import LegStatus
from drake_servo.features.omni_limb_tracking import (
    measure_sphere_limbs,
    predicted_sphere_limbs,
    robust_great_circle,
)
from drake_servo.features.target_detection import TargetStatus
from drake_servo.math.rotation import theta_u_from_rotation
from drake_servo.robots.camera import camera_from_description
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.camera_frames import (
    ARC_POINTS,
    FrameRecording,
    desired_curves,
    limb_curves,
)
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.omni_limb_extractor import image_limbs_of_normals
from drake_servo.systems.rendered_omni_camera import (
    FACE_ROTATIONS,
    MARGIN,
    build_rendered_omni_camera,
    cube_map,
    face_camera,
)

ROBOT = "gough-stewart-omni"


@functools.cache
def robot(name: str = ROBOT):
    d = load_robot_description(name)
    return d, ParallelRobotModel(d), camera_from_description(d.camera)


def test_every_seen_pixel_is_found_inside_a_face_along_its_own_direction():
    _, _, camera = robot()
    small = camera.scaled(0.25)
    cubes = cube_map(small)
    assert set(cubes.faces) == {"front", "right", "left", "down", "up"}  # 105°: no back face
    size = cubes.face_size
    slot = np.floor(cubes.map_x[cubes.seen] / size).astype(int)
    u = cubes.map_x[cubes.seen] - slot * size
    v = cubes.map_y[cubes.seen]
    assert np.all((u >= MARGIN - 0.5) & (u <= size - 1 - MARGIN + 0.5))
    assert np.all((v >= MARGIN - 0.5) & (v <= size - 1 - MARGIN + 0.5))
    # back from the face pixel to a direction, and on to the omni pixel: the same pixel
    rows, columns = np.nonzero(cubes.seen)
    pick = np.random.default_rng(0).choice(len(rows), 500, replace=False)
    for k in pick:
        r, c = rows[k], columns[k]
        face = cubes.faces[int(cubes.map_x[r, c] // size)]
        K = face_camera(small, face, size).K
        pixel = np.array([cubes.map_x[r, c] % size, cubes.map_y[r, c], 1.0])
        direction = FACE_ROTATIONS[face] @ (np.linalg.inv(K) @ pixel)
        np.testing.assert_allclose(small.pixels(direction)[0], [c, r], atol=2e-3)


def test_image_limbs_of_measured_normals_give_them_back():
    d, model, camera = robot()
    normals, ends, _ = predicted_sphere_limbs(model, camera, np.asarray(d.start))
    tilted = normals + 0.01 * np.random.default_rng(1).normal(size=normals.shape)
    tilted /= np.linalg.norm(tilted, axis=-1, keepdims=True)
    image = image_limbs_of_normals(camera, tilted, ends)
    np.testing.assert_allclose(camera.limb_features.measured(image), tilted, atol=1e-12)


def test_a_great_circle_is_fitted_through_outliers():
    rng = np.random.default_rng(2)
    n = np.array([0.3, -0.4, 0.8])
    n /= np.linalg.norm(n)
    a = np.cross(n, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    angles = np.linspace(0.2, 1.2, 60)
    points = np.cos(angles)[:, None] * a + np.sin(angles)[:, None] * b
    points += 1e-5 * rng.normal(size=points.shape)
    points[::7] += 0.05 * rng.normal(size=points[::7].shape)  # outliers
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    normal, _, inliers = robust_great_circle(points)
    assert np.degrees(np.arccos(abs(normal @ n))) < 2e-3
    assert not inliers[::7].any() and inliers.sum() >= 50


@pytest.fixture(scope="module")
def omni_images():
    """(coordinates, grey image) at the goal and two poses about it, supersampling 1."""
    d, model, camera = robot()
    diagram = build_rendered_omni_camera(model, camera)
    context = diagram.CreateDefaultContext()
    half = np.r_[np.full(3, 0.05), np.full(3, 0.15)]
    poses = [np.asarray(d.goal), *workspace_sample(model, d.goal, half, 2, 7)[0]]
    images = []
    for x in poses:
        diagram.GetInputPort("platform_pose").FixValue(context, x)
        images.append((x, grey_image(diagram.GetOutputPort("color_image").Eval(context))))
    return images


def test_limbs_measured_in_rendered_omni_images_are_the_true_great_circles(omni_images):
    """From the true prediction, every leg measured; normals within the thesis's noise level
    (median < 0.05°, 95th percentile < 0.2°, issue 19's acceptance; docs/omni.md measures 100
    poses with supersampling 2)."""
    _, model, camera = robot()
    errors = []
    for x, grey in omni_images:
        predicted, ends, axes = predicted_sphere_limbs(model, camera, x)
        normals, status = measure_sphere_limbs(
            grey, camera, predicted, ends, axes, model.leg_radius
        )
        assert np.all(status == LegStatus.VALID)
        errors += list(np.degrees(np.arccos(np.clip(np.sum(normals * predicted, -1), -1, 1))))
    assert np.median(errors) < 0.05 and np.percentile(errors, 95) < 0.2


def test_edge_points_of_a_rendered_limb_lie_on_its_great_circle(omni_images):
    """The lifted edge points fit the true plane within a pixel's angle (the rendered conics
    are the unified model's)."""
    _, model, camera = robot()
    x, grey = omni_images[0]
    predicted, ends, axes = predicted_sphere_limbs(model, camera, x)
    normals, _ = measure_sphere_limbs(grey, camera, predicted, ends, axes, model.leg_radius)
    pixel_angle = 1.0 / camera.K[0, 0]
    points = camera.limb_features.lifted(
        image_limbs_of_normals(camera, normals, ends).reshape(-1, 2)
    )
    assert np.max(np.abs(np.sum(points.reshape(-1, 2, 3) * predicted.reshape(-1, 1, 3), -1))) < (
        pixel_angle
    )


def test_the_target_pose_is_measured_in_rendered_omni_images(omni_images):
    """The dots found, their centroids corrected and their PnP solved through the unified model:
    within 1 mm and 0.5° of the true pose (supersampling 1), reprojected within 0.1 px
    (docs/omni.md measures 100 poses at supersampling 2)."""
    _, model, camera = robot()
    for x, grey in omni_images:
        estimate = measure_target(grey, model, camera, x)
        R_CP, p_CP = analytic_target_pose(model, camera, x)
        assert estimate.status == TargetStatus.VALID
        assert np.linalg.norm(estimate.p_CP - p_CP) < 1e-3
        assert np.degrees(np.linalg.norm(theta_u_from_rotation(estimate.R_CP.T @ R_CP))) < 0.5
        assert estimate.reprojection_rms < 0.1


def test_an_omni_cameras_limbs_and_desired_limbs_are_drawn_along_their_great_circles():
    d, model, camera = robot()
    normals, ends, _ = predicted_sphere_limbs(model, camera, np.asarray(d.start))
    curves = limb_curves(camera, image_limbs_of_normals(camera, normals, ends))
    assert curves.shape == (6, 2, ARC_POINTS, 2) and np.all(np.isfinite(curves))
    lifted = camera.limb_features.lifted(curves)
    assert np.max(np.abs(np.sum(lifted * normals[:, :, None, :], axis=-1))) < 1e-12
    desired = desired_curves(camera, normals, camera.width, camera.height)
    assert len(desired) == 12
    for n, curve in zip(normals.reshape(-1, 3), desired, strict=True):
        seen = curve[np.all(np.isfinite(curve), axis=-1)]
        assert len(seen) > 10  # each circle partly in the field of view
        assert np.max(np.abs(camera.limb_features.lifted(seen) @ n)) < 1e-12


# Both runs are slow-marked (CI time: 1–2 min each on this machine; the omni study runs them,
# docs/omni.md); the pose law's also records frames and a video.
@pytest.mark.slow
@pytest.mark.parametrize("law", ["limbs", "pose"])
def test_the_rendered_omni_loops_converge(law, tmp_path):
    """The limb and pose laws through rendered omni images: within 1 mm and 0.1° (issue 19's
    acceptance), every leg and the target measured at every frame; the pose law's run records
    its frames (the limbs' arcs, the desired circles and the dots drawn) and a video."""
    recording = None
    if law == "pose":
        recording = FrameRecording(tmp_path, (0.0, 3.0), tmp_path / "run.avi")
    result = simulate(
        Scenario(
            robot=ROBOT,
            law=LawConfig(name=law, gain=2.5),
            camera=RenderedCameraConfig(supersampling=1),
            run=RunConfig(duration=3.0),
        ),
        recording=recording,
    )
    if recording is not None:
        frames = sorted(tmp_path.glob("camera_frame_*.png"))
        assert len(frames) == 2 and all(f.stat().st_size > 10_000 for f in frames)
        assert (tmp_path / "run.avi").stat().st_size > 100_000
    s = result.summary
    assert s["failure"] is None
    assert s["final_translation_error_m"] < 1e-3
    assert np.degrees(s["final_rotation_error_rad"]) < 0.1
    assert result.logs["visibility_log"].values.min() == 1.0
    # never stopped: the pose law would stop the robot at a frame whose target is not measured
    assert result.logs["status_log"].values.min() > 0.5
