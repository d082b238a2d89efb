"""Golden outputs of the command line: every shipped robot × law for simulate, linearize and
observability (analytic camera), a few options beyond the defaults, one rendered pinhole run, one
rendered omnidirectional run, one dynamic run and a seeded 20-sample Monte Carlo study.

    python tests/golden/record.py            # (re)write tests/golden/drake-X.Y/, this drake's
    python tests/golden/record.py --check    # compare this code's outputs with them

The outputs are compared number by number to 1e-12 (relative to max(1, |value|)), wall times,
rates and paths aside (tests/test_golden.py runs the check).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import shutil
import sqlite3
import sys
import tempfile
from importlib.metadata import version
from pathlib import Path

from drake_servo.cli import main

# One set of outputs per drake minor version: the two stacks CI runs differ in the last digits
# of some eigenvalues (about 1e-12) and in the bisections that stop within 1e-6.
HERE = Path(__file__).resolve().parent / ("drake-" + ".".join(version("drake").split(".")[:2]))
ROBOTS = (
    "gough-stewart",
    "gough-stewart-omni",
    "h4",
    "i4l",
    "i4r",
    "orthoglide",
    "par4",
    "par4-omni",
    "space",
)
LAWS = ("limbs", "directions", "pose")
# Keys whose values are measured on the clock or name temporary files.
UNSTABLE_KEYS = {"wall_time_s", "samples_per_second", "db", "figures", "data", "replay"}
# Keys the outputs gained after the recording: new fields, not changed results.
ADDED_KEYS = {"scenario"}
TOLERANCE = 1e-12
PARTIAL = HERE / "montecarlo_partial.sqlite"
MONTECARLO = ["--samples", "20", "--seed", "7", "--batch-size", "10", "--base-point-error", "0.02"]


def cases() -> dict[str, list[str]]:
    """Name → command line."""
    table: dict[str, list[str]] = {}
    for robot in ROBOTS:
        for law in LAWS:
            for command in ("simulate", "linearize", "observability"):
                table[f"{command}-{robot}-{law}"] = [command, "--robot", robot, "--law", law]
    table |= {
        "simulate-par4-trial": ["simulate", "--robot", "par4", "--trial", "essai-1"],
        "simulate-gough-stewart-legs": ["simulate", "--legs", "1,3,5", "--gain", "2"],
        "simulate-par4-no-joint-sensors": ["simulate", "--robot", "par4", "--no-joint-sensors"],
        "simulate-gough-stewart-adaptive": ["simulate", "--adaptive-gain", "8,0.8,200"],
        "simulate-gough-stewart-noise": [
            *("simulate", "--noise-deg", "0.2", "--seed", "3", "--duration", "4"),
        ],
        "simulate-gough-stewart-sampled": [
            *("simulate", "--sampled-camera", "--frame-rate", "25", "--latency-frames", "1"),
        ],
        "linearize-gough-stewart-sampled": [
            *("linearize", "--sampled-camera", "--frame-rate", "25", "--latency-frames", "1"),
        ],
        "observability-gough-stewart-leg-sets": [
            *("observability", "--minimal-leg-sets", "--workspace-samples", "5"),
        ],
        "simulate-rendered-pinhole": [
            *("simulate", "--camera", "rendered", "--renderer", "vtk", "--duration", "1"),
        ],
        "simulate-rendered-omni": [
            *("simulate", "--robot", "gough-stewart-omni", "--camera", "rendered"),
            *("--renderer", "vtk", "--duration", "1"),
        ],
        "simulate-dynamic": ["simulate", "--plant", "dynamic", "--duration", "2"],
    }
    return table


def run(argv: list[str]) -> dict:
    """The command's exit status and its --json output (or its one line on stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([*argv, "--json"])
    text = out.getvalue().strip()
    return {
        "argv": argv,
        "status": status,
        "output": json.loads(text) if text else None,
        "stderr": err.getvalue().strip() if status == 2 else None,
    }


def montecarlo(folder: Path) -> dict:
    """The seeded study, run whole, and the database it wrote."""
    db = folder / "montecarlo.sqlite"
    result = run(["montecarlo", *MONTECARLO, "--db", str(db)])
    result["argv"] = ["montecarlo", *MONTECARLO]
    return result, db


def partial_database(db: Path, target: Path) -> None:
    """The study's database as an interrupted run leaves it: its second batch missing."""
    shutil.copy(db, target)
    with sqlite3.connect(target) as connection:
        connection.execute("DELETE FROM samples WHERE sample >= 10")


def resumed(partial: Path, folder: Path) -> dict:
    db = folder / "resumed.sqlite"
    shutil.copy(partial, db)
    result = run(["montecarlo", *MONTECARLO, "--db", str(db), "--resume"])
    result["argv"] = ["montecarlo", *MONTECARLO]
    return result


def differences(expected, actual, where: str = "") -> list[str]:
    """Where two outputs differ, beyond TOLERANCE for numbers."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        found = []
        for key in sorted(set(expected) | set(actual)):
            if key in UNSTABLE_KEYS or (key in ADDED_KEYS and key not in expected):
                continue
            if key not in expected or key not in actual:
                found.append(f"{where}.{key}: only in {'actual' if key in actual else 'golden'}")
                continue
            found += differences(expected[key], actual[key], f"{where}.{key}")
        return found
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{where}: {len(expected)} items, now {len(actual)}"]
        return [
            d
            for i, (e, a) in enumerate(zip(expected, actual, strict=True))
            for d in differences(e, a, f"{where}[{i}]")
        ]
    numbers = (int, float)
    if (
        isinstance(expected, numbers)
        and isinstance(actual, numbers)
        and not isinstance(expected, bool)
        and not isinstance(actual, bool)
    ):
        if math.isclose(expected, actual, rel_tol=TOLERANCE, abs_tol=TOLERANCE):
            return []
        return [f"{where}: {expected!r}, now {actual!r}"]
    return [] if expected == actual else [f"{where}: {expected!r}, now {actual!r}"]


def golden_path(name: str) -> Path:
    return HERE / f"{name}.json"


def check(name: str, result: dict) -> list[str]:
    return differences(json.loads(golden_path(name).read_text()), result, name)


def main_(argv: list[str] | None = None) -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--check", action="store_true", help="compare instead of writing")
    options.add_argument("--only", default="", help="cases whose name contains this")
    args = options.parse_args(argv)
    HERE.mkdir(exist_ok=True)
    found: list[str] = []
    with tempfile.TemporaryDirectory() as folder:
        results = {name: run(argv) for name, argv in cases().items() if args.only in name}
        if "montecarlo".startswith(args.only) or args.only in "montecarlo":
            whole, db = montecarlo(Path(folder))
            results["montecarlo"] = whole
            if not args.check:
                partial_database(db, PARTIAL)
            results["montecarlo-resumed"] = resumed(PARTIAL, Path(folder))
        for name, result in results.items():
            if args.check:
                found += check(name, result)
            else:
                golden_path(name).write_text(json.dumps(result, indent=1) + "\n")
            print(f"{name}: status {result['status']}", file=sys.stderr)
    for line in found:
        print(line)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main_())
