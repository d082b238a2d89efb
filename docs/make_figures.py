"""Regenerate the figures, robot pages, CLI reference and tutorial outputs of docs/ from the code
and the robot files.

    python docs/make_figures.py              # everything; the diagram picture needs Graphviz
    python docs/make_figures.py tutorial cli # only some parts (see --help)
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.figures import (
    plot_camera_view,
    plot_montecarlo_histograms,
    plot_montecarlo_scatter,
    plot_robot_geometry,
    save_figure,
    write_figures,
)
from drake_servo.analysis.montecarlo import (
    MonteCarloStudy,
    ParameterErrors,
    StudyStore,
    run_study,
)
from drake_servo.analysis.observability import observability
from drake_servo.analysis.simulation import simulate
from drake_servo.analysis.trials import TrialReport, TrialRun, run_trial
from drake_servo.diagrams.scenario import (
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    resolve,
)
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.features.laws import LAW_NAMES, LEG_LAWS
from drake_servo.math.pose import COORDINATE_NAMES
from drake_servo.robots.description import (
    available_robots,
    load_robot_description,
    robot_file_path,
)
from drake_servo.systems.camera_frames import FrameRecording

DOCS = Path(__file__).parent
FIGURES = DOCS / "figures"


def diagram_picture() -> None:
    """docs/figures/servo_diagram.dot, and its PNG when Graphviz is installed."""
    diagram = build_servo_diagram(resolve(Scenario()), with_loggers=False)
    dot_file = FIGURES / "servo_diagram.dot"
    dot_file.write_text(diagram.GetGraphvizString(max_depth=1))
    if shutil.which("dot"):
        png = FIGURES / "servo_diagram.png"
        subprocess.run(["dot", "-Tpng", "-Gdpi=110", str(dot_file), "-o", str(png)], check=True)
    else:
        print("Graphviz `dot` not found: wrote only", dot_file)


def robot_figures(name: str) -> None:
    """docs/figures/robots/<name>_{geometry,camera_view}.png."""
    setup = resolve(Scenario(robot=name))
    folder = FIGURES / "robots"
    for figure, suffix in (
        (plot_robot_geometry(setup.model, setup.camera, setup.goal), "geometry"),
        (plot_camera_view(setup.model, setup.camera, setup.start, setup.goal), "camera_view"),
    ):
        figure.savefig(folder / f"{name}_{suffix}.png", dpi=100)
        plt.close(figure)


def robot_page(name: str) -> str:
    """docs/robots/<name>.md: the robot's data, figures and laws, drawn from its file
    (tests/test_docs.py checks the shipped pages against it)."""
    description = load_robot_description(name)
    setup = resolve(Scenario(robot=name))
    model = setup.model
    coordinates = ", ".join(COORDINATE_NAMES[model.dof])
    laws = []
    for law in LAW_NAMES:
        report = observability(resolve(Scenario(robot=name, law=LawConfig(name=law))))
        verdict = (
            "observable" if report.observable else f"rank {report.rank}: misses {report.describe()}"
        )
        laws.append(f"| {law} | {verdict} | {report.singular_values.min():.3g} |")
    sources = "\n".join(f"- **{key}**: {value}" for key, value in description.sources.items())
    header = robot_file_comment(name)
    return f"""# {name}

{header}

- Controlled DOF: {model.dof} (coordinates {coordinates}); {model.leg_count} legs, actuators:
  `{model.actuator_kind}`{" + a second one at A1i" if model.has_second_actuator else ""};
  nacelle: `{description.nacelle.kind}`; observed cylinder radius {model.leg_radius} m.
- Goal {setup.goal.tolist()}, default start {setup.start.tolist()} (m, rad).
- Robot file: `robots/{name}.yaml`, reproduced at the end of this page.

| the robot at the goal (base frame) | the camera's view (start solid, goal dashed) |
| --- | --- |
| ![](../figures/robots/{name}_geometry.png) | ![](../figures/robots/{name}_camera_view.png) |

| law | at the goal | smallest singular value of L (coordinate rates) |
| --- | --- | --- |
{chr(10).join(laws)}

Where the numbers come from:

{sources}

Run it: `drake-servo simulate --robot {name} --law limbs --out out/{name}`; on the dynamic
plant (its MultibodyPlant behind velocity-controlled joints, [dynamics](../dynamics.md)): add
`--plant dynamic`.
{trials_section(name)}
## The robot file

```yaml
{robot_file_path(name).read_text().rstrip()}
```
"""


TRIAL_OTHER_LAWS = tuple(law.value for law in LEG_LAWS)


def _reported(report: TrialReport, kind: str) -> str:
    """A trial's errors as its source reports them ("–" if it reports none)."""
    if not report.reported:
        return "–"
    translation = report.reported[f"{kind}_translation_mm"]
    return f"{translation:g} mm, {report.reported[f'{kind}_rotation_deg']:g}°"


def _outcome(run: TrialRun) -> str:
    law = f"{run.law}, λ = {run.gain:g}: "
    if run.converged:
        return law + f"converged ({_millimetres(run.final_translation_m)})"
    if run.failure:
        return law + f"stopped: {run.failure}"
    return law + f"{run.outcome}, {run.final_translation_m * 1e3:.0f} mm from the goal"


# The twist below which a run that did not converge has come to rest (m/s, rad/s).
AT_REST = 1e-6


def _resting_note(trial: str, run: TrialRun) -> str:
    """Why a run that was not stopped did not converge."""
    where = (
        f"On {trial} the {run.law} law (λ = {run.gain:g}) ends "
        f"{run.final_translation_m * 1e3:.0f} mm and {np.degrees(run.final_rotation_rad):.2f}° "
        f"from the goal with its feature error at ‖e‖ = {run.final_feature_error:.3g}"
    )
    if run.outcome == "wrong pose":
        return where + ": another pose with the goal's features."
    if run.final_twist < AT_REST:
        return (
            where + f" and the twist −λL⁺e at {run.final_twist:.1e}: a local minimum of a law "
            "with more features than DOF, where e lies in the null space of Lᵀ."
        )
    return where + f", still moving (twist {run.final_twist:.1e}) when the run ends."


def trials_section(name: str) -> str:
    """The robot file's trials run with their law and gain, and with the other laws at λ = 1,
    beside the errors their source reports ("" for a file without trials)."""
    description = load_robot_description(name)
    if not description.trials:
        return ""
    rows, notes = [], []
    for trial in description.trials:
        report = run_trial(name, trial, TRIAL_OTHER_LAWS)
        theta_z = np.degrees(report.initial_theta_u_rad[2])
        cells = [
            trial,
            f"{report.start} → {report.goal}",
            _reported(report, "initial"),
            f"{report.initial_translation_m * 1e3:.1f} mm, {theta_z:.2f}°",
            _reported(report, "final"),
            f"{report.image_margin_px:.0f} px",
            *(_outcome(run) for run in report.runs),
        ]
        rows.append("| " + " | ".join(cells) + " |")
        notes += [
            _resting_note(trial, run)
            for run in report.runs
            if not run.converged and not run.failure
        ]
    header = [
        "trial",
        "start → goal (m, rad)",
        "initial error, reported",
        "initial error, here",
        "final error, reported",
        "image margin",
        "the trial's own law, here",
        *(f"{law} law, here" for law in TRIAL_OTHER_LAWS),
    ]
    sources = "; ".join(f"{n}: {t.source}" for n, t in description.trials.items())
    return f"""
## The thesis's trials

The robot file's `trials` ({sources}), each run with exact geometry and the analytic camera:
`drake-servo simulate --robot {name} --trial NAME --law LAW --gain λ`. The reported errors are
the thesis's measurements on the real robot (the pose law's error at the start and at the end:
translation, and the rotation's u_z θ); "here" are the same errors of this model, the rotation
being the z component of θu in the target frame. The margin is the smallest distance of a leg
end to the image border along the straight path from start to goal.

| {" | ".join(header)} |
| {" | ".join("---" for _ in header)} |
{chr(10).join(rows)}

{" ".join(notes)}
"""


def _millimetres(metres: float) -> str:
    """A final error in mm, "< 0.001 mm" below that (the integrator's residue, which differs
    between builds)."""
    return "< 0.001 mm" if metres < 1e-6 else f"{metres * 1e3:.3g} mm"


def robot_file_comment(name: str) -> str:
    """The robot file's opening comment, as prose."""
    lines = []
    for line in robot_file_path(name).read_text().splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("# ").rstrip())
    return " ".join(line for line in lines if line)


def cli_reference() -> str:
    """docs/cli.md: the help of every drake-servo subcommand, from the parser itself."""
    import argparse
    import os

    from drake_servo.cli import parser

    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal: fix it for a stable page
    root = parser()
    sections = ["# The drake-servo command\n", "```", root.format_help().rstrip(), "```"]
    commands = next(a for a in root._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in commands.choices.items():
        sections += [f"\n## drake-servo {name}\n", "```", sub.format_help().rstrip(), "```"]
    return "\n".join(sections) + "\n"


# The tutorial: its code blocks run in order, their printed outputs shown below each. ----------
TUTORIAL = DOCS / "tutorial.md"
TUTORIAL_FIGURES = (
    "camera_view_sequence",
    "eigenvalues",
    "montecarlo_histograms",
    "montecarlo_scatter",
)


def tutorial_blocks(text: str) -> list[dict]:
    """The fenced blocks of a Markdown text, in order: ``language``, ``code`` and the line range
    (``start``, ``end``: the fences); a ```text block that follows a ```python block with only
    blank lines between is that block's ``output`` (its index in the list)."""
    blocks: list[dict] = []
    lines = text.splitlines()
    k = 0
    while k < len(lines):
        if lines[k].startswith("```"):
            end = next(j for j in range(k + 1, len(lines)) if lines[j].rstrip() == "```")
            language = (lines[k][3:].split() or [""])[0]
            block = {
                "language": language,
                "code": "\n".join(lines[k + 1 : end]),
                "start": k,
                "end": end,
                "output": None,
            }
            previous = blocks[-1] if blocks else None
            if (
                language == "text"
                and previous is not None
                and previous["language"] == "python"
                and all(not line.strip() for line in lines[previous["end"] + 1 : k])
            ):
                previous["output"] = len(blocks)
            blocks.append(block)
            k = end
        k += 1
    return blocks


def run_tutorial(folder: str | Path, text: str | None = None) -> list[str]:
    """Execute the tutorial's ```python blocks in order in one namespace, with ``folder`` as the
    working directory; returns what each block printed."""
    text = TUTORIAL.read_text() if text is None else text
    namespace: dict = {"__name__": "__main__"}  # as a session's, or a script's
    printed = []
    here = Path.cwd()
    os.chdir(folder)
    try:
        for k, block in enumerate(b for b in tutorial_blocks(text) if b["language"] == "python"):
            with contextlib.redirect_stdout(io.StringIO()) as out:
                exec(
                    compile(block["code"], f"{TUTORIAL.name}, python block {k + 1}", "exec"),
                    namespace,
                )
            printed.append(out.getvalue())
    finally:
        os.chdir(here)
        plt.close("all")
    return printed


def tutorial_script(text: str | None = None) -> str:
    """The tutorial's python blocks one after the other: the page saved as one script."""
    text = TUTORIAL.read_text() if text is None else text
    return "\n\n".join(b["code"] for b in tutorial_blocks(text) if b["language"] == "python") + "\n"


def tutorial_with_outputs(text: str, printed: list[str]) -> str:
    """The tutorial's text with each python block's output block replaced by what it printed."""
    lines = text.splitlines()
    blocks = tutorial_blocks(text)
    python = [b for b in blocks if b["language"] == "python"]
    for block, out in reversed(list(zip(python, printed, strict=True))):
        if block["output"] is None:
            if out:
                raise ValueError(
                    f"a python block at line {block['start'] + 1} prints, but no "
                    "```text block follows it"
                )
            continue
        target = blocks[block["output"]]
        lines[target["start"] + 1 : target["end"]] = out.rstrip("\n").splitlines()
    return "\n".join(lines) + "\n"


def tutorial() -> None:
    """Run the tutorial in a temporary folder, write its outputs into it and copy its figures."""
    folder = FIGURES / "tutorial"
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        printed = run_tutorial(work)
        for name in TUTORIAL_FIGURES:
            found = sorted(Path(work).rglob(f"{name}.png"))
            shutil.copy(found[0], folder / found[0].name)
    TUTORIAL.write_text(tutorial_with_outputs(TUTORIAL.read_text(), printed))


# A Monte Carlo study for docs/montecarlo.md ---------------------------------------------------
MONTECARLO_STUDY = MonteCarloStudy(
    robot="gough-stewart",
    law="limbs",
    samples=40,
    seed=0,
    duration=15.0,
    errors=ParameterErrors(base_point_m=0.015),
)


def montecarlo_figures(workers: int = 2) -> None:
    """Run MONTECARLO_STUDY (the same as ``drake-servo montecarlo --samples 40
    --base-point-error 0.015 --duration 15``) and draw its histograms and scatter plot."""
    with tempfile.TemporaryDirectory() as work:
        db = Path(work) / "study.db"
        summary = run_study(MONTECARLO_STUDY, db, workers=workers)
        store = StudyStore(db)
        results = store.dataframe(store.study_id(MONTECARLO_STUDY, resume=True))
    folder = FIGURES / "montecarlo"
    study = MONTECARLO_STUDY
    save_figure(plot_montecarlo_histograms(results, study.tolerance), folder, "histograms", dpi=100)
    save_figure(plot_montecarlo_scatter(results, study), folder, "scatter", dpi=100)
    print(
        {
            k: summary[k]
            for k in (
                "completed",
                "converged_fraction",
                "linearized_stable_fraction",
                "final_translation_error_m",
            )
        }
    )


# Rendered loops shown on docs/rendering.md: (robot, law) → the frames kept.
RENDERED_RUNS = (("gough-stewart", "limbs"), ("gough-stewart", "pose"), ("par4", "limbs"))


def rendered_frames() -> None:
    """Frames of the rendered loops of RENDERED_RUNS (λ = 2.5, 3 s, 30 frames/s, as the
    test of the rendered loop) at the start and at the end, with the measured features drawn."""
    folder = FIGURES / "rendering"
    folder.mkdir(parents=True, exist_ok=True)
    for robot, law in RENDERED_RUNS:
        scenario = Scenario(
            robot=robot,
            law=LawConfig(name=law, gain=2.5),
            camera=RenderedCameraConfig(),
            sampling=SamplingConfig(frame_rate_hz=30.0),
            run=RunConfig(duration=3.0),
        )
        with tempfile.TemporaryDirectory() as work:
            summary = simulate(scenario, recording=FrameRecording(Path(work), (0.0, 3.0))).summary
            for k, frame in enumerate(summary["camera_frames"]):
                image = plt.imread(frame)
                plt.imsave(folder / f"{robot}_{law}_{('start', 'end')[k]}.png", image[::2, ::2])
        print(
            robot,
            law,
            {
                k: summary[k]
                for k in ("final_translation_error_m", "final_rotation_error_rad", "wall_time_s")
            },
        )


DEMO_BEGIN, DEMO_END = "<!-- demo output: docs/make_figures.py demo -->\n```\n", "```\n"


def demo_output() -> str:
    """What the README demo prints, without the files it writes (its --out lines)."""
    from drake_servo.cli import main

    with tempfile.TemporaryDirectory() as folder, contextlib.redirect_stdout(io.StringIO()) as out:
        main(["simulate", "--robot", "gough-stewart", "--law", "limbs", "--out", folder])
    return "".join(line for line in out.getvalue().splitlines(True) if "wrote " not in line)


def demo_figures() -> None:
    """The figures of the default run shown on the home page, and the demo's output there."""
    write_figures(simulate(Scenario()), FIGURES, camera_frames=0)
    page = DOCS / "index.md"
    text = page.read_text()
    before, rest = text.split(DEMO_BEGIN, 1)
    after = rest.split(DEMO_END, 1)[1]
    page.write_text(before + DEMO_BEGIN + demo_output() + DEMO_END + after)


def robot_pages() -> None:
    """docs/robots/<name>.md and their figures, for every shipped robot."""
    (DOCS / "robots").mkdir(exist_ok=True)
    for name in available_robots():
        robot_figures(name)
        (DOCS / "robots" / f"{name}.md").write_text(robot_page(name))


def cli_page() -> None:
    """docs/cli.md."""
    (DOCS / "cli.md").write_text(cli_reference())


PARTS = {
    "diagram": diagram_picture,
    "cli": cli_page,
    "demo": demo_figures,
    "robots": robot_pages,
    "tutorial": tutorial,
    "montecarlo": montecarlo_figures,
    "rendering": rendered_frames,
}


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arguments.add_argument("parts", nargs="*", help=f"some of {', '.join(PARTS)} (default: all)")
    chosen = arguments.parse_args().parts or list(PARTS)
    unknown = set(chosen) - set(PARTS)
    if unknown:
        arguments.error(f"unknown parts {sorted(unknown)}; choose from {', '.join(PARTS)}")
    (FIGURES / "robots").mkdir(parents=True, exist_ok=True)
    for part in chosen:
        PARTS[part]()


if __name__ == "__main__":
    main()
