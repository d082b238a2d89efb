"""The pinhole camera observing a robot, fixed in the base frame (eye-to-hand)."""

from __future__ import annotations

import dataclasses as dc
import functools

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_servo.math.points import intrinsic_matrix
from drake_servo.robots.description import CameraDescription


def camera_pose_looking_at(position_B, look_at_B, up_B) -> RigidTransform:
    """X_BC of a camera at ``position_B`` whose optical axis (+z) passes through ``look_at_B``
    and whose image "up" (−y) leans towards ``up_B`` (x right, y down, z forward)."""
    position_B = np.asarray(position_B, dtype=float)
    z = np.asarray(look_at_B, dtype=float) - position_B
    z /= np.linalg.norm(z)
    up = np.asarray(up_B, dtype=float)
    y = -(up - (up @ z) * z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), position_B)


@dc.dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics K (2.4), image size, and pose X_BC of a camera in the base frame."""

    K: np.ndarray
    width: int
    height: int
    X_BC: RigidTransform

    @classmethod
    def from_description(cls, d: CameraDescription) -> PinholeCamera:
        return cls(
            K=intrinsic_matrix(d.alpha_u, d.alpha_v, d.u0, d.v0, d.alpha_uv),
            width=d.width,
            height=d.height,
            X_BC=camera_pose_looking_at(d.position_B, d.look_at_B, d.up_B),
        )

    def scaled(self, factor: float, width: int | None = None, height: int | None = None):
        """The same camera with pixels ``factor`` times smaller: K scaled about the pixel
        centres (u′ = factor·(u + ½) − ½, pixel (0, 0) centred at (0, 0)), an image of
        ``width`` × ``height`` (default: the size times ``factor``)."""
        K = self.K.copy()
        K[:2, :2] *= factor
        K[:2, 2] = (K[:2, 2] + 0.5) * factor - 0.5
        return dc.replace(
            self,
            K=K,
            width=round(self.width * factor) if width is None else width,
            height=round(self.height * factor) if height is None else height,
        )

    @functools.cached_property
    def X_CB(self) -> RigidTransform:
        return self.X_BC.inverse()

    def pixels(self, p_CP: np.ndarray) -> np.ndarray:
        """Pixel coordinates of points (N×3, or any stack (..., 3), camera frame); NaN for
        points behind the camera."""
        p = np.atleast_2d(np.asarray(p_CP, dtype=float))
        uvw = p @ self.K.T
        uv = np.full((*uvw.shape[:-1], 2), np.nan)
        return np.divide(uvw[..., :2], uvw[..., 2:3], out=uv, where=p[..., 2:3] > 0.0)

    def sees(self, p_CP: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """For each point (N×3, or any stack (..., 3), camera frame): in front of the camera
        and inside the image."""
        uv = self.pixels(p_CP)  # NaN (behind) compares False, without a warning
        return (
            (uv[..., 0] >= margin_px)
            & (uv[..., 0] <= self.width - margin_px)
            & (uv[..., 1] >= margin_px)
            & (uv[..., 1] <= self.height - margin_px)
        )


@dc.dataclass(frozen=True)
class CameraStack:
    """The estimated cameras of a batch of samples (diagrams.scenario.stacked_setup): what the
    estimation, extraction and controller blocks use of each, stacked (S, ...).

    Attributes: K (S, 3, 3); X_CB and X_BC, each a pair (R (S, 3, 3), p (S, 3)), a frame per
    sample (robots.model.frame_arrays).
    """

    K: np.ndarray
    X_CB: tuple[np.ndarray, np.ndarray]
    X_BC: tuple[np.ndarray, np.ndarray]

    @classmethod
    def stacked(cls, cameras: list[PinholeCamera]) -> CameraStack:
        def frames(poses) -> tuple[np.ndarray, np.ndarray]:
            return (
                np.stack([X.rotation().matrix() for X in poses]),
                np.stack([X.translation() for X in poses]),
            )

        return cls(
            K=np.stack([camera.K for camera in cameras]),
            X_CB=frames([camera.X_CB for camera in cameras]),
            X_BC=frames([camera.X_BC for camera in cameras]),
        )
