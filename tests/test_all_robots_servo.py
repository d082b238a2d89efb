"""The leg-limb, leg-direction and 3D pose servos on every shipped robot (issue 3): convergence,
linearization, and the direction law's blind spot on the I4L (§3.5.2)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.observability import observability
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, Scenario, ScenarioError, check_pose, resolve
from drake_servo.robots.description import available_robots

ROBOTS = available_robots(variants=True)  # the thesis's robots and their variants
# The direction law cannot observe every DOF of the I4L (§3.5.2).
OBSERVABLE = [
    (r, law)
    for r in ROBOTS
    for law in ("limbs", "directions", "pose")
    if (r, law) != ("i4l", "directions")
]


def test_the_seven_robots_of_the_thesis_are_shipped():
    assert set(ROBOTS) >= {"gough-stewart", "par4", "space", "h4", "i4r", "i4l", "orthoglide"}


@pytest.mark.parametrize(("robot", "law"), OBSERVABLE)
def test_servo_converges_from_the_default_start(robot, law):
    s = simulate(Scenario(robot=robot, law=LawConfig(name=law))).summary
    assert s["failure"] is None, s["failure"]
    assert s["final_translation_error_m"] < 1e-6
    assert s["final_rotation_error_rad"] < 1e-6


@pytest.mark.parametrize(("robot", "law"), OBSERVABLE)
def test_linearization_has_dof_eigenvalues_all_minus_gain(robot, law):
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law, gain=2.0)))
    result = linearize_at_goal(setup)
    assert result.state_dimension == setup.model.dof
    np.testing.assert_allclose(result.eigenvalues.real, -2.0, atol=1e-6)
    np.testing.assert_allclose(result.eigenvalues.imag, 0.0, atol=1e-6)


@pytest.mark.parametrize(("robot", "law"), OBSERVABLE)
def test_observable_laws_have_full_rank(robot, law):
    assert observability(resolve(Scenario(robot=robot, law=LawConfig(name=law)))).observable


def test_direction_law_cannot_see_the_i4l_translation():
    """§3.5.2: equal motor motions translate the I4L without changing a leg direction; with its
    rack-and-pinion nacelle (A.11) the rotation θ only slides the halves along x_b too."""
    report = observability(resolve(Scenario(robot="i4l", law=LawConfig(name="directions"))))
    assert report.rank == 2 and report.dof == 4
    null = report.unobservable
    # The unobservable space is spanned by pure x translation and pure θ.
    expected = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_allclose(null @ null.T, np.eye(2), atol=1e-9)
    np.testing.assert_allclose(np.linalg.svd(null @ expected.T, compute_uv=False), 1.0, atol=1e-8)
    with pytest.raises(ScenarioError, match=r"cannot servo the i4l.*rank 2 < 4"):
        simulate(Scenario(robot="i4l", law=LawConfig(name="directions")))
    # ... while the limbs see every motion (they depend on the leg positions, not only directions).
    assert observability(resolve(Scenario(robot="i4l", law=LawConfig(name="limbs")))).observable


@pytest.mark.parametrize("robot", ["gough-stewart", "par4", "orthoglide"])
def test_pose_law_without_joint_sensors_converges(robot):
    """(2.43): D_inv from the measured pose alone."""
    s = simulate(Scenario(robot=robot, law=LawConfig(name="pose", joint_sensors=False))).summary
    assert s["failure"] is None and s["converged"], s


@pytest.mark.parametrize("law", ["limbs", "pose"])
def test_adaptive_gain_linearizes_to_its_value_at_zero_and_converges_faster(law):
    adaptive = Scenario(law=LawConfig(name=law, adaptive_gain=[8.0, 0.8, 200.0]))
    linear = linearize_at_goal(resolve(adaptive))
    np.testing.assert_allclose(linear.eigenvalues.real, -8.0, atol=1e-6)
    s = simulate(adaptive).summary
    constant = simulate(Scenario(law=LawConfig(name=law, gain=0.8))).summary
    assert s["converged"] and s["time_to_converge_s"] < constant["time_to_converge_s"]


# Spread of the random starts about the goal: translation (m) and each angle (rad). The Space
# robot's limb law converges on a smaller domain (its robot file says why).
SPREAD = {"space": (0.03, 0.05)}
DEFAULT_SPREAD = (0.05, 0.12)


def random_starts(setup, count: int, seed: int) -> list[np.ndarray]:
    """Reachable, regular starts with every leg (and the target) in the image."""
    translation, angle = SPREAD.get(setup.robot, DEFAULT_SPREAD)
    scale = np.r_[np.full(3, translation), np.full(setup.model.dof - 3, angle)]
    rng = np.random.default_rng(seed)
    starts: list[np.ndarray] = []
    while len(starts) < count:
        x = setup.goal + rng.uniform(-1.0, 1.0, setup.model.dof) * scale
        try:
            check_pose(setup, x, "start")
        except ValueError:
            continue
        starts.append(x)
    return starts


@pytest.mark.parametrize(("robot", "law"), OBSERVABLE)
def test_servo_converges_from_five_random_starts(robot, law):
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    for x in random_starts(setup, count=5, seed=11):
        s = simulate(Scenario(robot=robot, start=x.tolist(), law=LawConfig(name=law))).summary
        assert s["failure"] is None, (x, s["failure"])
        assert s["final_translation_error_m"] < 1e-6, x
        assert s["final_rotation_error_rad"] < 1e-6, x


VISION_ONLY = [
    (robot, law)
    for robot, law in OBSERVABLE
    if law != "pose" and resolve(Scenario(robot=robot)).model.dof < 6
]


@pytest.mark.parametrize(("robot", "law"), VISION_ONLY)
def test_leg_laws_by_vision_alone_converge_and_linearize(robot, law):
    """§4.2.2.2: without joint sensors the configuration is fitted to the limbs ((4.26))."""
    scenario = Scenario(robot=robot, law=LawConfig(name=law, joint_sensors=False))
    s = simulate(scenario).summary
    assert s["failure"] is None and s["converged"], s
    eigenvalues = linearize_at_goal(resolve(scenario)).eigenvalues
    np.testing.assert_allclose(eigenvalues.real, -1.0, atol=1e-6)


def test_leg_laws_by_vision_alone_need_joint_sensors_on_rigid_nacelles():
    with pytest.raises(ScenarioError, match="needs the joint sensors"):
        resolve(Scenario(robot="gough-stewart", law=LawConfig(joint_sensors=False)))
