"""Stability maps of every robot and law (issue 5): the linearized loop's margin (Drake's
``Linearize`` at the goal, cross-checked with the model) against the size and direction of an
error of the estimated base points A0i (along x and z of B, like the thesis's x and z of the
camera frame in Tab. 2.9–2.10; random directions; a random plane), camera orientation and focal
lengths; the critical size along each direction (bisection).

    python studies/stability_map_study.py [--robots gough-stewart,par4] [--laws limbs,pose] \
        [--directions 24] [--sizes 12] [--seed 0] [--workers 2] [--out docs/stability.md]
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import sys
import time
from concurrent.futures import as_completed
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.observability import observability
from drake_servo.analysis.pools import process_pool
from drake_servo.analysis.stability_map import (
    ErrorFamily,
    MarginCurve,
    StabilityMap,
    applies,
    default_families,
    margin_curves,
    plot_stability,
    stability_map,
)
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.features.laws import LAW_NAMES
from drake_servo.robots.description import available_robots

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages


@dc.dataclass
class Study:
    """One robot and law: the maps and curves of each applicable family (picklable)."""

    robot: str
    law: str
    legs: int
    gain: float
    maps: list[StabilityMap]
    curves: list[list[MarginCurve]]
    wall_time_s: float


def families_of(study: Study, seed: int) -> list[ErrorFamily]:
    return [f for f in default_families(study.legs, seed) if applies(f, study.law)]


def run(robot: str, law: str, directions: int, sizes: int, seed: int) -> Study | None:
    """The study of one robot and law (in a worker); None when the law cannot servo it."""
    start = time.perf_counter()
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    if not observability(setup).observable:
        return None
    legs = setup.model.leg_count
    maps, curves = [], []
    for family in (f for f in default_families(legs, seed) if applies(f, law)):
        maps.append(stability_map(setup, family, directions, sizes))
        curves.append(margin_curves(setup, family, sizes))
    return Study(robot, law, legs, setup.gain, maps, curves, time.perf_counter() - start)


def _size(value: float | None, family: ErrorFamily) -> str:
    if value is None or not np.isfinite(value):
        return f"> {family.per_unit * family.largest:g}"
    return f"{family.per_unit * value:.3g}"


def family_table(studies: list[Study], index: int, seed: int) -> str:
    """Critical sizes along the named directions, the worst direction of the map, and the
    largest margin difference |Drake − model| / max(1, |Drake|) over the map."""
    reference = next(s for s in studies if len(families_of(s, seed)) > index)
    family = families_of(reference, seed)[index]
    names = list(family.named)
    rows = [pages.table_head(["robot", "law", *names, "worst map direction", "Drake vs model"])]
    for study in studies:
        own = families_of(study, seed)
        if not any(f.name == family.name for f in own):
            continue
        k = next(i for i, f in enumerate(own) if f.name == family.name)
        curves, stability = study.curves[k], study.maps[k]
        cells = [_size(c.critical, family) for c in curves]
        if np.all(np.isnan(stability.critical)):
            worst = f"> {family.per_unit * family.largest:g}"
        else:
            i = int(np.nanargmin(stability.critical))
            worst = (
                f"{_size(stability.critical[i], family)} at {np.degrees(stability.angles[i]):.0f}°"
            )
        discrepancy = stability.model_discrepancy()
        measured = "directions" if study.law == "directions" else "limbs"
        check = (
            f"n/a ({measured} measured with K̂)" if np.isnan(discrepancy) else f"{discrepancy:.1e}"
        )
        stopped = int(stability.stopped().sum())
        check += f" ({stopped} stopped)" if stopped else ""
        rows.append(pages.row([study.robot, study.law, *cells, worst, check]))
    return f"### {family.title} (critical size, {family.unit})\n\n" + "\n".join(rows)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--robots", default=",".join(available_robots()))
    arguments.add_argument("--laws", default=",".join(LAW_NAMES))
    arguments.add_argument("--directions", type=int, default=24)
    arguments.add_argument("--sizes", type=int, default=12)
    arguments.add_argument("--seed", type=int, default=0, help="random directions and plane")
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--out", default="docs/stability.md")
    args = arguments.parse_args()
    out = Path(args.out)
    folder = out.parent / "figures" / "stability"
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [(r, law) for r in args.robots.split(",") for law in args.laws.split(",")]
    start = time.perf_counter()
    studies: list[Study] = []
    # A fresh process per robot and law: every linearization's diagram leaks ~1 MB in pydrake.
    with process_pool(args.workers, max_tasks_per_child=1) as pool:
        futures = {
            pool.submit(run, r, law, args.directions, args.sizes, args.seed): (r, law)
            for r, law in jobs
        }
        for done, future in enumerate(as_completed(futures), start=1):
            robot, law = futures[future]
            study = future.result()
            note = "not observable, skipped" if study is None else f"{study.wall_time_s:.0f} s"
            elapsed = time.perf_counter() - start
            print(f"[{done}/{len(jobs)}] {robot} / {law}: {note} ({elapsed:.0f} s)", flush=True)
            if study is not None:
                studies.append(study)
    studies.sort(key=lambda s: (s.robot, LAW_NAMES.index(s.law)))
    pictures = []
    for study in studies:
        title = f"{study.robot}, {study.law} law (λ = {study.gain:g})"
        figure = plot_stability(
            title, families_of(study, args.seed), study.maps, study.curves, study.gain
        )
        name = f"{study.robot}_{study.law}.png"
        figure.savefig(folder / name, dpi=70)
        plt.close(figure)
        pictures.append(f"![{study.robot} {study.law}](figures/stability/{name})")
    count = max(len(families_of(s, args.seed)) for s in studies)
    tables = [family_table(studies, k, args.seed) for k in range(count)]
    options = (
        ("" if args.robots == ",".join(available_robots()) else f" --robots {args.robots}")
        + ("" if args.laws == ",".join(LAW_NAMES) else f" --laws {args.laws}")
        + f" --directions {args.directions} --sizes {args.sizes} --seed {args.seed}"
        + ("" if args.out == "docs/stability.md" else f" --out {args.out}")
    )
    command = pages.command(__file__, options.lstrip())
    out.write_text(page(command, args, tables, pictures, time.perf_counter() - start))
    print("\n\n".join(tables), file=sys.stdout)


def page(command: str, args, tables: list[str], pictures: list[str], wall_time: float) -> str:
    return (
        "# Stability maps\n\n"
        f"Produced by `{command}` ({wall_time / 60:.0f} min on 2 processes). "
        "For each robot and law, at the robot file's goal with λ = 1, the margin — the largest "
        "real part of the eigenvalues of Drake's `Linearize` of the closed loop — as a function "
        "of the size and the direction of one kind of error of the controller's estimates (the "
        "plant and the camera keep the true geometry). The goal is locally asymptotically "
        "stable iff the margin is negative; with exact estimates it is −λ.\n\n"
        "The error families (`drake_servo.analysis.stability_map`):\n\n"
        "- **A0i shifted**: every estimated base point moved by the same vector in the x–z plane "
        "of B (+x and +z of B in place of the thesis's x and z, which are the camera's, Tab. "
        "2.9–2.10: see [robustness](robustness.md)), and along random directions of the "
        "legs×3 space of base-point errors (each leg its own offset; seed "
        f"{args.seed}). The size is the RMS displacement of the base points.\n"
        "- **A0i errors in a random plane** of that space (seed "
        f"{args.seed + 1}): the polar map then covers random directions.\n"
        "- **camera rotation**: the estimated camera pose turned about an axis through the "
        "optical centre (the map: axes in the image plane x_C–y_C; the curves also about the "
        "optical axis z_C); size: the angle.\n"
        "- **focal lengths**: α̂_u = (1 + s d_u) α_u, α̂_v = (1 + s d_v) α_v, d a unit direction "
        "of the (α_u, α_v) plane (both + = a uniform scale). Not applicable to the pose law: its "
        "target pose comes from the analytic camera, which does not use K̂.\n\n"
        f"Maps: {args.directions} directions × {args.sizes} sizes (plus the zero error); the "
        "critical size along a direction is bisected (to 1/500 of the searched range) between "
        "the last stable and the first unstable size of the scan, so an unstable pocket "
        "narrower than a grid step can be missed. The model's margin is the largest real part "
        "of the eigenvalues of −λ D_inv⁻¹ D̂_inv L̂⁺ L (true D_inv and L, the hats as the "
        "blocks evaluate them; `predicted_closed_loop_matrix`); the last column gives its largest "
        "difference with Drake's over the map, |Drake − model| / max(1, |Drake|) — relative "
        "where the loop is far from stable: there the estimated L̂ is nearly singular and both "
        "margins carry the rounding of L̂⁺ = (L̂ᵀL̂)⁻¹L̂ᵀ, which squares its condition number "
        "— leaving out the points where Drake's margin is "
        "exactly 0 (counted in brackets: the controller's rank check stops the robot at the "
        "goal with those estimates, a loop the formula does not describe; such points count as "
        "unstable). For the direction law under focal errors the measured directions "
        "themselves depend on K̂ and that formula does not apply.\n\n"
        "In the figures, top: the margin along the named directions (lines: Drake, dots: the "
        "model, ×: the critical size); bottom: the margin over direction × size (blue stable, "
        "red unstable, clipped to ±1.5/s; black line: margin = 0; dots: the bisected critical "
        "sizes).\n\n" + "\n\n".join(tables) + "\n\n## Figures\n\n" + "\n".join(pictures) + "\n"
    )


if __name__ == "__main__":
    main()
