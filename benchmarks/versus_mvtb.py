"""Our loop against Peter Corke's Machine Vision Toolbox, alternated in one run (not a test).

One evaluation of the six-block Gough-Stewart limb loop (camera, extraction, estimation,
controller, IK, plant: ``EvalTimeDerivatives`` at a new state), with the compiled float kernels
(drake_servo.math.kernels) and without them (the NumPy formulas alone), and one integrator step
of the default run, against one step of the toolbox's IBVS (4 points), IBVS_l (3 lines) and PBVS (4
points and a pose estimate), graphics off. Rounds alternate: ours in this process, then the
toolbox's in its own virtual environment (``benchmarks/mvtb_steps.py``; its opencv-python and
opencv-contrib-python clash with our opencv-python-headless), made on first use with the version
pinned in pyproject.toml's ``mvtb-benchmark`` extra (with this interpreter's Python version) and
reused after. Prints each round's ratios
and their medians.

    python benchmarks/versus_mvtb.py [--rounds 5] [--venv DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
import tomllib
import venv
from pathlib import Path

import numpy as np

from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import Scenario, make_setup
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.math.scalar import kernels_disabled

HERE = Path(__file__).resolve().parent
# One per Python version: the toolbox runs on the same interpreter version as our loop.
DEFAULT_VENV = (
    Path.home()
    / ".cache"
    / "drake_servo"
    / f"mvtb-venv-py{sys.version_info[0]}.{sys.version_info[1]}"
)
EVALUATIONS = 1000  # loop evaluations per round, timed in blocks
BLOCK = 50


def toolbox_requirement() -> list[str]:
    """The toolbox pinned in pyproject.toml (extra ``mvtb-benchmark``)."""
    project = tomllib.loads((HERE.parent / "pyproject.toml").read_text())
    return project["project"]["optional-dependencies"]["mvtb-benchmark"]


def _toolbox_environment() -> dict[str, str]:
    """This process's environment without PYTHONPATH: the toolbox's side sees nothing of ours."""
    return {name: value for name, value in os.environ.items() if name != "PYTHONPATH"}


def toolbox_python(folder: Path) -> Path:
    """The toolbox venv's interpreter, made (and the toolbox installed) when missing."""
    python = folder / "bin" / "python"
    check = [str(python), "-c", "import machinevisiontoolbox"]
    environment = _toolbox_environment()
    if (
        python.exists()
        and subprocess.run(check, capture_output=True, env=environment).returncode == 0
    ):
        return python
    print(f"making the toolbox's virtual environment in {folder} ...", file=sys.stderr)
    venv.create(folder, with_pip=True, clear=True)
    install = [str(python), "-m", "pip", "install", "-q", *toolbox_requirement()]
    subprocess.run(install, check=True, env=environment)
    return python


def toolbox_round(python: Path) -> dict[str, float]:
    """One round of the toolbox's steps, µs per step."""
    out = subprocess.run(
        [str(python), str(HERE / "mvtb_steps.py")],
        capture_output=True,
        text=True,
        check=True,
        env=_toolbox_environment(),
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def loop_evaluation_us(diagram, context, states) -> float:
    """Median µs of one closed-loop evaluation (a new state invalidates every cached value)."""
    costs = []
    for block in range(0, len(states), BLOCK):
        start = time.perf_counter()
        for x in states[block : block + BLOCK]:
            context.SetContinuousState(x)
            diagram.EvalTimeDerivatives(context)
        costs.append(1e6 * (time.perf_counter() - start) / BLOCK)
    return statistics.median(costs)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--rounds", type=int, default=5)
    arguments.add_argument("--venv", type=Path, default=DEFAULT_VENV)
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()
    python = toolbox_python(args.venv)

    scenario = Scenario()
    setup = make_setup(scenario)
    diagram = build_servo_diagram(setup, with_loggers=False)
    context = diagram.CreateDefaultContext()
    rng = np.random.default_rng(0)
    states = [setup.start + 1e-3 * rng.normal(size=setup.model.dof) for _ in range(EVALUATIONS)]
    loop_evaluation_us(diagram, context, states[:BLOCK])  # warm-up
    rounds = []
    for _ in range(args.rounds):
        ours = {"loop evaluation": loop_evaluation_us(diagram, context, states)}
        with kernels_disabled():
            ours["loop evaluation, NumPy only"] = loop_evaluation_us(diagram, context, states)
        summary = simulate(scenario, setup).summary
        ours["integrator step"] = 1e6 * summary["wall_time_s"] / summary["integrator_steps"]
        rounds.append({"ours": ours, "toolbox": toolbox_round(python)})
    ratios = {
        f"{mine} / {theirs}": statistics.median(
            r["ours"][mine] / r["toolbox"][theirs] for r in rounds
        )
        for mine in rounds[0]["ours"]
        for theirs in rounds[0]["toolbox"]
    }
    report = {
        "machine": f"{platform.machine()}, Python {platform.python_version()}",
        "scenario": "gough-stewart limbs (ours); the toolbox's IBVS, IBVS_l, PBVS examples",
        "rounds": rounds,
        "median_ratios": ratios,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"{report['scenario']}, {report['machine']}, {args.rounds} alternated rounds (µs):")
    for k, r in enumerate(rounds, 1):
        cells = ", ".join(
            f"{name} {cost:.0f}" for name, cost in {**r["ours"], **r["toolbox"]}.items()
        )
        print(f"  round {k}: {cells}")
    print("median ratios:")
    for name, ratio in ratios.items():
        print(f"  {name:34s} {ratio:6.2f}")


if __name__ == "__main__":
    main()
