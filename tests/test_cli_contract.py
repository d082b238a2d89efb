"""The command line's contract (issue 14): bad input is refused before any work with exactly one
line on stderr that names the culprit, exit 2, nothing written; random option values and
corrupted robot files never give a traceback; Ctrl-C keeps a study's finished samples; a run
leaves its data."""

from __future__ import annotations

import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_servo.cli import EXIT_BAD_INPUT, EXIT_INTERRUPTED, main
from drake_servo.robots.description import robot_file_path

GS_FILE = robot_file_path("gough-stewart")


def _files(folder: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in folder.rglob("*")
        if p.is_file()
    }


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A folder with what the bad invocations point at: a file, a folder, a text file posing as a
    database, a study database, broken robot files."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "existing.txt").write_text("keep me\n")
    (tmp_path / "existing.yaml").write_text("keep me\n")
    (tmp_path / "folder").mkdir()
    (tmp_path / "notes.db").write_text("not a database\n")
    text = GS_FILE.read_text()
    (tmp_path / "infinite_radius.yaml").write_text(
        "\n".join(
            "leg_radius: .inf" if line.startswith("leg_radius:") else line
            for line in text.splitlines()
        )
    )
    (tmp_path / "misspelt.yaml").write_text(text.replace("leg_radius:", "leg_radiuss:"))
    par4 = GS_FILE.with_name("par4.yaml").read_text()
    (tmp_path / "bad_trial.yaml").write_text(par4.replace("law: pose", "law: psychic", 1))
    (tmp_path / "unsourced_trial.yaml").write_text(
        re.sub(r'(essai-2:(?:\n .*)*?\n    source: )"[^"]*"', r'\1""', par4)
    )
    (tmp_path / "tag.yaml").write_text("!!python/object/apply:os.system ['true']\n")
    return tmp_path


SIMULATE = ["simulate", "--duration", "0.5"]
MONTECARLO = ["montecarlo", "--samples", "2", "--db", "study.db"]
CALIBRATE = ["calibrate", "--out", "identified.yaml"]
# (invocation, a word of the one line that names the culprit)
BAD_INVOCATIONS = [
    ([], "command"),
    (["fly"], "fly"),
    (["robots", "--bogus"], "--bogus"),
    ([*SIMULATE, "--duration", "-5"], "--duration"),
    ([*SIMULATE, "--duration", "0"], "--duration"),
    ([*SIMULATE, "--duration", "nan"], "--duration"),
    ([*SIMULATE, "--duration", "inf"], "--duration"),
    ([*SIMULATE, "--duration", "ten"], "--duration"),
    ([*SIMULATE, "--gain", "0"], "--gain"),
    ([*SIMULATE, "--gain", "-1"], "--gain"),
    ([*SIMULATE, "--gain", "nan"], "--gain"),
    ([*SIMULATE, "--gain", "1e999"], "--gain"),
    ([*SIMULATE, "--tolerance", "0"], "--tolerance"),
    ([*SIMULATE, "--tolerance", "-1"], "--tolerance"),
    ([*SIMULATE, "--tolerance", "nan"], "--tolerance"),
    ([*SIMULATE, "--noise-deg", "-1"], "--noise-deg"),
    ([*SIMULATE, "--noise-deg", "nan"], "--noise-deg"),
    ([*SIMULATE, "--noise-deg", "400"], "--noise-deg"),
    ([*SIMULATE, "--seed", "-1"], "--seed"),
    ([*SIMULATE, "--seed", "1.5"], "--seed"),
    ([*SIMULATE, "--frame-rate", "0"], "--frame-rate"),
    ([*SIMULATE, "--frame-rate", "-30"], "--frame-rate"),
    ([*SIMULATE, "--latency-frames", "-1"], "--latency-frames"),
    ([*SIMULATE, "--latency-frames", "2"], "--latency-frames"),
    ([*SIMULATE, "--max-wall-time", "0"], "--max-wall-time"),
    ([*SIMULATE, "--supersampling", "3"], "--supersampling"),
    ([*SIMULATE, "--camera", "rendered", "--supersampling", "0"], "--supersampling"),
    ([*SIMULATE, "--camera", "rendered", "--supersampling", "100"], "--supersampling"),
    ([*SIMULATE, "--renderer", "gl"], "--renderer"),
    ([*SIMULATE, "--camera", "rendered", "--renderer", "opengl"], "--renderer"),
    ([*SIMULATE, "--camera", "rendered", "--sampled-camera"], "--sampled-camera"),
    ([*SIMULATE, "--camera", "rendered", "--noise-deg", "0.2"], "limb_noise_deg"),
    ([*SIMULATE, "--camera", "fisheye"], "--camera"),
    ([*SIMULATE, "--law", "telepathy"], "--law"),
    ([*SIMULATE, "--video", "run.mp4"], "--video"),
    ([*SIMULATE, "--camera", "rendered", "--video", "run.txt"], "--video"),
    ([*SIMULATE, "--out", "existing.txt"], "--out"),
    ([*SIMULATE, "--replay", "replay.txt"], "--replay"),
    ([*SIMULATE, "--replay", "folder"], "--replay"),
    ([*SIMULATE, "--replay", "missing/replay.html"], "--replay"),
    ([*SIMULATE, "--start=1,2"], "start"),
    ([*SIMULATE, "--start=nan,0,0.45,0,0,0"], "--start"),
    ([*SIMULATE, "--start=0,0,0.9,0,0,0"], "start"),
    ([*SIMULATE, "--goal=a,b"], "--goal"),
    ([*SIMULATE, "--trial", "essai-1"], "essai-1"),
    ([*SIMULATE, "--legs", "0"], "--legs"),
    ([*SIMULATE, "--legs", "1,1,2"], "legs"),
    ([*SIMULATE, "--legs", "1,3,9"], "legs"),
    ([*SIMULATE, "--legs", "1,2"], "observing legs 1, 2"),
    ([*SIMULATE, "--law", "pose", "--legs", "1,2,3"], "legs"),
    ([*SIMULATE, "--robot", "par4", "--no-joint-sensors", "--legs", "1,3"], "legs"),
    (["observability", "--law", "pose", "--minimal-leg-sets"], "--minimal-leg-sets"),
    (["observability", "--workspace-samples", "0"], "--workspace-samples"),
    ([*MONTECARLO, "--legs", "a"], "--legs"),
    ([*SIMULATE, "--robot", "par4", "--trial", "essai-9"], "essai-9"),
    ([*SIMULATE, "--robot", "bad_trial.yaml"], "trials.essai-1.law"),
    ([*SIMULATE, "--robot", "unsourced_trial.yaml"], "trials.essai-2.source"),
    ([*SIMULATE, "--adaptive-gain", "1,2"], "adaptive_gain"),
    ([*SIMULATE, "--adaptive-gain=-1,1,1"], "adaptive_gain"),
    ([*SIMULATE, "--adaptive-gain", "1,inf,3"], "--adaptive-gain"),
    ([*SIMULATE, "--robot", "no-such-robot"], "no-such-robot"),
    (
        [*SIMULATE, "--robot", "par4-omni", "--camera", "rendered", "--law", "pose", "--out", "o"],
        "target's dots",
    ),
    ([*SIMULATE, "--robot", "infinite_radius.yaml"], "leg_radius"),
    ([*SIMULATE, "--robot", "misspelt.yaml"], "leg_radiuss"),
    ([*SIMULATE, "--robot", "tag.yaml"], "tag.yaml"),
    ([*SIMULATE, "--estimates", "par4"], "estimates"),
    ([*SIMULATE, "--estimates", "space"], "estimates"),
    ([*SIMULATE, "--estimates", "missing.yaml"], "missing.yaml"),
    ([*SIMULATE, "--no-joint-sensors"], "joint sensors"),
    (["linearize", "--noise-deg", "0.5"], "--noise-deg"),
    (["linearize", "--camera", "rendered"], "--camera"),
    (["linearize", "--goal=0,0,0.45"], "goal"),
    (["linearize", "--estimates", "space"], "estimates"),
    (["linearize", "--duration", "1"], "--duration"),
    (["linearize", "--robot", "i4l", "--law", "directions"], "direction"),
    (["observability", "--goal=1"], "goal"),
    (["observability", "--robot", "nowhere"], "nowhere"),
    ([*MONTECARLO[:-2]], "--db"),
    (["montecarlo", "--samples", "0", "--db", "study.db"], "--samples"),
    (["montecarlo", "--samples", "-3", "--db", "study.db"], "--samples"),
    (["montecarlo", "--samples", "1.5", "--db", "study.db"], "--samples"),
    (["montecarlo", "--samples", "100000000", "--db", "study.db"], "--samples"),
    ([*MONTECARLO, "--workers", "0"], "--workers"),
    ([*MONTECARLO, "--workers", "-2"], "--workers"),
    ([*MONTECARLO, "--batch-size", "0"], "--batch-size"),
    ([*MONTECARLO, "--base-point-error", "-0.01"], "--base-point-error"),
    ([*MONTECARLO, "--focal-error", "nan"], "--focal-error"),
    ([*MONTECARLO, "--tolerance", "nan"], "--tolerance"),
    ([*MONTECARLO, "--duration", "-5"], "--duration"),
    ([*MONTECARLO, "--gain", "0"], "--gain"),
    ([*MONTECARLO, "--noise-deg", "-1"], "--noise-deg"),
    ([*MONTECARLO, "--law", "nope"], "--law"),
    ([*MONTECARLO, "--robot", "no-such-robot"], "no-such-robot"),
    ([*MONTECARLO, "--export", "samples.txt"], "samples.txt"),
    ([*MONTECARLO, "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "--workers"),
    (["montecarlo", "--samples", "2", "--db", "missing/study.db"], "--db"),
    (["montecarlo", "--samples", "2", "--db", "folder"], "--db"),
    (["montecarlo", "--samples", "2", "--db", "notes.db"], "--db"),
    ([*CALIBRATE[:-2]], "--out"),
    ([*CALIBRATE, "--configurations", "0"], "--configurations"),
    ([*CALIBRATE, "--noise-deg", "-1"], "--noise-deg"),
    ([*CALIBRATE, "--pose-noise-m", "nan"], "--pose-noise-m"),
    ([*CALIBRATE, "--supersampling", "2"], "--supersampling"),
    ([*CALIBRATE, "--method", "nacelle"], "nacelle"),
    ([*CALIBRATE, "--method", "guess"], "--method"),
    (["calibrate", "--out", "existing.yaml"], "--out"),
    (["calibrate", "--out", "identified.txt"], "--out"),
    (["calibrate", "--out", "missing/identified.yaml"], "--out"),
]


def test_the_table_is_large_and_covers_every_subcommand():
    assert len(BAD_INVOCATIONS) >= 50
    commands = {argv[0] for argv, _ in BAD_INVOCATIONS if argv}
    assert commands >= {
        "robots",
        "simulate",
        "linearize",
        "observability",
        "montecarlo",
        "calibrate",
    }


@pytest.mark.parametrize(
    ("argv", "culprit"), BAD_INVOCATIONS, ids=lambda v: " ".join(v) if isinstance(v, list) else None
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(workdir, capsys, argv, culprit):
    before = _files(workdir)
    assert main(argv) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert culprit in lines[0], lines[0]
    assert "Traceback" not in err and "Failure at" not in err
    assert out == ""
    assert _files(workdir) == before


def test_an_unreachable_scheduler_is_refused_in_seconds(workdir, capsys):
    start = time.monotonic()
    assert main([*MONTECARLO, "--scheduler", "tcp://127.0.0.1:1"]) == EXIT_BAD_INPUT
    assert time.monotonic() - start < 20
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--scheduler" in line
    assert not (workdir / "study.db").exists()


def test_a_study_db_is_left_as_it_was_by_a_refused_invocation(workdir, capsys):
    argv = ["montecarlo", "--samples", "2", "--seed", "1", "--duration", "1", "--db", "s.db"]
    assert main(argv) == 0
    before = _files(workdir)
    assert main(argv) == EXIT_BAD_INPUT  # the same study without --resume
    assert "--resume" in capsys.readouterr().err
    assert main([*argv, "--workers", "0"]) == EXIT_BAD_INPUT
    assert _files(workdir) == before


def test_json_is_valid_for_a_run_that_does_not_converge(capsys):
    status = main(["simulate", "--duration", "0.5", "--json"])
    summary = json.loads(capsys.readouterr().out, parse_constant=_no_constants)
    assert status == 1 and summary["exit_status"] == 1 and not summary["converged"]
    assert summary["exit_reason"] == "did not converge within the tolerance"
    assert summary["tolerance"] == 1e-6 and summary["camera"] == "analytic"
    assert summary["estimates"] is None


def _check_the_contract(status: int, out: str, err: str) -> None:
    """Exit 0, 1 or 2, no traceback; bad input in one line; valid JSON otherwise."""
    assert status in (0, 1, 2), err
    assert "Traceback" not in err and "Failure at" not in err
    if status == 2:
        assert len(err.strip().splitlines()) == 1, err
    else:
        json.loads(out, parse_constant=_no_constants)


def _no_constants(name: str):
    raise ValueError(f"{name} is not JSON")


# Random option values: finite, infinite, NaN, negative, huge, wrong type.
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**12), 10**12).map(str),
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e308", "-0", "abc", "", "1,2", "0x10"]),
    st.text(min_size=0, max_size=6),
)
OPTIONS = st.sampled_from(
    [
        "--gain",
        "--duration",
        "--tolerance",
        "--noise-deg",
        "--seed",
        "--frame-rate",
        "--latency-frames",
        "--start",
        "--goal",
        "--adaptive-gain",
        "--max-wall-time",
    ]
)


# Deterministic in CI; DRAKE_SERVO_FUZZ_EXAMPLES=2000 searches further by hand.
FUZZ = {
    "deadline": None,
    "derandomize": "DRAKE_SERVO_FUZZ_EXAMPLES" not in os.environ,
    "suppress_health_check": [HealthCheck.function_scoped_fixture],
}
EXAMPLES = int(os.environ.get("DRAKE_SERVO_FUZZ_EXAMPLES", "0"))


@settings(max_examples=EXAMPLES or 80, **FUZZ)
@given(option=OPTIONS, value=VALUES, command=st.sampled_from(["simulate", "linearize"]))
def test_random_option_values_never_crash(capsys, option, value, command):
    if command == "linearize" and option in ("--duration", "--tolerance", "--max-wall-time"):
        command = "simulate"
    base = [command, "--json"]
    if command == "simulate":
        base += ["--max-wall-time", "1"] if option != "--max-wall-time" else []
        base += ["--duration", "0.3"] if option != "--duration" else []
    status = main([*base, f"{option}={value}"])
    _check_the_contract(status, *capsys.readouterr())


def _paths(data, prefix=()):
    """Every leaf of a robot file's YAML tree, as a key path."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from _paths(value, (*prefix, index))
    else:
        yield prefix


# The Gough-Stewart's file, and the Par4's for its trials.
FUZZED_FILES = (GS_FILE, GS_FILE.with_name("par4.yaml"))
LEAVES = [
    (file, p)
    for file in FUZZED_FILES
    for p in _paths(yaml.safe_load(file.read_text()))
    if p and p[0] != "sources"
]
JUNK = st.sampled_from(
    [
        float("nan"),
        float("inf"),
        -float("inf"),
        -1.0,
        0.0,
        1e308,
        -1e308,
        "text",
        None,
        [],
        [1.0],
        {"a": 1},
        True,
        10**12,
    ]
)


@settings(max_examples=EXAMPLES or 60, **FUZZ)
@given(leaf=st.sampled_from(LEAVES), junk=JUNK)
def test_corrupted_robot_files_never_crash(tmp_path_factory, capsys, leaf, junk):
    file, leaf = leaf
    data = yaml.safe_load(file.read_text())
    node = data
    for key in leaf[:-1]:
        node = node[key]
    node[leaf[-1]] = junk
    path = tmp_path_factory.mktemp("robot") / "corrupted.yaml"
    path.write_text(yaml.safe_dump(data))
    status = main(["observability", "--robot", str(path), "--json"])
    _check_the_contract(status, *capsys.readouterr())


def _stored(db: Path) -> list[int]:
    with sqlite3.connect(db) as connection:
        try:
            return [r[0] for r in connection.execute("SELECT sample FROM samples ORDER BY sample")]
        except sqlite3.OperationalError:
            return []


def test_ctrl_c_stops_a_study_keeps_its_samples_and_says_how_to_resume(tmp_path):
    db = tmp_path / "interrupted.db"
    # Enough samples that the study is still running when the first are stored (about 3 s for
    # these 256 on 2 workers here).
    samples = 256
    argv = [
        "montecarlo",
        "--samples",
        str(samples),
        "--seed",
        "2",
        "--duration",
        "1",
        "--batch-size",
        "2",
        "--workers",
        "2",
        "--db",
        str(db),
    ]
    process = subprocess.Popen(
        [sys.executable, "-m", "drake_servo.cli", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # Ctrl-C's default action, also when this test runs as a background job (which ignores
        # SIGINT, and Python keeps an ignored SIGINT ignored).
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and not (db.exists() and len(_stored(db)) >= 2):
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    start = time.monotonic()
    _, err = process.communicate(timeout=30)
    assert time.monotonic() - start < 2.0
    assert process.returncode == EXIT_INTERRUPTED, err
    assert "Traceback" not in err
    assert "--resume" in err and "stored" in err
    kept = _stored(db)
    assert 2 <= len(kept) < samples and len(kept) % 2 == 0  # whole batches
    assert main([*argv, "--resume"]) == 0
    assert _stored(db) == list(range(samples))  # each exactly once (the primary key forbids twins)


def test_simulate_out_writes_the_logged_signals(tmp_path, capsys):
    assert (
        main(
            ["simulate", "--duration", "4", "--tolerance", "1e-1", "--json", "--out", str(tmp_path)]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    for name in ("run.csv", "run.parquet", "summary.json"):
        assert str(tmp_path / name) in summary["data"]
    csv = pd.read_csv(tmp_path / "run.csv")
    parquet = pd.read_parquet(tmp_path / "run.parquet")
    pd.testing.assert_frame_equal(csv, parquet, check_dtype=False)
    last = parquet.iloc[-1]
    assert last["translation_error_m"] == pytest.approx(summary["final_translation_error_m"])
    assert last["rotation_error_rad"] == pytest.approx(summary["final_rotation_error_rad"])
    assert last["time_s"] == pytest.approx(4.0)
    assert {
        "x_m",
        "yaw_rad",
        "q6_m",
        "qdot1_m_per_s",
        "w_z_rad_per_s",
        "feature_error_24",
        "leg6_visible",
        "running",
    } <= set(parquet.columns)
    assert np.all(parquet["running"] == 1)
    assert json.loads((tmp_path / "summary.json").read_text()) == summary


def test_help_states_the_exit_contract_and_every_default(capsys):
    from drake_servo.cli import parser

    root = parser()
    assert main(["--help"]) == 0
    assert "exit status" in capsys.readouterr().out
    commands = root._subparsers._group_actions[0].choices
    for name, sub in commands.items():
        text = sub.format_help()
        assert "exit status" in text, name
        for action in sub._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, (name, action.option_strings)


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("drake-servo ")


def test_broken_pipe_is_not_an_error():
    command = f"{sys.executable} -m drake_servo.cli robots | true"  # true reads nothing
    done = subprocess.run(
        ["bash", "-o", "pipefail", "-c", command],
        capture_output=True,
        text=True,
        env={**os.environ},
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr


def test_progress_shows_on_a_terminal_only():
    import io

    from drake_servo.progress import Progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal, pipe = Terminal(), io.StringIO()
    for stream in (terminal, pipe):
        progress = Progress(10, "samples", "study", stream=stream, delay=0.0, interval=0.0)
        for done in range(11):
            progress(done)
        progress.close()
    assert "study: 10/10 samples" in terminal.getvalue() and terminal.getvalue().endswith("\n")
    assert pipe.getvalue() == ""


def test_simulate_reports_its_progress_up_to_the_duration():
    from drake_servo.analysis.simulation import simulate
    from drake_servo.diagrams.scenario import RunConfig, Scenario

    seen = []
    simulate(
        Scenario(run=RunConfig(duration=2.0)), progress=lambda t, total: seen.append((t, total))
    )
    times = [t for t, _ in seen]
    assert len(seen) > 5 and times == sorted(times)
    assert times[-1] == pytest.approx(2.0) and {total for _, total in seen} == {2.0}


def test_a_replay_alone_does_not_announce_a_meshcat_server(tmp_path):
    replay = tmp_path / "run.html"
    argv = ["simulate", "--duration", "2", "--tolerance", "1", "--replay", str(replay)]
    done = subprocess.run(
        [sys.executable, "-m", "drake_servo.cli", *argv], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert replay.stat().st_size > 10_000
    assert "listening" not in done.stderr and "Meshcat" not in done.stderr


def test_the_gl_renderer_without_a_display_is_refused_in_one_line(monkeypatch, capsys):
    """--renderer gl needs an X display: without DISPLAY, one line says so, exit 2."""
    monkeypatch.delenv("DISPLAY", raising=False)
    argv = [*SIMULATE, "--camera", "rendered", "--renderer", "gl"]
    assert main(argv) == EXIT_BAD_INPUT
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "DISPLAY" in lines[0] and "Xvfb" in lines[0], lines
