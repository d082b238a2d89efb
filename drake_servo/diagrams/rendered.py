"""The rendered front end of the servo loop: Drake renders the robot, OpenCV measures features.

Camera (TRUE geometry and camera) → ``limb_extractor`` (moving-edge limb tracking) and
``target_estimator`` (dots + PnP), both sampled at the camera's frame rate and believing in the
ESTIMATED geometry and camera; each runs where the law (or a frame recording) reads it: the leg
laws track no target, the pose law no leg. Their seeds and the desired features are measured,
not computed: the tracking starts from the limbs and target pose the estimated model predicts at
the start configuration given by the joint sensors (forward kinematics), and the desired features
are measured in an image rendered at the goal ("teaching by showing"; the thesis does not say how
it obtained its desired features), so that the extraction's own biases cancel at the goal.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort

from drake_servo.diagrams.scenario import ScenarioError, ServoSetup
from drake_servo.features.limb_tracking import LegStatus, track_limbs
from drake_servo.features.omni_limb_tracking import measure_sphere_limbs, predicted_sphere_limbs
from drake_servo.features.target_detection import (
    TargetPoseEstimate,
    TargetStatus,
    estimate_target_pose,
)
from drake_servo.robots.model import SingularConfigurationError, UnreachablePoseError
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.limb_extractor import (
    LimbExtractor,
    LimbPredictor,
    grey_image,
    predicted_limb_tracks,
)
from drake_servo.systems.omni_limb_extractor import OmniLimbExtractor
from drake_servo.systems.rendered_camera import (
    RenderedCamera,
    add_rendered_camera,
    build_rendered_camera,
)
from drake_servo.systems.rendered_omni_camera import (
    RenderedOmniCamera,
    add_rendered_omni_camera,
    build_rendered_omni_camera,
)
from drake_servo.systems.target_pose_estimator import TargetPoseEstimator

# Tracking passes over the goal image when teaching the desired limbs (each pass starts from
# the previous one's lines; the first from the prediction).
TEACHING_PASSES = 3


@dc.dataclass(frozen=True)
class TaughtFeatures:
    """The desired features: measured in the goal image (rendered) or computed (analytic).

    Args:
        limbs: ⁱᵐnᵢʲ* (legs, 2, 3).
        R_CP: the target's desired orientation in the camera frame.
        p_CP: the target's desired position in the camera frame, m.
        measured_legs: per leg, whether its desired limbs were measured (else predicted).
    """

    limbs: np.ndarray
    R_CP: np.ndarray
    p_CP: np.ndarray
    measured_legs: np.ndarray | None = None


@dc.dataclass(frozen=True)
class RenderedFrontEnd:
    """The systems :func:`add_rendered_front_end` added."""

    camera: RenderedCamera | RenderedOmniCamera
    limb_extractor: LimbExtractor | OmniLimbExtractor | None
    target_estimator: TargetPoseEstimator | None


def estimated_start(setup: ServoSetup) -> np.ndarray:
    """x̂₀: the start configuration the ESTIMATED model computes from the joint values at the
    true start (forward kinematics), the seed of the tracking."""
    q = setup.model.joint_positions(setup.start)
    try:
        return setup.estimated_model.forward_kinematics(q, setup.start)
    except (UnreachablePoseError, SingularConfigurationError) as error:
        raise ScenarioError(
            f"the estimated model cannot locate the start from the joint values: {error}"
        ) from None


def measure_target(grey: np.ndarray, model, camera, x) -> TargetPoseEstimate:
    """The target's pose measured in a still image of the robot at x, from the pose predicted
    there, by estimation that believes in ``model`` and ``camera`` (a pinhole or an omni one)."""
    R_CP, p_CP = analytic_target_pose(model, camera, x)
    return estimate_target_pose(
        grey,
        camera.K,
        model.target_points_P,
        model.target_dot_radius,
        R_CP,
        p_CP,
        xi=camera.xi,
    )


def measure_in_image(grey: np.ndarray, model, camera, x) -> tuple:
    """(limb tracks, target pose estimate) measured in a still image of the robot at x by a
    pinhole camera's extraction that believes in ``model`` and ``camera``: the limbs tracked
    from the predicted ones (TEACHING_PASSES passes), the target from its predicted pose."""
    tracks = predicted_limb_tracks(model, camera, x)
    for _ in range(TEACHING_PASSES):
        tracks = track_limbs(grey, tracks)
    return tracks, measure_target(grey, model, camera, x)


def camera_options(setup: ServoSetup, target_measured: bool) -> dict:
    """The rendered camera's supersampling, region, engine, shading and anti-aliasing for
    ``setup``: with the region "target" and the target not measured, nothing is supersampled."""
    region = setup.supersampling_region
    supersampling = setup.supersampling if target_measured or region == "image" else 1
    pinhole = {
        "supersampling_region": region,
        "shading": setup.shading,
        "antialiasing": setup.antialiasing,
    }
    return {
        "supersampling": supersampling,
        "renderer": setup.renderer,
        **({} if setup.camera_model == "unified" else pinhole),
    }


def rendered_goal_features(setup: ServoSetup, target_measured: bool = True) -> TaughtFeatures:
    """Teaching by showing: the limbs and the target pose measured in an image rendered at the
    goal (TRUE geometry and camera), by extraction that believes in the ESTIMATED ones.

    A leg not measured in the goal image (hidden, or out of the image there) gets the desired
    limbs the estimated model predicts at the goal instead; it is servoed on those while it is
    measured. Raises ScenarioError when no leg (leg laws) or not the target (pose law) is
    measured there: such a law cannot be taught. The goal image is rendered as the loop's
    (:func:`camera_options`, ``target_measured`` as in the loop).
    """
    build = build_rendered_omni_camera if setup.camera_model == "unified" else build_rendered_camera
    diagram = build(setup.model, setup.camera, **camera_options(setup, target_measured))
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("platform_pose").FixValue(context, setup.goal)
    grey = grey_image(diagram.GetOutputPort("color_image").Eval(context))
    model_hat, camera_hat = setup.estimated_model, setup.estimated_camera
    if setup.camera_model == "unified":
        predicted, ends, axes = predicted_sphere_limbs(model_hat, camera_hat, setup.goal)
        limbs, status = measure_sphere_limbs(
            grey, camera_hat, predicted, ends, axes, model_hat.leg_radius
        )
        target = measure_target(grey, model_hat, camera_hat, setup.goal)
    else:
        tracks, target = measure_in_image(grey, model_hat, camera_hat, setup.goal)
        prediction = predicted_limb_tracks(model_hat, camera_hat, setup.goal)
        status = tracks.status
        limbs = np.where((status == LegStatus.VALID)[:, None, None], tracks.limbs, prediction.limbs)
    measured = status == LegStatus.VALID
    if setup.law == "pose" and target.status != TargetStatus.VALID:
        raise ScenarioError(
            f"the target is not measured in the goal image ({target.status.reason()}): the "
            "pose law cannot be taught there"
        )
    if setup.law != "pose" and not np.any(measured):
        raise ScenarioError("no leg is measured in the goal image: the law cannot be taught")
    return TaughtFeatures(limbs, target.R_CP, target.p_CP, measured)


def _add_omni_limb_extractor(
    builder: DiagramBuilder, setup: ServoSetup, camera: RenderedOmniCamera, joint_positions
) -> OmniLimbExtractor:
    extractor = builder.AddNamedSystem(
        "limb_extractor",
        OmniLimbExtractor(
            setup.estimated_model,
            setup.estimated_camera,
            estimated_start(setup),
            1.0 / setup.frame_rate_hz,
        ),
    )
    builder.Connect(camera.color_image, extractor.GetInputPort("color_image"))
    builder.Connect(joint_positions, extractor.GetInputPort("joint_positions"))
    return extractor


def _add_limb_extractor(
    builder: DiagramBuilder, setup: ServoSetup, camera: RenderedCamera, joint_positions
) -> LimbExtractor:
    model_hat, camera_hat = setup.estimated_model, setup.estimated_camera
    extractor = builder.AddNamedSystem(
        "limb_extractor",
        LimbExtractor(
            predicted_limb_tracks(model_hat, camera_hat, estimated_start(setup)),
            1.0 / setup.frame_rate_hz,
        ),
    )
    builder.Connect(camera.color_image, extractor.GetInputPort("color_image"))
    if setup.joint_sensors:
        predictor = builder.AddNamedSystem(
            "limb_predictor", LimbPredictor(model_hat, camera_hat, from_joints=True)
        )
        builder.Connect(joint_positions, predictor.GetInputPort("joint_positions"))
        for port in ("predicted_limbs", "predicted_segments"):
            builder.Connect(predictor.GetOutputPort(port), extractor.GetInputPort(port))
    return extractor


def measures_target(setup: ServoSetup, recording: bool) -> bool:
    """Whether the rendered loop measures the target's pose: for the pose law, or for a frame
    recording (which draws it)."""
    return setup.law == "pose" or recording


def measures_legs(setup: ServoSetup, recording: bool) -> bool:
    """Whether the rendered loop tracks the legs: for the leg laws, or for a frame recording
    (which draws them)."""
    return setup.law != "pose" or recording


def add_rendered_front_end(
    builder: DiagramBuilder,
    setup: ServoSetup,
    platform_pose: OutputPort,
    joint_positions: OutputPort,
    target_measured: bool = True,
    legs_measured: bool = True,
) -> RenderedFrontEnd:
    """Add the rendered camera (named ``camera``) and, with ``legs_measured``, the
    ``limb_extractor``, with ``target_measured``, the ``target_estimator`` of :mod:`this module
    <drake_servo.diagrams.rendered>`.

    With the joint sensors, a ``limb_predictor`` restarts the tracking of every lost leg from
    the limbs the estimated model predicts at the joint values (forward kinematics). An omni
    camera (robots.camera.UnifiedCamera) renders through a cube of views
    (systems.rendered_omni_camera) and its ``limb_extractor`` measures the limbs' great circles
    from those the estimated model predicts at the joint values (systems.omni_limb_extractor),
    and its ``target_estimator`` solves the dots' PnP through the unified model
    (features.target_detection).
    """
    omni = setup.camera_model == "unified"
    camera = (add_rendered_omni_camera if omni else add_rendered_camera)(
        builder,
        setup.model,
        setup.camera,
        platform_pose,
        name="camera",
        **camera_options(setup, target_measured),
    )
    extractor = None
    if legs_measured:
        add_extractor = _add_omni_limb_extractor if omni else _add_limb_extractor
        extractor = add_extractor(builder, setup, camera, joint_positions)
    if not target_measured:
        return RenderedFrontEnd(camera, extractor, None)
    model_hat, camera_hat = setup.estimated_model, setup.estimated_camera
    R_CP, p_CP = analytic_target_pose(model_hat, camera_hat, estimated_start(setup))
    estimator = builder.AddNamedSystem(
        "target_estimator",
        TargetPoseEstimator(
            camera_hat.K,
            model_hat.target_points_P,
            model_hat.target_dot_radius,
            R_CP,
            p_CP,
            1.0 / setup.frame_rate_hz,
            xi=camera_hat.xi,
        ),
    )
    builder.Connect(camera.color_image, estimator.GetInputPort("color_image"))
    return RenderedFrontEnd(camera, extractor, estimator)
