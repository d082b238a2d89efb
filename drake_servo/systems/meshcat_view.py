"""The robot of a servo run in Drake's Meshcat, live (a publish-only LeafSystem) or replayed.

:class:`ServoScene` draws one robot, posed from its coordinates x, under one Meshcat path:

- ``base``: the base joints A0i; the motor axes of "base_revolute" legs, the rails of
  "base_slide" legs;
- ``legs/i``: the observed elements [A1i A2i], cylinders of the robot's ``leg_radius`` R;
  ``arms/i`` (A0i → arm end) and ``carriages/i`` (sliders) of the actuators; for parallelogram
  forearms (a non-zero ``bar_offset_B``) the unobserved twin bar ``bars/i`` and the cross bars;
- ``nacelle``: the polygon through the nacelle joints (rods); ``platform``: the tool frame E, with a
  plate when the nacelle is one solid (6 and 3 DOF); ``target``: the dot pattern of the pose law;
- ``camera``: the TRUE camera frame C (x red, y green, z blue) and its frustum, from K, the image
  size and X_BC, cut at the depth of the goal's tool point;
- ``goal``: the goal pose as a translucent ghost of the legs, the nacelle and the target, and the
  desired leg axes (lines through the goal legs).

A leg's length changes with the pose, and a recording stores transforms and properties but not new
objects, so every moving rod is a unit cylinder (height 1 along z) under a node posed at its middle
with z along it; the node's child ``unit`` is scaled by (1, 1, L) through Meshcat's "scale"
property, which recordings animate.

:class:`MeshcatServoView` draws a scene from its ``platform_pose`` input at a publish period
(diagrams.servo.add_meshcat_view adds one to a DiagramBuilder). Offline replays of a run:
drake_servo.visualization.replay.
"""

from __future__ import annotations

import logging

import numpy as np
from pydrake.geometry import (
    Box,
    Cylinder,
    Meshcat,
    MeshcatAnimation,
    MeshcatParams,
    Rgba,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_servo.robots.camera import PinholeCamera, UnifiedCamera
from drake_servo.robots.model import ParallelRobotModel

DEFAULT_PREFIX = "servo"
DEFAULT_FRAMES_PER_SECOND = 30.0

# Meshcat files a value recorded at time t under frame floor(t·fps); a publish time k/fps computed
# in floating point can fall just below k and overwrite frame k − 1. A hair past t keeps it on k.
_RECORDING_TIME_NUDGE_S = 1e-9

_LEG_COLOURS = (
    (0.12, 0.47, 0.71),
    (1.00, 0.50, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.40, 0.74),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.50, 0.50, 0.50),
)
_DARK = Rgba(0.25, 0.25, 0.28, 1.0)
_STEEL = Rgba(0.62, 0.64, 0.68, 1.0)
_GHOST = Rgba(0.20, 0.75, 0.35, 0.25)
_DESIRED_AXIS = Rgba(0.10, 0.60, 0.20, 1.0)
_FRUSTUM = Rgba(0.15, 0.30, 0.85, 1.0)
_IMAGE_PLANE = Rgba(0.30, 0.50, 1.00, 0.35)
_FIELD_OF_VIEW = Rgba(0.45, 0.55, 0.90, 1.0)
_AXIS_COLOURS = (Rgba(0.9, 0.1, 0.1, 1.0), Rgba(0.1, 0.75, 0.1, 1.0), Rgba(0.1, 0.2, 0.9, 1.0))


def _leg_colour(i: int, alpha: float = 1.0) -> Rgba:
    r, g, b = _LEG_COLOURS[i % len(_LEG_COLOURS)]
    return Rgba(r, g, b, alpha)


def rod_pose(p_BA: np.ndarray, p_BB: np.ndarray) -> tuple[RigidTransform, float]:
    """The pose of a rod node from A to B (origin at the middle, z along A → B) and its length."""
    d = np.asarray(p_BB, dtype=float) - np.asarray(p_BA, dtype=float)
    length = float(np.linalg.norm(d))
    R = RotationMatrix.MakeFromOneVector(d, 2) if length > 1e-12 else RotationMatrix()
    return RigidTransform(R, 0.5 * (np.asarray(p_BA) + np.asarray(p_BB))), length


def polygon_order(points: np.ndarray) -> np.ndarray:
    """Indices of ``points`` (n, 3) in angular order about their centroid, in their mean plane."""
    centred = points - points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred)
    return np.argsort(np.arctan2(centred @ axes[1], centred @ axes[0]))


def frustum_corners_C(camera: PinholeCamera, depth: float) -> np.ndarray:
    """The image corners (0, 0), (w, 0), (w, h), (0, h) back-projected to z_C = depth: (4, 3)."""
    w, h = camera.width, camera.height
    pixels = np.array([[0.0, 0.0, 1.0], [w, 0.0, 1.0], [w, h, 1.0], [0.0, h, 1.0]])
    return depth * pixels @ np.linalg.inv(camera.K).T


def field_of_view_rim_C(angle: float, depth: float, points: int = 48) -> np.ndarray:
    """The directions at ``angle`` from the optical axis (a unified camera's field-of-view edge),
    ``depth`` from C: (points, 3)."""
    phi = np.linspace(0.0, 2.0 * np.pi, points, endpoint=False)
    return depth * np.stack(
        [np.sin(angle) * np.cos(phi), np.sin(angle) * np.sin(phi), np.full(points, np.cos(angle))],
        axis=-1,
    )


class ServoScene:
    """One robot drawn in a Meshcat scene tree under ``/prefix`` (see the module docstring).

    The static parts (base, camera, goal ghost) are set once here; :meth:`draw` and
    :meth:`record` pose the moving ones at coordinates x, live or into an animation frame.

    Args:
        model: the robot, with its TRUE geometry (the plant's).
        camera: the TRUE camera (the one that takes the pictures).
        goal: the goal coordinates x* (model.dof,).
        meshcat: where to draw.
        prefix: the scene path under which everything is drawn.
    """

    def __init__(
        self,
        model: ParallelRobotModel,
        camera: PinholeCamera,
        goal,
        meshcat: Meshcat,
        prefix: str = DEFAULT_PREFIX,
    ) -> None:
        self.model = model
        self.camera = camera
        self.goal = np.asarray(goal, dtype=float)
        self.meshcat = meshcat
        self.prefix = "/" + prefix.strip("/")
        n = model.leg_count
        self._R = model.leg_radius
        self._size = float(np.mean(model.legs(self.goal).length))
        self._parallelogram = bool(np.any(np.linalg.norm(model.bar_offsets_B, axis=1) > 1e-12))
        joints = self._nacelle_joints(self.goal)
        order = polygon_order(joints) if n > 2 else np.arange(n)
        self._edges = [(order[k], order[(k + 1) % n]) for k in range(n if n > 2 else 1)]
        # Rods whose length changes with the pose: their scale is animated, the others' set once.
        variable = ["legs/", "bars/"] if model.actuator_kind == "leg_length" else []
        if model.dof == 4:  # articulated nacelles: the joints move with respect to each other
            variable.append("nacelle/")
        self._variable = tuple(variable)
        self._add_base()
        self._add_moving_parts(joints)
        self._add_camera()
        self._add_goal()
        self._set_viewpoint(joints)
        self.draw(self.goal)

    # Geometry ------------------------------------------------------------------------------------
    def _path(self, relative: str) -> str:
        return f"{self.prefix}/{relative}"

    def _nacelle_joints(self, x) -> np.ndarray:
        """The nacelle's joints (legs, 3) in B: A2i without the parallelogram offset."""
        return self.model.legs(x).p_FA2 - self.model.bar_offsets_B

    def rod_ends(self, x) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """End points in B of the moving rods at coordinates x, by scene path (under prefix)."""
        m = self.model
        legs = m.legs(x)
        offsets = m.bar_offsets_B
        joints = legs.p_FA2 - offsets
        ends = {}
        for i in range(m.leg_count):
            ends[f"legs/{i}"] = (legs.p_FA1[i], legs.p_FA2[i])
            if m.actuator_kind == "base_revolute":
                ends[f"arms/{i}"] = (m.base_points_B[i], legs.p_FA1[i] - offsets[i])
            if self._parallelogram:
                twin = -2.0 * offsets[i]
                ends[f"bars/{i}"] = (legs.p_FA1[i] + twin, legs.p_FA2[i] + twin)
                ends[f"crossbars/base_{i}"] = (legs.p_FA1[i], legs.p_FA1[i] + twin)
                ends[f"crossbars/nacelle_{i}"] = (legs.p_FA2[i], legs.p_FA2[i] + twin)
        for k, (i, j) in enumerate(self._edges):
            ends[f"nacelle/edge_{k}"] = (joints[i], joints[j])
        return ends

    def node_poses(self, x) -> list[tuple[str, RigidTransform, float | None]]:
        """(path under prefix, pose in B, length to scale to or None) of every moving node at x."""
        m = self.model
        x = np.asarray(x, dtype=float)
        poses = []
        for path, (a, b) in self.rod_ends(x).items():
            X, length = rod_pose(a, b)
            poses.append((path, X, length if path.startswith(self._variable) else None))
        if m.actuator_kind == "base_slide":
            carriages = m.legs(x).p_FA1 - m.bar_offsets_B
            for i in range(m.leg_count):
                R = RotationMatrix.MakeFromOneVector(m.axes_B[i], 2)
                poses.append((f"carriages/{i}", RigidTransform(R, carriages[i]), None))
        R_BE, p_BE = m.tool_pose(x)
        poses.append(("platform", RigidTransform(RotationMatrix(R_BE), p_BE), None))
        R_BP, p_BP = m.target_pose(x)
        poses.append(("target", RigidTransform(RotationMatrix(R_BP), p_BP), None))
        return poses

    # Drawing -------------------------------------------------------------------------------------
    def draw(self, x, time_in_recording: float | None = None) -> None:
        """Pose the moving parts at x; while Meshcat records, also at ``time_in_recording``."""
        for path, X, length in self.node_poses(x):
            self.meshcat.SetTransform(self._path(path), X, time_in_recording)
            if length is not None:
                self.meshcat.SetProperty(
                    self._path(path) + "/unit", "scale", [1.0, 1.0, length], time_in_recording
                )

    def record(self, animation: MeshcatAnimation, frame: int, x) -> None:
        """Store the moving parts' poses at x in ``animation`` at ``frame`` (nothing is sent)."""
        for path, X, length in self.node_poses(x):
            animation.SetTransform(frame, self._path(path), X)
            if length is not None:
                animation.SetProperty(
                    frame, self._path(path) + "/unit", "scale", [1.0, 1.0, length]
                )

    # Static parts --------------------------------------------------------------------------------
    def _static_rod(self, path: str, p_A, p_B, radius: float, rgba: Rgba) -> None:
        """A fixed rod from A to B, in the frame of the path's parent."""
        X, length = rod_pose(p_A, p_B)
        self.meshcat.SetObject(self._path(path), Cylinder(radius, max(length, 1e-6)), rgba)
        self.meshcat.SetTransform(self._path(path), X)

    def _add_base(self) -> None:
        m, R = self.model, self._R
        for i, p in enumerate(m.base_points_B):
            self.meshcat.SetObject(self._path(f"base/joint_{i}"), Sphere(1.6 * R), _DARK)
            self.meshcat.SetTransform(self._path(f"base/joint_{i}"), RigidTransform(p))
            if m.actuator_kind == "base_revolute":
                half = 2.5 * R * m.axes_B[i]
                self._static_rod(f"base/motor_{i}", p - half, p + half, 2.2 * R, _DARK)
            elif m.actuator_kind == "base_slide":
                low, high = m.ranges[i]
                a, b = p + low * m.axes_B[i], p + high * m.axes_B[i]
                self._static_rod(f"base/rail_{i}", a, b, 0.7 * R, _STEEL)

    def _add_rod(self, path: str, radius: float, rgba: Rgba, length: float) -> None:
        self.meshcat.SetObject(self._path(path) + "/unit", Cylinder(radius, 1.0), rgba)
        self.meshcat.SetProperty(self._path(path) + "/unit", "scale", [1.0, 1.0, length])

    def _add_moving_parts(self, joints: np.ndarray) -> None:
        m, R, s = self.model, self._R, self._size
        for path, (a, b) in self.rod_ends(self.goal).items():
            length = float(np.linalg.norm(b - a))
            kind, name = path.split("/")
            i = int(name.rsplit("_", 1)[-1])
            if kind == "legs":
                self._add_rod(path, R, _leg_colour(i), length)
            elif kind == "bars":
                self._add_rod(path, R, _leg_colour(i, 0.5), length)
            elif kind == "arms":
                self._add_rod(path, 1.3 * R, _DARK, length)
            else:  # cross bars and nacelle edges
                self._add_rod(path, 0.6 * R, _DARK, length)
        if m.actuator_kind == "base_slide":
            for i in range(m.leg_count):
                box = Box(3.0 * R, 3.0 * R, 5.0 * R)
                self.meshcat.SetObject(self._path(f"carriages/{i}"), box, _DARK)
        R_BE, p_BE = m.tool_pose(self.goal)
        for k, rgba in enumerate(_AXIS_COLOURS):
            end = np.zeros(3)
            end[k] = 0.12 * s
            self._static_rod(f"platform/axis_{'xyz'[k]}", np.zeros(3), end, 0.4 * R, rgba)
        if m.dof in (6, 3) and m.leg_count > 2:  # one solid: a plate through its joints
            order = polygon_order(joints)
            vertices_E = (joints[order] - p_BE) @ R_BE  # rows R_BEᵀ (p − p_BE)
            faces = np.array([[0, k, k + 1] for k in range(1, len(order) - 1)], dtype=np.int32)
            self.meshcat.SetTriangleMesh(
                self._path("platform/plate"), vertices_E.T, faces.T, Rgba(0.7, 0.7, 0.72, 0.6)
            )
        self._add_target("target", Rgba(0.05, 0.05, 0.05, 1.0), Rgba(1.0, 1.0, 1.0, 1.0))

    def _add_target(self, path: str, plate: Rgba, dots: Rgba | None) -> None:
        m = self.model
        points = m.target_points_P
        span = points.max(axis=0) - points.min(axis=0) + 4.0 * m.target_dot_radius
        self.meshcat.SetObject(self._path(f"{path}/plate"), Box(span[0], span[1], 0.002), plate)
        if dots is None:
            return
        for k, p in enumerate(points):
            self.meshcat.SetObject(self._path(f"{path}/dot_{k}"), Sphere(m.target_dot_radius), dots)
            self.meshcat.SetTransform(self._path(f"{path}/dot_{k}"), RigidTransform(p))

    def _camera_depth(self) -> float:
        """z_C of the goal's tool point: where the frustum is cut (the robot's size if behind)."""
        p_C = self.camera.X_CB.multiply(self.model.tool_pose(self.goal)[1])
        return float(p_C[2]) if p_C[2] > 0.0 else self._size

    def _add_camera(self) -> None:
        R, s = self._R, self._size
        self.meshcat.SetTransform(self._path("camera"), self.camera.X_BC)
        self.meshcat.SetObject(self._path("camera/body"), Box(0.06 * s, 0.05 * s, 0.05 * s), _DARK)
        self.meshcat.SetTransform(self._path("camera/body"), RigidTransform([0.0, 0.0, -0.03 * s]))
        for k, rgba in enumerate(_AXIS_COLOURS):
            end = np.zeros(3)
            end[k] = 0.12 * s
            self._static_rod(f"camera/axis_{'xyz'[k]}", np.zeros(3), end, 0.3 * R, rgba)
        if isinstance(self.camera, UnifiedCamera):
            self._add_field_of_view_cone()
            return
        # A small pyramid with the image plane near C, and the field of view's edges out to the
        # goal's depth (lines only: a plane that large would veil the robot).
        near = frustum_corners_C(self.camera, 0.15 * s)
        far = frustum_corners_C(self.camera, self._camera_depth())
        starts = np.vstack([np.zeros((4, 3)), near, near])
        ends = np.vstack([near, np.roll(near, -1, axis=0), far])
        self.meshcat.SetLineSegments(self._path("camera/frustum"), starts.T, ends.T, 2.0, _FRUSTUM)
        self.meshcat.SetLine(
            self._path("camera/field_of_view"), np.vstack([far, far[:1]]).T, 1.0, _FIELD_OF_VIEW
        )
        faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
        self.meshcat.SetTriangleMesh(
            self._path("camera/image_plane"), near.T, faces.T, _IMAGE_PLANE
        )

    def _add_field_of_view_cone(self) -> None:
        """A unified camera's field of view: the cones at θ_min (if > 0) and θ_max from its axis,
        out to the goal's distance (its rims, and eight rays on each)."""
        depth = float(np.linalg.norm(self.camera.X_CB.multiply(self.model.tool_pose(self.goal)[1])))
        for k, angle in enumerate(a for a in self.camera.field_of_view_rad if a > 0.0):
            rim = field_of_view_rim_C(angle, depth)
            self.meshcat.SetLine(
                self._path(f"camera/field_of_view_{k}"),
                np.vstack([rim, rim[:1]]).T,
                1.0,
                _FIELD_OF_VIEW,
            )
            rays = rim[:: len(rim) // 8]
            self.meshcat.SetLineSegments(
                self._path(f"camera/frustum_{k}"), np.zeros_like(rays).T, rays.T, 2.0, _FRUSTUM
            )

    def _add_goal(self) -> None:
        legs = self.model.legs(self.goal)
        for path, (a, b) in self.rod_ends(self.goal).items():
            if path.startswith(("legs/", "bars/", "nacelle/")):
                radius = self._R if not path.startswith("nacelle/") else 0.6 * self._R
                self._static_rod(f"goal/{path}", a, b, radius, _GHOST)
        R_BP, p_BP = self.model.target_pose(self.goal)
        self._add_target("goal/target", _GHOST, None)
        self.meshcat.SetTransform(
            self._path("goal/target"), RigidTransform(RotationMatrix(R_BP), p_BP)
        )
        reach = 0.25 * legs.length[:, None] * legs.u_F
        self.meshcat.SetLineSegments(
            self._path("goal/desired_axes"),
            (legs.p_FA1 - reach).T,
            (legs.p_FA2 + reach).T,
            2.0,
            _DESIRED_AXIS,
        )

    def _set_viewpoint(self, joints: np.ndarray) -> None:
        """Meshcat's camera on a diagonal, framing the base, the goal nacelle and the camera."""
        points = np.vstack([self.model.base_points_B, joints, self.camera.X_BC.translation()])
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        radius = max(float(np.max(np.linalg.norm(points - centre, axis=1))), self._size)
        direction = np.array([1.0, -1.3, 0.6]) / np.linalg.norm([1.0, -1.3, 0.6])
        self.meshcat.SetCameraPose(centre + 2.0 * radius * direction, centre)


class MeshcatServoView(LeafSystem):
    """Draws the robot in Meshcat at its coordinates (a publish-only sink, float only).

    Input ``platform_pose``: the robot's coordinates x (model.dof), as the plant outputs them.
    Draws at initialization, every ``publish_period`` and on forced publishes; while Meshcat
    records (``Meshcat.StartRecording``), every drawing also lands in the recording at the
    context's time.

    Args:
        model: the robot with its TRUE geometry.
        camera: the TRUE camera.
        goal: the goal coordinates x*, drawn as a ghost.
        meshcat: where to draw.
        publish_period: s between drawings.
        prefix: the scene path of the drawing.
    """

    def __init__(
        self,
        model: ParallelRobotModel,
        camera: PinholeCamera,
        goal,
        meshcat: Meshcat,
        publish_period: float = 1.0 / DEFAULT_FRAMES_PER_SECOND,
        prefix: str = DEFAULT_PREFIX,
    ) -> None:
        super().__init__()
        self.scene = ServoScene(model, camera, goal, meshcat, prefix)
        self._pose = self.DeclareVectorInputPort("platform_pose", model.dof)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)
        self.DeclareInitializationPublishEvent(self._publish)

    def _publish(self, context) -> EventStatus:
        x = self._pose.Eval(context)
        self.scene.draw(x, context.get_time() + _RECORDING_TIME_NUDGE_S)
        return EventStatus.Succeeded()


def local_meshcat(announce: bool = True) -> Meshcat:
    """A Meshcat served on localhost only (the first free port from 7000), without stats plot;
    without ``announce``, Drake's "Meshcat listening for connections at ..." line is not logged
    (a Meshcat used only to write an offline replay)."""
    drake_log = logging.getLogger("drake")  # pydrake keeps its C++ log level in step with it
    level = drake_log.level
    if not announce:
        drake_log.setLevel(logging.WARNING)
    try:
        return Meshcat(MeshcatParams(host="localhost", show_stats_plot=False))
    finally:
        drake_log.setLevel(level)
