"""Drake's error-controlled integrators on the default run (not a test): steps, loop evaluations,
wall time and the error of the state along the run against a reference (5th-order Runge–Kutta
at accuracy 1e-12), so that the default integrator can be chosen by evaluations per accuracy.

    python benchmarks/integrators.py [--json]

The state is compared at every 0.5 s (the simulator stops there; each scheme's own steps in
between), in m for the position and rad for the angles (max over the samples and coordinates).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig

from drake_servo.diagrams.scenario import Scenario, resolve
from drake_servo.diagrams.servo import build_servo_diagram

SAMPLE_PERIOD_S = 0.5
# (scheme, accuracy, largest step in s): the default first, then the other error-controlled
# schemes about it, and the default scheme without its step cap (the stops every 0.5 s remain).
CASES = (
    ("runge_kutta5", 1e-8, 0.1),
    ("runge_kutta5", 1e-6, 0.1),
    ("runge_kutta5", 1e-8, 0.5),
    ("runge_kutta5", 1e-6, 0.5),
    ("runge_kutta3", 1e-8, 0.1),
    ("runge_kutta3", 1e-6, 0.1),
    ("runge_kutta3", 1e-6, 0.5),
    ("bogacki_shampine3", 1e-8, 0.1),
    ("bogacki_shampine3", 1e-6, 0.1),
    ("radau3", 1e-6, 0.1),
    ("implicit_euler", 1e-6, 0.1),
)


def run(setup, duration: float, scheme: str, accuracy: float, max_step: float) -> dict:
    """The default run with one integrator: its states at every SAMPLE_PERIOD_S and its cost."""
    diagram = build_servo_diagram(setup, with_loggers=False)
    simulator = Simulator(diagram)
    config = SimulatorConfig(integration_scheme=scheme, accuracy=accuracy, max_step_size=max_step)
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    states = []
    start = time.perf_counter()
    for t in np.arange(SAMPLE_PERIOD_S, duration + 1e-9, SAMPLE_PERIOD_S):
        simulator.AdvanceTo(t)
        states.append(context.get_continuous_state_vector().CopyToVector())
    wall = time.perf_counter() - start
    integrator = simulator.get_integrator()
    return {
        "states": np.array(states),
        "steps": simulator.get_num_steps_taken(),
        "evaluations": integrator.get_num_derivative_evaluations(),
        "wall_time_s": wall,
    }


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()
    scenario = Scenario()
    setup = resolve(scenario)
    duration = scenario.duration
    reference = run(setup, duration, "runge_kutta5", 1e-12, 0.1)["states"]
    rows = []
    for scheme, accuracy, max_step in CASES:
        result = run(setup, duration, scheme, accuracy, max_step)
        error = np.abs(result.pop("states") - reference)
        rows.append(
            {
                "scheme": scheme,
                "accuracy": accuracy,
                "max_step_s": max_step,
                **result,
                "position_error_m": float(error[:, :3].max()),
                "angle_error_rad": float(error[:, 3:].max()),
            }
        )
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(f"default Gough-Stewart run, {duration:g} s; error against RK5 at accuracy 1e-12:")
    print(
        "| scheme | accuracy | largest step, s | steps | loop evaluations | wall s | "
        "position error, m | angle error, rad |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(
            f"| {r['scheme']} | {r['accuracy']:g} | {r['max_step_s']:g} | {r['steps']} | "
            f"{r['evaluations']} | "
            f"{r['wall_time_s']:.2f} | {r['position_error_m']:.2g} | {r['angle_error_rad']:.2g} |"
        )


if __name__ == "__main__":
    main()
