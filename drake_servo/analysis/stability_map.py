"""Stability maps (issue 5): the linearized loop's margin — its largest real eigenvalue, Drake's
``Linearize`` at the goal, cross-checked with the model's −λ D_inv⁻¹ D̂_inv L̂⁺ L — as a function
of the size and the direction of a geometric error of the estimates, and the critical size along
each direction (bisection on the margin's sign, :mod:`drake_servo.analysis.robustness`).

An :class:`ErrorFamily` is a space of errors of one kind (the base points A0i, the camera
orientation, the focal lengths) with a plane of directions for the polar map and named
directions for the curves and the table (e.g. A0i along x and along z of B, as Tab. 2.9–2.10
along those of the camera).
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

import numpy as np

from drake_servo.analysis.linearization import (
    linearize_at_goal,
    predicted_closed_loop_matrix,
    sorted_eigenvalues,
)
from drake_servo.analysis.robustness import (
    Perturbation,
    bisect_stability_limit,
    with_base_points_shifted,
    with_camera_rotated,
    with_focal_scaled,
)
from drake_servo.diagrams.scenario import ServoSetup


@dc.dataclass(frozen=True)
class ErrorFamily:
    """Errors of one kind: ``apply(setup, direction, size)`` gives the set-up whose estimates
    are off by ``size`` (SI) along the unit ``direction`` of the family's error space.

    Args:
        name: short name (file names, tables).
        title: what the errors are, for the figures.
        unit: display unit of the sizes; ``per_unit``: SI → display factor.
        largest: largest size searched (SI).
        plane: two orthonormal directions spanning the polar map's plane (angles 0 and 90°).
        plane_names: their names, for the map's axes.
        named: directions of the curves and of the critical-error table.
        apply: the perturbation.
        model_check: whether the model prediction holds for the set-up (False where the
            measured features depend on the erroneous estimate itself).
    """

    name: str
    title: str
    unit: str
    per_unit: float
    largest: float
    plane: tuple[np.ndarray, np.ndarray]
    plane_names: tuple[str, str]
    named: dict[str, np.ndarray]
    apply: Callable[[ServoSetup, np.ndarray, float], ServoSetup]
    model_check: Callable[[ServoSetup], bool] = lambda setup: True

    def direction(self, angle: float) -> np.ndarray:
        """The unit direction at ``angle`` (rad) in the map's plane."""
        return np.cos(angle) * self.plane[0] + np.sin(angle) * self.plane[1]

    def along(self, direction: np.ndarray) -> Perturbation:
        return lambda setup, size: self.apply(setup, direction, size)


def _shift_base_points(setup: ServoSetup, direction: np.ndarray, size: float) -> ServoSetup:
    """Base points moved by size·√n·direction (legs·3 unit vector): RMS displacement = size."""
    legs = setup.model.leg_count
    return with_base_points_shifted(setup, size * np.sqrt(legs) * direction.reshape(legs, 3))


def _common(axis, legs: int) -> np.ndarray:
    return np.tile(np.asarray(axis, dtype=float), legs) / np.sqrt(legs)


def base_point_family(legs: int, random_directions: int = 3, seed: int = 0) -> ErrorFamily:
    """Every A0i moved together in the x–z plane of B (the thesis's study, Tab. 2.9–2.10, moves
    them along the camera's x and z), plus random directions of the legs·3 error space (each leg
    its own offset); size: RMS shift, m."""
    rng = np.random.default_rng(seed)
    named = {"+x": _common([1, 0, 0], legs), "+z": _common([0, 0, 1], legs)}
    named |= {"-x": -named["+x"], "-z": -named["+z"]}
    for k in range(random_directions):
        v = rng.normal(size=3 * legs)
        named[f"random {k + 1}"] = v / np.linalg.norm(v)
    return ErrorFamily(
        "base_points", "A0i shifted (common shift in the x–z plane of B)", "cm", 100.0, 0.5,
        (named["+x"], named["+z"]), ("+x", "+z"), named, _shift_base_points,
    )  # fmt: skip


def random_base_point_family(legs: int, seed: int = 1) -> ErrorFamily:
    """A0i errors in a random plane of the legs·3 error space (seeded); size: RMS shift, m."""
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3 * legs, 2)))
    plane = (q[:, 0], q[:, 1])
    return ErrorFamily(
        "base_points_random", f"A0i errors in a random plane (seed {seed})", "cm", 100.0, 0.5,
        plane, ("e1", "e2"), {"e1": plane[0], "e2": plane[1]}, _shift_base_points,
    )  # fmt: skip


def camera_rotation_family() -> ErrorFamily:
    """The estimated camera turned about an axis of the camera frame; size: angle, rad."""
    x, y, z = np.eye(3)
    return ErrorFamily(
        "camera_rotation", "camera rotated about an axis of the x_C–y_C plane", "°",
        180.0 / np.pi, np.pi / 2, (x, y), ("x_C", "y_C"), {"x_C": x, "y_C": y, "z_C": z},
        lambda setup, axis, angle: with_camera_rotated(setup, axis, angle),
    )  # fmt: skip


def focal_family() -> ErrorFamily:
    """Estimated focal lengths α̂ = (1 + size·d) α, d in the (α_u, α_v) plane; size: relative.
    The pose law's target pose does not depend on K̂ here (analytic camera): not applicable."""
    u, v = np.eye(2)
    both = np.array([1.0, 1.0]) / np.sqrt(2.0)
    return ErrorFamily(
        "focal", "focal lengths scaled (direction in the α_u–α_v plane)", "%", 100.0, 0.5,
        (u, v), ("α_u", "α_v"), {"both +": both, "both -": -both, "α_u": u, "α_v": v},
        lambda setup, d, size: with_focal_scaled(setup, 1.0 + size * d[0], 1.0 + size * d[1]),
        # The directions are measured with K̂ (3.7), and an omni camera's limbs too (lifted
        # with K̂): the prediction, which takes the features as the true camera's, does not hold.
        model_check=lambda setup: setup.law != "directions" and setup.camera_model == "pinhole",
    )  # fmt: skip


def default_families(legs: int, seed: int = 0) -> list[ErrorFamily]:
    """The families of the stability study; ``seed`` fixes the random directions and plane."""
    return [
        base_point_family(legs, seed=seed),
        random_base_point_family(legs, seed=seed + 1),
        camera_rotation_family(),
        focal_family(),
    ]


def applies(family: ErrorFamily, law: str) -> bool:
    """Whether the errors of ``family`` can change the ``law``'s loop at all."""
    return not (family.name == "focal" and law == "pose")


# The model's prediction --------------------------------------------------------------------
def margins(setup: ServoSetup, with_model: bool = True) -> tuple[float, float]:
    """(Drake's margin, the model's margin) of a set-up; inf / NaN where the loop cannot be
    evaluated (a singular estimate, features lost)."""
    try:
        drake = linearize_at_goal(setup).margin
    except (ValueError, SystemExit, RuntimeError, np.linalg.LinAlgError):
        return float("inf"), float("nan")
    if not with_model:
        return drake, float("nan")
    try:
        model = float(sorted_eigenvalues(predicted_closed_loop_matrix(setup))[0].real)
    except (ValueError, RuntimeError, np.linalg.LinAlgError):
        model = float("nan")
    return drake, model


# Maps and curves ---------------------------------------------------------------------------
def _first_crossing(
    setup: ServoSetup, perturb: Perturbation, grid: np.ndarray, scan: np.ndarray, tolerance: float
) -> float | None:
    """The critical size: bisection between the last stable and the first unstable size of a
    scan of margins on ``grid`` (as robustness.critical_error after its coarse scan)."""
    unstable = np.flatnonzero(scan >= 0.0)
    if unstable.size == 0:
        return None
    first = unstable[0]
    if first == 0:
        return 0.0
    return bisect_stability_limit(setup, perturb, grid[first - 1], grid[first], tolerance)


@dc.dataclass
class StabilityMap:
    """Margins over directions × sizes of one family, for one robot and law.

    Args:
        family: the family's name.
        angles: directions in the family's plane, rad (D,).
        sizes: error sizes, SI (S,), from 0.
        margins: Drake's margin (D, S), 1/s; inf where the loop cannot be evaluated.
        model_margins: the model's (D, S); NaN where it does not apply.
        critical: the critical size along each direction (D,), NaN when stable up to the
            largest size (bisection between the last stable and the first unstable size).
    """

    family: str
    angles: np.ndarray
    sizes: np.ndarray
    margins: np.ndarray
    model_margins: np.ndarray
    critical: np.ndarray

    def stopped(self) -> np.ndarray:
        """Where Drake's margin is exactly 0: the controller stops the robot at the goal (L̂
        loses rank with these estimates, ServoController's rank check), so the linearized loop
        is ẋ = 0 there while the model's formula ignores the stop. Counted unstable."""
        return self.margins == 0.0

    def model_discrepancy(self) -> float:
        """max |Drake − model| / max(1, |Drake|) over the points where both are finite and the
        loop is not stopped (NaN if none): relative where the margin is large, because there
        (an estimate near a singular L̂, margins of tens to hundreds per second) both carry the
        rounding of L̂⁺ amplified by its condition number."""
        both = np.isfinite(self.margins) & np.isfinite(self.model_margins) & ~self.stopped()
        scale = np.maximum(1.0, np.abs(self.margins))
        difference = np.abs(self.margins - self.model_margins) / scale
        return float(np.max(difference[both])) if both.any() else np.nan


def stability_map(
    setup: ServoSetup,
    family: ErrorFamily,
    directions: int = 24,
    sizes: int = 12,
    tolerance: float | None = None,
) -> StabilityMap:
    """The margin on a polar grid of ``directions`` × ``sizes`` (+ the zero error) and the
    critical size along each direction, bisected to ``tolerance`` (default largest/500)."""
    angles = np.linspace(0.0, 2.0 * np.pi, directions, endpoint=False)
    grid = np.linspace(0.0, family.largest, sizes + 1)
    with_model = family.model_check(setup)
    drake, model = np.empty((directions, sizes + 1)), np.empty((directions, sizes + 1))
    drake[:, 0], model[:, 0] = margins(setup, with_model)
    critical = np.full(directions, np.nan)
    for i, angle in enumerate(angles):
        perturb = family.along(family.direction(angle))
        for j, size in enumerate(grid[1:], start=1):
            drake[i, j], model[i, j] = margins(perturb(setup, size), with_model)
        limit = _first_crossing(setup, perturb, grid, drake[i], tolerance or family.largest / 500)
        critical[i] = np.nan if limit is None else limit
    return StabilityMap(family.name, angles, grid, drake, model, critical)


@dc.dataclass
class MarginCurve:
    """The margin along one named direction: sizes (S,), Drake's and the model's margins (S,),
    and the critical size (None: stable up to the family's largest size)."""

    direction: str
    sizes: np.ndarray
    margins: np.ndarray
    model_margins: np.ndarray
    critical: float | None


def margin_curves(
    setup: ServoSetup, family: ErrorFamily, sizes: int = 12, tolerance: float | None = None
) -> list[MarginCurve]:
    """The margin vs the error size along each of the family's named directions."""
    grid = np.linspace(0.0, family.largest, sizes + 1)
    with_model = family.model_check(setup)
    curves = []
    for name, direction in family.named.items():
        perturb = family.along(direction)
        values = np.array([margins(perturb(setup, s), with_model) for s in grid])
        critical = _first_crossing(
            setup, perturb, grid, values[:, 0], tolerance or family.largest / 500
        )
        curves.append(MarginCurve(name, grid, values[:, 0], values[:, 1], critical))
    return curves


# Figures -----------------------------------------------------------------------------------
MARGIN_RANGE = 1.5  # colour scale of the maps: margins clipped to ±MARGIN_RANGE·λ


def plot_stability(
    title: str,
    families: list[ErrorFamily],
    maps: list[StabilityMap],
    curves: list[list[MarginCurve]],
    gain: float = 1.0,
):
    """Per family: the margin vs the error size along the named directions (Drake: lines,
    model: dots; ×: critical size) above a polar map over direction × size (colour: margin,
    black line: margin = 0, dots: bisected critical sizes)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    count = len(families)
    figure = plt.figure(figsize=(4.2 * count, 8.0), layout="constrained")
    figure.suptitle(title)
    norm = TwoSlopeNorm(vmin=-MARGIN_RANGE * gain, vcenter=0.0, vmax=MARGIN_RANGE * gain)
    for k, (family, stability, family_curves) in enumerate(
        zip(families, maps, curves, strict=True)
    ):
        axes = figure.add_subplot(2, count, k + 1)
        for curve in family_curves:
            sizes = family.per_unit * curve.sizes
            (line,) = axes.plot(sizes, curve.margins, label=curve.direction)
            axes.plot(sizes, curve.model_margins, ".", color=line.get_color())
            if curve.critical is not None:
                axes.plot(family.per_unit * curve.critical, 0.0, "x", color=line.get_color())
        axes.axhline(0.0, color="k", linewidth=0.8)
        axes.set_ylim(-MARGIN_RANGE * gain, MARGIN_RANGE * gain)
        axes.set_xlabel(f"error size ({family.unit})")
        axes.set_ylabel("margin max Re(eig A) (1/s)")
        axes.set_title(family.title, fontsize="small")
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize="x-small", ncols=2)

        polar = figure.add_subplot(2, count, count + k + 1, projection="polar")
        angles = np.r_[stability.angles, 2.0 * np.pi]  # close the circle
        values = np.vstack([stability.margins, stability.margins[:1]])
        values = np.clip(np.nan_to_num(values, posinf=norm.vmax), norm.vmin, norm.vmax)
        theta, radius = np.meshgrid(angles, family.per_unit * stability.sizes, indexing="ij")
        levels = np.linspace(norm.vmin, norm.vmax, 31)
        filled = polar.contourf(theta, radius, values, levels=levels, cmap="RdBu_r", norm=norm)
        if values.min() < 0.0 < values.max():
            polar.contour(theta, radius, values, levels=[0.0], colors="k", linewidths=1.2)
        polar.plot(stability.angles, family.per_unit * stability.critical, "k.", markersize=4)
        first, second = family.plane_names
        opposite = [f"−{name.lstrip('+')}" for name in (first, second)]
        polar.set_xticks(np.arange(4) * np.pi / 2, [first, second, *opposite])
        polar.set_title(f"direction × size ({family.unit})", fontsize="small")
        figure.colorbar(filled, ax=polar, shrink=0.7, label="margin (1/s)")
    return figure
