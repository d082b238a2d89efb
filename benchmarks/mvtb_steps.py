"""The Machine Vision Toolbox side of ``benchmarks/versus_mvtb.py`` (not a test): one round of
timed servo steps of Peter Corke's toolbox (machinevision-toolbox-python), graphics off, printed
as JSON (µs per step, median of blocks). Runs in the toolbox's own virtual environment (its
opencv-python clashes with this project's opencv-python-headless), so it imports nothing of
drake_servo:

    <toolbox venv>/bin/python benchmarks/mvtb_steps.py --steps 300

The cases are the toolbox's own canned examples (IBVS.Example, IBVS_l.Example, and the PBVS
docstring example): 4 points, 3 lines, 4 points with a pose estimate.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from machinevisiontoolbox import IBVS, PBVS, CentralCamera, IBVS_l, mkgrid
from spatialmath import SE3

# Steps are timed in blocks of this many; each round reports the median block.
BLOCK = 25


def ibvs() -> IBVS:
    camera = CentralCamera.Default(name="")
    P = mkgrid(2, 0.5, pose=SE3.Trans(-1, -1, 2))
    servo = IBVS(
        camera,
        P=P,
        pose_0=SE3(1, 1, -3) * SE3.Rz(0.6),
        pose_d=SE3(0, 0, 1),
        depth=3,
        graphics=False,
    )
    servo.init()
    return servo


def ibvs_l() -> IBVS_l:
    servo = IBVS_l.Example(CentralCamera.Default(name=""))
    servo.graphics = False
    servo.init()
    return servo


def pbvs() -> PBVS:
    camera = CentralCamera.Default(pose=SE3.Trans(1, 1, -2))
    servo = PBVS(
        camera, P=mkgrid(2, 0.5), pose_g=SE3.Trans(-1, -1, 2), pose_d=SE3.Tz(1), graphics=False
    )
    servo.init()
    return servo


CASES = {"IBVS": ibvs, "IBVS_l": ibvs_l, "PBVS": pbvs}


def step_cost_us(make, steps: int) -> float:
    """Median µs per step over blocks of BLOCK steps of a fresh servo (history cleared)."""
    servo = make()
    for _ in range(BLOCK):  # warm-up
        servo.step(0.0)
    costs = []
    for _ in range(max(1, steps // BLOCK)):
        servo.history.clear()
        start = time.perf_counter()
        for _ in range(BLOCK):
            servo.step(0.0)
        costs.append(1e6 * (time.perf_counter() - start) / BLOCK)
    return statistics.median(costs)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--steps", type=int, default=300)
    args = arguments.parse_args()
    np.seterr(all="ignore")
    print(json.dumps({name: step_cost_us(make, args.steps) for name, make in CASES.items()}))


if __name__ == "__main__":
    main()
