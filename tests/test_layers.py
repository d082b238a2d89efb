"""The package's layers hold: import-linter's layers contract (pyproject.toml) passes on the
package, fails on a copy with one upward import, and the package docstring lists its layers."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import drake_servo

ROOT = Path(__file__).resolve().parents[1]
CONTRACT = "drake_servo layers"
# import-linter's command, run by this interpreter (its script need not be on PATH).
LINT_IMPORTS = "from importlinter.cli import lint_imports_command; lint_imports_command()"


def lint_imports(folder: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the drake_servo package in ``folder``, with the pyproject.toml there."""
    return subprocess.run(
        [sys.executable, "-c", LINT_IMPORTS, "--no-cache", "--no-logo"],
        cwd=folder,
        env={**os.environ, "PYTHONPATH": str(folder)},
        capture_output=True,
        text=True,
    )


def test_the_layers_contract_is_kept():
    done = lint_imports(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"{CONTRACT} KEPT" in done.stdout


def test_an_upward_import_breaks_the_contract(tmp_path):
    shutil.copytree(
        ROOT / "drake_servo", tmp_path / "drake_servo", ignore=shutil.ignore_patterns("__pycache__")
    )
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    lowest = tmp_path / "drake_servo" / "math" / "__init__.py"
    lowest.write_text(lowest.read_text() + "import drake_servo.analysis\n")
    done = lint_imports(tmp_path)
    assert done.returncode != 0, done.stdout
    assert f"{CONTRACT} BROKEN" in done.stdout
    assert "drake_servo.math is not allowed to import drake_servo.analysis" in done.stdout


def test_the_package_docstring_lists_the_declared_layers():
    (contract,) = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
        "contracts"
    ]
    listed = re.findall(r"^- ``([\w |]+)``:", drake_servo.__doc__, flags=re.MULTILINE)
    assert listed == contract["layers"]
