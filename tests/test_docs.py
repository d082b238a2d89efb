"""The docs that are generated from the code stay in step with it."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

from drake_servo.diagrams.scenario import LawConfig
from drake_servo.robots.description import available_robots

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
    installed beside it (drake exactly; NumPy, SciPy, OpenCV and numba to the minor version)."""
    from importlib.metadata import version

    readme = (DOCS.parent / "README.md").read_text()
    table = readme.split("### Supported versions", 1)[1].split("\n\n")[2]
    rows = {
        tuple(cell.strip() for cell in line.strip("|").split("|"))[:6]
        for line in table.splitlines()
    }
    here = (
        f"{sys.version_info.major}.{sys.version_info.minor}",
        version("drake"),
        *(_minor(version(p)) for p in ("numpy", "scipy", "opencv-python-headless", "numba")),
    )
    assert here in rows, f"README.md's supported versions lack {here}: add the row"


def test_the_project_cites_no_file_outside_it():
    """The docs, the code, the robot files, the studies, the benchmarks and the tests cite the
    thesis and docs/conventions.md, never notes or copies that live outside the repository."""
    root = DOCS.parent
    # Built from pieces so that this file does not contain them.
    forbidden = ("DESIGN" + ".md", "shared" + "/reference")
    files = [root / "README.md"]
    for folder in ("docs", "drake_servo", "robots", "studies", "benchmarks", "tests"):
        files += [path for path in (root / folder).rglob("*") if path.is_file()]
    offenders = []
    for path in files:
        if "__pycache__" in path.parts:
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue  # figures and other binary files
        offenders += [f"{path.relative_to(root)}: {word}" for word in forbidden if word in text]
    assert not offenders, "cite docs/conventions.md or the thesis instead:\n" + "\n".join(offenders)


def _without_wall_time(text: str) -> str:
    return re.sub(r"simulated in [0-9.e+-]+ s", "simulated in … s", text)


def _make_figures():
    spec = importlib.util.spec_from_file_location("make_figures", DOCS / "make_figures.py")
    make_figures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_figures)
    return make_figures


def test_the_demo_output_on_the_home_page_is_what_the_demo_prints():
    make_figures = _make_figures()
    page = (DOCS / "index.md").read_text()
    shown = page.split(make_figures.DEMO_BEGIN, 1)[1].split(make_figures.DEMO_END, 1)[0]
    assert _without_wall_time(shown) == _without_wall_time(make_figures.demo_output()), (
        "docs/index.md's demo output is stale: run python docs/make_figures.py demo"
    )


@pytest.mark.parametrize("robot", available_robots())
def test_the_robot_pages_are_what_their_generator_writes(robot):
    """Each docs/robots/<robot>.md, its numbers (observability, the thesis's trials run) included,
    is what docs/make_figures.py robots writes from the robot file today."""
    shown = (DOCS / "robots" / f"{robot}.md").read_text()
    expected = _make_figures().robot_page(robot)
    stale = f"docs/robots/{robot}.md is stale: run python docs/make_figures.py robots"
    assert _words(shown) == _words(expected), stale
    assert _numbers(shown) == pytest.approx(_numbers(expected), rel=1e-2, abs=1e-12), stale


def test_the_robustness_page_rows_are_what_the_study_computes():
    """Two rows of docs/robustness.md's thesis table, recomputed by the study's own code."""
    from drake_servo.analysis.simulation import simulate
    from drake_servo.diagrams.scenario import resolve
    from studies import robustness_study as study

    loop = study.LOOPS[0]  # the thesis's: pose law, λ = 3, no joint sensors
    base = resolve(loop.scenario())
    page = (DOCS / "robustness.md").read_text()
    nominal = simulate(base)
    margin = study.margin_along(base, study.shift("x_C"), 0.0)
    shifted = study.shift("x_C")(base, 0.01)
    rows = [
        study._row(loop, "none", margin, nominal, base),
        study._row(
            loop,
            "1 cm along x_C",
            study.margin_along(base, study.shift("x_C"), 0.01),
            simulate(shifted),
            shifted,
        ),
    ]
    for row in rows:
        label = row.split("|")[1:3]
        shown = next((line for line in page.splitlines() if line.split("|")[1:3] == label), "")
        # Round-off-level numbers (the exact loop's final errors, ~1e-11 mm) differ between
        # NumPy/drake builds: figures are compared to 1 % or 1e-6 mm / mrad.
        assert _numbers(shown) == pytest.approx(_numbers(row), rel=1e-2, abs=1e-6), (
            f"docs/robustness.md is stale (python studies/robustness_study.py): {row}"
        )


NUMBER = r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def _numbers(text: str) -> list[float]:
    return [float(x) for x in re.findall(NUMBER, text)]


def _words(text: str) -> str:
    """The text with its numbers blanked out."""
    return re.sub(NUMBER, "#", text)


def test_the_monte_carlo_page_quotes_the_code_s_batch_size_and_worker_period():
    """docs/montecarlo.md quotes the Monte Carlo batch size and the worker replacement period:
    each is what the code does. (The default run's integrator steps are the demo output's, on
    docs/index.md: test_the_demo_output_on_the_home_page_is_what_the_demo_prints.)"""
    from drake_servo.analysis.montecarlo import SAMPLES_PER_WORKER, MonteCarloStudy

    page = (DOCS / "montecarlo.md").read_text()
    batch = MonteCarloStudy.__dataclass_fields__["batch_size"].default
    assert f"batches of {batch})" in page, f"docs/montecarlo.md: batches are {batch} samples"
    assert f"replaced after {SAMPLES_PER_WORKER} samples" in page, (
        f"docs/montecarlo.md: workers are replaced every {SAMPLES_PER_WORKER} samples"
    )


def test_the_leg_sets_page_lists_the_minimal_sets_the_code_finds_at_the_goal():
    """docs/leg_sets.md's minimal leg sets at the goal, every robot and leg law, recomputed (the
    workspace column and the studies are python studies/leg_sets_study.py's)."""
    from drake_servo.analysis.observability import minimal_leg_sets
    from drake_servo.diagrams.scenario import Scenario, resolve

    page = (DOCS / "leg_sets.md").read_text()
    for robot in available_robots():
        for law in ("limbs", "directions"):
            setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
            sets = minimal_leg_sets(setup, setup.goal)
            listed = ", ".join("{" + ",".join(map(str, s)) + "}" for s in sets) or "none"
            assert f"| {robot} | {law} | {listed} |" in page, (
                f"docs/leg_sets.md is stale for {robot} / {law} (python studies/leg_sets_study.py)"
            )


def test_the_dynamic_plant_pages_are_their_studies_results():
    """docs/dynamics.md and docs/friction.md are what their scripts write from the results they
    stored (docs/*.json)."""

    from studies import dynamics_study, friction_gain_study

    dynamics = json.loads((DOCS / "dynamics.json").read_text())
    page = dynamics_study.page(dynamics["results"], dynamics["trees"], 2)
    assert (DOCS / "dynamics.md").read_text() == page, "run python studies/dynamics_study.py"
    friction = json.loads((DOCS / "friction.json").read_text())
    page = friction_gain_study.page(friction, 2)
    assert (DOCS / "friction.md").read_text() == page, "run python studies/friction_gain_study.py"
    assert (DOCS / "figures" / "friction" / "friction_gain.png").is_file()


def test_the_servo_speed_page_is_its_studys_results():
    """docs/servo_speed.md is what studies/servo_speed_study.py writes from docs/servo_speed.json,
    and its figure is there."""
    from studies import servo_speed_study

    stored = json.loads((DOCS / "servo_speed.json").read_text())["results"]
    page = servo_speed_study.page(stored, 2)
    assert (DOCS / "servo_speed.md").read_text() == page, "run studies/servo_speed_study.py"
    assert (DOCS / "figures" / "servo_speed" / "servo_speed.png").is_file()


def test_the_supersampling_page_is_its_studys_results():
    """docs/supersampling.md is what studies/supersampling_study.py writes from its JSON."""
    from studies import supersampling_study

    stored = json.loads((DOCS / "supersampling.json").read_text())
    page = supersampling_study.page(stored["results"], stored["workers"])
    assert (DOCS / "supersampling.md").read_text() == page, "run studies/supersampling_study.py"


def test_the_omni_page_is_its_studys_results_and_its_visibility_todays():
    """docs/omni.md is what studies/omni_study.py writes from docs/omni.json; its visibility
    table and its linearizations are what the code computes today."""

    from studies import omni_study as study

    stored = json.loads((DOCS / "omni.json").read_text())
    assert (DOCS / "omni.md").read_text() == study.page(stored), "run studies/omni_study.py"
    assert (DOCS / "figures" / "omni" / "visibility.png").is_file()
    poses = stored["visibility"][0]["poses"]
    assert study.visibility_results(poses) == stored["visibility"]
    for now, then in zip(study.linearizations(), stored["linearizations"], strict=True):
        assert now["state_dimension"] == then["state_dimension"]
        assert now["largest_deviation"] < 1e-9 and then["largest_deviation"] < 1e-9


def test_the_dynamic_plant_page_has_the_code_s_trees():
    """docs/dynamics.md's table of MultibodyPlant sizes and masses (studies/dynamics_study.py,
    docs/dynamics.json) is what the robot files build today."""

    from studies import dynamics_study as study

    stored = json.loads((DOCS / "dynamics.json").read_text())["trees"]
    assert sorted(stored) == available_robots()
    for robot, tree in stored.items():
        assert study.tree_summary(robot) == tree, (
            f"docs/dynamics.md is stale for the {robot}: run python studies/dynamics_study.py"
        )


def test_the_port_reference_is_what_the_loop_has():
    """docs/ports.md is what docs/make_ports.py writes from the loop's blocks (every port listed,
    with its size and its components' range at the goal)."""
    spec = importlib.util.spec_from_file_location("make_ports", DOCS / "make_ports.py")
    make_ports = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_ports)
    assert (DOCS / "ports.md").read_text() == make_ports.page(), "run python docs/make_ports.py"


def test_the_speed_page_integrator_table_counts_are_the_codes():
    """docs/speed.md's integrator table: the steps and loop evaluations of the default row and
    of uncapped RK5 are what benchmarks/integrators.py's run gives (±3 steps between drake
    builds)."""
    from drake_servo.diagrams.scenario import Scenario, resolve

    path = DOCS.parent / "benchmarks" / "integrators.py"
    spec = importlib.util.spec_from_file_location("integrators", path)
    integrators = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(integrators)
    page = (DOCS / "speed.md").read_text()
    setup = resolve(Scenario())
    for row in (r"runge_kutta5 \(the default\) \| 1e-08 \| 0.1", r"runge_kutta5 \| 1e-08 \| 0.5"):
        quoted = re.search(row + r" \| (\d+) \| (\d+) \|", page)
        assert quoted, f"docs/speed.md: the integrator table's row {row!r} is gone"
        step = float(row.rsplit("| ", 1)[1])
        run = integrators.run(setup, setup.duration, "runge_kutta5", 1e-8, step)
        assert int(quoted[1]) == pytest.approx(run["steps"], abs=3)
        assert int(quoted[2]) == pytest.approx(run["evaluations"], abs=21)
