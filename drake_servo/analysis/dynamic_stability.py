"""Stability of the dynamic plant's sampled loop about the goal (issue 16; docs/dynamics.md).

The loop is discrete: a camera of period T holds its features between frames (a latency of d
frames delays them), the MultibodyPlant steps every h with its joints' velocity loops. Over one
frame its state z (the plant's positions and velocities, the loops' integrals, the held
features) goes to z⁺ = F(z). Drake's ``Linearize`` does not apply (the plant's SAP solver is
float only, docs/conventions.md §Sampled camera), so F is simulated and its Jacobian at the goal
taken by central differences, each perturbed plant state projected back onto the chains'
constraints (RobotMultibody.close_chains); the loop is stable when that Jacobian's spectral
radius is below 1.
The Jacobian is affine in a constant gain λ (the command is λ times a function of the state), so
two Jacobians give every λ and the largest stable one by bisection. The friction is left out:
at rest its brakes stick, a non-smooth map.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.systems.analysis import InitializeParams, Simulator

from drake_servo.analysis.sampled import largest_stable_gain_period
from drake_servo.diagrams.scenario import (
    AnalyticCameraConfig,
    DynamicPlantConfig,
    KinematicPlantConfig,
    ScenarioError,
    ServoSetup,
)
from drake_servo.diagrams.servo import build_servo_diagram

SETTLE_FRAMES = 3  # frames simulated at the goal before the map is taken (the holds fill up)
# Central-difference step on the plant's state. For the Gough-Stewart, steps of 3e-5, 1e-4 and
# 3e-4 give λ* = 23.19, 23.22 and 23.22 /s without latency, 23.52, 23.56 and 23.54 with one frame;
# 1e-6 meets the SAP solver's tolerance.
STEP = 1e-4
# The held image-line normals (pixel coordinates: first components ~1e-3) take a step this much
# smaller: 1e-4 on them is a 10 % change of a line, whose command takes the plant out of its
# linear range (they matter with a latency; without one the frame's update overwrites them).
FEATURE_STEP_RATIO = 1e-3


def _state(context) -> np.ndarray:
    discrete = context.get_discrete_state()
    return np.concatenate(
        [discrete.get_vector(i).CopyToVector() for i in range(discrete.num_groups())]
    )


def _set_state(context, z: np.ndarray) -> None:
    discrete = context.get_mutable_discrete_state()
    start = 0
    for i in range(discrete.num_groups()):
        vector = discrete.get_mutable_vector(i)
        vector.SetFromVector(z[start : start + vector.size()])
        start += vector.size()


@dc.dataclass
class FrameMap:
    """F: the loop's discrete state at a frame instant (before that frame's updates) to the
    state one frame later, about the goal."""

    setup: ServoSetup
    simulator: Simulator
    at_goal: object  # a context at the goal, SETTLE_FRAMES frames in
    period: float
    held_features: np.ndarray  # indices of the extraction's held features in the state

    def __call__(self, z: np.ndarray) -> np.ndarray:
        context = self.simulator.get_mutable_context()
        context.SetTimeStateAndParametersFrom(self.at_goal)
        _set_state(context, z)
        # A perturbed plant state leaves its constraints: project it back, so that the map's
        # state is the robot's (off the constraints, SAP's stiff correction is not linear).
        plant = self.simulator.get_system().GetSubsystemByName("plant")
        multibody = plant.GetSubsystemByName("multibody")
        plant.robot.close_chains(multibody.GetMyMutableContextFromRoot(context))
        # Not the initialization events: they would sample the features anew.
        self.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        self.simulator.AdvanceTo(self.at_goal.get_time() + self.period)
        return _state(context)

    @property
    def goal_state(self) -> np.ndarray:
        return _state(self.at_goal)

    def jacobian(self, step: float = STEP) -> np.ndarray:
        """Central differences, ``step`` on the plant's state and FEATURE_STEP_RATIO × ``step``
        on the held features (image-line normals whose first components are ~1e-3)."""
        z0 = self.goal_state
        steps = np.full(z0.size, step)
        steps[self.held_features] *= FEATURE_STEP_RATIO
        columns = []
        for i in range(z0.size):
            dz = np.zeros_like(z0)
            dz[i] = steps[i]
            columns.append((self(z0 + dz) - self(z0 - dz)) / (2.0 * steps[i]))
        return np.column_stack(columns)


def frame_map(setup: ServoSetup) -> FrameMap:
    """The frame map of ``setup``'s loop on the dynamic plant without friction, with a sampled
    camera (its frame rate and latency), at a constant gain."""
    if setup.rendered_camera or setup.adaptive_gain or setup.limb_noise_deg:
        raise ScenarioError(
            "the dynamic loop's stability is taken with the analytic camera, a constant gain and "
            "no noise"
        )
    setup = setup.updated(
        {
            "start": setup.goal.tolist(),
            "plant": DynamicPlantConfig(friction=False),
            "camera": AnalyticCameraConfig(sampled=True),
        }
    )
    diagram = build_servo_diagram(setup, with_loggers=False)
    simulator = Simulator(diagram)
    period = 1.0 / setup.frame_rate_hz
    simulator.AdvanceTo(SETTLE_FRAMES * period)
    at_goal = simulator.get_context().Clone()
    # Where the extraction's held features sit in the state: mark them and look.
    marked = at_goal.Clone()
    extraction = diagram.GetSubsystemByName("extraction").GetMyMutableContextFromRoot(marked)
    held = extraction.get_mutable_discrete_state(0)
    held.SetFromVector(np.full(held.size(), np.nan))
    features = np.flatnonzero(np.isnan(_state(marked)))
    return FrameMap(setup, simulator, at_goal, period, features)


@dc.dataclass(frozen=True)
class DynamicStability:
    """The dynamic sampled loop's largest stable gain against the kinematic prediction."""

    largest_stable_gain: float  # λ, 1/s
    period: float  # T, s
    latency_frames: int

    @property
    def largest_stable_gain_period(self) -> float:
        return self.largest_stable_gain * self.period


def spectral_radius(J: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(J))))


def largest_stable_gain(setup: ServoSetup, tolerance: float = 1e-3) -> DynamicStability:
    """The largest constant λ for which the dynamic sampled loop of ``setup`` is stable at the
    goal: the frame map's Jacobian at λ = 1 and λ = 2, interpolated in λ, then bisection on its
    spectral radius (relative ``tolerance``). At λ = 0 the loops' integrals are neutral
    (radius 1): the search starts at λ = 1."""
    jacobians = {
        gain: frame_map(setup.updated({"law.gain": gain, "law.adaptive_gain": []})).jacobian()
        for gain in (1.0, 2.0)
    }
    slope = jacobians[2.0] - jacobians[1.0]

    def radius(gain: float) -> float:
        return spectral_radius(jacobians[1.0] + (gain - 1.0) * slope)

    low, high = 1.0, 2.0
    if radius(low) >= 1.0:
        raise ScenarioError(f"the dynamic {setup.robot} loop is unstable at λ = 1 already")
    while radius(high) < 1.0:
        low, high = high, 2.0 * high
        if high > 1e4:
            return DynamicStability(np.inf, 1.0 / setup.frame_rate_hz, setup.latency_frames)
    while high - low > tolerance * high:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if radius(middle) < 1.0 else (low, middle)
    return DynamicStability(0.5 * (low + high), 1.0 / setup.frame_rate_hz, setup.latency_frames)


def simulated_growth(setup: ServoSetup, gain: float, frames: int = 120, offset: float = 1e-3):
    """How a small offset of the start (``offset`` m along x) evolves on the dynamic sampled loop
    at ``gain``: the largest translation error over the last 10 frames over that of the first 10
    (below 1: decaying, the loop is stable); inf when the error passes 20 offsets (diverging)."""
    start = np.array(setup.goal, dtype=float)
    start[0] += offset
    setup = setup.updated(
        {
            "start": start.tolist(),
            "law.gain": gain,
            "law.adaptive_gain": [],
            "plant": DynamicPlantConfig(friction=False),
            "camera": AnalyticCameraConfig(sampled=True),
        }
    )
    diagram = build_servo_diagram(setup, with_loggers=False)
    plant = diagram.GetSubsystemByName("plant")
    simulator = Simulator(diagram)
    period = 1.0 / setup.frame_rate_hz
    errors = []
    for k in range(1, frames + 1):
        try:
            simulator.AdvanceTo(k * period)
        except RuntimeError:  # diverged into a singularity of the plant's coordinates
            return float("inf")
        pose = plant.GetOutputPort("platform_pose").Eval(
            plant.GetMyContextFromRoot(simulator.get_context())
        )
        errors.append(float(np.linalg.norm(pose[:3] - setup.goal[:3])))
        if errors[-1] > 20.0 * offset:
            return float("inf")
    return max(errors[-10:]) / max(errors[:10])


def stability_check(setup: ServoSetup) -> dict:
    """The dynamic sampled loop's predicted largest stable λ·T against the kinematic loop's
    (analysis.sampled) and against simulation at 0.9 and 1.1 times the predicted λ."""
    predicted = largest_stable_gain(setup)
    kinematic = largest_stable_gain_period(
        setup.updated(
            {"plant": KinematicPlantConfig(), "camera": AnalyticCameraConfig(sampled=True)}
        ),
        setup.latency_frames,
    )
    return {
        "robot": setup.robot,
        "law": setup.law,
        "latency_frames": setup.latency_frames,
        "frame_rate_hz": setup.frame_rate_hz,
        "dynamic_gain_period": predicted.largest_stable_gain_period,
        "kinematic_gain_period": kinematic,
        "growth_below": simulated_growth(setup, 0.9 * predicted.largest_stable_gain),
        "growth_above": simulated_growth(setup, 1.1 * predicted.largest_stable_gain),
    }
