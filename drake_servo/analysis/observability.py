"""Observability of the platform twist by a law's features (thesis §3.5.2).

The direction law cannot see every motion of every robot: on the I4L, equal motions of the
motors translate the whole mechanism without changing any leg direction. This module reports,
for a robot, a law and a configuration, the rank and singular values of the interaction matrix
and the motions it cannot see; for a leg law, with a subset of the legs observed too, and which
minimal leg sets keep full rank (servoing some legs only: the hidden robot of Briot, Martinet and
Rosenzveig, IEEE T-RO 31(6), 2015, whose actuators are the observed features).
"""

from __future__ import annotations

import dataclasses as dc
import itertools

import numpy as np

from drake_servo.analysis.linearization import true_interaction_matrix
from drake_servo.diagrams.scenario import ScenarioError, ServoSetup
from drake_servo.features.laws import leg_rows
from drake_servo.math.pose import COORDINATE_NAMES
from drake_servo.systems.estimation import TWIST_ORIGIN_C

# Singular values below this fraction of the largest count as zero.
RANK_TOLERANCE = 1e-8
# The workspace sample about the goal where leg sets are judged (as the identification design).
WORKSPACE_SPREAD_M, WORKSPACE_SPREAD_RAD = 0.05, 0.1


@dc.dataclass
class Observability:
    """The interaction matrix L (ė = L V) of a law at one configuration.

    Args:
        robot: the robot's name.
        law: the law's name.
        dof: the controlled DOF.
        rank: the numerical rank of L.
        singular_values: of L for coordinate rates ẋ (units of the coordinates), largest first.
        unobservable: an orthonormal basis of the coordinate rates ẋ that L does not see,
            (dof − rank, dof); components named by COORDINATE_NAMES.
    """

    robot: str
    law: str
    dof: int
    rank: int
    singular_values: np.ndarray
    unobservable: np.ndarray
    legs: tuple[int, ...] = ()  # the observed legs, from 1; (): every leg

    @property
    def observable(self) -> bool:
        return self.rank == self.dof

    def describe(self) -> str:
        """The unobservable motions in words, e.g. "x + 0.02 θ"."""
        names = COORDINATE_NAMES[self.dof]
        motions = []
        for v in self.unobservable:
            v = v / v[np.argmax(np.abs(v))]
            terms = [f"{c:+.3g} {n}" for c, n in zip(v, names, strict=True) if abs(c) > 1e-6]
            motions.append("(" + " ".join(terms) + ")")
        return ", ".join(motions)

    def summary(self) -> dict:
        return {
            "legs": list(self.legs) or None,
            "rank": self.rank,
            "dof": self.dof,
            "singular_values": self.singular_values.tolist(),
            "unobservable_coordinate_rates": self.unobservable.tolist(),
            "coordinates": list(COORDINATE_NAMES[self.dof]),
        }


def observability(setup: ServoSetup, x=None) -> Observability:
    """Rank, singular values and unobservable motions of the law's TRUE interaction matrix at
    coordinates x (default: the goal)."""
    x = setup.goal if x is None else np.asarray(x, dtype=float)
    L = true_interaction_matrix(setup, x)
    S = setup.model.twist_from_coordinate_rates(x, setup.camera.X_CB, TWIST_ORIGIN_C)
    _, s, Vt = np.linalg.svd(L @ S)
    rank = _rank(s)
    legs = tuple(i + 1 for i in setup.observed_legs)
    return Observability(setup.robot, setup.law, setup.model.dof, rank, s, Vt[rank:], legs)


def _rank(singular_values: np.ndarray) -> int:
    return int(np.sum(singular_values > RANK_TOLERANCE * singular_values[0]))


def full_rank_leg_set(setup: ServoSetup, L_rates: list[np.ndarray], legs: tuple[int, ...]) -> bool:
    """Whether observing ``legs`` (0-based) gives full rank at every configuration, from each
    configuration's L for coordinate rates with every leg observed."""
    rows = leg_rows(setup.law, legs)
    return all(_rank(np.linalg.svd(L[rows], compute_uv=False)) == setup.model.dof for L in L_rates)


def coordinate_rate_matrices(setup: ServoSetup, configurations) -> list[np.ndarray]:
    """L S (ė = L S ẋ) at each configuration (k, dof) with every leg observed: the rows of leg i
    (0-based) are leg_rows(law, [i])."""
    every_leg = dc.replace(setup, observed_legs=())
    return [
        true_interaction_matrix(every_leg, x)
        @ setup.model.twist_from_coordinate_rates(x, setup.camera.X_CB, TWIST_ORIGIN_C)
        for x in np.atleast_2d(configurations)
    ]


def workspace_sample(setup: ServoSetup, count: int, seed: int) -> np.ndarray:
    """The goal and ``count`` configurations about it (±WORKSPACE_SPREAD_M, ±WORKSPACE_SPREAD_RAD;
    reachable, regular, every leg and the target seen): where leg sets are judged."""
    from drake_servo.analysis.identification import design_configurations  # (rendering too)

    sample = design_configurations(setup, count, WORKSPACE_SPREAD_M, WORKSPACE_SPREAD_RAD, seed)
    return np.vstack([setup.goal, sample])


def minimal_leg_sets(setup: ServoSetup, configurations) -> list[tuple[int, ...]]:
    """The minimal sets of legs (from 1) whose features give a leg law full rank at every one of
    ``configurations`` (coordinates, (k, dof)): full rank is kept by adding legs (rows), so the
    sets are searched by increasing size, skipping supersets of the sets already found."""
    if setup.law == "pose":
        raise ScenarioError("the pose law observes the target, not the legs")
    L_rates = coordinate_rate_matrices(setup, configurations)
    found: list[tuple[int, ...]] = []
    for size in range(1, setup.model.leg_count + 1):
        for legs in itertools.combinations(range(setup.model.leg_count), size):
            if any(set(m) <= set(legs) for m in found):
                continue
            if full_rank_leg_set(setup, L_rates, legs):
                found.append(legs)
    return [tuple(i + 1 for i in legs) for legs in found]


def require_observable(setup: ServoSetup) -> None:
    """Raise ScenarioError when the law cannot observe every controlled DOF at the goal."""
    report = observability(setup)
    if not report.observable:
        law = f"the {setup.law} law"
        hint = "use another law (e.g. --law limbs)"
        if report.legs:
            law += f" observing legs {', '.join(map(str, report.legs))}"
            hint = "observe more legs (drake-servo observability --minimal-leg-sets)"
        raise ScenarioError(
            f"{law} cannot servo the {setup.robot}: at the goal its interaction matrix has rank "
            f"{report.rank} < {report.dof}, it does not see the motions {report.describe()} "
            f"(coordinate rates); {hint}"
        )
