"""Domain of convergence: start poses in growing shells about the goal, classified (issue 5).

Each start ends as one of the run outcomes (analysis.simulation.outcome): "converged" (the pose
reached within the tolerance); "wrong pose" (the features reached their goal — ‖e‖ below the
feature tolerance — but not the pose: the "hidden robot" failure reported for leg-based servoing,
several poses giving the same features); "failed" (a singularity, lost features, a joint limit, or
no convergence in the time given).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.analysis.simulation import OUTCOMES, simulate
from drake_servo.diagrams.scenario import RunConfig, ServoSetup, check_pose


@dc.dataclass
class StartOutcome:
    """One start: its offset from the goal (coordinates), the shell's radius, the outcome and
    the final pose (coordinates)."""

    offset: np.ndarray
    radius: float
    outcome: str
    final_translation_error_m: float
    final_feature_error: float
    failure: str | None
    final_pose: np.ndarray


def shell_starts(setup: ServoSetup, radius: float, count: int, rng, angle_per_metre: float):
    """``count`` reachable, visible starts at translation distance ``radius`` from the goal (random
    direction), angles uniform within ±radius·angle_per_metre."""
    dof = setup.model.dof
    starts = []
    for _ in range(200 * count):
        direction = rng.normal(size=3)
        offset = np.zeros(dof)
        offset[:3] = radius * direction / np.linalg.norm(direction)
        offset[3:] = rng.uniform(-1.0, 1.0, dof - 3) * radius * angle_per_metre
        try:
            check_pose(setup, setup.goal + offset, "start")
        except ValueError:
            continue
        starts.append(offset)
        if len(starts) == count:
            break
    return starts


def convergence_domain(
    setup: ServoSetup,
    radii,
    starts_per_shell: int,
    seed: int = 0,
    angle_per_metre: float = 2.0,
    duration: float | None = None,
    tolerance: float = 1e-4,
    feature_tolerance: float = 1e-7,
) -> list[StartOutcome]:
    """Simulate from ``starts_per_shell`` starts on each shell and classify them."""
    rng = np.random.default_rng(seed)
    results = []
    for radius in radii:
        for offset in shell_starts(setup, radius, starts_per_shell, rng, angle_per_metre):
            run = RunConfig(
                duration=duration, tolerance=tolerance, feature_tolerance=feature_tolerance
            )
            result = simulate(setup.updated({"run": run, "start": (setup.goal + offset).tolist()}))
            s = result.summary
            results.append(
                StartOutcome(
                    offset,
                    float(radius),
                    s["outcome"],
                    s["final_translation_error_m"],
                    s["final_feature_error"],
                    s["failure"],
                    result.logs["pose_log"].values[-1],
                )
            )
    return results


def plot_convergence_domain(results: list[StartOutcome], title: str):
    """Start offsets (x, y, z in mm) coloured by outcome."""
    import matplotlib.pyplot as plt

    figure = plt.figure(figsize=(6.0, 5.0), layout="constrained")
    axes = figure.add_subplot(projection="3d")
    for outcome, color in zip(OUTCOMES, ("tab:green", "tab:orange", "tab:red"), strict=True):
        points = np.array([1e3 * r.offset[:3] for r in results if r.outcome == outcome])
        if len(points):
            axes.scatter(*points.T, color=color, label=f"{outcome} ({len(points)})")
    axes.set_xlabel("Δx (mm)")
    axes.set_ylabel("Δy (mm)")
    axes.set_zlabel("Δz (mm)")
    axes.set_title(title)
    axes.legend(fontsize="small")
    return figure
