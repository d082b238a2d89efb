"""Scenarios: typed sections read from YAML, the one resolver, the shipped examples, and the
command line's --scenario (its flags override the file; --json carries the resolved scenario)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_servo.cli import EXIT_BAD_INPUT, main
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    ServoBatch,
    available_scenarios,
    load_scenario,
    resolve,
    stacked_setup,
)
from drake_servo.errors import InputError
from drake_servo.features.laws import Law


def run_json(capsys, argv: list[str]) -> tuple[int, dict]:
    status = main([*argv, "--json"])
    out = capsys.readouterr().out
    return status, json.loads(out) if out.strip() else {}


@pytest.mark.parametrize("name", available_scenarios())
def test_every_shipped_scenario_runs(capsys, name):
    status, summary = run_json(capsys, ["simulate", "--scenario", name])
    assert status in (0, 1), summary
    assert summary["failure"] is None, summary["failure"]
    assert load_scenario(data=summary["scenario"]) == load_scenario(name)


def test_a_run_repeats_from_the_scenario_its_json_output_carries(capsys, tmp_path):
    argv = ["simulate", "--gain", "2", "--legs", "1,3,5", "--duration", "3"]
    first_status, first = run_json(capsys, argv)
    path = tmp_path / "again.yaml"
    path.write_text(first["scenario"])
    again_status, again = run_json(capsys, ["simulate", "--scenario", str(path)])
    assert (first_status, first["gain"], first["legs"]) == (again_status, 2.0, [1, 3, 5])
    for key in ("final_translation_error_m", "final_rotation_error_rad", "integrator_steps"):
        assert again[key] == first[key]


def test_flags_override_the_file(capsys, tmp_path):
    path = tmp_path / "file.yaml"
    path.write_text("law: {name: directions, gain: 3.0}\nrun: {duration: 2.0}\n")
    _, summary = run_json(capsys, ["simulate", "--scenario", str(path), "--gain", "1.5"])
    assert (summary["law"], summary["gain"], summary["simulated_time_s"]) == (
        "directions",
        1.5,
        pytest.approx(2.0),
    )


@pytest.mark.parametrize(
    ("text", "culprit"),
    [
        ("law: {gian: 2.0}", "law.gian: unknown field (did you mean 'gain'?)"),
        ("lw: {gain: 2.0}", "lw: unknown field (did you mean 'law'?)"),
        ("camera: !RenderedCameraConfig {supersmapling: 3}", "did you mean 'supersampling'"),
        ("camera: !StereoCamera {}", "camera"),
        ("law: {gain: -1.0}", "law.gain: expected a finite number > 0"),
        ("noise: {limb_noise_deg: x}", "noise.limb_noise_deg"),
        ("law: {legs: [1, true]}", "law.legs"),
        ("run: {duration: .nan}", "run.duration"),
        ("start: 3", "start"),
        ("law: {name: pose, legs: [1, 2]}", "law.legs"),
        ("noise: {limb_noise_deg: 0.2}\ncamera: !RenderedCameraConfig {}", "limb_noise_deg"),
        ("sampling: {latency_frames: 2}", "latency_frames"),
        ("law: [", "scenario"),
    ],
)
def test_a_bad_scenario_file_is_refused_in_one_line_naming_the_field(
    capsys, tmp_path, text, culprit
):
    path = tmp_path / "bad.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ScenarioError) as refused:
        load_scenario(path)
    assert culprit in str(refused.value) and "\n" not in str(refused.value)
    assert main(["simulate", "--scenario", str(path)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0], err


def test_a_setup_carries_its_scenario_and_changing_it_re_validates():
    scenario = Scenario(law=LawConfig(gain=4.0), run=RunConfig(duration=2.0))
    setup = resolve(scenario)
    assert setup.scenario == scenario and setup.scenario is not scenario
    assert (setup.gain, setup.duration, setup.law) == (4.0, 2.0, Law.LIMBS)
    scenario.law.gain = 1.0  # the set-up keeps its own
    assert setup.gain == 4.0
    assert setup.updated({"law.gain": 2.0}).gain == 2.0
    with pytest.raises(ScenarioError, match=r"law\.legs"):
        setup.updated({"law.name": "pose", "law.legs": [1]})
    with pytest.raises(ScenarioError, match=r"law\.gian: unknown field"):
        setup.updated({"law.gian": 2.0})
    with pytest.raises(InputError, match="start"):
        setup.with_start([0.0, 0.0, 0.9, 0.0, 0.0, 0.0])  # unreachable
    with pytest.raises(ScenarioError, match=r"camera\.shading"):
        resolve(Scenario(camera=RenderedCameraConfig(shading="glossy")))


def test_a_batch_has_its_own_type():
    setup = resolve(Scenario())
    nudged = setup.with_start(setup.start + np.r_[0.01, 0, 0, 0, 0, 0])
    batch = stacked_setup([setup, nudged.updated({"noise.seed": 4})])
    assert isinstance(batch, ServoBatch)
    assert batch.start.shape == (2, 6) and batch.noise_seed.tolist() == [0, 4]
    with pytest.raises(ScenarioError, match="differ in scenario"):
        stacked_setup([setup, setup.updated({"law.gain": 2.0})])
