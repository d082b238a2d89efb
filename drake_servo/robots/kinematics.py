"""The differential kinematic model at one configuration (thesis (3.27)–(3.41)), as one value.

What ``ParallelRobotModel.kinematics`` and its variants return and what the estimation block's
``estimated_kinematics`` port carries to the controller and the inverse kinematics blocks.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.robots.legs import LegGeometry


@dc.dataclass(frozen=True)
class Kinematics:
    """The kinematics of one configuration, expressed in a frame F, for the reduced twist V of
    the platform point that coincides with a reference point R (F = B and R = E by default in
    ``ParallelRobotModel.kinematics``; the estimated camera frame C and its origin on the
    estimation block's port). A container: the arrays hold floats or AutoDiffXd, and a batch of
    loops adds leading sample axes S... to each of them (and to the legs' arrays).

    Attributes:
        legs: the observed elements [A1i A2i] in F: points, unit directions u_i from A1i to
            A2i, lengths L_i (closure (3.15)).
        q: the actuated joint positions (S..., actuators), per leg [q0i, q1i]: those the
            configuration needs (inverse geometric model) or the joint sensors' readings the
            kinematics were evaluated from.
        G1: G_1i (S..., legs, 3) in F, the actuated joint's column of the leg closure
            ((3.28)–(3.29)).
        G12: G^1_2i (S..., legs, 3, dof) in F, the velocity of A2i, Ȧ2i = G^1_2i V
            ((3.20), (3.23)–(3.26)).
        D_inv: the inverse kinematic matrix (S..., actuators, dof), q̇ = D_inv V ((3.27), rows
            (3.30); second actuators (3.34)).
        M: M_i (S..., legs, 3, dof) in F, the direction rates u̇_i = M_i V (3.41); None where
            not evaluated (``ParallelRobotModel.joint_kinematics``, what the plant needs).
    """

    legs: LegGeometry
    q: np.ndarray
    G1: np.ndarray
    G12: np.ndarray
    D_inv: np.ndarray
    M: np.ndarray | None
