"""Resident memory (not a test): what pydrake keeps of every diagram built, per sample of a Monte
Carlo study run in one process, and the peak memory of a whole study run by ``drake-servo
montecarlo`` (a child process here), serial and on a pool: the largest process's resident size
and the proportional set size (shared pages divided among the processes sharing them) summed over
the command's processes (itself, the fork server, the workers).

    python benchmarks/memory.py [--builds 100] [--in-process-batches 2] [--samples 2000]
        [--workers 2] [--skip-study]

Linux only: it reads /proc. The study is the Monte Carlo benchmark's (ten-second Gough-Stewart
limb-law samples, 1 cm base-point errors, batches of 64).
"""

from __future__ import annotations

import argparse
import gc
import os
import subprocess
import sys
import tempfile
import threading
import time
from importlib.metadata import version
from pathlib import Path

from drake_servo.analysis import montecarlo
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.montecarlo import MonteCarloStudy, ParameterErrors, run_batch
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.systems import pydrake_frees_systems

PAGE = os.sysconf("SC_PAGE_SIZE")


def resident_mb(pid: int | str = "self") -> float:
    """Resident set size of a process, MB."""
    with open(f"/proc/{pid}/statm") as statm:
        return int(statm.read().split()[1]) * PAGE / 1e6


def proportional_mb(pid: int) -> float:
    """Proportional set size of a process, MB (its shared pages divided by their sharers)."""
    with open(f"/proc/{pid}/smaps_rollup") as rollup:
        for line in rollup:
            if line.startswith("Pss:"):
                return int(line.split()[1]) / 1e3
    return 0.0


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


def tree_memory_mb(pid: int) -> tuple[float, float]:
    """(proportional set size summed over the process and its descendants, largest resident
    size of one of them), MB."""
    total = largest = 0.0
    todo = [pid]
    while todo:
        current = todo.pop()
        try:
            total += proportional_mb(current)
            largest = max(largest, resident_mb(current))
        except OSError:
            continue
        todo.extend(_children(current))
    return total, largest


class PeakSampler:
    """Samples a process tree's memory every ``period`` s in a thread; keeps the peaks."""

    def __init__(self, pid: int, period: float = 0.2) -> None:
        self.pid, self.period, self.total, self.largest = pid, period, 0.0, 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            total, largest = tree_memory_mb(self.pid)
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
    setup = resolve(Scenario(robot="gough-stewart", law=LawConfig(name="limbs")))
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
    replaced = (
        "each worker runs the whole study"
        if pydrake_frees_systems()
        else f"workers replaced every {montecarlo.SAMPLES_PER_WORKER} samples"
    )
    print(f"drake-servo montecarlo --samples {args.samples} ({replaced}):")
    for workers in (1, args.workers):
        with tempfile.TemporaryDirectory() as folder:
            command = [
                *(sys.executable, "-m", "drake_servo.cli", "montecarlo"),
                *("--samples", str(args.samples), "--seed", "0", "--duration", "10"),
                *("--base-point-error", "0.01", "--workers", str(workers)),
                *("--db", str(Path(folder) / "study.db")),
            ]
            start = time.perf_counter()
            process = subprocess.Popen(
                command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
            with PeakSampler(process.pid) as peak:
                process.wait()
            wall = time.perf_counter() - start
        print(
            f"  {workers} worker(s): peak {peak.total:4.0f} MB in all (proportional set sizes), "
            f"largest process {peak.largest:.0f} MB resident; {wall:.0f} s"
        )


if __name__ == "__main__":
    main()
