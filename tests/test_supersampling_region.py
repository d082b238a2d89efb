"""Supersampling where the measurement reads (systems.rendered_camera.TargetSupersampler), the
rendered loop's measurements by law (diagrams.rendered), and the automatic engine choice
(rendering.engines), issue 17."""

from __future__ import annotations

import dataclasses as dc
import functools
import os

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_servo.analysis.simulation import simulate
from drake_servo.cli import main
from drake_servo.diagrams.rendered import measure_target
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    resolve,
)
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.features.target_detection import TargetStatus
from drake_servo.math.pose import pose_error
from drake_servo.rendering import engines
from drake_servo.robots.camera import PinholeCamera, camera_pose_looking_at
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.rendered_camera import (
    TARGET_WINDOW_MARGIN_PX,
    TARGET_WINDOW_STEP_PX,
    build_rendered_camera,
)

RENDERER = os.environ.get("DRAKE_SERVO_TEST_RENDERER", "vtk")


@pytest.fixture(scope="module")
def gough_stewart():
    d = load_robot_description("gough-stewart")
    return ParallelRobotModel(d), PinholeCamera.from_description(d.camera), d


def rendered_image(model, camera, x, **options):
    """(RGB image as integers, grey image, diagram, context) of the rendered camera at x."""
    diagram = build_rendered_camera(model, camera, renderer=RENDERER, **options)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("platform_pose").FixValue(context, x)
    image = diagram.GetOutputPort("color_image").Eval(context)
    rgb = np.asarray(image.data)[..., :3].astype(int)
    return rgb, grey_image(image), diagram, context


def target_window(diagram, context):
    sampler = diagram.GetSubsystemByName("rendered_camera_target_supersampler")
    scene_graph = diagram.GetSubsystemByName("rendered_camera_scene_graph")
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    return sampler, sampler.window_in_scene(query)


@pytest.mark.parametrize("shading", ["lit", "unlit"])
def test_the_target_window_is_the_whole_image_supersampled_there(gough_stewart, shading):
    """Along the default motion, lit and unlit: inside the window, the pixels of the whole image
    rendered twice finer (to the renderers' rounding: VTK's FXAA differs within a few pixels of
    the window's border), outside it the point-sampled image itself; the window holds every
    dot's disc with its margin and the principal point, in whole steps within the image; the
    target's pose measured in it is the whole supersampled image's (point sampling: 0.39 mm /
    0.15°), unlit to a pixel's rasterization."""
    model, camera, d = gough_stewart
    rendered = functools.partial(rendered_image, shading=shading)
    start, goal = np.asarray(d.start), np.asarray(d.goal)
    size = np.array([camera.width, camera.height])
    for x in (start, 0.5 * (start + goal), goal):
        window_image, window_grey, diagram, context = rendered(
            model, camera, x, supersampling=2, supersampling_region="target"
        )
        whole, whole_grey, _, _ = rendered(model, camera, x, supersampling=2)
        point, _, _, _ = rendered(model, camera, x)
        _, (column, row, width, height) = target_window(diagram, context)
        inside = np.s_[row : row + height, column : column + width]
        difference = np.abs(window_image[inside] - whole[inside])
        assert difference.mean() < 0.05 and np.percentile(difference, 99.9) <= 8
        outside = np.ones(window_image.shape[:2], bool)
        outside[inside] = False
        np.testing.assert_array_equal(window_image[outside], point[outside])

        R_CP, p_CP = analytic_target_pose(model, camera, x)
        p_C = model.target_points_P @ R_CP.T + p_CP
        uv = camera.pixels(p_C)
        disc = camera.K[0, 0] * model.target_dot_radius / np.min(p_C[:, 2])
        low, high = np.array([column, row]), np.array([column + width, row + height]) - 1
        assert np.all(uv.min(axis=0) - disc >= low) and np.all(uv.max(axis=0) + disc <= high)
        assert np.all(uv.min(axis=0) - low >= TARGET_WINDOW_MARGIN_PX)
        assert np.all(low < camera.K[:2, 2]) and np.all(camera.K[:2, 2] < high)
        assert np.all(high < size)
        for side, limit in ((width, camera.width), (height, camera.height)):
            assert side % TARGET_WINDOW_STEP_PX == 0 or side == limit

        estimates = [measure_target(grey, model, camera, x) for grey in (window_grey, whole_grey)]
        assert all(e.status == TargetStatus.VALID for e in estimates)
        X1, X2 = (RigidTransform(RotationMatrix(e.R_CP), e.p_CP) for e in estimates)
        translation, rotation = pose_error(X1, X2)
        # Unlit images have no FXAA: a subpixel the window's camera rasterizes the other way
        # (one pixel changes by a quarter of the dots' step) shows whole.
        assert translation < 2e-5 and rotation < np.radians(0.002 if shading == "lit" else 0.01)


def test_no_window_for_a_target_out_of_the_image_or_behind_the_camera(gough_stewart):
    """A camera looking away from the robot: no window, the point-sampled image as it is; a
    target behind the camera: no window."""
    model, camera, d = gough_stewart
    X_BC = camera_pose_looking_at(camera.X_BC.translation(), [5.0, 5.0, 0.0], [0, 0, 1])
    away = dc.replace(camera, X_BC=X_BC)
    goal = np.asarray(d.goal)
    image, _, diagram, context = rendered_image(
        model, away, goal, supersampling=2, supersampling_region="target"
    )
    sampler, window = target_window(diagram, context)
    assert window is None
    np.testing.assert_array_equal(image, rendered_image(model, away, goal)[0])
    assert sampler.window(RigidTransform([0.0, 0.0, -0.5])) is None


def test_supersampling_region_defaults_to_where_the_law_measures():
    """The pose law measures the target (its window supersampled), the leg laws the limbs (the
    whole image); a rendered leg-law loop has no target estimator and its extraction's target
    pose is NaN (not measured), a rendered pose-law loop no limb extractor and NaN limbs; the
    omni camera supersamples whole; bad regions are refused."""
    rendered_setup = {
        law: resolve(Scenario(law=LawConfig(name=law), camera=RenderedCameraConfig()))
        for law in ("limbs", "pose")
    }
    assert rendered_setup["pose"].supersampling_region == "target"
    assert rendered_setup["limbs"].supersampling_region == "image"
    omni = resolve(
        Scenario(
            robot="gough-stewart-omni", law=LawConfig(name="pose"), camera=RenderedCameraConfig()
        )
    )
    assert omni.supersampling_region == "image"
    with pytest.raises(ScenarioError, match="applies to a pinhole camera"):
        resolve(
            Scenario(
                robot="gough-stewart-omni",
                camera=RenderedCameraConfig(supersampling_region="target"),
            )
        )
    with pytest.raises(ScenarioError, match="unknown supersampling region"):
        resolve(Scenario(camera=RenderedCameraConfig(supersampling_region="legs")))

    diagram = build_servo_diagram(rendered_setup["limbs"], with_loggers=False)
    assert not diagram.HasSubsystemNamed("target_estimator")
    assert not diagram.HasSubsystemNamed("camera_target_supersampler")
    context = diagram.CreateDefaultContext()
    extraction = diagram.GetSubsystemByName("extraction")
    pose = extraction.GetOutputPort("target_pose_C").Eval(extraction.GetMyContextFromRoot(context))
    assert np.isnan(pose).all()
    assert diagram.HasSubsystemNamed("limb_extractor")
    diagram = build_servo_diagram(rendered_setup["pose"], with_loggers=False)
    assert diagram.HasSubsystemNamed("target_estimator")
    assert diagram.HasSubsystemNamed("camera_target_supersampler")
    assert not diagram.HasSubsystemNamed("limb_extractor")
    context = diagram.CreateDefaultContext()
    extraction = diagram.GetSubsystemByName("extraction")
    limbs = extraction.GetOutputPort("limbs").Eval(extraction.GetMyContextFromRoot(context))
    assert np.isnan(limbs).all()


def test_a_rendered_pose_law_logs_the_legs_in_view():
    """The rendered pose law tracks no leg: its visibility log is whether each leg is in view
    (the analytic camera's), and its run measures the target each frame."""
    scenario = Scenario(
        law=LawConfig(name="pose"), camera=RenderedCameraConfig(), run=RunConfig(duration=0.2)
    )
    result = simulate(scenario)
    assert result.summary["failure"] is None, result.summary
    assert result.logs["visibility_log"].values.shape[1] == 6
    assert result.logs["visibility_log"].values.all()
    s = result.summary
    assert s["final_translation_error_m"] < s["initial_translation_error_m"]


def test_cli_supersampling_region_is_a_rendered_option(capsys):
    assert main(["simulate", "--supersampling-region", "target"]) == 2
    assert "applies to --camera rendered only" in capsys.readouterr().err


def test_the_automatic_engine_is_gl_only_where_an_x_display_runs(monkeypatch, tmp_path):
    """auto: VTK without DISPLAY, or with a local DISPLAY whose server's socket is missing; GL
    where the socket is there (a remote display is taken on trust); GL without a display is
    refused in one line."""
    monkeypatch.setattr(engines, "X_SOCKETS", tmp_path)
    monkeypatch.delenv("DISPLAY", raising=False)
    assert engines.resolve_render_engine("auto") == "vtk"
    with pytest.raises(ValueError, match="renderer gl needs an X display"):
        engines.resolve_render_engine("gl")
    monkeypatch.setenv("DISPLAY", ":57")
    assert engines.resolve_render_engine("auto") == "vtk"
    (tmp_path / "X57").touch()
    assert engines.resolve_render_engine("auto") == "gl"
    monkeypatch.setenv("DISPLAY", ":57.0")
    assert engines.resolve_render_engine("auto") == "gl"
    monkeypatch.setenv("DISPLAY", "remote.example:0")
    assert engines.resolve_render_engine("auto") == "gl"
    with pytest.raises(ValueError, match="unknown renderer"):
        engines.resolve_render_engine("optix")
    monkeypatch.delenv("DISPLAY")
    assert resolve(Scenario(camera=RenderedCameraConfig())).renderer == "vtk"
