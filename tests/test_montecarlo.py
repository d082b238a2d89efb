"""Monte Carlo studies (issue 5): reproducibility whatever runs them, resumption after a kill."""

from __future__ import annotations

import dataclasses
import gc
import json
import os
import signal
import subprocess
import sys
import threading
import time
import warnings

import dask.distributed as distributed
import numpy as np
import pandas as pd
import pytest

from drake_servo.analysis import montecarlo
from drake_servo.analysis.linearization import goal_state_matrices, linearize_at_goal, margin_of
from drake_servo.analysis.montecarlo import (
    MonteCarloStudy,
    ParameterErrors,
    StudyStore,
    read_export,
    run_batch,
    run_sample,
    run_study,
    sample_inputs,
    sample_setup,
)
from drake_servo.cli import main
from drake_servo.diagrams.scenario import KinematicPlantConfig, ScenarioError

STUDY = MonteCarloStudy(
    samples=6,
    seed=3,
    duration=3.0,
    tolerance=1e-2,
    errors=ParameterErrors(base_point_m=0.01, focal_relative=0.01),
    limb_noise_deg=0.1,
)
COLUMNS = (
    "sample",
    "inputs",
    "converged",
    "final_translation_error_m",
    "final_rotation_error_rad",
    "linearized_margin",
    "failure",
)


def outcomes(db) -> list[tuple]:
    store = StudyStore(db)
    (study_id,) = store.connection.execute("SELECT id FROM studies").fetchone()
    return [tuple(row[c] for c in COLUMNS) for row in store.rows(study_id)]


def test_sample_inputs_depend_only_on_seed_and_index():
    assert sample_inputs(STUDY, 4) == sample_inputs(STUDY, 4)
    assert sample_inputs(STUDY, 4) != sample_inputs(STUDY, 5)


def test_same_seed_same_results_with_one_two_workers_and_dask(tmp_path, monkeypatch):
    serial = run_study(STUDY, tmp_path / "serial.db", workers=1, progress=None)
    # Workers replaced every 2 samples (montecarlo.SAMPLES_PER_WORKER, as where pydrake keeps
    # every diagram): the results do not move.
    monkeypatch.setattr(montecarlo, "SAMPLES_PER_WORKER", 2)
    monkeypatch.setattr(montecarlo, "pydrake_frees_systems", lambda: False)
    run_study(STUDY, tmp_path / "pool.db", workers=2, progress=None)
    gc.collect()  # the earlier tests' pydrake objects: not in Dask's threads (montecarlo.run_study)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster,
        distributed.Client(cluster) as client,
    ):
        run_study(STUDY, tmp_path / "dask.db", executor=client.get_executor(), progress=None)
    expected = outcomes(tmp_path / "serial.db")
    assert len(expected) == STUDY.samples and serial["completed"] == STUDY.samples
    assert outcomes(tmp_path / "pool.db") == expected
    assert outcomes(tmp_path / "dask.db") == expected


def _fork_warnings(action) -> list[str]:
    """The fork-with-threads DeprecationWarnings (Python ≥ 3.12) while ``action`` runs beside a
    Python thread."""
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait, daemon=True)
    thread.start()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            action()
    finally:
        stop.set()
        thread.join()
    return [str(w.message) for w in caught if "fork()" in str(w.message)]


@pytest.mark.skipif(sys.version_info < (3, 12), reason="the warning is Python 3.12's")
def test_pools_never_fork_a_multi_threaded_process(tmp_path):
    def fork():
        if (pid := os.fork()) == 0:
            os._exit(0)
        os.waitpid(pid, 0)

    assert _fork_warnings(fork), "the detector sees a plain fork() beside a thread"
    small = MonteCarloStudy(samples=2, seed=1, duration=1.0, batch_size=1)
    assert not _fork_warnings(lambda: run_study(small, tmp_path / "s.db", workers=2, progress=None))


def test_a_finished_study_is_not_run_twice_by_accident(tmp_path):
    small = MonteCarloStudy(samples=1, seed=1, duration=1.0)
    run_study(small, tmp_path / "s.db", progress=None)
    with pytest.raises(ScenarioError, match="--resume"):
        run_study(small, tmp_path / "s.db", progress=None)
    assert run_study(small, tmp_path / "s.db", resume=True, progress=None)["completed"] == 1


def test_a_database_of_an_older_version_resumes_its_study(tmp_path):
    """A study stored before the `legs` field and the outcome columns: its description, read
    with today's defaults, is the same study; the table gains the columns; converged samples
    get their outcome, the others are counted unknown."""
    import sqlite3

    small = MonteCarloStudy(samples=2, seed=1, duration=1.0)
    db = tmp_path / "old.db"
    run_study(dataclasses.replace(small, samples=1), db, progress=None)
    with sqlite3.connect(db) as connection:  # as an older version left it
        old = json.loads(small.to_json())
        del old["legs"]
        old["samples"] = 1
        connection.execute("UPDATE studies SET description = ?", (json.dumps(old, sort_keys=True),))
        connection.execute("UPDATE samples SET converged = 0")
        connection.execute("ALTER TABLE samples DROP COLUMN outcome")
        connection.execute("ALTER TABLE samples DROP COLUMN final_feature_error")
    with pytest.raises(ScenarioError, match="--resume"):
        run_study(dataclasses.replace(small, samples=1), db, progress=None)
    summary = run_study(dataclasses.replace(small, samples=1), db, resume=True, progress=None)
    assert summary["completed"] == 1 and summary["outcomes"]["unknown"] == 1


def test_a_study_observes_its_leg_set():
    study = MonteCarloStudy(samples=2, seed=1, duration=1.0, legs=[1, 3, 5])
    setup = montecarlo.sample_setup(study, sample_inputs(study, 0))
    assert setup.observed_legs == (0, 2, 4)
    (row,) = run_batch(study.to_json(), [0])
    assert row["outcome"] in ("converged", "failed") and row["final_feature_error"] >= 0.0


def test_killed_study_resumes_with_every_sample_exactly_once(tmp_path):
    db = tmp_path / "killed.db"
    # Enough samples that the study is still running when the first are stored: killed early,
    # it leaves some of them (8 finished before the kill once batches got faster).
    samples = 100
    argv = [
        "montecarlo",
        "--samples",
        str(samples),
        "--seed",
        "5",
        "--duration",
        "2",
        "--batch-size",
        "2",
        "--db",
        str(db),
        "--base-point-error",
        "0.005",
    ]
    process = subprocess.Popen(
        [sys.executable, "-m", "drake_servo.cli", *argv],
        stderr=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:  # wait until a few samples are stored, then SIGKILL
        if db.exists() and len(_stored(db)) >= 2:
            break
        time.sleep(0.02)
    workers = _descendants(process.pid)  # the fork server and its workers
    assert workers, "a study runs in worker processes, serial ones included"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    deadline = time.monotonic() + 10.0
    while any(_running(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if _running(pid)], "orphan workers left running"
    stored = _stored(db)
    assert 2 <= len(stored) < samples, stored
    assert main([*argv, "--resume", "--json"]) == 0
    # each exactly once (the primary key forbids duplicates)
    assert _stored(db) == list(range(samples))
    reference = tmp_path / "reference.db"
    assert main([*argv[:-4], "--db", str(reference), "--base-point-error", "0.005"]) == 0
    assert outcomes(db) == outcomes(reference)


def _descendants(pid: int) -> list[int]:
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    parents[int(entry)] = int(stat.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
    found, todo = [], [pid]
    while todo:
        current = todo.pop()
        children = [child for child, parent in parents.items() if parent == current]
        found += children
        todo += children
    return found


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _stored(db) -> list[int]:
    import sqlite3

    with sqlite3.connect(db) as connection:
        try:
            return [r[0] for r in connection.execute("SELECT sample FROM samples ORDER BY sample")]
        except sqlite3.OperationalError:
            return []


def test_montecarlo_json_summary(tmp_path, capsys):
    assert (
        main(
            [
                "montecarlo",
                "--samples",
                "2",
                "--duration",
                "1",
                "--db",
                str(tmp_path / "j.db"),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    for key in ("samples", "completed", "converged_fraction", "wall_time_s", "samples_per_second"):
        assert key in summary
    for key in ("final_translation_error_m", "final_rotation_error_rad"):
        assert set(summary[key]) == {"p50", "p95", "max"}


def test_results_export_to_a_dataframe_csv_and_parquet_and_read_back(tmp_path, capsys):
    argv = ["montecarlo", "--samples", "2", "--seed", "2", "--duration", "1"]
    db = str(tmp_path / "d.db")
    assert main([*argv, "--db", db, "--export", str(tmp_path / "d.parquet")]) == 0
    store = StudyStore(db)
    frame = store.dataframe(1)
    assert list(frame.index) == [0, 1]
    assert set(json.loads(frame.loc[1, "inputs"])) >= {"start", "camera_K", "noise_seed"}
    pd.testing.assert_frame_equal(read_export(tmp_path / "d.parquet"), frame)
    store.export(1, tmp_path / "d.csv")
    assert (tmp_path / "d.csv").read_text().count("\n") == 3
    from_csv = read_export(tmp_path / "d.csv")
    numeric = frame.select_dtypes("number").columns
    pd.testing.assert_frame_equal(from_csv[numeric], frame[numeric])
    assert list(from_csv["inputs"]) == list(frame["inputs"])
    assert main([*argv, "--db", db, "--resume", "--export", str(tmp_path / "d.xlsx")]) == 2
    assert ".parquet file" in capsys.readouterr().err


def test_the_studys_integrator_settings_agree_with_a_single_runs():
    """The looser settings of a study (accuracy 1e-6, steps up to 1 s) against those of a single
    run (1e-8, 0.1 s) on noiseless ten-second samples: same verdicts, final errors within 2 %,
    the same time to converge (interpolated) within 0.05 s."""
    fast = MonteCarloStudy(samples=3, seed=0, duration=10.0, errors=ParameterErrors(0.01))
    careful = dataclasses.replace(fast, accuracy=1e-8, max_step_size=0.1)
    for index in range(fast.samples):
        quick, reference = run_sample(fast.to_json(), index), run_sample(careful.to_json(), index)
        assert quick["converged"] == reference["converged"]
        assert quick["failure"] == reference["failure"]
        for key in ("final_translation_error_m", "final_rotation_error_rad"):
            assert quick[key] == pytest.approx(reference[key], rel=0.02)
        if reference["converged"]:
            assert abs(quick["time_to_converge_s"] - reference["time_to_converge_s"]) < 0.05


def test_a_sample_over_its_wall_time_limit_is_recorded_failed_not_stalled():
    study = MonteCarloStudy(samples=1, seed=0, duration=10.0, max_wall_time_s=1e-9)
    row = run_sample(study.to_json(), 0)
    assert not row["converged"] and "s of wall time" in row["failure"], row


@pytest.mark.parametrize(
    ("robot", "law", "joint_sensors"),
    [("gough-stewart", "limbs", True), ("gough-stewart", "pose", True), ("par4", "limbs", False)],
)
def test_a_batch_of_samples_agrees_with_the_samples_run_alone(robot, law, joint_sensors):
    """Batches (the default) against samples run alone: same verdicts, margins within
    MARGIN_AGREEMENT (the batch's state matrices against each sample's Linearize), final errors
    within 2 %, times to converge within 0.05 s."""
    study = MonteCarloStudy(
        robot=robot,
        law=law,
        joint_sensors=joint_sensors,
        samples=4,
        seed=0,
        duration=10.0,
        errors=ParameterErrors(0.005),
    )
    text = study.to_json()
    for row in run_batch(text, list(range(study.samples))):
        alone = run_sample(text, row["sample"])
        assert row["inputs"] == alone["inputs"]
        assert row["converged"] == alone["converged"] and row["failure"] == alone["failure"]
        assert row["linearized_margin"] == pytest.approx(
            alone["linearized_margin"], abs=montecarlo.MARGIN_AGREEMENT
        )
        for key in ("final_translation_error_m", "final_rotation_error_rad"):
            assert row[key] == pytest.approx(alone[key], rel=0.02)
        if alone["converged"]:
            assert abs(row["time_to_converge_s"] - alone["time_to_converge_s"]) < 0.05


@pytest.mark.parametrize(
    "robot, law, joint_sensors",
    [
        ("gough-stewart", "limbs", True),
        ("gough-stewart", "directions", True),
        ("gough-stewart", "pose", False),
        ("par4", "limbs", True),
        ("orthoglide", "directions", True),
        ("space", "pose", True),
    ],
)
def test_batched_state_matrices_agree_with_drakes_linearize(robot, law, joint_sensors):
    """The Monte Carlo margins (central differences of the batched float loop at the goal)
    against Drake's Linearize (AutoDiffXd) of each sample's own loop, with base-point, focal and
    camera-pose errors: A to 1e-7 of its largest entry, margins to 1e-6 (MARGIN_AGREEMENT)."""
    study = MonteCarloStudy(
        robot=robot,
        law=law,
        joint_sensors=joint_sensors,
        samples=4,
        seed=1,
        errors=ParameterErrors(0.01, focal_relative=0.01, camera_position_m=0.01),
    )
    setups = [sample_setup(study, sample_inputs(study, i)) for i in range(study.samples)]
    for A, setup in zip(goal_state_matrices(setups), setups, strict=True):
        drake = linearize_at_goal(setup)
        assert np.abs(A - drake.A).max() < 1e-7 * np.abs(drake.A).max()
        assert abs(margin_of(A) - drake.margin) < montecarlo.MARGIN_AGREEMENT


def test_a_study_checks_its_margins_against_linearize_on_a_random_subsample(tmp_path):
    """Every study stores Drake's Linearize beside the batched margin for sample 0 and a random
    ~5 % of the others, and its summary says they agree."""
    study = dataclasses.replace(STUDY, samples=40, limb_noise_deg=0.0, duration=1.0)
    summary = run_study(study, tmp_path / "check.db", progress=None)
    checked = [i for i in range(study.samples) if montecarlo.checked_by_linearize(study, i)]
    assert 0 in checked and len(checked) < study.samples / 4
    store = StudyStore(tmp_path / "check.db")
    rows = store.rows(1)
    stored = [r["sample"] for r in rows if r["drake_linearize_margin"] is not None]
    assert stored == checked and summary["margin_check"]["checked"] == len(checked)
    assert summary["margin_check"]["agree"], summary["margin_check"]


def test_resuming_a_study_stored_with_another_batch_size_says_which(tmp_path, capsys):
    """A study stored with --batch-size 32 (the default before 64) is not started again by a
    --resume without it: one line names the batch size to pass; with it, it resumes."""
    study = dataclasses.replace(STUDY, samples=2, duration=1.0, batch_size=32)
    run_study(study, tmp_path / "old.db", progress=None)
    with pytest.raises(ScenarioError, match="--batch-size 32"):
        run_study(dataclasses.replace(study, batch_size=64), tmp_path / "old.db", resume=True)
    assert run_study(study, tmp_path / "old.db", resume=True, progress=None)["completed"] == 2
    assert f"(default {MonteCarloStudy.batch_size};" in " ".join(
        subprocess.run(
            [sys.executable, "-m", "drake_servo.cli", "montecarlo", "--help"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
    )


def test_a_study_on_the_dynamic_plant_runs_each_sample_alone(tmp_path, capsys):
    """`montecarlo --plant dynamic`: each sample runs alone on its own MultibodyPlant (the
    default batch is one sample), its outcome is that of simulate on the sample's set-up, and
    its margin is its loop's on the kinematic plant (Drake's Linearize)."""
    db = tmp_path / "dynamic.db"
    argv = ["montecarlo", "--samples", "2", "--seed", "4", "--duration", "2", "--db", str(db)]
    assert main([*argv, "--plant", "dynamic", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["completed"] == 2
    store = StudyStore(db)
    ((stored,),) = store.connection.execute("SELECT description FROM studies").fetchall()
    study = montecarlo._study_from_json(stored)  # what the command line made
    assert (study.plant, study.batch_size) == ("dynamic", 1)
    rows = {row["sample"]: row for row in store.rows(1)}
    for index in (0, 1):
        setup = sample_setup(study, sample_inputs(study, index))
        assert setup.plant == "dynamic"
        alone = montecarlo.simulate(setup).summary
        assert rows[index]["final_translation_error_m"] == pytest.approx(
            alone["final_translation_error_m"], rel=1e-9
        )
        kinematic = linearize_at_goal(setup.updated({"plant": KinematicPlantConfig()})).margin
        assert rows[index]["linearized_margin"] == pytest.approx(kinematic, rel=1e-9)
    assert main([*argv[:-1], str(tmp_path / "other.db"), "--no-friction"]) == 2
    assert "--no-friction applies to --plant dynamic only" in capsys.readouterr().err
