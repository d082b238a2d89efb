"""Limb extraction from rendered images: the moving-edge tracker as a sampled Drake system."""

from __future__ import annotations

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_servo.features.limb_tracking import (
    DEFAULT_PARAMETERS,
    LegStatus,
    LimbTracks,
    MovingEdgeParameters,
    limb_segments,
    restart_invalid,
    track_limbs,
)
from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.math.lines import cylinder_limbs, image_line_from_camera_line
from drake_servo.systems import declare_cached_value

# Values per leg of the limbs (2 normals) and of the segments (2 limbs × 2 ends × (u, v)).
LIMB_VALUES = 3 * LIMBS_PER_LEG
SEGMENT_VALUES = 4 * LIMBS_PER_LEG


def predicted_limb_tracks(model, camera, x) -> LimbTracks:
    """The limbs and their extremities that ``camera`` would see at the robot's coordinates x,
    all legs VALID: a prediction for :class:`LimbExtractor` (3.8–3.9, 3.7)."""
    legs = model.legs(x, X_FB=camera.X_CB)
    n_C = cylinder_limbs(legs.p_FA1, legs.u_F, model.leg_radius)
    return LimbTracks(
        limbs=image_line_from_camera_line(n_C, camera.K),
        segments=limb_segments(legs.p_FA1, legs.p_FA2, n_C, model.leg_radius, camera.K),
        status=np.full(model.leg_count, LegStatus.VALID),
    )


def grey_image(image: ImageRgba8U) -> np.ndarray:
    """The luminance (uint8, height × width) of a Drake RGBA image."""
    return cv2.cvtColor(np.asarray(image.data), cv2.COLOR_RGBA2GRAY)


class LimbPredictor(LeafSystem):
    """Predicted limbs and extremities at given coordinates of the robot (float only).

    Input ``platform_pose``: the robot's coordinates x (drake_servo.math.pose) or, with
    ``from_joints``, ``joint_positions``: the joint values q, from which the model computes x by
    forward kinematics (Newton from its reference pose). Outputs ``predicted_limbs`` (legs × 2 ×
    3) and ``predicted_segments`` (legs × 2 × 2 × 2 pixels), for the inputs of the same names of
    :class:`LimbExtractor`.

    Args:
        model: the robot model the prediction believes in (e.g. the estimated one).
        camera: the camera it believes in.
        from_joints: predict from the joint values instead of the coordinates.
    """

    def __init__(self, model, camera, from_joints: bool = False) -> None:
        super().__init__()
        self.model, self.camera, self.from_joints = model, camera, from_joints
        n = model.leg_count
        if from_joints:
            self._pose = self.DeclareVectorInputPort("joint_positions", model.actuator_count)
        else:
            self._pose = self.DeclareVectorInputPort("platform_pose", model.dof)
        # One prediction per pose for both outputs.
        self._tracks = declare_cached_value(
            self, "predicted limb tracks", self._prediction, {self._pose.ticket()}
        )
        ticket = {self._tracks.ticket()}
        self.DeclareVectorOutputPort(
            "predicted_limbs", LIMB_VALUES * n, self._calc_limbs, prerequisites_of_calc=ticket
        )
        self.DeclareVectorOutputPort(
            "predicted_segments",
            SEGMENT_VALUES * n,
            self._calc_segments,
            prerequisites_of_calc=ticket,
        )

    def _prediction(self, context) -> LimbTracks:
        x = self._pose.Eval(context)
        if self.from_joints:
            x = self.model.forward_kinematics(x, self.model.home)
        return predicted_limb_tracks(self.model, self.camera, x)

    def _calc_limbs(self, context, output) -> None:
        output.SetFromVector(self._tracks.Eval(context).limbs.reshape(-1))

    def _calc_segments(self, context, output) -> None:
        output.SetFromVector(self._tracks.Eval(context).segments.reshape(-1))


class LimbExtractor(LeafSystem):
    """Tracks the two limbs of every leg in the colour image, once per frame (float only).

    MEASURES the image limbs ⁱᵐnᵢʲ from the pixels of ``color_image`` alone (never the renderer's
    label or depth images) with :func:`~drake_servo.features.limb_tracking.track_limbs`, from the
    previous frame's tracks; the first frame starts from the ``initial`` prediction (e.g.
    :func:`predicted_limb_tracks` at the start pose). When the optional inputs
    ``predicted_limbs`` and ``predicted_segments`` are connected (e.g. from a
    :class:`LimbPredictor`), every leg that is not VALID restarts from them at each frame: lost,
    occluded or out-of-image legs are searched again where they are expected.

    The tracks are discrete state, updated every ``period`` s (the camera's frame period, at
    t = 0, period, 2·period, ...) and held in between; the outputs depend on that state only, so
    the image is rendered once per frame, not at every integrator stage. Outputs:
    ``image_limbs`` (legs × 2 × 3 pixel-frame unit normals, in the convention and sign of the
    analytic camera, docs/conventions.md §Limb signs; an invalid leg keeps its last measured or
    predicted limbs), ``leg_validity`` (1 for a measured leg, else 0), ``leg_status`` (a
    LegStatus per leg: why a leg is invalid) and ``limb_segments`` (legs × 2 × 2 × 2: the tracked
    extremities, px).

    Args:
        initial: the prediction the tracking starts from.
        period: the frame period, s.
        parameters: the tracker's tuning.
    """

    def __init__(
        self,
        initial: LimbTracks,
        period: float,
        parameters: MovingEdgeParameters = DEFAULT_PARAMETERS,
    ) -> None:
        super().__init__()
        self.parameters = parameters
        self.leg_count = n = len(initial.limbs)
        self._image = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        self._predicted_limbs = self.DeclareVectorInputPort("predicted_limbs", LIMB_VALUES * n)
        self._predicted_segments = self.DeclareVectorInputPort(
            "predicted_segments", SEGMENT_VALUES * n
        )
        self._limbs = self.DeclareDiscreteState(BasicVector(initial.limbs.reshape(-1)))
        self._segments = self.DeclareDiscreteState(BasicVector(initial.segments.reshape(-1)))
        self._status = self.DeclareDiscreteState(BasicVector(initial.status.astype(float)))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        for name, size, calc, group in (
            ("image_limbs", LIMB_VALUES * n, self._calc_limbs, self._limbs),
            ("leg_validity", n, self._calc_validity, self._status),
            ("leg_status", n, self._calc_status, self._status),
            ("limb_segments", SEGMENT_VALUES * n, self._calc_segments, self._segments),
        ):
            self.DeclareVectorOutputPort(
                name, size, calc, prerequisites_of_calc={self.discrete_state_ticket(group)}
            )

    def tracks(self, context: Context) -> LimbTracks:
        """The tracks held in ``context``."""
        n = self.leg_count
        state = context.get_discrete_state()
        return LimbTracks(
            limbs=state.get_value(self._limbs).reshape(n, LIMBS_PER_LEG, 3),
            segments=state.get_value(self._segments).reshape(n, LIMBS_PER_LEG, 2, 2),
            status=state.get_value(self._status).astype(int),
        )

    def _update(self, context, discrete_state) -> None:
        tracks = self.tracks(context)
        # The prediction is read only where a leg is to be restarted.
        restart = not tracks.valid.all()
        if (
            restart
            and self._predicted_limbs.HasValue(context)
            and self._predicted_segments.HasValue(context)
        ):
            n = self.leg_count
            prediction = LimbTracks(
                limbs=self._predicted_limbs.Eval(context).reshape(n, LIMBS_PER_LEG, 3),
                segments=self._predicted_segments.Eval(context).reshape(n, LIMBS_PER_LEG, 2, 2),
                status=tracks.status,
            )
            tracks = restart_invalid(tracks, prediction)
        tracks = track_limbs(grey_image(self._image.Eval(context)), tracks, self.parameters)
        discrete_state.set_value(self._limbs, tracks.limbs.reshape(-1))
        discrete_state.set_value(self._segments, tracks.segments.reshape(-1))
        discrete_state.set_value(self._status, tracks.status.astype(float))

    def _calc_limbs(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._limbs).value())

    def _calc_segments(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._segments).value())

    def _calc_validity(self, context, output) -> None:
        status = context.get_discrete_state(self._status).value()
        output.SetFromVector((status == LegStatus.VALID).astype(float))

    def _calc_status(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._status).value())
