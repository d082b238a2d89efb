"""Benchmark of the dynamic plant (not a test): simulated seconds per wall second of the
Gough-Stewart limb loop on the dynamic plant (with and without friction) against the same loop
on the kinematic plant, and of the dynamic plant alone (at rest, zero commands), in one run.

    python benchmarks/dynamic_speed.py [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics

from drake_servo.analysis.dynamic_plant import rest_run
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import DynamicPlantConfig, Scenario, resolve


def speed(scenario: Scenario, repeats: int) -> tuple[float, int]:
    """(median simulated s per wall s, steps) of ``repeats`` runs."""
    summaries = [simulate(scenario).summary for _ in range(repeats)]
    wall = statistics.median(s["wall_time_s"] for s in summaries)
    return summaries[0]["simulated_time_s"] / wall, summaries[0]["integrator_steps"]


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--repeats", type=int, default=3)
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()
    report = {"machine": f"{platform.machine()}, Python {platform.python_version()}"}
    for name, scenario in (
        ("dynamic, friction", Scenario(plant=DynamicPlantConfig())),
        ("dynamic, no friction", Scenario(plant=DynamicPlantConfig(friction=False))),
        ("kinematic", Scenario()),
    ):
        rate, steps = speed(scenario, args.repeats)
        report[name] = {"simulated_seconds_per_wall_second": rate, "steps": steps}
    model = resolve(Scenario()).model
    rests = [rest_run(model, 10.0) for _ in range(args.repeats)]
    wall = statistics.median(r.wall_time_s for r in rests)
    report["dynamic plant alone"] = {"simulated_seconds_per_wall_second": 10.0 / wall}
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"gough-stewart limbs, default start, λ = 1, 15 s, on {report['machine']}")
    for name, values in report.items():
        if name == "machine":
            continue
        steps = f" ({values['steps']} steps)" if "steps" in values else ""
        rate = values["simulated_seconds_per_wall_second"]
        print(f"  {name:22s} {rate:6.2f} sim s / wall s{steps}")


if __name__ == "__main__":
    main()
