"""The Machine Vision Toolbox side of ``benchmarks/versus_mvtb.py`` (not a test): timed servo
steps of Peter Corke's toolbox (machinevision-toolbox-python), graphics off, printed as JSON (µs
per step). Runs in the toolbox's own virtual environment (its opencv-python clashes with this
project's opencv-python-headless), so it imports nothing of drake_servo:

    <toolbox venv>/bin/python benchmarks/mvtb_steps.py --steps 300   # one round, median of blocks
    <toolbox venv>/bin/python benchmarks/mvtb_steps.py --serve       # a block per input line

``--serve`` keeps the servos and answers each line on stdin with one block of each case, so that
the caller can alternate its own blocks with the toolbox's a few milliseconds apart.

The cases are the toolbox's own canned examples (IBVS.Example, IBVS_l.Example, and the PBVS
docstring example): 4 points, 3 lines, 4 points with a pose estimate.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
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


def warmed_up(make):
    """A fresh servo after BLOCK untimed steps."""
    servo = make()
    for _ in range(BLOCK):
        servo.step(0.0)
    return servo


def block_cost_us(servo) -> float:
    """µs per step over one block of BLOCK steps (history cleared first)."""
    servo.history.clear()
    start = time.perf_counter()
    for _ in range(BLOCK):
        servo.step(0.0)
    return 1e6 * (time.perf_counter() - start) / BLOCK


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--steps", type=int, default=300)
    arguments.add_argument("--serve", action="store_true")
    args = arguments.parse_args()
    np.seterr(all="ignore")
    servos = {name: warmed_up(make) for name, make in CASES.items()}
    if args.serve:
        for _ in sys.stdin:
            print(json.dumps({name: block_cost_us(s) for name, s in servos.items()}), flush=True)
        return
    blocks = max(1, args.steps // BLOCK)
    costs = {
        name: statistics.median(block_cost_us(servo) for _ in range(blocks))
        for name, servo in servos.items()
    }
    print(json.dumps(costs))


if __name__ == "__main__":
    main()
