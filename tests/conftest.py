"""Shared fixtures: the shipped Gough-Stewart set-up."""

from __future__ import annotations

import pytest

from drake_servo.diagrams.scenario import Scenario, resolve


@pytest.fixture(scope="session")
def gough_setup():
    """The Gough-Stewart limb-servo set-up of the shipped robot file, exact estimates, λ = 1."""
    return resolve(Scenario())
