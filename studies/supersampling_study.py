"""How much anti-aliasing the rendered loops need (issue 17): every pinhole robot's laws through
rendered images with point sampling, with supersampling 2 over the whole image, and, for the pose
law, with supersampling 2 over the target's window only (drake_servo.systems.rendered_camera),
unlit with supersampling 2 where the law measures (its default region), and lit with
multisampling 2 over the whole image (each pixel shaded once, its subsamples giving the
coverage: ``Scenario.antialiasing="multisampling"``), from the robot
file's start (λ = 2.5, 5 s, 30 frames/s), beside the same loop with the analytic
camera sampled at the same frame rate (what the law reaches in that time without pixels); the
final errors against the rendered loops' criterion, 1 mm and 0.1° (docs/rendering.md). The
defaults of ``Scenario.supersampling`` and ``supersampling_region`` are read off this table
(docs/supersampling.md, docs/supersampling.json).

    python studies/supersampling_study.py [--workers 2] [--renderer auto]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from drake_servo.analysis.pools import map_in_pool
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import (
    AnalyticCameraConfig,
    LawConfig,
    RenderedCameraConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    ScenarioError,
    resolve,
)
from drake_servo.features.laws import LAW_NAMES
from drake_servo.rendering.engines import RENDER_ENGINES, resolve_render_engine
from drake_servo.robots.description import available_robots, load_robot_description

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

GAIN, DURATION, FRAME_RATE = 2.5, 5.0, 30.0
LAWS = LAW_NAMES
# (supersampling, region, shading, antialiasing) of each rendered column; region None: the
# law's default.
SAMPLINGS = (
    (1, "image", "lit", "supersampling"),
    (2, "image", "lit", "supersampling"),
    (2, "target", "lit", "supersampling"),
    (2, None, "unlit", "supersampling"),
    (2, "image", "lit", "multisampling"),
)
ANALYTIC = (None, None, None, None)
COLUMNS = (
    "robot", "law", "analytic camera", "point sampling", "supersampling 2, whole image",
    "supersampling 2, target's window", "unlit, supersampling 2, where the law measures",
    "multisampling 2, whole image",
)  # fmt: skip
# The rendered loops' criterion (docs/rendering.md).
TRANSLATION_MM, ROTATION_DEG = 1.0, 0.1


def cases(renderer: str) -> list[dict]:
    """Every pinhole robot × law × (the analytic camera, and each sampling; the target's window
    for the pose law only)."""
    robots = [
        name
        for name in available_robots()
        if load_robot_description(name).camera.model == "pinhole"
    ]
    return [
        {
            "robot": robot,
            "law": law,
            "supersampling": s,
            "region": region,
            "shading": shading,
            "antialiasing": antialiasing,
            "renderer": renderer,
        }
        for robot in robots
        for law in LAWS
        for s, region, shading, antialiasing in (ANALYTIC, *SAMPLINGS)
        if region != "target" or law == "pose"
    ]


def run(case: dict) -> dict:
    """The loop of ``case`` (rendered; the analytic camera, sampled, where ``supersampling`` is
    None): its final errors (mm, degrees) and failure, or the reason it is refused."""
    if case["supersampling"] is None:
        camera = AnalyticCameraConfig(sampled=True)
    else:
        camera = RenderedCameraConfig(
            supersampling=case["supersampling"],
            supersampling_region=case["region"],
            shading=case["shading"],
            antialiasing=case["antialiasing"],
            renderer=case["renderer"],
        )
    scenario = Scenario(
        robot=case["robot"],
        law=LawConfig(name=case["law"], gain=GAIN),
        camera=camera,
        sampling=SamplingConfig(frame_rate_hz=FRAME_RATE),
        run=RunConfig(duration=DURATION),
    )
    try:
        setup = resolve(scenario)
        summary = simulate(setup).summary
    except ScenarioError as error:
        return {**case, "refused": str(error)}
    return {
        **case,
        "final_translation_mm": 1e3 * summary["final_translation_error_m"],
        "final_rotation_deg": math.degrees(summary["final_rotation_error_rad"]),
        "failure": summary["failure"],
    }


def _key(result: dict) -> tuple:
    """(robot, law, supersampling, region, shading, antialiasing) of a result; the unlit
    column's region is the law's default (None)."""
    return (
        result["robot"],
        result["law"],
        result["supersampling"],
        result["region"],
        result["shading"],
        result["antialiasing"],
    )


def _name(s, region, shading, antialiasing) -> str:
    if s is None:
        return "the analytic camera"
    if shading == "unlit":
        return f"unlit supersampling {s}"
    if antialiasing == "multisampling":
        return f"multisampling {s} ({region})"
    return "point sampling" if s == 1 else f"supersampling {s} ({region})"


def _cell(result: dict) -> str:
    if "refused" in result:
        return "refused"
    if result["failure"]:
        return "stopped"
    mm, deg = result["final_translation_mm"], result["final_rotation_deg"]
    meets = mm < TRANSLATION_MM and deg < ROTATION_DEG
    text = f"{mm:.2f} mm / {deg:.3f}°"
    return f"**{text}**" if meets else text


def page(results: list[dict], workers: int) -> str:
    """docs/supersampling.md from the study's results."""
    by_key = {_key(r): r for r in results}
    rows, reasons = [], {}
    for robot, law in dict.fromkeys((r["robot"], r["law"]) for r in results):
        cells = []
        for sampling in (ANALYTIC, *SAMPLINGS):
            result = by_key.get((robot, law, *sampling))
            cells.append("–" if result is None else _cell(result))
            if result is not None:
                reason = result.get("refused") or result.get("failure")
                if reason:
                    camera = "the analytic camera" if sampling[0] is None else "rendered"
                    reasons.setdefault((robot, law), {}).setdefault(reason, []).append(camera)
        rows.append([robot, law, *cells])
    notes = "\n".join(
        f"- {robot}, {law} law ({', '.join(dict.fromkeys(cameras))}): {reason}"
        for (robot, law), by_reason in reasons.items()
        for reason, cameras in by_reason.items()
    )
    renderer = results[0]["renderer"]
    counted = [
        (sampling, [r for r in results if _key(r)[2:] == sampling])
        for sampling in (ANALYTIC, *SAMPLINGS)
    ]
    meeting = ", ".join(
        f"{sum(_cell(r).startswith('**') for r in runs)} of {len(runs)} with {_name(*sampling)}"
        for sampling, runs in counted
    )
    ran = [r for r in results if "refused" not in r and not r["failure"]]
    analytic = [r for r in ran if r["supersampling"] is None]
    worst_analytic = (
        max(r["final_translation_mm"] for r in analytic),
        max(r["final_rotation_deg"] for r in analytic),
    )
    point = {(r["robot"], r["law"]): r for r in ran if r["supersampling"] == 1}
    whole = {
        (r["robot"], r["law"]): r for r in ran if _key(r)[2:] == SAMPLINGS[1] and r["law"] != "pose"
    }
    unlit = {(r["robot"], r["law"]): r for r in ran if _key(r)[2:] == SAMPLINGS[3]}
    same = [
        (whole_or_window, unlit[k])
        for k, whole_or_window in (
            *whole.items(),
            *(((r["robot"], r["law"]), r) for r in ran if _key(r)[2:] == SAMPLINGS[2]),
        )
        if k in unlit
    ]
    supersampled = {(r["robot"], r["law"]): r for r in results if _key(r)[2:] == SAMPLINGS[1]}
    multisampled = [
        (supersampled[(r["robot"], r["law"])], r)
        for r in results
        if _key(r)[2:] == SAMPLINGS[4] and (r["robot"], r["law"]) in supersampled
        if "refused" not in r
    ]
    multi_meets = sum(_cell(b).startswith("**") for _, b in multisampled)
    super_meets = sum(_cell(a).startswith("**") for a, _ in multisampled)
    ended = [(a, b) for a, b in multisampled if not (a.get("failure") or b.get("failure"))]
    limb_examples = ", ".join(
        f"the {a['robot']}'s {a['final_translation_mm']:.2f} mm / {a['final_rotation_deg']:.3f}° "
        f"supersampled, {b['final_translation_mm']:.2f} mm / {b['final_rotation_deg']:.3f}° "
        "multisampled"
        for a, b in ended
        if b["law"] == "limbs" and b["robot"] in ("gough-stewart", "par4", "space")
    )
    largest = ", ".join(
        f"{b['robot']} {b['law']} {a['final_translation_mm']:.2f} → "
        f"{b['final_translation_mm']:.2f} mm"
        for a, b in sorted(
            ended, key=lambda p: -abs(p[1]["final_translation_mm"] - p[0]["final_translation_mm"])
        )[:3]
    )
    verdicts_differ = ", ".join(
        f"{b['robot']} {b['law']} ({_cell(a).strip('*')} supersampled, {_cell(b).strip('*')} "
        "multisampled)"
        for a, b in multisampled
        if _cell(a).startswith("**") != _cell(b).startswith("**")
    )
    unlit_meets = sum(_cell(b).startswith("**") for _, b in same)
    lit_meets = sum(_cell(a).startswith("**") for a, _ in same)
    leg_pairs = [(point[k], whole[k]) for k in whole if k in point]
    closer = sum(b["final_translation_mm"] < a["final_translation_mm"] for a, b in leg_pairs)
    examples = ", ".join(
        f"the {a['robot']}'s {a['law']} law from {a['final_translation_mm']:.2f} to "
        f"{b['final_translation_mm']:.2f} mm"
        for a, b in leg_pairs
        if a["law"] == "limbs" and a["robot"] in ("gough-stewart", "par4", "space")
    )
    outside = ", ".join(
        f"{r['robot']} {r['law']}" for r in whole.values() if not _cell(r).startswith("**")
    )
    return f"""# How much anti-aliasing the rendered loops need

Every pinhole robot's laws through rendered images (Drake's {renderer.upper()} engine), from the
robot file's start, λ = {GAIN:g}, {DURATION:g} s, {FRAME_RATE:g} frames/s: the final translation
and rotation errors with point sampling (supersampling 1), with supersampling 2 over the whole
image, and for the pose law with supersampling 2 over the target's window only (the rest of the
image at point sampling; docs/rendering.md), all lit, then unlit with supersampling 2 where the
law measures (the whole image for the leg laws, the target's window for the pose law), and lit
with multisampling 2 over the whole image (below); first,
the same loop with the analytic camera sampled
at the same frame rate, what the law reaches in that time without pixels (a law slower than that
on a robot is not converged there yet). In bold: within the rendered loops' criterion,
{TRANSLATION_MM:g} mm and {ROTATION_DEG:g}° (ours). A law's features are measured in the goal
image rendered the same way, so that the extraction's biases cancel at the goal; what remains is
the staircase of point-sampled edges, which moves the measured features in steps as the robot
moves.

{pages.table(COLUMNS, rows)}

Runs within the criterion: {meeting}. The analytic camera's runs end within
{worst_analytic[0]:.4f} mm and {worst_analytic[1]:.5f}°: the errors of the rendered ones are what
their pixels measure. Supersampling over the whole image brings the leg-law loops {closer} of
{len(leg_pairs)} times closer than point sampling does ({examples}); with it, these leg-law loops
stay outside the criterion: {outside}.

Not run to the end:
{notes or "- none"}

So the default (`Scenario.supersampling_region` None) supersamples where each law measures: the
whole image for the leg laws, whose limbs span it, and the target's window only for the pose law,
whose errors there are those of the whole supersampled image at a fraction of its cost
(benchmarks/rendering_speed.py, docs/rendering.md §Speed).

Unlit (`Scenario.shading="unlit"`: each surface its diffuse colour, from the engine's label image),
with supersampling 2 where the law measures: {unlit_meets} of {len(same)} runs within the
criterion, against {lit_meets} of the same {len(same)} lit.

Multisampling (`Scenario.antialiasing="multisampling"`, ours), lit, over the whole image: each
pixel is shaded once, at its centre (the engine's colour image at the camera's resolution), and
its 2 × 2 subsamples (the label image twice as fine) give each surface's coverage, as a GPU's
multisample anti-aliasing resolves an image (systems.rendered_camera.multisampled_pixels). The
edges are those of the supersampled image; the shading inside a pixel is its centre's.
{multi_meets} of {len(multisampled)} runs within the criterion, against {super_meets} of the same
{len(multisampled)} supersampled over the whole image; {
        f"the verdicts differ for {verdicts_differ}"
        if verdicts_differ
        else "every run's verdict is the same"
    }, though single runs move (the largest changes, supersampled → multisampled: {largest}). The
limbs law: {limb_examples}.

Made by `{pages.command(__file__, f"--workers {workers}")}` (also writes
`docs/supersampling.json`); `tests/test_docs.py` checks that this page is the one the JSON gives.
"""


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--renderer", choices=RENDER_ENGINES, default="auto")
    args = arguments.parse_args()
    renderer = resolve_render_engine(args.renderer)
    results = map_in_pool(run, cases(renderer), args.workers, "loops", "supersampling")
    out = pages.DOCS / "supersampling.md"
    pages.write_page(
        out, page(results, args.workers), {"workers": args.workers, "results": results}
    )
    print(f"wrote {out} and {out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
