"""Monte Carlo throughput (not a test): samples per second of ten-second Gough-Stewart limb-loop
samples (analytic camera, 1 cm base-point errors), serial and with a local process pool, as a
ratio in the same run; in batches of 64 samples by default (``--batch-size 1``: every sample
alone, the baseline of the batches). Then the margins of one batch, both ways: the batched
state matrices (goal_state_matrices) against Drake's Linearize of every sample's loop.

    python benchmarks/montecarlo_speed.py [--samples 1000] [--workers 2] [--batch-size 64]
        [--robot gough-stewart] [--law limbs] [--no-joint-sensors] [--seed 0]
        [--base-point-error 0.01] [--camera-rotation-error 0]

Larger errors (e.g. ``--seed 1 --base-point-error 0.03 --camera-rotation-error 0.02``) drive
some loops out of their joint ranges, which their batches take out (docs/montecarlo.md §Batches).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from drake_servo.analysis.linearization import goal_state_matrices, linearize_at_goal
from drake_servo.analysis.montecarlo import (
    MonteCarloStudy,
    ParameterErrors,
    run_study,
    sample_inputs,
    sample_setup,
)
from drake_servo.analysis.simulation import simulate_batch


def batch_costs(study: MonteCarloStudy) -> dict[str, float]:
    """ms per sample of one batch (its second, the first warms up), serial, in this process:
    inputs and set-ups, the batched simulation, the margins by batched state matrices, and
    Drake's Linearize of every loop (which a study runs on a 5 % subsample only)."""
    costs = dict.fromkeys(("inputs and set-ups", "simulation", "state matrices", "Linearize"), 0.0)
    count = study.batch_size
    for batch in range(2):
        indices = range(batch * count, (batch + 1) * count)
        start = time.perf_counter()
        setups = [sample_setup(study, sample_inputs(study, i)) for i in indices]
        setup_time = time.perf_counter() - start
        start = time.perf_counter()
        simulate_batch(setups)
        simulation = time.perf_counter() - start
        start = time.perf_counter()
        goal_state_matrices(setups)
        matrices = time.perf_counter() - start
        start = time.perf_counter()
        for setup in setups:
            linearize_at_goal(setup)
        linearize = time.perf_counter() - start
    for name, seconds in zip(costs, (setup_time, simulation, matrices, linearize), strict=True):
        costs[name] = 1e3 * seconds / count
    return costs


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--samples", type=int, default=1000)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--batch-size", type=int, default=MonteCarloStudy.batch_size)
    arguments.add_argument("--robot", default="gough-stewart")
    arguments.add_argument("--law", default="limbs")
    arguments.add_argument("--no-joint-sensors", action="store_true")
    arguments.add_argument("--seed", type=int, default=0)
    arguments.add_argument("--base-point-error", type=float, default=0.01, help="m (std)")
    arguments.add_argument("--camera-rotation-error", type=float, default=0.0, help="rad (std)")
    args = arguments.parse_args()
    study = MonteCarloStudy(
        robot=args.robot,
        law=args.law,
        joint_sensors=not args.no_joint_sensors,
        samples=args.samples,
        seed=args.seed,
        duration=10.0,
        errors=ParameterErrors(
            base_point_m=args.base_point_error, camera_rotation_rad=args.camera_rotation_error
        ),
        batch_size=args.batch_size,
    )
    with tempfile.TemporaryDirectory() as folder:
        serial = run_study(study, Path(folder) / "serial.db", workers=1, progress=None)
        pool = run_study(study, Path(folder) / "pool.db", workers=args.workers, progress=None)
    for name, s in (("serial", serial), (f"{args.workers} processes", pool)):
        print(
            f"{name:12s} {s['samples_per_second']:6.2f} samples/s "
            f"({60 * s['samples_per_second']:.0f}/min, {s['wall_time_s']:.1f} s)"
        )
    print(f"speed-up {pool['samples_per_second'] / serial['samples_per_second']:.2f}×")
    costs = batch_costs(study)
    print(f"one batch of {study.batch_size}, serial, ms per sample:")
    for name, ms in costs.items():
        print(f"  {name:20s} {ms:6.2f}")
    ratio = costs["Linearize"] / costs["state matrices"]
    print(f"margins: Linearize of every loop / batched state matrices = {ratio:.1f}×")


if __name__ == "__main__":
    main()
