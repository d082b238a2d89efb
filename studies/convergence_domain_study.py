"""Convergence domain of each robot and law: starts on shells of growing radius about the goal.

python studies/convergence_domain_study.py [--starts 8] [--out docs/convergence.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt

from drake_servo.analysis.convergence_domain import (
    OUTCOMES,
    convergence_domain,
    plot_convergence_domain,
)
from drake_servo.analysis.observability import observability
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.progress import Progress
from drake_servo.robots.description import available_robots

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

RADII_M = (0.03, 0.08, 0.15)


def _row(robot: str, law: str, setup, starts: int, figures: Path, pictures: list[str]) -> str:
    """One robot and law: the table's row; its figure saved and listed in ``pictures``."""
    results = convergence_domain(setup, RADII_M, starts, seed=0, duration=30.0)
    cells = []
    for radius in RADII_M:
        shell = [r for r in results if r.radius == radius]
        counts = [sum(r.outcome == o for r in shell) for o in OUTCOMES]
        cells.append(" / ".join(str(c) for c in counts))
    figure = plot_convergence_domain(results, f"{robot}, {law} law")
    name = f"{robot}_{law}.png"
    figure.savefig(figures / name, dpi=90)
    plt.close(figure)
    pictures.append(f"![{robot} {law}](figures/convergence/{name})")
    return pages.row([robot, law, *cells])


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--starts", type=int, default=8)
    arguments.add_argument("--laws", default="limbs,directions,pose")
    arguments.add_argument("--out", default="docs/convergence.md")
    args = arguments.parse_args()
    out = Path(args.out)
    figures = out.parent / "figures" / "convergence"
    figures.mkdir(parents=True, exist_ok=True)
    radii = " | ".join(f"{100 * r:g} cm" for r in RADII_M)
    rows = [pages.table_head(["robot", "law", *(f"{100 * r:g} cm" for r in RADII_M)])]
    pictures = []
    cases = [(robot, law) for robot in available_robots() for law in args.laws.split(",")]
    progress = Progress(len(cases), "robot-law pairs", "convergence domain")
    for done, (robot, law) in enumerate(cases, start=1):
        progress(done - 1)
        setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
        if observability(setup).observable:
            rows.append(_row(robot, law, setup, args.starts, figures, pictures))
    progress(len(cases))
    progress.close()
    out.write_text(
        "# Domain of convergence\n\n"
        f"Produced by `{pages.command(__file__, f'--starts {args.starts} --laws {args.laws}')}`. "
        "From "
        f"{args.starts} starts per shell — translation {radii} from the goal in random "
        "directions, each angle within ±2 rad per metre of that distance — 30 s at λ = 1; each "
        "cell counts converged / wrong pose (features at their goal, pose not: the hidden "
        "robot) / failed (singularity, lost features, joint limit, or not converged in 30 s).\n\n"
        + "\n".join(rows)
        + "\n\n"
        + "\n".join(pictures)
        + "\n"
    )
    print("\n".join(rows))


if __name__ == "__main__":
    main()
