"""Unlit rendering (issue 17): each surface its diffuse colour, from the engine's label image
(drake_servo.systems.rendered_camera, shading="unlit"), and the loops it feeds.

The extraction's accuracy in unlit images is checked with the lit one's criteria in
tests/test_rendered_extraction.py, the target's window in tests/test_supersampling_region.py.
"""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from drake_servo.analysis.simulation import simulate
from drake_servo.cli import main
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    resolve,
)
from drake_servo.rendering.scene import (
    BASE_PLATE_LABEL,
    DEFAULT_APPEARANCE,
    TARGET_DOT_LABEL,
    leg_label,
    unlit_colours,
)
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.rendered_camera import build_rendered_camera

RENDERER = os.environ.get("DRAKE_SERVO_TEST_RENDERER", "vtk")


def test_an_unlit_pixel_is_the_diffuse_colour_of_the_surface_seen_there():
    """Point-sampled, every pixel is the colour of its label (the leg's, the plates', the
    dots', the background where nothing is seen), and the lit image sees the same surfaces
    there; supersampled 2, each pixel is the mean of its 2 × 2 unlit subpixels."""
    d = load_robot_description("gough-stewart")
    model, camera = ParallelRobotModel(d), PinholeCamera.from_description(d.camera)
    images = {}
    for shading, supersampling in (("unlit", 1), ("lit", 1), ("unlit", 2)):
        diagram = build_rendered_camera(
            model, camera, renderer=RENDERER, shading=shading, supersampling=supersampling
        )
        context = diagram.CreateDefaultContext()
        diagram.GetInputPort("platform_pose").FixValue(context, np.asarray(d.goal))
        colour = np.asarray(diagram.GetOutputPort("color_image").Eval(context).data).copy()
        label = np.asarray(diagram.GetOutputPort("label_image").Eval(context).data)[..., 0]
        images[shading, supersampling] = colour, label.copy()
    unlit, label = images["unlit", 1]
    expected = unlit_colours(model.leg_count).view(np.uint8).reshape(-1, 4)[label]
    np.testing.assert_array_equal(unlit, expected)
    background = np.round(255 * np.array(DEFAULT_APPEARANCE.background))
    for value, rgb in (
        (leg_label(0), DEFAULT_APPEARANCE.leg),
        (BASE_PLATE_LABEL, DEFAULT_APPEARANCE.base_plate),
        (TARGET_DOT_LABEL, DEFAULT_APPEARANCE.target_dot),
    ):
        assert np.any(label == value)
        assert np.all(unlit[label == value][:, :3] == np.round(255 * np.array(rgb)))
    assert np.all(unlit[label > TARGET_DOT_LABEL][:, :3] == background)
    np.testing.assert_array_equal(images["lit", 1][1], label)

    fine_unlit, fine_label = images["unlit", 2]
    fine = unlit_colours(model.leg_count).view(np.uint8).reshape(-1, 4)[fine_label]
    averaged = cv2.resize(fine, (camera.width, camera.height), interpolation=cv2.INTER_AREA)
    np.testing.assert_array_equal(fine_unlit, averaged)


def test_unknown_or_omnidirectional_unlit_shading_is_refused_in_one_line(capsys):
    with pytest.raises(ScenarioError, match="unknown shading 'flat'"):
        resolve(Scenario(camera=RenderedCameraConfig(shading="flat")))
    with pytest.raises(ScenarioError, match="applies to a pinhole camera"):
        resolve(Scenario(robot="gough-stewart-omni", camera=RenderedCameraConfig(shading="unlit")))
    assert main(["simulate", "--shading", "unlit"]) != 0
    assert "--shading applies to --camera rendered only" in capsys.readouterr().err


@pytest.mark.parametrize("law", ["limbs", "pose"])
def test_unlit_rendered_loops_reach_the_goal(law):
    """The Gough-Stewart's limb and pose laws through unlit images (supersampling 2 where each
    law measures) end within the rendered loops' criterion, 1 mm and 0.1° (λ = 2.5, 5 s)."""
    scenario = Scenario(
        law=LawConfig(name=law, gain=2.5),
        camera=RenderedCameraConfig(shading="unlit"),
        run=RunConfig(duration=5.0),
    )
    s = simulate(scenario).summary
    assert s["failure"] is None and s["shading"] == "unlit", s
    assert s["final_translation_error_m"] < 1e-3, s
    assert s["final_rotation_error_rad"] < np.radians(0.1), s
