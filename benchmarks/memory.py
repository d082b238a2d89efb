"""Resident memory (not a test): what pydrake keeps of every diagram built, per sample of a Monte
Carlo study run in one process, and the peak resident size of a whole study run the way
``drake-servo montecarlo`` runs it (serial and on a pool), parent and workers summed.

    python benchmarks/memory.py [--builds 100] [--in-process-batches 2] [--samples 2000]
        [--workers 2] [--skip-study]

Linux only: it reads /proc. The study is the Monte Carlo benchmark's (ten-second Gough-Stewart
limb-law samples, 1 cm base-point errors, batches of 32).
"""

from __future__ import annotations

import argparse
import gc
import os
import tempfile
import threading
import time
from importlib.metadata import version
from pathlib import Path

from drake_servo.analysis import montecarlo
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.montecarlo import MonteCarloStudy, ParameterErrors, run_batch, run_study
from drake_servo.diagrams.scenario import Scenario, make_setup
from drake_servo.diagrams.servo import build_servo_diagram

PAGE = os.sysconf("SC_PAGE_SIZE")


def resident_mb(pid: int | str = "self") -> float:
    """Resident set size of a process, MB."""
    with open(f"/proc/{pid}/statm") as statm:
        return int(statm.read().split()[1]) * PAGE / 1e6


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    parent = int(stat.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            if parent == pid:
                found.append(int(entry))
    return found


def tree_resident_mb(pid: int) -> tuple[float, float]:
    """(sum over the process and all its descendants, largest single process), MB."""
    total = largest = 0.0
    todo = [pid]
    while todo:
        current = todo.pop()
        try:
            size = resident_mb(current)
        except OSError:
            continue
        total += size
        largest = max(largest, size)
        todo.extend(_children(current))
    return total, largest


class PeakSampler:
    """Samples this process tree's resident size every ``period`` s in a thread; keeps peaks."""

    def __init__(self, period: float = 0.2) -> None:
        self.period, self.total, self.largest = period, 0.0, 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            total, largest = tree_resident_mb(os.getpid())
            self.total, self.largest = max(self.total, total), max(self.largest, largest)
            self._stop.wait(self.period)

    def __enter__(self) -> PeakSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def growth_kb(action, repeats: int) -> float:
    """Resident growth per call of ``action`` once warm, kB."""
    for _ in range(3):
        action()
    gc.collect()
    before = resident_mb()
    for _ in range(repeats):
        action()
    gc.collect()
    return (resident_mb() - before) * 1000 / repeats


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--builds", type=int, default=100)
    arguments.add_argument("--in-process-batches", type=int, default=2)
    arguments.add_argument("--samples", type=int, default=2000)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--skip-study", action="store_true")
    args = arguments.parse_args()
    print(f"drake {version('drake')}, numpy {version('numpy')}")
    setup = make_setup(Scenario(robot="gough-stewart", law="limbs"))
    build = growth_kb(lambda: build_servo_diagram(setup, with_loggers=False), args.builds)
    print(f"kept per diagram built:           {build:7.0f} kB")
    linearize = growth_kb(lambda: linearize_at_goal(setup), args.builds)
    print(f"kept per Linearize (with its build): {linearize:4.0f} kB")

    study = MonteCarloStudy(
        samples=args.samples,
        seed=0,
        duration=10.0,
        errors=ParameterErrors(base_point_m=0.01),
    )
    text, size = study.to_json(), study.batch_size
    batches = [list(range(b * size, (b + 1) * size)) for b in range(args.in_process_batches + 1)]
    run_batch(text, batches[0])  # warm: caches, first allocations
    gc.collect()
    before = resident_mb()
    for batch in batches[1:]:
        run_batch(text, batch)
    gc.collect()
    per_sample = (resident_mb() - before) * 1000 / (size * args.in_process_batches)
    print(f"kept per sample in one process:   {per_sample:7.0f} kB (batches of {size})")
    if args.skip_study:
        return
    print(
        f"a study of {args.samples} samples as drake-servo montecarlo runs it "
        f"(workers replaced every {montecarlo.SAMPLES_PER_WORKER} samples):"
    )
    for workers in (1, args.workers):
        with tempfile.TemporaryDirectory() as folder, PeakSampler() as peak:
            start = time.perf_counter()
            summary = run_study(study, Path(folder) / "study.db", workers=workers, progress=None)
            wall = time.perf_counter() - start
        print(
            f"  {workers} worker(s): peak resident {peak.total:6.0f} MB in all "
            f"(largest process {peak.largest:.0f} MB), {summary['completed']} samples "
            f"in {wall:.0f} s"
        )


if __name__ == "__main__":
    main()
