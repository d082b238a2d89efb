"""Our loop against Peter Corke's Machine Vision Toolbox, alternated in one run (not a test).

One evaluation of the six-block Gough-Stewart limb loop (camera, extraction, estimation,
controller, IK, plant: ``EvalTimeDerivatives`` at a new state), with the compiled float kernels
(drake_servo.math.kernels) and without them (the NumPy formulas alone), and one integrator step
of the default run, against one step of the toolbox's IBVS (4 points), IBVS_l (3 lines) and PBVS (4
points and a pose estimate), graphics off. Rounds alternate blocks of ours, in this process, and
blocks of the toolbox's, in its own virtual environment (``benchmarks/mvtb_steps.py --serve``; its
opencv-python and opencv-contrib-python clash with our opencv-python-headless), made on first use
with the version pinned in pyproject.toml's ``mvtb-benchmark`` extra (with this interpreter's
Python version) and reused after. Prints the median costs and the median of each round's ratios.

    python benchmarks/versus_mvtb.py [--rounds 60] [--venv DIR] [--json]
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
from drake_servo.diagrams.scenario import Scenario, resolve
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
# Each round: a block of BLOCK loop evaluations with the kernels, one without, then one block
# of each toolbox case (mvtb_steps.BLOCK steps), milliseconds apart, so that the machine's slow
# phases (seconds long here) hit both sides of a ratio alike; a default run every STEP_EVERY.
BLOCK = 50
STEP_EVERY = 10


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


class Toolbox:
    """The toolbox's side, serving one block of each case per request (mvtb_steps.py --serve)."""

    def __init__(self, python: Path) -> None:
        self.process = subprocess.Popen(
            [str(python), str(HERE / "mvtb_steps.py"), "--serve"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=_toolbox_environment(),
        )

    def block(self) -> dict[str, float]:
        """µs per step of one block of each case."""
        self.process.stdin.write("block\n")
        self.process.stdin.flush()
        while not (line := self.process.stdout.readline()).startswith("{"):  # the examples print
            if not line:
                raise RuntimeError("the toolbox's side stopped")
        return json.loads(line)

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def loop_evaluation_us(diagram, context, states) -> float:
    """µs per closed-loop evaluation over ``states`` (a new state invalidates every cached
    value)."""
    start = time.perf_counter()
    for x in states:
        context.SetContinuousState(x)
        diagram.EvalTimeDerivatives(context)
    return 1e6 * (time.perf_counter() - start) / len(states)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--rounds", type=int, default=60)
    arguments.add_argument("--venv", type=Path, default=DEFAULT_VENV)
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()
    toolbox = Toolbox(toolbox_python(args.venv))

    scenario = Scenario()
    setup = resolve(scenario)
    diagram = build_servo_diagram(setup, with_loggers=False)
    context = diagram.CreateDefaultContext()
    rng = np.random.default_rng(0)
    states = [setup.start + 1e-3 * rng.normal(size=setup.model.dof) for _ in range(BLOCK)]
    loop_evaluation_us(diagram, context, states)  # warm-up (and the kernels loaded)
    rounds = []
    for k in range(args.rounds):
        ours = {"loop evaluation": loop_evaluation_us(diagram, context, states)}
        with kernels_disabled():
            ours["loop evaluation, NumPy only"] = loop_evaluation_us(diagram, context, states)
        if k % STEP_EVERY == 0:  # an integrator step: the mean over one default run
            summary = simulate(setup).summary
            step = 1e6 * summary["wall_time_s"] / summary["integrator_steps"]
        ours["integrator step"] = step
        rounds.append({"ours": ours, "toolbox": toolbox.block()})
    toolbox.close()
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
    print(f"{report['scenario']}, {report['machine']}, {args.rounds} alternated rounds")
    print("median µs per evaluation or step:")
    for side in ("ours", "toolbox"):
        for name in rounds[0][side]:
            print(f"  {name:34s} {statistics.median(r[side][name] for r in rounds):7.0f}")
    print("median ratios:")
    for name, ratio in ratios.items():
        print(f"  {name:34s} {ratio:6.2f}")


if __name__ == "__main__":
    main()
