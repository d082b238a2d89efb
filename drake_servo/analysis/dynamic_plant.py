"""Checks of the dynamic plant against the kinematic one (docs/dynamics.md): the robot at rest
under gravity, and the same servo run on both plants."""

from __future__ import annotations

import copy
import dataclasses as dc
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_servo.analysis.simulation import SimulationResult, simulate
from drake_servo.diagrams.scenario import (
    DynamicPlantConfig,
    KinematicPlantConfig,
    LawConfig,
    RunConfig,
    Scenario,
    ServoSetup,
    resolve,
)
from drake_servo.dynamics.plant import DynamicPlant
from drake_servo.robots.description import FrictionDescription
from drake_servo.robots.model import ParallelRobotModel, UnreachablePoseError


def configurations_about_goal(model: ParallelRobotModel, count: int, seed: int) -> list:
    """``count`` seeded reachable coordinates within ±5 cm and ±0.15 rad of the robot file's goal
    (where the MultibodyPlant's forward kinematics is checked against the model's)."""
    rng = np.random.default_rng(seed)
    spread = np.r_[np.full(3, 0.05), np.full(model.dof - 3, 0.15)]
    found = []
    while len(found) < count:
        x = model.home + rng.uniform(-1.0, 1.0, model.dof) * spread
        try:
            model.check_reachable(x)
        except UnreachablePoseError:
            continue
        found.append(x)
    return found


@dc.dataclass(frozen=True)
class RestReport:
    """The dynamic plant commanded to stand still at the robot file's goal."""

    duration_s: float
    drift: float  # largest change of a coordinate (m or rad)
    closure_m: float  # largest closure residual met (m)
    wall_time_s: float


def rest_run(model: ParallelRobotModel, duration: float = 10.0, checks: int = 20) -> RestReport:
    """Simulate the dynamic plant alone with zero joint-velocity commands for ``duration``,
    checking the closure ``checks`` times."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(DynamicPlant(model, model.home))
    still = builder.AddSystem(ConstantVectorSource(np.zeros(model.actuator_count)))
    builder.Connect(still.get_output_port(), plant.GetInputPort("actuated_joint_velocities"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    multibody = plant.GetSubsystemByName("multibody")
    x0 = plant.GetOutputPort("platform_pose").Eval(plant_context).copy()
    closure = 0.0
    start = time.perf_counter()
    for t in np.linspace(duration / checks, duration, checks):
        simulator.AdvanceTo(t)
        residuals = plant.robot.closure_residuals(multibody.GetMyContextFromRoot(context))
        closure = max(closure, float(np.abs(residuals).max()))
    wall = time.perf_counter() - start
    drift = np.abs(plant.GetOutputPort("platform_pose").Eval(plant_context) - x0).max()
    return RestReport(duration, float(drift), closure, wall)


def pose_deviation(kinematic: SimulationResult, dynamic: SimulationResult) -> tuple[float, float]:
    """The largest distance (m) and angle-coordinate difference (rad) between two runs' pose
    logs, the first interpolated at the second's times."""
    k, d = kinematic.logs["pose_log"], dynamic.logs["pose_log"]
    x_k = np.column_stack([np.interp(d.times, k.times, column) for column in k.values.T])
    translation = np.linalg.norm(x_k[:, :3] - d.values[:, :3], axis=1).max()
    rotation = np.abs(x_k[:, 3:] - d.values[:, 3:]).max() if d.values.shape[1] > 3 else 0.0
    return float(translation), float(rotation)


def both_plants(scenario: Scenario) -> dict:
    """``scenario`` on the kinematic and on the dynamic plant: the pose deviation, the dynamic
    run's summary and both wall times."""
    dynamic_plant = scenario.plant if scenario.dynamic else DynamicPlantConfig()
    kinematic = simulate(scenario.updated({"plant": KinematicPlantConfig()}))
    dynamic = simulate(scenario.updated({"plant": dynamic_plant}))
    translation, rotation = pose_deviation(kinematic, dynamic)
    return {
        "deviation_m": translation,
        "deviation_rad": rotation,
        "dynamic": dynamic.summary,
        "kinematic_wall_time_s": kinematic.summary["wall_time_s"],
        "dynamic_wall_time_s": dynamic.summary["wall_time_s"],
    }


def with_dynamics(setup: ServoSetup, **changes) -> ServoSetup:
    """The set-up with the true robot's dynamic parameters changed (fields of
    robots.description.DynamicsDescription, e.g. ``friction=``, ``joint_loop=``): for studies of
    the dynamic plant over parameters that the robot file fixes."""
    model = copy.copy(setup.model)
    model.dynamics = dc.replace(setup.model.dynamics, **changes)
    return setup.with_model(model)


def scaled_friction(friction: FrictionDescription, factor: float) -> FrictionDescription:
    """The friction with its viscous, Coulomb and breakaway levels times ``factor``."""
    return dc.replace(
        friction,
        viscous=factor * friction.viscous,
        coulomb=factor * friction.coulomb,
        static=factor * friction.static,
    )


# The thesis's adaptive gain λ = 0.8 + (8 − 0.8) exp(−200‖e‖) (§2.2.3.2, Fig. 2.21): λ0, λ∞, k.
THESIS_ADAPTIVE_GAIN = (8.0, 0.8, 200.0)
# A proportional velocity loop, τ = Kp (q̇* − q̇), no integral action (ours): the drive of the
# friction study's second column (docs/friction.md), against the robot file's stiff PI. At rest
# the joints' friction holds the robot.
P_LOOP_GAIN = 4000.0  # N·s/m (N·m·s/rad for revolute joints)
DRIVES = ("file", "P velocity loop")


def friction_run(
    robot: str,
    law: str,
    gain: float | str,
    drive: str = "file",
    friction_factor: float = 1.0,
    duration: float = 15.0,
) -> ServoSetup:
    """A run of the friction study on the dynamic plant: ``law`` at ``gain`` (a number, or
    "adaptive": THESIS_ADAPTIVE_GAIN), the pose law without joint sensors as in the thesis's
    Tab. 2.5, the robot file's friction times ``friction_factor``, its drive ("file") or a
    proportional velocity loop ("P velocity loop", P_LOOP_GAIN)."""
    adaptive = gain == "adaptive"
    scenario = Scenario(
        robot=robot,
        law=LawConfig(
            name=law,
            gain=1.0 if adaptive else float(gain),
            adaptive_gain=list(THESIS_ADAPTIVE_GAIN) if adaptive else [],
            joint_sensors=law != "pose",
        ),
        plant=DynamicPlantConfig(),
        run=RunConfig(duration=duration),
    )
    setup = resolve(scenario)
    dynamics = setup.model.dynamics
    changes = {"friction": scaled_friction(dynamics.friction, friction_factor)}
    if drive == "P velocity loop":
        changes["joint_loop"] = dc.replace(
            dynamics.joint_loop, proportional_gain=P_LOOP_GAIN, integral_gain=0.0
        )
    return with_dynamics(setup, **changes)
