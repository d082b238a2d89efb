"""What a wheel installs: every package of drake_servo/ and the robot files (a non-editable
install runs from it alone; .ci/run installs the README's demo that way)."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_wheel_holds_every_package_and_robot_file(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT), "-w", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("drake_servo-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    packages = {
        path.parent.relative_to(ROOT).as_posix()
        for path in (ROOT / "drake_servo").rglob("__init__.py")
    }
    assert packages, "no package found"
    missing = sorted(p for p in packages if f"{p}/__init__.py" not in names)
    assert not missing, f"packages missing from the wheel: {missing}"
    robots = {f"drake_servo/robot_files/{p.name}" for p in (ROOT / "robots").glob("*.yaml")}
    assert robots and robots <= names, sorted(robots - names)
    scenarios = {
        f"drake_servo/scenario_files/{p.name}" for p in (ROOT / "scenarios").glob("*.yaml")
    }
    assert scenarios and scenarios <= names, sorted(scenarios - names)


def test_the_installed_wheel_finds_its_robot_and_scenario_files(tmp_path):
    """Installed from the wheel (not from this checkout), the package reads the robot files and
    the example scenarios it carries."""
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT), "-w", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("drake_servo-*.whl")
    target = tmp_path / "installed"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), wheel],
        check=True,
        capture_output=True,
    )
    probe = (
        "import drake_servo, sys; "
        "from drake_servo.robots.description import available_robots, load_robot_description; "
        "from drake_servo.diagrams.scenario import available_scenarios, load_scenario; "
        "print(drake_servo.__file__); print(len(available_robots(variants=True))); "
        "print(load_robot_description('gough-stewart').name); "
        "print(load_scenario(available_scenarios()[0]).robot)"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(target)},
        capture_output=True,
        text=True,
        check=True,
    )
    where, count, name, robot = done.stdout.split()
    assert where.startswith(str(target)), where
    shipped = len(list((ROOT / "robots").glob("*.yaml")))
    assert (int(count), name, robot) == (shipped, "gough-stewart", robot)
