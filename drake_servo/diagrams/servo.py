"""The servo-loop builder: camera → feature extraction → estimation → controller → IK → plant."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
    InputPort,
    OutputPort,
    System,
    TriggerType,
)
from pydrake.systems.primitives import LogVectorOutput

from drake_servo.diagrams.rendered import (
    TaughtFeatures,
    add_rendered_front_end,
    measures_legs,
    measures_target,
    rendered_goal_features,
)
from drake_servo.diagrams.scenario import ScenarioError, ServoSetup
from drake_servo.dynamics.plant import DynamicPlant
from drake_servo.features.tasks import DirectionTask, LimbTask, PoseTask
from drake_servo.robots.model import frame_arrays
from drake_servo.systems.camera import (
    AnalyticCamera,
    analytic_image_limbs,
    analytic_target_pose,
)
from drake_servo.systems.camera_frames import CameraFrameRecorder, FrameRecording
from drake_servo.systems.controller import TWIST_PORT, ServoController
from drake_servo.systems.estimation import ESTIMATED_KINEMATICS_PORT, KinematicsEstimation
from drake_servo.systems.extraction import LimbFeatureExtraction
from drake_servo.systems.inverse_kinematics import InverseKinematics
from drake_servo.systems.meshcat_view import (
    DEFAULT_FRAMES_PER_SECOND,
    DEFAULT_PREFIX,
    MeshcatServoView,
)
from drake_servo.systems.plant import KinematicPlant

# Logged signals: logger name → (system, output port).
LOGGED_SIGNALS = {
    "pose_log": ("plant", "platform_pose"),
    "joint_log": ("plant", "joint_positions"),
    "joint_velocity_log": ("inverse_kinematics", "actuated_joint_velocities"),
    "twist_log": ("controller", TWIST_PORT),
    "feature_error_log": ("controller", "feature_error"),
    "visibility_log": ("camera", "leg_visibility"),
    "status_log": ("controller", "servo_status"),
}


def desired_limbs(setup: ServoSetup):
    """ⁱᵐnᵢʲ*: the limb features measured (with the estimated camera, as the extraction block
    does) in what the TRUE camera sees at the goal (teaching by showing); one per sample for a
    batch."""
    image = analytic_image_limbs(setup.model, setup.camera, setup.goal)
    return setup.estimated_camera.limb_features.measured(
        np.broadcast_to(image, setup.samples + image.shape)
    )


def taught_features(setup: ServoSetup, target_measured: bool = True) -> TaughtFeatures:
    """The desired features, taught at the goal: computed by the analytic camera, or measured
    in the rendered goal image (diagrams.rendered.rendered_goal_features; ``target_measured``:
    whether the loop measures the target)."""
    if setup.rendered_camera:
        return rendered_goal_features(setup, target_measured)
    R_CP, p_CP = analytic_target_pose(setup.model, setup.camera, setup.goal)
    return TaughtFeatures(desired_limbs(setup), R_CP, p_CP)


def servo_task(
    setup: ServoSetup, taught: TaughtFeatures | None = None
) -> LimbTask | DirectionTask | PoseTask:
    """The law's task with its desired features taught at the goal (``taught``, by default
    :func:`taught_features`), for the estimated K̂, target mounting X̂_EP and camera
    orientation."""
    taught = taught or taught_features(setup)
    features = setup.estimated_camera.limb_features
    if setup.law == "limbs":
        return LimbTask(taught.limbs, features)
    if setup.law == "directions":
        samples = np.shape(features.K)[:-2]
        limbs = taught.limbs
        return DirectionTask.from_limbs(
            np.broadcast_to(limbs, samples + limbs.shape[limbs.ndim - 3 :]), features
        )
    if setup.law == "pose":
        model_hat = setup.estimated_model
        return PoseTask(
            taught.R_CP,
            taught.p_CP,
            model_hat.X_EP.rotation().matrix(),
            model_hat.X_EP.translation(),
            model_hat.dof,
            frame_arrays(setup.estimated_camera.X_CB)[0][..., :, 2],
            model_hat.tool_rotation_ratio,
        )
    raise ValueError(f"no task for the law {setup.law!r}")


def logged_signals(setup: ServoSetup, recording: bool = False) -> dict[str, tuple[str, str]]:
    """LOGGED_SIGNALS for this set-up: with a rendered camera the visibility log is the
    validity of the measured legs, or, where no leg is tracked (the pose law without a frame
    ``recording``), whether each leg is in view (``legs_in_view``, as the analytic camera's);
    the dynamic plant's drive efforts are logged too (``effort_log``)."""
    signals = dict(LOGGED_SIGNALS)
    if setup.rendered_camera:
        signals["visibility_log"] = (
            ("limb_extractor", "leg_validity")
            if measures_legs(setup, recording)
            else ("legs_in_view", "leg_visibility")
        )
    if setup.plant == "dynamic":
        signals["effort_log"] = ("plant", "drive_efforts")
    return signals


def _add_frame_recorder(
    builder: DiagramBuilder,
    setup: ServoSetup,
    front,
    taught: TaughtFeatures,
    recording: FrameRecording,
) -> None:
    recorder = builder.AddNamedSystem(
        "frame_recorder",
        CameraFrameRecorder(
            recording,
            1.0 / setup.frame_rate_hz,
            taught.limbs,
            setup.estimated_camera,
            setup.estimated_model.target_points_P,
            draw_target=setup.law == "pose",
        ),
    )
    builder.Connect(front.camera.color_image, recorder.GetInputPort("color_image"))
    # An omni extractor's image limbs are two points of each measured great circle.
    segments = "image_limbs" if setup.camera_model == "unified" else "limb_segments"
    extractor = front.limb_extractor
    builder.Connect(extractor.GetOutputPort(segments), recorder.GetInputPort("limb_segments"))
    builder.Connect(extractor.GetOutputPort("leg_status"), recorder.GetInputPort("leg_status"))
    for port in ("target_pose_C", "target_validity"):
        builder.Connect(front.target_estimator.GetOutputPort(port), recorder.GetInputPort(port))


def add_meshcat_view(
    builder: DiagramBuilder,
    platform_pose: OutputPort,
    setup: ServoSetup,
    meshcat: Meshcat,
    publish_period: float = 1.0 / DEFAULT_FRAMES_PER_SECOND,
    prefix: str = DEFAULT_PREFIX,
) -> MeshcatServoView:
    """Add a :class:`MeshcatServoView` named "meshcat_view" of the set-up's TRUE robot, camera and
    goal to ``builder`` and connect ``platform_pose`` (a plant's output port) to it."""
    view = builder.AddNamedSystem(
        "meshcat_view",
        MeshcatServoView(setup.model, setup.camera, setup.goal, meshcat, publish_period, prefix),
    )
    builder.Connect(platform_pose, view.get_input_port())
    return view


# An insert: given the builder and the output port that feeds one of the loop's input ports,
# it adds the user's blocks and returns the port to connect there instead (add_servo_loop).
Insert = Callable[[DiagramBuilder, OutputPort], OutputPort]


def add_servo_loop(
    builder: DiagramBuilder,
    setup: ServoSetup,
    *,
    inserts: Mapping[str, Insert] | None = None,
    with_loggers: bool = True,
    meshcat: Meshcat | None = None,
    publish_period: float = 1 / 30,
    recording: FrameRecording | None = None,
) -> dict[str, System]:
    """Add the closed loop of a servo law to ``builder``: six named blocks, and the loggers,
    Meshcat view and frame recorder asked for; returns the loop's blocks by name.

    ``plant`` and ``camera`` use the true geometry; ``extraction``, ``estimation`` (the
    kinematics the controller and IK believe, evaluated once for both), ``controller`` and
    ``inverse_kinematics`` the estimated one. With ``setup.rendered_camera`` the camera renders
    images and the features are measured in them (diagrams.rendered): ``camera`` is then the
    RgbdSensor, followed by ``limb_extractor`` and, for the pose law or a recording,
    ``target_estimator``. With loggers, VectorLogSinks named as in LOGGED_SIGNALS record the
    signals at every integrator step (the loop's own outputs, before any insert). With a
    ``meshcat``, a MeshcatServoView draws the robot, the camera and the goal ghost live. With a
    ``recording`` (rendered camera), a ``frame_recorder`` keeps frames with the measured
    features drawn over them (systems.camera_frames).

    ``inserts`` puts a user's blocks between two of the loop's: keyed by the input port they
    feed, as "block.port" (e.g. "controller.leg_directions_C"; docs/ports.md lists the ports),
    each insert receives the builder and the output port that fed it and returns the port to
    connect in its place. The analytic loop's own connections take inserts (a rendered
    camera's front end keeps its own). For the loop to be linearized, the inserted blocks must
    support AutoDiffXd (systems.template_system).

    A batch set-up (diagrams.scenario.ServoBatch) gives the same blocks, each evaluating every
    loop of the batch at once (every port holds all samples, sample-major).
    """
    inserts = dict(inserts or {})
    used: set[str] = set()

    def connect(source: OutputPort, destination: InputPort) -> None:
        """Connect ``source`` to ``destination``, through the insert of ``destination``."""
        key = f"{destination.get_system().get_name()}.{destination.get_name()}"
        if key in inserts:
            source = inserts[key](builder, source)
            used.add(key)
        builder.Connect(source, destination)

    model_hat, camera_hat = setup.estimated_model, setup.estimated_camera
    samples = setup.samples[0] if setup.samples else None
    if samples is not None and meshcat is not None:
        raise ScenarioError("a batch of loops cannot be drawn in Meshcat: draw one of them")
    target_measured = measures_target(setup, recording is not None)
    taught = taught_features(setup, target_measured)
    if setup.plant == "dynamic":
        plant = builder.AddNamedSystem(
            "plant", DynamicPlant(setup.model, setup.start, setup.friction)
        )
    else:
        plant = builder.AddNamedSystem("plant", KinematicPlant(setup.model, setup.start))
    if setup.rendered_camera:
        # The extractors hold each frame's features; a latency of d frames is the extraction
        # block sampling them at the same instants (one frame late) with d − 1 more.
        sampled, latency = setup.latency_frames > 0, max(setup.latency_frames - 1, 0)
    else:
        sampled, latency = setup.sampled_camera, setup.latency_frames
    extraction = builder.AddNamedSystem(
        "extraction",
        LimbFeatureExtraction(
            setup.model.leg_count,
            camera_hat.limb_features,
            setup.limb_noise_deg,
            setup.frame_rate_hz,
            setup.noise_seed,
            sampled,
            latency,
        ),
    )
    estimation = builder.AddNamedSystem(
        "estimation",
        KinematicsEstimation(
            model_hat,
            camera_hat,
            from_target_pose=setup.law == "pose",
            joint_sensors=setup.joint_sensors,
            samples=samples,
            observed=setup.observed_legs,
        ),
    )
    controller = builder.AddNamedSystem(
        "controller",
        ServoController(
            model_hat, servo_task(setup, taught), setup.gain_law, samples, setup.observed
        ),
    )
    ik = builder.AddNamedSystem(
        "inverse_kinematics",
        InverseKinematics(model_hat.actuator_count, model_hat.dof, samples),
    )

    if setup.rendered_camera:
        front = add_rendered_front_end(
            builder,
            setup,
            plant.GetOutputPort("platform_pose"),
            plant.GetOutputPort("joint_positions"),
            target_measured,
            measures_legs(setup, recording is not None),
        )
        limbs, target = front.limb_extractor, front.target_estimator
        if limbs is not None:
            connect(limbs.GetOutputPort("image_limbs"), extraction.GetInputPort("image_limbs"))
            connect(limbs.GetOutputPort("leg_validity"), controller.GetInputPort("leg_validity"))
        else:
            # No leg tracked (the pose law reads none): the legs in view of the TRUE scene.
            in_view = builder.AddNamedSystem(
                "legs_in_view", AnalyticCamera(setup.model, setup.camera, samples)
            )
            connect(plant.GetOutputPort("platform_pose"), in_view.GetInputPort("platform_pose"))
            connect(
                in_view.GetOutputPort("leg_visibility"), controller.GetInputPort("leg_validity")
            )
        if target is not None:
            connect(target.GetOutputPort("target_pose_C"), extraction.GetInputPort("target_pose"))
            connect(
                target.GetOutputPort("target_validity"),
                controller.GetInputPort("target_validity"),
            )
        if recording is not None:
            _add_frame_recorder(builder, setup, front, taught, recording)
    else:
        camera = builder.AddNamedSystem(
            "camera", AnalyticCamera(setup.model, setup.camera, samples)
        )
        connect(plant.GetOutputPort("platform_pose"), camera.GetInputPort("platform_pose"))
        for port in ("image_limbs", "target_pose"):
            connect(camera.GetOutputPort(port), extraction.GetInputPort(port))
        # The analytic camera's visibility is the validity of the features it measures.
        connect(camera.GetOutputPort("leg_visibility"), controller.GetInputPort("leg_validity"))
    for block in (estimation, controller):
        for port in ("limbs", "leg_directions_C", "target_pose_C"):
            connect(extraction.GetOutputPort(port), block.GetInputPort(port))
    connect(plant.GetOutputPort("joint_positions"), estimation.GetInputPort("joint_positions"))
    for block in (controller, ik):
        connect(
            estimation.GetOutputPort(ESTIMATED_KINEMATICS_PORT),
            block.GetInputPort(ESTIMATED_KINEMATICS_PORT),
        )
    connect(controller.GetOutputPort(TWIST_PORT), ik.GetInputPort(TWIST_PORT))
    connect(
        ik.GetOutputPort("actuated_joint_velocities"),
        plant.GetInputPort("actuated_joint_velocities"),
    )
    unused = sorted(set(inserts) - used)
    if unused:
        raise ScenarioError(
            f"inserts {', '.join(unused)}: no such input port of the loop's blocks is fed by "
            "another (block.port, e.g. controller.limbs; docs/ports.md)"
        )
    if with_loggers:
        for name, (system, port) in logged_signals(setup, recording is not None).items():
            source = builder.GetSubsystemByName(system).GetOutputPort(port)
            LogVectorOutput(source, builder, {TriggerType.kPerStep}).set_name(name)
    if meshcat is not None:
        add_meshcat_view(
            builder, plant.GetOutputPort("platform_pose"), setup, meshcat, publish_period
        )
    return {
        name: builder.GetSubsystemByName(name)
        for name in LOOP_BLOCKS
        if builder.HasSubsystemNamed(name)
    }


# The loop's blocks, in the order the signal goes round.
LOOP_BLOCKS = (
    "plant",
    "camera",
    "limb_extractor",
    "target_estimator",
    "legs_in_view",
    "extraction",
    "estimation",
    "controller",
    "inverse_kinematics",
)


def build_servo_diagram(
    setup: ServoSetup,
    with_loggers: bool = True,
    meshcat: Meshcat | None = None,
    publish_period: float = 1 / 30,
    recording: FrameRecording | None = None,
    inserts: Mapping[str, Insert] | None = None,
) -> Diagram:
    """The closed loop of :func:`add_servo_loop` built alone into a Diagram named after the
    robot and the law."""
    builder = DiagramBuilder()
    add_servo_loop(
        builder,
        setup,
        inserts=inserts,
        with_loggers=with_loggers,
        meshcat=meshcat,
        publish_period=publish_period,
        recording=recording,
    )
    diagram = builder.Build()
    diagram.set_name(f"{setup.robot}_{setup.law}_servo")
    return diagram
