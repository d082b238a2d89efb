"""Benchmark of the Gough-Stewart limb-servo loop (not a test): simulation speed, the cost of
each block per evaluation, and the time of one Drake ``Linearize`` at the goal.

    python benchmarks/loop_speed.py [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import Scenario, make_setup
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.systems.controller import TWIST_PORT


def block_costs(setup, evaluations: int = 2000) -> dict[str, float]:
    """Mean µs per evaluation of each block's outputs, upstream values cached."""
    diagram = build_servo_diagram(setup, with_loggers=False)
    context = diagram.CreateDefaultContext()
    blocks = {
        name: diagram.GetSubsystemByName(name)
        for name in ("camera", "extraction", "estimation", "controller", "inverse_kinematics")
    }
    ports = {
        "camera": ["image_limbs"],
        "extraction": ["limbs", "leg_directions_C"],
        "estimation": ["estimated_kinematics"],
        "controller": [TWIST_PORT],
        "inverse_kinematics": ["actuated_joint_velocities"],
    }
    rng = np.random.default_rng(0)
    totals = dict.fromkeys([*ports, "plant"], 0.0)
    for _ in range(evaluations):
        context.SetContinuousState(setup.start + 1e-4 * rng.normal(size=6))  # invalidates caches
        for name, names in ports.items():
            block = blocks[name]
            block_context = block.GetMyContextFromRoot(context)
            start = time.perf_counter()
            for port in names:
                block.GetOutputPort(port).Eval(block_context)
            totals[name] += time.perf_counter() - start
        start = time.perf_counter()
        diagram.EvalTimeDerivatives(context)
        totals["plant"] += time.perf_counter() - start
    return {name: 1e6 * total / evaluations for name, total in totals.items()}


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--repeats", type=int, default=5)
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()

    scenario = Scenario()
    setup = make_setup(scenario)
    runs = [simulate(scenario, setup).summary for _ in range(args.repeats)]
    wall = statistics.median(r["wall_time_s"] for r in runs)
    steps = runs[0]["integrator_steps"]
    linearize_ms = statistics.median(
        1e3 * linearize_at_goal(setup).wall_time_s for _ in range(10 * args.repeats)
    )
    costs = block_costs(setup)
    report = {
        "machine": f"{platform.machine()}, Python {platform.python_version()}",
        "scenario": "gough-stewart limbs, default start, λ = 1, 15 s, RK5 accuracy 1e-8",
        "simulated_seconds_per_wall_second": runs[0]["simulated_time_s"] / wall,
        "wall_time_s": wall,
        "integrator_steps": steps,
        "microseconds_per_step": 1e6 * wall / steps,
        "linearize_ms": linearize_ms,
        "microseconds_per_block_evaluation": costs,
        "microseconds_per_loop_evaluation": sum(costs.values()),
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"{report['scenario']} on {report['machine']}")
    print(
        f"  simulation: {report['simulated_seconds_per_wall_second']:.1f} simulated s per wall s "
        f"({wall:.3f} s wall, {steps} steps, {report['microseconds_per_step']:.0f} µs/step)"
    )
    print(f"  Linearize at the goal: {linearize_ms:.1f} ms")
    print("  one evaluation of each block (µs):")
    for name, cost in costs.items():
        print(f"    {name:20s} {cost:7.1f}")
    print(f"    {'whole loop':20s} {report['microseconds_per_loop_evaluation']:7.1f}")


if __name__ == "__main__":
    main()
