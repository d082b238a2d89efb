"""Scenarios: what a user sets up (typed data), and the resolved set-up the builders consume."""

from __future__ import annotations

import dataclasses as dc
import warnings

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from drake_servo.features.target_detection import DEFAULT_DOT_PARAMETERS, predicted_dot_radius_px
from drake_servo.features.tasks import AdaptiveGain
from drake_servo.math.pose import COORDINATE_NAMES
from drake_servo.rendering.engines import resolve_render_engine
from drake_servo.rendering.scene import check_shading
from drake_servo.robots.camera import (
    CameraStack,
    PinholeCamera,
    UnifiedCamera,
    camera_from_description,
)
from drake_servo.robots.description import RobotDescription, load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import (
    analytic_image_limbs,
    analytic_leg_visibility,
    analytic_target_pose,
    analytic_target_visibility,
)
from drake_servo.systems.rendered_camera import (
    check_antialiasing,
    check_multisampling,
    check_supersampling_region,
)

LAWS = ("limbs", "directions", "pose")

CAMERAS = ("analytic", "rendered")
PLANTS = ("kinematic", "dynamic")

# Gains above this (1/s) are refused: the loop's time constant would be below a millisecond,
# thirty times shorter than a camera frame, and its linearization at the goal ill-posed.
MAX_GAIN = 1e3

# A rendered camera renders (s · width) × (s · height) subpixels per frame.
MAX_SUPERSAMPLING = 8

# Default convergence tolerance on the final pose error, in m for the translation and rad for
# the rotation (both must be met): with the analytic camera, what the integrator resolves.
DEFAULT_TOLERANCE = 1e-6
# With a rendered camera the final error is what pixels can measure, not 1e-6: the rendered-loop
# tests hold it below 1 mm and 0.1° (1.7 mrad) for every law they run (the target's pose alone
# is measured to 0.18 mm / 1 mrad at 1 m, docs/rendering.md); the default is set above that.
RENDERED_TOLERANCE = 2e-3


class ScenarioError(ValueError):
    """A scenario that cannot be run (unknown law, bad pose, invisible legs, ...)."""


@dc.dataclass
class Scenario:
    """A closed-loop servo run.

    Args:
        robot: a shipped robot name (``drake-servo robots``) or the path of a robot file.
        law: the control law: "limbs", the leg-limb servo (3.70–3.74); "directions", the
            leg-direction servo (3.56–3.60); "pose", the 3D pose servo of the target (2.24).
        gain: λ, 1/s.
        adaptive_gain: [λ0, λ∞, k] for λ(‖e‖) = λ∞ + (λ0 − λ∞) exp(−k‖e‖) instead of λ; empty:
            the constant gain.
        duration: simulated time, s; None means 15/λ (error down by e⁻¹⁵).
        start: start pose in the robot's coordinates (6 DOF: x, y, z, roll, pitch, yaw; 4 DOF:
            x, y, z, θ; 3 DOF: x, y, z; m and rad); empty: the robot file's.
        goal: goal pose, same form; empty: the robot file's.
        legs: the legs the leg laws observe, numbered from 1 as in the robot file (the hidden
            robot's "actuators": Briot, Martinet, Rosenzveig, IEEE T-RO 31(6), 2015); empty:
            every leg. The controller and the estimation read the observed legs only: the other
            legs' directions come from the nacelle pose the observed ones give with the joint
            sensors (ParallelRobotModel.legs_from_joints).
        trial: a trial of the robot file (its ``trials``): its start and goal replace the file's
            defaults (an explicit start or goal still wins); empty: none.
        tolerance: convergence tolerance on the final pose error (m and rad); None: 1e-6
            (DEFAULT_TOLERANCE) with the analytic camera, 2e-3 (RENDERED_TOLERANCE) with a
            rendered one (convergence_tolerance).
        feature_tolerance: the observed features have reached their goal when ‖e‖ is below it
            (a run's "wrong pose" outcome, analysis.simulation.outcome); None: the tolerance.
        joint_sensors: whether the controller and IK use the joint sensors; without them the pose
            law evaluates D_inv from the measured pose (2.43) and the leg laws from the
            configuration fitted to the limbs (4.26) (translating and 4-DOF nacelles).
        limb_noise_deg: amplitude of the limb noise, degrees (the thesis's simulations: 0.2,
            §4.3.3).
        noise_seed: seed of the limb noise.
        camera: "analytic", the exact projection of the leg cylinders (differentiable, can be
            linearized); "rendered", images rendered by Drake (``renderer``) from which OpenCV
            measures the limbs and, for the pose law, the target's pose, once per frame
            (diagrams.rendered; an omnidirectional camera's from a cube of perspective views).
        supersampling: a rendered camera's subpixels per pixel side: each pixel is the mean of
            s × s rendered samples (area integration, as a real sensor; 1 = point sampling, whose
            staircase edges double the PnP errors; the cost grows as s²).
        supersampling_region: where the supersampling applies: "image", the whole image, or
            "target", the target's window only, where the pose law's PnP reads (the rest at
            point sampling; nothing is supersampled when the target is not measured); None: where
            the law measures, the target's window for the pose law with a pinhole camera, the
            whole image otherwise (the limbs span it; an omnidirectional camera's cube of views
            is supersampled whole).
        renderer: a rendered camera's render engine: "auto" (GL where an X display is
            available, else VTK), "vtk" (RenderEngineVtk, no display needed) or "gl"
            (RenderEngineGl, faster; needs an X display, e.g. Xvfb).
        shading: a rendered pinhole camera's shading: "lit", the engine's colour image
            (diffuse surfaces under its lights), or "unlit", each surface its diffuse colour
            (from the engine's label image: the same silhouettes, rendered several times
            faster; systems.rendered_camera).
        antialiasing: how a rendered pinhole camera's supersampled image is anti-aliased:
            "supersampling", every subsample shaded and each pixel their mean; or
            "multisampling", each pixel shaded once, at its centre, and its subsamples giving
            each surface's coverage, as a GPU's MSAA (lit, over the whole image;
            systems.rendered_camera.multisampled_pixels): the supersampled edges at about the
            point-sampled shading's cost.
        plant: "kinematic", joints that follow their velocity set-points exactly
            (systems.plant.KinematicPlant); "dynamic", the robot file's MultibodyPlant behind
            the joints' velocity loops (dynamics.plant.DynamicPlant; its ``dynamics`` section).
        friction: the dynamic plant's joint friction, the robot file's (``dynamics.friction``);
            False: none.
        frame_rate_hz: the camera's frame rate: the noise changes once per frame, a sampled or
            rendered camera delivers one frame per period; None: the robot file's.
        sampled_camera: hold the features between frames (a sampled camera) even without noise.
        latency_frames: delay of the features, in frames, for a sampled or rendered camera.
        estimated_robot: robot file with the geometry the controller and IK believe in (their
            "hats"); empty: the true geometry.
        max_wall_time_s: stop the run (a failure, with that reason) after this much wall time;
            None: no limit.
        simulator: Drake's integrator settings. The default (5th-order Runge–Kutta, accuracy
            1e-8, steps of at most 0.1 s) reaches the 1e-6 tolerance; signals are logged at
            every step.
    """

    robot: str = "gough-stewart"
    law: str = "limbs"
    gain: float = 1.0
    adaptive_gain: list[float] = dc.field(default_factory=list)
    duration: float | None = None
    start: list[float] = dc.field(default_factory=list)
    goal: list[float] = dc.field(default_factory=list)
    legs: list[int] = dc.field(default_factory=list)
    trial: str = ""
    tolerance: float | None = None
    feature_tolerance: float | None = None
    joint_sensors: bool = True
    limb_noise_deg: float = 0.0
    noise_seed: int = 0
    camera: str = "analytic"
    supersampling: int = 2
    supersampling_region: str | None = None
    renderer: str = "auto"
    shading: str = "lit"
    antialiasing: str = "supersampling"
    plant: str = "kinematic"
    friction: bool = True
    frame_rate_hz: float | None = None
    sampled_camera: bool = False
    latency_frames: int = 0
    estimated_robot: str = ""
    max_wall_time_s: float | None = None
    simulator: SimulatorConfig = dc.field(
        default_factory=lambda: SimulatorConfig(
            integration_scheme="runge_kutta5", accuracy=1e-8, max_step_size=0.1
        )
    )


@dc.dataclass(frozen=True)
class ServoSetup:
    """A scenario resolved into models: TRUE geometry for the plant and the camera, ESTIMATED
    geometry (hats) for the extraction, estimation, controller and IK blocks."""

    robot: str
    law: str
    model: ParallelRobotModel
    camera: PinholeCamera
    estimated_model: ParallelRobotModel
    estimated_camera: PinholeCamera
    goal: np.ndarray
    start: np.ndarray
    gain: float
    joint_sensors: bool = True
    adaptive_gain: tuple[float, ...] = ()
    limb_noise_deg: float = 0.0
    noise_seed: int = 0
    frame_rate_hz: float = 30.0
    sampled_camera: bool = False
    latency_frames: int = 0
    rendered_camera: bool = False
    supersampling: int = 2
    supersampling_region: str = "image"
    renderer: str = "vtk"  # the engine used: "vtk" or "gl"
    shading: str = "lit"
    antialiasing: str = "supersampling"
    plant: str = "kinematic"
    friction: bool = True
    observed_legs: tuple[int, ...] = ()  # 0-based; () = every leg

    @property
    def camera_model(self) -> str:
        """ "pinhole", or "unified" for an omnidirectional camera (robots.camera)."""
        return "unified" if isinstance(self.camera, UnifiedCamera) else "pinhole"

    @property
    def observed(self) -> np.ndarray:
        """(legs,) booleans: the legs the law observes."""
        mask = np.zeros(self.model.leg_count, dtype=bool)
        mask[list(self.observed_legs) or slice(None)] = True
        return mask

    @property
    def gain_law(self) -> AdaptiveGain:
        """The controller's gain: constant λ, or λ(‖e‖) when adaptive."""
        if self.adaptive_gain:
            return AdaptiveGain(*self.adaptive_gain)
        return AdaptiveGain.constant(self.gain)

    def with_estimates(
        self, model: ParallelRobotModel | None = None, camera: PinholeCamera | None = None
    ) -> ServoSetup:
        """The same set-up with other estimated geometry."""
        return dc.replace(
            self,
            estimated_model=model or self.estimated_model,
            estimated_camera=camera or self.estimated_camera,
        )

    @property
    def samples(self) -> tuple[int, ...]:
        """() for one loop; (count,) for a batch of loops (:func:`stacked_setup`)."""
        return self.start.shape[:-1]


def stacked_setup(setups: list[ServoSetup]) -> ServoSetup:
    """One set-up for a batch of independent loops (analysis.simulation.simulate_batch):
    setups[0] with the starts, noise seeds, estimated models (ParallelRobotModel.stacked) and
    estimated cameras (CameraStack) of all of them stacked along a leading sample axis.

    The set-ups must share everything else: the same true model and camera objects (set-ups
    made from one with ``dc.replace`` or ``with_estimates``), robot, law, gain and options, and
    the camera must be the analytic one (continuous or sampled).
    """
    reference = setups[0]
    if reference.rendered_camera:
        raise ScenarioError("a rendered camera does not run in batches (images, one per loop)")
    if reference.plant == "dynamic":
        raise ScenarioError("the dynamic plant does not run in batches (one MultibodyPlant each)")
    shared = ("robot", "law", "goal", "gain", "joint_sensors", "adaptive_gain", "limb_noise_deg")
    shared += ("frame_rate_hz", "sampled_camera", "latency_frames", "observed_legs")
    for setup in setups[1:]:
        different = [
            name
            for name in ("model", "camera")
            if getattr(setup, name) is not getattr(reference, name)
        ] + [
            name
            for name in shared
            if not np.array_equal(getattr(setup, name), getattr(reference, name))
        ]
        if different:
            raise ScenarioError(f"a batch's set-ups differ in {', '.join(different)}")
    return dc.replace(
        reference,
        estimated_model=ParallelRobotModel.stacked([s.estimated_model for s in setups]),
        estimated_camera=CameraStack.stacked([s.estimated_camera for s in setups]),
        start=np.stack([s.start for s in setups]),
        noise_seed=np.array([s.noise_seed for s in setups]),
    )


def check_rendered_omni(
    joint_sensors: bool,
    supersampling_region: str | None,
    shading: str = "lit",
    antialiasing: str = "supersampling",
) -> None:
    """What a rendered omnidirectional camera cannot do, refused in one line."""
    if antialiasing != "supersampling":
        raise ScenarioError(
            f"antialiasing {antialiasing!r} applies to a pinhole camera: an omnidirectional "
            "camera's cube of views is supersampled"
        )
    if shading != "lit":
        raise ScenarioError(
            f"shading {shading!r} applies to a pinhole camera: an omnidirectional camera's "
            "cube of views is lit"
        )
    if supersampling_region == "target":
        raise ScenarioError(
            "supersampling region 'target' applies to a pinhole camera: an omnidirectional "
            "camera's cube of views is supersampled whole ('image')"
        )
    if not joint_sensors:
        raise ScenarioError(
            "a rendered omnidirectional camera predicts the limbs from the joint sensors: "
            "run it with them"
        )


def _pose_vector(values, fallback, dof: int, what: str) -> np.ndarray:
    values = fallback if values is None or len(values) == 0 else values
    x = np.asarray(values, dtype=float)
    if x.shape != (dof,) or not np.all(np.isfinite(x)):
        names = ",".join(COORDINATE_NAMES[dof])
        raise ScenarioError(
            f"{what}: expected {dof} finite numbers {names} (m, rad), got {list(values)}"
        )
    return x


def check_pose(setup: ServoSetup, x: np.ndarray, what: str) -> None:
    """Reachable, regular, every leg in the image with two limbs: else a clear error."""
    setup.model.check_reachable(x, what)
    setup.model.check_regular(x, what)
    try:
        analytic_image_limbs(setup.model, setup.camera, x)
    except ValueError as error:
        raise ScenarioError(f"{what} {x.tolist()}: {error}") from None
    if setup.law == "pose" and not analytic_target_visibility(setup.model, setup.camera, x):
        raise ScenarioError(f"{what} {x.tolist()}: the target's dots leave the camera image")
    # The observed legs: the others are not read (their directions come from the pose the
    # observed ones give, ParallelRobotModel.legs_from_joints).
    seen = analytic_leg_visibility(setup.model, setup.camera, x) | ~setup.observed
    if not np.all(seen):
        legs = ", ".join(str(i + 1) for i in np.flatnonzero(~seen))
        raise ScenarioError(f"{what} {x.tolist()}: leg(s) {legs} leave the camera image")


def _require_number(
    value,
    name: str,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
) -> None:
    """A finite real number, > ``above`` or ≥ ``at_least``, ≤ ``at_most``: else a ScenarioError
    naming it."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    bound, ok = "", True
    if above is not None:
        bound, ok = f" > {above:g}", number > above
    elif at_least is not None:
        bound, ok = f" ≥ {at_least:g}", number >= at_least
    if at_most is not None:
        bound, ok = f"{bound} and ≤ {at_most:g}", ok and number <= at_most
    if isinstance(value, bool) or not (np.isfinite(number) and ok):
        raise ScenarioError(f"{name}: expected a finite number{bound}, got {value!r}")


def _structure(d: RobotDescription) -> dict:
    """What an estimated robot file must share with the true one: the kinematic structure."""
    return {
        "nacelle": d.nacelle.kind,
        "legs": len(d.legs),
        "actuators": [leg.actuator.kind for leg in d.legs],
        "second actuators": [leg.second_actuator is not None for leg in d.legs],
        "camera model": d.camera.model,
    }


def check_estimates(true: RobotDescription, estimated: RobotDescription, path: str) -> None:
    """Refuse estimates of another structure (the controller's blocks would not fit the plant's);
    warn when they bear another robot's name (another robot's geometry, same structure)."""
    mine, theirs = _structure(true), _structure(estimated)
    for what in mine:
        if mine[what] != theirs[what]:
            raise ScenarioError(
                f"estimates {path}: {what} {theirs[what]} where the {true.name} has "
                f"{mine[what]}; the estimates must describe the same robot"
            )
    if estimated.name != true.name:
        warnings.warn(
            f"estimates {path} name the robot {estimated.name!r}, not {true.name!r}: another "
            "robot's geometry with the same structure",
            stacklevel=2,
        )


def make_setup(scenario: Scenario) -> ServoSetup:
    """Load the robot files of a scenario and check its poses."""
    if scenario.law not in LAWS:
        raise ScenarioError(f"unknown law {scenario.law!r}; available: {', '.join(LAWS)}")
    _require_number(scenario.gain, "gain", above=0.0, at_most=MAX_GAIN)
    if scenario.duration is not None:
        _require_number(scenario.duration, "duration", above=0.0)
    if scenario.tolerance is not None:
        _require_number(scenario.tolerance, "tolerance", above=0.0)
    if scenario.feature_tolerance is not None:
        _require_number(scenario.feature_tolerance, "feature_tolerance", above=0.0)
    _require_number(scenario.limb_noise_deg, "limb_noise_deg", at_least=0.0)
    if scenario.max_wall_time_s is not None:
        _require_number(scenario.max_wall_time_s, "max_wall_time_s", above=0.0)
    if not (isinstance(scenario.noise_seed, int | np.integer) and scenario.noise_seed >= 0):
        raise ScenarioError(f"noise_seed: expected an integer ≥ 0, got {scenario.noise_seed!r}")
    if scenario.adaptive_gain and (
        len(scenario.adaptive_gain) != 3
        or not np.all(np.isfinite(scenario.adaptive_gain))
        or min(scenario.adaptive_gain) < 0.0
        or max(scenario.adaptive_gain[:2]) > MAX_GAIN
        or not min(scenario.adaptive_gain[:2]) > 0.0
    ):
        raise ScenarioError(
            f"adaptive_gain: expected [λ0, λ∞, k], finite, with gains in (0, {MAX_GAIN:g}] and "
            f"k ≥ 0, got "
            f"{scenario.adaptive_gain}"
        )
    if scenario.camera not in CAMERAS:
        raise ScenarioError(f"unknown camera {scenario.camera!r}; available: {', '.join(CAMERAS)}")
    rendered = scenario.camera == "rendered"
    if rendered and scenario.limb_noise_deg > 0.0:
        raise ScenarioError(
            "limb_noise_deg applies to the analytic camera: a rendered camera's noise comes "
            "from its pixels"
        )
    if not (
        isinstance(scenario.supersampling, int) and 1 <= scenario.supersampling <= MAX_SUPERSAMPLING
    ):
        raise ScenarioError(
            f"supersampling: expected an integer from 1 to {MAX_SUPERSAMPLING}, got "
            f"{scenario.supersampling!r}"
        )
    try:
        if scenario.supersampling_region is not None:
            check_supersampling_region(scenario.supersampling_region)
        check_shading(scenario.shading)
        check_antialiasing(scenario.antialiasing)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    renderer = "vtk"
    if rendered or scenario.renderer not in ("auto", "vtk"):
        try:
            renderer = resolve_render_engine(scenario.renderer)
        except ValueError as error:
            raise ScenarioError(str(error)) from None
    if scenario.plant not in PLANTS:
        raise ScenarioError(f"unknown plant {scenario.plant!r}; available: {', '.join(PLANTS)}")
    if not (isinstance(scenario.latency_frames, int) and scenario.latency_frames >= 0):
        raise ScenarioError(
            f"latency_frames: expected an integer ≥ 0, got {scenario.latency_frames!r}"
        )
    description = load_robot_description(scenario.robot)
    frame_rate = (
        description.camera.frame_rate_hz
        if scenario.frame_rate_hz is None
        else float(scenario.frame_rate_hz)
    )
    _require_number(frame_rate, "frame_rate_hz", above=0.0)
    rigid = description.nacelle.kind == "rigid"
    if not scenario.joint_sensors and scenario.law != "pose" and rigid:
        raise ScenarioError(
            f"the {scenario.law} law needs the joint sensors on the {description.name}: the "
            "leg lengths (rigid 6-DOF nacelle, as in the thesis's Gough-Stewart loop, §4.1)"
        )
    observed_legs = _observed_legs(scenario, description)
    estimated = description
    if scenario.estimated_robot:
        estimated = load_robot_description(scenario.estimated_robot)
        check_estimates(description, estimated, scenario.estimated_robot)
    dof = ParallelRobotModel(description).dof
    region = scenario.supersampling_region
    pinhole = description.camera.model == "pinhole"
    if rendered and not pinhole:
        check_rendered_omni(scenario.joint_sensors, region, scenario.shading, scenario.antialiasing)
    if region is None:
        region = "target" if pinhole and scenario.law == "pose" else "image"
    if rendered and pinhole and scenario.antialiasing == "multisampling":
        try:
            check_multisampling(scenario.supersampling, region, scenario.shading, renderer)
        except ValueError as error:
            raise ScenarioError(str(error)) from None
    if scenario.plant == "dynamic" and description.dynamics is None:
        raise ScenarioError(
            f"the {description.name} robot file has no 'dynamics' section: it runs with the "
            "kinematic plant only"
        )
    default_start, default_goal = description.start, description.goal
    if scenario.trial:
        if scenario.trial not in description.trials:
            raise ScenarioError(
                f"unknown trial {scenario.trial!r} of the {description.name}; available: "
                f"{', '.join(description.trials) or 'none'}"
            )
        trial = description.trials[scenario.trial]
        default_start, default_goal = trial.start, trial.goal
    setup = ServoSetup(
        robot=description.name,
        law=scenario.law,
        model=ParallelRobotModel(description),
        camera=camera_from_description(description.camera),
        estimated_model=ParallelRobotModel(estimated),
        estimated_camera=camera_from_description(estimated.camera),
        goal=_pose_vector(scenario.goal, default_goal, dof, "goal"),
        start=_pose_vector(scenario.start, default_start, dof, "start"),
        gain=float(scenario.gain),
        joint_sensors=scenario.joint_sensors,
        adaptive_gain=tuple(float(v) for v in scenario.adaptive_gain),
        limb_noise_deg=float(scenario.limb_noise_deg),
        noise_seed=int(scenario.noise_seed),
        frame_rate_hz=frame_rate,
        sampled_camera=bool(scenario.sampled_camera),
        latency_frames=int(scenario.latency_frames),
        rendered_camera=rendered,
        supersampling=scenario.supersampling,
        supersampling_region=region,
        renderer=renderer,
        shading=scenario.shading,
        antialiasing=scenario.antialiasing,
        plant=scenario.plant,
        friction=bool(scenario.friction),
        observed_legs=observed_legs,
    )
    check_pose(setup, setup.goal, "goal")
    check_pose(setup, setup.start, "start")
    if rendered and setup.law == "pose":
        check_target_resolved(setup)
    return setup


def check_target_resolved(setup: ServoSetup) -> None:
    """The rendered pose law's target large enough, at the goal where it is taught, for the
    dot detection to locate its dots (as the estimation predicts them): else a clear error,
    before anything is rendered."""
    model, camera = setup.estimated_model, setup.estimated_camera
    R_CP, p_CP = analytic_target_pose(model, camera, setup.goal)
    size = predicted_dot_radius_px(
        camera.K, R_CP, p_CP, model.target_points_P, model.target_dot_radius, camera.xi
    )
    smallest = DEFAULT_DOT_PARAMETERS.min_radius_px
    if size < smallest:
        raise ScenarioError(
            f"{setup.robot}: the target's dots are {size:.2g} px in radius in the goal image, "
            f"under the {smallest:g} px the dot detection locates: the pose law cannot run on "
            "the rendered camera"
        )


def _observed_legs(scenario: Scenario, description: RobotDescription) -> tuple[int, ...]:
    """The observed legs, 0-based ((): every leg), from the scenario's 1-based numbers."""
    if not scenario.legs:
        return ()
    count = len(description.legs)
    legs = list(scenario.legs)
    if not all(isinstance(i, int | np.integer) and 1 <= i <= count for i in legs) or len(
        set(legs)
    ) != len(legs):
        raise ScenarioError(
            f"legs: expected distinct leg numbers from 1 to {count} (the {description.name}'s), "
            f"got {legs}"
        )
    if scenario.law == "pose":
        raise ScenarioError("legs: the pose law observes the target, not the legs")
    if not scenario.joint_sensors:
        raise ScenarioError(
            "legs: vision alone fits the configuration to every leg's limbs (4.26); a partial "
            "leg set needs the joint sensors"
        )
    if len(legs) == count:
        return ()
    return tuple(sorted(int(i) - 1 for i in legs))


def convergence_tolerance(scenario: Scenario) -> float:
    """The scenario's tolerance, or the default of its camera (1e-6 analytic, 2e-3 rendered)."""
    if scenario.tolerance is not None:
        return scenario.tolerance
    return RENDERED_TOLERANCE if scenario.camera == "rendered" else DEFAULT_TOLERANCE


def default_duration(scenario: Scenario) -> float:
    """The scenario's duration, or 15/λ (15/λ∞ for an adaptive gain)."""
    if scenario.duration is not None:
        return scenario.duration
    slowest = scenario.adaptive_gain[1] if scenario.adaptive_gain else scenario.gain
    return 15.0 / slowest
