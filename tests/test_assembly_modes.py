"""Assembly modes of the hidden robot (issue 18): drake_servo.analysis.assembly_modes.

The Gough-Stewart platform observed through three of its legs has several poses with the
features of a configuration (the hidden robot's assembly modes; Briot, Martinet, Rosenzveig,
IEEE T-RO 31(6), 2015), through all six one. The multi-start search is checked against the
algebraic solution of the three-leg case (a triangle with its vertices on three lines,
three_leg_modes), every mode against the camera model's own features, and a 4-DOF robot seen
through all its legs has one pose.

Legs (0, 2, 4) are observed: robots/gough-stewart.yaml has six distinct platform points (pairs
at 60°, 180°, 300° ± 15°), so any three make a triangle; these three give six modes at the
configurations below. Configurations are drawn as in tests/test_kinematics_all_robots.py: around
the goal, ±5 cm and ±0.15 rad, reachable, seeded.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from test_kinematics_all_robots import ROBOTS, configurations, directional_derivative

from drake_servo.analysis.assembly_modes import assembly_modes, pose_distance, three_leg_modes
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.robots.model import UnreachablePoseError
from drake_servo.systems.camera import analytic_image_limbs

TRIANGLE = (0, 2, 4)
FEATURE_TOLERANCE = 1e-9
SAME_POSE = 1e-7  # m, rad: a multi-start pose and an algebraic one are the same
DISTINCT_POSES = 1e-3  # m, rad: distinct modes are at least this far apart
SHORTEST_LEG = 1e-9  # m: at l_i = 0 the platform point is on the base point, leg i has no direction


@functools.cache
def setup_of(robot: str, law: str):
    return resolve(Scenario(robot=robot, law=LawConfig(name=law)))


@functools.cache
def configuration(robot: str, seed: int) -> np.ndarray:
    """A seeded reachable configuration about the robot file's goal (±5 cm, ±0.15 rad)."""
    model = setup_of(robot, "limbs").model
    rng = np.random.default_rng(seed)
    spread = np.r_[np.full(3, 0.05), np.full(model.dof - 3, 0.15)]
    for _ in range(100):
        x = model.home + rng.uniform(-1.0, 1.0, model.dof) * spread
        try:
            model.check_reachable(x)
        except UnreachablePoseError:
            continue
        return x
    raise AssertionError(f"{robot}: no reachable configuration")


@functools.cache
def modes(robot: str, law: str, seed: int, legs: tuple[int, ...]):
    return assembly_modes(setup_of(robot, law), configuration(robot, seed), legs)


def feature_errors(robot: str, legs, pose, x) -> tuple[float, float]:
    """max |f(pose) − f(x)| of the observed legs' image limbs (signed: analytic_image_limbs) and
    of their directions in the camera frame, computed here from the camera model."""
    setup, index = setup_of(robot, "limbs"), list(legs)
    model, camera = setup.model, setup.camera
    limbs = (
        analytic_image_limbs(model, camera, pose)[index]
        - analytic_image_limbs(model, camera, x)[index]
    )
    directions = (
        model.legs(pose, X_FB=camera.X_CB).u_F[index] - model.legs(x, X_FB=camera.X_CB).u_F[index]
    )
    return float(np.max(np.abs(limbs))), float(np.max(np.abs(directions)))


def test_three_legs_give_several_modes_and_six_legs_one():
    """Legs (0, 2, 4), limbs: at least two distinct poses with the configuration's limbs, the
    configuration first; their observed legs' lengths (the hidden robot's passive joints) tell
    them apart. All six legs: the configuration alone."""
    x = configuration("gough-stewart", 0)
    found = modes("gough-stewart", "limbs", 0, TRIANGLE)
    model = setup_of("gough-stewart", "limbs").model
    assert len(found.poses) >= 2
    assert pose_distance(model, found.poses[0], x) < 1e-12
    for i, pose in enumerate(found.poses):
        assert max(feature_errors("gough-stewart", TRIANGLE, pose, x)) < FEATURE_TOLERANCE
        for other in found.poses[:i]:
            assert pose_distance(model, pose, other) > DISTINCT_POSES
            lengths = model.joint_positions(pose) - model.joint_positions(other)
            assert np.max(np.abs(lengths[list(TRIANGLE)])) > DISTINCT_POSES
    assert np.all(found.residuals < 1e-10) and np.all(found.feature_errors < FEATURE_TOLERANCE)
    assert found.hits.sum() + found.unconverged == found.starts

    alone = modes("gough-stewart", "limbs", 0, tuple(range(6)))
    assert len(alone.poses) == 1 and alone.hits[0] > 0
    assert pose_distance(model, alone.poses[0], x) < 1e-12
    assert alone.within_ranges[0] and alone.legs_in_image[0]


@pytest.mark.parametrize(
    ("robot", "law", "seed"),
    [
        ("gough-stewart", "limbs", 0),
        ("gough-stewart", "directions", 1),
        ("gough-stewart", "directions", 2),
        ("gough-stewart", "directions", 3),
        ("space", "directions", 0),
    ],
)
def test_multistart_finds_the_algebraic_set(robot, law, seed):
    """The multi-start set is three_leg_modes's real solutions with every leg length l_i > 0
    (l_i < 0 would reverse leg i: another direction, other limbs), one to one. Those are
    verified here by reprojection; the real solutions are even in number, at most 8 (Bézout).
    The Space has three legs, observed all: its platform triangle is its base triangle, so
    l = 0 is always a (rejected) solution."""
    legs = TRIANGLE if robot == "gough-stewart" else (0, 1, 2)
    model = setup_of(robot, law).model
    x = configuration(robot, seed)
    poses, lengths = three_leg_modes(model, x, legs)
    assert len(poses) % 2 == 0 and len(poses) <= 8
    algebraic = poses[np.all(lengths > SHORTEST_LEG, axis=1)]
    for pose in algebraic:
        assert max(feature_errors(robot, legs, pose, x)) < FEATURE_TOLERANCE
    found = modes(robot, law, seed, legs)
    assert len(found.poses) == len(algebraic)
    for pose in found.poses:
        assert min(pose_distance(model, pose, other) for other in algebraic) < SAME_POSE


@pytest.mark.parametrize("law", ["limbs", "directions"])
def test_every_mode_reproduces_the_features_of_both_laws(law):
    """Each mode's image limbs and leg directions, recomputed by the camera model, equal the
    configuration's to 1e-9; the two laws' sets are one (a leg_length leg's limbs and direction
    determine each other)."""
    x = configuration("gough-stewart", 0)
    found = modes("gough-stewart", law, 0, TRIANGLE)
    for pose in found.poses:
        limbs, directions = feature_errors("gough-stewart", TRIANGLE, pose, x)
        assert limbs < FEATURE_TOLERANCE and directions < FEATURE_TOLERANCE
    other = modes("gough-stewart", "directions" if law == "limbs" else "limbs", 0, TRIANGLE)
    model = setup_of("gough-stewart", law).model
    assert len(other.poses) == len(found.poses)
    for a, b in zip(found.poses, other.poses, strict=True):
        assert pose_distance(model, a, b) < SAME_POSE


@pytest.mark.parametrize("law", ["limbs", "directions"])
def test_par4_seen_through_all_its_legs_has_one_pose(law):
    x = configuration("par4", 0)
    found = modes("par4", law, 0, (0, 1, 2, 3))
    assert len(found.poses) == 1
    assert pose_distance(setup_of("par4", law).model, found.poses[0], x) < 1e-12
    assert found.hits[0] > found.starts // 2
    assert found.within_ranges[0] and found.legs_in_image[0]


def test_bad_requests_are_refused():
    """Two Gough-Stewart legs fix 4 of 6 DOF (a continuum); the pose law sees no legs; leg
    indices out of range; the algebraic check needs three leg_length legs on a rigid nacelle."""
    x = configuration("gough-stewart", 0)
    with pytest.raises(ValueError, match="continuum"):
        assembly_modes(setup_of("gough-stewart", "directions"), x, (0, 2))
    with pytest.raises(ValueError, match="observes no legs"):
        assembly_modes(setup_of("gough-stewart", "pose"), x, TRIANGLE)
    with pytest.raises(ValueError, match="expected indices"):
        assembly_modes(setup_of("gough-stewart", "limbs"), x, (0, 6))
    with pytest.raises(ValueError, match="leg_length"):
        three_leg_modes(setup_of("par4", "limbs").model, configuration("par4", 0), (0, 1, 2))


@pytest.mark.parametrize("law", ["limbs", "directions"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_the_searched_features_jacobian_matches_finite_differences(robot, law):
    """∂f/∂x of the features the search matches (oriented axes or directions of every leg),
    composed from the library's M, G^1_2 and S, against finite differences of f at random
    configurations, column by column."""
    from drake_servo.analysis.assembly_modes import _ObservedFeatures

    setup = setup_of(robot, law)
    features = _ObservedFeatures(setup, tuple(range(setup.model.leg_count)))
    for x in configurations(robot)[:10]:
        J = features.jacobian(x)
        scale = np.abs(J).max()
        for k, xdot in enumerate(np.eye(setup.model.dof)):
            fd = directional_derivative(features, x, xdot)
            np.testing.assert_allclose(J[:, k], fd, atol=1e-7 * scale, rtol=1e-6)
