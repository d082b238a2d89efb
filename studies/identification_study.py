"""Identification accuracy and the loop on what it finds (issue 6).

For every method and every robot where it applies: the largest parameter error over seeds with 64
configurations (as many as the thesis's identification on the real Gough-Stewart, §4.1.3) and the
thesis's simulated limb noise 0.2° (§4.3.3; pose-and-joint: pose noise 0.5 mm, 1 mrad, our choice),
then the closed loop (limb law, joint sensors) on the identified robot file: does it converge, and
the linearized margin (largest real part of the eigenvalues, linearize_at_goal). Also the error
against the number of configurations, and (nacelle) against the limb noise. Writes
docs/identification*.md, docs/figures/identification_*.png and docs/identification_study.json. Seed
s of a case is calibrate(..., seed=s): the study is reproducible whatever runs it.

    python studies/identification_study.py [--seeds 50] [--robots par4,h4] [--methods nacelle]
        [--workers 2] [--docs docs]

With ``--camera rendered`` the limbs and target poses are measured in Drake-rendered images (no
added noise: the pixels are the noise) and the acceptance table alone is written, to
docs/identification_rendered.md and docs/identification_rendered.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # 2 cores: processes, not BLAS threads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from drake_servo.analysis.identification import (
    IdentificationError,
    calibrate,
    write_robot_file,
)
from drake_servo.analysis.pools import process_pool
from drake_servo.diagrams.scenario import LawConfig, RunConfig, Scenario, resolve

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

ROBOTS = {
    "pose-joint": ("gough-stewart", "space"),
    "joint-invariant": ("gough-stewart", "space"),
    "nacelle": ("par4", "h4", "i4r", "i4l"),
}
NOISE = {
    "pose-joint": {"pose_noise_m": 5e-4, "pose_noise_rad": 1e-3},
    "joint-invariant": {"noise_deg": 0.2},
    "nacelle": {"noise_deg": 0.2},
}
CONFIGURATIONS = (16, 32, 64, 128, 256)
# Twice the default 15/λ: a margin of −0.6 still brings the error below the 1e-6 tolerance.
LOOP_DURATION_S = 30.0
NACELLE_NOISE_DEG = (0.001, 0.003, 0.01, 0.03, 0.1, 0.2)


def run_case(
    robot: str,
    method: str,
    seed: int,
    configurations: int = 64,
    noise: dict | None = None,
    loop: bool = True,
    simulate_loop: bool = True,
    camera: str = "analytic",
) -> dict:
    """One seed: identify (limbs and poses from the ``camera``: "analytic" or "rendered"), then
    (loop) linearize and (simulate_loop) simulate the loop on the identified robot file."""
    from drake_servo.analysis.linearization import linearize_at_goal
    from drake_servo.analysis.simulation import simulate

    if noise is None:
        noise = NOISE[method] if camera == "analytic" else {}
    row = {"robot": robot, "method": method, "seed": seed, "configurations": configurations}
    try:
        identified, report = calibrate(
            robot, method, configurations, seed=seed, camera_kind=camera, **noise
        )
    except IdentificationError as error:
        return {**row, "error": str(error)}
    row.update(
        max_parameter_error_m=report.max_parameter_error_m,
        rms_residual=report.rms_residual,
        point_error_rms_m=report.point_error_rms_m,
        configurations_used=report.configurations_used,
    )
    if not loop:
        return row
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "identified.yaml"
        write_robot_file(identified, report, path)
        scenario = Scenario(
            robot=robot, estimated_robot=str(path), run=RunConfig(duration=LOOP_DURATION_S)
        )
        try:
            setup = resolve(scenario)
            row["margin"] = linearize_at_goal(setup).margin
            if not simulate_loop:
                return row
            summary = simulate(setup).summary
            row.update(
                converged=bool(summary["converged"]),
                final_translation_error_m=summary["final_translation_error_m"],
                final_rotation_error_rad=summary["final_rotation_error_rad"],
                failure=summary["failure"],
            )
        except (Exception, SystemExit) as error:  # docs/conventions.md §Linearize failures
            row.update(converged=False, failure=f"{type(error).__name__}: {error}")
            row.setdefault("margin", float("nan"))
    return row


def _run_all(pool, jobs: list[tuple], label: str) -> list[dict]:
    start, rows = time.perf_counter(), []
    futures = [pool.submit(run_case, *job) for job in jobs]
    for i, future in enumerate(futures, 1):
        rows.append(future.result())
        if i % 10 == 0 or i == len(futures):
            elapsed = time.perf_counter() - start
            print(f"  {label}: {i}/{len(futures)} in {elapsed:.0f} s", file=sys.stderr, flush=True)
    return rows


def _mm(values) -> list[str]:
    """The mean and the 95th percentile, in mm: two cells."""
    return [f"{1e3 * np.mean(values):.3g}", f"{1e3 * np.percentile(values, 95):.3g}"]


def acceptance_table(rows: list[dict], camera: str = "analytic") -> list[str]:
    """Per robot and method: the largest parameter error (mean, p95 over the seeds), the loops
    that converged, the linearized margin (mean, worst); the rendered camera's table says how
    many configurations were measured instead of the noise. Its head, then a line per row."""
    columns = (
        "robot", "method", "noise" if camera == "analytic" else "configurations measured",
        "largest parameter error, mm: mean", "p95", "loop converged",
        "linearized margin, 1/s: mean", "worst",
    )  # fmt: skip
    lines = [pages.table_head(columns)]
    for method, robots in ROBOTS.items():
        for robot in robots:
            case = [r for r in rows if r["robot"] == robot and r["method"] == method]
            if not case:
                continue
            ok = [r for r in case if "error" not in r]
            if camera == "analytic":
                noise = ", ".join(f"{k} = {v:g}" for k, v in NOISE[method].items())
            else:
                used = sorted({r["configurations_used"] for r in ok}) or ["–"]
                span = f"{used[0]}" if len(used) == 1 else f"{used[0]}–{used[-1]}"
                noise = f"{span} of {case[0]['configurations']}"
            if not ok:
                reason = case[0]["error"].split(":")[0]
                lines.append(
                    pages.row([robot, method, noise, f"not identifiable: {reason}", *["–"] * 4])
                )
                continue
            margins = np.array([r["margin"] for r in ok])
            ran = [r for r in ok if "converged" in r]
            converged = sum(r["converged"] for r in ran)
            cells = [
                robot, method, noise, *_mm([r["max_parameter_error_m"] for r in ok]),
                f"{converged}/{len(ran)}", f"{np.nanmean(margins):.3g}",
                f"{np.nanmax(margins):.3g}",
            ]  # fmt: skip
            lines.append(pages.row(cells))
    return lines


def _figure(path: Path, draw) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6.4, 4.0))
    draw(axes)
    axes.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def figures(rows, growth, sweep, folder: Path) -> dict[str, str]:
    """The study's figures (PNG) in folder; returns {name: file name}."""
    folder.mkdir(parents=True, exist_ok=True)
    names = {}

    def errors(axes):
        cases = [(m, r) for m, robots in ROBOTS.items() for r in robots]
        data, labels = [], []
        for method, robot in cases:
            e = [
                1e3 * r["max_parameter_error_m"]
                for r in rows
                if r["robot"] == robot and r["method"] == method and "error" not in r
            ]
            if e:
                data.append(e)
                labels.append(f"{robot}\n{method}")
        axes.boxplot(data, whis=(5, 95))
        axes.set_xticks(range(1, len(labels) + 1), labels, fontsize=6)
        axes.set_yscale("log")
        axes.set_ylabel("largest parameter error, mm")
        axes.set_title("64 configurations, thesis noise (whiskers: 5–95 %)")

    def against_configurations(axes):
        for (robot, method), values in growth.items():
            n = sorted(values)
            axes.loglog(n, [1e3 * np.mean(values[k]) for k in n], "o-", label=f"{robot} {method}")
        axes.set_xlabel("configurations N")
        axes.set_ylabel("mean largest parameter error, mm")
        axes.legend(fontsize=7)

    def against_noise(axes):
        noise = sorted(sweep)
        offset = [1e3 * np.mean([r["max_parameter_error_m"] for r in sweep[a]]) for a in noise]
        points = np.array([np.mean([r["point_error_rms_m"] for r in sweep[a]], 0) for a in noise])
        axes.loglog(noise, offset, "o-", label="offsets d (γ, H) identified from the limbs")
        axes.loglog(
            noise,
            1e3 * np.hypot(points[:, 0], points[:, 1]),
            "s-",
            label="points cA¹2i by (4.31), horizontal (x, y) rms",
        )
        axes.loglog(noise, 1e3 * points[:, 2], "^-", label="points cA¹2i by (4.31), depth z rms")
        axes.set_xlabel("limb noise amplitude, degrees")
        axes.set_ylabel("error, mm")
        axes.set_title("Par4 nacelle, 64 configurations")
        axes.legend(fontsize=7)

    for name, draw in (
        ("identification_errors.png", errors),
        ("identification_configurations.png", against_configurations),
        ("identification_nacelle_noise.png", against_noise),
    ):
        _figure(folder / name, draw)
        names[name] = name
    return names


def _growth_table(growth: dict) -> str:
    keys = sorted(growth)
    rows = [
        [n, *(f"{1e3 * np.mean(growth[k][n]):.3g}" if n in growth[k] else "–" for k in keys)]
        for n in CONFIGURATIONS
    ]
    return pages.table(["configurations", *(f"{r} {m}" for r, m in keys)], rows)


def _nacelle_figures(sweep: dict) -> dict:
    """The numbers the nacelle page's text quotes: the Par4 nacelle's distance to the camera and
    the angle of a bar's limb planes there, and the noise sweep's errors at 0.2° and at its
    smallest noise."""
    setup = resolve(Scenario(robot="par4"))
    distance = float(
        np.linalg.norm(setup.camera.X_CB.multiply(setup.model.tool_pose(setup.goal)[1]))
    )
    radius = setup.model.leg_radius

    def offset_mm(noise: float) -> float:
        return 1e3 * float(np.mean([r["max_parameter_error_m"] for r in sweep[noise]]))

    points = 1e3 * np.mean([r["point_error_rms_m"] for r in sweep[0.2]], 0)
    smallest = min(sweep)
    return {
        "radius_cm": 100 * radius,
        "distance_m": distance,
        "angle_deg": float(np.degrees(2 * np.arcsin(radius / distance))),
        "horizontal_mm": float(np.mean(points[:2])),
        "depth_mm": float(points[2]),
        "offset_mm": offset_mm(0.2),
        "smallest_offset_mm": offset_mm(smallest),
        "smallest_noise": smallest,
    }


def _sweep_table(sweep: dict) -> str:
    columns = (
        "limb noise, °", "offset error, mm: mean", "points cA¹2i (4.31), rms mm: x", "y",
        "z (depth)",
    )  # fmt: skip
    rows = []
    for a in sorted(sweep):
        e = [r["max_parameter_error_m"] for r in sweep[a]]
        pts = 1e3 * np.mean([r["point_error_rms_m"] for r in sweep[a]], 0)
        rows.append([f"{a:g}", f"{1e3 * np.mean(e):.3g}", *(f"{p:.3g}" for p in pts)])
    return pages.table(columns, rows)


PAGES = {
    "identification_pose_joint.md": (
        "pose-joint",
        "# Pose-and-joint identification (2.44)\n\n"
        "From N configurations with the target pose (R_k, t_k) measured by vision (camera frame) "
        "and the joint readings q_k, each leg's base point b (camera frame), platform point a "
        "(target frame) and joint offset q0 minimise\n\n"
        "    Σ_k ((q_k + q0) − ‖R_k a + t_k − b‖)²        (2.44, square-root form)\n\n"
        "by Levenberg–Marquardt (SciPy `least_squares`, analytic Jacobian ∂r/∂b = û, "
        "∂r/∂a = −ûᵀR_k, ∂r/∂q0 = 1, checked against finite differences in the tests), from a "
        "design guess perturbed by 2 cm. Legs whose length is the joint: Gough-Stewart, Space. "
        "A Jacobian of rank < 7 (configurations that do not excite a leg) is refused.\n\n"
        "    drake-servo calibrate --robot gough-stewart --method pose-joint --pose-noise-m 5e-4 "
        "--pose-noise-rad 1e-3 --out gs.yaml --json\n"
        "    drake-servo simulate --robot gough-stewart --estimates gs.yaml\n\n"
        "The joint offset and the base point along the leg are nearly collinear over a small "
        "workspace, which is why the error falls slowly with N.\n",
    ),
    "identification_joint_invariant.md": (
        "joint-invariant",
        "# Joint-invariant identification (3.75)–(3.77)\n\n"
        "A joint centre A fixed in the camera frame lies on the axis of its leg's cylinder, at "
        "distance R from both limb planes of every image (3.11):\n\n"
        "    n_kʲᵀ A = −R,  j = 1, 2,  k = 1 … N        (3.75)–(3.77)\n\n"
        "linear least squares over the 2N limbs, then Tukey reweighting against outlying limbs. "
        "The base joints of the Gough-Stewart and Space legs. Limb planes that span rank < 3 "
        "(a leg that does not move) are refused.\n\n"
        "    drake-servo calibrate --robot gough-stewart --method joint-invariant --noise-deg 0.2 "
        "--out gs.yaml --json\n"
        "    drake-servo simulate --robot gough-stewart --estimates gs.yaml\n\n"
        "The error lies mostly along the viewing ray: every limb plane contains the optical "
        "centre, so the joint's depth is fixed only through the offset R. The thesis's "
        "joint-invariant identification on the real Gough-Stewart (64 configurations, §4.1.3) is "
        "judged by the estimated points' projections in the image and by the reconstructed base "
        "against the CAD model (Figs. 4.6–4.7), without a figure of accuracy.\n",
    ),
    "identification_nacelle.md": (
        "nacelle",
        "# Nacelle identification (4.26)–(4.31)\n\n"
        "On the Par4, H4, I4R and I4L the legs 1, 2 (and 3, 4) hold one half of the nacelle: "
        "their observed bars end at points with a constant offset (4.29, which the thesis writes "
        "for the Par4 and the I4R),\n\n"
        "    cA¹21 = cA¹22 + γ cx_b − H cz_p1        (4.29)\n\n"
        "and each limb is tangent to its bar (4.26): cnʲ_iᵀ cA¹2i = −R. With (γ, H) known, the "
        "four limbs of legs 1 and 2 give cA¹22, hence cA¹21, by the linear system (4.31) — the "
        "thesis's estimate of the nacelle points of one image, from which it computes cx_e "
        "(`nacelle_points`; in the loop without joint sensors, `coordinates_from_limbs`). Over N "
        "configurations the same equations, stacked, are linear in the N points cA¹22,k and in "
        "(γ, H): `nacelle_identification` solves them by least squares (each configuration's "
        "point eliminated exactly), then Tukey reweighting, and `calibrate --method nacelle` "
        "writes the identified offsets as the platform points of the pair (its midpoint kept; "
        "the bar offsets −(H/2) z_pi, shared with the arms, kept). `--offset-model free` "
        "identifies a free vector d instead of γ x_b − H z_p.\n\n"
        "    drake-servo calibrate --robot par4 --method nacelle --noise-deg 0.2 --out par4.yaml "
        "--json\n"
        "    drake-servo simulate --robot par4 --estimates par4.yaml\n\n"
        "Refused with a clear error: fewer configurations than parameters + 1, a leg whose limbs "
        "do not move (a pure rotation of the Par4's nacelle leaves legs 3, 4 still, as the "
        "thesis's experiment on the real Par4 shows, §4.2.3, Fig. 4.23), a stacked (4.31) of "
        "σ_min/σ_max < 1e-7 on the nominal model's limbs (identical "
        "or collinear configurations). The I4L is refused structurally: its halves slide along "
        "the rails x_b and no limb sees γ (the stacked system is rank deficient along γ).\n\n"
        "What the limbs can and cannot give. The two limb planes of a bar {radius_cm:g} cm in "
        "radius seen from {distance_m:.1f} m (the Par4's nacelle at the goal) meet at "
        "{angle_deg:.2g}°; a limb noise of 0.2° moves the bar's depth by tens of cm. With the "
        "nacelle geometry known (the thesis's use) the points cA¹2i are good in the horizontal "
        "plane ({horizontal_mm:.2g} mm rms at 0.2°, table below), as the thesis finds from their "
        "projections in the image on the I4R and the Par4 (« une estimation correcte, dans le "
        "plan horizontal », §4.2.2.2, Figs. 4.21–4.22), and poor in depth ({depth_mm:.3g} mm), "
        "which the thesis does not report (their projection in the image of a camera looking "
        "down does not show it). The offsets themselves are weakly observable: their least "
        "squares estimate is {offset_mm:.3g} mm off at the thesis's noise, does not improve with "
        "N, and stays at {smallest_offset_mm:.3g} mm even at {smallest_noise:g}° (table below). "
        "Take (γ, H) from the design at realistic noise. The limb law with joint sensors is "
        "insensitive to these offsets at the goal (its margin stays −1 on the identified "
        "files): there A¹2i come from the joints and the directions (4.23).\n",
    ),
}


def write_pages(
    docs: Path, rows, growth, sweep, seeds, growth_seeds, loop_seeds, command, wall
) -> None:
    """docs/identification.md (the acceptance table) and a page per method."""
    table = acceptance_table(rows)
    figure = "figures/identification_{}.png"
    header = (
        f"Produced by `{command}` ({wall / 60:.1f} min on this machine); "
        "`docs/identification_study.json` holds every run.\n\n"
    )
    overview = (
        "# Identification of the geometry from vision\n\n"
        + header
        + "Simulated measurements at N = 64 configurations spread uniformly within ±6 cm and "
        "±0.15 rad of the goal (the thesis used the 64 configurations « les plus réparties dans "
        "l'espace de travail » for its joint-invariant identification on the real Gough-Stewart, "
        "§4.1.3); the largest error "
        "of any identified coordinate, in mm, over " + f"{seeds} seeds; then the limb law (joint "
        "sensors, λ = 1) run on the identified robot file from the robot's start for 30 s: "
        "converged (final pose error ≤ 1e-6 m and rad; simulated for the first "
        f"{loop_seeds} seeds) and the linearized margin at the goal (every seed; largest real "
        "part of the closed loop's eigenvalues, −λ = −1 with exact geometry).\n\n"
        "- [Pose-and-joint (2.44)](identification_pose_joint.md)\n"
        "- [Joint-invariant (3.75)–(3.77)](identification_joint_invariant.md)\n"
        "- [Nacelle (4.26)–(4.31)](identification_nacelle.md)\n\n"
        "`drake-servo calibrate --robot R --method M --noise-deg D --out FILE` writes the "
        "identified robot file; `drake-servo simulate --robot R --estimates FILE` runs the loop "
        "on it. With noise-free data every method recovers the true parameters to rounding "
        "(`tests/test_identification.py`: < 1e-8 m). The measurements here are the analytic "
        "camera's limbs and poses with the thesis's simulated limb noise (0.2°, §4.3.3) and a "
        "pose noise of our choice; the same table measured in rendered "
        "images is on [Identification from rendered images](identification_rendered.md).\n\n"
        + "\n".join(table)
        + "\n\n"
        f"![errors]({figure.format('errors')})\n\n"
        f"Mean largest error (mm, {growth_seeds} seeds) against the number of configurations:\n\n"
        + _growth_table(growth)
        + "\n\n"
        f"![configurations]({figure.format('configurations')})\n"
    )
    (docs / "identification.md").write_text(overview)
    for name, (method, text) in PAGES.items():
        mine = [line for line in table[1:] if f"| {method} |" in line]
        if method == "nacelle":
            if not sweep:
                print(f"{name} not written: it quotes the Par4's noise sweep", file=sys.stderr)
                continue
            text = text.format(**_nacelle_figures(sweep))  # the figures its text quotes
        page = text + "\n" + header + "\n".join(table[:1] + mine) + "\n\n"
        page += f"![errors]({figure.format('errors')})\n\n"
        keys = [k for k in growth if k[1] == method]
        if keys:
            page += (
                "Mean largest error (mm) against the number of configurations:\n\n"
                + _growth_table({k: growth[k] for k in keys})
                + "\n\n"
                f"![configurations]({figure.format('configurations')})\n\n"
            )
        if method == "nacelle":
            page += (
                "Par4, 64 configurations, against the limb noise (mean over "
                f"{growth_seeds} seeds; the points with the design's offsets):\n\n"
                + _sweep_table(sweep)
                + "\n\n"
                f"![noise]({figure.format('nacelle_noise')})\n"
            )
        (docs / name).write_text(page)


RENDERED_PAGE = (
    "# Identification from rendered images\n\n"
    "`drake-servo calibrate --camera rendered` measures what the "
    "[analytic rows](identification.md) simulate: each of the N = 64 configurations (the same "
    "design as there: seed s, ±6 cm and ±0.15 rad around the goal) is rendered by Drake "
    "(supersampling 2, the robot file's camera), "
    "the limbs are tracked in the image from the nominal model's prediction and the target's "
    "pose is estimated by PnP; no noise is added — the pixels are the noise. Configurations "
    "where a leg (or, for the pose-and-joint method, the target) is not measured are left out. "
    "Then, as for the analytic rows, the limb law (joint sensors, λ = 1, analytic camera) on the "
    "identified robot file: linearized margin for every seed, simulated for 30 s for the first "
    "{loop_seeds} seeds (converged: final pose error ≤ 1e-6 m and rad).\n\n"
    "One seed of one row:\n\n"
    "    drake-servo calibrate --robot gough-stewart --method joint-invariant --camera rendered "
    "--configurations 64 --seed 0 --out id.yaml --json\n"
    "    drake-servo simulate --robot gough-stewart --estimates id.yaml\n\n"
    "The table, {seeds} seeds per row: produced by {commands}; "
    "`docs/identification_rendered.json` holds every run.\n\n"
    "{table}\n\n"
    "The tracked limbs (a few hundredths of a pixel at the median, [rendering](rendering.md)) "
    "are far more precise than the thesis's 0.2° noise model: compare the joint-invariant and "
    "nacelle rows with the [analytic rows](identification.md) at that noise. The pose-and-joint "
    "method rests on PnP, whose depth error grows with the square of the distance: the "
    "Gough-Stewart's target is {distance[gough-stewart]:.2f} m from its camera at the goal, the "
    "Space's {distance[space]:.2f} m, and this method is the weakest on the Space with analytic "
    "poses too. The nacelle offsets rest on the depth of the bars, which the two limb planes of "
    "a thin bar fix poorly: the Par4's nacelle is {distance[par4]:.2f} m from its camera (raised "
    "so that the thesis's two trials stay in view, [par4](robots/par4.md)). The joint-invariant "
    "errors that remain are biases of edge location on a rendered, staircased image, which a "
    "least-squares fit over the workspace does not average out: they vary little from seed to "
    "seed (mean close to p95). The loop on every identified file is stable (linearized, every "
    "seed) and converges where simulated. "
    "`tests/test_identification.py` runs each method on 24 rendered configurations and checks "
    "that the identified file servoes stably.\n"
)


def rendered_study(cases, seeds, loop_seeds, workers, docs: Path, arguments: str) -> None:
    """The acceptance table from rendered images: docs/identification_rendered.{md,json}. Rows
    of the cases not run (``--robots`` or ``--methods`` chose fewer) are kept from the JSON,
    with the arguments of the command that made them."""
    start = time.perf_counter()
    with process_pool(workers) as pool:
        jobs = [
            (r, m, s, 64, None, True, s < loop_seeds, "rendered")
            for r, m in cases
            for s in range(seeds)
        ]
        print(f"rendered: {len(jobs)} identifications and loops", file=sys.stderr)
        rows = _run_all(pool, jobs, "rendered")
    wall = time.perf_counter() - start
    path = docs / "identification_rendered.json"
    kept, runs = [], []
    if path.exists():
        previous = pages.read_results(path)
        kept = [r for r in previous["rows"] if (r["robot"], r["method"]) not in set(cases)]
        superseded = set(cases)
        runs = [
            run
            for run in previous["runs"]
            if not {tuple(case) for case in run["cases"]} <= superseded
        ]
    runs.append({"arguments": arguments, "cases": cases, "wall_time_s": wall})
    path.write_text(json.dumps({"rows": kept + rows, "runs": runs}, indent=1, default=float))
    print(write_rendered_page(docs, seeds, loop_seeds))
    print(f"wall time {wall:.0f} s", file=sys.stderr)


def _camera_distance(robot: str) -> float:
    """Distance (m) from the camera to what the rendered page's sentence says it measures at
    the goal: the target (pose-and-joint robots) or the tool point (nacelle robots)."""
    setup = resolve(Scenario(robot=robot, law=LawConfig(name="pose")))
    if robot in ROBOTS["pose-joint"]:
        point_B = setup.model.target_pose(setup.goal)[1]
    else:
        point_B = setup.model.tool_pose(setup.goal)[1]
    return float(np.linalg.norm(setup.camera.X_CB.multiply(point_B)))


def write_rendered_page(docs: Path, seeds: int, loop_seeds: int) -> str:
    """docs/identification_rendered.md from the runs in docs/identification_rendered.json;
    returns the table."""
    stored = pages.read_results(docs / "identification_rendered.json")
    table = "\n".join(acceptance_table(stored["rows"], camera="rendered"))
    runs = stored["runs"]
    described = []
    for k, run in enumerate(runs):
        later = {tuple(c) for later_run in runs[k + 1 :] for c in later_run["cases"]}
        rows = [f"{r} / {m}" for r, m in run["cases"] if (r, m) not in later]
        which = f", the rows {', '.join(rows)}" if len(runs) > 1 else ""
        minutes = run["wall_time_s"] / 60
        command = pages.command(__file__, run["arguments"])
        described.append(f"`{command}` ({minutes:.0f} min on this machine{which})")
    commands = "; then ".join(described)
    (docs / "identification_rendered.md").write_text(
        RENDERED_PAGE.format(
            loop_seeds=loop_seeds,
            seeds=seeds,
            commands=commands,
            table=table,
            distance={r: _camera_distance(r) for r in ("gough-stewart", "space", "par4")},
        )
    )
    return table


def main(argv=None) -> None:
    arguments = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    arguments.add_argument("--seeds", type=int, default=50)
    arguments.add_argument("--robots", default="", help="comma-separated (default: all)")
    arguments.add_argument("--methods", default=",".join(ROBOTS), help="comma-separated")
    arguments.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    arguments.add_argument("--growth-seeds", type=int, default=20)
    arguments.add_argument(
        "--loop-seeds", type=int, default=10, help="seeds whose loop is simulated (all: linearized)"
    )
    arguments.add_argument("--docs", default="docs", help="folder of the pages (and figures/)")
    arguments.add_argument(
        "--camera",
        choices=("analytic", "rendered"),
        default="analytic",
        help="rendered: measure in Drake-rendered images; the acceptance table only",
    )
    args = arguments.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    robots = set(args.robots.split(",")) if args.robots else None
    cases = [(r, m) for m in methods for r in ROBOTS[m] if robots is None or r in robots]
    arguments_given = " ".join(argv or sys.argv[1:])
    if args.camera == "rendered":
        docs = Path(args.docs)
        rendered_study(cases, args.seeds, args.loop_seeds, args.workers, docs, arguments_given)
        return
    start = time.perf_counter()
    with process_pool(args.workers) as pool:
        jobs = [
            (r, m, s, 64, None, True, s < args.loop_seeds)
            for r, m in cases
            for s in range(args.seeds)
        ]
        print(f"acceptance: {len(jobs)} identifications and loops", file=sys.stderr)
        rows = _run_all(pool, jobs, "acceptance")
        growth_cases = [
            c
            for c in cases
            if c
            in {
                ("gough-stewart", "joint-invariant"),
                ("gough-stewart", "pose-joint"),
                ("par4", "nacelle"),
            }
        ]
        jobs = [
            (r, m, s, n, None, False)
            for r, m in growth_cases
            for n in CONFIGURATIONS
            for s in range(args.growth_seeds)
        ]
        growth_rows = _run_all(pool, jobs, "configurations")
        sweep_rows = []
        if ("par4", "nacelle") in cases:
            jobs = [
                ("par4", "nacelle", s, 64, {"noise_deg": a}, False)
                for a in NACELLE_NOISE_DEG
                for s in range(args.growth_seeds)
            ]
            sweep_rows = _run_all(pool, jobs, "nacelle noise")
    growth: dict = {}
    for r in growth_rows:
        growth.setdefault((r["robot"], r["method"]), {}).setdefault(r["configurations"], []).append(
            r["max_parameter_error_m"]
        )
    sweep: dict = {}
    for r, (a, _) in zip(
        sweep_rows,
        [(a, s) for a in NACELLE_NOISE_DEG for s in range(args.growth_seeds)],
        strict=True,
    ):
        sweep.setdefault(a, []).append(r)
    docs = Path(args.docs)
    figures(rows, growth, sweep, docs / "figures")
    wall = time.perf_counter() - start
    write_pages(
        docs,
        rows,
        growth,
        sweep,
        args.seeds,
        args.growth_seeds,
        args.loop_seeds,
        pages.command(__file__, arguments_given),
        wall,
    )
    (docs / "identification_study.json").write_text(
        json.dumps(
            {
                "rows": rows,
                "growth": [r for r in growth_rows],
                "noise_sweep": sweep_rows,
                "wall_time_s": wall,
            },
            indent=1,
            default=float,
        )
    )
    print("\n".join(acceptance_table(rows)))
    print(f"wall time {wall:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
