"""pydrake keeps nothing of the project's diagrams once they are used (where pydrake frees Python
systems at all, drake 1.58; drake 1.51 keeps every one, and studies replace their workers there):
a callback that pydrake holds in C++ must not hold its system (systems.unowned, CachedValue), nor
a RobotMultibody the plant's elements (dynamics.multibody.PlantElement)."""

import gc

import pytest
from pydrake.systems.framework import Diagram, LeafSystem

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.montecarlo import MonteCarloStudy, ParameterErrors, run_batch
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import (
    DynamicPlantConfig,
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    resolve,
)
from drake_servo.systems import pydrake_frees_systems

pytestmark = pytest.mark.skipif(
    not pydrake_frees_systems(), reason="this pydrake keeps every Python system (drake 1.51)"
)


def live_systems() -> int:
    """Diagrams and Python leaf systems alive after a collection."""
    gc.collect()
    return sum(isinstance(o, Diagram | LeafSystem) for o in gc.get_objects())


def leaves_nothing(action) -> bool:
    """True when ``action``, run twice (the first warms the module-level caches), leaves no
    system alive the second time."""
    action()
    before = live_systems()
    action()
    return live_systems() == before


@pytest.mark.parametrize(
    "scenario",
    [
        Scenario(law=LawConfig(name="limbs"), run=RunConfig(duration=0.5)),
        Scenario(law=LawConfig(name="pose"), run=RunConfig(duration=0.5)),
        Scenario(robot="par4", law=LawConfig(name="directions"), run=RunConfig(duration=0.5)),
        Scenario(
            law=LawConfig(name="limbs"), plant=DynamicPlantConfig(), run=RunConfig(duration=0.2)
        ),
        Scenario(
            robot="par4",
            law=LawConfig(name="limbs"),
            plant=DynamicPlantConfig(),
            run=RunConfig(duration=0.2),
        ),
        Scenario(
            law=LawConfig(name="limbs"),
            camera=RenderedCameraConfig(supersampling=1, renderer="vtk"),
            run=RunConfig(duration=0.1),
        ),
        Scenario(
            law=LawConfig(name="pose"),
            camera=RenderedCameraConfig(renderer="vtk"),
            run=RunConfig(duration=0.1),
        ),
    ],
    ids=[
        "limbs",
        "pose",
        "par4-directions",
        "dynamic",
        "par4-dynamic",
        "rendered-limbs",
        "rendered-pose",
    ],
)
def test_a_simulated_loop_is_freed(scenario):
    assert leaves_nothing(lambda: simulate(scenario))


def test_a_linearized_loop_is_freed():
    setup = resolve(Scenario())
    assert leaves_nothing(lambda: linearize_at_goal(setup))


def test_a_monte_carlo_batch_is_freed():
    """A batch's stacked diagram, its state matrices and its samples' Linearize (a batch of one
    sample) leave nothing: a worker's memory stays flat over a whole study."""
    study = MonteCarloStudy(
        samples=4, seed=0, duration=0.5, batch_size=3, errors=ParameterErrors(base_point_m=0.01)
    )
    text = study.to_json()
    assert leaves_nothing(lambda: (run_batch(text, [0, 1, 2]), run_batch(text, [3])))
