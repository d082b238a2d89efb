"""Partial leg sets (issue 18): a leg law that observes some legs only — the hidden robot's
actuators (Briot, Martinet, Rosenzveig, IEEE T-RO 31(6), 2015). The minimal leg sets of full rank
against brute force over every subset, for every robot; the partial-set loop linearized and
simulated; rank-deficient sets refused."""

from __future__ import annotations

import dataclasses as dc
import itertools

import numpy as np
import pytest
from test_kinematics_all_robots import ROBOTS

from drake_servo.analysis.identification import design_configurations
from drake_servo.analysis.linearization import linearize_at_goal
from drake_servo.analysis.observability import minimal_leg_sets, observability
from drake_servo.analysis.simulation import simulate
from drake_servo.cli import main
from drake_servo.diagrams.scenario import LawConfig, RunConfig, Scenario, ScenarioError, resolve


@pytest.mark.parametrize("law", ["limbs", "directions"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_minimal_leg_sets_are_those_of_brute_force(robot, law):
    """Every subset's rank from its own set-up (observability of its observed rows), at the goal and
    at four workspace configurations; the minimal full-rank sets are those with no full-rank
    proper subset."""
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    configurations = np.vstack([setup.goal, design_configurations(setup, 4, 0.05, 0.1, seed=3)])
    n = setup.model.leg_count
    full = {
        legs
        for size in range(1, n + 1)
        for legs in itertools.combinations(range(n), size)
        if all(
            observability(dc.replace(setup, observed_legs=legs), x).observable
            for x in configurations
        )
    }
    brute = sorted(
        (tuple(i + 1 for i in s) for s in full if not any(t < set(s) for t in map(set, full))),
        key=lambda legs: (len(legs), legs),
    )
    assert minimal_leg_sets(setup, configurations) == brute


def test_three_gough_stewart_legs_servo_the_platform():
    """Three legs fix three lines through the base points, enough for the six DOF: the loop
    linearizes to six eigenvalues −λ and converges; two legs are refused with the missing
    motions named."""
    scenario = Scenario(robot="gough-stewart", law=LawConfig(name="limbs", legs=[1, 3, 5]))
    setup = resolve(scenario)
    assert setup.observed_legs == (0, 2, 4)
    eigenvalues = linearize_at_goal(setup).eigenvalues
    np.testing.assert_allclose(eigenvalues, -np.ones(6), atol=1e-8)
    result = simulate(scenario)
    assert result.summary["converged"], result.summary
    errors = result.logs["feature_error_log"].values
    unobserved = np.repeat(~setup.observed, 6)
    assert np.all(errors[:, unobserved] == 0.0)  # e holds the observed legs' rows only
    with pytest.raises(ScenarioError, match=r"observing legs 1, 2 cannot servo .* does not see"):
        simulate(scenario.updated({"law.legs": [1, 2]}))


@pytest.mark.parametrize(("robot", "legs"), [("par4", [1, 3]), ("orthoglide", [1, 2])])
def test_a_minimal_leg_set_linearizes_to_minus_lambda(robot, legs):
    for law in ("limbs", "directions"):
        setup = resolve(Scenario(robot=robot, law=LawConfig(name=law, gain=2.0, legs=legs)))
        eigenvalues = linearize_at_goal(setup).eigenvalues
        np.testing.assert_allclose(eigenvalues, -2.0 * np.ones(len(eigenvalues)), atol=1e-8)


def test_observability_lists_the_minimal_leg_sets(capsys):
    import json

    argv = ["observability", "--robot", "par4", "--minimal-leg-sets", "--workspace-samples", "8"]
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    sets = report["minimal_leg_sets"]
    assert sets["at_the_goal"] == [[1, 3], [1, 4], [2, 3], [2, 4]]
    assert sets["over_9_workspace_configurations"] == sets["at_the_goal"]
    assert main(["observability", "--robot", "par4", "--legs", "1,2", "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["legs"] == [1, 2] and report["rank"] < 4


def test_a_run_started_near_another_assembly_mode_ends_there_as_a_wrong_pose():
    """Three observed Gough-Stewart legs, direction law: the goal's features have a second
    assembly mode 33 mm away, within the joint ranges and in view; a run started 1 cm from it
    ends there — features at their goal, the pose not — and is reported as a wrong pose."""
    from drake_servo.analysis.assembly_modes import assembly_modes, pose_distance

    scenario = Scenario(
        robot="gough-stewart",
        law=LawConfig(name="directions", legs=[1, 2, 3]),
        run=RunConfig(duration=30.0, tolerance=1e-4),
    )
    setup = resolve(scenario)
    modes = assembly_modes(setup, setup.goal, (0, 1, 2), starts=256)
    other = next(
        m
        for m, within, seen in zip(
            modes.poses[1:], modes.within_ranges[1:], modes.legs_in_image[1:], strict=True
        )
        if within and seen
    )
    start = other + np.r_[0.006, -0.005, 0.005, 0.01, -0.01, 0.01]
    result = simulate(setup.with_start(start))
    assert result.summary["outcome"] == "wrong pose", result.summary
    assert pose_distance(setup.model, result.logs["pose_log"].values[-1], other) < 1e-4


def test_observability_reports_the_assembly_modes(capsys):
    import json

    argv = ["observability", "--assembly-modes", "--starts", "128", "--json"]
    assert main([*argv, "--legs", "1,3,5"]) == 0
    modes = json.loads(capsys.readouterr().out)["assembly_modes"]
    assert modes["count"] == len(modes["poses"]) >= 2
    assert modes["poses"][0] == pytest.approx([0.0, 0.0, 0.45, 0.0, 0.0, 0.0], abs=1e-9)
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["assembly_modes"]["count"] == 1
    assert main([*argv, "--legs", "1,2"]) == 2
    assert "continuum" in capsys.readouterr().err


def test_the_controller_reads_the_observed_legs_only():
    """The twist the controller commands for legs {1,3,5} is unchanged when the other legs'
    measured features change, and changes with an observed leg's; the error output holds zeros
    in the unobserved legs' rows."""
    from drake_servo.diagrams.servo import build_servo_diagram

    setup = resolve(Scenario(robot="gough-stewart", law=LawConfig(name="limbs", legs=[1, 3, 5])))
    diagram = build_servo_diagram(setup, with_loggers=False)
    controller = diagram.GetSubsystemByName("controller")
    context = diagram.CreateDefaultContext()
    own = controller.GetMyContextFromRoot(context)
    ports = ("limbs", "leg_directions_C", "target_pose_C", "estimated_kinematics")
    values = {
        "limbs": controller.GetInputPort("limbs").Eval(own).copy(),
        "leg_directions_C": controller.GetInputPort("leg_directions_C").Eval(own).copy(),
        "target_pose_C": controller.GetInputPort("target_pose_C").Eval(own).copy(),
    }
    kinematics = controller.GetInputPort("estimated_kinematics").Eval(own)
    validity = controller.GetInputPort("leg_validity").Eval(own).copy()

    def twist(limbs):
        alone = controller.CreateDefaultContext()
        for port in ports[:3]:
            controller.GetInputPort(port).FixValue(
                alone, limbs if port == "limbs" else values[port]
            )
        controller.GetInputPort("estimated_kinematics").FixValue(alone, kinematics)
        controller.GetInputPort("leg_validity").FixValue(alone, validity)
        V = controller.GetOutputPort("platform_twist_at_Co_in_C").Eval(alone).copy()
        e = controller.GetOutputPort("feature_error").Eval(alone).copy()
        return V, e

    V, e = twist(values["limbs"])
    assert np.linalg.norm(V) > 1e-6
    assert np.all(e.reshape(6, 6)[[1, 3, 5]] == 0.0) and np.any(e.reshape(6, 6)[[0, 2, 4]])
    limbs = values["limbs"].reshape(6, 2, 3)
    unobserved = limbs.copy()
    unobserved[[1, 3, 5]] = -limbs[[3, 5, 1]]
    np.testing.assert_array_equal(twist(unobserved.reshape(-1))[0], V)
    observed = limbs.copy()
    observed[0] = limbs[2]
    assert np.linalg.norm(twist(observed.reshape(-1))[0] - V) > 1e-6


@pytest.mark.parametrize(
    ("robot", "legs"), [("gough-stewart", (0, 2, 4)), ("par4", (0, 2)), ("orthoglide", (0, 1))]
)
def test_the_estimation_reads_the_observed_legs_directions_only(robot, legs):
    """With joint sensors and a partial set, the other legs' directions come from the nacelle pose
    the observed ones give: exact where the measurements are (every D̂_inv and M equal the full
    set's to 1e-12), blind to the other legs' measured directions, and the same for a stacked
    batch as for its samples one by one."""
    setup = resolve(Scenario(robot=robot, law=LawConfig(name="limbs")))
    model, X_CB = setup.model, setup.camera.X_CB
    x = design_configurations(setup, 2, 0.05, 0.1, seed=5)
    q = np.array([model.joint_positions(xi) for xi in x])
    u = np.array([model.legs(xi, X_FB=X_CB).u_F for xi in x])
    origin = np.zeros(3)
    for k in range(2):
        full = model.kinematics_from_measurements(q[k], u[k], X_CB, origin)
        part = model.kinematics_from_measurements(q[k], u[k], X_CB, origin, legs)
        for field in ("G1", "G12", "D_inv", "M"):
            np.testing.assert_allclose(getattr(part, field), getattr(full, field), atol=1e-12)
        others = [i for i in range(model.leg_count) if i not in legs]
        scrambled = u[k].copy()
        scrambled[others] = np.roll(scrambled[others], 1, axis=-1)
        blind = model.kinematics_from_measurements(q[k], scrambled, X_CB, origin, legs)
        np.testing.assert_array_equal(blind.D_inv, part.D_inv)
        moved = u[k].copy()
        moved[legs[0]] = moved[legs[-1]]
        seeing = model.kinematics_from_measurements(q[k], moved, X_CB, origin, legs)
        assert np.abs(seeing.D_inv - part.D_inv).max() > 1e-6
    stacked = model.kinematics_from_measurements(q, u, X_CB, origin, legs).D_inv
    for k in range(2):
        alone = model.kinematics_from_measurements(q[k], u[k], X_CB, origin, legs).D_inv
        np.testing.assert_allclose(stacked[k], alone, atol=1e-12)
