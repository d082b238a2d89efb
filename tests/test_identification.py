"""Identification of the geometry from vision (issue 6): (2.44) and (3.75–3.77)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_servo.analysis.identification import (
    IdentificationError,
    calibrate,
    joint_invariant_identification,
    pose_joint_identification,
)
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.cli import main
from drake_servo.diagrams.scenario import Scenario, ScenarioError, resolve
from drake_servo.robots.description import load_robot_description


@pytest.mark.parametrize("robot", ["gough-stewart", "space"])
@pytest.mark.parametrize("method", ["pose-joint", "joint-invariant"])
def test_noise_free_data_recover_the_true_parameters(robot, method):
    _, report = calibrate(robot, method, configurations=20, seed=4)
    assert report.max_parameter_error_m < 1e-8
    assert report.rms_residual < 1e-10
    if method == "pose-joint":
        np.testing.assert_allclose(report.joint_offsets, 0.0, atol=1e-8)


def test_noise_degrades_gracefully_and_the_identified_loop_is_stable(tmp_path):
    identified, report = calibrate("gough-stewart", "joint-invariant", 64, noise_deg=0.2, seed=2)
    assert 1e-4 < report.max_parameter_error_m < 0.05
    path = tmp_path / "identified.yaml"
    assert (
        main(
            [
                "calibrate",
                "--method",
                "joint-invariant",
                "--noise-deg",
                "0.2",
                "--seed",
                "2",
                "--out",
                str(path),
            ]
        )
        == 0
    )
    loaded = load_robot_description(path)
    np.testing.assert_allclose(
        [leg.base_point_B for leg in loaded.legs], [leg.base_point_B for leg in identified.legs]
    )
    setup = resolve(Scenario(estimated_robot=str(path)))
    assert linearize_at_goal(setup).stable


def test_calibrate_json(tmp_path, capsys):
    assert (
        main(
            [
                "calibrate",
                "--method",
                "pose-joint",
                "--configurations",
                "12",
                "--out",
                str(tmp_path / "pj.yaml"),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    for key in ("method", "configurations", "noise_deg", "rms_residual", "max_parameter_error_m"):
        assert key in summary


def test_degenerate_data_are_clear_errors():
    with pytest.raises(IdentificationError, match="cannot identify 7 unknowns"):
        pose_joint_identification(
            np.tile(np.eye(3), (3, 1, 1)),
            np.zeros((3, 3)),
            np.ones((3, 6)),
            np.zeros((6, 3)),
            np.zeros((6, 3)),
        )
    same_plane = np.tile([[0.0, 0.0, 1.0]], (40, 1))  # a leg that never moves
    with pytest.raises(IdentificationError, match="span rank < 3"):
        joint_invariant_identification(same_plane, 0.015)
    identical = np.tile(np.eye(3), (10, 1, 1)), np.tile([0.0, 0.0, 0.5], (10, 1))
    with pytest.raises(IdentificationError, match="do not excite"):
        pose_joint_identification(*identical, np.ones((10, 6)), np.ones((6, 3)), np.zeros((6, 3)))
    with pytest.raises(ScenarioError, match="legs whose length is the joint"):
        calibrate("par4", "joint-invariant")


# Nacelle (4.26)–(4.31) ---------------------------------------------------------------------------
def _limbs(robot, xs):
    from drake_servo.analysis.identification import simulated_limbs

    setup = resolve(Scenario(robot=robot))
    return setup, simulated_limbs(setup.model, setup.camera.X_CB, xs, 0.0, 0)


@pytest.mark.parametrize("robot", ["par4", "h4", "i4r"])
@pytest.mark.parametrize("offset_model", ["thesis", "free"])
def test_nacelle_noise_free_data_recover_the_true_parameters(robot, offset_model):
    _, report = calibrate(robot, "nacelle", configurations=16, seed=3, offset_model=offset_model)
    assert report.max_parameter_error_m < 1e-8
    assert max(report.point_error_rms_m) < 1e-8
    for pair in report.nacelle_parameters:
        np.testing.assert_allclose(
            list(pair["identified"].values()), list(pair["true"].values()), atol=1e-8
        )


def test_nacelle_points_and_the_jacobian_of_4_31():
    from drake_servo.analysis.identification import (
        design_configurations,
        nacelle_limb_residuals,
        nacelle_limb_system,
        nacelle_points,
    )

    setup = resolve(Scenario(robot="par4"))
    xs = design_configurations(setup, 5, 0.06, 0.15, 1)
    _, n = _limbs("par4", xs)
    model, X_CB = setup.model, setup.camera.X_CB
    truth = np.array([model.legs(x, X_CB).p_FA2 for x in xs])
    d_C = truth[0, 0] - truth[0, 1]
    A_a, A_b = nacelle_points(n[:, 0], n[:, 1], d_C, model.leg_radius)  # (4.31) per image
    np.testing.assert_allclose(A_a, truth[:, 0], atol=1e-9)
    np.testing.assert_allclose(A_b, truth[:, 1], atol=1e-9)
    basis = np.random.default_rng(0).normal(size=(3, 2))
    M, c = nacelle_limb_system(n[:, 0], n[:, 1], model.leg_radius, basis)
    z = np.random.default_rng(1).normal(size=M.shape[1])
    r = nacelle_limb_residuals(z, n[:, 0], n[:, 1], model.leg_radius, basis)
    np.testing.assert_allclose(M @ z - c, r, atol=1e-12)
    h = 1e-6
    fd = np.column_stack(
        [
            (
                nacelle_limb_residuals(z + h * e, n[:, 0], n[:, 1], model.leg_radius, basis)
                - nacelle_limb_residuals(z - h * e, n[:, 0], n[:, 1], model.leg_radius, basis)
            )
            / (2 * h)
            for e in np.eye(len(z))
        ]
    )
    np.testing.assert_allclose(M, fd, atol=1e-8)


def test_nacelle_degenerate_data_are_clear_errors():
    from drake_servo.analysis.identification import nacelle_identification

    setup, _ = _limbs("i4r", [])
    goal, basis = setup.goal, np.eye(3)
    radius = setup.model.leg_radius
    few = _limbs("i4r", goal + np.outer([0.0, 0.01, 0.02], [1.0, 0.5, 0.2, 0.1]))[1]
    with pytest.raises(IdentificationError, match="3 configurations cannot identify"):
        nacelle_identification(few[:, 0], few[:, 1], radius, basis)
    collinear = _limbs("i4r", goal + np.outer(np.linspace(-0.05, 0.05, 12), [0, 0, 1, 0]))[1]
    with pytest.raises(IdentificationError, match="identical or collinear"):
        nacelle_identification(collinear[:, 0], collinear[:, 1], radius, basis)
    # A pure rotation of the Par4's nacelle: legs 3 and 4 do not move (thesis §4.2.3).
    turning = goal + np.outer(np.linspace(-0.1, 0.1, 12), [0, 0, 0, 1])
    n = _limbs("par4", turning)[1]
    with pytest.raises(IdentificationError, match="leg 3 does not move"):
        nacelle_identification(n[:, 2], n[:, 3], radius, basis, (3, 4))
    # The I4L's halves slide along its rails x_b: no limb sees γ.
    with pytest.raises(IdentificationError, match="offset the limbs cannot see"):
        calibrate("i4l", "nacelle", 32, noise_deg=0.2)
    with pytest.raises(ScenarioError, match="articulated nacelle"):
        calibrate("gough-stewart", "nacelle")


def test_calibrate_nacelle_writes_a_robot_file_the_loop_runs_on(tmp_path, capsys):
    path = tmp_path / "par4.yaml"
    argv = ["calibrate", "--robot", "par4", "--method", "nacelle", "--noise-deg", "0.2"]
    assert main([*argv, "--configurations", "64", "--out", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["method"] == "nacelle" and summary["noise_deg"] == 0.2
    for key in ("configurations", "rms_residual", "max_parameter_error_m", "nacelle_parameters"):
        assert key in summary
    loaded = load_robot_description(path)
    true = load_robot_description("par4")
    moved = [
        np.subtract(a.platform_point, b.platform_point)
        for a, b in zip(loaded.legs, true.legs, strict=True)
    ]
    assert np.abs(moved).max() > 0.0
    result = linearize_at_goal(resolve(Scenario(robot="par4", estimated_robot=str(path))))
    assert np.isfinite(result.margin)


@pytest.mark.parametrize(
    ("robot", "method", "bound_m"),
    [
        ("gough-stewart", "joint-invariant", 5e-3),
        ("gough-stewart", "pose-joint", 2e-2),
        ("par4", "nacelle", 1e-1),
        # slow-marked (CI time, 1–2 min each): the omni study runs both (docs/omni.md)
        pytest.param("gough-stewart-omni", "joint-invariant", 1e-3, marks=pytest.mark.slow),
        pytest.param("gough-stewart-omni", "pose-joint", 3e-2, marks=pytest.mark.slow),
    ],
)
def test_identification_from_rendered_images(robot, method, bound_m, tmp_path, capsys):
    """``calibrate --camera rendered``: limbs and target poses measured in rendered images (no
    added noise) identify the geometry — the Gough-Stewart's to millimetres, the Par4's nacelle
    offsets to centimetres from its camera 2.3 m away, where 0.2° of limb noise leaves them a
    metre off (docs/identification_rendered.md), the Gough-Stewart's base points from the
    great circles of its omni variant's rendered images (the joint invariants (3.75–3.77) of
    [DHAAM06]) to a millimetre, its base and platform points from the target poses measured
    through the omni model less well (its camera sees the target at 40 % of the size the
    perspective one does, docs/omni.md) — and the identified file is one the loop runs on."""
    out = tmp_path / "identified.yaml"
    argv = ["calibrate", "--robot", robot, "--method", method, "--camera", "rendered"]
    assert main([*argv, "--configurations", "24", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["camera"] == "rendered" and summary["configurations_used"] >= 12
    assert 0.0 < summary["max_parameter_error_m"] < bound_m, summary
    setup = resolve(Scenario(robot=robot, estimated_robot=str(out)))
    assert linearize_at_goal(setup).stable
    assert main([*argv, "--noise-deg", "0.2", "--out", str(tmp_path / "noisy.yaml")]) == 2
    assert "noise comes from its pixels" in capsys.readouterr().err
