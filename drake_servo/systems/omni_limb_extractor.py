"""Limb extraction from rendered omnidirectional images, as a sampled Drake system (float only)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_servo.features.limb_tracking import (
    DEFAULT_PARAMETERS,
    LegStatus,
    MovingEdgeParameters,
)
from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.features.omni_limb_tracking import measure_sphere_limbs, predicted_sphere_limbs
from drake_servo.math.unified import unified_normalized
from drake_servo.robots.camera import UnifiedCamera
from drake_servo.systems.limb_extractor import grey_image

# Values per leg of the image limbs: 2 limbs × 2 points × (u, v) (math.limb_features.SphereLimbs).
IMAGE_LIMB_VALUES = 4 * LIMBS_PER_LEG


def image_limbs_of_normals(camera: UnifiedCamera, normals: np.ndarray, ends: np.ndarray):
    """The image limbs (legs, 2, 2, 2) of great-circle normals ᶜnᵢʲ (legs, 2, 3) in the format of
    the analytic omni camera (math.limb_features.SphereLimbs.image): per limb, the pixels of two
    points of its great circle, the directions of its predicted ends ``ends`` (legs, 2, 2, 3)
    brought onto the circle, in the order of the ends (so that SphereLimbs.measured, which lifts
    them with the same camera, gives ᶜnᵢʲ back with its sign)."""
    directions = ends / np.linalg.norm(ends, axis=-1, keepdims=True)
    on_circle = (
        directions
        - np.sum(directions * normals[..., None, :], axis=-1)[..., None] * normals[..., None, :]
    )
    m = unified_normalized(on_circle, camera.xi)
    return (m @ camera.K.T)[..., :2]


class OmniLimbExtractor(LeafSystem):
    """Measures the limbs of every leg in the omni colour image, once per frame (float only).

    At each frame the ESTIMATED model predicts the legs at the joint values (forward kinematics
    from its last estimate), and the great circles of their limbs are measured from the
    predicted ones with the ESTIMATED camera (features.omni_limb_tracking.measure_sphere_limbs):
    the pixels of ``color_image`` alone are read. Outputs ``image_limbs`` (legs × 2 × 2 × 2: the
    measured circles in the analytic omni camera's format, :func:`image_limbs_of_normals`; a leg
    not measured keeps its last), ``leg_validity`` (1 for a measured leg) and ``leg_status``
    (a LegStatus per leg), held between frames (discrete state, updated every ``period`` s).

    Input ``joint_positions``: the joint sensors' q.

    Args:
        model: the ESTIMATED robot model.
        camera: the ESTIMATED UnifiedCamera.
        x0: the estimated start configuration (the first forward kinematics' seed).
        period: the frame period, s.
        parameters: the edge search's tuning.
    """

    def __init__(
        self,
        model,
        camera: UnifiedCamera,
        x0: np.ndarray,
        period: float,
        parameters: MovingEdgeParameters = DEFAULT_PARAMETERS,
    ) -> None:
        super().__init__()
        self.model, self.camera, self.parameters = model, camera, parameters
        n = model.leg_count
        self._image = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        self._joints = self.DeclareVectorInputPort("joint_positions", model.actuator_count)
        normals, ends, _ = predicted_sphere_limbs(model, camera, x0)
        self._limbs = self.DeclareDiscreteState(
            BasicVector(image_limbs_of_normals(camera, normals, ends).reshape(-1))
        )
        self._status = self.DeclareDiscreteState(BasicVector(np.zeros(n)))
        self._estimate = self.DeclareDiscreteState(BasicVector(np.asarray(x0, dtype=float)))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        for name, size, calc, group in (
            ("image_limbs", IMAGE_LIMB_VALUES * n, self._calc_limbs, self._limbs),
            ("leg_validity", n, self._calc_validity, self._status),
            ("leg_status", n, self._calc_status, self._status),
        ):
            self.DeclareVectorOutputPort(
                name, size, calc, prerequisites_of_calc={self.discrete_state_ticket(group)}
            )

    def _update(self, context, discrete_state) -> None:
        state = context.get_discrete_state()
        x = self.model.forward_kinematics(
            self._joints.Eval(context), state.get_value(self._estimate).copy()
        )
        predicted, ends, axes = predicted_sphere_limbs(self.model, self.camera, x)
        normals, status = measure_sphere_limbs(
            grey_image(self._image.Eval(context)),
            self.camera,
            predicted,
            ends,
            axes,
            self.model.leg_radius,
            self.parameters,
        )
        limbs = state.get_value(self._limbs).reshape(-1, LIMBS_PER_LEG, 2, 2).copy()
        valid = status == LegStatus.VALID
        limbs[valid] = image_limbs_of_normals(self.camera, normals, ends)[valid]
        discrete_state.set_value(self._limbs, limbs.reshape(-1))
        discrete_state.set_value(self._status, status.astype(float))
        discrete_state.set_value(self._estimate, x)

    def _calc_limbs(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._limbs).value())

    def _calc_validity(self, context, output) -> None:
        status = context.get_discrete_state(self._status).value()
        output.SetFromVector((status == LegStatus.VALID).astype(float))

    def _calc_status(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._status).value())
