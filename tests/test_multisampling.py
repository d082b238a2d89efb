"""Multisampled rendering (issue 17): each pixel shaded once, at its centre, and its subsamples'
labels giving each surface's coverage (drake_servo.systems.rendered_camera, antialiasing=
"multisampling"), and the loops it feeds.

The extraction's accuracy in multisampled images is checked with the lit one's criteria here;
the GL engine runs these tests too (tests/test_gl_renderer.py).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from drake_servo.analysis.simulation import simulate
from drake_servo.cli import main
from drake_servo.diagrams.rendered import camera_options
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    resolve,
)
from drake_servo.math.scalar import image_kernels, kernels_disabled
from drake_servo.rendering.scene import LABEL_COUNT, unlit_colours
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import available_robots, load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.rendered_camera import (
    build_rendered_camera,
    multisampled_pixels,
    subsample_neighbour_offsets,
)
from tests.test_rendered_extraction import check_study, robot_seen_from, run_study

RENDERER = os.environ.get("DRAKE_SERVO_TEST_RENDERER", "vtk")
# Multisampling needs the GL engine: tests/test_gl_renderer.py runs these tests under Xvfb.
needs_gl = pytest.mark.skipif(RENDERER != "gl", reason="multisampling renders with GL")


def _colours(**rgba) -> np.ndarray:
    """Label colours packed as unlit_colours: every label grey 50, then ``rgba`` {label: …}."""
    table = np.full((LABEL_COUNT, 4), 50, dtype=np.uint8)
    for label, value in rgba.items():
        table[int(label[1:])] = value
    return table.view(np.uint32)[:, 0]


def test_a_multisampled_pixel_is_the_coverage_weighted_mean_of_its_surfaces_centre_colours():
    """By hand, a 3 × 3 image (factor 2) whose right column is surface 2 and the rest surface
    1, the edge a quarter of a pixel into the middle column: that column's right subsamples see
    surface 2 and take the colour of the nearest centre that sees it, the right pixel's; the
    top-left subsample sees a surface no centre within reach sees (3): its diffuse colour; the
    mean rounds half up; pixels whose subsamples all see their centre's surface keep their
    colour."""
    left, right, diffuse = (10, 21, 30, 255), (201, 100, 51, 255), (90, 90, 90, 255)
    colour = np.zeros((3, 3, 4), dtype=np.uint8)
    colour[:, :2], colour[:, 2] = left, right
    labels = np.array([[1, 1, 2]] * 3, dtype=np.int16)
    fine = np.ones((6, 6), dtype=np.int16)
    fine[:, 3:] = 2
    fine[0, 0] = 3
    colours = _colours(l3=diffuse)
    result = multisampled_pixels(colour, labels, fine, colours)
    with kernels_disabled():
        np.testing.assert_array_equal(multisampled_pixels(colour, labels, fine, colours), result)
    middle = (2 * np.array(left) + 2 * np.array(right) + 2) // 4
    assert middle[0] == 106  # 105.5 rounded up
    np.testing.assert_array_equal(result[:, 1], [middle] * 3)
    np.testing.assert_array_equal(result[0, 0], (3 * np.array(left) + np.array(diffuse) + 2) // 4)
    np.testing.assert_array_equal(result[1:, 0], colour[1:, 0])
    np.testing.assert_array_equal(result[:, 2], colour[:, 2])


def test_the_neighbour_order_is_nearest_centre_first():
    offsets = subsample_neighbour_offsets(2)
    assert offsets.shape == (4, 25, 2)
    np.testing.assert_array_equal(offsets[0, 0], (0, 0))  # the own centre first
    # Subsample (0, 0) sits up-left of its centre: its next pixels are the upper and left ones.
    assert {tuple(o) for o in offsets[0, 1:3]} == {(-1, 0), (0, -1)}
    assert tuple(offsets[3, 3]) == (1, 1)  # (1, 1): the lower-right pixel before (-1, 0)
    for k in range(4):
        assert len({tuple(o) for o in offsets[k]}) == 25


@pytest.mark.parametrize("factor", [1, 2, 3, 4])
@pytest.mark.parametrize(("height", "width"), [(1, 1), (3, 2), (5, 7)])
def test_the_kernel_is_the_numpy_formula_on_random_labels(factor, height, width):
    """On random images, odd sizes and every factor, with labels up to the background's (32766)
    at the borders and subsample labels no centre sees (their diffuse colour), the compiled
    resolve equals the NumPy formula to the bit."""
    assert image_kernels() is not None, "the kernels are off: nothing would be compared"
    rng = np.random.default_rng(factor * 100 + height * 10 + width)
    colours = rng.integers(0, 256, (LABEL_COUNT, 4), dtype=np.uint8).view(np.uint32)[:, 0]
    for _ in range(20):
        choice = np.array([1, 2, 3, 32766], dtype=np.int16)
        labels = rng.choice(choice[:3], (height, width)).astype(np.int16)
        labels[0, :] = 32766
        fine = np.repeat(np.repeat(labels, factor, axis=0), factor, axis=1)
        flip = rng.random(fine.shape) < 0.3
        fine[flip] = rng.choice(np.r_[choice, 7].astype(np.int16), int(flip.sum()))
        colour = rng.integers(0, 256, (height, width, 4), dtype=np.uint8)
        compiled = multisampled_pixels(colour, labels, fine, colours)
        with kernels_disabled():
            np.testing.assert_array_equal(
                multisampled_pixels(colour, labels, fine, colours), compiled
            )


def test_other_label_types_or_sizes_are_refused():
    colour = np.zeros((2, 3, 4), dtype=np.uint8)
    labels = np.zeros((2, 3), dtype=np.int16)
    colours = _colours()
    with pytest.raises(ValueError, match="int16 labels"):
        multisampled_pixels(colour, labels.astype(np.int32), np.zeros((4, 6), np.int32), colours)
    with pytest.raises(ValueError, match=r"\(s·h, s·w\)"):
        multisampled_pixels(colour, labels, np.zeros((4, 5), np.int16), colours)
    with pytest.raises(ValueError, match=r"\(s·h, s·w\)"):
        multisampled_pixels(colour, labels, np.zeros((5, 6), np.int16), colours)


def test_a_pixels_subsamples_are_the_fine_images_block_about_its_centre():
    """The fine camera (PinholeCamera.scaled) puts the factor × factor block of rows and columns
    s·r … s·r + s − 1 about pixel (r, c)'s centre, which multisampled_pixels assumes: with factor
    3, the middle subsample of each block sees what the pixel's centre sees almost everywhere
    (rounding at edges), each other subsample of the block far less often."""
    d = load_robot_description("gough-stewart")
    model, camera = ParallelRobotModel(d), PinholeCamera.from_description(d.camera)
    labels = []
    for rendered in (camera, camera.scaled(3)):
        diagram = build_rendered_camera(model, rendered, renderer=RENDERER)
        context = diagram.CreateDefaultContext()
        diagram.GetInputPort("platform_pose").FixValue(context, np.asarray(d.start))
        labels.append(np.asarray(diagram.GetOutputPort("label_image").Eval(context).data)[..., 0])
    coarse, fine = labels
    differing = {(i, j): np.mean(fine[i::3, j::3] != coarse) for i in range(3) for j in range(3)}
    assert differing[1, 1] < 1e-4, differing
    assert min(v for k, v in differing.items() if k != (1, 1)) > 10 * max(differing[1, 1], 1e-5)


@pytest.mark.parametrize("factor", [2, 3])
def test_the_kernel_is_the_numpy_formula_on_rendered_frames(factor):
    """The compiled resolve (math.kernels.multisampled_pixels) equals the NumPy formula, to the
    bit, on rendered Gough-Stewart and Par4 frames (factor 2's pairs of subsamples read as one
    word, factor 3's the general loop)."""
    assert image_kernels() is not None, "the kernels are off: nothing would be compared"
    for name in ("gough-stewart", "par4"):
        d = load_robot_description(name)
        model, camera = ParallelRobotModel(d), PinholeCamera.from_description(d.camera)
        coarse = build_rendered_camera(model, camera, renderer=RENDERER)
        fine = build_rendered_camera(model, camera.scaled(factor), renderer=RENDERER)
        images = []
        for diagram in (coarse, fine):
            context = diagram.CreateDefaultContext()
            diagram.GetInputPort("platform_pose").FixValue(context, np.asarray(d.start))
            colour = np.asarray(diagram.GetOutputPort("color_image").Eval(context).data).copy()
            label = np.asarray(diagram.GetOutputPort("label_image").Eval(context).data)[..., 0]
            images.append((colour, label.copy()))
        (colour, labels), (_, fine_labels) = images
        colours = unlit_colours(model.leg_count)
        compiled = multisampled_pixels(colour, labels, fine_labels, colours)
        with kernels_disabled():
            formula = multisampled_pixels(colour, labels, fine_labels, colours)
        np.testing.assert_array_equal(compiled, formula)
        assert np.any(compiled != colour)


def _image(diagram, x) -> np.ndarray:
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("platform_pose").FixValue(context, np.asarray(x, float))
    return np.asarray(diagram.GetOutputPort("color_image").Eval(context).data)[..., :3].copy()


@needs_gl
@pytest.mark.parametrize(
    "name",
    [n for n in available_robots() if load_robot_description(n).camera.model == "pinhole"],
)
def test_the_multisampled_image_is_nearly_the_supersampled_one(name):
    """At the start of every pinhole robot, the multisampled image (factor 2) differs from the
    supersampled one by less than 15 % of point sampling's difference and 0.05 grey levels on
    average (measured: 0.001–0.028, 1–9 %): the same coverage, the shading at the pixel centre
    instead of the subsamples' mean."""
    d = load_robot_description(name)
    model, camera = ParallelRobotModel(d), PinholeCamera.from_description(d.camera)
    x = d.start
    images = {
        kind: _image(build_rendered_camera(model, camera, renderer=RENDERER, **options), x)
        for kind, options in (
            ("point", {}),
            ("super", {"supersampling": 2}),
            ("multi", {"supersampling": 2, "antialiasing": "multisampling"}),
        )
    }
    to_super = {k: np.abs(images[k].astype(int) - images["super"]).mean() for k in images}
    print(name, to_super)
    assert to_super["multi"] < 0.15 * to_super["point"], to_super
    assert to_super["multi"] < 0.05, to_super


@needs_gl
def test_extraction_accuracy_in_multisampled_images():
    """The rendered extraction's criteria over the same 100 poses of the Gough-Stewart as the
    point-sampled study (tests/test_rendered_extraction.py), multisampled."""
    study = run_study(
        robot_seen_from("gough-stewart"),
        count=100,
        seed=11,
        supersampling=2,
        antialiasing="multisampling",
    )
    check_study(study, occlusions=False)


def test_multisampling_where_it_does_not_apply_is_refused_in_one_line(capsys):
    with pytest.raises(ScenarioError, match="unknown antialiasing 'fxaa'"):
        resolve(Scenario(camera=RenderedCameraConfig(antialiasing="fxaa")))
    with pytest.raises(ScenarioError, match="applies to the whole image"):
        resolve(
            Scenario(
                law=LawConfig(name="pose"),
                camera=RenderedCameraConfig(antialiasing="multisampling"),
            )
        )
    with pytest.raises(ScenarioError, match="applies to a lit image"):
        resolve(
            Scenario(camera=RenderedCameraConfig(antialiasing="multisampling", shading="unlit"))
        )
    with pytest.raises(ScenarioError, match="applies to a pinhole camera"):
        resolve(
            Scenario(
                robot="gough-stewart-omni",
                camera=RenderedCameraConfig(antialiasing="multisampling"),
            )
        )
    with pytest.raises(ScenarioError, match="needs supersampling 2 or more"):
        resolve(
            Scenario(camera=RenderedCameraConfig(supersampling=1, antialiasing="multisampling"))
        )
    with pytest.raises(ScenarioError, match="needs the GL engine"):
        resolve(Scenario(camera=RenderedCameraConfig(antialiasing="multisampling", renderer="vtk")))
    assert main(["simulate", "--antialiasing", "multisampling"]) != 0
    assert "--antialiasing applies to --camera rendered only" in capsys.readouterr().err


@needs_gl
def test_the_multisampled_limb_loop_reaches_the_goal():
    """The Gough-Stewart's limb law through multisampled images ends within the rendered
    loops' criterion, 1 mm and 0.1° (λ = 2.5, 5 s), and its summary names the sampling."""
    scenario = Scenario(
        law=LawConfig(name="limbs", gain=2.5),
        camera=RenderedCameraConfig(antialiasing="multisampling"),
        run=RunConfig(duration=5.0),
    )
    setup = resolve(scenario)
    assert camera_options(setup, target_measured=False)["antialiasing"] == "multisampling"
    s = simulate(setup).summary
    assert s["failure"] is None and s["antialiasing"] == "multisampling", s
    assert s["final_translation_error_m"] < 1e-3, s
    assert s["final_rotation_error_rad"] < np.radians(0.1), s
