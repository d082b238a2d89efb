"""The convergence-domain classification (issue 5)."""

from __future__ import annotations

import numpy as np

from drake_servo.analysis.convergence_domain import OUTCOMES, convergence_domain
from drake_servo.diagrams.scenario import Scenario, resolve


def test_near_starts_converge_and_outcomes_are_classified():
    setup = resolve(Scenario(robot="par4"))
    results = convergence_domain(setup, radii=(0.02,), starts_per_shell=2, duration=20.0)
    assert len(results) == 2
    for r in results:
        assert r.outcome in OUTCOMES
        assert abs(np.linalg.norm(r.offset[:3]) - 0.02) < 1e-12
        assert r.outcome == "converged", r
