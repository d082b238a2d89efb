"""A sampled camera (issue 5, acceptance 2): the predicted largest stable λ·T, confirmed by
simulation on both sides of it (within 5 %)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_servo.analysis.sampled import largest_stable_gain_period
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import AnalyticCameraConfig, Scenario, resolve
from drake_servo.robots.description import load_robot_description, with_shifted_base_points
from drake_servo.robots.model import ParallelRobotModel


def test_exact_estimates_give_the_textbook_limits():
    setup = resolve(Scenario())
    assert largest_stable_gain_period(setup, 0) == pytest.approx(2.0, rel=1e-5)
    assert largest_stable_gain_period(setup, 1) == pytest.approx(1.0, rel=1e-5)
    assert largest_stable_gain_period(setup, 2) == pytest.approx((np.sqrt(5) - 1) / 2, rel=1e-5)


@pytest.mark.parametrize(("robot", "latency"), [("gough-stewart", 1), ("par4", 0)])
def test_simulation_confirms_the_predicted_limit(robot, latency):
    base = resolve(Scenario(robot=robot))
    description = load_robot_description(robot)
    offsets = np.random.default_rng(1).normal(0.0, 0.01, size=(len(description.legs), 3))
    setup = base.with_estimates(ParallelRobotModel(with_shifted_base_points(description, offsets)))
    critical = largest_stable_gain_period(setup, latency)
    start = setup.goal + np.r_[0.002, -0.002, 0.002, np.full(setup.model.dof - 3, 0.01)]
    errors = {}
    for factor in (0.95, 1.05):
        period = factor * critical / setup.gain
        sampled = setup.updated(
            {
                "start": start.tolist(),
                "camera": AnalyticCameraConfig(sampled=True),
                "sampling.latency_frames": latency,
                "sampling.frame_rate_hz": 1.0 / period,
                "run.duration": 120 * period,
            }
        )
        s = simulate(sampled).summary
        errors[factor] = (s, s["final_translation_error_m"] + s["final_rotation_error_rad"])
    initial = (
        errors[0.95][0]["initial_translation_error_m"]
        + errors[0.95][0]["initial_rotation_error_rad"]
    )
    assert errors[0.95][0]["failure"] is None and errors[0.95][1] < 0.1 * initial
    assert errors[1.05][0]["failure"] is not None or errors[1.05][1] > initial
