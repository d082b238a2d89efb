"""Every figure function runs on a short simulation, a tiny Monte Carlo study or a linearization,
and writes a non-empty PNG and SVG file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_servo.analysis import figures
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.montecarlo import MonteCarloStudy, ParameterErrors, StudyStore, run_study
from drake_servo.analysis.simulation import simulate
from drake_servo.cli import main
from drake_servo.diagrams.scenario import LawConfig, RunConfig, Scenario, resolve

BOTH = ("png", "svg")


def _assert_images(paths, names=None):
    for path in paths:
        data = path.read_bytes()
        assert len(data) > 5_000, path
        assert data.startswith(b"\x89PNG") if path.suffix == ".png" else b"<svg" in data[:2000]
    if names is not None:
        assert {(p.stem, p.suffix) for p in paths} == {(n, f".{e}") for n in names for e in BOTH}


@pytest.fixture(scope="module", params=["gough-stewart", "par4", "orthoglide"])
def run(request):
    """Short runs of a 6-, a 4- and a 3-DOF robot (their twists differ)."""
    return simulate(Scenario(robot=request.param, run=RunConfig(duration=2.0)))


def test_run_figures_and_camera_views_in_png_and_svg(run, tmp_path):
    paths = figures.write_figures(run, tmp_path, formats=BOTH)
    views = [f"camera_view_{k}" for k in range(figures.CAMERA_VIEW_FRAMES)]
    _assert_images(paths, [*figures.FIGURE_NAMES, *views, "camera_view_sequence"])


def test_camera_views_follow_the_run(run):
    samples = figures.camera_view_samples(run, 4)
    norm = np.linalg.norm(run.logs["feature_error_log"].values, axis=1)
    assert samples[0] == 0 and samples[-1] == len(norm) - 1
    assert np.all(np.diff(samples) > 0) and np.all(np.diff(norm[samples]) < 0)
    for figure in figures.camera_view_frames(run, samples):
        axes = figure.axes[0]
        lines = [line for line in axes.get_lines() if line.get_linestyle() in ("-", "--")]
        legs = run.setup.model.leg_count
        # two limbs per leg, seen now (solid) and at the goal (dashed)
        assert sum(line.get_linestyle() == "-" for line in lines) == 2 * legs
        assert sum(line.get_linestyle() == "--" for line in lines) == 2 * legs
        figures.plt.close(figure)


def test_robot_geometry_and_camera_view(tmp_path):
    setup = resolve(Scenario(robot="h4"))
    paths = figures.save_figure(
        figures.plot_robot_geometry(setup.model, setup.camera, setup.goal), tmp_path, "g", BOTH
    )
    view = figures.plot_camera_view(setup.model, setup.camera, setup.start, setup.goal)
    _assert_images(paths + figures.save_figure(view, tmp_path, "v", BOTH), ["g", "v"])


def test_eigenvalue_plot(tmp_path):
    setup = resolve(Scenario())
    estimated = resolve(Scenario(estimated_robot="gough-stewart", law=LawConfig(gain=2.0)))
    figure = figures.plot_eigenvalues(
        {"λ = 1": linearize_at_goal(setup), "λ = 2": linearize_at_goal(estimated)}, gain=1.0
    )
    points = np.concatenate([c.get_offsets() for c in figure.axes[0].collections[:2]])
    assert np.allclose(points[:, 0], [-1.0] * 6 + [-2.0] * 6) and np.allclose(points[:, 1], 0.0)
    _assert_images(figures.save_figure(figure, tmp_path, "eigenvalues", BOTH), ["eigenvalues"])


def test_montecarlo_plots_from_a_tiny_study(tmp_path):
    study = MonteCarloStudy(
        samples=3, duration=2.0, errors=ParameterErrors(base_point_m=0.01, focal_relative=0.01)
    )
    run_study(study, tmp_path / "study.db", progress=None)
    store = StudyStore(tmp_path / "study.db")
    results = store.dataframe(store.study_id(study, resume=True))
    sizes = figures.sample_parameter_errors(results, study)
    offsets = [np.asarray(json.loads(i)["base_point_offsets_B"]) for i in results["inputs"]]
    expected = [np.sqrt(np.mean(np.sum(o**2, axis=1))) for o in offsets]
    assert np.allclose(sizes["base_point_error_m"], expected)
    assert np.allclose(sizes["camera_position_error_m"], 0.0)
    assert sizes["focal_error_relative"].gt(0.0).all()
    paths = figures.save_figure(
        figures.plot_montecarlo_histograms(results, study.tolerance), tmp_path, "histograms", BOTH
    )
    paths += figures.save_figure(
        figures.plot_montecarlo_scatter(results, study), tmp_path, "scatter", BOTH
    )
    _assert_images(paths, ["histograms", "scatter"])


def test_unknown_format_is_refused(tmp_path):
    figure = figures.plt.figure()
    with pytest.raises(ValueError, match="figure formats"):
        figures.save_figure(figure, tmp_path, "x", ("jpg",))


def test_simulate_writes_svg_figures(tmp_path, capsys):
    arguments = ["simulate", "--duration", "1", "--out", str(tmp_path), "--json"]
    assert main([*arguments, "--figure-format", "svg"]) == 1  # ran, not converged in 1 s
    written = json.loads(capsys.readouterr().out)["figures"]
    assert written and all(path.endswith(".svg") for path in written)
    assert (tmp_path / "camera_view_0.svg").stat().st_size > 5_000
