"""Robustness to calibration errors: the loop's linearized margin as a function of an error in
the estimated geometry, and the critical error size along a direction (thesis Tab. 2.9–2.10)."""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.diagrams.scenario import ServoSetup
from drake_servo.robots.description import load_robot_description, with_shifted_base_points
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose

Perturbation = Callable[[ServoSetup, float], ServoSetup]


def with_base_points_shifted(setup: ServoSetup, offset_B) -> ServoSetup:
    """The set-up whose estimated base points A0i are moved by ``offset_B`` (m): one offset
    (3,) for every leg, or one per leg (legs, 3)."""
    description = load_robot_description(setup.robot)
    offsets = np.broadcast_to(np.asarray(offset_B, dtype=float), (len(description.legs), 3))
    return setup.with_estimates(ParallelRobotModel(with_shifted_base_points(description, offsets)))


def with_base_points_shifted_in_camera(setup: ServoSetup, offset_C) -> ServoSetup:
    """The set-up whose estimated base points are moved by ``offset_C`` (m) expressed in the
    camera frame: ᶜÂ0i = ᶜA0i + offset_C, the thesis's perturbation of Tab. 2.9–2.10."""
    R_BC = setup.camera.X_BC.rotation().matrix()
    return with_base_points_shifted(setup, np.asarray(offset_C, dtype=float) @ R_BC.T)


def target_path(result) -> np.ndarray:
    """(k, 3) positions ᶜp_P of the target's origin in the camera frame along a run, m: the
    point whose path the pose law (2.24) makes straight (features/pose.py)."""
    setup = result.setup
    return np.array(
        [
            analytic_target_pose(setup.model, setup.camera, x)[1]
            for x in result.logs["pose_log"].values
        ]
    )


def path_progress_and_bend(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Progress along the straight segment from a path's first to its last point (0 → 1) and the
    distance of each point from that segment (m)."""
    chord = path[-1] - path[0]
    length = np.linalg.norm(chord)
    along = (path - path[0]) @ chord / length
    across = np.linalg.norm(path - path[0] - np.outer(along, chord / length), axis=1)
    return along / length, across


def path_bend(path: np.ndarray) -> np.ndarray:
    """The distance of each point of a path from the straight segment joining its ends, m."""
    return path_progress_and_bend(path)[1]


def with_camera_rotated(setup: ServoSetup, axis_C, angle: float) -> ServoSetup:
    """The set-up whose estimated camera orientation is the true one turned by ``angle`` (rad)
    about ``axis_C`` (camera frame, through the optical centre): X_BĈ = X_BC · Rot(axis, angle)."""
    axis = np.asarray(axis_C, dtype=float)
    turn = RotationMatrix(AngleAxis(angle, axis / np.linalg.norm(axis)))
    camera = setup.estimated_camera
    X_BC = camera.X_BC.multiply(RigidTransform(turn, np.zeros(3)))
    return setup.with_estimates(camera=dc.replace(camera, X_BC=X_BC))


def with_focal_scaled(setup: ServoSetup, scale_u: float, scale_v: float) -> ServoSetup:
    """The set-up whose estimated focal lengths are α̂_u = scale_u α_u, α̂_v = scale_v α_v (the
    skew term follows α_u)."""
    camera = setup.estimated_camera
    K = camera.K.copy()
    K[0, :2] *= scale_u
    K[1, 1] *= scale_v
    return setup.with_estimates(camera=dc.replace(camera, K=K))


def margin_along(setup: ServoSetup, perturb: Perturbation, size: float) -> float:
    """The linearized margin (largest real eigenvalue) with an error of ``size``."""
    try:
        return linearize_at_goal(perturb(setup, size)).margin
    except (ValueError, SystemExit, RuntimeError):
        return float("inf")  # the loop cannot even be evaluated there: count it unstable


def bisect_stability_limit(
    setup: ServoSetup, perturb: Perturbation, stable: float, unstable: float, tolerance: float
) -> float:
    """The size where the margin changes sign between a ``stable`` and an ``unstable`` size,
    by bisection to ``tolerance``."""
    low, high = stable, unstable
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if margin_along(setup, perturb, middle) >= 0.0:
            high = middle
        else:
            low = middle
    return 0.5 * (low + high)


def critical_error(
    setup: ServoSetup, perturb: Perturbation, largest: float, tolerance: float = 1e-4
) -> float | None:
    """The smallest error size in (0, largest] at which the margin crosses zero, by bisection
    after a coarse scan; None when the loop stays stable up to ``largest``."""
    sizes = np.linspace(0.0, largest, 21)[1:]
    previous = 0.0
    for size in sizes:
        if margin_along(setup, perturb, size) >= 0.0:
            return bisect_stability_limit(setup, perturb, previous, size, tolerance)
        previous = size
    return None
