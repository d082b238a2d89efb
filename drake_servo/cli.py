"""The ``drake-servo`` command: list robots, simulate a servo loop, linearize it at the goal."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from drake_servo.diagrams.scenario import (
    CAMERAS,
    DEFAULT_TOLERANCE,
    LAWS,
    Scenario,
    make_setup,
)
from drake_servo.robots.description import RobotFileError, available_robots
from drake_servo.robots.model import SingularConfigurationError, UnreachablePoseError

USER_ERRORS = (RobotFileError, UnreachablePoseError, SingularConfigurationError, ValueError)
# Rendered camera with --out: frames written at the start, the end and evenly between.
SAVED_FRAMES = 5


def _pose(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers (x,y,z,roll,pitch,yaw; x,y,z,theta; or x,y,z), "
            f"got {text!r}"
        ) from None


def _add_scenario_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", default="gough-stewart", help="robot name or robot file")
    parser.add_argument("--law", default="limbs", choices=LAWS, help="control law")
    parser.add_argument("--gain", type=float, default=1.0, help="λ in 1/s (default 1)")
    parser.add_argument(
        "--adaptive-gain",
        type=_pose,
        default=None,
        metavar="L0,LINF,K",
        help="adaptive gain λ(‖e‖) = λ∞ + (λ0 − λ∞) exp(−k‖e‖) instead of --gain",
    )
    parser.add_argument(
        "--no-joint-sensors",
        action="store_true",
        help="no joint sensors: the pose law evaluates D_inv from the measured pose (2.43), the "
        "leg laws from the configuration fitted to the limbs (4.26; 3- and 4-DOF robots)",
    )
    parser.add_argument(
        "--start",
        type=_pose,
        default=None,
        help="start pose: x,y,z,roll,pitch,yaw (6 DOF), x,y,z,theta (4 DOF) or x,y,z (3 DOF), "
        "m and rad; write --start=-0.1,... for a leading minus sign (default: the robot file's)",
    )
    parser.add_argument("--goal", type=_pose, default=None, help="goal pose, same form")
    parser.add_argument(
        "--estimates",
        default="",
        help="robot file with the geometry the controller believes in (default: the true one)",
    )
    parser.add_argument(
        "--noise-deg",
        type=float,
        default=0.0,
        help="limb noise: each limb rotated by a random angle of this amplitude (thesis: 0.2)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the limb noise")
    parser.add_argument(
        "--sampled-camera",
        action="store_true",
        help="hold the features between frames (sampled camera), also without noise",
    )
    parser.add_argument(
        "--camera",
        default="analytic",
        choices=CAMERAS,
        help="analytic: exact projection of the legs; rendered: Drake renders images and OpenCV "
        "measures the limbs and the target's pose in them (not linearizable)",
    )
    parser.add_argument(
        "--supersampling",
        type=int,
        default=2,
        help="rendered camera: subpixels per pixel side (each pixel their mean)",
    )
    parser.add_argument(
        "--frame-rate",
        type=float,
        default=None,
        help="camera frames per s (default: the robot file's)",
    )
    parser.add_argument(
        "--latency-frames", type=int, default=0, help="sampled or rendered camera's delay"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _scenario(args: argparse.Namespace) -> Scenario:
    return Scenario(
        robot=args.robot,
        law=args.law,
        gain=args.gain,
        adaptive_gain=args.adaptive_gain or [],
        joint_sensors=not args.no_joint_sensors,
        limb_noise_deg=args.noise_deg,
        noise_seed=args.seed,
        sampled_camera=args.sampled_camera,
        camera=args.camera,
        supersampling=args.supersampling,
        frame_rate_hz=args.frame_rate,
        latency_frames=args.latency_frames,
        duration=getattr(args, "duration", None),
        start=args.start or [],
        goal=args.goal or [],
        tolerance=getattr(args, "tolerance", DEFAULT_TOLERANCE),
        estimated_robot=args.estimates,
    )


def _run_robots(args: argparse.Namespace) -> int:
    names = available_robots()
    print(json.dumps(names) if args.json else "\n".join(names))
    return 0


def _run_simulate(args: argparse.Namespace) -> int:
    from drake_servo.analysis.simulation import simulate

    meshcat = None
    if args.meshcat:
        from drake_servo.visualization.meshcat_view import local_meshcat

        meshcat = local_meshcat()
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    scenario = _scenario(args)
    recording = None
    if scenario.camera == "rendered" and (args.out or args.video):
        from drake_servo.diagrams.scenario import default_duration
        from drake_servo.visualization.camera_frames import FrameRecording

        if args.out:
            Path(args.out).mkdir(parents=True, exist_ok=True)
        duration = default_duration(scenario)
        recording = FrameRecording(
            folder=Path(args.out) if args.out else None,
            times=tuple(duration * k / (SAVED_FRAMES - 1) for k in range(SAVED_FRAMES)),
            video=Path(args.video) if args.video else None,
        )
    result = simulate(scenario, meshcat=meshcat, recording=recording)
    summary = dict(result.summary)
    if args.replay:
        from drake_servo.visualization.replay import write_replay

        summary["replay"] = str(write_replay(result, args.replay))
    if args.out:
        from drake_servo.analysis.figures import write_figures

        figures = write_figures(result, args.out, formats=(args.figure_format,))
        summary["figures"] = [str(p) for p in figures]
    if args.json:
        print(json.dumps(summary))
    else:
        s = summary
        print(
            f"{s['robot']} / {s['law']} servo, λ = {s['gain']} 1/s, {s['simulated_time_s']:.3g} s "
            f"simulated in {s['wall_time_s']:.3g} s ({s['integrator_steps']} steps)"
        )
        print(
            f"  initial error: {s['initial_translation_error_m'] * 1e3:.3f} mm, "
            f"{s['initial_rotation_error_rad']:.4f} rad"
        )
        print(
            f"  final error:   {s['final_translation_error_m']:.3e} m, "
            f"{s['final_rotation_error_rad']:.3e} rad"
        )
        verdict = "converged" if s["converged"] else "did NOT converge"
        when = f" in {s['time_to_converge_s']:.3f} s" if s["converged"] else ""
        print(f"  {verdict} (tolerance {s['tolerance']:g} m and rad){when}")
        if s["failure"]:
            print(f"  stopped: {s['failure']}")
        for path in [*summary.get("figures", []), summary.get("replay")]:
            if path:
                print(f"  wrote {path}")
    return 0 if summary["failure"] is None else 1


def _run_linearize(args: argparse.Namespace) -> int:
    from drake_servo.analysis.linearization import linearize_at_goal
    from drake_servo.analysis.observability import observability, require_observable

    setup = make_setup(_scenario(args))
    require_observable(setup)
    from drake_servo.analysis.sampled import largest_stable_gain_period, spectral_radius

    period = 1.0 / setup.frame_rate_hz
    summary = {
        "robot": setup.robot,
        "law": setup.law,
        "gain": setup.gain,
        "goal": setup.goal.tolist(),
        **linearize_at_goal(setup).summary(),
        "observability": observability(setup).summary(),
        "sampled": {
            "frame_rate_hz": setup.frame_rate_hz,
            "latency_frames": setup.latency_frames,
            "spectral_radius": spectral_radius(setup, period, setup.latency_frames),
            "largest_stable_gain_period": largest_stable_gain_period(setup, setup.latency_frames),
        },
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{summary['robot']} / {summary['law']} servo linearized at the goal "
            f"{summary['goal']} (λ = {summary['gain']} 1/s): "
            f"{summary['state_dimension']} states"
        )
        for re, im in summary["eigenvalues"]:
            print(f"  {re:+.9f} {im:+.3e}j")
        sampled = summary["sampled"]
        print(
            f"  sampled at {sampled['frame_rate_hz']:g} Hz with {sampled['latency_frames']} "
            f"frame(s) of latency: spectral radius {sampled['spectral_radius']:.6g}, stable up "
            f"to λ·T = {sampled['largest_stable_gain_period']:.4g}"
        )
        print(
            f"  {'stable' if summary['stable'] else 'UNSTABLE'}, "
            f"margin (largest real part) {summary['margin']:.6g} 1/s"
        )
    return 0


def _run_observability(args: argparse.Namespace) -> int:
    from drake_servo.analysis.observability import observability

    setup = make_setup(_scenario(args))
    report = observability(setup)
    summary = {
        "robot": setup.robot,
        "law": setup.law,
        "goal": setup.goal.tolist(),
        "observable": report.observable,
        **report.summary(),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{setup.robot} / {setup.law} law at the goal {summary['goal']}: rank "
            f"{report.rank} of {report.dof}"
        )
        print("  singular values: " + ", ".join(f"{v:.4g}" for v in report.singular_values))
        if not report.observable:
            print(f"  unobservable motions (coordinate rates): {report.describe()}")
    return 0


def _run_montecarlo(args: argparse.Namespace) -> int:
    from drake_servo.analysis.montecarlo import (
        MonteCarloStudy,
        ParameterErrors,
        StudyStore,
        check_export_path,
        run_study,
    )

    if args.export:
        check_export_path(args.export)

    study = MonteCarloStudy(
        robot=args.robot,
        law=args.law,
        samples=args.samples,
        seed=args.seed,
        gain=args.gain,
        duration=args.duration,
        tolerance=args.tolerance,
        joint_sensors=not args.no_joint_sensors,
        limb_noise_deg=args.noise_deg,
        errors=ParameterErrors(
            base_point_m=args.base_point_error,
            camera_position_m=args.camera_position_error,
            camera_rotation_rad=args.camera_rotation_error,
            focal_relative=args.focal_error,
        ),
        **({"batch_size": args.batch_size} if args.batch_size else {}),
    )
    executor = None
    if args.scheduler:
        from dask.distributed import Client

        executor = Client(args.scheduler).get_executor()
    summary = run_study(study, args.db, executor=executor, workers=args.workers, resume=args.resume)
    if args.export:
        store = StudyStore(args.db)
        store.export(store.study_id(study, resume=True), args.export)
    if args.json:
        print(json.dumps(summary))
    else:
        t, r = summary["final_translation_error_m"], summary["final_rotation_error_rad"]
        print(
            f"{summary['robot']} / {summary['law']}: {summary['completed']}/{summary['samples']}"
            f" samples, {100 * summary['converged_fraction']:.1f} % converged, "
            f"{100 * summary['linearized_stable_fraction']:.1f} % linearly stable"
        )
        print(
            f"  final translation error p50/p95/max: {t['p50']:.3g} / {t['p95']:.3g} / "
            f"{t['max']:.3g} m; rotation {r['p50']:.3g} / {r['p95']:.3g} / {r['max']:.3g} rad"
        )
        print(f"  {summary['samples_per_second']:.2f} samples/s; results in {args.db}")
    return 0


def _run_calibrate(args: argparse.Namespace) -> int:
    from drake_servo.analysis.identification import calibrate, write_robot_file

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
        supersampling=args.supersampling,
    )
    write_robot_file(identified, report, args.out)
    summary = {**report.summary(), "out": args.out}
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{args.robot}: {args.method} identification from {args.configurations} "
            f"configurations, rms residual {report.rms_residual:.3g} m, largest parameter "
            f"error {report.max_parameter_error_m:.3g} m; wrote {args.out}"
        )
    return 0


def parser() -> argparse.ArgumentParser:
    """The command-line parser (also used to document the CLI)."""
    root = argparse.ArgumentParser(
        prog="drake-servo", description="Vision-based control of parallel robots on Drake."
    )
    commands = root.add_subparsers(dest="command", required=True)

    robots = commands.add_parser("robots", help="list the shipped robot files")
    robots.add_argument("--json", action="store_true")
    robots.set_defaults(run=_run_robots)

    simulate = commands.add_parser("simulate", help="simulate the closed loop and summarise it")
    _add_scenario_options(simulate)
    simulate.add_argument("--duration", type=float, default=None, help="s (default 15/λ)")
    simulate.add_argument(
        "--tolerance",
        type=float,
        default=DEFAULT_TOLERANCE,
        help="converged when the final pose error is below this, in m and in rad (default 1e-6)",
    )
    simulate.add_argument(
        "--out",
        default="",
        help="folder for the figures and the camera views camera_view_* (rendered camera: also "
        "frames camera_frame_*.png with the measured features drawn)",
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

    linearize = commands.add_parser("linearize", help="linearize the closed loop at the goal")
    _add_scenario_options(linearize)
    linearize.set_defaults(run=_run_linearize)

    montecarlo = commands.add_parser(
        "montecarlo", help="Monte Carlo study of robustness to calibration errors and noise"
    )
    montecarlo.add_argument("--robot", default="gough-stewart", help="robot name or robot file")
    montecarlo.add_argument("--law", default="limbs", choices=LAWS)
    montecarlo.add_argument("--gain", type=float, default=1.0)
    montecarlo.add_argument("--samples", type=int, default=100)
    montecarlo.add_argument("--seed", type=int, default=0)
    montecarlo.add_argument("--db", required=True, help="SQLite file of the results")
    montecarlo.add_argument("--workers", type=int, default=1, help="local processes")
    montecarlo.add_argument(
        "--batch-size",
        type=int,
        default=None,
        help="samples integrated together, evaluated at once by the blocks (default 32; 1: "
        "one by one)",
    )
    montecarlo.add_argument("--scheduler", default="", help="a Dask scheduler's address")
    montecarlo.add_argument("--resume", action="store_true", help="finish an interrupted study")
    montecarlo.add_argument("--duration", type=float, default=None, help="s (default 15/λ)")
    montecarlo.add_argument("--tolerance", type=float, default=1e-4, help="m and rad")
    montecarlo.add_argument(
        "--base-point-error", type=float, default=0.01, help="σ of each base-point coordinate, m"
    )
    montecarlo.add_argument("--camera-position-error", type=float, default=0.0, help="σ, m")
    montecarlo.add_argument("--camera-rotation-error", type=float, default=0.0, help="σ, rad")
    montecarlo.add_argument("--focal-error", type=float, default=0.0, help="relative σ")
    montecarlo.add_argument("--noise-deg", type=float, default=0.0, help="limb noise amplitude")
    montecarlo.add_argument("--no-joint-sensors", action="store_true")
    montecarlo.add_argument(
        "--export", default="", metavar="FILE", help="also write the samples to a .csv or .parquet"
    )
    montecarlo.add_argument("--json", action="store_true")
    montecarlo.set_defaults(run=_run_montecarlo)

    calibrate = commands.add_parser(
        "calibrate", help="identify the geometry from simulated vision measurements"
    )
    calibrate.add_argument("--robot", default="gough-stewart")
    calibrate.add_argument(
        "--method", default="joint-invariant", choices=("pose-joint", "joint-invariant", "nacelle")
    )
    calibrate.add_argument("--configurations", type=int, default=64)
    calibrate.add_argument("--noise-deg", type=float, default=0.0, help="limb noise amplitude")
    calibrate.add_argument("--pose-noise-m", type=float, default=0.0, help="σ of the pose, m")
    calibrate.add_argument("--pose-noise-rad", type=float, default=0.0, help="σ, rad")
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
        "--supersampling", type=int, default=2, help="rendered camera: subpixels per side"
    )
    calibrate.add_argument("--seed", type=int, default=0)
    calibrate.add_argument("--out", required=True, help="robot file to write")
    calibrate.add_argument("--json", action="store_true")
    calibrate.set_defaults(run=_run_calibrate)

    observe = commands.add_parser(
        "observability", help="rank and unobservable motions of a law's interaction matrix"
    )
    _add_scenario_options(observe)
    observe.set_defaults(run=_run_observability)
    return root


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except USER_ERRORS as error:
        print(f"drake-servo: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
