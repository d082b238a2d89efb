"""The docs that are generated from the code stay in step with it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_cli_reference_is_the_parsers_help():
    spec = importlib.util.spec_from_file_location("make_figures", DOCS / "make_figures.py")
    make_figures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_figures)
    assert (DOCS / "cli.md").read_text() == make_figures.cli_reference(), (
        "docs/cli.md is stale: run python docs/make_figures.py"
    )


def test_every_robot_has_a_page_and_every_page_link_resolves():
    from drake_servo.robots.description import available_robots

    for robot in available_robots():
        assert (DOCS / "robots" / f"{robot}.md").is_file(), robot
    for page in DOCS.rglob("*.md"):
        for line in page.read_text().splitlines():
            for piece in line.split("](")[1:]:
                target = piece.split(")")[0]
                if target.startswith(("http", "#")):
                    continue
                assert (page.parent / target.split("#")[0]).exists(), (page, target)


def _minor(version: str) -> str:
    return ".".join(version.split(".")[:2])


def test_the_readme_lists_the_versions_this_runs_on():
    """The README's table of supported versions has a row for this interpreter and what pip
    installed beside it (drake exactly; NumPy, SciPy and OpenCV to the minor version)."""
    import sys
    from importlib.metadata import version

    readme = (DOCS.parent / "README.md").read_text()
    table = readme.split("### Supported versions", 1)[1].split("\n\n")[2]
    rows = {
        tuple(cell.strip() for cell in line.strip("|").split("|"))[:5]
        for line in table.splitlines()
    }
    here = (
        f"{sys.version_info.major}.{sys.version_info.minor}",
        version("drake"),
        *(_minor(version(p)) for p in ("numpy", "scipy", "opencv-python-headless")),
    )
    assert here in rows, f"README.md's supported versions lack {here}: add the row"
