"""The 3D pose law of chapter 2 as the thesis defines it ((2.6)–(2.24); issue 15): its
interaction matrix against finite differences on every robot, the exact linear feedback with a
straight path of the target's origin in the camera frame, and a bend that grows with the
base-point errors."""

from __future__ import annotations

import numpy as np
import pytest
from test_kinematics_all_robots import (
    ROBOTS,
    check_blocks,
    configurations,
    fd_interaction,
    leg_block_errors,
)

from drake_servo.analysis.linearization import true_interaction_matrix
from drake_servo.analysis.robustness import path_bend, target_path, with_base_points_shifted
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import LawConfig, RunConfig, Scenario, resolve
from drake_servo.diagrams.servo import servo_task
from drake_servo.features.tasks import Measurements
from drake_servo.systems.camera import analytic_target_pose


def _pose_setup(robot: str, **changes):
    return resolve(Scenario(robot=robot, law=LawConfig(name="pose")).updated(changes))


@pytest.mark.parametrize("robot", ROBOTS)
def test_pose_interaction_matches_finite_differences(robot):
    """ṡ = L_s A V ((2.9)–(2.10) with τ_P = A V), V the reduced twist at the camera origin in
    C, against finite differences of s = (ᶜp_P* − ᶜp_P, θu) at random configurations."""
    setup = _pose_setup(robot)
    model, camera = setup.model, setup.camera
    task = servo_task(setup)

    def error(x):
        R_CP, p_CP = analytic_target_pose(model, camera, x)
        return task.error(Measurements(None, None, R_CP, p_CP))

    errors = []
    for x in (setup.goal, *configurations(robot)[:20]):
        L = true_interaction_matrix(setup, x)
        fd = fd_interaction(error, x, model.dof, camera.X_CB, np.zeros(3))
        errors.append(leg_block_errors(L, fd, 2))  # translation rows, rotation rows
    check_blocks(robot, "L_s A (pose), C at Co", errors)


@pytest.mark.parametrize("robot", ROBOTS)
def test_exact_geometry_gives_a_straight_path_in_the_camera_frame(robot):
    """With exact geometry (2.24) is an exact linear feedback, ṡ = −λ s: the target's origin
    goes to its goal along the straight segment of the camera frame (deviation < 1e-3 of its
    length), and the error decays as exp(−λt)."""
    scenario = Scenario(
        robot=robot, law=LawConfig(name="pose"), run=RunConfig(duration=6.0, tolerance=1e-2)
    )
    result = simulate(scenario)
    assert result.summary["failure"] is None
    path = target_path(result)
    length = np.linalg.norm(path[-1] - path[0])
    assert length > 0.01
    assert path_bend(path).max() < 1e-3 * length
    times, errors = result.logs["feature_error_log"].times, result.logs["feature_error_log"].values
    decay = np.linalg.norm(errors, axis=1) / np.linalg.norm(errors[0])
    np.testing.assert_allclose(decay, np.exp(-times), rtol=1e-4, atol=1e-9)


@pytest.mark.parametrize("axis_C", [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], ids=["x_C", "z_C"])
def test_the_bend_grows_with_the_base_point_errors(axis_C):
    """The thesis's robustness study (Tab. 2.9–2.10): every ᶜA0i shifted by 1, 6 and 20 cm along
    the camera's x or z, pose law, λ = 3, no joint sensors: the path bends more as the error
    grows."""
    base = resolve(
        Scenario(
            robot="gough-stewart",
            law=LawConfig(name="pose", gain=3.0, joint_sensors=False),
            run=RunConfig(duration=10.0),
        )
    )
    R_BC = base.camera.X_BC.rotation().matrix()
    bends = []
    for size in (0.0, 0.01, 0.06, 0.20):
        setup = with_base_points_shifted(base, size * R_BC @ np.asarray(axis_C))
        result = simulate(setup)
        assert result.summary["failure"] is None
        bends.append(path_bend(target_path(result)).max())
    assert bends[0] < 1e-6 and all(np.diff(bends) > 0), bends


@pytest.mark.parametrize("trial", ["essai-1", "essai-2"])
def test_the_par4_trials_of_the_thesis_run(trial):
    """Fig. 2.44 and 2.45 (§2.3.3): both trials start in view, their initial errors are those of
    Tab. 2.11 and 2.12 up to the real robot's measurement (the thesis's rotation printed
    signed: −0.26° for the pure translation of Essai 1), and the limb law reaches both goals (the
    pose law at the thesis's λ = 0.1 is run by the Par4 page's test, tests/test_docs.py)."""
    from drake_servo.analysis.trials import target_error
    from drake_servo.robots.description import load_robot_description

    reported = load_robot_description("par4").trials[trial].reported
    setup = _pose_setup("par4", trial=trial)
    translation, theta_u = target_error(setup, setup.start)
    assert translation * 1e3 == pytest.approx(reported.initial_translation_mm, abs=3.0)
    assert np.degrees(theta_u[2]) == pytest.approx(reported.initial_rotation_deg, abs=0.3)
    summary = simulate(Scenario(robot="par4", trial=trial, law=LawConfig(name="limbs"))).summary
    assert summary["converged"], summary["failure"]
