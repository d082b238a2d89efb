"""Final errors of the leg servos under the thesis's limb noise (issue 3, acceptance 4).

Each limb of each frame is rotated by a random angle of amplitude 0.2°, the thesis's simulated
noise (§4.3.3, Annexes A and B; the distribution and the 30 Hz frame rate are the project's
choices, docs/conventions.md §Camera); for every robot and every leg law it observes, 20 seeded
runs from the robot file's default start, λ = 1, 15 s; the table reports the final pose errors
(mean, 95th percentile, maximum over seeds).

    python studies/limb_noise_study.py [--seeds 20] [--workers 2] [--out docs/noise.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from drake_servo.analysis.observability import observability
from drake_servo.analysis.pools import map_in_pool
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, NoiseConfig, Scenario, resolve
from drake_servo.features.laws import LEG_LAWS
from drake_servo.robots.description import available_robots

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

NOISE_DEG = 0.2
LAWS = tuple(law.value for law in LEG_LAWS)


def run(case: tuple[str, str, int]) -> dict:
    """One seeded noisy run (built inside the worker: diagrams cannot be pickled)."""
    robot, law, seed = case
    s = simulate(
        Scenario(
            robot=robot,
            law=LawConfig(name=law),
            noise=NoiseConfig(limb_noise_deg=NOISE_DEG, seed=seed),
        )
    ).summary
    keys = ("robot", "law", "noise_seed", "final_translation_error_m", "final_rotation_error_rad")
    return {**{k: s[k] for k in keys}, "failure": s["failure"]}


def statistics(values) -> str:
    v = np.asarray(values)
    return f"{v.mean():.3g} / {np.percentile(v, 95):.3g} / {v.max():.3g}"


COLUMNS = (
    "robot", "law", "runs", "failed", "translation error, mm (mean / p95 / max)",
    "rotation error, mrad (mean / p95 / max)",
)  # fmt: skip


def table(results: list[dict]) -> str:
    """Per robot and law: the runs, the failed ones, and the final errors' statistics."""
    rows = []
    for robot, law in dict.fromkeys((r["robot"], r["law"]) for r in results):
        runs = [r for r in results if r["robot"] == robot and r["law"] == law]
        ok = [r for r in runs if r["failure"] is None]
        translation = [1e3 * r["final_translation_error_m"] for r in ok]
        rotation = [1e3 * r["final_rotation_error_rad"] for r in ok]
        rows.append(
            [
                robot, law, len(runs), len(runs) - len(ok),
                statistics(translation) if ok else "–", statistics(rotation) if ok else "–",
            ]
        )  # fmt: skip
    return pages.table(COLUMNS, rows)


def page(results: list[dict], seeds: int) -> str:
    """docs/noise.md from the study's runs."""
    table_text = table(results)
    return (
        "# Limb noise: final errors of the leg servos\n\n"
        f"Each limb rotated by a random angle of amplitude {NOISE_DEG}°, the thesis's simulated "
        "noise (§4.3.3, Annexes A and B), at every frame; the distribution (uniform axis, angle "
        "uniform within the amplitude) and the 30 Hz frame rate are our choices "
        f"(docs/conventions.md §Camera). {seeds} seeds per robot and law, λ = 1, 15 s from "
        "the robot file's start. Produced by\n\n"
        f"    {pages.command(__file__, f'--seeds {seeds}')}\n\n{table_text}\n\n"
        "The laws converge to a neighbourhood of the goal whose size the noise sets. Read with the "
        "robot pages (`docs/robots/`):\n\n"
        "- the direction law, whose features (3.10) amplify the noise of nearly parallel limbs, "
        "ends further away than the limb law on most robots (cf. §4.1.4 and §4.4: on the real "
        "Gough-Stewart the thesis found the direction servo very noisy and the limb servo more "
        "robust to noise);\n"
        "- the I4R's rotation is the least observable DOF (rack-and-pinion radius h0 = 2 cm: "
        "θ moves the legs by 2 cm per radian), so the noise shows most there — in its "
        "simulations the thesis notes that in rotation the noise is amplified by the "
        "amplification system, and finds the I4L more robust to the noise than the I4R "
        "(Annexe A, Figs. A.10, A.13);\n"
        "- the Space robot's limb law reaches its goal under the noise, as in the thesis's "
        "simulations (§4.3.3, Figs. 4.34, 4.36), within about a centimetre on a robot whose "
        "base and platform are unit circles in metres (cond(N) ≈ 670 at the goal, "
        "`studies/camera_search.py`): "
        "its proposed camera keeps both ends of every leg at least 40 px inside the image; from "
        "the earlier one, which left an end 4 px from the border, the noise pushed a leg out of "
        "the image and every run stopped (robots/space.yaml).\n"
    )


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--seeds", type=int, default=20)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--out", default="docs/noise.md")
    args = arguments.parse_args()

    cases = [
        (robot, law, seed)
        for robot in available_robots()
        for law in LAWS
        if observability(resolve(Scenario(robot=robot, law=LawConfig(name=law)))).observable
        for seed in range(args.seeds)
    ]
    results = map_in_pool(run, cases, args.workers, "runs", "limb noise")
    pages.write_page(Path(args.out), page(results, args.seeds), results)
    print(table(results))


if __name__ == "__main__":
    main()
