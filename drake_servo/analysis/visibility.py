"""Which legs a camera sees over a robot's workspace (issue 19): in its field of view and image,
and not hidden by the other legs.

A perspective camera beside a robot sees legs hide one another and leave the image; the thesis
closes on an omnidirectional camera that sees all around (§Perspectives). This module counts,
over a seeded sample of the workspace, the legs each robot file's camera sees:

- **in view**: both ends of the observed element in the field of view and the image
  (systems.camera.analytic_leg_visibility);
- **hidden**: the fraction of its axis behind the other legs' cylinders (of the file's radius),
  seen from the optical centre (:func:`hidden_fractions`; the legs are the rendered scene's
  geometry, rendering.scene, where the bodies between them are not drawn either);
- **seen**: in view and at most :data:`MAX_HIDDEN` of it hidden (ours: the rendered limb
  tracker, features.limb_tracking, measures a limb on its unhidden sites but needs them to span
  the leg).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.math.lines import segment_distances
from drake_servo.robots.camera import camera_from_description
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel, UnreachablePoseError
from drake_servo.systems.camera import visibility_of_legs

# A leg more hidden than this is not counted as seen (ours).
MAX_HIDDEN = 0.2
# Points along each leg's axis where hiding is tested.
AXIS_POINTS = 21


def hidden_fractions(legs_C, radius: float, points: int = AXIS_POINTS) -> np.ndarray:
    """Per leg (legs,): the fraction of ``points`` along its axis (camera frame) whose sight
    line from the optical centre passes within ``radius`` of another leg's axis segment."""
    s = np.linspace(0.0, 1.0, points)[:, None]
    a, b = legs_C.p_FA1, legs_C.p_FA2  # (legs, 3)
    targets = a[:, None, :] + s[None] * (b - a)[:, None, :]  # (legs, points, 3)
    origin = np.zeros(3)
    distances = segment_distances(
        origin, targets[:, :, None, :], a[None, None, :, :], b[None, None, :, :]
    )  # (legs, points, other legs)
    legs = len(a)
    others = ~np.eye(legs, dtype=bool)[:, None, :]
    hidden = np.any((distances < radius) & others, axis=-1)
    return hidden.mean(axis=-1)


def workspace_sample(model: ParallelRobotModel, goal, half_box, count: int, seed: int):
    """(poses, drawn): ``count`` seeded poses drawn uniformly in the box goal ± half_box and kept
    where reachable (joint ranges) and regular, and how many were drawn."""
    rng = np.random.default_rng(seed)
    goal, half_box = np.asarray(goal, dtype=float), np.asarray(half_box, dtype=float)
    poses, drawn = [], 0
    while len(poses) < count:
        drawn += 1
        x = goal + rng.uniform(-1.0, 1.0, goal.size) * half_box
        try:
            model.check_reachable(x)
            model.check_regular(x)
        except (UnreachablePoseError, ValueError):
            continue
        poses.append(x)
    return np.array(poses), drawn


@dc.dataclass(frozen=True)
class Visibility:
    """What a robot file's camera sees of each leg over a workspace sample (poses, legs)."""

    robot: str
    camera_model: str
    in_view: np.ndarray  # (poses, legs) bool
    hidden: np.ndarray  # (poses, legs) fraction of the axis hidden by other legs

    @property
    def seen(self) -> np.ndarray:
        return self.in_view & (self.hidden <= MAX_HIDDEN)

    def summary(self) -> dict:
        """Per leg and in all: the fractions of the sample in view, seen, and with every leg
        seen."""
        return {
            "robot": self.robot,
            "camera_model": self.camera_model,
            "poses": int(self.in_view.shape[0]),
            "in_view_per_leg": self.in_view.mean(axis=0).tolist(),
            "seen_per_leg": self.seen.mean(axis=0).tolist(),
            "in_view": float(self.in_view.mean()),
            "seen": float(self.seen.mean()),
            "every_leg_seen": float(np.all(self.seen, axis=1).mean()),
            "worst_leg_seen": float(self.seen.mean(axis=0).min()),
        }


def visibility(robot: str, poses: np.ndarray) -> Visibility:
    """What the robot file ``robot``'s camera sees of its legs at each of ``poses``."""
    d = load_robot_description(robot)
    model, camera = ParallelRobotModel(d), camera_from_description(d.camera)
    in_view, hidden = [], []
    for x in poses:
        legs_C = model.legs(x, X_FB=camera.X_CB)
        in_view.append(visibility_of_legs(camera, legs_C))
        hidden.append(hidden_fractions(legs_C, model.leg_radius))
    return Visibility(d.name, d.camera.model, np.array(in_view), np.array(hidden))
