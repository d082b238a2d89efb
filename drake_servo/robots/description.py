"""Typed robot descriptions, read from YAML with Drake's ``yaml_load_typed``.

A robot file is the data of one robot: geometry, camera, default poses. A misspelt key, a value
of the wrong type or a degenerate geometry fails at load time with an error that names the file
and the field (:class:`RobotFileError`).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at run time.
import dataclasses as dc
import importlib.util
import math
import re
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_servo.errors import RobotFileError
from drake_servo.validation import checked_number

TRIAL_NAME = re.compile(r"[a-z0-9][a-z0-9-]*")


@dc.dataclass
class CameraDescription:
    """A camera fixed in the base frame B (eye-to-hand): a pinhole, or a central
    omnidirectional camera (the unified model, math.unified).

    Args:
        model: "pinhole" (the thesis's camera, (2.4)); "unified", the sphere model of central
            catadioptric cameras and fisheyes (Geyer–Daniilidis, Barreto, Mei–Rives): a point goes
            to the unit sphere, then through a pinhole of intrinsics K shifted by ξ along the axis.
        xi: ξ of the unified model (0: the pinhole; 1: a parabolic mirror; between: hyperbolic
            mirrors); a pinhole has none.
        field_of_view_deg: the unified camera's field of view, [θ_min, θ_max], the angles from
            the optical axis between which its mirror sees (θ_min > 0 for the blind spot where the
            camera sees itself), degrees; θ_max must lie where the model has an image
            (cos θ_max + ξ > 0). A pinhole has none: it sees its image rectangle.
        width: image width, pixels.
        height: image height, pixels.
        alpha_u: focal length along u, pixels (K of (2.4)).
        alpha_v: focal length along v, pixels.
        u0: principal point u, pixels.
        v0: principal point v, pixels.
        alpha_uv: skew term of K, pixels.
        position_B: optical centre in the base frame, m.
        look_at_B: a point of the optical axis (the camera's +z), base frame, m.
        up_B: a direction that appears upwards in the image (the camera's −y leans on it).
        frame_rate_hz: the camera's frame rate, Hz (sampled and rendered cameras, noise).
    """

    width: int = 0
    height: int = 0
    alpha_u: float = 0.0
    alpha_v: float = 0.0
    u0: float = 0.0
    v0: float = 0.0
    alpha_uv: float = 0.0
    position_B: list[float] = dc.field(default_factory=list)
    look_at_B: list[float] = dc.field(default_factory=list)
    up_B: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 1.0])
    frame_rate_hz: float = 30.0
    model: str = "pinhole"
    xi: float = 0.0
    field_of_view_deg: list[float] = dc.field(default_factory=list)


ACTUATOR_KINDS = ("leg_length", "base_slide", "base_revolute")
SECOND_ACTUATOR_KINDS = ("universal_base_axis",)
NACELLE_KINDS = {"rigid": 6, "rotating_link": 4, "rack_and_pinion": 4, "translating": 3}


@dc.dataclass
class ActuatorDescription:
    """The actuated joint q0i of a leg ((3.13), Tab. 3.4).

    Args:
        kind: "leg_length": the observed element's length is the joint (P1i; Gough-Stewart,
            Space); "base_slide": a slider moves A1i along ``axis_B`` (P0i; Orthoglide, I4L);
            "base_revolute": a motor turns an arm about ``axis_B`` (A0i; Par4, H4, I4R).
        axis_B: slide direction or motor axis in the base frame (normalised on load).
        arm_B: for "base_revolute", the arm vector from A0i to A1i at q = 0 (⊥ axis_B), m; the
            arm turns as A1i(q) = A0i + cos q arm_B + sin q (axis_B × arm_B).
        range: joint limits [minimum, maximum] (m or rad).
        assembly: the inverse-kinematics branch, +1 or −1 ("base_slide": the slider position
            x·d + assembly·√(...); "base_revolute": q = atan2(...) − assembly·acos(...)).
    """

    kind: str = ""
    axis_B: list[float] = dc.field(default_factory=list)
    arm_B: list[float] = dc.field(default_factory=list)
    range: list[float] = dc.field(default_factory=list)
    assembly: float = 1.0


@dc.dataclass
class SecondActuatorDescription:
    """A second actuated joint q1i at A1i ((3.31)–(3.34), Tab. 3.5–3.6; the Space robot).

    Args:
        kind: "universal_base_axis": the first angle α1i of the universal joint at A1i, about
            the base-fixed ``axis_B``; the leg direction is u = Rot(axis, α1i) Rot(b, β1i) z0.
        axis_B: the motorised axis of the universal joint, base frame.
        zero_direction_B: the leg direction z0 at α1i = β1i = 0 (⊥ axis_B).
        range: joint limits [minimum, maximum], rad.
    """

    kind: str = ""
    axis_B: list[float] = dc.field(default_factory=list)
    zero_direction_B: list[float] = dc.field(default_factory=list)
    range: list[float] = dc.field(default_factory=list)


@dc.dataclass
class LegDescription:
    """One leg, in the generic architecture of Fig. 3.4 / Table 3.1.

    The observed element is the reference element [A1i A2i] (for a parallelogram forearm, the
    observed bar), a cylinder of the robot's ``leg_radius``.

    Args:
        base_point_B: A0i, m: the fixed end of a "leg_length" leg (then A1i = A0i), the slider
            origin (A1i at q = 0) of a "base_slide" leg, a point of the motor axis of a
            "base_revolute" leg.
        platform_point: a_i, m: the attachment of A2i on the nacelle (E frame for "rigid"; base
            axes, relative to the controlled point, for the other nacelles).
        length: L, the observed element's length for fixed-length legs, m (unused, 0, for
            "leg_length" legs, whose length is the joint).
        bar_offset_B: constant offset of the observed parallelogram bar from the arm end and
            the nacelle joint (e.g. −(H/2) z_pi of (4.23)), added to A1i and A2i, m.
        nacelle_lever: λ_i of an articulated nacelle, m: ε_i h (Par4, (2.49)), ε_i h/2 (H4, (A.8)),
            ε_i h0 (I4R, I4L, (A.11)).
        actuator: the actuated joint q0i.
        second_actuator: an optional second actuated joint q1i at A1i.
    """

    base_point_B: list[float] = dc.field(default_factory=list)
    platform_point: list[float] = dc.field(default_factory=list)
    length: float = 0.0
    bar_offset_B: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    nacelle_lever: float = 0.0
    actuator: ActuatorDescription = dc.field(default_factory=ActuatorDescription)
    second_actuator: SecondActuatorDescription | None = None


@dc.dataclass
class NacelleDescription:
    """The platform (nacelle, Fig. 3.6) and the controlled degrees of freedom.

    Args:
        kind: "rigid": 6 DOF, A2i = p + R a_i (Gough-Stewart, Space); "translating": 3 DOF,
            A2i = p + a_i (Orthoglide); "rotating_link": 4 DOF, A2i = p + a_i + λ_i R_z(θ) y_B
            (Par4 (2.49), H4 (A.8)); "rack_and_pinion": 4 DOF, A2i = p + a_i − λ_i θ x_B
            (I4R, I4L (A.11)).
        tool_rotation_ratio: κ, for 4-DOF nacelles: the tool (which carries the target) turns by
            κθ about z_B (Par4: −3, the thesis's β = −κθ with its κ = 3, the pulley amplification
            of §2.3.1, Fig. 2.40; H4, I4: 1).
    """

    kind: str = ""
    tool_rotation_ratio: float = 1.0


@dc.dataclass
class TargetDescription:
    """The pattern of the 3D pose law (§2.2: white dots on a black plate), fixed on the tool.

    Args:
        position_E: origin of the target frame P in the tool frame E, m (default: 2 cm above the
            platform points, clear of the rendered platform plate).
        rpy_E: orientation of P in E, roll-pitch-yaw, rad.
        rows: dots along y_P.
        columns: dots along x_P.
        pitch: distance between neighbouring dots, m.
        dot_radius: radius of a dot, m.
    """

    position_E: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.02])
    rpy_E: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    rows: int = 3
    columns: int = 3
    pitch: float = 0.04
    dot_radius: float = 0.006


@dc.dataclass
class BodyDescription:
    """A rigid body of the dynamic model (drake_servo.dynamics).

    Args:
        mass: kg.
        inertia: principal moments of inertia about the centre of mass, kg·m²: of the
            platform about E in E's axes (rigid nacelles), or of the rotating element (link or
            pinion) about its centre in the base axes (4-DOF nacelles); empty: the body's shape
            gives them (a uniform solid cylinder of the leg radius for legs and arms).
    """

    mass: float = 0.0
    inertia: list[float] = dc.field(default_factory=list)


@dc.dataclass
class JointLoopDescription:
    """The velocity loop of an actuated joint: τ = Kp (q̇* − q̇) + Ki ∫(q̇* − q̇) dt, limited to
    ±effort_limit (a PI on velocity; drake_servo.dynamics), on a set-point q̇* of at most
    velocity_limit.

    Args:
        proportional_gain: Kp, N·s/m (prismatic) or N·m·s/rad (revolute).
        integral_gain: Ki, N/m or N·m/rad.
        effort_limit: the largest force or torque the drive gives, N or N·m.
        velocity_limit: the largest velocity set-point the drive takes, m/s or rad/s (.inf:
            none). A command beyond it is scaled down with all the others
            (dynamics.plant.JointVelocityReference).
    """

    proportional_gain: float = 0.0
    integral_gain: float = 0.0
    effort_limit: float = 0.0
    velocity_limit: float = math.inf


@dc.dataclass
class FrictionDescription:
    """Friction in an actuated joint: viscous, and Coulomb with a static breakaway that falls
    to the Coulomb level over the Stribeck velocity (drake_servo.dynamics):
    f(q̇) = b q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) sign(q̇), any |f| ≤ F_s at rest.

    Args:
        viscous: b, N·s/m (prismatic) or N·m·s/rad (revolute).
        coulomb: F_c, N or N·m.
        static: F_s ≥ F_c, the breakaway, N or N·m.
        stribeck_velocity: v_s, m/s or rad/s.
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    static: float = 0.0
    stribeck_velocity: float = 0.01


@dc.dataclass
class DynamicsDescription:
    """The robot's dynamic parameters, for the MultibodyPlant model (drake_servo.dynamics).

    Args:
        time_step: the discrete MultibodyPlant's step (SAP solver), s.
        platform: the nacelle: its mass (for a 4-DOF nacelle shared equally by its solids: the
            parts carrying legs and the rotating element) and inertia (see BodyDescription).
        actuated_body: per leg, the body the actuated joint moves: the jack's cylinder
            ("leg_length", hinged at A1i), the slider ("base_slide"), the arm ("base_revolute").
        observed_element: per leg, the observed element: the jack's rod ("leg_length") or the
            forearm ("base_slide", "base_revolute"; a parallelogram's bars together).
        jack_lengths: "leg_length" legs only: [cylinder, rod] lengths, m (the cylinder from A1i,
            the rod from A2i; they overlap over the stroke).
        joint_loop: the velocity loop of every leg's (first) actuated joint.
        second_joint_loop: the loop of the second actuated joint (legs with one).
        friction: the friction in every leg's (first) actuated joint; None: none.
        second_friction: the friction in the second actuated joint; None: none.
    """

    time_step: float = 0.001
    platform: BodyDescription = dc.field(default_factory=BodyDescription)
    actuated_body: BodyDescription = dc.field(default_factory=BodyDescription)
    observed_element: BodyDescription = dc.field(default_factory=BodyDescription)
    jack_lengths: list[float] = dc.field(default_factory=list)
    joint_loop: JointLoopDescription = dc.field(default_factory=JointLoopDescription)
    second_joint_loop: JointLoopDescription | None = None
    friction: FrictionDescription | None = None
    second_friction: FrictionDescription | None = None


@dc.dataclass
class ReportedErrors:
    """Pose errors a publication reports for a trial: translation (mm) and rotation (degrees,
    signed as printed), at the start and at the end; all four required (NaN: not given)."""

    initial_translation_mm: float = math.nan
    initial_rotation_deg: float = math.nan
    final_translation_mm: float = math.nan
    final_rotation_deg: float = math.nan


@dc.dataclass
class TrialDescription:
    """A named start–goal pair, typically an experiment of the thesis (``--trial NAME``).

    Args:
        start: start pose in the robot's coordinates (as RobotDescription.goal).
        goal: goal pose, same form.
        law: the law the experiment ran ("limbs", "directions" or "pose").
        gain: its gain λ, 1/s.
        source: where the trial comes from (section, figure).
        reported: the errors the source reports for it, if any (their table).
    """

    start: list[float] = dc.field(default_factory=list)
    goal: list[float] = dc.field(default_factory=list)
    law: str = "pose"
    gain: float = 1.0
    source: str = ""
    reported: ReportedErrors | None = None


@dc.dataclass
class RobotDescription:
    """One robot file.

    Args:
        name: the robot's name, as used on the command line.
        extends: a robot file this one is a variant of (a shipped name, or a path relative to
            this file): its sections are the parent's, each section this file gives replacing
            the parent's whole, and its ``sources`` entries added to the parent's (replacing
            those of the same key); empty: none.
        legs: the legs, all with the same kinds of actuators.
        leg_radius: radius R of the observed leg cylinders, m.
        nacelle: the platform and the controlled DOF.
        camera: the camera observing the robot.
        target: the dot pattern of the pose law, on the tool.
        goal: default goal pose in the robot's coordinates (6 DOF: x, y, z, roll, pitch, yaw;
            4 DOF: x, y, z, θ; 3 DOF: x, y, z; m and rad).
        start: default start pose, same form.
        trials: named start–goal pairs (``--trial NAME``), e.g. the thesis's experiments.
        dynamics: masses, inertias and joint loops of the dynamic plant (``--plant dynamic``);
            None: the robot has no dynamic model.
        sources: where the numbers come from, one entry per field.
    """

    name: str = ""
    extends: str = ""
    legs: list[LegDescription] = dc.field(default_factory=list)
    leg_radius: float = 0.0
    nacelle: NacelleDescription = dc.field(default_factory=NacelleDescription)
    camera: CameraDescription = dc.field(default_factory=CameraDescription)
    target: TargetDescription = dc.field(default_factory=TargetDescription)
    goal: list[float] = dc.field(default_factory=list)
    start: list[float] = dc.field(default_factory=list)
    trials: dict[str, TrialDescription] = dc.field(default_factory=dict)
    dynamics: DynamicsDescription | None = None
    sources: dict[str, str] = dc.field(default_factory=dict)


def data_folder(name: str) -> Path:
    """A top-level data folder of the repository, ``robots`` or ``scenarios``: read in place in
    a source checkout (editable install, tests), else the data package a wheel installs it as
    (``drake_servo.robot_files``, ``drake_servo.scenario_files``)."""
    source_tree = Path(__file__).resolve().parents[2] / name
    if source_tree.is_dir():
        return source_tree
    # A data package without __init__.py is a namespace package: its folder is its search path.
    package = importlib.util.find_spec(f"drake_servo.{name.removesuffix('s')}_files")
    return Path(next(iter(package.submodule_search_locations)))


def robot_files_folder() -> Path:
    """The folder of the robot files shipped with drake_servo: the repository's robots/ (a
    wheel installs it as the data package ``drake_servo.robot_files``)."""
    return data_folder("robots")


def available_robots(variants: bool = False) -> list[str]:
    """Names of the shipped robot files: the thesis's robots, and with ``variants`` the files
    that extend one of them (another camera, say: ``extends``)."""
    return sorted(
        p.stem
        for p in robot_files_folder().glob("*.yaml")
        if variants or not _robot_file_data(p).get("extends")
    )


def shipped_file(
    name_or_path: "str | Path", folder: Path, noun: str, error: type[Exception]
) -> Path:
    """A YAML file by path, or by the name of one shipped in ``folder``; else ``error`` naming
    the ``noun`` and the shipped names."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise error(f"{path}: no such {noun} file")
        return path
    shipped = folder / f"{name_or_path}.yaml"
    if not shipped.is_file():
        names = sorted(p.stem for p in folder.glob("*.yaml"))
        raise error(f"unknown {noun} {str(name_or_path)!r}; available: {', '.join(names)}")
    return shipped


def robot_file_path(name_or_path: "str | Path") -> Path:
    """A shipped robot's file by name, or the path itself when it names a file."""
    return shipped_file(name_or_path, robot_files_folder(), "robot", RobotFileError)


def load_robot_description(name_or_path: str | Path) -> RobotDescription:
    """Read and validate a robot file (a shipped name such as "gough-stewart", or a path)."""
    path = robot_file_path(name_or_path)
    data = _robot_file_data(path)
    text = yaml.safe_dump(data, sort_keys=False) if data.get("extends") else path.read_text()
    try:
        description = yaml_load_typed(schema=RobotDescription, data=text)
    except Exception as error:
        raise RobotFileError(f"{path}: {_locate_schema_error(text, error)}") from None
    try:
        validate_robot_description(description)
    except RobotFileError as error:
        raise RobotFileError(f"{path}: {error}") from None
    return description


class _Yaml12Loader(yaml.SafeLoader):
    """PyYAML's safe loader reading floats as YAML 1.2 and Drake do (1e-3 is a number)."""


_Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|\.[0-9_]+(?:[eE][-+]?[0-9]+)?"
        r"|[0-9][0-9_]*[eE][-+]?[0-9]+|\.inf|\.Inf|\.INF|\.nan|\.NaN|\.NAN)$"
    ),
    list("-+0123456789."),
)


def _robot_file_data(path: Path, children: tuple[Path, ...] = ()) -> dict:
    """The top-level mapping of a robot file, with its parent's sections under it when it
    ``extends`` another (RobotDescription.extends)."""
    try:
        data = yaml.load(path.read_text(), Loader=_Yaml12Loader)
    except yaml.YAMLError as error:
        raise RobotFileError(f"{path}: not valid YAML: {error}") from None
    if not isinstance(data, dict):
        raise RobotFileError(f"{path}: expected a mapping of fields at the top level")
    parent = data.get("extends")
    if parent is None or parent == "":  # a written-out description says extends: ''
        return data
    if not isinstance(parent, str) or not parent.strip():
        raise RobotFileError(
            f"{path}: field 'extends': expected a robot name or file, got {parent!r}"
        )
    parent_path = Path(parent)
    if parent_path.suffix in (".yaml", ".yml") and not parent_path.is_absolute():
        parent_path = path.parent / parent_path
    try:
        parent_path = robot_file_path(parent_path if parent_path.suffix else parent)
    except RobotFileError as error:
        raise RobotFileError(f"{path}: field 'extends': {error}") from None
    if parent_path.resolve() in {p.resolve() for p in (path, *children)}:
        raise RobotFileError(f"{path}: field 'extends': {parent!r} extends this file again")
    inherited = _robot_file_data(parent_path, (path, *children))
    merged = {**inherited, **data}
    merged["sources"] = {**(inherited.get("sources") or {}), **(data.get("sources") or {})}
    return merged


def _locate_schema_error(text: str, error: Exception) -> str:
    """Name the field behind a ``yaml_load_typed`` failure (its own messages sometimes do not)."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as yaml_error:
        return f"not valid YAML: {yaml_error}"
    if not isinstance(data, dict):
        return "expected a mapping of fields at the top level"
    return _locate_field_error(RobotDescription, data, "") or str(error)


def _locate_field_error(schema: type, data: dict, prefix: str) -> str | None:
    """The first field of ``data`` that ``schema`` rejects, searched depth-first."""
    fields = {f.name: f.type for f in dc.fields(schema)}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key not in fields:
            return f"unknown field {name!r} (expected one of {sorted(fields)})"
        field_type = fields[key]
        optional = [t for t in typing.get_args(field_type) if t is not type(None)]
        if len(optional) == 1 and dc.is_dataclass(optional[0]):  # an optional section
            field_type = optional[0]
        if dc.is_dataclass(field_type) and isinstance(value, dict):
            nested = _locate_field_error(field_type, value, f"{name}.")
            if nested:
                return nested
            continue
        try:
            yaml_load_typed(schema=schema, data=yaml.safe_dump({key: value}))
        except Exception as field_error:
            return f"field {name!r}: {field_error} (expected {field_type})"
    return None


# No number of a robot file is this large (m, rad, px, Hz): larger ones are typing mistakes, and
# their squares would overflow.
MAX_MAGNITUDE = 1e6


def _vector(value, size: int, field: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = np.full(size + 1, np.nan)
    if array.shape != (size,) or not np.all(np.abs(array) <= MAX_MAGNITUDE):
        raise RobotFileError(
            f"field {field!r}: expected {size} finite numbers of magnitude ≤ {MAX_MAGNITUDE:g}, "
            f"got {value!r}"
        )
    return array


def _finite(value, field: str, minimum: float | None = None, maximum: float | None = None) -> float:
    """A finite scalar field, above ``minimum`` (exclusive) and at most ``maximum`` (default
    MAX_MAGNITUDE)."""
    return checked_number(
        value,
        f"field {field!r}",
        above=minimum,
        at_most=MAX_MAGNITUDE if maximum is None else maximum,
        error=RobotFileError,
    )


# Larger images than this are refused (a rendered camera allocates them, supersampled).
MAX_IMAGE_SIDE_PX = 8192


def _direction(value, field: str) -> np.ndarray:
    v = _vector(value, 3, field)
    if np.linalg.norm(v) < 1e-9:
        raise RobotFileError(f"field {field!r}: expected a non-zero direction, got {value!r}")
    return v / np.linalg.norm(v)


def _range(value, field: str) -> np.ndarray:
    r = _vector(value, 2, field)
    if not r[0] < r[1]:
        raise RobotFileError(f"field {field!r}: expected [minimum, maximum], got {value!r}")
    return r


def _require_distinct(points: np.ndarray, field: str, tolerance: float = 1e-6) -> None:
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            if np.linalg.norm(points[i] - points[j]) < tolerance:
                raise RobotFileError(
                    f"field {field!r}: legs {i + 1} and {j + 1} coincide ({points[i].tolist()})"
                )


def _validate_leg(leg: LegDescription, i: int, kind: str) -> None:
    where = f"legs[{i}]"
    _vector(leg.base_point_B, 3, f"{where}.base_point_B")
    _vector(leg.platform_point, 3, f"{where}.platform_point")
    offset = _vector(leg.bar_offset_B, 3, f"{where}.bar_offset_B")
    _finite(leg.nacelle_lever, f"{where}.nacelle_lever")
    _finite(leg.length, f"{where}.length")
    a = leg.actuator
    if a.kind not in ACTUATOR_KINDS:
        raise RobotFileError(
            f"field '{where}.actuator.kind': expected one of {ACTUATOR_KINDS}, got {a.kind!r}"
        )
    if a.kind != kind:
        raise RobotFileError(
            f"field '{where}.actuator.kind': every leg must have the same kind of actuator "
            f"({kind!r} for leg 1), got {a.kind!r}"
        )
    limits = _range(a.range, f"{where}.actuator.range")
    if a.assembly not in (1.0, -1.0):
        raise RobotFileError(f"field '{where}.actuator.assembly': expected +1 or -1")
    if a.kind == "leg_length":
        if limits[0] <= 0.0:
            raise RobotFileError(f"field '{where}.actuator.range': leg lengths must be positive")
        if np.linalg.norm(offset) > 0.0:
            raise RobotFileError(f"field '{where}.bar_offset_B': unused by 'leg_length' legs")
    elif not leg.length > 0.0:
        raise RobotFileError(
            f"field '{where}.length': expected the positive length of the observed element"
        )
    if a.kind in ("base_slide", "base_revolute"):
        axis = _direction(a.axis_B, f"{where}.actuator.axis_B")
    if a.kind == "base_revolute":
        arm = _vector(a.arm_B, 3, f"{where}.actuator.arm_B")
        if np.linalg.norm(arm) < 1e-9 or abs(axis @ arm) > 1e-6 * np.linalg.norm(arm):
            raise RobotFileError(
                f"field '{where}.actuator.arm_B': expected a non-zero arm perpendicular to the axis"
            )
    second = leg.second_actuator
    if second is not None:
        if second.kind not in SECOND_ACTUATOR_KINDS:
            raise RobotFileError(
                f"field '{where}.second_actuator.kind': expected one of {SECOND_ACTUATOR_KINDS},"
                f" got {second.kind!r}"
            )
        if a.kind != "leg_length":
            raise RobotFileError(
                f"field '{where}.second_actuator': only 'leg_length' legs take a second actuator"
            )
        axis = _direction(second.axis_B, f"{where}.second_actuator.axis_B")
        zero = _direction(second.zero_direction_B, f"{where}.second_actuator.zero_direction_B")
        if abs(axis @ zero) > 1e-6:
            raise RobotFileError(
                f"field '{where}.second_actuator.zero_direction_B': must be ⊥ axis_B"
            )
        _range(second.range, f"{where}.second_actuator.range")


def _validate_body(body: BodyDescription, where: str) -> None:
    _finite(body.mass, f"{where}.mass", minimum=0.0)
    if body.inertia:
        moments = _vector(body.inertia, 3, f"{where}.inertia")
        largest = int(np.argmax(moments))
        if np.any(moments <= 0.0) or moments[largest] > moments.sum() - moments[largest]:
            raise RobotFileError(
                f"field '{where}.inertia': expected three positive principal moments, none larger"
                f" than the other two together, got {body.inertia!r}"
            )


def _validate_joint_loop(loop: JointLoopDescription, where: str) -> None:
    for name in ("proportional_gain", "effort_limit"):
        _finite(getattr(loop, name), f"{where}.{name}", minimum=0.0)
    # Ki > 0: the loop's integral holds the robot against gravity.
    _finite(loop.integral_gain, f"{where}.integral_gain", minimum=0.0)
    limit = loop.velocity_limit
    if isinstance(limit, bool) or not (isinstance(limit, int | float) and limit > 0.0):
        raise RobotFileError(
            f"field '{where}.velocity_limit': expected a positive number (.inf: none), "
            f"got {loop.velocity_limit!r}"
        )


def _validate_friction(friction: FrictionDescription, where: str) -> None:
    for name in ("viscous", "coulomb", "static"):
        _finite(getattr(friction, name), f"{where}.{name}")
        if getattr(friction, name) < 0.0:
            raise RobotFileError(f"field '{where}.{name}': expected a value ≥ 0")
    if friction.static < friction.coulomb:
        raise RobotFileError(
            f"field '{where}.static': the breakaway must be at least the Coulomb level "
            f"({friction.coulomb:g}), got {friction.static:g}"
        )
    _finite(friction.stribeck_velocity, f"{where}.stribeck_velocity", minimum=0.0)


def _validate_dynamics(d: RobotDescription) -> None:
    dynamics = d.dynamics
    _finite(dynamics.time_step, "dynamics.time_step", minimum=0.0, maximum=0.1)
    for name in ("platform", "actuated_body", "observed_element"):
        _validate_body(getattr(dynamics, name), f"dynamics.{name}")
    _validate_joint_loop(dynamics.joint_loop, "dynamics.joint_loop")
    leg_length = d.legs[0].actuator.kind == "leg_length"
    if leg_length:
        lengths = _vector(dynamics.jack_lengths, 2, "dynamics.jack_lengths")
        stroke = max(leg.actuator.range[1] for leg in d.legs)
        if np.any(lengths <= 0.0) or lengths.sum() < stroke:
            raise RobotFileError(
                "field 'dynamics.jack_lengths': expected a positive cylinder and rod whose lengths"
                f" add up to the longest leg ({stroke:g} m) at least, got {dynamics.jack_lengths!r}"
            )
    elif dynamics.jack_lengths:
        raise RobotFileError("field 'dynamics.jack_lengths': only 'leg_length' legs have jacks")
    if d.legs[0].second_actuator is not None:
        if dynamics.second_joint_loop is None:
            raise RobotFileError(
                "field 'dynamics.second_joint_loop': required, the legs have a second actuator"
            )
        _validate_joint_loop(dynamics.second_joint_loop, "dynamics.second_joint_loop")
    elif dynamics.second_joint_loop is not None:
        raise RobotFileError("field 'dynamics.second_joint_loop': the legs have no second actuator")
    if dynamics.friction is not None:
        _validate_friction(dynamics.friction, "dynamics.friction")
    if dynamics.second_friction is not None:
        if d.legs[0].second_actuator is None:
            raise RobotFileError(
                "field 'dynamics.second_friction': the legs have no second actuator"
            )
        _validate_friction(dynamics.second_friction, "dynamics.second_friction")


def validate_robot_description(d: RobotDescription) -> None:
    """Reject what no model can use: wrong sizes, coincident points, non-positive sizes, a count
    of actuators that differs from the controlled DOF."""
    if not d.name:
        raise RobotFileError("field 'name' is empty")
    if d.nacelle.kind not in NACELLE_KINDS:
        raise RobotFileError(
            f"field 'nacelle.kind': expected one of {sorted(NACELLE_KINDS)}, got {d.nacelle.kind!r}"
        )
    dof = NACELLE_KINDS[d.nacelle.kind]
    if len(d.legs) < 2:
        raise RobotFileError(f"field 'legs': expected at least 2 legs, got {len(d.legs)}")
    kind = d.legs[0].actuator.kind
    for i, leg in enumerate(d.legs):
        _validate_leg(leg, i, kind)
    seconds = {leg.second_actuator is None for leg in d.legs}
    if len(seconds) > 1:
        raise RobotFileError("field 'legs': either every leg has a second actuator or none has")
    actuators = len(d.legs) * (1 if seconds == {True} else 2)
    if actuators != dof:
        raise RobotFileError(
            f"field 'legs': {actuators} actuators for a {dof}-DOF nacelle "
            f"({d.nacelle.kind!r}); the inverse kinematic matrix must be square"
        )
    _require_distinct(
        np.array([leg.base_point_B for leg in d.legs], dtype=float)
        + np.array([leg.actuator.arm_B or [0.0, 0.0, 0.0] for leg in d.legs], dtype=float)
        + np.array([leg.bar_offset_B for leg in d.legs], dtype=float),
        "legs[*].base_point_B",
    )
    _require_distinct(np.array([leg.platform_point for leg in d.legs]), "legs[*].platform_point")
    _finite(d.leg_radius, "leg_radius", minimum=0.0)
    c = d.camera
    if not (0 < c.width <= MAX_IMAGE_SIDE_PX and 0 < c.height <= MAX_IMAGE_SIDE_PX):
        raise RobotFileError(
            f"field 'camera.width/height': expected sizes from 1 to {MAX_IMAGE_SIDE_PX} px, got "
            f"{c.width}×{c.height}"
        )
    for name in ("alpha_u", "alpha_v", "frame_rate_hz"):
        _finite(getattr(c, name), f"camera.{name}", minimum=0.0)
    for name in ("u0", "v0", "alpha_uv"):
        _finite(getattr(c, name), f"camera.{name}")
    position = _vector(c.position_B, 3, "camera.position_B")
    look_at = _vector(c.look_at_B, 3, "camera.look_at_B")
    up = _vector(c.up_B, 3, "camera.up_B")
    axis = look_at - position
    if np.linalg.norm(axis) < 1e-9:
        raise RobotFileError("field 'camera.look_at_B': coincides with camera.position_B")
    if np.linalg.norm(np.cross(axis / np.linalg.norm(axis), up)) < 1e-9:
        raise RobotFileError("field 'camera.up_B': parallel to the optical axis (or zero)")
    _validate_camera_model(c)
    _vector(d.target.position_E, 3, "target.position_E")
    _vector(d.target.rpy_E, 3, "target.rpy_E")
    _finite(d.target.pitch, "target.pitch", minimum=0.0)
    _finite(d.target.dot_radius, "target.dot_radius", minimum=0.0)
    if not (2 <= d.target.rows <= 50 and 2 <= d.target.columns <= 50):
        raise RobotFileError(
            f"field 'target.rows/columns': expected 2 to 50 dots each way, got "
            f"{d.target.rows} × {d.target.columns}"
        )
    if not 0.0 < d.target.dot_radius < 0.5 * d.target.pitch:
        raise RobotFileError("field 'target.dot_radius': expected 0 < radius < pitch/2")
    if _finite(d.nacelle.tool_rotation_ratio, "nacelle.tool_rotation_ratio") == 0.0:
        raise RobotFileError("field 'nacelle.tool_rotation_ratio': expected a non-zero number")
    _vector(d.goal, dof, "goal")
    _vector(d.start, dof, "start")
    if d.dynamics is not None:
        _validate_dynamics(d)
    for name, trial in d.trials.items():
        where = f"trials.{name}"
        if not TRIAL_NAME.fullmatch(name):
            raise RobotFileError(
                f"field '{where}': expected a name of lower-case letters, digits and '-'"
            )
        _vector(trial.start, dof, f"{where}.start")
        _vector(trial.goal, dof, f"{where}.goal")
        if trial.law not in ("limbs", "directions", "pose"):
            raise RobotFileError(
                f"field '{where}.law': expected limbs, directions or pose, got {trial.law!r}"
            )
        _finite(trial.gain, f"{where}.gain", minimum=0.0)
        if trial.gain == 0.0:
            raise RobotFileError(f"field '{where}.gain': expected a positive gain")
        if not trial.source.strip():
            raise RobotFileError(f"field '{where}.source': say where the trial comes from")
        if trial.reported is not None:
            for field in dc.fields(ReportedErrors):
                _finite(getattr(trial.reported, field.name), f"{where}.reported.{field.name}")


CAMERA_MODELS = ("pinhole", "unified")


def _validate_camera_model(c: CameraDescription) -> None:
    if c.model not in CAMERA_MODELS:
        raise RobotFileError(
            f"field 'camera.model': expected one of {', '.join(CAMERA_MODELS)}, got {c.model!r}"
        )
    if c.model == "pinhole":
        if c.xi != 0.0 or c.field_of_view_deg:
            raise RobotFileError(
                "field 'camera.xi/field_of_view_deg': only a unified camera has them "
                "(camera.model: unified)"
            )
        return
    xi = _finite(c.xi, "camera.xi")
    if not 0.0 <= xi <= 1.0:
        raise RobotFileError(f"field 'camera.xi': expected 0 ≤ ξ ≤ 1, got {c.xi!r}")
    low, high = _vector(c.field_of_view_deg, 2, "camera.field_of_view_deg")
    edge = np.rad2deg(np.arccos(-xi))  # where s_z + ξ = 0
    if not 0.0 <= low < high < edge:
        raise RobotFileError(
            f"field 'camera.field_of_view_deg': expected 0 ≤ θ_min < θ_max < {edge:.4g}° (the "
            f"model's edge for ξ = {xi:g}), got {c.field_of_view_deg!r}"
        )


def with_shifted_base_points(d: RobotDescription, offsets_B) -> RobotDescription:
    """A copy of ``d`` whose base points A0i are moved by ``offsets_B`` (legs, 3), m: the kind of
    calibration error of the thesis's robustness study (Tab. 2.9–2.10, which moves them along the
    camera's axes)."""
    offsets = np.asarray(offsets_B, dtype=float).reshape(len(d.legs), 3)
    legs = [
        dc.replace(leg, base_point_B=(np.asarray(leg.base_point_B) + offset).tolist())
        for leg, offset in zip(d.legs, offsets, strict=True)
    ]
    return dc.replace(d, legs=legs)
