"""Which legs to watch: minimal leg sets, the hidden robot's conditioning over the workspace, and
where partial-set servoing reaches the features at a wrong pose (docs/leg_sets.md).

    python studies/leg_sets_study.py [--workspace-samples 50] [--grid 41] [--starts 6]
        [--out docs/leg_sets.md]

Servoing a parallel robot by some of its legs controls a "hidden robot" whose actuators are the
observed features (Briot, Martinet, Rosenzveig, "The hidden robot", IEEE T-RO 31(6), 2015): it
has its own singularities, where the interaction matrix L of the observed legs loses rank, and
its own assembly modes, poses with the same observed features.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.assembly_modes import assembly_modes, pose_distance
from drake_servo.analysis.convergence_domain import OUTCOMES, convergence_domain, shell_starts
from drake_servo.analysis.figures import save_figure
from drake_servo.analysis.observability import (
    WORKSPACE_SPREAD_M,
    WORKSPACE_SPREAD_RAD,
    coordinate_rate_matrices,
    minimal_leg_sets,
    workspace_sample,
)
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, RunConfig, Scenario, ServoSetup, resolve
from drake_servo.features.laws import LEG_LAWS, leg_rows
from drake_servo.math.scalar import condition_number
from drake_servo.robots.description import available_robots
from drake_servo.robots.model import UnreachablePoseError

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

# The maps' slices through the goal (coordinate indices), ±this, m.
MAP_SLICES = ((0, 1), (0, 2))
MAP_HALF_WIDTH_M = 0.15
# The wrong-pose study: (robot, law, legs from 1; (): every leg), starts on shells about the goal.
WRONG_POSE_CASES = (
    ("gough-stewart", "limbs", ()),
    ("gough-stewart", "limbs", (1, 3, 5)),
    ("gough-stewart", "directions", (1, 2, 3)),
    ("par4", "directions", ()),
    ("par4", "directions", (1, 3)),
    ("par4", "directions", (2, 3)),
)
RADII_M = (0.03, 0.08, 0.15)
RUN_DURATION_S = 30.0
# A wrong-pose run ends at a mode when its final pose is this close to it (m and rad).
AT_MODE = 1e-4
# Starts about each other mode that keeps its joints in range and its legs seen: this far.
NEAR_MODE_M = 0.01
# The assembly-mode search is rerun with this many times the starts: a complete set gains nothing.
COMPLETENESS_FACTOR = 4
TOLERANCE, FEATURE_TOLERANCE = 1e-4, 1e-7  # as the domain of convergence


def _failure_kind(failure: str | None) -> str:
    """A failed run's reason, without its time and numbers."""
    if failure is None:
        return "not converged in the run's time"
    for words, kind in (
        ("outside", "a joint left its range"),
        ("rank-deficient", "the observed features stopped determining the twist"),
        ("lost", "features lost"),
        ("wall time", "wall time"),
    ):
        if words in failure:
            return kind
    return failure


def _runs_near_modes(setup: ServoSetup, modes, starts: int) -> tuple[int, int, int]:
    """From ``starts`` starts within NEAR_MODE_M of each other mode that keeps the joints in
    range and the observed legs seen: (runs, wrong-pose runs at a mode, converged to the goal)."""
    rng = np.random.default_rng(1)
    runs = at_mode = converged = 0
    run = RunConfig(
        duration=RUN_DURATION_S, tolerance=TOLERANCE, feature_tolerance=FEATURE_TOLERANCE
    )
    for mode, within, seen in zip(
        modes.poses[1:], modes.within_ranges[1:], modes.legs_in_image[1:], strict=True
    ):
        if not (within and seen):
            continue
        near = setup.updated({"goal": list(mode)})
        for offset in shell_starts(near, NEAR_MODE_M, starts, rng, angle_per_metre=2.0):
            result = simulate(setup.updated({"run": run, "start": (mode + offset).tolist()}))
            runs += 1
            final = result.logs["pose_log"].values[-1]
            converged += result.summary["outcome"] == "converged"
            at_mode += result.summary["outcome"] == "wrong pose" and (
                min((pose_distance(setup.model, final, m) for m in modes.poses[1:]), default=np.inf)
                < AT_MODE
            )
    return runs, at_mode, converged


def smallest_singular_value(setup: ServoSetup, L: np.ndarray, legs: tuple[int, ...]) -> float:
    """σ_min of the rows of legs (from 1; (): every leg) of L S (every leg's rows)."""
    chosen = [i - 1 for i in legs] if legs else range(setup.model.leg_count)
    return float(np.linalg.svd(L[leg_rows(setup.law, chosen)], compute_uv=False)[-1])


def _legs_text(legs: tuple[int, ...]) -> str:
    return "all" if not legs else "{" + ",".join(map(str, legs)) + "}"


def _sets_text(sets) -> str:
    return ", ".join("{" + ",".join(map(str, s)) + "}" for s in sets) or "none"


def minimal_sets_table(samples: int, seed: int) -> tuple[list[str], dict]:
    """Per robot and leg law: the minimal full-rank sets at the goal and over the sample."""
    lines = [
        "| robot | law | minimal leg sets at the goal | over the workspace sample |",
        "| --- | --- | --- | --- |",
    ]
    found = {}
    for robot in available_robots():
        for law in LEG_LAWS:
            setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
            workspace = workspace_sample(setup, samples, seed)
            at_goal = minimal_leg_sets(setup, setup.goal)
            over = minimal_leg_sets(setup, workspace)
            found[robot, law] = (setup, workspace, coordinate_rate_matrices(setup, workspace), over)
            lines.append(f"| {robot} | {law} | {_sets_text(at_goal)} | {_sets_text(over)} |")
    return lines, found


def singularity_measures(model, x) -> tuple[float, float]:
    """The robot's own distance to its singularities at x, from the factors of D_inv
    (ParallelRobotModel.singularity_factors, (3.30), (4.44)–(4.46)): Type 1 (serial), the
    smallest factor by which an actuator moves its leg; Type 2 (parallel), σ_min/σ_max of the
    locked-actuator rows (twist at E, m and rad)."""
    kinematics = model.joint_kinematics(x)
    moves, rows = model.singularity_factors(kinematics.legs, kinematics.G1, kinematics.G12)
    singular = np.linalg.svd(rows, compute_uv=False)
    return float(np.min(moves)), float(singular[-1] / singular[0])


def ranked_minimal_sets(setup: ServoSetup, L_rates, minimal) -> list[tuple[int, ...]]:
    """Every leg (()), then the best and the worst minimal sets by their smallest σ_min over the
    sample (one of them when they coincide)."""
    if not minimal:
        return [()]
    ranked = sorted(
        minimal, key=lambda legs: min(smallest_singular_value(setup, L, legs) for L in L_rates)
    )
    return list(dict.fromkeys([(), ranked[-1], ranked[0]]))


def conditioning_table(found: dict) -> list[str]:
    """σ_min of L S over the workspace sample: every leg, and the best and worst minimal sets
    (by their smallest σ_min), beside the robot's own cond(D_inv)."""
    lines = [
        "| robot | law | legs | σ_min of L over the sample: median | smallest | "
        "the robot's cond(D_inv): largest | Type 1 measure: smallest | Type 2: smallest |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (robot, law), (setup, workspace, L_rates, minimal) in found.items():
        cond = max(condition_number(setup.model.joint_kinematics(x).D_inv) for x in workspace)
        serial, parallel = np.min([singularity_measures(setup.model, x) for x in workspace], 0)
        robot_cells = f"{cond:.3g} | {serial:.3g} | {parallel:.3g}"
        for legs in ranked_minimal_sets(setup, L_rates, minimal):
            sigma = [smallest_singular_value(setup, L, legs) for L in L_rates]
            lines.append(
                f"| {robot} | {law} | {_legs_text(legs)} | {np.median(sigma):.3g} | "
                f"{np.min(sigma):.3g} | {robot_cells} |"
            )
    return lines


def conditioning_maps(found: dict, robot: str, law: str, grid: int, folder: Path) -> str:
    """log10 σ_min of L S for every leg and the best and worst minimal sets, and log10
    cond(D_inv), on the x–y and x–z slices through the goal (other coordinates at the goal's);
    blank where a joint leaves its range."""
    setup, _, L_rates, minimal = found[robot, law]
    sets = ranked_minimal_sets(setup, L_rates, minimal)
    offsets = np.linspace(-MAP_HALF_WIDTH_M, MAP_HALF_WIDTH_M, grid)
    maps = np.full((len(MAP_SLICES), len(sets) + 1, grid, grid), np.nan)
    for s, (i, j) in itertools.product(range(len(MAP_SLICES)), np.ndindex(grid, grid)):
        x = setup.goal.copy()
        x[list(MAP_SLICES[s])] += (offsets[j], offsets[i])
        try:
            setup.model.check_reachable(x)
            D = setup.model.joint_kinematics(x).D_inv
            L = coordinate_rate_matrices(setup, [x])[0]
        except (UnreachablePoseError, ValueError, np.linalg.LinAlgError):
            continue
        for k, legs in enumerate(sets):
            maps[s, k, i, j] = np.log10(smallest_singular_value(setup, L, legs))
        maps[s, -1, i, j] = np.log10(condition_number(D))
    columns = len(sets) + 1
    figure, axes = plt.subplots(
        len(MAP_SLICES), columns, figsize=(3.2 * columns, 3.0 * len(MAP_SLICES)), squeeze=False
    )
    extent = 1e3 * np.array([-1, 1, -1, 1]) * MAP_HALF_WIDTH_M
    titles = [
        f"legs {'all' if not legs else ','.join(map(str, legs))}: log10 σ_min(L)" for legs in sets
    ] + ["the robot: log10 cond(D_inv)"]
    for s, (first, second) in enumerate(MAP_SLICES):
        for axis, values, title in zip(axes[s], maps[s], titles, strict=True):
            image = axis.imshow(values, origin="lower", extent=extent, cmap="viridis")
            figure.colorbar(image, ax=axis, shrink=0.8)
            axis.set_title(title, fontsize="small")
            axis.set_xlabel(f"Δ{'xyz'[first]} (mm)")
            axis.set_ylabel(f"Δ{'xyz'[second]} (mm)")
    figure.suptitle(f"{robot}, {law} law: x–y and x–z slices through the goal")
    figure.tight_layout()
    name = f"{robot}_{law}"
    save_figure(figure, folder, name, dpi=80)
    return f"![{robot} {law}](figures/leg_sets/{name}.png)"


def wrong_pose_table(starts: int, mode_starts: int) -> tuple[list[str], list[str]]:
    """Per case: the assembly modes at the goal (how many keep the joints in range and the
    observed legs in the image), the outcomes of runs from shells about the goal, and for each
    wrong-pose run the mode it ended at."""
    lines = [
        "| robot | law | legs | assembly modes at the goal: all | joints in range | legs seen | "
        "nearest other mode, mm | "
        + " | ".join(f"{100 * r:g} cm: converged / wrong pose / failed" for r in RADII_M)
        + " | wrong-pose runs at a mode | runs from 1 cm about the other modes | "
        f"new modes with {COMPLETENESS_FACTOR}× the starts |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | "
        + " | ".join("---" for _ in RADII_M)
        + " | --- | --- |",
    ]
    notes = []
    for robot, law, legs in WRONG_POSE_CASES:
        setup = resolve(Scenario(robot=robot, law=LawConfig(name=law, legs=list(legs))))
        observed = tuple(i - 1 for i in legs) or tuple(range(setup.model.leg_count))
        modes = assembly_modes(setup, setup.goal, observed, starts=mode_starts)
        others = modes.poses[1:]
        more = assembly_modes(setup, setup.goal, observed, starts=COMPLETENESS_FACTOR * mode_starts)
        new_modes = sum(
            min(pose_distance(setup.model, pose, m) for m in modes.poses) >= AT_MODE
            for pose in more.poses
        )
        nearest = (
            f"{1e3 * min(np.linalg.norm(m[:3] - setup.goal[:3]) for m in others):.0f}"
            if len(others)
            else "–"
        )
        results = convergence_domain(
            setup,
            RADII_M,
            starts,
            seed=0,
            duration=RUN_DURATION_S,
            tolerance=TOLERANCE,
            feature_tolerance=FEATURE_TOLERANCE,
        )
        near_runs, near_at_mode, near_converged = _runs_near_modes(setup, modes, starts)
        cells = []
        for radius in RADII_M:
            shell = [r for r in results if r.radius == radius]
            cells.append(" / ".join(str(sum(r.outcome == o for r in shell)) for o in OUTCOMES))
        wrong = [r for r in results if r.outcome == "wrong pose"]
        at_mode = [
            min(
                (pose_distance(setup.model, r.final_pose, m) for m in modes.poses[1:]),
                default=np.inf,
            )
            < AT_MODE
            for r in wrong
        ]
        lines.append(
            f"| {robot} | {law} | {_legs_text(legs)} | {len(modes.poses)} | "
            f"{int(modes.within_ranges.sum())} | {int(modes.legs_in_image.sum())} | {nearest} | "
            + " | ".join(cells)
            + f" | {sum(at_mode)} of {len(wrong)} | "
            + (
                f"{near_at_mode} of {near_runs} at a mode, {near_converged} to the goal"
                if near_runs
                else "–"
            )
            + f" | {new_modes} |"
        )
        failures: dict[str, int] = {}
        for r in results:
            if r.outcome == "failed":
                reason = _failure_kind(r.failure)
                failures[reason] = failures.get(reason, 0) + 1
        if failures:
            listed = "; ".join(f"{n} × {reason}" for reason, n in sorted(failures.items()))
            notes.append(f"- {robot}, {law}, legs {_legs_text(legs)}: failed runs: {listed}.")
    return lines, notes


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arguments.add_argument("--workspace-samples", type=int, default=50)
    arguments.add_argument("--seed", type=int, default=0)
    arguments.add_argument("--grid", type=int, default=41, help="map points per side")
    arguments.add_argument("--starts", type=int, default=6, help="runs per shell")
    arguments.add_argument("--mode-starts", type=int, default=512, help="assembly-mode search")
    arguments.add_argument("--out", default="docs/leg_sets.md")
    args = arguments.parse_args()
    started = time.perf_counter()
    out = Path(args.out)
    folder = out.parent / "figures" / "leg_sets"
    minimal, found = minimal_sets_table(args.workspace_samples, args.seed)
    conditioning = conditioning_table(found)
    maps = [
        conditioning_maps(found, robot, law, args.grid, folder)
        for law in LEG_LAWS
        for robot in available_robots()
        if found[robot, law][3]
    ]
    wrong, notes = wrong_pose_table(args.starts, args.mode_starts)
    minutes = (time.perf_counter() - started) / 60
    command = pages.command(
        __file__,
        f"--workspace-samples {args.workspace_samples} --seed {args.seed} --grid {args.grid} "
        f"--starts {args.starts} --mode-starts {args.mode_starts}",
    )
    out.write_text(
        PAGE.format(
            command=command,
            minutes=minutes,
            samples=args.workspace_samples,
            minimal="\n".join(minimal),
            conditioning="\n".join(conditioning),
            maps="\n\n".join(maps),
            wrong="\n".join(wrong),
            notes="\n".join(notes),
            starts=args.starts,
            mode_starts=args.mode_starts,
            radii=", ".join(f"{100 * r:g}" for r in RADII_M),
            duration=RUN_DURATION_S,
            at_mode=AT_MODE,
            spread_cm=100 * WORKSPACE_SPREAD_M,
            spread_rad=WORKSPACE_SPREAD_RAD,
            half_width_mm=1e3 * MAP_HALF_WIDTH_M,
            completeness=COMPLETENESS_FACTOR,
        )
    )
    print("\n".join([*minimal, "", *conditioning, "", *wrong, *notes]))


PAGE = """# Which legs to watch

Produced by `{command}` ({minutes:.1f} min on this machine).

A leg law need not watch every leg: `--legs 1,3,5` makes the limb or direction law observe those
legs only (`simulate`, `linearize`, `observability`, `montecarlo`; `Scenario.legs`). The robot is
then servoed as a *hidden robot* whose actuators are the observed features (Briot, Martinet and
Rosenzveig, "The hidden robot: an efficient concept contributing to the analysis of the
controllability of parallel robots in advanced visual servoing techniques", IEEE T-RO 31(6),
2015): a leg seen by the camera is a line through its base point, and the features fix its
direction — two of the platform's constraints per leg for the Gough-Stewart's legs through fixed
base points. The controller and the estimation block read the observed legs only: the other legs'
directions, which the IK block needs for their actuators' rates ((4.23)), come from the nacelle
pose that the observed legs' points A2i = A1i + L u_i give with the joint sensors (the solid
through three of them for a rigid nacelle; a linear least-squares fit for the 3- and 4-DOF
nacelles, whose points are linear in their unknowns), so the unobserved legs may leave the
image. A partial set needs the joint sensors (vision alone fits the configuration to every leg's
limbs, (4.26)).

## Minimal leg sets

The smallest sets of legs whose features give the law full rank (`drake-servo observability
--robot R --law L --minimal-leg-sets`): at the goal, and at every configuration of a sample of
{samples} about it (±{spread_cm:g} cm, ±{spread_rad:g} rad; reachable, regular, every leg seen;
the goal included). Full rank is kept by adding legs, so these sets and their supersets are the
sets that can servo the robot there; `tests/test_leg_sets.py` checks the search against brute
force over every subset.

{minimal}

## Conditioning over the workspace

The smallest singular value of L (the observed rows, for coordinate rates: ė = L S ẋ) over the
same sample, for every leg and for the best and the worst minimal sets (ranked by their smallest
σ_min), beside the robot's own singularities from its kinematic model (3.30),
q̇0i = −(u_iᵀ G¹₂ᵢ V)/(u_iᵀ G₁ᵢ): cond(D_inv), which grows near both kinds; the Type 1 (serial)
measure, the smallest |u_iᵀ G₁ᵢ|/‖G₁ᵢ‖ (0 where an actuator no longer moves its leg along it;
for the Space's second actuator, about the axis a_i, ‖a_i × u_i‖); the Type 2 (parallel) measure,
σ_min/σ_max of the rows u_iᵀ G¹₂ᵢ, and (a_i × u_i)ᵀ G¹₂ᵢ/‖a_i × u_i‖ for the Space (0 where the
platform moves with the actuators locked; twist at E). D_inv is these rows times one regular
block per leg (`tests/test_kinematics_all_robots.py`). The
hidden robot's singularities are where σ_min of L vanishes: they are not the robot's.

{conditioning}

Maps on the x–y (top row) and x–z (bottom row) slices through the goal (±{half_width_mm:g} mm,
the other coordinates at the goal's; blank where a joint leaves its range), for each law and
robot with a minimal set: every leg, then the best and the worst minimal sets of the table above,
and the robot's cond(D_inv):

{maps}

## Assembly modes and wrong poses

The assembly modes at the goal are the platform poses whose observed legs have the goal's features
(`drake-servo observability --legs ... --assembly-modes`: multi-start least squares from
{mode_starts} Sobol starts over the workspace box, every pose verified by reprojecting its features
to 1e-9; for three legs of the Gough-Stewart an algebraic solution — each platform point on its
leg's line, the platform triangle's sides fixed — finds the same set,
`tests/test_assembly_modes.py`), and every case's search is rerun with {completeness}× the starts
(last column: the modes it finds that the first did not; the other robots and leg sets have no
algebraic check). A servo started in another mode's basin would end there with its features at the
goal: the "wrong pose" outcome. Runs: {starts} starts per shell at {radii} cm from the goal (random
directions, each angle within ±2 rad per metre of that distance), {duration:g} s at λ = 1, exact
geometry, outcomes as in [the domain of convergence](convergence.md); a wrong-pose run is at a mode
when its final pose is within {at_mode:g} (m and rad) of one. The runs column starts {starts} runs
within 1 cm (and ±0.02 rad) of each other mode whose joints are in range and whose observed legs
are seen: the modes a robot can reach.

{wrong}

{notes}
"""


if __name__ == "__main__":
    main()
