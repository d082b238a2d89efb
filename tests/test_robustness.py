"""Stability with estimated geometry (issue 5, acceptance 1): Drake's linearization equals the
model's −λ D_inv⁻¹ D̂_inv L̂⁺ L on every robot, and simulation agrees on both sides of a critical
calibration error."""

from __future__ import annotations

import numpy as np
import pytest

from drake_servo.analysis.linearization import (
    linearize_at_goal,
    predicted_closed_loop_matrix,
    sorted_eigenvalues,
)
from drake_servo.analysis.robustness import critical_error, with_camera_rotated
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.robots.description import (
    available_robots,
    load_robot_description,
    with_shifted_base_points,
)
from drake_servo.robots.model import ParallelRobotModel


@pytest.mark.parametrize("robot", available_robots())
@pytest.mark.parametrize("law", ["limbs", "pose"])
def test_linearization_equals_the_model_spectrum_for_random_estimates(robot, law):
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    description = load_robot_description(robot)
    rng = np.random.default_rng(17)
    for _ in range(3):
        offsets = rng.normal(0.0, 0.01, size=(len(description.legs), 3))
        estimated = setup.with_estimates(
            ParallelRobotModel(with_shifted_base_points(description, offsets))
        )
        linear = linearize_at_goal(estimated).eigenvalues
        predicted = sorted_eigenvalues(predicted_closed_loop_matrix(estimated))
        np.testing.assert_allclose(linear, predicted, atol=1e-6)


# A fixed pattern of base-point errors (one random unit offset per leg), scaled by the error size:
# uniform shifts of every base point are tolerated beyond 50 cm (docs/robustness.md).
PATTERN = np.random.default_rng(3).normal(size=(6, 3))
PATTERN /= np.linalg.norm(PATTERN, axis=1, keepdims=True)


def scaled_pattern(setup, size):
    description = load_robot_description(setup.robot)
    shifted = with_shifted_base_points(description, size * PATTERN)
    return setup.with_estimates(ParallelRobotModel(shifted))


def camera_tilted(setup, angle):
    """The estimated camera turned about its x axis (the limb law's most sensitive camera error,
    docs/stability.md)."""
    return with_camera_rotated(setup, [1.0, 0.0, 0.0], angle)


@pytest.mark.parametrize(
    ("perturb", "largest"),
    [(scaled_pattern, 0.5), (camera_tilted, 0.5)],
    ids=["base_points", "camera_rotation"],
)
def test_simulation_agrees_with_the_verdict_on_both_sides_of_the_critical_error(perturb, largest):
    base = resolve(Scenario(robot="gough-stewart", law=LawConfig(name="limbs")))
    critical = critical_error(base, perturb, largest=largest, tolerance=1e-4)
    assert critical is not None
    near_goal = base.goal + np.array([0.002, -0.002, 0.002, 0.01, 0.0, -0.01])
    outcomes = {}
    for factor in (0.8, 1.25):
        setup = perturb(base, factor * critical).with_start(near_goal)
        margin = linearize_at_goal(setup).margin
        duration = min(20.0 / abs(margin), 200.0)
        outcomes[factor] = (
            margin,
            simulate(setup.updated({"run.duration": duration})).summary,
        )
    stable_margin, stable = outcomes[0.8]
    unstable_margin, unstable = outcomes[1.25]
    assert stable_margin < 0.0 < unstable_margin
    assert stable["failure"] is None and stable["final_translation_error_m"] < 1e-5
    initial = unstable["initial_translation_error_m"] + unstable["initial_rotation_error_rad"]
    final = unstable["final_translation_error_m"] + unstable["final_rotation_error_rad"]
    assert unstable["failure"] is not None or final > 10.0 * initial
