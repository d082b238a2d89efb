"""A sampled camera: the discrete closed-loop spectrum and the largest stable λ·T (issue 5).

With a camera of period T whose features arrive d frames late and are held in between, the loop
is, to first order about the goal, x_{k+1} = x_k + T A x_{k−d}, with A the continuous loop's
linearization (Drake's ``Linearize`` of the continuous diagram: the features, hence the joint
velocities, are constant over a frame, and the terms their hold neglects are of second order
at the goal). Drake cannot linearize the mixed continuous/discrete diagram itself
(docs/conventions.md §Sampled camera); this builds the discrete map from the continuous pieces.
"""

from __future__ import annotations

import numpy as np

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.diagrams.scenario import ServoSetup


def discrete_loop_matrix(A: np.ndarray, period: float, latency_frames: int) -> np.ndarray:
    """The companion matrix of x_{k+1} = x_k + T A x_{k−d} on [x_k, x_{k−1}, …, x_{k−d}]."""
    n, d = A.shape[0], latency_frames
    Phi = np.zeros((n * (d + 1), n * (d + 1)))
    Phi[:n, :n] = np.eye(n)
    Phi[:n, n * d :] += period * A
    for k in range(d):
        Phi[n * (k + 1) : n * (k + 2), n * k : n * (k + 1)] = np.eye(n)
    return Phi


def spectral_radius(setup: ServoSetup, period: float, latency_frames: int) -> float:
    """Largest |z| of the sampled loop (stable iff < 1)."""
    A = linearize_at_goal(
        setup.updated(
            {"camera.sampled": False, "noise.limb_noise_deg": 0.0, "sampling.latency_frames": 0}
        )
    ).A
    return float(np.max(np.abs(np.linalg.eigvals(discrete_loop_matrix(A, period, latency_frames)))))


def largest_stable_gain_period(setup: ServoSetup, latency_frames: int, tolerance=1e-6) -> float:
    """The largest λ·T for which the sampled loop is stable (the continuous A scales with λ)."""
    A = linearize_at_goal(
        setup.updated(
            {"camera.sampled": False, "noise.limb_noise_deg": 0.0, "sampling.latency_frames": 0}
        )
    ).A
    A_per_gain = A / setup.gain_law.at_zero

    def radius(gain_period: float) -> float:
        Phi = discrete_loop_matrix(A_per_gain, gain_period, latency_frames)
        return float(np.max(np.abs(np.linalg.eigvals(Phi))))

    low, high = 0.0, 0.5
    while radius(high) < 1.0:
        low, high = high, 2.0 * high
        if high > 1e3:
            return float("inf")
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if radius(middle) < 1.0 else (low, middle)
    return 0.5 * (low + high)
