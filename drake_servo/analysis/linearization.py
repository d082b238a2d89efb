"""Linearization of the closed loop at the goal and its model-based prediction
(docs/conventions.md §Linearization)."""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
from pydrake.systems.framework import Diagram, InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import Linearize

from drake_servo.diagrams.scenario import ScenarioError, ServoSetup, stacked_setup
from drake_servo.diagrams.servo import build_servo_diagram, servo_task
from drake_servo.features.laws import leg_rows
from drake_servo.features.limbs import leg_directions_from_limbs
from drake_servo.features.tasks import Measurements
from drake_servo.math.scalar import left_pseudo_inverse
from drake_servo.systems.camera import analytic_image_limbs, analytic_target_pose
from drake_servo.systems.estimation import TWIST_ORIGIN_C


@dc.dataclass
class LinearizationResult:
    """ẋ ≈ A (x − x*) around the goal x* of the closed loop.

    Args:
        A: the state matrix (the state is the platform's coordinates x).
        eigenvalues: eigenvalues of A, sorted by real part (largest first).
        margin: the largest real part; the goal is locally asymptotically stable iff < 0.
        wall_time_s: time taken by Drake's Linearize.
    """

    A: np.ndarray
    eigenvalues: np.ndarray
    margin: float
    wall_time_s: float

    @property
    def stable(self) -> bool:
        return self.margin < 0.0

    @property
    def state_dimension(self) -> int:
        return self.A.shape[0]

    def summary(self) -> dict:
        """JSON-ready description (the ``drake-servo linearize --json`` output)."""
        return {
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
            "stable": self.stable,
            "margin": self.margin,
            "state_dimension": self.state_dimension,
            "wall_time_s": self.wall_time_s,
        }


def sorted_eigenvalues(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of A sorted by decreasing real part, then imaginary part."""
    z = np.linalg.eigvals(A)
    return z[np.lexsort((-z.imag, -z.real))]


def goal_context(diagram, setup: ServoSetup):
    """A context of a diagram holding the loop's ``plant`` (diagrams.servo.add_servo_loop) with
    the plant at the set-up's goal: where the loop is linearized."""
    context = diagram.CreateDefaultContext()
    plant = diagram.GetSubsystemByName("plant")
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(setup.goal)
    return context


def linearize_at_goal(setup: ServoSetup, diagram: Diagram | None = None) -> LinearizationResult:
    """Drake's ``Linearize`` of the whole closed-loop diagram (AutoDiffXd) at the goal pose: the
    loop build_servo_diagram makes, or ``diagram``, one a user built around the set-up's loop
    (diagrams.servo.add_servo_loop; its blocks must support AutoDiffXd)."""
    if setup.rendered_camera:
        raise ScenarioError(
            "a rendered camera's loop cannot be linearized (images, float only): linearize "
            "with the analytic camera, which the rendered loop follows within millimetres"
        )
    if setup.plant == "dynamic":
        raise ScenarioError(
            "the dynamic plant's loop is not linearized by Drake (its MultibodyPlant's SAP "
            "constraints are float only): linearize the kinematic loop"
        )
    if diagram is None:
        diagram = build_servo_diagram(setup, with_loggers=False)
    context = goal_context(diagram, setup)
    start = time.perf_counter()
    linear = Linearize(
        diagram,
        context,
        input_port_index=InputPortSelection.kNoInput,
        output_port_index=OutputPortSelection.kNoOutput,
    )
    wall_time = time.perf_counter() - start
    eigenvalues = sorted_eigenvalues(linear.A())
    return LinearizationResult(linear.A(), eigenvalues, float(eigenvalues[0].real), wall_time)


# Central-difference step of goal_state_matrices (m and rad); its error: tests/test_montecarlo.py.
STATE_MATRIX_STEP = 1e-5


def goal_state_matrices(setups: list[ServoSetup], step: float = STATE_MATRIX_STEP) -> np.ndarray:
    """A (samples, dof, dof) of a batch of loops at their goal, without noise: central
    differences of the batched float loop (diagrams.scenario.stacked_setup), 2·dof evaluations
    for every loop at once, instead of one AutoDiffXd ``Linearize`` per loop. They agree with
    :func:`linearize_at_goal` (tests/test_montecarlo.py, and on a random subsample of every
    Monte Carlo study). Only for continuous loops: a sampled or delayed camera has discrete
    state (ScenarioError)."""
    batch = stacked_setup([setup.updated({"noise.limb_noise_deg": 0.0}) for setup in setups])
    diagram = build_servo_diagram(batch, with_loggers=False)
    context = diagram.CreateDefaultContext()
    count, dof = len(setups), batch.model.dof
    if context.num_discrete_state_groups() or context.num_continuous_states() != count * dof:
        raise ScenarioError("a loop with a sampled or delayed camera has discrete state")
    goals = np.broadcast_to(batch.goal, (count, dof))
    A = np.empty((count, dof, dof))
    for k in range(dof):
        rates = []
        for sign in (1.0, -1.0):
            x = goals.copy()
            x[:, k] += sign * step
            context.SetContinuousState(x.reshape(-1))
            rates.append(diagram.EvalTimeDerivatives(context).CopyToVector().reshape(count, dof))
        A[:, :, k] = (rates[0] - rates[1]) / (2.0 * step)
    return A


def margin_of(A: np.ndarray) -> float:
    """The largest real part of A's eigenvalues (< 0: locally asymptotically stable)."""
    return float(sorted_eigenvalues(A)[0].real)


def true_interaction_matrix(setup: ServoSetup, x=None) -> np.ndarray:
    """L with ė = L V for the law's features at coordinates x (default: the goal), from the TRUE
    model and camera (twist at the true camera origin, in the true camera frame)."""
    x = setup.goal if x is None else x
    model, camera = setup.model, setup.camera
    kinematics = model.kinematics(x, camera.X_CB, TWIST_ORIGIN_C)
    features = camera.limb_features
    limbs = features.measured(analytic_image_limbs(model, camera, x))
    R_CP, p_CP = analytic_target_pose(model, camera, x)
    measured = Measurements(limbs, leg_directions_from_limbs(limbs, features), R_CP, p_CP)
    # The task of the TRUE geometry and camera (K, X_EP, camera axes), not the controller's.
    truth = setup.with_estimates(setup.model, setup.camera)
    return observed_rows(setup, servo_task(truth).interaction(measured, kinematics))


def observed_rows(setup: ServoSetup, L: np.ndarray) -> np.ndarray:
    """The rows of a leg law's L that come from the legs the set-up observes."""
    if not setup.observed_legs or setup.law == "pose":
        return L
    return L[..., leg_rows(setup.law, setup.observed_legs), :]


def predicted_closed_loop_matrix(setup: ServoSetup) -> np.ndarray:
    """−λ D_inv⁻¹ D̂_inv L̂⁺ L at the goal (λ = λ0 for an adaptive gain): the closed loop in
    twist coordinates (cf. (2.18)).

    D_inv and L come from the TRUE model (twist of the platform at the true camera origin, in
    the true camera frame); D̂_inv and L̂ are what the IK and controller blocks evaluate at the
    goal from the measured features and the estimated geometry. The eigenvalues of this matrix
    are those of the linearized loop, for camera pose and focal errors too (for the direction
    law, and for an omnidirectional camera's limbs, when K̂ = K: those measured features depend
    on K̂ themselves).
    """
    D = setup.model.joint_kinematics(setup.goal, setup.camera.X_CB, TWIST_ORIGIN_C).D_inv
    L = true_interaction_matrix(setup)
    diagram = build_servo_diagram(setup, with_loggers=False)
    context = goal_context(diagram, setup)
    controller = diagram.GetSubsystemByName("controller")
    ik = diagram.GetSubsystemByName("inverse_kinematics")
    L_hat = observed_rows(
        setup, controller.interaction_matrix(controller.GetMyContextFromRoot(context))
    )
    D_hat = ik.inverse_kinematic_matrix(ik.GetMyContextFromRoot(context))
    gain = setup.gain_law.at_zero
    return -gain * np.linalg.solve(D, D_hat @ left_pseudo_inverse(L_hat) @ L)
