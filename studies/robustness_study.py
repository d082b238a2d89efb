"""The thesis's robustness study (§2.2.3.2, Tab. 2.9–2.10: experiments on the real platform) in
simulation: the Gough-Stewart with every estimated base point ᶜA0i off by 1, 6 and 20 cm along the
camera's x and z axes (and, as an extra, along the base's), pose law and limb law — the linearized
margin, whether the loop converges, how the path of the target's origin in the camera frame bends
away from the straight line, the final errors with and without the 0.2° limb noise — and the
critical error along each camera axis (bisection on the margin's sign), for every robot.

    python studies/robustness_study.py [--out docs/robustness.md]
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.observability import observability
from drake_servo.analysis.robustness import (
    critical_error,
    margin_along,
    path_progress_and_bend,
    target_path,
    with_base_points_shifted,
    with_base_points_shifted_in_camera,
)
from drake_servo.analysis.simulation import SimulationResult, simulate
from drake_servo.diagrams.scenario import LawConfig, NoiseConfig, RunConfig, Scenario, resolve
from drake_servo.robots.description import (
    available_robots,
    load_robot_description,
    with_shifted_base_points,
)
from drake_servo.robots.model import ParallelRobotModel

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

SIZES_M = (0.01, 0.06, 0.20)
UNIT = {"x": np.array([1.0, 0.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}
# The thesis moved ᶠA0i = ᶜA0i (the fixed frame is the camera's, §2.1, §2.2.3.1): camera axes;
# the base's as an extra.
AXES = ("x_C", "z_C")
EXTRA_AXES = ("x_B", "z_B")
DURATION_S = 30.0  # at λ = 1; scaled by 1/λ
NOISE_DEG = 0.2


@dc.dataclass(frozen=True)
class Loop:
    """A loop of the study: law, gain, joint sensors, and its name in the tables."""

    name: str
    law: str
    gain: float = 1.0
    joint_sensors: bool = True

    def scenario(self, noise: float = 0.0) -> Scenario:
        return Scenario(
            robot="gough-stewart",
            law=LawConfig(name=self.law, gain=self.gain, joint_sensors=self.joint_sensors),
            noise=NoiseConfig(limb_noise_deg=noise, seed=1),
            run=RunConfig(duration=DURATION_S / self.gain, tolerance=1e-4),
        )


LOOPS = (
    Loop("pose, λ = 3, no joint sensors (the thesis's)", "pose", 3.0, False),
    Loop("pose", "pose"),
    Loop("limbs", "limbs"),
)


def shift(axis: str):
    """Every estimated base point moved by ``size`` along ``axis``: "x_C" (camera x), "z_B"."""
    direction, frame = UNIT[axis[0]], axis[2]
    if frame == "C":
        return lambda setup, size: with_base_points_shifted_in_camera(setup, size * direction)
    return lambda setup, size: with_base_points_shifted(setup, size * direction)


def deviation_mm(result: SimulationResult) -> float:
    """The largest distance of the target origin's path from the straight start–end segment."""
    return 1e3 * path_progress_and_bend(target_path(result))[1].max()


def _errors(summary) -> str:
    if summary["failure"]:
        return "failed: " + summary["failure"].split(":")[0]
    return (
        f"{1e3 * summary['final_translation_error_m']:.3g} / "
        f"{1e3 * summary['final_rotation_error_rad']:.3g}"
    )


def thesis_study() -> tuple[str, dict]:
    """The table, and the runs without noise by (loop, axis), nominal first, for the figures."""
    columns = (
        "loop", "error", "margin (1/s)", "converged",
        "largest deviation from the straight line (mm)", "final error, mm / mrad",
        "with 0.2° noise",
    )  # fmt: skip
    rows = [pages.table_head(columns)]
    runs: dict = {}
    for index, loop in enumerate(LOOPS):
        base = resolve(loop.scenario())
        nominal = simulate(base)
        rows.append(_row(loop, "none", margin_along(base, shift("x_C"), 0.0), nominal, base))
        for axis in AXES + (EXTRA_AXES if index == 0 else ()):
            runs[loop, axis] = [(0.0, nominal)]
            for size in SIZES_M:
                setup = shift(axis)(base, size)
                result = simulate(setup)
                runs[loop, axis].append((size, result))
                margin = margin_along(base, shift(axis), size)
                rows.append(_row(loop, f"{100 * size:g} cm along {axis}", margin, result, setup))
            print(f"{loop.name}: {axis} done", flush=True)
    return "\n".join(rows), runs


def _row(loop: Loop, error: str, margin: float, clean: SimulationResult, setup) -> str:
    s = clean.summary
    deviation = deviation_mm(clean)
    if loop.law == "pose":
        noisy = "– (no limbs)"
    else:
        noisy_setup = setup.updated({"noise.limb_noise_deg": NOISE_DEG, "noise.seed": 1})
        noisy = _errors(simulate(noisy_setup).summary)
    converged = "yes" if s["converged"] else "no"
    return pages.row(
        [loop.name, error, f"{margin:.3g}", converged, f"{deviation:.3g}", _errors(s), noisy]
    )


def plot_trajectories(loop: Loop, runs: dict):
    """For errors along the camera's x and z: the target origin's path in the camera frame (3D,
    mm) and its distance from the straight start–goal segment against the progress along it."""
    figure = plt.figure(figsize=(11.0, 8.0), layout="constrained")
    figure.suptitle(f"Gough-Stewart, {loop.name} law: paths with ᶜA0i errors")
    for column, axis in enumerate(AXES):
        space = figure.add_subplot(2, 2, column + 1, projection="3d")
        plane = figure.add_subplot(2, 2, column + 3)
        for size, result in runs[loop, axis]:
            path = 1e3 * target_path(result)
            label = "no error" if size == 0.0 else f"{100 * size:g} cm along {axis}"
            style = {"color": "k", "linestyle": "--"} if size == 0.0 else {}
            space.plot(*path.T, label=label, **style)
            progress, across = path_progress_and_bend(path)
            plane.plot(progress, across, label=label, **style)
        space.scatter(*path[0], color="tab:green", label="start")
        space.scatter(*path[-1], color="tab:red", marker="*", s=80, label="end")
        space.set_xlabel("x_C (mm)")
        space.set_ylabel("y_C (mm)")
        space.set_zlabel("z_C (mm)")
        space.set_title(f"target origin in the camera frame, errors along {axis}", fontsize="small")
        space.legend(fontsize="x-small")
        plane.set_xlabel("progress along the straight start–end segment")
        plane.set_ylabel("distance from the segment (mm)")
        plane.set_title(f"bending, errors along {axis}", fontsize="small")
        plane.grid(True, alpha=0.3)
        plane.legend(fontsize="x-small")
    return figure


def scattered(setup, size):
    """Every base point moved by ``size`` in its own random direction (fixed seed)."""
    description = load_robot_description(setup.robot)
    pattern = np.random.default_rng(0).normal(size=(len(description.legs), 3))
    pattern /= np.linalg.norm(pattern, axis=1, keepdims=True)
    estimated = with_shifted_base_points(description, size * pattern)
    return setup.with_estimates(ParallelRobotModel(estimated))


def critical_table() -> str:
    columns = (
        "robot",
        "law",
        "critical ᶜA0i error along x_C (cm)",
        "along z_C (cm)",
        "scattered (cm)",
    )
    rows = []
    for robot in available_robots():
        for law in ("limbs", "directions", "pose"):
            setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
            if not observability(setup).observable:
                continue
            cells = []
            for perturb in (shift("x_C"), shift("z_C"), scattered):
                critical = critical_error(setup, perturb, largest=0.5, tolerance=1e-3)
                cells.append("> 50" if critical is None else f"{100 * critical:.1f}")
            rows.append([robot, law, *cells])
    return pages.table(columns, rows)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--out", default="docs/robustness.md")
    args = arguments.parse_args()
    out = Path(args.out)
    folder = out.parent / "figures" / "robustness"
    folder.mkdir(parents=True, exist_ok=True)
    thesis, runs = thesis_study()
    pictures = []
    for k, loop in enumerate(LOOPS):
        name = f"trajectories_{loop.law}_{k}.png"
        figure = plot_trajectories(loop, runs)
        figure.savefig(folder / name, dpi=80)
        plt.close(figure)
        pictures.append(f"![{loop.name}](figures/robustness/{name})")
    critical = critical_table()
    out.write_text(page(thesis, runs, critical, pictures))
    print(thesis, critical, sep="\n\n")


def convergence_sentence(runs: dict) -> str:
    failed = [
        f"{loop.name} with {100 * size:g} cm along {axis}"
        for (loop, axis), results in runs.items()
        for size, result in results
        if not result.summary["converged"]
    ]
    if not failed:
        return "Every run of the study converges, as the thesis's runs did (§2.2.3.2)."
    return "These runs do not converge: " + "; ".join(failed) + "."


def bending_sentence(runs: dict) -> str:
    """The largest deviation from the straight line, per loop and axis, by error size."""
    parts = []
    for (loop, axis), results in runs.items():
        sizes = ", ".join(
            f"{deviation_mm(r):.3g}" + (" (none)" if size == 0.0 else f" ({100 * size:g} cm)")
            for size, r in results
        )
        parts.append(f"{loop.name}, along {axis}: {sizes} mm")
    return "Largest deviation from the straight line — " + "; ".join(parts) + "."


def thesis_trial(runs: dict) -> str:
    """The initial errors of the study's runs against the thesis's trial."""
    s = next(iter(runs.values()))[0][1].summary
    return (
        f"The runs start from the robot file's start, {1e3 * s['initial_translation_error_m']:.1f}"
        f" mm and {np.degrees(s['initial_rotation_error_rad']):.1f}° from the goal; the thesis's "
        "trial (its Essai 1, Fig. 2.14) started 94.16 mm and 17.87° away (Tab. 2.9–2.10)."
    )


def page(thesis: str, runs: dict, critical: str, pictures: list[str]) -> str:
    return (
        "# Robustness to calibration errors\n\n"
        f"Produced by `{pages.command(__file__)}`. Every estimated base point is moved "
        "by the same error; the plant and camera keep the true geometry. The thesis's study, "
        "experiments on the real platform (§2.2.3.2, Tab. 2.9–2.10, Figs. 2.30–2.35), moved the "
        "points ᶠA0i of the model by 1, 6 and 20 cm along x and along z, ᶠ being the fixed frame, "
        "the camera's for a camera watching the robot (§2.1; ᶠA0i = ᶜA0i, §2.2.3.1): the table "
        "moves ᶜA0i along the camera's x_C and z_C, and, for the "
        "thesis's loop, along the base's x_B and z_B as well. The margin is the largest real "
        "part of the eigenvalues of Drake's `Linearize` of the loop at the goal; the runs last "
        f"{DURATION_S:g}/λ s; converged means both final errors below 0.1 mm and 0.1 mrad. The "
        "thesis ran its study with the pose law, λ = 3 and no joint measurements (§2.2.3.2: « la "
        "commande basée sur l'identification (pas de mesures articulaires) »; the pose is then "
        "the measured one, (2.43)); the table adds the pose and limb laws at λ = 1 with joint "
        "sensors (the limb law needs them on the Gough-Stewart). The limb noise is the thesis's "
        f"simulated image noise, every limb turned by a random angle of amplitude {NOISE_DEG}° "
        "(§4.3.3), drawn as this project does (docs/conventions.md §Camera) at each camera frame, "
        "seed 1; the pose law observes no limbs. "
        f"{thesis_trial(runs)}\n\n"
        "## The thesis's study on the Gough-Stewart\n\n"
        f"{thesis}\n\n"
        f"{convergence_sentence(runs)} The deviation column is the largest distance of the "
        "target origin's path in the camera frame — the point the pose law (2.24) drives "
        "along a straight line when the geometry is exact (docs/laws.md) — from the straight "
        "segment between its start and its end; the figures show the paths (top) and that "
        "distance along the way (bottom). "
        f"{bending_sentence(runs)} The thesis's runs were experiments on the real robot: its "
        "3D trajectories stayed nearly linear below about 6 cm of error along x and turned "
        "parabolic beyond (§2.2.3.2), and its final errors were 1.88–2.5 mm and 0.61–0.89° along "
        "x, 1.9–2.7 mm and 0.52–0.88° along z (Tab. 2.9–2.10): a real camera and real actuators, "
        "which this kinematic simulation does not model.\n\n"
        + "\n".join(pictures)
        + "\n\n## Critical error along each camera axis, every robot and law\n\n"
        "The smallest shift of all base points along the camera's x or z — or of each base "
        'point in its own random direction ("scattered", seed 0) — at which the linearized loop '
        "loses stability (bisection to 1 mm on the sign of the margin; searched up to 50 cm). A "
        "common shift of every base point is tolerated far beyond the thesis's 20 cm; scattered "
        "errors are not always (last column). Maps over error directions, camera rotation and "
        "focal errors: [stability maps](stability.md).\n\n"
        f"{critical}\n"
    )


if __name__ == "__main__":
    main()
