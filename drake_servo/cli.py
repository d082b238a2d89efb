"""The ``drake-servo`` command: list robots, simulate a servo loop, linearize it at the goal, run
Monte Carlo studies, identify the geometry.

Every subcommand keeps one contract (EXIT_STATUS below, also in ``--help`` and the README): bad
input is refused before any work starts, with one line on stderr that names the option, file or
field, the value and what would be accepted, and nothing is written.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
import tempfile
import traceback
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from drake_servo import __version__
from drake_servo.diagrams.scenario import (
    CAMERAS,
    DEFAULT_TOLERANCE,
    MAX_FRAME_RATE_HZ,
    MAX_GAIN,
    MAX_LATENCY_FRAMES,
    MAX_NOISE_DEG,
    MAX_SUPERSAMPLING,
    PLANTS,
    RENDERED_TOLERANCE,
    RenderedCameraConfig,
    Scenario,
    ServoSetup,
    load_scenario,
    resolve,
    scenario_yaml,
)
from drake_servo.errors import InputError
from drake_servo.features.laws import LAW_NAMES
from drake_servo.rendering.engines import RENDER_ENGINES
from drake_servo.rendering.scene import SHADINGS
from drake_servo.robots.description import available_robots
from drake_servo.systems.rendered_camera import ANTIALIASINGS, SUPERSAMPLING_REGIONS
from drake_servo.validation import checked_number, describe_number

# Exit statuses, the same for every subcommand.
EXIT_DONE = 0  # the job did what it says
EXIT_NOT_DONE = 1  # it ran but did not: the output says why
EXIT_BAD_INPUT = 2  # refused before any work, one line on stderr
EXIT_INTERNAL_ERROR = 3  # a bug: one line on stderr and the path of a log with the traceback
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)
EXIT_STATUS = (
    "exit status: 0 when the job did what it says (simulate: converged; linearize: stable at "
    "the goal; observability: full rank; montecarlo: every sample stored; robots, calibrate: "
    "written); 1 when it ran but did not (not converged, stopped by the controller, unstable, "
    "rank-deficient: the output says why); 2 for bad input (one line on stderr naming the "
    "option, file or field; nothing run or written); 3 for an internal error (a bug: one line "
    "and the path of a log with the traceback); 130 when interrupted (Ctrl-C; montecarlo keeps "
    "every finished sample and says how to resume)."
)

# Rendered camera with --out: frames written at the start, the end and evenly between.
SAVED_FRAMES = 5
VIDEO_SUFFIXES = (".mp4", ".avi")
# Counts larger than these are refused (they would exhaust memory before running).
MAX_SAMPLES = 10_000_000
MAX_WORKERS = 512
MAX_BATCH_SIZE = 4096
MAX_CONFIGURATIONS = 100_000
SCHEDULER_TIMEOUT_S = 5


class BadInputError(InputError):
    """An invocation refused before any work (exit 2)."""


class StudyInterruptedError(Exception):
    """Ctrl-C, with what to tell the user (exit 130)."""


def one_line(text: object) -> str:
    """``text`` on one line (messages of nested errors may hold newlines)."""
    return " ".join(str(text).split())


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (raised, printed by :func:`main`)."""

    def error(self, message: str):
        raise BadInputError(f"{self.prog}: error: {message} (see {self.prog} --help)")


class _HelpFormatter(argparse.HelpFormatter):
    """Every option's help ends with its default, unless it says the default itself."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            "default" in text
            or not action.option_strings
            or action.required
            or action.default in (None, False, "", argparse.SUPPRESS)
        ):
            return text
        return f"{text} (default: %(default)s)"


def number(
    kind: type = float,
    *,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
) -> Callable[[str], float]:
    """An argparse type: a finite ``kind`` (float or int) within the given bounds
    (validation.checked_number)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = text
        try:
            return checked_number(
                value, kind=kind, above=above, at_least=at_least, at_most=at_most, error=InputError
            )
        except InputError:
            raise argparse.ArgumentTypeError(
                f"expected {describe_number(kind, above, at_least, at_most)}, got {text!r}"
            ) from None

    return parse


def _numbers(text: str) -> list[float]:
    """Comma-separated finite numbers (poses, the adaptive gain)."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"expected comma-separated finite numbers (x,y,z,roll,pitch,yaw; x,y,z,theta; or "
            f"x,y,z), got {text!r}"
        )
    return values


def _leg_numbers(text: str) -> list[int]:
    """Comma-separated leg numbers, from 1."""
    try:
        legs = [int(v) for v in text.split(",")]
    except ValueError:
        legs = []
    if not legs or min(legs) < 1:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated leg numbers from 1 (e.g. 1,3,5), got {text!r}"
        )
    return legs


POSITIVE = number(above=0.0)
GAIN = number(above=0.0, at_most=MAX_GAIN)
NON_NEGATIVE = number(at_least=0.0)
SEED = number(int, at_least=0)


# The scenario every flag's default comes from (a --scenario file's values replace them).
DEFAULT_SCENARIO = Scenario()
DEFAULT_RENDERED = RenderedCameraConfig()


def _add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """The scenario's flags. Their defaults are None ("not given"): a --scenario file's values,
    else the Scenario's defaults (stated in each help), hold where a flag is not given."""
    d, r = DEFAULT_SCENARIO, DEFAULT_RENDERED
    parser.add_argument(
        "--scenario",
        default="",
        metavar="FILE.yaml",
        help="scenario file (diagrams.scenario.load_scenario; examples in scenarios/); the flags "
        "below override its values",
    )
    parser.add_argument("--robot", help=f"robot name or robot file (default: {d.robot})")
    parser.add_argument("--law", choices=LAW_NAMES, help=f"control law (default: {d.law.name})")
    parser.add_argument("--gain", type=GAIN, help=f"λ, 1/s (default: {d.law.gain:g})")
    parser.add_argument(
        "--adaptive-gain",
        type=_numbers,
        metavar="L0,LINF,K",
        help="adaptive gain λ(‖e‖) = λ∞ + (λ0 − λ∞) exp(−k‖e‖) instead of --gain",
    )
    parser.add_argument(
        "--no-joint-sensors",
        action="store_true",
        default=None,
        help="no joint sensors: the pose law evaluates D_inv from the measured pose (2.43), the "
        "leg laws from the configuration fitted to the limbs (4.26; 3- and 4-DOF robots)",
    )
    parser.add_argument(
        "--start",
        type=_numbers,
        help="start pose: x,y,z,roll,pitch,yaw (6 DOF), x,y,z,theta (4 DOF) or x,y,z (3 DOF), "
        "m and rad; write --start=-0.1,... for a leading minus sign (default: the robot file's)",
    )
    parser.add_argument("--goal", type=_numbers, help="goal pose, same form (default: the file's)")
    parser.add_argument(
        "--legs",
        type=_leg_numbers,
        metavar="I,J,...",
        help="the legs the leg laws observe, numbered from 1 as in the robot file (the hidden "
        "robot's actuators; needs the joint sensors); default: every leg",
    )
    parser.add_argument(
        "--trial",
        metavar="NAME",
        help="start and goal of one of the robot file's trials (the thesis's experiments, e.g. "
        "par4's essai-1); --start and --goal still win",
    )
    parser.add_argument(
        "--estimates",
        help="robot file with the geometry the controller believes in, of the same robot "
        "(default: the true one)",
    )
    parser.add_argument(
        "--noise-deg",
        type=number(at_least=0.0, at_most=MAX_NOISE_DEG),
        help="limb noise: each limb rotated by a random angle of this amplitude, degrees, at "
        "each camera frame (the thesis's simulations, §4.3.3: 0.2; default: "
        f"{d.noise.limb_noise_deg:g})",
    )
    parser.add_argument(
        "--seed", type=SEED, help=f"seed of the limb noise (default: {d.noise.seed})"
    )
    parser.add_argument(
        "--sampled-camera",
        action="store_true",
        default=None,
        help="analytic camera: hold the features between frames (sampled camera), also without "
        "noise",
    )
    parser.add_argument(
        "--camera",
        choices=CAMERAS,
        help="analytic: exact projection of the legs (default); rendered: Drake renders images "
        "and OpenCV measures the limbs and the target's pose in them (not linearizable)",
    )
    parser.add_argument(
        "--supersampling",
        type=number(int, at_least=1, at_most=MAX_SUPERSAMPLING),
        help="rendered camera: subpixels per pixel side, each pixel their mean (default "
        f"{r.supersampling})",
    )
    parser.add_argument(
        "--supersampling-region",
        choices=SUPERSAMPLING_REGIONS,
        help="rendered camera: where --supersampling applies, the whole image or the target's "
        "window (only when the target is measured); default: where the law measures, the "
        "target's window for the pose law with a pinhole camera, else the whole image",
    )
    parser.add_argument(
        "--renderer",
        choices=RENDER_ENGINES,
        help=f"rendered camera: Drake's render engine, auto (default: {r.renderer}; gl where an "
        "X display is available, else vtk), vtk or gl (faster; needs an X display, e.g. Xvfb)",
    )
    parser.add_argument(
        "--shading",
        choices=SHADINGS,
        help=f"rendered pinhole camera: lit (default: {r.shading}; the engine's lights) or "
        "unlit (each surface its diffuse colour: the same silhouettes, rendered several times "
        "faster)",
    )
    parser.add_argument(
        "--antialiasing",
        choices=ANTIALIASINGS,
        help=f"rendered pinhole camera: supersampling (default: {r.antialiasing}; every "
        "subsample shaded) or multisampling (each pixel shaded once, its subsamples giving "
        "each surface's coverage, as a GPU's MSAA: the supersampled edges at about the "
        "point-sampled shading cost; GL, lit, the whole image)",
    )
    parser.add_argument(
        "--plant",
        choices=PLANTS,
        help="kinematic: the joints follow their set-points exactly (default); dynamic: the "
        "robot file's MultibodyPlant behind velocity-controlled joints",
    )
    parser.add_argument(
        "--no-friction",
        action="store_true",
        default=None,
        help="dynamic plant: leave out the robot file's joint friction",
    )
    parser.add_argument(
        "--frame-rate",
        type=number(above=0.0, at_most=MAX_FRAME_RATE_HZ),
        help="camera frames per s (default: the robot file's)",
    )
    parser.add_argument(
        "--latency-frames",
        type=number(int, at_least=0, at_most=MAX_LATENCY_FRAMES),
        help=f"a sampled or rendered camera's delay, frames (default {d.sampling.latency_frames})",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


# The rendered camera's flags, by their fields in RenderedCameraConfig.
RENDERED_FLAGS = {
    "supersampling": "--supersampling",
    "supersampling_region": "--supersampling-region",
    "renderer": "--renderer",
    "shading": "--shading",
    "antialiasing": "--antialiasing",
}


def _scenario(args: argparse.Namespace) -> Scenario:
    """The scenario of the --scenario file (or the defaults) with the given flags applied;
    flags that cannot apply to the result are refused, naming the flag."""
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    flags = {
        "robot": args.robot,
        "estimated_robot": args.estimates,
        "trial": args.trial,
        "start": args.start,
        "goal": args.goal,
        "law.name": args.law,
        "law.gain": args.gain,
        "law.adaptive_gain": args.adaptive_gain,
        "law.legs": args.legs,
        "law.joint_sensors": False if args.no_joint_sensors else None,
        "noise.limb_noise_deg": args.noise_deg,
        "noise.seed": args.seed,
        "sampling.frame_rate_hz": args.frame_rate,
        "sampling.latency_frames": args.latency_frames,
        "run.duration": getattr(args, "duration", None),
        "run.tolerance": getattr(args, "tolerance", None),
        "run.max_wall_time_s": getattr(args, "max_wall_time", None),
    }
    if args.camera and not isinstance(scenario.camera, CAMERAS[args.camera]):
        flags["camera"] = CAMERAS[args.camera]()
    if args.plant and not isinstance(scenario.plant, PLANTS[args.plant]):
        flags["plant"] = PLANTS[args.plant]()
    scenario = scenario.updated({k: v for k, v in flags.items() if v is not None})
    rendered = scenario.rendered
    for field, flag in RENDERED_FLAGS.items():
        value = getattr(args, field)
        if value is not None:
            if not rendered:
                raise BadInputError(f"{flag} applies to --camera rendered only")
            scenario = scenario.updated({f"camera.{field}": value})
    if args.no_friction:
        if not scenario.dynamic:
            raise BadInputError("--no-friction applies to --plant dynamic only")
        scenario = scenario.updated({"plant.friction": False})
    if args.sampled_camera:
        if rendered:
            raise BadInputError(
                "--sampled-camera is the analytic camera's: a rendered camera is sampled"
            )
        scenario = scenario.updated({"camera.sampled": True})
    if scenario.sampling.latency_frames and not scenario.sampled:
        raise BadInputError(
            "--latency-frames applies to a sampled camera (--sampled-camera) or a rendered one"
        )
    return scenario


def _check_output_folder(path: str, option: str) -> None:
    if path and Path(path).exists() and not Path(path).is_dir():
        raise BadInputError(f"{option} {path}: exists and is not a folder")


def _check_new_file(path: str, option: str, suffixes: tuple[str, ...] = ()) -> None:
    """A file to write: a known suffix, in an existing folder, not a folder itself."""
    if not path:
        return
    target = Path(path)
    if suffixes and target.suffix.lower() not in suffixes:
        raise BadInputError(f"{option} {path}: expected a {' or '.join(suffixes)} file")
    if target.is_dir():
        raise BadInputError(f"{option} {path}: is a folder, expected a file name")
    if not target.resolve().parent.is_dir():
        raise BadInputError(f"{option} {path}: the folder {target.parent} does not exist")


def _check_database(path: str) -> None:
    """--db: an SQLite file, or one to create, in an existing folder."""
    _check_new_file(path, "--db")
    target = Path(path)
    if target.exists():
        with open(target, "rb") as file:
            header = file.read(16)
        if header and header != b"SQLite format 3\x00":
            raise BadInputError(f"--db {path}: exists and is not an SQLite database")
        if not os.access(target, os.R_OK | os.W_OK):
            raise BadInputError(f"--db {path}: not readable and writable")


def json_text(summary: dict) -> str:
    """The ``--json`` output: valid JSON always (non-finite numbers become null)."""
    from drake_servo.analysis.run_data import json_safe

    return json.dumps(json_safe(summary), allow_nan=False)


def _progress(args: argparse.Namespace, total: float, unit: str, label: str):
    from drake_servo.progress import Progress

    return Progress(total, unit, label, enabled=False if args.json else None)


def _run_robots(args: argparse.Namespace) -> tuple[int, str]:
    names = available_robots(variants=True)
    return EXIT_DONE, json.dumps(names) if args.json else "\n".join(names)


def _simulate_verdict(summary: dict) -> tuple[int, str]:
    if summary["failure"]:
        return EXIT_NOT_DONE, f"stopped: {summary['failure']}"
    if not summary["converged"]:
        return EXIT_NOT_DONE, "did not converge within the tolerance"
    return EXIT_DONE, "converged"


def _rendering(summary: dict) -> str:
    """How a rendered run's images were made, for its summary line."""
    s, region = summary["supersampling"], summary["supersampling_region"]
    where = "the whole image" if region == "image" else "the target's window"
    sampling = "point sampling" if s == 1 else f"{summary['antialiasing']} {s} in {where}"
    unlit = ", unlit" if summary["shading"] == "unlit" else ""
    return f" ({summary['renderer'].upper()} renderer{unlit}, {sampling})"


def _run_simulate(args: argparse.Namespace) -> tuple[int, str]:
    from drake_servo.analysis.simulation import simulate

    scenario = _scenario(args)
    if args.video and not scenario.rendered:
        raise BadInputError("--video records the rendered camera's frames: add --camera rendered")
    _check_output_folder(args.out, "--out")
    _check_new_file(args.video, "--video", VIDEO_SUFFIXES)
    _check_new_file(args.replay, "--replay", (".html",))
    setup = resolve(scenario)  # every input checked before anything is run or written
    duration = setup.duration
    meshcat = None
    if args.meshcat:
        from drake_servo.systems.meshcat_view import local_meshcat

        meshcat = local_meshcat()
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    recording = None
    if scenario.rendered and (args.out or args.video):
        from drake_servo.systems.camera_frames import FrameRecording

        if args.out:
            Path(args.out).mkdir(parents=True, exist_ok=True)
        recording = FrameRecording(
            folder=Path(args.out) if args.out else None,
            times=tuple(duration * k / (SAVED_FRAMES - 1) for k in range(SAVED_FRAMES)),
            video=Path(args.video) if args.video else None,
        )
    progress = _progress(args, duration, "simulated s", "simulate")
    try:
        result = simulate(setup, meshcat=meshcat, recording=recording, progress=progress)
    finally:
        progress.close()
    summary = dict(result.summary)
    status, reason = _simulate_verdict(summary)
    summary.update(
        estimates=scenario.estimated_robot or None,
        exit_status=status,
        exit_reason=reason,
        scenario=scenario_yaml(setup.scenario),
    )
    if args.replay:
        from drake_servo.visualization.replay import write_replay

        summary["replay"] = str(write_replay(result, args.replay))
    if args.out:
        from drake_servo.analysis.figures import write_figures
        from drake_servo.analysis.run_data import RUN_FILES, write_run_data

        figures = write_figures(result, args.out, formats=(args.figure_format,))
        summary["figures"] = [str(p) for p in figures]
        summary["data"] = [str(Path(args.out) / name) for name in RUN_FILES]
        write_run_data(result, summary, args.out)
    if args.json:
        return status, json_text(summary)
    s = summary
    lines = [
        f"{s['robot']} / {s['law']} servo"
        + (f" observing legs {','.join(map(str, s['legs']))}" if s["legs"] else "")
        + f", λ = {s['gain']} 1/s, {s['camera']} camera"
        + (_rendering(s) if s["camera"] == "rendered" else "")
        + ", "
        f"{s['simulated_time_s']:.3g} s simulated in {s['wall_time_s']:.3g} s "
        f"({s['integrator_steps']} steps)",
        f"  initial error: {s['initial_translation_error_m'] * 1e3:.3f} mm, "
        f"{s['initial_rotation_error_rad']:.4f} rad",
        f"  final error:   {s['final_translation_error_m']:.3e} m, "
        f"{s['final_rotation_error_rad']:.3e} rad",
    ]
    when = f" in {s['time_to_converge_s']:.3f} s" if s["converged"] else ""
    verdict = "converged" if s["converged"] else "did NOT converge"
    lines.append(f"  {verdict} (tolerance {s['tolerance']:g} m and rad){when}")
    if s["failure"]:
        lines.append(f"  stopped: {s['failure']}")
    elif s["outcome"] == "wrong pose":
        lines.append(
            f"  the features reached their goal (‖e‖ = {s['final_feature_error']:.3g}) at another "
            "pose: an assembly mode of the observed legs, or an estimation bias"
        )
    elif not s["converged"]:
        lines.append(
            f"  the features did not reach their goal: ‖e‖ = {s['final_feature_error']:.3g}"
        )
    for path in [*s.get("figures", []), *s.get("data", []), s.get("replay")]:
        if path:
            lines.append(f"  wrote {path}")
    return status, "\n".join(lines)


def _run_linearize(args: argparse.Namespace) -> tuple[int, str]:
    from drake_servo.analysis.linearization import linearize_at_goal
    from drake_servo.analysis.observability import observability, require_observable
    from drake_servo.analysis.sampled import largest_stable_gain_period, spectral_radius

    scenario = _scenario(args)
    if scenario.noise.limb_noise_deg > 0.0:
        raise BadInputError(
            f"--noise-deg {scenario.noise.limb_noise_deg:g}: noise cannot be linearized; "
            "linearize the "
            "noiseless loop (drop --noise-deg) and study noise with simulate or montecarlo"
        )
    if scenario.rendered:
        raise BadInputError(
            "--camera rendered: a rendered camera's loop cannot be linearized (images, float "
            "only); the analytic camera's loop, which it follows within millimetres, can"
        )
    setup = resolve(scenario)
    require_observable(setup)
    period = 1.0 / setup.frame_rate_hz
    # The continuous-time loop is linearized; the sampled camera's is its discretization.
    linear = linearize_at_goal(
        setup.updated({"camera.sampled": False, "sampling.latency_frames": 0})
    )
    summary = {
        "robot": setup.robot,
        "law": setup.law,
        "gain": setup.gain,
        "goal": setup.goal.tolist(),
        "estimates": scenario.estimated_robot or None,
        **linear.summary(),
        "observability": observability(setup).summary(),
        "sampled": {
            "frame_rate_hz": setup.frame_rate_hz,
            "latency_frames": setup.latency_frames,
            "spectral_radius": spectral_radius(setup, period, setup.latency_frames),
            "largest_stable_gain_period": largest_stable_gain_period(setup, setup.latency_frames),
        },
    }
    status = EXIT_DONE if summary["stable"] else EXIT_NOT_DONE
    summary.update(
        scenario=scenario_yaml(setup.scenario),
        exit_status=status,
        exit_reason="stable at the goal" if summary["stable"] else "unstable at the goal",
    )
    if args.json:
        return status, json_text(summary)
    lines = [
        f"{summary['robot']} / {summary['law']} servo linearized at the goal "
        f"{summary['goal']} (λ = {summary['gain']} 1/s): {summary['state_dimension']} states"
    ]
    lines += [f"  {re:+.9f} {im:+.3e}j" for re, im in summary["eigenvalues"]]
    sampled = summary["sampled"]
    lines.append(
        f"  sampled at {sampled['frame_rate_hz']:g} Hz with {sampled['latency_frames']} "
        f"frame(s) of latency: spectral radius {sampled['spectral_radius']:.6g}, stable up "
        f"to λ·T = {sampled['largest_stable_gain_period']:.4g}"
    )
    lines.append(
        f"  {'stable' if summary['stable'] else 'UNSTABLE'}, "
        f"margin (largest real part) {summary['margin']:.6g} 1/s"
    )
    return status, "\n".join(lines)


def _minimal_leg_sets(setup: ServoSetup, args: argparse.Namespace) -> dict:
    from drake_servo.analysis.observability import minimal_leg_sets, workspace_sample

    if not setup.law.observes_legs:
        raise BadInputError("--minimal-leg-sets: the pose law observes the target, not the legs")
    workspace = workspace_sample(setup, args.workspace_samples, args.seed)
    return {
        "minimal_leg_sets": {
            "at_the_goal": minimal_leg_sets(setup, setup.goal),
            f"over_{len(workspace)}_workspace_configurations": minimal_leg_sets(setup, workspace),
        }
    }


def _assembly_modes(setup: ServoSetup, args: argparse.Namespace) -> dict:
    from drake_servo.analysis.assembly_modes import assembly_modes

    if not setup.law.observes_legs:
        raise BadInputError("--assembly-modes: the pose law observes the target, not the legs")
    legs = setup.observed_legs or tuple(range(setup.model.leg_count))
    try:
        modes = assembly_modes(setup, setup.goal, legs, starts=args.starts, seed=args.seed)
    except ValueError as error:
        raise BadInputError(f"--assembly-modes: {one_line(error)}") from None
    return {
        "assembly_modes": {
            "count": len(modes.poses),
            "poses": modes.poses.tolist(),
            "within_joint_ranges": modes.within_ranges.tolist(),
            "legs_in_image": modes.legs_in_image.tolist(),
            "hits": modes.hits.tolist(),
            "starts": modes.starts,
        }
    }


def _run_observability(args: argparse.Namespace) -> tuple[int, str]:
    from drake_servo.analysis.observability import observability

    setup = resolve(_scenario(args))
    report = observability(setup)
    status = EXIT_DONE if report.observable else EXIT_NOT_DONE
    summary = {
        "robot": setup.robot,
        "law": setup.law,
        "goal": setup.goal.tolist(),
        "observable": report.observable,
        **report.summary(),
        **(_minimal_leg_sets(setup, args) if args.minimal_leg_sets else {}),
        **(_assembly_modes(setup, args) if args.assembly_modes else {}),
        "scenario": scenario_yaml(setup.scenario),
        "exit_status": status,
        "exit_reason": "full rank" if report.observable else "rank-deficient",
    }
    if args.json:
        return status, json_text(summary)
    lines = [
        f"{setup.robot} / {setup.law} law"
        + (f" observing legs {','.join(map(str, report.legs))}" if report.legs else "")
        + f" at the goal {summary['goal']}: rank {report.rank} of {report.dof}",
        "  singular values: " + ", ".join(f"{v:.4g}" for v in report.singular_values),
    ]
    if not report.observable:
        lines.append(f"  unobservable motions (coordinate rates): {report.describe()}")
    if "assembly_modes" in summary:
        modes = summary["assembly_modes"]
        lines.append(
            f"  {modes['count']} assembly mode(s) with the goal's features "
            f"({modes['starts']} starts):"
        )
        for pose, within, seen in zip(
            modes["poses"], modes["within_joint_ranges"], modes["legs_in_image"], strict=True
        ):
            joints = "joints in range" if within else "a joint out of range"
            image = "observed legs in the image" if seen else "a leg out of the image"
            flags = f"{joints}, {image}"
            lines.append("    [" + ", ".join(f"{v:.6g}" for v in pose) + f"]: {flags}")
    for where, sets in summary.get("minimal_leg_sets", {}).items():
        listed = ", ".join("{" + ",".join(map(str, legs)) + "}" for legs in sets) or "none"
        lines.append(f"  minimal leg sets of full rank {where.replace('_', ' ')}: {listed}")
    return status, "\n".join(lines)


def _dask_executor(address: str):
    try:
        from dask.distributed import Client
    except ImportError:
        raise BadInputError(
            "--scheduler needs Dask: pip install 'drake-servo[distributed]'"
        ) from None
    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT_S).get_executor()
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        raise BadInputError(
            f"--scheduler {address}: no Dask scheduler answered within {SCHEDULER_TIMEOUT_S} s "
            f"({one_line(error)})"
        ) from None


def _run_montecarlo(args: argparse.Namespace) -> tuple[int, str]:
    from drake_servo.analysis.montecarlo import (
        MonteCarloStudy,
        ParameterErrors,
        StudyStore,
        check_export_path,
        run_study,
    )

    if args.scheduler and args.workers is not None:
        raise BadInputError(
            "--workers sets a local pool: with --scheduler, the cluster's workers run"
        )
    if args.export:
        check_export_path(args.export)
        _check_new_file(args.export, "--export")
    _check_database(args.db)
    if args.no_friction and args.plant != "dynamic":
        raise BadInputError("--no-friction applies to --plant dynamic only")
    dynamic = args.plant == "dynamic"
    study = MonteCarloStudy(
        robot=args.robot,
        law=args.law,
        samples=args.samples,
        seed=args.seed,
        gain=args.gain,
        duration=args.duration,
        tolerance=args.tolerance,
        joint_sensors=not args.no_joint_sensors,
        legs=args.legs or [],
        limb_noise_deg=args.noise_deg,
        errors=ParameterErrors(
            base_point_m=args.base_point_error,
            camera_position_m=args.camera_position_error,
            camera_rotation_rad=args.camera_rotation_error,
            focal_relative=args.focal_error,
        ),
        plant=args.plant,
        friction=not args.no_friction,
        **({"batch_size": args.batch_size or 1} if args.batch_size or dynamic else {}),
    )
    resolve(study.scenario())  # the study's options, checked before the database is touched
    executor = _dask_executor(args.scheduler) if args.scheduler else None
    progress = _progress(args, study.samples, "samples", "montecarlo")
    try:
        summary = run_study(
            study,
            args.db,
            executor=executor,
            workers=args.workers or 1,
            resume=args.resume,
            progress=progress,
        )
    except KeyboardInterrupt:
        progress.close()
        store = StudyStore(args.db)
        stored = len(store.completed(store.study_id(study, resume=True)))
        again = shlex.join(["drake-servo", *(a for a in args.argv if a != "--resume"), "--resume"])
        raise StudyInterruptedError(
            f"drake-servo montecarlo: interrupted; {stored} of {study.samples} samples are stored "
            f"in {args.db}; finish the study with: {again}"
        ) from None
    progress.close()
    if args.export:
        store = StudyStore(args.db)
        store.export(store.study_id(study, resume=True), args.export)
    status = EXIT_DONE if summary["completed"] == study.samples else EXIT_NOT_DONE
    summary.update(
        db=args.db,
        tolerance=study.tolerance,
        exit_status=status,
        exit_reason="every sample stored" if status == EXIT_DONE else "samples missing",
    )
    if args.json:
        return status, json_text(summary)
    t, r = summary["final_translation_error_m"], summary["final_rotation_error_rad"]

    def g(value) -> str:
        return "n/a" if value is None else f"{value:.3g}"

    return status, "\n".join(
        [
            f"{summary['robot']} / {summary['law']}: {summary['completed']}/{summary['samples']}"
            f" samples, {100 * summary['converged_fraction']:.1f} % converged (tolerance "
            f"{study.tolerance:g}), {100 * summary['linearized_stable_fraction']:.1f} % "
            "linearly stable",
            "  outcomes: "
            + ", ".join(f"{count} {name}" for name, count in summary["outcomes"].items()),
            f"  final translation error p50/p95/max: {g(t['p50'])} / {g(t['p95'])} / "
            f"{g(t['max'])} m; rotation {g(r['p50'])} / {g(r['p95'])} / {g(r['max'])} rad",
            f"  {summary['samples_per_second']:.2f} samples/s; results in {args.db}",
        ]
    )


def _run_calibrate(args: argparse.Namespace) -> tuple[int, str]:
    from drake_servo.analysis.identification import calibrate, write_robot_file

    if args.supersampling is not None and args.camera != "rendered":
        raise BadInputError("--supersampling applies to --camera rendered only")
    _check_new_file(args.out, "--out", (".yaml", ".yml"))
    if Path(args.out).exists():
        raise BadInputError(f"--out {args.out}: exists; calibrate does not overwrite a robot file")
    progress = _progress(args, args.configurations, "configurations", "calibrate")
    try:
        identified, report = calibrate(
            args.robot,
            args.method,
            args.configurations,
            args.noise_deg,
            args.seed,
            pose_noise_m=args.pose_noise_m,
            pose_noise_rad=args.pose_noise_rad,
            offset_model=args.offset_model,
            camera_kind=args.camera,
            supersampling=args.supersampling or 2,
            progress=progress,
        )
    finally:
        progress.close()
    write_robot_file(identified, report, args.out)
    summary = {**report.summary(), "out": args.out, "exit_status": EXIT_DONE}
    if args.json:
        return EXIT_DONE, json_text(summary)
    return EXIT_DONE, (
        f"{args.robot}: {args.method} identification from {args.configurations} "
        f"configurations, rms residual {report.rms_residual:.3g} m, largest parameter "
        f"error {report.max_parameter_error_m:.3g} m; wrote {args.out}"
    )


def parser() -> argparse.ArgumentParser:
    """The command-line parser (also used to document the CLI)."""
    formatting = {"formatter_class": _HelpFormatter, "epilog": EXIT_STATUS}
    root = _Parser(
        prog="drake-servo",
        description="Vision-based control of parallel robots on Drake.",
        **formatting,
    )
    root.add_argument("--version", action="version", version=f"drake-servo {__version__}")
    commands = root.add_subparsers(dest="command", required=True)

    robots = commands.add_parser("robots", help="list the shipped robot files", **formatting)
    robots.add_argument("--json", action="store_true", help="print a JSON list")
    robots.set_defaults(run=_run_robots)

    simulate = commands.add_parser(
        "simulate", help="simulate the closed loop and summarise it", **formatting
    )
    _add_scenario_options(simulate)
    simulate.add_argument(
        "--duration", type=POSITIVE, default=None, help="simulated s (default 15/λ)"
    )
    simulate.add_argument(
        "--tolerance",
        type=POSITIVE,
        default=None,
        help="converged when the final pose error is below this, in m and in rad (default "
        f"{DEFAULT_TOLERANCE:g} with the analytic camera, {RENDERED_TOLERANCE:g} with the "
        "rendered one: what its pixels measure)",
    )
    simulate.add_argument(
        "--max-wall-time",
        type=POSITIVE,
        default=None,
        metavar="S",
        help="stop the run after S s of wall time (reported as stopped; default: no limit)",
    )
    simulate.add_argument(
        "--out",
        default="",
        help="folder for the figures, the camera views camera_view_*, the logged signals "
        "(run.csv, run.parquet) and summary.json (rendered camera: also frames "
        "camera_frame_*.png with the measured features drawn)",
    )
    simulate.add_argument(
        "--figure-format", default="png", choices=("png", "svg"), help="format of the figures"
    )
    simulate.add_argument(
        "--video",
        default="",
        metavar="FILE.mp4|FILE.avi",
        help="rendered camera: a video of every frame with the measured features drawn",
    )
    simulate.add_argument(
        "--meshcat", action="store_true", help="draw the run live in Meshcat (localhost only)"
    )
    simulate.add_argument(
        "--replay", default="", metavar="FILE.html", help="write a self-contained HTML replay"
    )
    simulate.set_defaults(run=_run_simulate)

    linearize = commands.add_parser(
        "linearize",
        help="linearize the closed loop at the goal (with --sampled-camera, also its sampled "
        "loop); no noise",
        **formatting,
    )
    _add_scenario_options(linearize)
    linearize.set_defaults(run=_run_linearize)

    montecarlo = commands.add_parser(
        "montecarlo",
        help="Monte Carlo study of robustness to calibration errors and noise",
        **formatting,
    )
    montecarlo.add_argument("--robot", default="gough-stewart", help="robot name or robot file")
    montecarlo.add_argument("--law", default="limbs", choices=LAW_NAMES, help="control law")
    montecarlo.add_argument("--gain", type=GAIN, default=1.0, help="λ, 1/s")
    montecarlo.add_argument(
        "--samples",
        type=number(int, at_least=1, at_most=MAX_SAMPLES),
        default=100,
        help="number of samples",
    )
    montecarlo.add_argument(
        "--seed", type=SEED, default=0, help="the study's seed: sample i draws from (seed, i)"
    )
    montecarlo.add_argument("--db", required=True, help="SQLite file of the results")
    montecarlo.add_argument(
        "--workers",
        type=number(int, at_least=1, at_most=MAX_WORKERS),
        default=None,
        help="local worker processes (default 1; a serial study runs in one child process)",
    )
    montecarlo.add_argument(
        "--batch-size",
        type=number(int, at_least=1, at_most=MAX_BATCH_SIZE),
        default=None,
        help="samples integrated together, evaluated at once by the blocks (default 64; 1: "
        "one by one)",
    )
    montecarlo.add_argument("--scheduler", default="", help="a Dask scheduler's address")
    montecarlo.add_argument("--resume", action="store_true", help="finish an interrupted study")
    montecarlo.add_argument(
        "--duration", type=POSITIVE, default=None, help="simulated s per sample (default 15/λ)"
    )
    montecarlo.add_argument(
        "--tolerance",
        type=POSITIVE,
        default=1e-4,
        help="converged when the final pose error is below this, m and rad (default 1e-4, not "
        "simulate's 1e-6: a study integrates at accuracy 1e-6, see docs/montecarlo.md)",
    )
    montecarlo.add_argument(
        "--base-point-error",
        type=NON_NEGATIVE,
        default=0.01,
        help="σ of each base-point coordinate, m",
    )
    montecarlo.add_argument("--camera-position-error", type=NON_NEGATIVE, default=0.0, help="σ, m")
    montecarlo.add_argument(
        "--camera-rotation-error", type=NON_NEGATIVE, default=0.0, help="σ, rad"
    )
    montecarlo.add_argument(
        "--focal-error", type=number(at_least=0.0, at_most=0.5), default=0.0, help="relative σ"
    )
    montecarlo.add_argument(
        "--noise-deg",
        type=number(at_least=0.0, at_most=90.0),
        default=0.0,
        help="limb noise amplitude, degrees",
    )
    montecarlo.add_argument(
        "--no-joint-sensors", action="store_true", help="as simulate's --no-joint-sensors"
    )
    montecarlo.add_argument(
        "--legs", type=_leg_numbers, default=None, metavar="I,J,...", help="as simulate's --legs"
    )
    montecarlo.add_argument(
        "--plant",
        default="kinematic",
        choices=PLANTS,
        help="as simulate's --plant; on the dynamic plant each sample runs alone (default "
        "--batch-size 1) and its margin is its loop's on the kinematic plant",
    )
    montecarlo.add_argument(
        "--no-friction", action="store_true", help="as simulate's --no-friction"
    )
    montecarlo.add_argument(
        "--export", default="", metavar="FILE", help="also write the samples to a .csv or .parquet"
    )
    montecarlo.add_argument("--json", action="store_true", help="print one JSON object")
    montecarlo.set_defaults(run=_run_montecarlo)

    calibrate = commands.add_parser(
        "calibrate",
        help="identify the geometry from simulated vision measurements",
        **formatting,
    )
    calibrate.add_argument("--robot", default="gough-stewart", help="robot name or robot file")
    calibrate.add_argument(
        "--method",
        default="joint-invariant",
        choices=("pose-joint", "joint-invariant", "nacelle"),
        help="identification method",
    )
    calibrate.add_argument(
        "--configurations",
        type=number(int, at_least=1, at_most=MAX_CONFIGURATIONS),
        default=64,
        help="configurations measured",
    )
    calibrate.add_argument(
        "--noise-deg",
        type=number(at_least=0.0, at_most=90.0),
        default=0.0,
        help="limb noise amplitude, degrees",
    )
    calibrate.add_argument(
        "--pose-noise-m", type=NON_NEGATIVE, default=0.0, help="σ of the measured pose, m"
    )
    calibrate.add_argument(
        "--pose-noise-rad", type=NON_NEGATIVE, default=0.0, help="σ of the measured pose, rad"
    )
    calibrate.add_argument(
        "--offset-model",
        default="thesis",
        choices=("thesis", "free"),
        help="nacelle: offsets γ x_b − H z_p (4.29) or a free vector",
    )
    calibrate.add_argument(
        "--camera",
        default="analytic",
        choices=CAMERAS,
        help="analytic: limbs and target poses computed (plus the noise options); rendered: "
        "measured in images rendered by Drake",
    )
    calibrate.add_argument(
        "--supersampling",
        type=number(int, at_least=1, at_most=MAX_SUPERSAMPLING),
        default=None,
        help="rendered camera: subpixels per side (default 2)",
    )
    calibrate.add_argument(
        "--seed", type=SEED, default=0, help="seed of the configurations and noise"
    )
    calibrate.add_argument("--out", required=True, help="robot file to write (.yaml, new)")
    calibrate.add_argument("--json", action="store_true", help="print one JSON object")
    calibrate.set_defaults(run=_run_calibrate)

    observe = commands.add_parser(
        "observability",
        help="rank and unobservable motions of a law's interaction matrix",
        **formatting,
    )
    _add_scenario_options(observe)
    observe.add_argument(
        "--minimal-leg-sets",
        action="store_true",
        help="also list the minimal leg sets that keep a leg law's full rank, at the goal and "
        "over a sample of the workspace about it",
    )
    observe.add_argument(
        "--workspace-samples",
        type=number(int, at_least=1, at_most=10_000),
        default=50,
        help="configurations of that sample (±5 cm, ±0.1 rad about the goal; reachable, "
        "regular, every leg seen; seed --seed)",
    )
    observe.add_argument(
        "--assembly-modes",
        action="store_true",
        help="also find the assembly modes at the goal: the platform poses whose observed legs "
        "have the goal's features (multi-start least squares, every one verified)",
    )
    observe.add_argument(
        "--starts",
        type=number(int, at_least=1, at_most=100_000),
        default=512,
        help="starts of the assembly-mode search (a Sobol sample of the workspace box)",
    )
    observe.set_defaults(run=_run_observability)
    return root


def _write_log(text: str) -> str:
    handle, path = tempfile.mkstemp(prefix="drake-servo-", suffix=".log")
    with os.fdopen(handle, "w") as log:
        log.write(text)
    return path


def _print(text: str) -> None:
    """Print to stdout; a reader that went away (``| head``) is not an error."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"drake-servo: warning: {one_line(message)}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns its exit status (EXIT_STATUS)."""
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warning
        argv = list(sys.argv[1:] if argv is None else argv)
        try:
            args = parser().parse_args(argv)
            args.argv = argv
        except SystemExit as done:  # --help, --version
            return int(done.code or 0)
        except BadInputError as error:
            print(one_line(error), file=sys.stderr)
            return EXIT_BAD_INPUT
        try:
            status, text = args.run(args)
        except InputError as error:
            print(f"drake-servo {args.command}: error: {one_line(error)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except StudyInterruptedError as interrupted:
            print(f"\n{interrupted}", file=sys.stderr)
            return EXIT_INTERRUPTED
        except KeyboardInterrupt:
            print(f"\ndrake-servo {args.command}: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except Exception as error:
            log = _write_log(traceback.format_exc())
            print(
                f"drake-servo {args.command}: internal error (a bug, please report it): "
                f"{type(error).__name__}: {one_line(error)}; traceback in {log}",
                file=sys.stderr,
            )
            return EXIT_INTERNAL_ERROR
        _print(text)
        return status


if __name__ == "__main__":
    sys.exit(main())
