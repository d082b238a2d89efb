"""Stability maps (issue 5): −λ at zero error, Drake's margin equal to the model's over a map of
each error family (base points, camera rotation, focal lengths), and the critical size between
a stable and an unstable grid point. Simulation on both sides of a critical error is tested in
tests/test_robustness.py (base points and camera rotation)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_servo.analysis.linearization import linearize_at_goal, predicted_closed_loop_matrix
from drake_servo.analysis.stability_map import (
    applies,
    camera_rotation_family,
    default_families,
    focal_family,
    margin_curves,
    stability_map,
)
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve

CASES = [("gough-stewart", "limbs"), ("gough-stewart", "pose"), ("par4", "limbs"), ("par4", "pose")]


@pytest.mark.parametrize(("robot", "law"), CASES)
def test_map_starts_at_minus_lambda_and_equals_the_model_prediction(robot, law):
    gain = 2.0
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law, gain=gain)))
    for family in default_families(setup.model.leg_count):
        if not applies(family, law):
            continue
        stability = stability_map(setup, family, directions=4, sizes=3, tolerance=0.1)
        np.testing.assert_allclose(stability.margins[:, 0], -gain, atol=1e-6)
        np.testing.assert_allclose(stability.model_margins[:, 0], -gain, atol=1e-6)
        finite = np.isfinite(stability.margins)
        assert finite.sum() >= 6, family.name
        np.testing.assert_allclose(
            stability.model_margins[finite], stability.margins[finite], atol=1e-6
        )


@pytest.mark.parametrize(
    ("robot", "law", "family", "direction", "size"),
    [
        ("par4", "pose", camera_rotation_family(), [0.6, 0.0, 0.8], 0.3),
        ("gough-stewart", "limbs", focal_family(), [0.8, -0.6], 0.2),
    ],
)
def test_model_prediction_holds_on_the_whole_spectrum(robot, law, family, direction, size):
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    estimated = family.apply(setup, np.array(direction), size)
    linear = np.linalg.eigvals(linearize_at_goal(estimated).A)
    model = np.linalg.eigvals(predicted_closed_loop_matrix(estimated))
    np.testing.assert_allclose(np.sort_complex(linear), np.sort_complex(model), atol=1e-6)


def test_critical_size_separates_stable_from_unstable_margins():
    setup = resolve(Scenario(robot="gough-stewart", law=LawConfig(name="limbs")))
    family = camera_rotation_family()
    (curve,) = [
        c for c in margin_curves(setup, family, sizes=4, tolerance=1e-5) if c.direction == "x_C"
    ]
    assert curve.critical is not None
    along = family.along(family.named["x_C"])
    below = linearize_at_goal(along(setup, 0.99 * curve.critical)).margin
    above = linearize_at_goal(along(setup, 1.01 * curve.critical)).margin
    assert below < 0.0 < above
