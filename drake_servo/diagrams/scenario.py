"""Scenarios: what a user sets up (typed, nested config sections read from YAML with Drake's
``yaml_load_typed``, as Drake's own configs), and :func:`resolve`, the one way to turn one into
the :class:`ServoSetup` the builders consume.

A scenario file holds any of the sections; what it leaves out keeps its default::

    robot: par4
    law: {name: pose, gain: 2.0}
    camera: !RenderedCameraConfig {supersampling: 3}
    plant: !DynamicPlantConfig {friction: false}
    run: {duration: 4.0}
"""

# No `from __future__ import annotations`: Drake's YAML reader and writer read the config
# sections' field types from their dataclass fields, which must hold types, not strings.

import copy
import dataclasses as dc
import difflib
import re
import warnings
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from drake_servo.errors import ScenarioError
from drake_servo.features.laws import Law
from drake_servo.features.target_detection import DEFAULT_DOT_PARAMETERS, predicted_dot_radius_px
from drake_servo.features.tasks import AdaptiveGain
from drake_servo.math.pose import COORDINATE_NAMES
from drake_servo.rendering.engines import check_render_engine, resolve_render_engine
from drake_servo.rendering.scene import check_shading
from drake_servo.robots.camera import (
    CameraStack,
    PinholeCamera,
    UnifiedCamera,
    camera_from_description,
)
from drake_servo.robots.description import (
    RobotDescription,
    data_folder,
    load_robot_description,
    shipped_file,
)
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
from drake_servo.validation import checked_number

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
# The limb noise's amplitude is at most this, degrees.
MAX_NOISE_DEG = 90.0
# Frame rates and latencies above these are refused.
MAX_FRAME_RATE_HZ = 1e4
MAX_LATENCY_FRAMES = 1000


def _checked(section: str, error: ValueError) -> ScenarioError:
    """A component's check (a ValueError) as the scenario section's one-line error."""
    return ScenarioError(f"{section}: {error}")


@dc.dataclass
class LawConfig:
    """The control law (section ``law``).

    Args:
        name: "limbs", the leg-limb servo (3.70–3.74); "directions", the leg-direction servo
            (3.56–3.60); "pose", the 3D pose servo of the target (2.24) (features.laws.Law).
        gain: λ, 1/s.
        adaptive_gain: [λ0, λ∞, k] for λ(‖e‖) = λ∞ + (λ0 − λ∞) exp(−k‖e‖) instead of λ; empty:
            the constant gain.
        legs: the legs the leg laws observe, numbered from 1 as in the robot file (the hidden
            robot's "actuators": Briot, Martinet, Rosenzveig, IEEE T-RO 31(6), 2015); empty:
            every leg. The controller and the estimation read the observed legs only: the other
            legs' directions come from the nacelle pose the observed ones give with the joint
            sensors (ParallelRobotModel.legs_from_joints).
        joint_sensors: whether the controller and IK use the joint sensors; without them the pose
            law evaluates D_inv from the measured pose (2.43) and the leg laws from the
            configuration fitted to the limbs (4.26) (translating and 4-DOF nacelles).
    """

    name: str = "limbs"
    gain: float = 1.0
    adaptive_gain: list[float] = dc.field(default_factory=list)
    legs: list[int] = dc.field(default_factory=list)
    joint_sensors: bool = True

    def check(self) -> None:
        law = Law.named(self.name, "law.name")
        checked_number(self.gain, "law.gain", above=0.0, at_most=MAX_GAIN, error=ScenarioError)
        if self.adaptive_gain and not (
            len(self.adaptive_gain) == 3
            and all(isinstance(v, int | float) for v in self.adaptive_gain)
            and np.all(np.isfinite(self.adaptive_gain))
            and min(self.adaptive_gain) >= 0.0
            and max(self.adaptive_gain[:2]) <= MAX_GAIN
            and min(self.adaptive_gain[:2]) > 0.0
        ):
            raise ScenarioError(
                f"law.adaptive_gain: expected [λ0, λ∞, k], finite, with gains in "
                f"(0, {MAX_GAIN:g}] and k ≥ 0, got {self.adaptive_gain}"
            )
        if self.legs:
            if not law.observes_legs:
                raise ScenarioError("law.legs: the pose law observes the target, not the legs")
            if not self.joint_sensors:
                raise ScenarioError(
                    "law.legs: vision alone fits the configuration to every leg's limbs (4.26); "
                    "a partial leg set needs the joint sensors"
                )

    @property
    def gain_law(self) -> AdaptiveGain:
        """The controller's gain: constant λ, or λ(‖e‖) when adaptive."""
        if self.adaptive_gain:
            return AdaptiveGain(*(float(v) for v in self.adaptive_gain))
        return AdaptiveGain.constant(float(self.gain))


@dc.dataclass
class AnalyticCameraConfig:
    """The exact projection of the leg cylinders (differentiable: the loop can be linearized).

    Args:
        sampled: hold the features between frames (a sampled camera) even without noise.
    """

    sampled: bool = False

    def check(self) -> None:
        pass


@dc.dataclass
class RenderedCameraConfig:
    """Images rendered by Drake from which OpenCV measures the limbs and, for the pose law, the
    target's pose, once per frame (diagrams.rendered; an omnidirectional camera's from a cube of
    perspective views). A rendered camera is sampled at the frame rate.

    Args:
        supersampling: subpixels per pixel side: each pixel is the mean of s × s rendered
            samples (area integration, as a real sensor; 1 = point sampling, whose staircase
            edges double the PnP errors; the cost grows as s²).
        supersampling_region: where the supersampling applies: "image", the whole image, or
            "target", the target's window only, where the pose law's PnP reads (the rest at
            point sampling); None: where the law measures, the target's window for the pose
            law with a pinhole camera, the whole image otherwise (an omnidirectional camera's
            cube of views is supersampled whole).
        renderer: "auto" (GL where an X display is available, else VTK), "vtk"
            (RenderEngineVtk, no display needed) or "gl" (RenderEngineGl, faster; needs an X
            display, e.g. Xvfb).
        shading: a pinhole camera's shading: "lit", the engine's colour image (diffuse surfaces
            under its lights), or "unlit", each surface its diffuse colour (from the engine's
            label image: the same silhouettes, rendered several times faster).
        antialiasing: how a pinhole camera's supersampled image is anti-aliased:
            "supersampling", every subsample shaded and each pixel their mean; or
            "multisampling", each pixel shaded once, at its centre, and its subsamples giving
            each surface's coverage, as a GPU's MSAA (lit, over the whole image;
            systems.rendered_camera.multisampled_pixels).
    """

    supersampling: int = 2
    supersampling_region: str | None = None
    renderer: str = "auto"
    shading: str = "lit"
    antialiasing: str = "supersampling"

    def check(self) -> None:
        checked_number(
            self.supersampling,
            "camera.supersampling",
            kind=int,
            at_least=1,
            at_most=MAX_SUPERSAMPLING,
            error=ScenarioError,
        )
        for name, check in (
            ("supersampling_region", check_supersampling_region),
            ("shading", check_shading),
            ("antialiasing", check_antialiasing),
            ("renderer", check_render_engine),
        ):
            value = getattr(self, name)
            if value is None and name == "supersampling_region":
                continue
            try:
                check(value)
            except ValueError as error:
                raise _checked(f"camera.{name}", error) from None


@dc.dataclass
class KinematicPlantConfig:
    """Joints that follow their velocity set-points exactly (systems.plant.KinematicPlant)."""

    def check(self) -> None:
        pass


@dc.dataclass
class DynamicPlantConfig:
    """The robot file's MultibodyPlant behind the joints' velocity loops
    (dynamics.plant.DynamicPlant; the file's ``dynamics`` section).

    Args:
        friction: the joint friction of the robot file (``dynamics.friction``); False: none.
    """

    friction: bool = True

    def check(self) -> None:
        pass


@dc.dataclass
class NoiseConfig:
    """Image noise of the analytic camera (section ``noise``).

    Args:
        limb_noise_deg: each limb rotated by a random angle of this amplitude, degrees, once per
            camera frame (the thesis's simulations: 0.2, §4.3.3).
        seed: seed of the limb noise.
    """

    limb_noise_deg: float = 0.0
    seed: int = 0

    def check(self) -> None:
        checked_number(
            self.limb_noise_deg,
            "noise.limb_noise_deg",
            at_least=0.0,
            at_most=MAX_NOISE_DEG,
            error=ScenarioError,
        )
        checked_number(self.seed, "noise.seed", kind=int, at_least=0, error=ScenarioError)


@dc.dataclass
class SamplingConfig:
    """The camera's frames (section ``sampling``).

    Args:
        frame_rate_hz: frames per second: the noise changes once per frame, a sampled or
            rendered camera delivers one frame per period; None: the robot file's.
        latency_frames: delay of the features, in frames, for a sampled or rendered camera.
    """

    frame_rate_hz: float | None = None
    latency_frames: int = 0

    def check(self) -> None:
        if self.frame_rate_hz is not None:
            checked_number(
                self.frame_rate_hz,
                "sampling.frame_rate_hz",
                above=0.0,
                at_most=MAX_FRAME_RATE_HZ,
                error=ScenarioError,
            )
        checked_number(
            self.latency_frames,
            "sampling.latency_frames",
            kind=int,
            at_least=0,
            at_most=MAX_LATENCY_FRAMES,
            error=ScenarioError,
        )


@dc.dataclass(eq=False)
class RunConfig:
    """How long and how precisely a run goes (section ``run``).

    Args:
        duration: simulated time, s; None means 15/λ (error down by e⁻¹⁵; 15/λ∞ for an
            adaptive gain).
        tolerance: convergence tolerance on the final pose error (m and rad); None: 1e-6
            (DEFAULT_TOLERANCE) with the analytic camera, 2e-3 (RENDERED_TOLERANCE) with a
            rendered one.
        feature_tolerance: the observed features have reached their goal when ‖e‖ is below it
            (a run's "wrong pose" outcome, analysis.simulation.outcome); None: the tolerance.
        max_wall_time_s: stop the run (a failure, with that reason) after this much wall time;
            None: no limit.
        simulator: Drake's integrator settings. The default (5th-order Runge–Kutta, accuracy
            1e-8, steps of at most 0.1 s) reaches the 1e-6 tolerance; signals are logged at
            every step.
    """

    duration: float | None = None
    tolerance: float | None = None
    feature_tolerance: float | None = None
    max_wall_time_s: float | None = None
    simulator: SimulatorConfig = dc.field(
        default_factory=lambda: SimulatorConfig(
            integration_scheme="runge_kutta5", accuracy=1e-8, max_step_size=0.1
        )
    )

    def __eq__(self, other: object) -> bool:
        """Field by field; the simulator's settings by their values (Drake's SimulatorConfig
        compares by identity)."""
        if not isinstance(other, RunConfig):
            return NotImplemented
        return all(
            getattr(self, f.name) == getattr(other, f.name)
            for f in dc.fields(self)
            if f.name != "simulator"
        ) and yaml_dump_typed(self.simulator) == yaml_dump_typed(other.simulator)

    def check(self) -> None:
        for name in ("duration", "tolerance", "feature_tolerance", "max_wall_time_s"):
            value = getattr(self, name)
            if value is not None:
                checked_number(value, f"run.{name}", above=0.0, error=ScenarioError)


@dc.dataclass
class Scenario:
    """A closed-loop servo run: the robot, its poses, and one section per part of the loop.

    Args:
        robot: a shipped robot name (``drake-servo robots``) or the path of a robot file.
        estimated_robot: robot file with the geometry the controller and IK believe in (their
            "hats"); empty: the true geometry.
        trial: a trial of the robot file (its ``trials``): its start and goal replace the file's
            defaults (an explicit start or goal still wins); empty: none.
        start: start pose in the robot's coordinates (6 DOF: x, y, z, roll, pitch, yaw; 4 DOF:
            x, y, z, θ; 3 DOF: x, y, z; m and rad); empty: the robot file's (or the trial's).
        goal: goal pose, same form; empty: the robot file's (or the trial's).
        law, camera, plant, noise, sampling, run: the sections (their classes' docstrings).
    """

    robot: str = "gough-stewart"
    estimated_robot: str = ""
    trial: str = ""
    start: list[float] = dc.field(default_factory=list)
    goal: list[float] = dc.field(default_factory=list)
    law: LawConfig = dc.field(default_factory=LawConfig)
    camera: AnalyticCameraConfig | RenderedCameraConfig = dc.field(
        default_factory=AnalyticCameraConfig
    )
    plant: KinematicPlantConfig | DynamicPlantConfig = dc.field(
        default_factory=KinematicPlantConfig
    )
    noise: NoiseConfig = dc.field(default_factory=NoiseConfig)
    sampling: SamplingConfig = dc.field(default_factory=SamplingConfig)
    run: RunConfig = dc.field(default_factory=RunConfig)

    @property
    def rendered(self) -> bool:
        return isinstance(self.camera, RenderedCameraConfig)

    @property
    def dynamic(self) -> bool:
        return isinstance(self.plant, DynamicPlantConfig)

    @property
    def sampled(self) -> bool:
        """Features held between frames: a rendered camera, a sampled analytic one, or noise
        (drawn once per frame)."""
        return self.rendered or self.camera.sampled or self.noise.limb_noise_deg > 0.0

    def check(self) -> None:
        """Each section's own check, then what the sections ask of each other (one line each).
        The robot files are checked by :func:`resolve`."""
        for name in ("robot", "estimated_robot", "trial"):
            if not isinstance(getattr(self, name), str):
                raise ScenarioError(f"{name}: expected a string, got {getattr(self, name)!r}")
        for section in (self.law, self.camera, self.plant, self.noise, self.sampling, self.run):
            section.check()
        if self.rendered and self.noise.limb_noise_deg > 0.0:
            raise ScenarioError(
                "noise.limb_noise_deg applies to the analytic camera: a rendered camera's noise "
                "comes from its pixels"
            )
        if self.sampling.latency_frames and not self.sampled:
            raise ScenarioError(
                "sampling.latency_frames applies to a sampled camera (camera.sampled, or noise) "
                "or a rendered one"
            )

    @property
    def duration(self) -> float:
        """The run's duration, or 15/λ (15/λ∞ for an adaptive gain)."""
        if self.run.duration is not None:
            return float(self.run.duration)
        law = self.law
        slowest = law.adaptive_gain[1] if law.adaptive_gain else law.gain
        return 15.0 / slowest

    @property
    def tolerance(self) -> float:
        """The run's tolerance, or the default of its camera (1e-6 analytic, 2e-3 rendered)."""
        if self.run.tolerance is not None:
            return float(self.run.tolerance)
        return RENDERED_TOLERANCE if self.rendered else DEFAULT_TOLERANCE

    def updated(self, changes: dict[str, object]) -> "Scenario":
        """A copy with fields changed by dotted path, e.g. ``{"law.gain": 2.0, "start": [...],
        "camera": RenderedCameraConfig()}`` (unchecked: :func:`resolve` checks)."""
        scenario = copy.deepcopy(self)
        for path, value in changes.items():
            *sections, field = path.split(".")
            owner = scenario
            for name in sections:
                owner = _field(owner, name, path)
            _field(owner, field, path)
            setattr(owner, field, copy.deepcopy(value))
        return scenario


# The kinds of the union sections, by the names the command line gives them.
CAMERAS = {"analytic": AnalyticCameraConfig, "rendered": RenderedCameraConfig}
PLANTS = {"kinematic": KinematicPlantConfig, "dynamic": DynamicPlantConfig}


def _field(owner: object, name: str, path: str):
    """``owner.name``, or a ScenarioError naming the nearest field."""
    names = [f.name for f in dc.fields(owner)] if dc.is_dataclass(owner) else []
    if name not in names:
        raise ScenarioError(f"{path}: unknown field {name!r}{_nearest(name, names)}")
    return getattr(owner, name)


def _nearest(name: str, names: list[str]) -> str:
    close = difflib.get_close_matches(name, names, n=1)
    return f" (did you mean {close[0]!r}?)" if close else f"; fields: {', '.join(names)}"


# What Drake's yaml_load_typed says of a field that is not in the schema.
_UNKNOWN_FIELDS = re.compile(r"The fields \[([^\]]*)\] were unknown to the schema")


def available_scenarios() -> list[str]:
    """Names of the shipped example scenarios (``--scenario NAME``): the repository's
    scenarios/, installed as the data package ``drake_servo.scenario_files``."""
    return sorted(p.stem for p in data_folder("scenarios").glob("*.yaml"))


def scenario_file_path(name_or_path: str | Path) -> Path:
    """A scenario file: a path, or the name of a shipped example."""
    return shipped_file(name_or_path, data_folder("scenarios"), "scenario", ScenarioError)


def load_scenario(path: str | Path | None = None, *, data: str | None = None) -> "Scenario":
    """A scenario from a YAML file (or text), read with Drake's ``yaml_load_typed``: what it
    leaves out keeps its default; a misspelt field names its section and the nearest valid
    field; the result is checked (:meth:`Scenario.check`)."""
    if path is not None:
        path = scenario_file_path(path)
    where = str(path) if path is not None else "scenario"
    try:
        text = path.read_text(encoding="utf-8") if path is not None else data or ""
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f"{where}: cannot read it ({error})") from None
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text or "{}", defaults=Scenario())
    except Exception as error:  # Drake's reader raises RuntimeError, ValueError, TypeError, ...
        raise ScenarioError(f"{where}: {_yaml_error(text, str(error))}") from None
    try:
        scenario.check()
    except ScenarioError as error:
        raise ScenarioError(f"{where}: {error}") from None
    return scenario


def _yaml_error(text: str, message: str) -> str:
    """Drake's YAML error in one line, with the field it is about: an unknown field with its
    section and the nearest valid field."""
    unknown = _UNKNOWN_FIELDS.search(message)
    message = " ".join(message.split())
    if unknown:
        name = unknown.group(1).strip().strip("'\"").split("'")[0]
        section = _section_of(text, name)
        owner = _SECTIONS.get(section, Scenario)
        names = [f.name for f in dc.fields(owner)]
        where = f"{section}.{name}" if section else name
        return f"{where}: unknown field{_nearest(name, names)}"
    field = _failing_field(text)
    return f"{field}: {message}" if field else message


def _failing_field(text: str) -> str:
    """The first field (``section`` or ``section.field``) that Drake's reader refuses when the
    document's entries are read one at a time; "" when none alone fails."""
    try:
        document = yaml.compose(text)
    except yaml.YAMLError:
        return ""
    if not isinstance(document, yaml.MappingNode):
        return ""

    def fails(entries: list) -> bool:
        node = yaml.MappingNode("tag:yaml.org,2002:map", entries)
        try:
            yaml_load_typed(schema=Scenario, data=yaml.serialize(node), defaults=Scenario())
        except Exception:
            return True
        return False

    for key, value in document.value:
        if not fails([(key, value)]):
            continue
        if isinstance(value, yaml.MappingNode):
            for inner_key, inner_value in value.value:
                inner = yaml.MappingNode(value.tag, [(inner_key, inner_value)])
                if fails([(key, inner)]):
                    return f"{key.value}.{inner_key.value}"
        return str(key.value)
    return ""


# The section classes whose fields a misspelt key is compared with.
_SECTIONS = {
    "law": LawConfig,
    "noise": NoiseConfig,
    "sampling": SamplingConfig,
    "run": RunConfig,
    "camera": RenderedCameraConfig,
    "plant": DynamicPlantConfig,
}


def _section_of(text: str, name: str) -> str:
    """The top-level section whose mapping holds the key ``name`` in YAML ``text`` ("" for
    the top level), read from the document's structure."""
    try:
        document = yaml.compose(text)
    except yaml.YAMLError:
        return ""
    if not isinstance(document, yaml.MappingNode):
        return ""
    for key, value in document.value:
        if key.value == name:
            return ""
        if isinstance(value, yaml.MappingNode) and any(k.value == name for k, _ in value.value):
            return key.value
    return ""


def scenario_yaml(scenario: Scenario) -> str:
    """The scenario as YAML (Drake's ``yaml_dump_typed``, every field written): what
    :func:`load_scenario` reads back, so a run can be repeated from its ``--json`` output."""
    return yaml_dump_typed(scenario)


@dc.dataclass(frozen=True)
class _Geometry:
    """The robot files of a scenario, loaded: TRUE geometry for the plant and the camera,
    ESTIMATED geometry (hats) for the extraction, estimation, controller and IK blocks."""

    description: RobotDescription
    model: ParallelRobotModel
    camera: PinholeCamera
    estimated_model: ParallelRobotModel
    estimated_camera: PinholeCamera


@dc.dataclass(frozen=True)
class ServoSetup:
    """A scenario resolved into models (:func:`resolve`, the only way to make one; its
    ``with_…`` methods re-resolve): TRUE geometry for the plant and the camera, ESTIMATED
    geometry (hats) for the extraction, estimation, controller and IK blocks, the poses and
    the values the scenario left to the robot file or to the law."""

    scenario: Scenario
    robot: str  # the robot file's name
    law: Law
    model: ParallelRobotModel
    camera: PinholeCamera
    estimated_model: ParallelRobotModel
    estimated_camera: PinholeCamera
    goal: np.ndarray
    start: np.ndarray
    frame_rate_hz: float
    renderer: str  # the engine a rendered camera uses: "vtk" or "gl"
    supersampling_region: str  # "image" or "target"
    observed_legs: tuple[int, ...] = ()  # 0-based; () = every leg
    _description: RobotDescription | None = dc.field(default=None, repr=False, compare=False)

    # The scenario's values, read where the builders need them.
    @property
    def gain(self) -> float:
        return float(self.scenario.law.gain)

    @property
    def adaptive_gain(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.scenario.law.adaptive_gain)

    @property
    def gain_law(self) -> AdaptiveGain:
        """The controller's gain: constant λ, or λ(‖e‖) when adaptive."""
        return self.scenario.law.gain_law

    @property
    def joint_sensors(self) -> bool:
        return bool(self.scenario.law.joint_sensors)

    @property
    def limb_noise_deg(self) -> float:
        return float(self.scenario.noise.limb_noise_deg)

    @property
    def noise_seed(self) -> int:
        return int(self.scenario.noise.seed)

    @property
    def sampled_camera(self) -> bool:
        """An analytic camera that holds its features between frames."""
        return not self.rendered_camera and bool(self.scenario.camera.sampled)

    @property
    def latency_frames(self) -> int:
        return int(self.scenario.sampling.latency_frames)

    @property
    def rendered_camera(self) -> bool:
        return self.scenario.rendered

    @property
    def _rendered(self) -> RenderedCameraConfig:
        camera = self.scenario.camera
        return camera if isinstance(camera, RenderedCameraConfig) else RenderedCameraConfig()

    @property
    def supersampling(self) -> int:
        return int(self._rendered.supersampling)

    @property
    def shading(self) -> str:
        return self._rendered.shading

    @property
    def antialiasing(self) -> str:
        return self._rendered.antialiasing

    @property
    def plant(self) -> str:
        """ "kinematic" or "dynamic"."""
        return "dynamic" if self.scenario.dynamic else "kinematic"

    @property
    def friction(self) -> bool:
        plant = self.scenario.plant
        return bool(plant.friction) if isinstance(plant, DynamicPlantConfig) else True

    @property
    def duration(self) -> float:
        return self.scenario.duration

    @property
    def tolerance(self) -> float:
        return self.scenario.tolerance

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
    def samples(self) -> tuple[int, ...]:
        """() for one loop; (count,) for a batch of loops (:class:`ServoBatch`)."""
        return self.start.shape[:-1]

    def _geometry(self) -> _Geometry:
        return _Geometry(
            self._description,
            self.model,
            self.camera,
            self.estimated_model,
            self.estimated_camera,
        )

    def updated(self, changes: dict[str, object]) -> "ServoSetup":
        """The set-up of this one's scenario with fields changed by dotted path
        (:meth:`Scenario.updated`), re-resolved with the same models and estimates."""
        return _resolve(self.scenario.updated(changes), self._geometry())

    def with_start(self, start) -> "ServoSetup":
        """The same set-up from another start (checked as :func:`resolve` checks it)."""
        return self.updated({"start": np.asarray(start, dtype=float).tolist()})

    def with_estimates(
        self, model: ParallelRobotModel | None = None, camera: PinholeCamera | None = None
    ) -> "ServoSetup":
        """The same set-up with other estimated geometry, of the same structure; what depends
        on the estimates is checked again (a rendered pose law's target in the goal image). The
        true poses are not: the estimates leave them as they were."""
        model, camera = model or self.estimated_model, camera or self.estimated_camera
        if (model.leg_count, model.dof) != (self.model.leg_count, self.model.dof):
            raise ScenarioError(
                f"estimates of {model.leg_count} legs and {model.dof} DOF for the {self.robot}'s "
                f"{self.model.leg_count} and {self.model.dof}: the estimates must describe the "
                "same robot"
            )
        setup = dc.replace(self, estimated_model=model, estimated_camera=camera)
        if setup.rendered_camera and setup.law is Law.POSE:
            check_target_resolved(setup)
        return setup

    def with_camera(
        self, camera: PinholeCamera, estimated: PinholeCamera | None = None
    ) -> "ServoSetup":
        """The same set-up seen by another true camera (and ``estimated``, by default the same
        camera), re-checked: the poses must stay in its image."""
        geometry = dc.replace(self._geometry(), camera=camera, estimated_camera=estimated or camera)
        return _resolve(self.scenario, geometry)

    def with_model(self, model: ParallelRobotModel) -> "ServoSetup":
        """The same set-up on another true model of the same robot (the plant's geometry or
        dynamics changed), re-checked."""
        return _resolve(self.scenario, dc.replace(self._geometry(), model=model))


@dc.dataclass(frozen=True)
class ServoBatch(ServoSetup):
    """A batch of independent loops (analysis.simulation.simulate_batch): one set-up's scenario
    and true geometry with the starts (samples, dof), noise seeds (samples,), estimated models
    (ParallelRobotModel.stacked) and estimated cameras (CameraStack) of every sample stacked
    along a leading axis."""

    estimated_model: ParallelRobotModel  # stacked
    estimated_camera: CameraStack
    start: np.ndarray  # (samples, dof)
    noise_seeds: np.ndarray = dc.field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def noise_seed(self) -> np.ndarray:  # type: ignore[override]
        return self.noise_seeds


def stacked_setup(setups: list[ServoSetup]) -> "ServoBatch":
    """One batch of the loops of ``setups``: they must share everything but their starts, noise
    seeds and estimates — the same true model and camera objects (set-ups made from one with
    its ``with_…`` methods or ``updated``), robot and options — and the camera must be the
    analytic one (continuous or sampled)."""
    reference = setups[0]
    if reference.rendered_camera:
        raise ScenarioError("a rendered camera does not run in batches (images, one per loop)")
    if reference.plant == "dynamic":
        raise ScenarioError("the dynamic plant does not run in batches (one MultibodyPlant each)")

    def shared(setup: ServoSetup) -> Scenario:
        return setup.scenario.updated({"start": [], "noise.seed": 0})

    for setup in setups[1:]:
        different = [
            name
            for name in ("model", "camera")
            if getattr(setup, name) is not getattr(reference, name)
        ]
        if shared(setup) != shared(reference):
            different.append("scenario")
        if not np.array_equal(setup.goal, reference.goal):
            different.append("goal")
        if different:
            raise ScenarioError(f"a batch's set-ups differ in {', '.join(different)}")
    fields = {f.name: getattr(reference, f.name) for f in dc.fields(ServoSetup)}
    return ServoBatch(
        **fields
        | {
            "estimated_model": ParallelRobotModel.stacked([s.estimated_model for s in setups]),
            "estimated_camera": CameraStack.stacked([s.estimated_camera for s in setups]),
            "start": np.stack([s.start for s in setups]),
        },
        noise_seeds=np.array([s.noise_seed for s in setups]),
    )


def check_rendered_omni(setup_scenario: Scenario) -> None:
    """What a rendered omnidirectional camera cannot do, refused in one line."""
    camera = setup_scenario.camera
    if camera.antialiasing != "supersampling":
        raise ScenarioError(
            f"camera.antialiasing {camera.antialiasing!r} applies to a pinhole camera: an "
            "omnidirectional camera's cube of views is supersampled"
        )
    if camera.shading != "lit":
        raise ScenarioError(
            f"camera.shading {camera.shading!r} applies to a pinhole camera: an omnidirectional "
            "camera's cube of views is lit"
        )
    if camera.supersampling_region == "target":
        raise ScenarioError(
            "camera.supersampling_region 'target' applies to a pinhole camera: an "
            "omnidirectional camera's cube of views is supersampled whole ('image')"
        )
    if not setup_scenario.law.joint_sensors:
        raise ScenarioError(
            "a rendered omnidirectional camera predicts the limbs from the joint sensors: "
            "run it with them"
        )


def _pose_vector(values, fallback, dof: int, what: str) -> np.ndarray:
    values = fallback if values is None or len(values) == 0 else values
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        x = np.full(0, np.nan)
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


def _load(scenario: Scenario) -> _Geometry:
    """The scenario's robot files, loaded and checked against each other."""
    description = load_robot_description(scenario.robot)
    estimated = description
    if scenario.estimated_robot:
        estimated = load_robot_description(scenario.estimated_robot)
        check_estimates(description, estimated, scenario.estimated_robot)
    return _Geometry(
        description,
        ParallelRobotModel(description),
        camera_from_description(description.camera),
        ParallelRobotModel(estimated),
        camera_from_description(estimated.camera),
    )


def resolve(scenario: Scenario) -> "ServoSetup":
    """The one way to make a set-up: the scenario checked (each section, then against its robot
    files), its robot files loaded, its poses checked (reachable, regular, observed legs in the
    image)."""
    scenario.check()
    return _resolve(scenario, _load(scenario))


def _resolve(scenario: Scenario, geometry: _Geometry) -> "ServoSetup":
    scenario = copy.deepcopy(scenario)  # the set-up's own: later changes to the argument leave it
    scenario.check()
    scenario.law.name = Law(scenario.law.name).value  # a plain string (a Law given is one too)
    description = geometry.description
    law = Law(scenario.law.name)
    rendered = scenario.rendered
    renderer = resolve_render_engine(scenario.camera.renderer) if rendered else "vtk"
    frame_rate = (
        description.camera.frame_rate_hz
        if scenario.sampling.frame_rate_hz is None
        else float(scenario.sampling.frame_rate_hz)
    )
    checked_number(frame_rate, "sampling.frame_rate_hz", above=0.0, error=ScenarioError)
    if not scenario.law.joint_sensors and law.observes_legs and description.nacelle.kind == "rigid":
        raise ScenarioError(
            f"the {law} law needs the joint sensors on the {description.name}: the "
            "leg lengths (rigid 6-DOF nacelle, as in the thesis's Gough-Stewart loop, §4.1)"
        )
    observed_legs = _observed_legs(scenario.law.legs, description)
    pinhole = description.camera.model == "pinhole"
    region = "image"
    if rendered:
        if not pinhole:
            check_rendered_omni(scenario)
        region = scenario.camera.supersampling_region
        if region is None:
            region = "target" if pinhole and law is Law.POSE else "image"
        if pinhole and scenario.camera.antialiasing == "multisampling":
            try:
                check_multisampling(
                    scenario.camera.supersampling, region, scenario.camera.shading, renderer
                )
            except ValueError as error:
                raise _checked("camera", error) from None
    if scenario.dynamic and description.dynamics is None:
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
    dof = geometry.model.dof
    setup = ServoSetup(
        scenario=scenario,
        robot=description.name,
        law=law,
        model=geometry.model,
        camera=geometry.camera,
        estimated_model=geometry.estimated_model,
        estimated_camera=geometry.estimated_camera,
        goal=_pose_vector(scenario.goal, default_goal, dof, "goal"),
        start=_pose_vector(scenario.start, default_start, dof, "start"),
        frame_rate_hz=frame_rate,
        renderer=renderer,
        supersampling_region=region,
        observed_legs=observed_legs,
        _description=description,
    )
    check_pose(setup, setup.goal, "goal")
    check_pose(setup, setup.start, "start")
    if rendered and law is Law.POSE:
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


def _observed_legs(legs: list[int], description: RobotDescription) -> tuple[int, ...]:
    """The observed legs, 0-based ((): every leg), from the scenario's 1-based numbers."""
    if not legs:
        return ()
    count = len(description.legs)
    if not all(
        isinstance(i, int | np.integer) and not isinstance(i, bool) and 1 <= i <= count
        for i in legs
    ) or len(set(legs)) != len(legs):
        raise ScenarioError(
            f"law.legs: expected distinct leg numbers from 1 to {count} (the "
            f"{description.name}'s), got {list(legs)}"
        )
    if len(legs) == count:
        return ()
    return tuple(sorted(int(i) - 1 for i in legs))
