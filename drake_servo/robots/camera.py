"""The camera observing a robot, fixed in the base frame (eye-to-hand): the thesis's pinhole, or
a central omnidirectional camera (the unified model, math.unified)."""

from __future__ import annotations

import dataclasses as dc
import functools
from typing import ClassVar

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_servo.math.limb_features import ImageLineLimbs, SphereLimbs
from drake_servo.math.points import intrinsic_matrix
from drake_servo.math.scalar import kernels_for
from drake_servo.math.unified import unified_pixels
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
    xi: ClassVar[float] = 0.0  # the unified model's ξ of a pinhole (UnifiedCamera's field)

    @classmethod
    def from_description(cls, d: CameraDescription) -> PinholeCamera:
        return cls(
            K=intrinsic_matrix(d.alpha_u, d.alpha_v, d.u0, d.v0, d.alpha_uv),
            width=d.width,
            height=d.height,
            X_BC=camera_pose_looking_at(d.position_B, d.look_at_B, d.up_B),
        )

    @functools.cached_property
    def limb_features(self) -> ImageLineLimbs:
        """What the laws use of a limb seen by this camera: its image line ⁱᵐn (3.7)."""
        return ImageLineLimbs(self.K)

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

    @functools.cached_property
    def X_CB_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """X_CB as (R_CB, p_CB), read-only arrays computed once (what robots.model.frame_arrays
        takes in place of the transform, without its two pydrake calls at each use)."""
        R_CB, p_CB = self.X_CB.rotation().matrix(), self.X_CB.translation()
        R_CB.flags.writeable = p_CB.flags.writeable = False
        return R_CB, p_CB

    def pixels(self, p_CP: np.ndarray) -> np.ndarray:
        """Pixel coordinates of points (N×3, or any stack (..., 3), camera frame); NaN for
        points behind the camera."""
        p = np.atleast_2d(np.asarray(p_CP, dtype=float))
        uvw = p @ self.K.T
        uv = np.full((*uvw.shape[:-1], 2), np.nan)
        return np.divide(uvw[..., :2], uvw[..., 2:3], out=uv, where=p[..., 2:3] > 0.0)

    def sees(self, p_CP: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """For each point (N×3, or any stack (..., 3), camera frame): in front of the camera
        (in its field of view) and inside the image."""
        if (
            type(self).pixels is PinholeCamera.pixels
            and np.ndim(p_CP) >= 2
            and (compiled := kernels_for(p_CP, ndim=np.ndim(p_CP)))
        ):
            p = p_CP.reshape(-1, 3)
            seen = compiled.pinhole_sees(p, self.K, self.width, self.height, margin_px)
            return seen.reshape(p_CP.shape[:-1])
        uv = self.pixels(p_CP)  # NaN (outside the field of view) compares False, without a warning
        return (
            (uv[..., 0] >= margin_px)
            & (uv[..., 0] <= self.width - margin_px)
            & (uv[..., 1] >= margin_px)
            & (uv[..., 1] <= self.height - margin_px)
        )


@dc.dataclass(frozen=True)
class UnifiedCamera(PinholeCamera):
    """A central omnidirectional camera (math.unified): the unit sphere seen through the pinhole
    K shifted by ``xi`` along the axis, which sees the directions at angles from its optical axis
    within ``field_of_view_rad`` = (θ_min, θ_max) (its mirror's), inside its image."""

    xi: float = 0.0
    field_of_view_rad: tuple[float, float] = (0.0, 0.5 * np.pi)

    @classmethod
    def from_description(cls, d: CameraDescription) -> UnifiedCamera:
        pinhole = PinholeCamera.from_description(d)
        return cls(
            **{f.name: getattr(pinhole, f.name) for f in dc.fields(PinholeCamera)},
            xi=float(d.xi),
            field_of_view_rad=tuple(float(a) for a in np.deg2rad(d.field_of_view_deg)),
        )

    @functools.cached_property
    def limb_features(self) -> SphereLimbs:
        """What the laws use of a limb seen by this camera: its great circle's normal ᶜn."""
        return SphereLimbs(self.K, self.xi)

    def in_field_of_view(self, p_CP: np.ndarray) -> np.ndarray:
        """For each point (..., 3), camera frame: its direction within the mirror's angles."""
        p = np.asarray(p_CP, dtype=float)
        rho = np.linalg.norm(p, axis=-1)
        cos_theta = np.divide(p[..., 2], rho, out=np.full(rho.shape, np.nan), where=rho > 0.0)
        low, high = self.field_of_view_rad
        return (cos_theta <= np.cos(low)) & (cos_theta >= np.cos(high))

    def pixels(self, p_CP: np.ndarray) -> np.ndarray:
        """Pixel coordinates (math.unified.unified_pixels) of points (N×3, or any stack (..., 3),
        camera frame); NaN for points outside the field of view."""
        p = np.atleast_2d(np.asarray(p_CP, dtype=float))
        seen = self.in_field_of_view(p)
        uv = np.full((*p.shape[:-1], 2), np.nan)
        if np.any(seen):
            uv[seen] = unified_pixels(p[seen], self.xi, self.K)
        return uv


def camera_from_description(d: CameraDescription) -> PinholeCamera:
    """The robot file's camera: a PinholeCamera, or a UnifiedCamera (``model: unified``)."""
    return (UnifiedCamera if d.model == "unified" else PinholeCamera).from_description(d)


@dc.dataclass(frozen=True)
class CameraStack:
    """The estimated cameras of a batch of samples (diagrams.scenario.stacked_setup): what the
    estimation, extraction and controller blocks use of each, stacked (S, ...).

    Attributes: K (S, 3, 3); X_CB and X_BC, each a pair (R (S, 3, 3), p (S, 3)), a frame per
    sample (robots.model.frame_arrays); limb_features, the cameras' (math.limb_features), with K
    stacked (unified cameras of a batch share ξ).
    """

    K: np.ndarray
    X_CB: tuple[np.ndarray, np.ndarray]
    X_BC: tuple[np.ndarray, np.ndarray]
    limb_features: ImageLineLimbs | SphereLimbs

    @property
    def X_CB_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """X_CB (already arrays), as PinholeCamera.X_CB_arrays."""
        return self.X_CB

    @classmethod
    def stacked(cls, cameras: list[PinholeCamera]) -> CameraStack:
        def frames(poses) -> tuple[np.ndarray, np.ndarray]:
            return (
                np.stack([X.rotation().matrix() for X in poses]),
                np.stack([X.translation() for X in poses]),
            )

        if len({(type(camera), camera.xi) for camera in cameras}) > 1:
            raise ValueError("a batch's cameras must be of one model (and share ξ)")
        K = np.stack([camera.K for camera in cameras])
        return cls(
            K=K,
            X_CB=frames([camera.X_CB for camera in cameras]),
            X_BC=frames([camera.X_BC for camera in cameras]),
            limb_features=dc.replace(cameras[0].limb_features, K=K),
        )
