"""Benchmark of the Gough-Stewart limb-servo loop (not a test): simulation speed, the cost of
each block per evaluation (with the compiled float kernels, drake_servo.math.kernels, and with the
NumPy formulas alone), the time of one Drake ``Linearize`` at the goal, and the framework's
floor: one evaluation of the same diagram (blocks, ports, connections) whose blocks compute
nothing.

    python benchmarks/loop_speed.py [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.systems.framework import DiagramBuilder, LeafSystem, PortDataType

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import Scenario, resolve
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.math.scalar import kernels_disabled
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


class _StandIn(LeafSystem):
    """A block with ``system``'s ports and continuous state that computes nothing: each output
    (and its derivatives) is zeros, after evaluating every input; a block with state (the
    plant) reads its state only for its outputs, as the plant does."""

    def __init__(self, system) -> None:
        super().__init__()
        states = system.CreateDefaultContext().num_continuous_states()
        if states:
            self.DeclareContinuousState(states)
        self._inputs = [
            self.DeclareVectorInputPort(port.get_name(), port.size())
            if port.get_data_type() == PortDataType.kVectorValued
            else self.DeclareAbstractInputPort(port.get_name(), Value[object]())
            for port in (system.get_input_port(i) for i in range(system.num_input_ports()))
        ]
        self._reads_inputs = not states
        depends = {self.xc_ticket()} if states else {self.all_sources_ticket()}
        for i in range(system.num_output_ports()):
            port = system.get_output_port(i)
            if port.get_data_type() == PortDataType.kVectorValued:
                self.DeclareVectorOutputPort(
                    port.get_name(), port.size(), self._zeros, prerequisites_of_calc=depends
                )
            else:
                self.DeclareAbstractOutputPort(
                    port.get_name(), Value[object], self._nothing, prerequisites_of_calc=depends
                )

    def _read_inputs(self, context) -> None:
        for port in self._inputs if self._reads_inputs else ():
            if port.HasValue(context):
                port.Eval(context)

    def _zeros(self, context, output) -> None:
        self._read_inputs(context)
        output.SetFromVector(np.zeros(output.size()))

    def _nothing(self, context, value: AbstractValue) -> None:
        self._read_inputs(context)
        value.set_value(())

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        if self._reads_inputs:  # no state, nothing to integrate
            return
        for port in self._inputs:
            if port.HasValue(context):
                port.Eval(context)
        derivatives.get_mutable_vector().SetFromVector(np.zeros(derivatives.size()))


def framework_floor_us(setup, evaluations: int = 5000) -> float:
    """µs per evaluation of the loop's diagram rebuilt with :class:`_StandIn` blocks."""
    real = build_servo_diagram(setup, with_loggers=False)
    builder = DiagramBuilder()
    stand_ins = {system: builder.AddSystem(_StandIn(system)) for system in real.GetSystems()}
    for (to_system, to_port), (from_system, from_port) in real.connection_map().items():
        builder.Connect(
            stand_ins[from_system].get_output_port(from_port),
            stand_ins[to_system].get_input_port(to_port),
        )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    rng = np.random.default_rng(0)
    states = [rng.normal(size=context.num_continuous_states()) for _ in range(evaluations)]
    start = time.perf_counter()
    for x in states:
        context.SetContinuousState(x)
        diagram.EvalTimeDerivatives(context)
    return 1e6 * (time.perf_counter() - start) / evaluations


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--repeats", type=int, default=5)
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()

    scenario = Scenario()
    setup = resolve(scenario)
    runs = [simulate(setup).summary for _ in range(args.repeats)]
    wall = statistics.median(r["wall_time_s"] for r in runs)
    steps = runs[0]["integrator_steps"]
    linearize_ms = statistics.median(
        1e3 * linearize_at_goal(setup).wall_time_s for _ in range(10 * args.repeats)
    )
    costs = block_costs(setup)
    with kernels_disabled():
        numpy_costs = block_costs(setup)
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
        "microseconds_per_block_evaluation_numpy_only": numpy_costs,
        "microseconds_per_loop_evaluation_numpy_only": sum(numpy_costs.values()),
        "microseconds_per_framework_evaluation": framework_floor_us(setup),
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
    print("  one evaluation of each block (µs), with the compiled kernels and NumPy only:")
    for name, cost in costs.items():
        print(f"    {name:20s} {cost:7.1f} {numpy_costs[name]:7.1f}")
    whole, whole_numpy = (
        report["microseconds_per_loop_evaluation"],
        report["microseconds_per_loop_evaluation_numpy_only"],
    )
    print(f"    {'whole loop':20s} {whole:7.1f} {whole_numpy:7.1f} ({whole / whole_numpy:.2f}×)")
    floor = report["microseconds_per_framework_evaluation"]
    print(f"  the same diagram with blocks that compute nothing: {floor:.1f} µs per evaluation")


if __name__ == "__main__":
    main()
