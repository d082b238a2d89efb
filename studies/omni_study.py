"""The omnidirectional camera against the perspective one (issue 19), on the Gough-Stewart and
the Par4 (docs/omni.md, docs/omni.json, docs/figures/omni/visibility.png).

- Visibility: over a seeded sample of each robot's workspace (the reachable, regular poses of a
  box about the goal, ours), the legs each file's camera has in view and sees unhidden by the
  other legs (drake_servo.analysis.visibility), the perspective file against its omni variant.
- Loops: each omni file's limb, direction and pose laws from its default start and 5 seeded
  random starts (λ = 1, 15 s), and Drake's linearization at the goal (λ = 1).
- Rendered images: the limbs' great circles and the target's pose measured in rendered omni
  images (drake_servo.systems.rendered_omni_camera, drake_servo.features.omni_limb_tracking,
  drake_servo.features.target_detection) at 100 seeded poses about the goal, against the true
  ones (and the Par4's at its first, coarser camera); and the three laws' loops through them.
- Identification: the Gough-Stewart's base points by the joint invariants (3.75–3.77) from the
  limbs measured in rendered images, omni against perspective (as the thesis's [DHAAM06] did
  with an omnidirectional camera, §Perspectives).
- Noise: the thesis's limb noise (0.2° per limb and frame, §4.3.3) on the omni files' leg laws,
  as studies/limb_noise_study.py runs it on the thesis's robots (docs/noise.md), beside the
  perspective files' runs stored in docs/noise.json.

    python studies/omni_study.py [--poses 1000] [--seeds 20] [--workers 2] [--parts ...]

``--parts`` recomputes only the parts named (the others are kept from docs/omni.json).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.figures import save_figure
from drake_servo.analysis.identification import calibrate
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.pools import map_in_pool
from drake_servo.analysis.simulation import simulate
from drake_servo.analysis.visibility import MAX_HIDDEN, visibility, workspace_sample
from drake_servo.diagrams.rendered import measure_target
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    check_pose,
    resolve,
)
from drake_servo.features.laws import LAW_NAMES
from drake_servo.features.limb_tracking import LegStatus
from drake_servo.features.omni_limb_tracking import measure_sphere_limbs, predicted_sphere_limbs
from drake_servo.features.target_detection import (
    DEFAULT_DOT_PARAMETERS,
    TargetStatus,
    predicted_dot_radius_px,
)
from drake_servo.math.rotation import theta_u_from_rotation
from drake_servo.robots.camera import camera_from_description
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.rendered_omni_camera import build_rendered_omni_camera

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import limb_noise_study, pages  # limb_noise_study: docs/noise.md's runs

DOCS = pages.DOCS
PAIRS = (("gough-stewart", "gough-stewart-omni"), ("par4", "par4-omni"))
# The workspace sample: the box goal ± these (m, rad; ours), larger than the joint ranges allow.
HALF_BOX = {"gough-stewart": (0.35, 0.35, 0.3, 0.8, 0.8, 0.8), "par4": (0.8, 0.8, 0.6, 1.2)}
SEED = 19
LAWS = LAW_NAMES
STARTS = 5
# Random starts: reachable, regular, every leg seen, in the box goal ± these (m, rad; ours).
START_BOX = (0.06, 0.18)
GAIN = 1.0
DURATION = 15.0
TOLERANCE = 1e-6  # the loops' final pose error (m, rad): the analytic camera's default
# Rendered images: poses about the goal (± m, ± rad; ours), in chunks (one diagram each).
RENDERED_POSES = 100
RENDERED_BOX = (0.05, 0.15)
RENDERED_CHUNKS = 4
SUPERSAMPLING = 2  # the rendered camera's default
# par4-omni's camera at the resolution of its first version (1024×768, f = 180 px): the scale
# whose limb errors made its file's resolution what it is.
RESOLUTION_CHECK = ("par4-omni", 2.0 / 3.0)
# The rendered loops: as the rendered camera's page runs its loops (docs/rendering.md).
RENDERED_GAIN = 2.5
RENDERED_DURATION = 3.0


PARTS = (
    "visibility",
    "linearizations",
    "loops",
    "noise",
    "rendered_measurements",
    "rendered_loops",
    "identification",
)


def visibility_results(poses: int) -> list[dict]:
    """Per robot file of PAIRS, what its camera sees over its pair's workspace sample."""
    results = []
    for base, _ in PAIRS:
        d = load_robot_description(base)
        sample, drawn = workspace_sample(ParallelRobotModel(d), d.goal, HALF_BOX[base], poses, SEED)
        for robot in (base, *[omni for b, omni in PAIRS if b == base]):
            summary = visibility(robot, sample).summary()
            results.append({**summary, "workspace_of": base, "drawn": drawn})
    return results


def random_starts(robot: str, law: str) -> list[list[float]]:
    """STARTS seeded starts about the goal at which the law's loop can start (check_pose)."""
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    model = setup.model
    half = np.r_[np.full(3, START_BOX[0]), np.full(model.dof - 3, START_BOX[1])]
    candidates, _ = workspace_sample(model, setup.goal, half, 10 * STARTS, SEED + len(law))
    starts = []
    for x in candidates:
        try:
            check_pose(setup, x, "start")
        except ScenarioError:
            continue
        starts.append(x.tolist())
        if len(starts) == STARTS:
            return starts
    raise RuntimeError(f"{robot} {law}: fewer than {STARTS} starts")


def loop_cases() -> list[tuple]:
    return [
        (omni, law, start)
        for _, omni in PAIRS
        for law in LAWS
        for start in [None, *random_starts(omni, law)]
    ]


def run_loop(case: tuple) -> dict:
    """One omni loop (built inside the worker: diagrams cannot be pickled)."""
    robot, law, start = case
    scenario = Scenario(
        robot=robot,
        start=start or [],
        law=LawConfig(name=law, gain=GAIN),
        run=RunConfig(duration=DURATION),
    )
    s = simulate(scenario).summary
    return {
        "robot": robot,
        "law": law,
        "start": start,
        "failure": s["failure"],
        "final_translation_error_m": s["final_translation_error_m"],
        "final_rotation_error_rad": s["final_rotation_error_rad"],
        "converged": bool(s["converged"]),
    }


def linearizations() -> list[dict]:
    """Drake's linearization of each omni loop at its goal (λ = GAIN)."""
    rows = []
    for _, omni in PAIRS:
        for law in LAWS:
            result = linearize_at_goal(
                resolve(Scenario(robot=omni, law=LawConfig(name=law, gain=GAIN)))
            )
            rows.append(
                {
                    "robot": omni,
                    "law": law,
                    "state_dimension": int(result.state_dimension),
                    "largest_deviation": float(np.max(np.abs(result.eigenvalues + GAIN))),
                }
            )
    return rows


def identify_rendered(case: tuple) -> dict:
    """An identification from what rendered images measure (``calibrate --camera rendered``,
    its default 64 configurations, supersampling 2): the base points by the joint invariants
    from the limbs, or the base and platform points from the target's poses and the joints."""
    robot, method = case
    _, report = calibrate(robot, method, camera_kind="rendered")
    return {
        "robot": robot,
        "method": method,
        "configurations": report.configurations,
        "configurations_used": report.configurations_used,
        "rms_residual_m": report.rms_residual,
        "max_parameter_error_m": report.max_parameter_error_m,
    }


def identification_table(rows: list[dict]) -> str:
    columns = (
        "robot file", "method", "configurations (measured)", "rms residual (mm)",
        "largest point error (mm)",
    )  # fmt: skip
    cells = [
        [
            r["robot"], r["method"], f"{r['configurations']} ({r['configurations_used']})",
            f"{1e3 * r['rms_residual_m']:.3f}", f"{1e3 * r['max_parameter_error_m']:.3f}",
        ]
        for r in rows
    ]  # fmt: skip
    return pages.table(columns, cells)


def rendered_poses(robot: str) -> np.ndarray:
    d = load_robot_description(robot)
    model = ParallelRobotModel(d)
    half = np.r_[np.full(3, RENDERED_BOX[0]), np.full(model.dof - 3, RENDERED_BOX[1])]
    return workspace_sample(model, d.goal, half, RENDERED_POSES, SEED)[0]


def measure_rendered(case: tuple) -> dict:
    """The limbs and the target measured in rendered images at a chunk of a robot's poses,
    from the true prediction, by the file's camera scaled by ``scale`` (its pixels ``scale``
    times smaller): per pose, leg and limb the angle to the true normal (deg; None where the
    leg is not measured), and the target pose's errors (mm, deg; None where not measured) and
    status. Built inside the worker."""
    robot, chunk, scale = case
    d = load_robot_description(robot)
    model, camera = ParallelRobotModel(d), camera_from_description(d.camera).scaled(scale)
    diagram = build_rendered_omni_camera(model, camera, supersampling=SUPERSAMPLING)
    context = diagram.CreateDefaultContext()
    errors, statuses, target = [], [], []
    for x in np.array_split(rendered_poses(robot), RENDERED_CHUNKS)[chunk]:
        diagram.GetInputPort("platform_pose").FixValue(context, x)
        grey = grey_image(diagram.GetOutputPort("color_image").Eval(context))
        predicted, ends, axes = predicted_sphere_limbs(model, camera, x)
        normals, status = measure_sphere_limbs(
            grey, camera, predicted, ends, axes, model.leg_radius
        )
        cosines = np.clip(np.sum(normals * predicted, axis=-1), -1.0, 1.0)
        angles = np.degrees(np.arccos(cosines))
        errors.append(
            [a.tolist() if ok else None for a, ok in zip(angles, status == 0, strict=True)]
        )
        statuses.append([LegStatus(int(k)).name for k in status])
        estimate = measure_target(grey, model, camera, x)
        R_CP, p_CP = analytic_target_pose(model, camera, x)
        valid = estimate.status == TargetStatus.VALID
        target.append(
            {
                "status": estimate.status.name,
                "position_mm": 1e3 * float(np.linalg.norm(estimate.p_CP - p_CP)) if valid else None,
                "rotation_deg": float(
                    np.degrees(np.linalg.norm(theta_u_from_rotation(estimate.R_CP.T @ R_CP)))
                )
                if valid
                else None,
            }
        )
    return {
        "robot": robot,
        "scale": scale,
        "chunk": chunk,
        "errors_deg": errors,
        "status": statuses,
        "target": target,
    }


def run_rendered_loop(case: tuple) -> dict:
    """A law through rendered omni images (built inside the worker); a law the set-up refuses
    is recorded with its one-line reason."""
    robot, law = case
    scenario = Scenario(
        robot=robot,
        law=LawConfig(name=law, gain=RENDERED_GAIN),
        camera=RenderedCameraConfig(supersampling=SUPERSAMPLING),
        run=RunConfig(duration=RENDERED_DURATION),
    )
    try:
        result = simulate(scenario)
    except ScenarioError as error:
        return {"robot": robot, "law": law, "refused": str(error)}
    s = result.summary
    return {
        "robot": robot,
        "law": law,
        "failure": s["failure"],
        "final_translation_error_m": s["final_translation_error_m"],
        "final_rotation_error_rad": s["final_rotation_error_rad"],
        "legs_always_measured": bool(result.logs["visibility_log"].values.min() == 1.0),
        "wall_time_s": s["wall_time_s"],
    }


def rendered_measurement_cases() -> list[tuple]:
    """(robot, chunk, scale): each omni file's camera, and the Par4's at the 1024×768 of its
    first version (RESOLUTION_CHECK), whose forearms were too thin for the limbs' accuracy."""
    cases = [(omni, k, 1.0) for _, omni in PAIRS for k in range(RENDERED_CHUNKS)]
    return cases + [(RESOLUTION_CHECK[0], k, RESOLUTION_CHECK[1]) for k in range(RENDERED_CHUNKS)]


def apparent_widths_px(robot: str, scale: float = 1.0) -> np.ndarray:
    """Per leg, the distance (px) between its two limbs' images at the middle of the leg, at
    the robot file's goal (its camera scaled by ``scale``)."""
    d = load_robot_description(robot)
    model, camera = ParallelRobotModel(d), camera_from_description(d.camera).scaled(scale)
    _, ends, _ = predicted_sphere_limbs(model, camera, np.asarray(d.goal, dtype=float))
    middles = camera.pixels(ends.mean(axis=-2))  # (legs, 2 limbs, 2)
    return np.linalg.norm(middles[:, 0] - middles[:, 1], axis=-1)


def target_at_goal(robot: str) -> tuple[float, float, float]:
    """(the smallest radius (px) of the target's dots in the file's image at its goal, as the
    dot detection predicts it (features.target_detection), the target's distance (m), the
    largest distance between two dots' images (px))."""
    d = load_robot_description(robot)
    model, camera = ParallelRobotModel(d), camera_from_description(d.camera)
    R_CP, p_CP = analytic_target_pose(model, camera, np.asarray(d.goal, dtype=float))
    radius = predicted_dot_radius_px(
        camera.K, R_CP, p_CP, model.target_points_P, model.target_dot_radius, camera.xi
    )
    centres = camera.pixels(model.target_points_P @ R_CP.T + p_CP)
    spread = np.max(np.linalg.norm(centres[:, None] - centres[None], axis=-1))
    return radius, float(np.linalg.norm(p_CP)), float(spread)


def _px(widths: np.ndarray) -> str:
    """A range of widths in pixels, "a to b px" (or "a px" when they round alike)."""
    low, high = f"{widths.min():.1f}", f"{widths.max():.1f}"
    return f"{low} px" if low == high else f"{low} to {high} px"


def _measured_at(measured: list[dict], robot: str, scale: float) -> dict:
    """The rendered measurements of one robot file's camera at one scale, chunks joined."""
    chunks = [m for m in measured if m["robot"] == robot and m["scale"] == scale]
    per_leg = [leg for m in chunks for pose in m["errors_deg"] for leg in pose]
    target = [t for m in chunks for t in m["target"]]
    return {
        "poses": sum(len(m["errors_deg"]) for m in chunks),
        "share": sum(leg is not None for leg in per_leg) / len(per_leg),
        "errors": np.array([a for leg in per_leg if leg is not None for a in leg]),
        "target": target,
    }


def _statistics(values: np.ndarray, digits: int) -> str:
    return " / ".join(
        f"{v:.{digits}f}" for v in (np.median(values), np.percentile(values, 95), values.max())
    )


def rendered_tables(measured: list[dict], loops: list[dict]) -> str:
    """What rendered omni images measure (limbs and target), then the loops through them."""
    columns = (
        "robot file", "image", "poses", "legs measured", "normal error, ° (median / p95 / max)",
        "target measured", "target error, mm (median / p95 / max)",
        "target error, ° (median / p95 / max)",
    )  # fmt: skip
    rows = []
    cases = [(omni, 1.0) for _, omni in PAIRS] + [RESOLUTION_CHECK]
    for robot, scale in cases:
        m = _measured_at(measured, robot, scale)
        camera = camera_from_description(load_robot_description(robot).camera).scaled(scale)
        seen = [t for t in m["target"] if t["status"] == "VALID"]
        statuses = sorted({t["status"] for t in m["target"]} - {"VALID"})
        target_cells = (
            [
                _statistics(np.array([t["position_mm"] for t in seen]), 2),
                _statistics(np.array([t["rotation_deg"] for t in seen]), 3),
            ]
            if seen
            else ["–", "–"]
        )
        share = len(seen) / len(m["target"])
        rows.append(
            [
                robot, f"{camera.width}×{camera.height}, f = {camera.K[0, 0]:.0f} px",
                m["poses"], _percent(m["share"]), _statistics(m["errors"], 3),
                _percent(share) + (" (" + ", ".join(statuses) + ")" if statuses else ""),
                *target_cells,
            ]
        )  # fmt: skip
    loop_columns = (
        "robot file", "law", "final error (mm / °)", "every leg measured at every frame",
        "wall time (s)",
    )  # fmt: skip
    loop_lines = [pages.table_head(loop_columns)]
    for r in loops:
        if "refused" in r:  # one cell across the last three columns
            loop_lines.append(f"| {r['robot']} | {r['law']} | refused: {r['refused']} | | |")
            continue
        outcome = (
            f"{1e3 * r['final_translation_error_m']:.3f} / "
            f"{np.degrees(r['final_rotation_error_rad']):.3f}"
            if r["failure"] is None
            else f"failed: {r['failure']}"
        )
        loop_lines.append(
            pages.row(
                [
                    r["robot"],
                    r["law"],
                    outcome,
                    "yes" if r["legs_always_measured"] else "no",
                    f"{r['wall_time_s']:.0f}",
                ]
            )
        )
    return pages.table(columns, rows) + "\n\n" + "\n".join(loop_lines)


# The rendered omni loop's acceptance bound (issue 19; ours): final error, m and degrees.
LOOP_BOUND = (1e-3, 0.1)


def loop_bound_sentence(loops: list[dict]) -> list[str]:
    """Which rendered loops end within LOOP_BOUND, which do not, and which the set-up refused
    (a paragraph)."""

    def within(r: dict) -> bool:
        return (
            r["failure"] is None
            and r["final_translation_error_m"] < LOOP_BOUND[0]
            and np.degrees(r["final_rotation_error_rad"]) < LOOP_BOUND[1]
        )

    def outcome(r: dict) -> str:
        if r["failure"] is not None:
            return f"{r['robot']} {r['law']} (failed: {r['failure']})"
        return (
            f"{r['robot']} {r['law']} ({1e3 * r['final_translation_error_m']:.2f} mm, "
            f"{np.degrees(r['final_rotation_error_rad']):.3f}°)"
        )

    ran = [r for r in loops if "refused" not in r]
    inside = [f"{r['robot']} {r['law']}" for r in ran if within(r)]
    outside = [r for r in ran if not within(r)]
    text = (
        f"Within {1e3 * LOOP_BOUND[0]:g} mm and {LOOP_BOUND[1]:g}° of the goal (ours): "
        f"{', '.join(inside) or 'none'}."
    )
    if outside:
        text += " Not: " + ", ".join(outcome(r) for r in outside) + "."
    laws = {r["law"] for r in outside if r["failure"] is None}
    if "pose" in laws:
        text += (
            " The pose law ends about as far as the target's pose is measured (the table above)."
        )
    if "directions" in laws:
        text += (
            " The direction law reads a leg's direction (3.10) from its two nearly parallel "
            "limb planes, which amplifies their errors (our reading)."
        )
    refused = [f"{r['robot']} {r['law']} ({r['refused']})" for r in loops if "refused" in r]
    if refused:
        text += " Refused: " + "; ".join(refused) + "."
    return [text, ""]


def noise_cases(seeds: int) -> list[tuple]:
    return [
        (omni, law, seed)
        for _, omni in PAIRS
        for law in limb_noise_study.LAWS
        for seed in range(seeds)
    ]


def _percent(value: float) -> str:
    return f"{100.0 * value:.1f} %"


def camera_table() -> str:
    columns = (
        "robot file", "camera", "ξ", "field of view", "focal α (px)", "image (px)",
        "optical centre in B (m)",
    )  # fmt: skip
    rows = []
    for pair in PAIRS:
        for robot in pair:
            c = load_robot_description(robot).camera
            fov = "its image"
            if c.model == "unified":
                fov = f"{c.field_of_view_deg[0]:g}–{c.field_of_view_deg[1]:g}° from its axis"
            rows.append(
                [
                    robot,
                    c.model,
                    f"{c.xi:g}",
                    fov,
                    f"{c.alpha_u:g}",
                    f"{c.width}×{c.height}",
                    c.position_B,
                ]
            )
    return pages.table(columns, rows)


def visibility_tables(results: list[dict]) -> str:
    """What each camera sees over the workspace sample, then each leg's share."""
    columns = (
        "robot file", "camera", "poses (drawn)", "legs in view", "legs seen",
        "poses with every leg seen", "least seen leg",
    )  # fmt: skip
    rows = [
        [
            r["robot"], r["camera_model"], f"{r['poses']} ({r['drawn']})", _percent(r["in_view"]),
            _percent(r["seen"]), _percent(r["every_leg_seen"]), _percent(r["worst_leg_seen"]),
        ]
        for r in results
    ]  # fmt: skip
    width = max(len(r["seen_per_leg"]) for r in results)
    per_leg = [
        [r["robot"], *(_percent(v) for v in r["seen_per_leg"])]
        + [""] * (width - len(r["seen_per_leg"]))
        for r in results
    ]
    return (
        pages.table(columns, rows)
        + "\n\nPer leg, the fraction of the sample where it is seen:\n\n"
        + pages.table(["robot file", *(f"leg {i + 1}" for i in range(width))], per_leg)
    )


def loop_table(loops: list[dict], linear: list[dict]) -> str:
    columns = (
        "robot file", "law", "runs", "converged", "worst final error (m / rad)",
        "linearized: states, max \\|λᵢ + λ\\|",
    )  # fmt: skip
    rows = []
    for row in linear:
        runs = [r for r in loops if r["robot"] == row["robot"] and r["law"] == row["law"]]
        converged = sum(r["converged"] and r["failure"] is None for r in runs)
        t = max(r["final_translation_error_m"] for r in runs)
        w = max(r["final_rotation_error_rad"] for r in runs)
        rows.append(
            [
                row["robot"], row["law"], len(runs), converged, f"{t:.2g} / {w:.2g}",
                f"{row['state_dimension']}, {row['largest_deviation']:.1g}",
            ]
        )  # fmt: skip
    return pages.table(columns, rows)


def noise_table(noise: list[dict], perspective: list[dict]) -> str:
    rows = []
    for base, omni in PAIRS:
        for law in limb_noise_study.LAWS:
            for robot, runs_of in ((base, perspective), (omni, noise)):
                runs = [r for r in runs_of if r["robot"] == robot and r["law"] == law]
                if not runs:
                    continue
                ok = [r for r in runs if r["failure"] is None]
                t = limb_noise_study.statistics([1e3 * r["final_translation_error_m"] for r in ok])
                w = limb_noise_study.statistics(
                    [np.degrees(r["final_rotation_error_rad"]) for r in ok]
                )
                rows.append([robot, law, len(runs), len(runs) - len(ok), t, w])
    columns = (
        "robot file", "law", "runs", "failed", "translation error, mm (mean / p95 / max)",
        "rotation error, ° (mean / p95 / max)",
    )  # fmt: skip
    return pages.table(columns, rows)


def figure(results: list[dict], folder: Path) -> list[Path]:
    """Per pair, the fraction of the workspace sample where each leg is seen, by camera."""
    fig, axes = plt.subplots(1, len(PAIRS), figsize=(9, 3.4), layout="constrained")
    for ax, (base, _) in zip(axes, PAIRS, strict=True):
        rows = [r for r in results if r["workspace_of"] == base]
        legs = np.arange(1, len(rows[0]["seen_per_leg"]) + 1)
        width = 0.8 / len(rows)
        for k, r in enumerate(rows):
            ax.bar(
                legs + (k - 0.5 * (len(rows) - 1)) * width,
                100 * np.array(r["seen_per_leg"]),
                width,
                label=f"{r['robot']} ({r['camera_model']})",
            )
        ax.set_xticks(legs)
        ax.set_xlabel("leg")
        ax.set_ylabel("poses where the leg is seen (%)")
        ax.set_ylim(0, 105)
        ax.set_title(f"{base}: {rows[0]['poses']} poses of its workspace", fontsize="medium")
        ax.legend(fontsize="small", loc="lower left")
    return save_figure(fig, folder, "visibility")


def page(data: dict) -> str:
    vis, loops, linear, noise = (
        data[k] for k in ("visibility", "loops", "linearizations", "noise")
    )
    perspective = pages.read_results(DOCS / "noise.json")
    gs = {r["robot"]: r for r in vis if r["workspace_of"] == "gough-stewart"}
    par4 = {r["robot"]: r for r in vis if r["workspace_of"] == "par4"}
    widths = {robot: apparent_widths_px(robot) for pair in PAIRS for robot in pair}
    first_widths = apparent_widths_px(*RESOLUTION_CHECK)
    first_par4 = _measured_at(data["rendered_measurements"], *RESOLUTION_CHECK)["errors"]
    first_camera = camera_from_description(
        load_robot_description(RESOLUTION_CHECK[0]).camera
    ).scaled(RESOLUTION_CHECK[1])
    par4_camera = camera_from_description(load_robot_description("par4-omni").camera)
    dots = {robot: target_at_goal(robot) for pair in PAIRS for robot in pair}
    lines = [
        "# The omnidirectional camera",
        "",
        f"<!-- Generated by {pages.script(__file__)} from docs/omni.json; do not edit. -->",
        "",
        "The thesis closes on an omnidirectional camera (T. Dallej, doctoral thesis, LASMEA, "
        "§Perspectives, « Apport d'une caméra omnidirectionnelle »): a perspective camera sees "
        "legs hide one another, and a leg at the back of its image projects as two parallel "
        "lines, which spoils the direction reconstructed from them; an omnidirectional one "
        "sees all around the robot. drake_servo models the central ones "
        "with the unified (sphere) model of Geyer and Daniilidis, Barreto, and Mei and Rives "
        "(`drake_servo.math.unified`, docs/conventions.md §Camera): a point goes to the unit "
        "sphere, then through a pinhole shifted by ξ along the axis.",
        "",
        "A robot file selects it in its camera section (`model: unified`, `xi`, "
        "`field_of_view_deg`), and the two shipped variants `gough-stewart-omni` and "
        "`par4-omni` take everything but the camera (and the Par4's trials, run with the "
        "thesis's perspective camera) from their parents (`extends`). On such a camera a limb's "
        "feature is the unit normal ᶜn of its great circle on the sphere, measured from the "
        "limb's image; the limb law is eᵢʲ = ᶜnᵢʲ × ᶜnᵢʲ* with ė = −[ᶜnᵢʲ*]× ᶜLᵢʲ τ, the "
        "(3.51–3.52) rates without the pinhole's image Jacobian (3.69) (ours: one formulation "
        "for any central camera; the pinhole keeps the thesis's image lines, (3.55), (3.72)); "
        "the direction law reads the directions (3.10) of those normals, the pose law the "
        "target's pose. A leg is visible when both ends are in the mirror's field of view and "
        "in the image. The cameras are proposed: the thesis describes none.",
        "",
        camera_table(),
        "",
        "`--camera rendered` renders an omni file's images and measures its limbs and its "
        "target in them (the section below).",
        "",
        "## Visibility over the workspace",
        "",
        f"For each robot, {vis[0]['poses']} poses drawn uniformly (seed {SEED}) in the box goal ± "
        f"{list(HALF_BOX['gough-stewart'])} (Gough-Stewart) and ± {list(HALF_BOX['par4'])} "
        "(Par4; m, rad, ours) and kept where reachable and regular; each file's camera then "
        "looks at the same poses. A leg is *in view* when both ends of its observed element are "
        "in the field of view and the image, *seen* when it is in view and at most "
        f"{MAX_HIDDEN:.0%} of its axis hides behind the other legs' cylinders as seen from the "
        "optical centre (ours; `drake_servo.analysis.visibility`).",
        "",
        visibility_tables(vis),
        "",
        "![Legs seen over the workspace](figures/omni/visibility.png)",
        "",
        f"The Gough-Stewart's perspective camera keeps every leg in view but sees all six "
        f"unhidden at {_percent(gs['gough-stewart']['every_leg_seen'])} of the poses; its "
        f"least seen leg at {_percent(gs['gough-stewart']['worst_leg_seen'])}. The omni "
        f"variant sees every leg at {_percent(gs['gough-stewart-omni']['worst_leg_seen'])} of "
        "the poses or more.",
        "",
        "The Par4's perspective camera, above the base, sees "
        f"every forearm unhidden at {_percent(par4['par4']['every_leg_seen'])} of the poses, "
        f"its omni variant at {_percent(par4['par4-omni']['every_leg_seen'])}: from above, "
        "the forearms do not hide one another, and the perspective camera is high enough to "
        "keep them in its image (its file's choice, par4.yaml).",
        "",
        "## The omni loops",
        "",
        f"Each law from the file's default start and {STARTS} seeded random starts (reachable, "
        f"regular, every observed leg seen, within ± {START_BOX[0]} m and ± {START_BOX[1]} rad "
        f"of the goal), λ = {GAIN:g}, {DURATION:g} s, with exact geometry; converged means "
        f"within {TOLERANCE:g} m and rad of the goal. The last column is Drake's linearization "
        "of the whole loop at the goal: its state dimension and how far its eigenvalues are "
        "from −λ.",
        "",
        loop_table(loops, linear),
        "",
        "## Rendered omni images",
        "",
        "Drake renders perspective views: the omni image is made from the renders of pinhole "
        "cameras at the optical centre along the faces of a cube, each omni pixel lifted to the "
        "sphere and looked up in its face (`cv2.remap`, bilinear), at twice the resolution and "
        "area-averaged (supersampling 2), under two lights fixed in the base "
        "(`drake_servo.systems.rendered_omni_camera`; ours). A limb's great circle is measured "
        "from a predicted one: edge sites along its predicted arc searched along the arc's "
        "image normal (the pinhole tracker's edge search), lifted to the sphere and fitted with "
        "a plane through its centre (Tukey IRLS; `drake_servo.features.omni_limb_tracking`). "
        "The target's dots are searched for as in perspective images, in windows about their "
        "predicted rims projected through the unified model; their centres are lifted to the "
        "sphere and seen by the camera's tangent pinhole at its axis (K with its focal lengths "
        "divided by 1 + ξ) for OpenCV's PnP (IPPE, then Levenberg–Marquardt), whose "
        "reprojection error is checked in the omni image (ours: OpenCV's unified-model tools "
        "are in its contrib modules; `drake_servo.features.target_detection`).",
        "",
        f"Below, {RENDERED_POSES} poses drawn (seed {SEED}) within ± {RENDERED_BOX[0]} m and "
        f"± {RENDERED_BOX[1]} rad of the goal, each limb and the target measured from the true "
        "prediction and compared with the true ones; then the three laws through the rendered "
        "images, the limbs predicted at each frame from the joint sensors by the estimated "
        f"model, from the file's start, λ = {RENDERED_GAIN:g}, {RENDERED_DURATION:g} s at the "
        "file's frame rate, the desired features measured in a rendered goal image.",
        "",
        rendered_tables(data["rendered_measurements"], data["rendered_loops"]),
        "",
        *loop_bound_sentence(data["rendered_loops"]),
        "The Par4's forearms are thin. With the camera of the file's first version "
        f"({first_camera.width}×{first_camera.height}, f = {first_camera.K[0, 0]:.0f} px, the "
        f"table's last row) they were {_px(first_widths)} wide at the goal, and their limbs "
        f"were measured to {np.median(first_par4):.3f}° (median), above the 0.05° asked of "
        "the omni images (ours); the direction (3.10) of so thin a leg comes from two nearly "
        "equal limb planes and amplifies those errors. par4-omni's camera is therefore "
        f"{par4_camera.width}×{par4_camera.height} (f = {par4_camera.K[0, 0]:.0f} px): the "
        f"forearms are {_px(widths['par4-omni'])} wide there (the perspective file's camera "
        f"sees them {_px(widths['par4'])} wide; the Gough-Stewart's legs are "
        f"{_px(widths['gough-stewart-omni'])} wide in its omni image).",
        "",
        "The target: the Gough-Stewart omni file's pattern, under the platform, has dots of "
        f"{dots['gough-stewart-omni'][0]:.1f} px in radius at the goal (its file's proposal) "
        f"and spans {dots['gough-stewart-omni'][2]:.0f} px there, against "
        f"{dots['gough-stewart'][2]:.0f} px for the perspective file's: its pose is measured "
        "less well, and so is the pose-and-joint identification below. "
        f"The Par4's nacelle target, {dots['par4-omni'][1]:.2f} m from the omni camera, has "
        f"dots of {dots['par4-omni'][0]:.1f} px, under the "
        f"{DEFAULT_DOT_PARAMETERS.min_radius_px:g} px the dot detection locates"
        + (
            ": its pose law through rendered omni images is refused (above); a larger pattern, "
            "or a camera nearer the nacelle, would be needed."
            if any(r["robot"] == "par4-omni" and "refused" in r for r in data["rendered_loops"])
            else "."
        ),
        "",
        "## Identification from rendered omni images",
        "",
        "The thesis's perspectives report the base points cA1i of the Gough-Stewart identified "
        "with an omnidirectional camera from conics and the joint invariants ([DHAAM06], "
        "Fig. 4.38; its numbers are not given). Here: the joint-invariant identification "
        "(3.75–3.77) from the limbs measured in rendered images, and the pose-and-joint one "
        "(2.44, docs/identification_pose_joint.md) of the base and platform points from the "
        "target's poses measured in them, at the configurations `drake-servo calibrate "
        "--camera rendered` designs, each omni file against the perspective one "
        "(docs/identification_rendered.md).",
        "",
        identification_table(data["identification"]),
        "",
        "## Limb noise",
        "",
        "The thesis's noise, each limb normal rotated by a random angle of amplitude 0.2° at "
        "each 30 Hz frame (§4.3.3; the distribution is ours, docs/conventions.md §Camera), "
        "from the default start, λ = 1, 15 s; the perspective files' rows are those of "
        "docs/noise.md.",
        "",
        noise_table(noise, perspective),
        "",
        "The stability maps of the omni files' calibration errors: "
        "[stability_omni.md](stability_omni.md).",
        "",
        f"Made by `{pages.command(__file__, '--workers 2')}`.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--poses", type=int, default=1000)
    arguments.add_argument("--seeds", type=int, default=20)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--parts", default=",".join(PARTS), help="comma-separated")
    args = arguments.parse_args()
    parts = {
        "visibility": lambda: visibility_results(args.poses),
        "linearizations": linearizations,
        "loops": lambda: map_in_pool(run_loop, loop_cases(), args.workers, "runs", "omni loops"),
        "noise": lambda: map_in_pool(
            limb_noise_study.run, noise_cases(args.seeds), args.workers, "runs", "omni noise"
        ),
        "rendered_measurements": lambda: map_in_pool(
            measure_rendered,
            rendered_measurement_cases(),
            args.workers,
            "chunks",
            "rendered omni images",
        ),
        "rendered_loops": lambda: map_in_pool(
            run_rendered_loop,
            [(omni, law) for _, omni in PAIRS for law in LAWS],
            args.workers,
            "runs",
            "rendered omni loops",
        ),
        "identification": lambda: map_in_pool(
            identify_rendered,
            [
                (robot, method)
                for method in ("joint-invariant", "pose-joint")
                for robot in ("gough-stewart-omni", "gough-stewart")
            ],
            args.workers,
            "runs",
            "identification",
        ),
    }
    chosen = args.parts.split(",")
    if unknown := set(chosen) - set(PARTS):
        arguments.error(f"--parts: unknown {sorted(unknown)}; available: {', '.join(PARTS)}")
    stored = DOCS / "omni.json"
    data = pages.read_results(stored) if stored.exists() else {}
    for part in PARTS:
        if part in chosen:
            data[part] = parts[part]()
        elif part not in data:
            arguments.error(f"docs/omni.json has no {part!r}: compute it (--parts {part})")
    data = {part: data[part] for part in PARTS}
    figure(data["visibility"], DOCS / "figures" / "omni")
    pages.write_page(DOCS / "omni.md", page(data), data)
    print("wrote docs/omni.md, docs/omni.json, docs/figures/omni/visibility.png")


if __name__ == "__main__":
    main()
