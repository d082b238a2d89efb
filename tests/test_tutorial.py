"""docs/tutorial.md runs: its python blocks, in order in one namespace, print what it shows."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _make_figures():
    spec = importlib.util.spec_from_file_location("make_figures", DOCS / "make_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _same_line(shown: str, printed: str) -> bool:
    """Same words, and numbers equal to 2 % (residuals below 1e-5 only as 'small')."""
    if NUMBER.sub("#", shown) != NUMBER.sub("#", printed):
        return False
    for a, b in zip(NUMBER.findall(shown), NUMBER.findall(printed), strict=True):
        x, y = float(a), float(b)
        if not (max(abs(x), abs(y)) < 1e-5 or y == pytest.approx(x, rel=0.02, abs=1e-9)):
            return False
    return True


def test_tutorial_runs_and_prints_what_it_shows(tmp_path):
    make_figures = _make_figures()
    text = (DOCS / "tutorial.md").read_text()
    blocks = make_figures.tutorial_blocks(text)
    python = [b for b in blocks if b["language"] == "python"]
    assert len(python) >= 6, "the tutorial's steps are python blocks"
    printed = make_figures.run_tutorial(tmp_path, text)
    for k, (block, out) in enumerate(zip(python, printed, strict=True), start=1):
        shown = blocks[block["output"]]["code"] if block["output"] is not None else ""
        shown_lines = [line.rstrip() for line in shown.splitlines()]
        printed_lines = [line.rstrip() for line in out.rstrip("\n").splitlines()]
        assert len(shown_lines) == len(printed_lines) and all(
            _same_line(a, b) for a, b in zip(shown_lines, printed_lines, strict=True)
        ), (
            f"python block {k} of docs/tutorial.md printed\n{out}\nbut the page shows\n{shown}\n"
            "(python docs/make_figures.py tutorial rewrites the outputs)"
        )
    for name in make_figures.TUTORIAL_FIGURES:
        assert (DOCS / "figures" / "tutorial" / f"{name}.png").is_file(), name
        assert next(tmp_path.rglob(f"{name}.png")).stat().st_size > 10_000, name


def test_the_tutorial_saved_as_one_script_runs_and_prints_what_it_shows(tmp_path):
    """The page's python blocks saved one after the other as a script and run by a Python
    process of their own, as a reader would: what it prints is every block's shown output."""
    make_figures = _make_figures()
    text = (DOCS / "tutorial.md").read_text()
    (tmp_path / "tutorial.py").write_text(make_figures.tutorial_script(text))
    done = subprocess.run(
        [sys.executable, "tutorial.py"], cwd=tmp_path, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr
    blocks = make_figures.tutorial_blocks(text)
    shown = "\n".join(
        blocks[b["output"]]["code"]
        for b in blocks
        if b["language"] == "python" and b["output"] is not None
    )
    shown_lines = [line.rstrip() for line in shown.splitlines()]
    printed_lines = [line.rstrip() for line in done.stdout.rstrip("\n").splitlines()]
    assert len(shown_lines) == len(printed_lines), done.stdout
    assert all(_same_line(a, b) for a, b in zip(shown_lines, printed_lines, strict=True)), (
        done.stdout
    )


def test_output_comparison_tolerates_residuals_only():
    assert _same_line("error 1.7e-08 m, t = 9.44 s", "error 3.1e-08 m, t = 9.45 s")
    assert not _same_line("t = 9.44 s", "t = 10.1 s")
    assert not _same_line("converged: True", "converged: False")
