"""The analytic camera: exact projection of the leg cylinders (the differentiable stand-in), for
a pinhole or an omnidirectional (unified) camera (robots.camera)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.math.lines import cylinder_limbs
from drake_servo.math.scalar import matvec, values_of
from drake_servo.systems import declare_cached_value, sample_axes, template_system


def analytic_image_limbs(model, camera, x) -> np.ndarray:
    """The image of every observed leg's limbs at coordinates x (3.8–3.9, then the camera's
    :attr:`limb_features` image: a pinhole's lines (legs, 2, 3) by (3.7))."""
    return image_limbs_of_legs(model, camera, model.legs(x, X_FB=camera.X_CB_arrays))


def image_limbs_of_legs(model, camera, legs_C) -> np.ndarray:
    """The image of the limbs of the observed elements ``legs_C`` (in the camera frame)."""
    n_C = cylinder_limbs(legs_C.p_FA1, legs_C.u_F, model.leg_radius)
    return camera.limb_features.image(n_C, legs_C, model.leg_radius)


def image_limb_size(camera, leg_count: int) -> int:
    """The number of values of the image limbs of ``leg_count`` legs."""
    return camera.limb_features.values_per_limb * LIMBS_PER_LEG * leg_count


def analytic_target_pose(model, camera, x) -> tuple[np.ndarray, np.ndarray]:
    """(R_CP, p_CP): the pose of the target frame in the camera frame (the analytic stand-in of
    the pose estimation of §2.1.1)."""
    R_BP, p_BP = model.target_pose(x)
    R_CB, p_CB = camera.X_CB_arrays
    return R_CB @ R_BP, matvec(R_CB, p_BP) + p_CB


def analytic_target_visibility(model, camera, x) -> bool:
    """Every dot of the target in front of the camera and inside the image."""
    R_CP, p_CP = analytic_target_pose(model, camera, x)
    return bool(np.all(camera.sees(model.target_points_P @ R_CP.T + p_CP)))


def analytic_leg_visibility(model, camera, x) -> np.ndarray:
    """Per leg: both ends of the observed element in front of the camera and inside the image."""
    return visibility_of_legs(camera, model.legs(x, X_FB=camera.X_CB_arrays))


def visibility_of_legs(camera, legs_C) -> np.ndarray:
    """Per leg of ``legs_C`` (camera frame): both ends in front of the camera and in the image."""
    return camera.sees(values_of(legs_C.p_FA1)) & camera.sees(values_of(legs_C.p_FA2))


@template_system("AnalyticCamera_", __name__)
def AnalyticCamera_(T):
    class Impl(LeafSystem_[T]):
        """Projects the legs, cylinders of radius R on the axes A1i–A2i, to image limbs (3.8–3.9,
        3.7), with the TRUE geometry and the TRUE camera pose and intrinsics.

        Input ``platform_pose``: the robot's coordinates x (drake_servo.math.pose).
        Outputs ``image_limbs``: per leg i and limb j, for a pinhole the unit normal ⁱᵐnᵢʲ
        (pixel frame), flattened leg-major (legs × 2 × 3), for a unified camera the pixels of
        the limb's two ends (legs × 2 × 2 × 2, math.limb_features.SphereLimbs); ``leg_visibility``:
        1 where both ends of observed element i are in the camera's field of view and project
        inside the image, else 0; ``target_pose``: the pose of the target frame P in C,
        [p_CP; R_CP row-major] (12).

        Args:
            model: the ParallelRobotModel (true geometry).
            camera: the PinholeCamera or UnifiedCamera (true intrinsics and pose).
            samples: for a batch of independent robots (float only, stacked_setup), their
                number; every port then holds all samples, sample-major.
        """

        def _construct(self, model, camera, samples=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.model = model
            self.camera = camera
            self.batch_size = samples
            self.samples = sample_axes(samples)
            count = samples or 1
            self._pose = self.DeclareVectorInputPort("platform_pose", count * model.dof)
            ticket = {self._pose.ticket()}
            # The legs in C, computed once per pose for the limbs and the visibility.
            self._legs_C = declare_cached_value(
                self,
                "observed elements in the camera frame",
                self._legs_in_camera,
                ticket,
            )
            legs_ticket = {self._legs_C.ticket()}
            self.DeclareVectorOutputPort(
                "image_limbs",
                count * image_limb_size(camera, model.leg_count),
                self._calc_limbs,
                prerequisites_of_calc=legs_ticket,
            )
            self.DeclareVectorOutputPort(
                "target_pose", count * 12, self._calc_target_pose, prerequisites_of_calc=ticket
            )
            self.DeclareVectorOutputPort(
                "leg_visibility",
                count * model.leg_count,
                self._calc_visibility,
                prerequisites_of_calc=legs_ticket,
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.model, other.camera, other.batch_size, converter=converter)

        def _coordinates(self, context):
            return self._pose.Eval(context).reshape(*self.samples, self.model.dof)

        def _legs_in_camera(self, context):
            return self.model.legs(self._coordinates(context), X_FB=self.camera.X_CB_arrays)

        def _calc_limbs(self, context, output):
            limbs = image_limbs_of_legs(self.model, self.camera, self._legs_C.Eval(context))
            output.SetFromVector(limbs.reshape(-1))

        def _calc_target_pose(self, context, output):
            R_CP, p_CP = analytic_target_pose(self.model, self.camera, self._coordinates(context))
            pose = np.concatenate([p_CP, R_CP.reshape(*self.samples, 9)], axis=-1)
            output.SetFromVector(pose.reshape(-1))

        def _calc_visibility(self, context, output):
            seen = visibility_of_legs(self.camera, self._legs_C.Eval(context))
            output.SetFromVector(seen.reshape(-1).astype(float))

    return Impl


AnalyticCamera = AnalyticCamera_[None]
