"""Benchmark of the rendered camera, the feature extraction and the rendered closed loop (not a
test): frames per second at 640×480 and 1024×780, with the cost of each block per frame, on one
core (or both: ``--cores 2``, where Mesa's llvmpipe rasterizes on two threads).

    python benchmarks/rendering_speed.py [--frames 90] [--renderer auto|vtk|gl] [--cores 1|2]
        [--json]

The Gough-Stewart platform moves from the robot file's start pose to its goal; each frame is
posed, rendered (RgbdSensor, RenderEngineVtk or, with ``--renderer gl`` and an X display,
RenderEngineGl; "auto" takes GL where a display runs), converted to grey and tracked from the
previous frame (lost legs restarted from the prediction at the previous pose). The 640×480 camera
is the thesis's camera scaled to 640 px wide (same field of view across, cropped to 480 rows). A
second figure runs the same motion through the Drake systems (rendered camera → LimbExtractor, 30
frames/s) with the Simulator, which adds the framework's own overhead. The target's pose (dots
+ PnP) is timed on the same frames. Last, the whole rendered closed loop (render, extraction,
controller, IK, plant; ``drake-servo simulate --camera rendered``) of the Gough-Stewart runs
``--frames`` frames at 30 frames/s at both sizes: the limb law with point sampling and with
supersampling 2 (its default, over the whole image), lit and unlit (``--shading unlit``), with
GL also multisampled 2 (``--antialiasing multisampling``: each pixel shaded once, its 2 × 2
subsamples' labels giving the coverage), the pose law with supersampling 2 over the target's
window (its default), lit and unlit, and over the whole image.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import statistics
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    resolve,
)
from drake_servo.features.limb_tracking import restart_invalid, track_limbs
from drake_servo.features.target_detection import estimate_target_pose
from drake_servo.math.scalar import kernels_disabled
from drake_servo.rendering.engines import RENDER_ENGINES, resolve_render_engine
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.limb_extractor import LimbExtractor, grey_image, predicted_limb_tracks
from drake_servo.systems.rendered_camera import add_rendered_camera, build_rendered_camera


def unlit_render_cost(model, camera, poses, renderer: str) -> float:
    """Median ms per frame of the unlit image (label image and its colouring), point sampled."""
    diagram = build_rendered_camera(model, camera, renderer=renderer, shading="unlit")
    context = diagram.CreateDefaultContext()
    pose_input, color = diagram.GetInputPort("platform_pose"), diagram.GetOutputPort("color_image")
    pose_input.FixValue(context, poses[0])
    color.Eval(context)  # the renderer's first frame is slower
    times = []
    for x in poses[1:]:
        pose_input.FixValue(context, x)
        start = time.perf_counter()
        color.Eval(context)
        times.append(1e3 * (time.perf_counter() - start))
    return statistics.median(times)


def block_costs(model, camera, poses, renderer: str) -> dict[str, float]:
    """Median ms per frame of each block, the blocks evaluated one after the other; the unlit
    render and the NumPy-only tracking for comparison."""
    diagram = build_rendered_camera(model, camera, renderer=renderer)
    context = diagram.CreateDefaultContext()
    poser = diagram.GetSubsystemByName("rendered_camera_poses")
    poser_context = poser.GetMyContextFromRoot(context)
    pose_input = diagram.GetInputPort("platform_pose")
    color = diagram.GetOutputPort("color_image")
    tracks = predicted_limb_tracks(model, camera, poses[0])
    times = {
        "scene poses": [],
        "render": [],
        "grey": [],
        "tracking": [],
        "prediction": [],
        "target pose": [],
        "tracking, NumPy only": [],
    }
    pose_input.FixValue(context, poses[0])
    color.Eval(context)  # the renderer's first frame is slower
    for previous, x in itertools.pairwise(poses):
        pose_input.FixValue(context, x)
        start = time.perf_counter()
        poser.GetOutputPort("geometry_pose").Eval(poser_context)
        after_poses = time.perf_counter()
        image = color.Eval(context)
        after_render = time.perf_counter()
        gray = grey_image(image)
        after_grey = time.perf_counter()
        prediction = predicted_limb_tracks(model, camera, previous)
        after_prediction = time.perf_counter()
        restarted = restart_invalid(tracks, prediction)
        tracks = track_limbs(gray, restarted)
        end = time.perf_counter()
        with kernels_disabled():
            track_limbs(gray, restarted)
        after_numpy = time.perf_counter()
        times["tracking, NumPy only"].append(1e3 * (after_numpy - end))
        R_CP, p_CP = analytic_target_pose(model, camera, previous)
        estimate_target_pose(
            gray, camera.K, model.target_points_P, model.target_dot_radius, R_CP, p_CP
        )
        times["target pose"].append(1e3 * (time.perf_counter() - after_numpy))
        for name, duration in (
            ("scene poses", after_poses - start),
            ("render", after_render - after_poses),
            ("grey", after_grey - after_render),
            ("prediction", after_prediction - after_grey),
            ("tracking", end - after_prediction),
        ):
            times[name].append(1e3 * duration)
    costs = {name: statistics.median(values) for name, values in times.items()}
    return {**costs, "render, unlit": unlit_render_cost(model, camera, poses, renderer)}


# Timed for comparison only: not part of a frame's cost.
COMPARISONS = ("tracking, NumPy only", "render, unlit")


def simulated_frames_per_second(model, camera, start, goal, frames: int, renderer: str) -> float:
    """Frames per wall second of rendered camera → LimbExtractor run by the Simulator."""
    period = 1.0 / 30.0
    duration = (frames - 1) * period
    motion = PiecewisePolynomial.FirstOrderHold([0.0, duration], np.column_stack([start, goal]))
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(motion))
    rendered = add_rendered_camera(
        builder, model, camera, source.get_output_port(), renderer=renderer
    )
    extractor = builder.AddSystem(
        LimbExtractor(predicted_limb_tracks(model, camera, start), period)
    )
    builder.Connect(rendered.color_image, extractor.GetInputPort("color_image"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    begin = time.perf_counter()
    simulator.AdvanceTo(duration + period / 2)
    return frames / (time.perf_counter() - begin)


# The rendered closed loops timed: (law, supersampling, region, shading, antialiasing).
CLOSED_LOOPS = (
    ("limbs", 1, "image", "lit", "supersampling"),
    ("limbs", 2, "image", "lit", "supersampling"),
    ("limbs", 2, "image", "unlit", "supersampling"),
    ("limbs", 2, "image", "lit", "multisampling"),
    ("pose", 2, "target", "lit", "supersampling"),
    ("pose", 2, "target", "unlit", "supersampling"),
    ("pose", 2, "image", "lit", "supersampling"),
)


def closed_loop_name(law: str, supersampling: int, region: str, shading: str, antialiasing: str):
    """The name of a closed loop of CLOSED_LOOPS in the report."""
    return f"{law}, {antialiasing} {supersampling} ({region}), {shading}"


def closed_loop_frames_per_second(
    frames: int,
    law: str,
    supersampling: int,
    region: str,
    shading: str,
    antialiasing: str,
    renderer: str,
    camera,
) -> float:
    """Frames per wall second of the rendered Gough-Stewart loop of ``law`` (30 frames/s) seen
    by ``camera`` (the robot file's, or scaled)."""
    scenario = Scenario(
        law=LawConfig(name=law),
        camera=RenderedCameraConfig(
            supersampling_region=region,
            supersampling=supersampling,
            antialiasing=antialiasing,
            renderer=renderer,
            shading=shading,
        ),
        sampling=SamplingConfig(frame_rate_hz=30.0),
        run=RunConfig(duration=(frames - 1) / 30.0),
    )
    setup = resolve(scenario).with_camera(camera)
    summary = simulate(setup).summary
    return frames / summary["wall_time_s"]


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--frames", type=int, default=90)
    arguments.add_argument("--cores", type=int, choices=(1, 2), default=1)
    arguments.add_argument(
        "--renderer", choices=RENDER_ENGINES, default="auto", help="gl needs an X display (Xvfb)"
    )
    arguments.add_argument("--json", action="store_true")
    args = arguments.parse_args()
    cores = sorted(os.sched_getaffinity(0))[-args.cores :]
    os.sched_setaffinity(0, cores)
    renderer = resolve_render_engine(args.renderer)

    d = load_robot_description("gough-stewart")
    model = ParallelRobotModel(d)
    camera = PinholeCamera.from_description(d.camera)
    start, goal = np.asarray(d.start), np.asarray(d.goal)
    poses = [start + (goal - start) * k / (args.frames - 1) for k in range(args.frames)]
    report = {
        "machine": f"{platform.machine()}, Python {platform.python_version()}, cores {cores}",
        "renderer": renderer,
    }
    for width, height in ((640, 480), (1024, 780)):
        cam = (
            camera if width == camera.width else camera.scaled(width / camera.width, width, height)
        )
        costs = block_costs(model, cam, poses, renderer)
        total = sum(cost for name, cost in costs.items() if name not in COMPARISONS)
        report[f"{width}x{height}"] = {
            "milliseconds_per_block": costs,
            "milliseconds_per_frame": total,
            "frames_per_second": 1e3 / total,
            "frames_per_second_in_simulator": simulated_frames_per_second(
                model, cam, start, goal, args.frames, renderer
            ),
            "closed_loop_frames_per_second": {
                closed_loop_name(*loop): closed_loop_frames_per_second(
                    args.frames, *loop, renderer, cam
                )
                for loop in CLOSED_LOOPS
                if loop[-1] != "multisampling" or renderer == "gl"
            },
        }
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(
        f"rendered camera ({renderer}) + limb extraction, {args.frames} frames start → goal, "
        f"{report['machine']}"
    )
    for size in ("640x480", "1024x780"):
        r = report[size]
        print(
            f"  {size}: {r['frames_per_second']:.1f} frames/s ({r['milliseconds_per_frame']:.1f} "
            f"ms/frame); through the Simulator {r['frames_per_second_in_simulator']:.1f} frames/s"
        )
        for name, cost in r["milliseconds_per_block"].items():
            print(f"    {name:12s} {cost:6.2f} ms")
        for name, fps in r["closed_loop_frames_per_second"].items():
            print(f"    rendered closed loop (Gough-Stewart), {name}: {fps:.1f} frames/s")


if __name__ == "__main__":
    main()
