"""Rendered camera and limb extraction (issue 4, Gough-Stewart): the camera's pixel convention,
the accuracy of the extracted limbs over random poses, occlusions, legs leaving the image, lost
tracks, and the LimbExtractor system tracking a motion.

Ground truth: the analytic limbs (3.8–3.9) at the true pose, and the renderer's label image for
what is visible (the extractor itself never reads labels).
"""

from __future__ import annotations

import dataclasses as dc
import os

import cv2
import numpy as np
import pytest
from pydrake.geometry import GeometryInstance, SceneGraph, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_servo.features.limb_tracking import (
    LegStatus,
    LimbTracks,
    signed_line_distance,
    track_limbs,
)
from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.rendering.scene import (
    BASE_PLATE_LABEL,
    PLATFORM_PLATE_LABEL,
    TARGET_PLATE_LABEL,
    leg_label,
    leg_length_ranges,
    leg_piece_length,
    perception_properties,
)
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel, UnreachablePoseError
from drake_servo.systems.limb_extractor import (
    LimbExtractor,
    LimbPredictor,
    grey_image,
    predicted_limb_tracks,
)
from drake_servo.systems.rendered_camera import (
    add_camera_sensor,
    add_rendered_camera,
    build_rendered_camera,
)

# The render engine these tests use: VTK, or GL when tests/test_gl_renderer.py runs them under Xvfb.
RENDERER = os.environ.get("DRAKE_SERVO_TEST_RENDERER", "vtk")
# Random poses: within ±8 cm and ±12° of the goal (each coordinate), reachable.
TRANSLATION_RANGE, ROTATION_RANGE = 0.08, np.radians(12.0)
# The prediction is the pose one frame earlier: up to 5 mm and 0.5° away (0.3 m/s at 60 Hz).
PREDICTION_TRANSLATION, PREDICTION_ROTATION = 0.005, np.radians(0.5)
# A leg whose limbs show less than this fraction of their edge is hidden: never VALID.
HIDDEN_FRACTION = 0.1
# Render labels of the six legs (the plates and the background have others).
LEG_LABELS = [leg_label(i) for i in range(6)]


@pytest.fixture(scope="module")
def robot():
    d = load_robot_description("gough-stewart")
    return ParallelRobotModel(d), PinholeCamera.from_description(d.camera), d


def robot_seen_from(name: str, position_B=None, look_at_B=None):
    """(model, camera, description) of a shipped robot, its camera optionally moved."""
    d = load_robot_description(name)
    if position_B is not None:
        d = dc.replace(d, camera=dc.replace(d.camera, position_B=position_B, look_at_B=look_at_B))
    return ParallelRobotModel(d), PinholeCamera.from_description(d.camera), d


@pytest.fixture(scope="module")
def overlapping():
    """The Gough-Stewart seen from in front and above, where leg pairs overlap in the image
    (the robot file's camera was chosen to avoid that): occlusions to flag."""
    return robot_seen_from("gough-stewart", [0.6, -0.3, 0.7], [0.0, 0.0, 0.18])


class Renderer:
    """A rendered camera of the robot, posed at will: (grey image, label image) of a pose."""

    def __init__(self, model, camera, **options) -> None:
        self.diagram = build_rendered_camera(model, camera, renderer=RENDERER, **options)
        self.context = self.diagram.CreateDefaultContext()

    def __call__(self, x) -> tuple[np.ndarray, np.ndarray]:
        self.diagram.GetInputPort("platform_pose").FixValue(self.context, np.asarray(x, float))
        color = self.diagram.GetOutputPort("color_image").Eval(self.context)
        label = self.diagram.GetOutputPort("label_image").Eval(self.context)
        return grey_image(color), np.asarray(label.data)[:, :, 0].copy()


def random_poses(model, goal, count: int, seed: int) -> list[np.ndarray]:
    """Reachable poses drawn uniformly within the ranges about the goal, seeded."""
    rng = np.random.default_rng(seed)
    poses = []
    while len(poses) < count:
        x = (
            goal
            + np.r_[
                rng.uniform(-TRANSLATION_RANGE, TRANSLATION_RANGE, 3),
                rng.uniform(-ROTATION_RANGE, ROTATION_RANGE, model.dof - 3),
            ]
        )
        try:
            model.check_reachable(x)
        except UnreachablePoseError:
            continue
        poses.append(x)
    return poses


def previous_frame(x: np.ndarray, rng) -> np.ndarray:
    """A pose the platform may have had one frame before x (the prediction of a tracker)."""
    return (
        x
        + np.r_[
            rng.uniform(-PREDICTION_TRANSLATION, PREDICTION_TRANSLATION, 3),
            rng.uniform(-PREDICTION_ROTATION, PREDICTION_ROTATION, len(x) - 3),
        ]
    )


def _labels_at(label: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Labels at pixels (N, 2); −1 outside the image."""
    ij = np.round(points).astype(int)
    height, width = label.shape
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < width) & (ij[:, 1] >= 0) & (ij[:, 1] < height)
    values = np.full(len(points), -1)
    values[inside] = label[ij[inside, 1], ij[inside, 0]]
    return values


def _along_limb(truth: LimbTracks, leg: int, limb: int, offset: float, step: float = 1.0):
    """Points every ``step`` px along the true limb segment, moved ``offset`` px along its
    outward normal (negative: into the leg)."""
    ends, n = truth.segments[leg, limb], truth.limbs[leg, limb]
    nu = n[:2] / np.linalg.norm(n[:2])
    length = np.linalg.norm(ends[1] - ends[0])
    t = np.arange(0.0, length, step)
    return ends[0] + t[:, None] * (ends[1] - ends[0]) / length + offset * nu


def visible_ends(label, truth: LimbTracks, leg: int, limb: int) -> np.ndarray | None:
    """The ends (2, 2) of the visible part of a true limb segment: the first and last points
    where the leg is seen just inside its limb (inside the image, not hidden); None if none."""
    inside = _along_limb(truth, leg, limb, -1.5)
    seen = np.flatnonzero(_labels_at(label, inside) == leg_label(leg))
    if len(seen) < 2:
        return None
    return _along_limb(truth, leg, limb, 0.0)[[seen[0], seen[-1]]]


def edge_visible_fraction(label, truth: LimbTracks, leg: int, limb: int) -> float:
    """Fraction of a true limb where its edge shows: the leg inside, no leg outside."""
    inside = _labels_at(label, _along_limb(truth, leg, limb, -1.5))
    outside = _labels_at(label, _along_limb(truth, leg, limb, 1.5))
    shows = (inside == leg_label(leg)) & ~np.isin(outside, LEG_LABELS) & (outside >= 0)
    return float(np.mean(shows))


def touches_another_leg(label, leg: int, reach: int = 6) -> bool:
    """Whether the leg's visible pixels come within ``reach`` px of another leg's."""
    mask = (label == leg_label(leg)).astype(np.uint8)
    grown = cv2.dilate(mask, np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)) > 0
    others = np.isin(label, LEG_LABELS) & (label != leg_label(leg))
    return bool(np.any(grown & others))


def line_errors(n: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distances (px) of pixels (N, 2) to the image line n."""
    return np.abs(signed_line_distance(n, points))


@dc.dataclass
class Study:
    """Per measured end: error (px); per leg and pose: status and visibility."""

    errors: list = dc.field(default_factory=list)
    signs: list = dc.field(default_factory=list)
    status: list = dc.field(default_factory=list)
    hidden: list = dc.field(default_factory=list)
    touching: list = dc.field(default_factory=list)


def run_study(robot, count: int, seed: int, **options) -> Study:
    """Render ``count`` random poses and track each from its previous frame's prediction
    (``options``: the rendered camera's)."""
    model, camera, d = robot
    render = Renderer(model, camera, **options)
    rng = np.random.default_rng(seed + 1)
    study = Study()
    for x in random_poses(model, np.asarray(d.goal), count, seed):
        gray, label = render(x)
        truth = predicted_limb_tracks(model, camera, x)
        prediction = predicted_limb_tracks(model, camera, previous_frame(x, rng))
        tracks = track_limbs(gray, prediction)
        for i in range(model.leg_count):
            study.status.append(tracks.status[i])
            study.hidden.append(
                min(edge_visible_fraction(label, truth, i, j) for j in range(LIMBS_PER_LEG))
                < HIDDEN_FRACTION
            )
            study.touching.append(touches_another_leg(label, i))
            if not tracks.valid[i]:
                continue
            for j in range(LIMBS_PER_LEG):
                ends = visible_ends(label, truth, i, j)
                if ends is not None:
                    study.errors.extend(line_errors(tracks.limbs[i, j], ends))
                study.signs.append(tracks.limbs[i, j] @ truth.limbs[i, j])
    return study


def check_study(study: Study, occlusions: bool) -> None:
    """The acceptance criteria of issue 4 on a study (and its figures, printed); with
    ``occlusions``, the view must overlap legs often enough to exercise their flagging."""
    errors, status = np.asarray(study.errors), np.asarray(study.status)
    hidden, touching = np.asarray(study.hidden), np.asarray(study.touching)
    print(
        f"{len(errors)} limb ends of {np.sum(status == LegStatus.VALID)} valid legs out of "
        f"{len(status)}: median {np.median(errors):.3f} px, 95th percentile "
        f"{np.percentile(errors, 95):.3f} px, max {errors.max():.3f} px; "
        + ", ".join(f"{s.name} {np.sum(status == s)}" for s in LegStatus)
    )
    assert np.median(errors) < 0.3
    assert np.percentile(errors, 95) < 1.0
    assert errors.max() < 2.0, "a wrong line was reported valid"
    assert min(study.signs) > 0.99, "a limb's sign differs from the analytic camera's"
    assert np.mean(status == LegStatus.VALID) > 0.5
    # Occlusions: hidden legs are never valid; legs flagged occluded do overlap another leg.
    assert not np.any(hidden & (status == LegStatus.VALID))
    assert np.all(touching[status == LegStatus.OCCLUDED])
    if occlusions:
        assert np.sum(status == LegStatus.OCCLUDED) >= 0.1 * len(status)


def sphere_offsets(camera: PinholeCamera, rendering_camera: PinholeCamera) -> np.ndarray:
    """Small dark spheres placed where ``camera`` (K: pixel centres at integers) projects their
    centres to chosen pixels, rendered with ``rendering_camera``: the offsets (N, 2) of their
    darkness centroids from the exact centres of their elliptic images under ``camera``."""
    uv = np.array([[100, 80], [900, 90], [512, 390], [150, 700], [950, 720], [300, 300]], float)
    depth = np.array([0.5, 0.7, 0.6, 0.8, 0.55, 0.65])
    p_C = (np.c_[uv, np.ones(len(uv))] @ np.linalg.inv(camera.K).T) * depth[:, None]
    radius = 0.008
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    source = scene_graph.RegisterSource("spheres")
    for k, p in enumerate(p_C):
        sphere = GeometryInstance(camera.X_BC @ RigidTransform(p), Sphere(radius), f"s{k}")
        sphere.set_perception_properties(perception_properties((0.0, 0.0, 0.0), k + 1))
        scene_graph.RegisterAnchoredGeometry(source, sphere)
    sensor = add_camera_sensor(builder, scene_graph, rendering_camera, renderer=RENDERER)
    diagram = builder.Build()
    context = sensor.GetMyContextFromRoot(diagram.CreateDefaultContext())
    darkness = 1.0 - grey_image(sensor.color_image_output_port().Eval(context)) / 255.0
    K_inv = np.linalg.inv(camera.K)
    offsets = []
    for p in p_C:
        # The image of a sphere is the conic p̃ᵀ K⁻ᵀ (c cᵀ − (‖c‖² − r²) I) K⁻¹ p̃ = 0.
        Q = K_inv.T @ (np.outer(p, p) - (p @ p - radius**2) * np.eye(3)) @ K_inv
        centre = -np.linalg.solve(Q[:2, :2], Q[:2, 2])
        u, v = np.round(centre).astype(int)
        window = np.s_[v - 25 : v + 26, u - 25 : u + 26]
        rows, columns = np.mgrid[window]
        w = darkness[window]
        offsets.append([np.sum(w * columns) / w.sum(), np.sum(w * rows) / w.sum()] - centre)
    return np.asarray(offsets)


def test_space_legs_are_drawn_whole():
    """The Space robot's legs (0.6–1.4 m) are three cylinders: at its start and goal every
    point of each leg's axis seen in the image is a leg or a plate in front of it, never the
    background (no gap between the pieces)."""
    model, camera, d = robot_seen_from("space")
    render = Renderer(model, camera)
    own = []
    for x in (np.asarray(d.start), np.asarray(d.goal)):
        _, label = render(x)
        legs = model.legs(x, X_FB=camera.X_CB)
        for i in range(model.leg_count):
            t = np.linspace(0.03, 0.97, 200)[:, None]
            p_C = (1 - t) * np.asarray(legs.p_FA1[i]) + t * np.asarray(legs.p_FA2[i])
            seen = _labels_at(label, camera.pixels(p_C))
            seen = seen[seen >= 0]  # inside the image
            solid = [*LEG_LABELS, BASE_PLATE_LABEL, PLATFORM_PLATE_LABEL, TARGET_PLATE_LABEL]
            assert len(seen) > 50 and np.all(np.isin(seen, solid)), (i, np.unique(seen))
            own.append(np.mean(seen == leg_label(i)))
    assert np.mean(own) > 0.5, own  # mostly the legs themselves, not the plates


def test_leg_pieces_cover_the_stroke(robot):
    """A prismatic leg is drawn as two cylinders of its minimum length: their union is the leg
    for every length up to twice that (three, up to three times); a longer stroke is refused."""
    model, _, _ = robot
    assert np.array_equal(leg_length_ranges(model), model.ranges)
    assert leg_piece_length(0.36, 0.64) == 0.36
    assert leg_piece_length(0.6, 1.4) == 0.6  # the Space robot's: a third, middle piece
    with pytest.raises(ValueError, match="three times the minimum"):
        leg_piece_length(0.3, 0.91)


def test_principal_point_convention(robot):
    """Spheres across the image appear where K projects them (x right, y down): each within
    0.15 px (the spheres are tessellated), 0.05 px on average. Drake's renderer centres pixel
    (0, 0) at (½, ½): handing it (u0, v0) unshifted puts every sphere ½ px up and left."""
    _, camera, _ = robot
    offsets = sphere_offsets(camera, camera)
    assert np.all(np.abs(offsets) < 0.15), offsets
    assert np.all(np.abs(offsets.mean(axis=0)) < 0.05), offsets
    unshifted = camera.K.copy()
    unshifted[:2, 2] -= 0.5  # camera_info adds ½ back: Drake receives (u0, v0) itself
    offsets = sphere_offsets(camera, dc.replace(camera, K=unshifted))
    assert np.all(np.abs(offsets.mean(axis=0) + 0.5) < 0.05), offsets


@pytest.mark.parametrize("name", ["gough-stewart", "par4"])
def test_extraction_accuracy_100_poses(name):
    """At 100 random poses (±8 cm, ±12° about the goal, ±12° of θ for the Par4), tracked from
    the pose one frame earlier, with the robot file's camera: median < 0.3 px and 95th
    percentile < 1 px at the ends of the visible limb segments, no wrong line reported valid,
    hidden legs never valid."""
    check_study(run_study(robot_seen_from(name), count=100, seed=11), occlusions=False)


def test_extraction_accuracy_in_unlit_images():
    """The same criteria over the same 100 poses of the Gough-Stewart rendered unlit (each
    surface its diffuse colour): the unlit image has the lit one's silhouettes."""
    study = run_study(robot_seen_from("gough-stewart"), count=100, seed=11, shading="unlit")
    check_study(study, occlusions=False)


def test_occluded_legs_are_flagged(overlapping):
    """The same over 100 poses seen from where leg pairs overlap: occluded legs flagged."""
    check_study(run_study(overlapping, count=100, seed=11), occlusions=True)


def test_legs_leaving_the_image_are_flagged(robot):
    """A 640 × 480 crop of the camera (same K and pose) cuts the legs' lower parts off: legs
    mostly outside are OUT_OF_IMAGE, the others are measured on their visible part."""
    model, camera, d = robot
    crop = dc.replace(camera, width=640, height=480)
    x = np.asarray(d.goal)
    gray, label = Renderer(model, crop)(x)
    truth = predicted_limb_tracks(model, crop, x)
    previous = previous_frame(x, np.random.default_rng(3))
    tracks = track_limbs(gray, predicted_limb_tracks(model, crop, previous))
    statuses = set()
    for i in range(model.leg_count):
        inside = []
        for j in range(LIMBS_PER_LEG):
            points = _along_limb(truth, i, j, 0.0)
            inside.append(np.mean(np.all((points >= 0) & (points <= [639, 479]), axis=1)))
        if min(inside) < 0.25:
            assert tracks.status[i] == LegStatus.OUT_OF_IMAGE, (i, inside)
        if tracks.valid[i]:
            for j in range(LIMBS_PER_LEG):
                assert line_errors(tracks.limbs[i, j], visible_ends(label, truth, i, j)).max() < 1.0
        statuses.add(LegStatus(tracks.status[i]))
    assert {LegStatus.VALID, LegStatus.OUT_OF_IMAGE} <= statuses, statuses


def test_lost_tracks_are_flagged_not_wrong(overlapping):
    """A prediction 4 cm or 4° off (far beyond one frame's motion), or an image without the
    robot: every leg is either reported invalid or measured right, never wrong."""
    model, camera, d = overlapping
    render = Renderer(model, camera)
    x = np.asarray(d.start)
    gray, label = render(x)
    truth = predicted_limb_tracks(model, camera, x)
    for offset in ([0.04, 0, 0, 0, 0, 0], [0, -0.04, 0.02, 0, 0, 0], [0, 0, 0, 0.07, -0.07, 0]):
        prediction = predicted_limb_tracks(model, camera, x + offset)
        tracks = track_limbs(gray, prediction)
        assert np.sum(~tracks.valid) >= 2, tracks.status
        for i in np.flatnonzero(tracks.valid):
            for j in range(LIMBS_PER_LEG):
                assert line_errors(tracks.limbs[i, j], visible_ends(label, truth, i, j)).max() < 1.0
    blank = np.full_like(gray, 255)
    assert not np.any(track_limbs(blank, truth).valid)


def test_limb_extractor_tracks_a_motion(overlapping):
    """The LimbExtractor system at 30 frames/s follows the platform from the start pose to the
    goal in 1 s (10 cm, 15°); with a LimbPredictor one frame late, legs that were occluded or
    lost are found again; at the end every valid limb is within 0.3 px of the truth."""
    model, camera, d = overlapping
    start, goal = np.asarray(d.start), np.asarray(d.goal)
    period, duration = 1.0 / 30.0, 1.0
    motion = PiecewisePolynomial.FirstOrderHold([0.0, duration], np.column_stack([start, goal]))
    late = PiecewisePolynomial.FirstOrderHold(
        [period, duration + period], np.column_stack([start, goal])
    )
    builder = DiagramBuilder()
    platform = builder.AddNamedSystem("platform", TrajectorySource(motion))
    rendered = add_rendered_camera(
        builder, model, camera, platform.get_output_port(), renderer=RENDERER
    )
    initial = predicted_limb_tracks(model, camera, start)
    extractor = builder.AddNamedSystem("extractor", LimbExtractor(initial, period))
    predictor = builder.AddNamedSystem("predictor", LimbPredictor(model, camera))
    expected = builder.AddNamedSystem("expected_pose", TrajectorySource(late))
    builder.Connect(rendered.color_image, extractor.GetInputPort("color_image"))
    builder.Connect(expected.get_output_port(), predictor.GetInputPort("platform_pose"))
    for port in ("predicted_limbs", "predicted_segments"):
        builder.Connect(predictor.GetOutputPort(port), extractor.GetInputPort(port))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    extractor_context = extractor.GetMyContextFromRoot(context)

    simulator.AdvanceTo(period / 2)  # the frame at t = 0
    first = extractor.tracks(extractor_context).status
    simulator.AdvanceTo(duration + period / 2)  # the frames up to t = duration
    tracks = extractor.tracks(extractor_context)

    assert np.array_equal(
        extractor.GetOutputPort("leg_status").Eval(extractor_context), tracks.status
    )
    assert np.array_equal(
        extractor.GetOutputPort("leg_validity").Eval(extractor_context), tracks.valid.astype(float)
    )
    limbs = (
        extractor.GetOutputPort("image_limbs").Eval(extractor_context).reshape(-1, LIMBS_PER_LEG, 3)
    )
    assert np.array_equal(limbs, tracks.limbs)
    sensor_context = rendered.sensor.GetMyContextFromRoot(context)
    label = np.asarray(rendered.label_image.Eval(sensor_context).data)[:, :, 0]
    truth = predicted_limb_tracks(model, camera, goal)
    for i in np.flatnonzero(tracks.valid):
        for j in range(LIMBS_PER_LEG):
            assert line_errors(limbs[i, j], visible_ends(label, truth, i, j)).max() < 0.3
            assert limbs[i, j] @ truth.limbs[i, j] > 0.99
    assert np.sum(tracks.valid) >= 3
    assert np.any(~(first == LegStatus.VALID) & tracks.valid), (first, tracks.status)
