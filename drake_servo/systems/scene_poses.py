"""The poses of a robot's rendered geometry (rendering.scene) for SceneGraph, from its coordinates
x."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import FramePoseVector
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_servo.math.pose import pose_from_coordinates
from drake_servo.rendering.scene import RobotGeometry
from drake_servo.systems import unowned


def leg_frame_rotation(u_B: np.ndarray) -> RotationMatrix:
    """R_BF of a leg frame F whose z axis is the leg direction u (the cylinders' axis)."""
    return RotationMatrix.MakeFromOneVector(u_B, 2)


class RobotScenePoses(LeafSystem):
    """Poses of the robot's geometry frames from its coordinates (true geometry).

    Input ``platform_pose``: the robot's coordinates x (drake_servo.math.pose; 6 DOF: x, y, z,
    roll, pitch, yaw of E in B, B being SceneGraph's world). Output ``geometry_pose``: the
    FramePoseVector of the leg cylinders (body at A1i, rod at A2i, both with z along u_i), of
    the platform plate (at E) and of the target (at P), for SceneGraph's source pose port.

    Args:
        model: the robot's kinematic model (true geometry).
        geometry: the frames :func:`register_robot_geometry` registered.
    """

    def __init__(self, model, geometry: RobotGeometry) -> None:
        super().__init__()
        self.model = model
        self.geometry = geometry
        self._pose = self.DeclareVectorInputPort("platform_pose", model.dof)
        self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            unowned(self._calc_poses),
            prerequisites_of_calc={self._pose.ticket()},
        )

    def _calc_poses(self, context, output) -> None:
        x = self._pose.Eval(context)
        legs = self.model.legs(x)
        poses = output.get_mutable_value()
        poses.clear()
        for i, frame in enumerate(self.geometry.body_frames):
            R_BF = leg_frame_rotation(legs.u_F[i])
            poses.set_value(frame, RigidTransform(R_BF, legs.p_FA1[i]))
            rod = self.geometry.rod_frames[i]
            if rod is not None:
                poses.set_value(rod, RigidTransform(R_BF, legs.p_FA2[i]))
            middle = self.geometry.middle_frames[i]
            if middle is not None:
                p_BM = 0.5 * (legs.p_FA1[i] + legs.p_FA2[i])
                poses.set_value(middle, RigidTransform(R_BF, p_BM))
        poses.set_value(self.geometry.platform_frame, pose_from_coordinates(x, self.model.dof))
        R_BP, p_BP = self.model.target_pose(x)
        poses.set_value(self.geometry.target_frame, RigidTransform(RotationMatrix(R_BP), p_BP))
