"""The omnidirectional camera in the analytic loop (issue 19): robot files with a unified camera
(typed, validated, variants by ``extends``), the limbs' great-circle normals measured from the
limbs' ends, ξ = 0 as the pinhole, and what the omni loops refuse (their convergence from random
starts and their linearization: tests/test_all_robots_servo.py, which runs the variants too)."""

from __future__ import annotations

import dataclasses as dc
import textwrap
from types import SimpleNamespace

import numpy as np
import pytest

from drake_servo.analysis.simulation import simulate
from drake_servo.analysis.visibility import hidden_fractions, workspace_sample
from drake_servo.diagrams.rendered import measure_target
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    resolve,
)
from drake_servo.features.limbs import leg_directions_from_limbs
from drake_servo.features.target_detection import (
    TargetStatus,
    polygon_centroids,
    predicted_dot_ellipses,
    project,
    solve_target_pose,
)
from drake_servo.math.lines import (
    camera_line_from_image_line,
    cylinder_limbs,
    segment_distances,
)
from drake_servo.math.rotation import rotation_from_theta_u
from drake_servo.robots.camera import PinholeCamera, UnifiedCamera, camera_from_description
from drake_servo.robots.description import (
    RobotFileError,
    available_robots,
    load_robot_description,
)
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import (
    analytic_image_limbs,
    analytic_leg_visibility,
    analytic_target_pose,
)

OMNI = ("gough-stewart-omni", "par4-omni")
CONFIGURATIONS = 50
STARTS = 5


def robot(name: str):
    d = load_robot_description(name)
    return d, ParallelRobotModel(d), camera_from_description(d.camera)


def configurations(name: str, count: int, spread: float, seed: int) -> list[np.ndarray]:
    """Seeded reachable, regular configurations about the goal (±spread m, ±3·spread rad)."""
    d, model, _ = robot(name)
    half = np.r_[np.full(3, spread), np.full(model.dof - 3, 3.0 * spread)]
    return list(workspace_sample(model, d.goal, half, count, seed)[0])


def variant(tmp_path, text: str, name: str = "variant.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


OMNI_CAMERA = textwrap.dedent(
    """\
    camera:
      model: unified
      xi: {xi}
      field_of_view_deg: {fov}
      width: 1024
      height: 768
      alpha_u: 200.0
      alpha_v: 200.0
      u0: 512.0
      v0: 384.0
      position_B: [0.0, 0.0, 0.02]
      look_at_B: [0.0, 0.0, 1.0]
      up_B: [0.0, -1.0, 0.0]
    """
)


# Robot files ------------------------------------------------------------------------------------
def test_the_omni_variants_are_shipped_beside_the_thesis_robots():
    assert set(OMNI) <= set(available_robots(variants=True))
    assert not set(OMNI) & set(available_robots())
    for name in OMNI:
        d, _, camera = robot(name)
        assert isinstance(camera, UnifiedCamera) and d.camera.model == "unified"
        assert d.extends in available_robots()


def test_a_variant_takes_its_parents_sections_and_replaces_the_ones_it_gives():
    d, parent = load_robot_description("par4-omni"), load_robot_description("par4")
    assert d.legs == parent.legs and d.nacelle == parent.nacelle and d.dynamics == parent.dynamics
    assert d.goal == parent.goal and d.target == parent.target
    assert d.camera != parent.camera and d.trials == {} and parent.trials
    # sources: the parent's entries, the variant's replacing those of the same key
    assert d.sources["dimensions"] == parent.sources["dimensions"]
    assert d.sources["camera.pose"] != parent.sources["camera.pose"]
    assert set(parent.sources) <= set(d.sources)


@pytest.mark.parametrize(
    ("text", "culprit"),
    [
        (
            "extends: gough-stewart\n"
            + OMNI_CAMERA.format(xi=0.8, fov=[0, 90]).replace("unified", "fisheye"),
            "camera.model",
        ),
        ("extends: no-such-robot\n", "no-such-robot"),
        ("extends: variant.yaml\n", "extends this file again"),
        ("extends: [gough-stewart]\n", "extends"),
        (
            "extends: gough-stewart\ncamera:\n  xi: 0.5\n  width: 10\n  height: 10\n"
            "  alpha_u: 1.0\n  alpha_v: 1.0\n  position_B: [0, 0, 1]\n  look_at_B: [0, 0, 0]\n"
            "  up_B: [0, 1, 0]\n",
            "only a unified camera",
        ),
        ("extends: gough-stewart\n" + OMNI_CAMERA.format(xi=1.5, fov=[0, 100]), "camera.xi"),
        ("extends: gough-stewart\n" + OMNI_CAMERA.format(xi=0.8, fov=[0, 150]), "θ_max"),
        ("extends: gough-stewart\n" + OMNI_CAMERA.format(xi=0.8, fov=[60, 30]), "θ_max"),
        ("extends: gough-stewart\n" + OMNI_CAMERA.format(xi=0.8, fov=[0]), "field_of_view"),
        ("extends: gough-stewart\n" + OMNI_CAMERA.format(xi="nan", fov=[0, 90]), "camera.xi"),
    ],
)
def test_bad_omni_cameras_and_parents_are_refused_in_one_line(tmp_path, text, culprit):
    path = variant(tmp_path, "name: variant\n" + text)
    with pytest.raises(RobotFileError, match=culprit) as refused:
        load_robot_description(path)
    assert "\n" not in str(refused.value)


def test_a_chain_of_variants_is_followed_and_a_cycle_refused(tmp_path):
    variant(tmp_path, "name: a\nextends: b.yaml\n", "a.yaml")
    variant(tmp_path, "name: b\nextends: gough-stewart\nleg_radius: 0.02\n", "b.yaml")
    assert load_robot_description(tmp_path / "a.yaml").leg_radius == 0.02
    variant(tmp_path, "name: b\nextends: a.yaml\n", "b.yaml")
    with pytest.raises(RobotFileError, match="extends this file again"):
        load_robot_description(tmp_path / "a.yaml")


# The camera ------------------------------------------------------------------------------------
def test_the_field_of_view_bounds_what_the_unified_camera_sees():
    _, _, camera = robot("gough-stewart-omni")
    low, high = camera.field_of_view_rad
    angles = np.deg2rad([1.0, 60.0, 104.9, 105.1, 130.0])
    points = np.stack([np.sin(angles), 0.0 * angles, np.cos(angles)], axis=-1)
    np.testing.assert_array_equal(camera.sees(points), [True, True, True, False, False])
    assert np.isnan(camera.pixels(points[3:])).all()
    assert high == pytest.approx(np.deg2rad(105.0)) and low == 0.0
    # inside the field of view but outside the image rectangle
    narrow = dc.replace(camera, width=100, height=100, K=np.diag([200.0, 200.0, 1.0]))
    assert not narrow.sees(points[2:3])[0]


@pytest.mark.parametrize("name", OMNI)
def test_sphere_limbs_measured_from_the_limbs_ends_are_the_great_circle_normals(name):
    """With the true K and ξ the normals lifted from the limbs' end pixels are (3.9)'s exactly,
    signed as docs/conventions.md §Limb signs (A · nʲ = −R)."""
    _, model, camera = robot(name)
    for x in configurations(name, CONFIGURATIONS, 0.05, seed=1):
        legs = model.legs(x, X_FB=camera.X_CB)
        expected = cylinder_limbs(legs.p_FA1, legs.u_F, model.leg_radius)
        measured = camera.limb_features.measured(analytic_image_limbs(model, camera, x))
        np.testing.assert_allclose(measured, expected, atol=1e-12)
        np.testing.assert_allclose(
            np.einsum("lk,ljk->lj", legs.p_FA1, measured), -model.leg_radius, atol=1e-12
        )


def pinhole_as_unified(name: str = "gough-stewart"):
    """The robot's pinhole camera and the unified camera of ξ = 0 with its K, size and pose."""
    _, model, pinhole = robot(name)
    fields = {f.name: getattr(pinhole, f.name) for f in dc.fields(PinholeCamera)}
    return model, pinhole, UnifiedCamera(**fields, xi=0.0, field_of_view_rad=(0.0, np.pi / 2))


def test_xi_zero_measures_the_pinholes_normals_directions_and_visibility():
    model, pinhole, unified = pinhole_as_unified()
    for x in configurations("gough-stewart", CONFIGURATIONS, 0.05, seed=2):
        n_pinhole = camera_line_from_image_line(analytic_image_limbs(model, pinhole, x), pinhole.K)
        image = analytic_image_limbs(model, unified, x)
        n_unified = unified.limb_features.measured(image)
        np.testing.assert_allclose(n_unified, n_pinhole, atol=1e-12)
        legs = model.legs(x, X_FB=pinhole.X_CB)
        ends = legs.p_FA1[:, None, :] + model.leg_radius * n_pinhole
        np.testing.assert_allclose(image[..., 0, :], pinhole.pixels(ends), rtol=1e-13)
        np.testing.assert_allclose(
            leg_directions_from_limbs(n_unified, unified.limb_features), legs.u_F, atol=1e-12
        )
        np.testing.assert_array_equal(
            analytic_leg_visibility(model, unified, x), analytic_leg_visibility(model, pinhole, x)
        )


def test_xi_zero_runs_the_pinholes_direction_and_pose_loops(tmp_path):
    """The direction and pose laws read the camera through the leg directions and the target
    pose only: with ξ = 0 their loops are the pinhole's (the limb law's feature differs: the
    image line on a pinhole, the thesis's, the sphere normal on a unified camera)."""
    d = load_robot_description("gough-stewart")
    c = d.camera
    camera = OMNI_CAMERA.format(xi=0.0, fov=[0.0, 89.9])
    for key, value in [
        ("width: 1024", f"width: {c.width}"),
        ("height: 768", f"height: {c.height}"),
        ("alpha_u: 200.0", f"alpha_u: {c.alpha_u}"),
        ("alpha_v: 200.0", f"alpha_v: {c.alpha_v}"),
        ("u0: 512.0", f"u0: {c.u0}"),
        ("v0: 384.0", f"v0: {c.v0}"),
        ("position_B: [0.0, 0.0, 0.02]", f"position_B: {c.position_B}"),
        ("look_at_B: [0.0, 0.0, 1.0]", f"look_at_B: {c.look_at_B}"),
        ("up_B: [0.0, -1.0, 0.0]", f"up_B: {c.up_B}"),
    ]:
        camera = camera.replace(key, value)
    path = variant(tmp_path, "name: gs-xi0\nextends: gough-stewart\n" + camera)
    for law in ("directions", "pose"):
        pinhole = simulate(Scenario(law=LawConfig(name=law), run=RunConfig(duration=3.0)))
        unified = simulate(
            Scenario(robot=str(path), law=LawConfig(name=law), run=RunConfig(duration=3.0))
        )
        mine, theirs = (r.logs["pose_log"].values for r in (unified, pinhole))
        assert mine.shape == theirs.shape
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12)


# The target through the omni camera ------------------------------------------------------------
def _target_in_view(name: str, seed: int):
    d = load_robot_description(name)
    model, camera = ParallelRobotModel(d), camera_from_description(d.camera)
    half = np.r_[np.full(3, 0.05), np.full(model.dof - 3, 0.15)]
    for x in workspace_sample(model, d.goal, half, 5, seed)[0]:
        yield model, camera, *analytic_target_pose(model, camera, x)


def test_the_dots_pixels_at_xi_zero_are_the_pinholes_exactly():
    for model, camera, R_CP, p_CP in _target_in_view("gough-stewart", 3):
        pinhole = model.target_points_P @ R_CP.T + p_CP
        pixels, depth = project(camera.K, R_CP, p_CP, model.target_points_P, 0.0)
        uvw = pinhole @ camera.K.T
        np.testing.assert_array_equal(pixels, uvw[:, :2] / uvw[:, 2:])
        np.testing.assert_array_equal(depth, pinhole[:, 2])


def test_the_omni_pnp_finds_the_pose_of_exactly_projected_dots():
    """The dots' pixels through the unified model, lifted and solved in the tangent pinhole:
    the true pose to 1e-9, reprojected to 1e-6 px, from a guess 2 cm and 3° off."""
    for model, camera, R_CP, p_CP in _target_in_view("gough-stewart-omni", 4):
        centres = camera.pixels(model.target_points_P @ R_CP.T + p_CP)
        np.testing.assert_allclose(
            project(camera.K, R_CP, p_CP, model.target_points_P, camera.xi)[0], centres, atol=1e-9
        )
        R_guess = R_CP @ rotation_from_theta_u(np.radians([3.0, 0.0, 0.0]))
        R, p, rms = solve_target_pose(
            centres, model.target_points_P, camera.K, R_guess, p_CP + 0.02, camera.xi
        )
        np.testing.assert_allclose(R, R_CP, atol=1e-9)
        np.testing.assert_allclose(p, p_CP, atol=1e-9)
        assert rms < 1e-6


def test_the_omni_cameras_dot_centroids_are_off_their_centres_more_than_the_pinholes():
    """The predicted offsets the omni estimation corrects (features.target_detection's
    docstring): up to 0.02–0.05 px at gough-stewart-omni's goal, under 0.015 px on the
    pinhole's."""
    offsets = {}
    for name in ("gough-stewart-omni", "gough-stewart"):
        d = load_robot_description(name)
        model, camera = ParallelRobotModel(d), camera_from_description(d.camera)
        R_CP, p_CP = analytic_target_pose(model, camera, np.asarray(d.goal))
        rims, _ = predicted_dot_ellipses(
            camera.K, R_CP, p_CP, model.target_points_P, model.target_dot_radius, camera.xi
        )
        centres = project(camera.K, R_CP, p_CP, model.target_points_P, camera.xi)[0]
        offsets[name] = np.max(np.linalg.norm(polygon_centroids(rims) - centres, axis=-1))
    assert 0.02 < offsets["gough-stewart-omni"] < 0.05
    assert offsets["gough-stewart"] < 0.015


def test_polygon_centroids_are_the_discs_centres_and_a_triangles_mean():
    angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    disc = np.column_stack([3.0 + 2.0 * np.cos(angles), -1.0 + 0.5 * np.sin(angles)])
    triangle = np.array([[0.0, 0.0], [4.0, 0.0], [1.0, 3.0]])
    np.testing.assert_allclose(polygon_centroids(disc), [3.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(polygon_centroids(triangle), triangle.mean(axis=0), atol=1e-12)


def test_dots_too_small_for_the_omni_camera_are_said_so():
    """par4-omni's nacelle target is under a pixel in radius: not searched for."""
    d = load_robot_description("par4-omni")
    model, camera = ParallelRobotModel(d), camera_from_description(d.camera)
    grey = np.zeros((camera.height, camera.width), np.uint8)
    for x in workspace_sample(model, d.goal, np.r_[np.full(3, 0.05), 0.15], 5, 5)[0]:
        estimate = measure_target(grey, model, camera, x)
        assert estimate.status == TargetStatus.DOTS_TOO_SMALL
        assert "too small" in estimate.status.reason()


# Loops ------------------------------------------------------------------------------------------
def test_what_a_rendered_omni_camera_cannot_do_is_refused_in_one_line():
    scenario = Scenario(
        robot="par4-omni", law=LawConfig(joint_sensors=False), camera=RenderedCameraConfig()
    )
    with pytest.raises(ScenarioError, match="joint") as refused:
        resolve(scenario)
    assert "\n" not in str(refused.value)


def test_an_estimated_robot_with_another_camera_model_is_refused():
    with pytest.raises(ScenarioError, match="camera model"):
        resolve(Scenario(robot="gough-stewart-omni", estimated_robot="gough-stewart"))


# Visibility -------------------------------------------------------------------------------------
def test_segment_distances_match_a_brute_force_search():
    rng = np.random.default_rng(5)
    p0, p1, q0, q1 = (rng.normal(size=(60, 3)) for _ in range(4))
    s = np.linspace(0.0, 1.0, 1001)[:, None]
    brute = [
        np.min(
            np.linalg.norm(
                (p0[k] + s * (p1[k] - p0[k]))[:, None] - (q0[k] + s * (q1[k] - q0[k]))[None],
                axis=-1,
            )
        )
        for k in range(60)
    ]
    distances = segment_distances(p0, p1, q0, q1)
    assert np.all(distances <= np.array(brute) + 1e-12)
    np.testing.assert_allclose(distances, brute, atol=4e-3)


def test_a_leg_behind_another_is_hidden_and_the_front_one_is_not():
    front = [[-0.1, 0.0, 1.0], [0.1, 0.0, 1.0]]  # across the sight lines of the back leg's half
    back = [[0.0, 0.0, 2.0], [0.4, 0.0, 2.0]]
    legs = SimpleNamespace(p_FA1=np.array([front[0], back[0]]), p_FA2=np.array([front[1], back[1]]))
    hidden = hidden_fractions(legs, radius=1e-4, points=41)
    assert hidden[0] == 0.0
    # the back leg's points at x ≤ 0.2 m are behind the front leg's x ≤ 0.1 m at half the depth
    assert hidden[1] == pytest.approx(21 / 41)
