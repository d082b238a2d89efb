"""The target's pose from rendered images: dot detection and PnP as a sampled Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_servo.features.target_detection import (
    DEFAULT_DOT_PARAMETERS,
    DotDetectionParameters,
    TargetStatus,
    estimate_target_pose,
)
from drake_servo.systems.limb_extractor import grey_image

# [p_CP; R_CP row-major], the layout of the analytic camera's ``target_pose``.
TARGET_POSE_SIZE = 12


def target_pose_vector(R_CP: np.ndarray, p_CP: np.ndarray) -> np.ndarray:
    """[p_CP; R_CP row-major] (12)."""
    return np.concatenate([np.asarray(p_CP, float), np.asarray(R_CP, float).reshape(-1)])


class TargetPoseEstimator(LeafSystem):
    """Measures the pose of the target frame P in the camera frame from the colour image, once
    per frame (float only; features.target_detection: dots, correspondence by the previous
    frame's pose, ``cv2.solvePnP`` with IPPE and Levenberg–Marquardt refinement).

    Never reads the renderer's label or depth images. Discrete state: the last pose and its
    status, updated every ``period`` s and held in between. Outputs ``target_pose_C``
    ([p_CP; R_CP row-major], the analytic camera's layout; the last measured pose while the
    target is not seen), ``target_validity`` (1 when this frame's pose was measured) and
    ``target_status`` (a TargetStatus).

    Args:
        K: the intrinsic matrix the estimation believes in (K̂).
        points_P: the dots' centres in P (dots × 3, z = 0), as the estimation believes them.
        dot_radius: the dots' radius, m.
        initial_R_CP, initial_p_CP: the prediction the first frame starts from.
        period: the frame period, s.
        parameters: the detection's tuning.
        xi: the unified model's ξ the estimation believes in (ξ̂; 0, the pinhole: a
            robots.camera.UnifiedCamera's ``xi``).
    """

    def __init__(
        self,
        K: np.ndarray,
        points_P: np.ndarray,
        dot_radius: float,
        initial_R_CP: np.ndarray,
        initial_p_CP: np.ndarray,
        period: float,
        parameters: DotDetectionParameters = DEFAULT_DOT_PARAMETERS,
        xi: float = 0.0,
    ) -> None:
        super().__init__()
        self.K = np.asarray(K, dtype=float)
        self.xi = float(xi)
        self.points_P = np.asarray(points_P, dtype=float)
        self.dot_radius = float(dot_radius)
        self.parameters = parameters
        self._image = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        initial = target_pose_vector(initial_R_CP, initial_p_CP)
        self._pose = self.DeclareDiscreteState(BasicVector(initial))
        self._status = self.DeclareDiscreteState(BasicVector([float(TargetStatus.VALID)]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        for name, size, calc, group in (
            ("target_pose_C", TARGET_POSE_SIZE, self._calc_pose, self._pose),
            ("target_validity", 1, self._calc_validity, self._status),
            ("target_status", 1, self._calc_status, self._status),
        ):
            self.DeclareVectorOutputPort(
                name, size, calc, prerequisites_of_calc={self.discrete_state_ticket(group)}
            )

    def held_pose(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(R_CP, p_CP) held in ``context``."""
        pose = context.get_discrete_state(self._pose).value()
        return pose[3:].reshape(3, 3), pose[:3]

    def _update(self, context, discrete_state) -> None:
        R_CP, p_CP = self.held_pose(context)
        estimate = estimate_target_pose(
            grey_image(self._image.Eval(context)),
            self.K,
            self.points_P,
            self.dot_radius,
            R_CP,
            p_CP,
            self.parameters,
            self.xi,
        )
        discrete_state.set_value(self._pose, target_pose_vector(estimate.R_CP, estimate.p_CP))
        discrete_state.set_value(self._status, [float(estimate.status)])

    def _calc_pose(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._pose).value())

    def _calc_validity(self, context, output) -> None:
        status = context.get_discrete_state(self._status).value()
        output.SetFromVector((status == TargetStatus.VALID).astype(float))

    def _calc_status(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._status).value())
