"""Figures computed from results: a servo run's thesis-style plots (cf. Fig. 4.9–4.17) and camera
views, Monte Carlo histograms and scatter plots, eigenvalues of linearized loops; PNG or SVG."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.simulation import SimulationResult
from drake_servo.diagrams.scenario import LawConfig

FIGURE_NAMES = (
    "feature_errors",
    "joint_errors",
    "joint_velocities",
    "cartesian_velocities",
    "trajectory_3d",
)
FIGURE_FORMATS = ("png", "svg")
CAMERA_VIEW_FRAMES = 4  # camera_view_0 … camera_view_3 written by write_figures


def save_figure(
    figure, folder: str | Path, name: str, formats: Sequence[str] = ("png",), dpi: int = 120
) -> list[Path]:
    """Write ``figure`` as ``folder/<name>.<format>`` for each format (PNG, SVG), then close it."""
    unknown = set(formats) - set(FIGURE_FORMATS)
    if unknown or not formats:
        raise ValueError(f"figure formats: expected some of {FIGURE_FORMATS}, got {formats}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for extension in formats:
        path = folder / f"{name}.{extension}"
        # No date in the metadata: the same result gives the same file.
        metadata = {"Date": None} if extension == "svg" else {}
        figure.savefig(path, dpi=dpi, metadata=metadata)
        paths.append(path)
    plt.close(figure)
    return paths


# A servo run ---------------------------------------------------------------------------------
def _time_axes(title: str, ylabel: str):
    figure, axes = plt.subplots(figsize=(7.0, 4.0), layout="constrained")
    axes.set_title(title)
    axes.set_xlabel("time (s)")
    axes.set_ylabel(ylabel)
    axes.grid(True, alpha=0.3)
    return figure, axes


def _per_leg_lines(axes, times, values, label: str) -> None:
    for i in range(values.shape[1]):
        axes.plot(times, values[:, i], label=f"{label} {i + 1}")
    axes.legend(ncols=3, fontsize="small")


ERROR_TITLES = {
    "limbs": "Limb errors e = n × n* (3.55)",
    "directions": "Direction errors e = u × u* (3.54)",
    "pose": "Pose errors s = (t, θu) of the target (2.6), m and rad",
}


def plot_feature_errors(result: SimulationResult):
    """Components of the law's errors (limbs (3.55), directions (3.54)) and ‖e‖ (log scale)."""
    log = result.logs["feature_error_log"]
    figure, axes = _time_axes(ERROR_TITLES[result.setup.law], "component (unitless)")
    axes.plot(log.times, log.values, linewidth=0.8)
    norm_axes = axes.twinx()
    norm_axes.semilogy(log.times, np.linalg.norm(log.values, axis=1), "k--", label="‖e‖")
    norm_axes.set_ylabel("‖e‖ (log scale)")
    norm_axes.legend(loc="upper right")
    return figure


def plot_joint_errors(result: SimulationResult):
    """q_i − q_i* (mm or mrad), with q* the joint positions at the goal."""
    log = result.logs["joint_log"]
    q_goal = result.setup.model.joint_positions(result.setup.goal)
    figure, axes = _time_axes("Joint errors q − q*", "error (mm or mrad)")
    _per_leg_lines(axes, log.times, 1e3 * (log.values - q_goal), "joint")
    return figure


def plot_joint_velocities(result: SimulationResult):
    """Actuated joint velocities q̇ (mm/s or mrad/s) sent by the inverse kinematics block."""
    log = result.logs["joint_velocity_log"]
    figure, axes = _time_axes("Joint velocities q̇", "velocity (mm/s or mrad/s)")
    _per_leg_lines(axes, log.times, 1e3 * log.values, "joint")
    return figure


# Names of the angular components of the reduced twists (docs/conventions.md §Reduced
# coordinates), by DOF.
ANGULAR_TWIST_NAMES = {6: ("ωx", "ωy", "ωz"), 4: ("ωz (base z)",), 3: ()}


def plot_cartesian_velocities(result: SimulationResult):
    """The controller's (reduced) twist τ = [v; ω] at the camera origin, in the camera frame:
    6 DOF [v; ω], 4 DOF [v; ω_z], 3 DOF v."""
    log = result.logs["twist_log"]
    angular = ANGULAR_TWIST_NAMES[result.setup.model.dof]
    rows = 2 if angular else 1
    figure, panels = plt.subplots(
        rows, 1, figsize=(7.0, 2.5 + 2.5 * rows), sharex=True, layout="constrained", squeeze=False
    )
    top, bottom = panels[0, 0], panels[-1, 0]
    top.set_title("Cartesian velocity τ (at the camera origin, camera frame)")
    for k, name in enumerate("xyz"):
        top.plot(log.times, 1e3 * log.values[:, k], label=f"v{name}")
    for k, name in enumerate(angular):
        bottom.plot(log.times, log.values[:, 3 + k], label=name)
    top.set_ylabel("linear (mm/s)")
    if angular:
        bottom.set_ylabel("angular (rad/s)")
    bottom.set_xlabel("time (s)")
    for axes in panels[:, 0]:
        axes.grid(True, alpha=0.3)
        axes.legend(ncols=3, fontsize="small")
    return figure


def plot_trajectory_3d(result: SimulationResult):
    """The platform origin E in the camera frame C (as the thesis draws the end-effector's
    trajectory, e.g. Figs. 2.42–2.43), from the start (circle) to the goal (star)."""
    X_CB = result.setup.camera.X_CB
    R_CB, p_CB = X_CB.rotation().matrix(), X_CB.translation()
    p = (result.logs["pose_log"].values[:, :3] @ R_CB.T + p_CB) * 1e3
    goal = (R_CB @ result.setup.goal[:3] + p_CB) * 1e3
    figure = plt.figure(figsize=(6.0, 5.0), layout="constrained")
    axes = figure.add_subplot(projection="3d")
    axes.plot(p[:, 0], p[:, 1], p[:, 2], "b-", label="E")
    axes.scatter(*p[0], marker="o", color="tab:green", label="start")
    axes.scatter(*goal, marker="*", s=120, color="tab:red", label="goal")
    axes.set_title("End-effector trajectory (camera frame)")
    axes.set_xlabel("x (mm)")
    axes.set_ylabel("y (mm)")
    axes.set_zlabel("z (mm)")
    axes.legend()
    return figure


PLOTTERS = {
    "feature_errors": plot_feature_errors,
    "joint_errors": plot_joint_errors,
    "joint_velocities": plot_joint_velocities,
    "cartesian_velocities": plot_cartesian_velocities,
    "trajectory_3d": plot_trajectory_3d,
}


def write_figures(
    result: SimulationResult,
    folder: str | Path,
    formats: Sequence[str] = ("png",),
    camera_frames: int = CAMERA_VIEW_FRAMES,
) -> list[Path]:
    """Write every figure of FIGURE_NAMES, the camera views ``camera_view_<k>`` at
    ``camera_frames`` instants of the run and their panel ``camera_view_sequence``, as
    ``folder/<name>.<format>``; returns the paths."""
    paths = []
    for name in FIGURE_NAMES:
        paths += save_figure(PLOTTERS[name](result), folder, name, formats)
    if camera_frames > 0:
        samples = camera_view_samples(result, camera_frames)
        for k, figure in enumerate(camera_view_frames(result, samples)):
            paths += save_figure(figure, folder, f"camera_view_{k}", formats)
        figure = plot_camera_view_sequence(result, samples)
        paths += save_figure(figure, folder, "camera_view_sequence", formats)
    return paths


# What the camera sees ------------------------------------------------------------------------
def plot_robot_geometry(model, camera, x):
    """The robot at coordinates x in the base frame: observed leg elements (A1i → A2i), arms of
    revolute or slide actuators (A0i → A1i), the camera's position and optical axis."""
    legs = model.legs(x)
    figure = plt.figure(figsize=(6.0, 5.5), layout="constrained")
    axes = figure.add_subplot(projection="3d")
    for i in range(model.leg_count):
        a1, a2 = legs.p_FA1[i], legs.p_FA2[i]
        axes.plot(*np.c_[a1, a2], "-", linewidth=3, label=f"leg {i + 1}")
        a0 = model.base_points_B[i]
        if np.linalg.norm(a0 - a1) > 1e-9:
            axes.plot(*np.c_[a0, a1], "k-", linewidth=1.5)
    attachments = legs.p_FA2
    axes.plot(*np.r_[attachments, attachments[:1]].T, "k--", linewidth=1, label="nacelle joints")
    R_BP, p_BP = model.target_pose(x)
    dots = model.target_points_P @ R_BP.T + p_BP
    axes.scatter(*dots.T, s=8, color="tab:gray", label="target")
    p_BC = camera.X_BC.translation()
    z_BC = camera.X_BC.rotation().matrix()[:, 2]
    reach = 0.5 * np.linalg.norm(p_BC - np.asarray(x)[:3])
    axes.quiver(*p_BC, *(reach * z_BC), color="tab:red")
    axes.scatter(*p_BC, marker="s", color="tab:red", label="camera")
    points = np.vstack([legs.p_FA1, legs.p_FA2, model.base_points_B, p_BC[None]])
    centre, half = points.mean(axis=0), 0.5 * np.ptp(points, axis=0).max()
    for setter, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_zlabel("z (m)")
    axes.set_title(f"{model.name} at {np.round(x, 3).tolist()}")
    axes.legend(fontsize="small", loc="upper left")
    return figure


def _draw_image(axes, model, camera, x, style: str) -> None:
    """The limbs (3.9) of every observed leg over the leg's extent, in the leg's colour, and the
    target's dots, as the TRUE camera sees the robot at coordinates x (a pinhole's limbs are
    segments, a unified camera's arcs of conics: each is drawn through points of its generator)."""
    from drake_servo.math.lines import cylinder_limbs, limb_ends
    from drake_servo.systems.camera import analytic_target_pose

    legs = model.legs(x, X_FB=camera.X_CB)
    n_C = cylinder_limbs(legs.p_FA1, legs.u_F, model.leg_radius)
    ends = limb_ends(legs.p_FA1, legs.p_FA2, n_C, model.leg_radius)
    s = np.linspace(0.0, 1.0, 40)[:, None]
    for i, leg in enumerate(ends):
        for a, b in leg:
            curve = camera.pixels(a + s * (b - a))
            axes.plot(curve[:, 0], curve[:, 1], style, color=f"C{i}", linewidth=1.5)
    R_CP, p_CP = analytic_target_pose(model, camera, x)
    dots = camera.pixels(model.target_points_P @ R_CP.T + p_CP)
    axes.plot(dots[:, 0], dots[:, 1], "o" if style == "-" else "x", color="tab:gray", ms=3)


def _image_axes(axes, camera, title: str) -> None:
    axes.set_xlim(0, camera.width)
    axes.set_ylim(camera.height, 0)
    axes.set_aspect("equal")
    axes.set_xlabel("u (px)")
    axes.set_ylabel("v (px)")
    axes.set_title(title, fontsize="medium")


def _image_figure(camera, panels: int = 1):
    """A figure of ``panels`` image axes on a near-square grid (the extra axes hidden)."""
    columns = int(np.ceil(np.sqrt(panels)))
    rows = int(np.ceil(panels / columns))
    width = 7.0 if panels == 1 else 4.5 * columns
    height = rows * (width / columns * camera.height / camera.width + 0.5)
    figure, axes = plt.subplots(
        rows, columns, figsize=(width, height), layout="constrained", squeeze=False
    )
    for extra in axes.flat[panels:]:
        extra.set_visible(False)
    return figure, axes.flat[:panels]


def plot_camera_view(model, camera, x, x_desired=None, title: str | None = None):
    """What the analytic camera sees at coordinates x: the limbs of every observed leg over the
    leg's extent (solid, one colour per leg), the target's dots, and the desired limbs (dashed)
    when a goal ``x_desired`` is given."""
    figure, (axes,) = _image_figure(camera)
    _draw_image(axes, model, camera, x, "-")
    if x_desired is not None:
        _draw_image(axes, model, camera, x_desired, "--")
    _image_axes(axes, camera, title or f"{model.name}: camera view (solid: start, dashed: goal)")
    return figure


def camera_view_samples(result: SimulationResult, count: int = CAMERA_VIEW_FRAMES) -> np.ndarray:
    """Indices of ``count`` logged samples of a run: the first, the last, and between them the
    first at which the law's error ‖e‖ has fallen to (count − 1 − k)/(count − 1) of its initial
    value (evenly spaced in time where it never does, e.g. in a diverging run)."""
    log = result.logs["feature_error_log"]
    norm = np.linalg.norm(log.values, axis=1)
    last = len(norm) - 1
    samples = [0]
    for k in range(1, count - 1):
        below = np.flatnonzero(norm <= norm[0] * (count - 1 - k) / (count - 1))
        in_time = int(np.searchsorted(log.times, log.times[last] * k / (count - 1)))
        samples.append(int(below[0]) if below.size else min(in_time, last))
    return np.array([*samples, last][:count])


def _frame_title(result: SimulationResult, sample: int) -> str:
    log = result.logs["feature_error_log"]
    return f"t = {log.times[sample]:.2f} s, ‖e‖ = {np.linalg.norm(log.values[sample]):.3g}"


def camera_view_frames(result: SimulationResult, samples: Sequence[int] | None = None) -> list:
    """One figure per logged sample (default: camera_view_samples): the limbs the camera sees
    then (solid) over the desired limbs, those seen at the goal (dashed)."""
    samples = camera_view_samples(result) if samples is None else samples
    setup, poses = result.setup, result.logs["pose_log"].values
    return [
        plot_camera_view(
            setup.model,
            setup.camera,
            poses[k],
            setup.goal,
            f"{setup.robot} / {setup.law}: {_frame_title(result, k)} (dashed: desired)",
        )
        for k in samples
    ]


def plot_camera_view_sequence(result: SimulationResult, samples: Sequence[int] | None = None):
    """The camera views of a run side by side: at each sample the limbs seen (solid) and the
    desired ones (dashed)."""
    samples = camera_view_samples(result) if samples is None else samples
    setup, poses = result.setup, result.logs["pose_log"].values
    figure, panels = _image_figure(setup.camera, len(samples))
    for axes, k in zip(panels, samples, strict=True):
        _draw_image(axes, setup.model, setup.camera, poses[k], "-")
        _draw_image(axes, setup.model, setup.camera, setup.goal, "--")
        _image_axes(axes, setup.camera, _frame_title(result, k))
    figure.suptitle(f"{setup.robot} / {setup.law} servo: camera view (solid) and desired (dashed)")
    return figure


# Monte Carlo studies -------------------------------------------------------------------------
def sample_parameter_errors(results, study):
    """Size of each sample's estimation errors (a DataFrame indexed like ``results``): RMS shift
    of the base points A0i (m), camera position (m) and rotation (rad) errors, relative focal
    error, from the stored inputs and the study's true robot file."""
    import pandas as pd
    from pydrake.math import RigidTransform, RotationMatrix

    from drake_servo.diagrams.scenario import Scenario, resolve

    camera = resolve(Scenario(robot=study.robot, law=LawConfig(name=study.law))).camera
    rows = {}
    for index, inputs in results["inputs"].items():
        inputs = json.loads(inputs) if isinstance(inputs, str) else inputs
        offsets = np.asarray(inputs["base_point_offsets_B"])
        X_hat = RigidTransform(np.asarray(inputs["camera_X_BC"]))
        R_error = RotationMatrix(camera.X_BC.rotation().matrix().T @ X_hat.rotation().matrix())
        rows[index] = {
            "base_point_error_m": float(np.sqrt(np.mean(np.sum(offsets**2, axis=1)))),
            "camera_position_error_m": float(
                np.linalg.norm(X_hat.translation() - camera.X_BC.translation())
            ),
            "camera_rotation_error_rad": float(R_error.ToAngleAxis().angle()),
            "focal_error_relative": float(abs(inputs["camera_K"][0][0] / camera.K[0, 0] - 1.0)),
        }
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis(results.index.name)


PARAMETER_LABELS = {
    "base_point_error_m": "RMS base-point error ‖ΔA0i‖ (mm)",
    "camera_position_error_m": "camera position error (mm)",
    "camera_rotation_error_rad": "camera rotation error (mrad)",
    "focal_error_relative": "relative focal error (‰)",
}


def _outcome_masks(results) -> tuple[np.ndarray, np.ndarray]:
    converged = results["converged"].to_numpy().astype(bool)
    return converged, ~converged


def plot_montecarlo_histograms(results, tolerance: float | None = None):
    """Histograms (log scale) of the samples' final translation (m) and rotation (rad) errors,
    converged and not converged stacked, with the convergence tolerance."""
    converged, failed = _outcome_masks(results)
    figure, panels = plt.subplots(1, 2, figsize=(9.0, 3.8), layout="constrained")
    columns = (("final_translation_error_m", "m"), ("final_rotation_error_rad", "rad"))
    for axes, (column, unit) in zip(panels, columns, strict=True):
        values = results[column].to_numpy(dtype=float)
        finite = np.isfinite(values)
        values = np.clip(values, 1e-16, None)
        low, high = np.log10(values[finite].min()), np.log10(values[finite].max())
        bins = np.logspace(np.floor(low), np.ceil(high) + (high == low), 30)
        axes.hist(
            [values[finite & converged], values[finite & failed]],
            bins=bins,
            stacked=True,
            color=["tab:green", "tab:red"],
            label=["converged", "not converged"],
        )
        if tolerance is not None:
            axes.axvline(tolerance, color="k", linestyle=":", label=f"tolerance {tolerance:g}")
        axes.set_xscale("log")
        axes.set_xlabel(f"final {column.split('_')[1]} error ({unit})")
        axes.set_ylabel("samples")
        axes.grid(True, alpha=0.3)
    panels[0].legend(fontsize="small")
    figure.suptitle(f"Final errors of {len(results)} samples")
    return figure


def plot_montecarlo_scatter(results, study, parameter: str | None = None):
    """Per sample, against the size of its estimation error (``parameter``, a column of
    sample_parameter_errors; default: the first one the study varies): the final translation
    error, and the margin of the loop linearized at the goal (< 0: locally stable)."""
    sizes = sample_parameter_errors(results, study)
    if parameter is None:
        varied = [c for c in PARAMETER_LABELS if sizes[c].max() > 0.0]
        parameter = varied[0] if varied else "base_point_error_m"
    x = 1e3 * sizes[parameter].to_numpy()
    converged, failed = _outcome_masks(results)
    figure, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.8), layout="constrained")
    final = np.clip(results["final_translation_error_m"].to_numpy(dtype=float), 1e-16, None)
    margin = results["linearized_margin"].to_numpy(dtype=float)
    for mask, color, label in (
        (converged, "tab:green", "converged"),
        (failed, "tab:red", "not converged"),
    ):
        left.scatter(x[mask], final[mask], s=14, color=color, label=label)
        right.scatter(x[mask], margin[mask], s=14, color=color, label=label)
    left.axhline(study.tolerance, color="k", linestyle=":", label=f"tolerance {study.tolerance:g}")
    left.set_yscale("log")
    left.set_ylabel("final translation error (m)")
    right.axhline(0.0, color="k", linewidth=0.8)
    right.set_yscale("symlog", linthresh=1.0)  # linear within ±1/s, where λ = 1 puts the margins
    right.margins(y=0.1)
    right.set_ylabel("linearized margin max Re λ (1/s)")
    for axes in (left, right):
        axes.set_xlabel(PARAMETER_LABELS[parameter])
        axes.grid(True, alpha=0.3)
    left.legend(fontsize="small")
    figure.suptitle(f"{study.robot} / {study.law}: outcome against the estimation error")
    return figure


# Linearization -------------------------------------------------------------------------------
def plot_eigenvalues(linearizations: Mapping, gain: float | None = None):
    """Eigenvalues of linearized closed loops in the complex plane, one marker set per labelled
    result (``{label: LinearizationResult}``); −λ dotted when the gain is given. The loop is
    locally stable iff every eigenvalue lies left of the imaginary axis."""
    figure, axes = plt.subplots(figsize=(6.0, 4.2), layout="constrained")
    markers = "oxs^vd"
    everything = []
    for k, (label, result) in enumerate(linearizations.items()):
        z = np.asarray(result.eigenvalues)
        everything.append(z)
        axes.scatter(
            z.real, z.imag, marker=markers[k % len(markers)], s=40, label=f"{label} ({z.size})"
        )
    z = np.concatenate(everything)
    reach = max(np.abs(z).max(), 1e-3)
    right = max(z.real.max(), 0.0) + 0.2 * reach
    axes.axvspan(0.0, right, color="tab:red", alpha=0.08, label="unstable half-plane")
    axes.axvline(0.0, color="k", linewidth=0.8)
    if gain is not None:
        axes.axvline(-gain, color="tab:gray", linestyle=":", label=f"−λ (λ = {gain:g} 1/s)")
    half_height = max(1.3 * np.abs(z.imag).max(), 0.25 * reach)
    axes.set_xlim(min(z.real.min(), 0.0) - 0.15 * reach, right)
    axes.set_ylim(-half_height, half_height)
    axes.set_xlabel("Re (1/s)")
    axes.set_ylabel("Im (1/s)")
    axes.set_title("Eigenvalues of the loop linearized at the goal")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small")
    return figure
