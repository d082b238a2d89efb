"""A user's block inserted between the extraction and the controller, without copying the
builder (diagrams.servo.add_servo_loop's ``inserts``), simulated and linearized through the
public API with the loop's stop conditions, logs and summary."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem_

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, RunConfig, Scenario, ScenarioError, resolve
from drake_servo.diagrams.servo import add_servo_loop, build_servo_diagram
from drake_servo.systems import template_system


@template_system("Scaled_", __name__)
def Scaled_(T):
    class Impl(LeafSystem_[T]):
        """A user's block: its input times k. Scalar-generic (float and AutoDiffXd), so the
        loop it is in can be linearized."""

        def _construct(self, size: int, k: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.size, self.k = size, k
            self.DeclareVectorInputPort("signal", size)
            self.DeclareVectorOutputPort("scaled", size, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.size, other.k, converter=converter)

        def _calc(self, context, output):
            output.SetFromVector(self.k * self.get_input_port().Eval(context))

    return Impl


Scaled = Scaled_[None]


def scaling(k: float):
    """The insert: a Scaled block fed by the port that fed the loop's input."""

    def insert(builder: DiagramBuilder, port):
        block = builder.AddNamedSystem("scaled", Scaled(port.size(), k))
        builder.Connect(port, block.get_input_port())
        return block.get_output_port()

    return insert


def loop_with(setup, k: float, with_loggers: bool = True):
    """The directions the controller reads scaled by k (the estimation still reads the
    extraction's own)."""
    builder = DiagramBuilder()
    blocks = add_servo_loop(
        builder,
        setup,
        inserts={"controller.leg_directions_C": scaling(k)},
        with_loggers=with_loggers,
    )
    return builder.Build(), blocks


SCENARIO = Scenario(
    law=LawConfig(name="directions", gain=1.0), run=RunConfig(duration=10.0, tolerance=1e-4)
)


def test_an_identity_insert_changes_nothing():
    setup = resolve(SCENARIO)
    diagram, blocks = loop_with(setup, 1.0)
    assert {"plant", "camera", "extraction", "estimation", "controller"} <= set(blocks)
    assert diagram.HasSubsystemNamed("scaled")
    mine, theirs = simulate(setup, diagram=diagram), simulate(setup)
    for key in ("final_translation_error_m", "final_rotation_error_rad", "integrator_steps"):
        assert mine.summary[key] == theirs.summary[key]
    linear = linearize_at_goal(setup, loop_with(setup, 1.0, with_loggers=False)[0])
    np.testing.assert_allclose(linear.A, linearize_at_goal(setup).A, atol=1e-12)


def test_an_insert_is_in_the_loop_simulated_and_linearized():
    """The controller's directions scaled by 2: its error e = û × u* doubles, its interaction
    matrix (from the desired directions, 3.57–3.58) does not, so the loop's eigenvalues at the
    goal are −2λ (exact estimates) and it converges twice as fast."""
    setup = resolve(SCENARIO)
    linear = linearize_at_goal(setup, loop_with(setup, 2.0, with_loggers=False)[0])
    np.testing.assert_allclose(linear.eigenvalues.real, -2.0 * setup.gain, atol=1e-9)
    fast, normal = simulate(setup, diagram=loop_with(setup, 2.0)[0]), simulate(setup)
    assert fast.summary["failure"] is None and fast.summary["converged"]
    assert fast.summary["time_to_converge_s"] == pytest.approx(
        normal.summary["time_to_converge_s"] / 2.0, rel=0.05
    )


def test_the_loop_s_stop_conditions_hold_for_a_user_s_diagram():
    """Directions flipped for the controller: the loop runs away, and the failure monitor
    stops it as it stops the library's own diagram."""
    setup = resolve(SCENARIO)
    result = simulate(setup, diagram=loop_with(setup, -1.0)[0])
    assert result.summary["failure"] is not None, result.summary
    assert not result.summary["converged"]


def test_an_insert_on_no_port_of_the_loop_is_refused():
    with pytest.raises(ScenarioError, match="no such input port"):
        build_servo_diagram(resolve(SCENARIO), inserts={"controller.nothing": scaling(1.0)})
