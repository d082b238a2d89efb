"""How fast each robot can be servoed (issue 16, studies (b) and (c)): the limb law's sampled
loop at increasing gains and frame rates, on the kinematic and the dynamic plant, until its
features move out of their trackers' reach between two frames or it stops converging; with the
largest stable λ·T predicted for both plants; then the Par4 at high accelerations, the speed its
experiments left untried (T. Dallej, doctoral thesis, LASMEA, §2.3 and "Perspectives")
(docs/servo_speed.md, docs/servo_speed.json, docs/figures/servo_speed/).

Every run starts at the robot file's start, with a latency of one frame, the file's friction,
drive loops and drive limits on the dynamic plant (drake_servo.analysis.servo_speed).

    python studies/servo_speed_study.py [--workers 2] [--out docs/servo_speed.md]
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.ticker import NullFormatter, ScalarFormatter

from drake_servo.analysis.dynamic_stability import largest_stable_gain
from drake_servo.analysis.figures import save_figure
from drake_servo.analysis.pools import map_in_pool
from drake_servo.analysis.sampled import largest_stable_gain_period
from drake_servo.analysis.servo_speed import (
    FEATURE_REACH_PX,
    MIN_DURATION,
    SPEED_TOLERANCE,
    fastest,
    speed_run,
    what_stops,
)
from drake_servo.diagrams.scenario import (
    AnalyticCameraConfig,
    LawConfig,
    SamplingConfig,
    Scenario,
    resolve,
)
from drake_servo.robots.description import available_robots

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

LATENCY = 1  # frame (ours: a frame is measured while the next is taken)
FRAME_RATES = (30.0, 60.0, 120.0)  # Hz, study (b)
GAIN_PERIODS = (0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.8)  # λ·T, study (b)
PLANTS = ("kinematic", "dynamic")
FAST_ROBOT = "par4"
FAST_LAWS = ("pose", "limbs")
FAST_FRAME_RATES = (120.0, 250.0, 500.0, 1000.0)  # Hz, study (c)
FAST_GAIN_PERIODS = (0.01, 0.02, 0.05, 0.1, 0.2)
THESIS_PAR4_GAIN = 0.1  # 1/s: the thesis's Par4 runs (§2.3.3, Tab. 2.11, 2.12)
PAR4_ACCELERATION = 200.0  # m/s², the Par4's (§2.3)


# A servoable dynamic run above the frictionless stability limit, run again without friction.
FRICTION_CHECK = ("gough-stewart", "limbs", 120.0, 0.2)


def run(case: tuple) -> dict:
    """One case, built inside the worker (diagrams cannot be pickled)."""
    kind, robot, law, rate, value, plant = case
    if kind in ("run", "frictionless-run"):
        friction = kind == "run"
        return {"kind": kind, **speed_run(robot, law, rate, value, plant, LATENCY, friction)}
    setup = resolve(
        Scenario(
            robot=robot,
            law=LawConfig(name=law),
            camera=AnalyticCameraConfig(sampled=True),
            sampling=SamplingConfig(frame_rate_hz=rate, latency_frames=LATENCY),
        )
    )
    if kind == "kinematic-limit":
        limit = largest_stable_gain_period(setup, LATENCY)
    else:
        limit = largest_stable_gain(setup).largest_stable_gain_period  # frictionless, dynamic
    return {"kind": kind, "robot": robot, "law": law, "frame_rate_hz": rate, "gain_period": limit}


def cases() -> list[tuple]:
    found = []
    for robot in available_robots():
        found.append(("kinematic-limit", robot, "limbs", FRAME_RATES[0], 0.0, "kinematic"))
        for rate in FRAME_RATES:
            found.append(("dynamic-limit", robot, "limbs", rate, 0.0, "dynamic"))
            for plant in PLANTS:
                found += [("run", robot, "limbs", rate, g, plant) for g in GAIN_PERIODS]
    for law in FAST_LAWS:
        for rate in FAST_FRAME_RATES:
            found += [("run", FAST_ROBOT, law, rate, g, "dynamic") for g in FAST_GAIN_PERIODS]
    for rate in FAST_FRAME_RATES:
        found.append(("dynamic-limit", FAST_ROBOT, "limbs", rate, 0.0, "dynamic"))
    found.append(("frictionless-run", *FRICTION_CHECK, "dynamic"))
    # The thesis's own speed: λ = 0.1 at the file's 30 Hz.
    found.append(("run", FAST_ROBOT, "pose", 30.0, THESIS_PAR4_GAIN / 30.0, "dynamic"))
    return list(dict.fromkeys(found))  # once each (the studies share some)


SPEED_COLUMNS = (
    "robot", "frame rate (Hz)", "plant", "fastest servoable λ·T (λ, 1/s)", "time to converge (s)",
    "peak joint-velocity command / limit", "next gain stopped by", "predicted largest stable λ·T",
)  # fmt: skip
FAST_COLUMNS = (
    "law", "frame rate (Hz)", "λ·T", "λ (1/s)", "converged in (s)", "feature motion (px/frame)",
    "peak speed (m/s)", "peak acceleration (m/s²)", "drive effort / limit",
    "velocity command / limit",
)  # fmt: skip


def _runs(results: list[dict], **match) -> list[dict]:
    return [
        r
        for r in results
        if r["kind"] == "run" and all(r[key] == value for key, value in match.items())
    ]


def _limit(results: list[dict], kind: str, robot: str, rate: float) -> float:
    for r in results:
        if r["kind"] == kind and r["robot"] == robot and r["frame_rate_hz"] == rate:
            return r["gain_period"]
    raise KeyError((kind, robot, rate))


def _seconds(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def speed_rows(results: list[dict]) -> tuple[list[str], dict]:
    rows, best = [], {}
    for robot in available_robots():
        for rate in FRAME_RATES:
            for plant in PLANTS:
                runs = _runs(results, robot=robot, law="limbs", frame_rate_hz=rate, plant=plant)
                runs = [r for r in runs if r["gain_period"] in GAIN_PERIODS]
                found = fastest(runs)
                best[(robot, rate, plant)] = found
                runs.sort(key=lambda r: r["gain_period"])
                above = [r for r in runs if not r["servoable"]]
                stopper = what_stops(above[0]) if above else "– (all servoable)"
                kind = "kinematic-limit" if plant == "kinematic" else "dynamic-limit"
                at = FRAME_RATES[0] if plant == "kinematic" else rate  # kinematic: λ·T alone
                limit = _limit(results, kind, robot, at)
                if found is None:
                    cells = "none | – | –"
                else:
                    cells = (
                        f"{found['gain_period']:g} ({found['gain']:g}) | "
                        f"{_seconds(found['time_to_converge_s'])} | "
                        f"{found['commanded_velocity_ratio']:.2f}"
                    )
                rows.append(pages.row([robot, f"{rate:g}", plant, cells, stopper, f"{limit:.2f}"]))
    return rows, best


def _fast_runs(results: list[dict]) -> list[dict]:
    """Study (c)'s runs: the Par4's at the fast frame rates, and the thesis's own (30 Hz)."""
    return [
        r
        for r in _runs(results, robot=FAST_ROBOT, plant="dynamic")
        if (r["frame_rate_hz"] in FAST_FRAME_RATES and r["gain_period"] in FAST_GAIN_PERIODS)
        or (r["law"], r["gain"]) == ("pose", THESIS_PAR4_GAIN)
    ]


def fast_rows(results: list[dict]) -> list[str]:
    rows = []
    runs = sorted(
        _fast_runs(results),
        key=lambda r: (r["law"], r["frame_rate_hz"], r["gain_period"]),
    )
    for r in runs:
        converged = _seconds(r["time_to_converge_s"]) if r["servoable"] else "no: " + what_stops(r)
        cells = [
            r["law"], f"{r['frame_rate_hz']:g}", f"{r['gain_period']:.4g}", f"{r['gain']:g}",
            converged, f"{r['feature_motion_px']:.1f}", f"{r['peak_speed_m_s']:.2f}",
            f"{r['peak_acceleration_m_s2']:.0f}", f"{r['effort_ratio']:.2f}",
            f"{r['commanded_velocity_ratio']:.2f}",
        ]  # fmt: skip
        rows.append(pages.row(cells))
    return rows


def figures(results: list[dict], folder: Path) -> list[Path]:
    """Time to converge of the fastest servoable run per robot against the frame rate, and the
    Par4's peak acceleration against its time to converge."""
    _, best = speed_rows(results)
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, robot in enumerate(available_robots()):
        colour = f"C{k}"
        for plant, style in (("kinematic", "--"), ("dynamic", "-")):
            points = [
                (rate, best[(robot, rate, plant)]["time_to_converge_s"])
                for rate in FRAME_RATES
                if best[(robot, rate, plant)] is not None
            ]
            if points:
                rates, times = zip(*points, strict=True)
                label = robot if plant == "dynamic" else None
                axes[0].plot(rates, times, style, marker="o", color=colour, label=label)
    axes[0].set(
        xscale="log", yscale="log", xlabel="frame rate (Hz)", ylabel="time to converge (s)",
        title="Fastest servoable limb law (solid: dynamic, dashed: kinematic)",
    )  # fmt: skip
    axes[0].legend(fontsize=8)
    for k, law in enumerate(FAST_LAWS):
        for j, rate in enumerate(FAST_FRAME_RATES):
            runs = [r for r in _fast_runs(results) if (r["law"], r["frame_rate_hz"]) == (law, rate)]
            runs = [r for r in runs if r["servoable"]]
            if runs:
                axes[1].plot(
                    [r["time_to_converge_s"] for r in runs],
                    [r["peak_acceleration_m_s2"] for r in runs],
                    "o-" if k == 0 else "s:",
                    color=f"C{j}",
                    label=f"{law}, {rate:g} Hz",
                )
    axes[1].axhline(PAR4_ACCELERATION, color="k", linewidth=0.8)
    axes[1].set(
        xscale="log", yscale="log", xlabel="time to converge (s)",
        ylabel="peak acceleration (m/s²)", title="Par4, dynamic plant, servoable runs",
    )  # fmt: skip
    axes[1].legend(fontsize=7, ncol=2)
    for ax in axes:  # plain numbers on the log axes, no minor labels
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(ScalarFormatter())
            axis.set_minor_formatter(NullFormatter())
    axes[0].set_xticks(FRAME_RATES, [f"{rate:g}" for rate in FRAME_RATES])
    figure.tight_layout()
    return save_figure(figure, folder, "servo_speed", formats=("png",))


def speed_reading(results: list[dict], best: dict) -> str:
    """What the table of study (b) shows, from its numbers."""
    robots = available_robots()
    kinematic_lost = [
        robot
        for robot in robots
        if all(
            (r := best[(robot, rate, "kinematic")]) is not None
            and any(
                x["features_lost_at_frame"] == 1
                for x in _runs(results, robot=robot, law="limbs", frame_rate_hz=rate)
                if x["plant"] == "kinematic" and x["gain_period"] > r["gain_period"]
            )
            for rate in FRAME_RATES
        )
    ]
    gs = "gough-stewart"
    kinematic_times = ", ".join(
        f"{best[(gs, rate, 'kinematic')]['time_to_converge_s']:.2f}" for rate in FRAME_RATES
    )
    dynamic_times = ", ".join(
        f"{best[(gs, rate, 'dynamic')]['time_to_converge_s']:.2f}" for rate in FRAME_RATES
    )
    gains = ", ".join(
        f"{rate * _limit(results, 'dynamic-limit', gs, rate):.0f}" for rate in FRAME_RATES
    )
    faster = [
        f"the {robot} at {rate:g} Hz"
        for robot in robots
        for rate in FRAME_RATES
        if best[(robot, rate, "dynamic")] is not None
        and best[(robot, rate, "kinematic")] is not None
        and best[(robot, rate, "dynamic")]["gain_period"]
        > best[(robot, rate, "kinematic")]["gain_period"]
    ]
    check = next(r for r in results if r["kind"] == "frictionless-run")
    with_friction = next(
        r
        for r in _runs(results, robot=check["robot"], law=check["law"], plant="dynamic")
        if (r["frame_rate_hz"], r["gain_period"]) == (check["frame_rate_hz"], check["gain_period"])
    )
    limit = _limit(results, "dynamic-limit", check["robot"], check["frame_rate_hz"])
    friction_note = ""
    if with_friction["servoable"] and not check["servoable"] and check["gain_period"] > limit:
        friction_note = (
            f" Friction can hold a loop beyond that limit: the {check['robot']} at "
            f"{check['frame_rate_hz']:g} Hz and λ·T = {check['gain_period']:g} (above its "
            f"frictionless {limit:.2f}) is servoable with the file's friction, and without it "
            f"ends {1e3 * check['final_translation_error_m']:.2g} mm from the goal: the brakes "
            "stick where the loop would oscillate."
        )
    bullets = (
        f"- **Kinematic plant**: the features bound λ·T. The first frame's command moves the "
        f"robot λ·T of its way, so the features of {len(kinematic_lost)} of the {len(robots)} "
        "robots jump out of reach at the first frame just above their fastest λ·T, at every "
        "frame rate; the time to converge then falls as the frame period (the "
        f"{gs}: {kinematic_times} s at {', '.join(f'{r:g}' for r in FRAME_RATES)} Hz).\n"
        "- **Dynamic plant**: the joint loops' lag and the robot's inertia bound λ itself, "
        f"whatever the frame rate (the {gs}'s largest stable λ: {gains} /s), so the predicted "
        "λ·T falls as the frame rate grows and a faster camera buys less: "
        f"{dynamic_times} s for the {gs}. The drives' velocity limits and the loops' lag also "
        "cap the motion per frame, so a larger λ·T than on the kinematic plant keeps the "
        f"features of {', '.join(faster) or 'no robot'}.{friction_note}"
    )
    return "\n".join(
        textwrap.fill(bullet, 100, subsequent_indent="  ", break_on_hyphens=False)
        for bullet in bullets.split("\n")
    )


def page(results: list[dict], workers: int) -> str:
    rows, best = speed_rows(results)
    thesis = _runs(results, robot=FAST_ROBOT, law="pose", frame_rate_hz=30.0)[0]
    fast = [r for r in _fast_runs(results) if r["servoable"]]
    quickest = min(fast, key=lambda r: r["time_to_converge_s"])
    harder = [r for r in fast if r["peak_acceleration_m_s2"] >= PAR4_ACCELERATION]
    par4_limits = ", ".join(
        f"{_limit(results, 'dynamic-limit', FAST_ROBOT, rate):.2f} at {rate:g} Hz"
        for rate in FAST_FRAME_RATES
    )
    par4_gains = [
        rate * _limit(results, "dynamic-limit", FAST_ROBOT, rate) for rate in FAST_FRAME_RATES
    ]
    bound = (
        ", so the joint loops and the arms' inertia, not the camera, bound the gain there"
        if max(par4_gains) < 2.0 * min(par4_gains)
        else ""
    )
    gains = ", ".join(f"{g:g}" for g in GAIN_PERIODS)
    fast_gains = ", ".join(f"{g:g}" for g in FAST_GAIN_PERIODS)
    return f"""# How fast can a robot be servoed?

A faster servo needs a larger gain λ. Three things bound it:

- **the features**: the camera measures once per frame, and the rendered pipeline's trackers look
  for each feature near where the previous frame saw it. A limb's edge sites are searched within
  ±{FEATURE_REACH_PX["limbs"]:g} px of its previous line (`MovingEdgeParameters.search_range`), a
  target dot in a window {FEATURE_REACH_PX["pose"]:g} px around its previous rim
  (`DotDetectionParameters.search_margin`). A feature that moves
  farther between two frames is lost. Whether it is comes from the trackers' own acceptance
  rules applied to the true features at consecutive frames, without the image
  (`limb_tracking.tracking_reach`: enough sites within the search's inner range, over enough
  of the limb, and the apparent width kept; `target_detection.dot_reach`: the dot inside its
  window and the nearest candidate). `tests/test_servo_speed.py` checks both against the real
  trackers on rendered images: for the limbs they agree on every leg clear of the others, for
  the dots on at least 99 % of them;
- **the loop's stability**: the sampled loop is stable up to a largest λ·T. That is 1 for the
  kinematic plant with one frame of latency (`drake-servo linearize`, analysis.sampled). The
  dynamic plant's joint loops and inertia change it; it comes from the frame map of the whole
  discrete loop (docs/dynamics.md, "Stability of the sampled loop");
- **the drives**: their velocity and effort limits (the robot files' `dynamics.joint_loop`,
  proposed values). Beyond its velocity limit a command is scaled down with all the others, so
  the robot moves in the commanded direction, only slower.

Every run starts at the robot file's start, with a sampled camera and one frame of latency
(ours); study (b) runs the limb law. A run lasts 15/λ s, and at least {MIN_DURATION:g} s. It is
**servoable** when it converges (within {1e3 * SPEED_TOLERANCE[0]:g} mm and
{SPEED_TOLERANCE[1]:g} rad of the goal, ours: the friction leaves a few hundredths of a mm,
docs/friction.md) and loses no feature between two frames (`drake_servo.analysis.servo_speed`).
The feature motion (px per frame) is the largest offset of a limb's edge site, or of a dot's
centre, between two frames. The dynamic plant has the robot files' friction, drive loops and limits.

## Each robot, three frame rates (study b)

λ·T takes the values {gains}. The table gives the largest of them that is servoable with every
smaller one servoable too, its time to converge and its largest joint-velocity command over the
drive's limit, what stops the next value, and the largest stable λ·T predicted for that plant
(the dynamic one without friction).

{pages.table_head(SPEED_COLUMNS)}
{chr(10).join(rows)}

![Fastest servoable runs](figures/servo_speed/servo_speed.png)

{speed_reading(results, best)}

## The Par4 at high accelerations (study c)

The Par4 reaches 200 m/s² with a 2 kg load (§2.3). The thesis servoed it at λ =
{THESIS_PAR4_GAIN:g} only: "des faibles vitesses ont été envoyées au robot afin de garantir
l'acquisition de l'image pour chaque itération" (§2.3.3), and its "Perspectives" ask for the
dynamics and fast vision that higher speeds need. On our dynamic Par4 that run (the pose law from
the file's start, 30 Hz) converges in {_seconds(thesis["time_to_converge_s"])} s with a peak
speed of {thesis["peak_speed_m_s"]:.3f} m/s. Here are the pose and limb laws at λ·T =
{fast_gains} with faster cameras (ours: 120 Hz to 1 kHz). The peak speed and acceleration are
those of the nacelle's reference point, from the plant's steps.

{pages.table_head(FAST_COLUMNS)}
{chr(10).join(fast_rows(results))}

The quickest servoable run is the {quickest["law"]} law at {quickest["frame_rate_hz"]:g} Hz and
λ = {quickest["gain"]:g}: it converges in {quickest["time_to_converge_s"]:.3f} s, with a peak
acceleration of {quickest["peak_acceleration_m_s2"]:.0f} m/s². {len(harder)} servoable runs reach
the Par4's 200 m/s². The dynamic loop's predicted largest stable λ·T (limb law, one frame of
latency) is {par4_limits}: λ* itself goes from {min(par4_gains):.0f} to
{max(par4_gains):.0f} /s over frame rates {FAST_FRAME_RATES[-1] / FAST_FRAME_RATES[0]:.3g} times
apart{bound}.

Made by `{pages.command(__file__, f"--workers {workers}")}` (also writes
`docs/servo_speed.json` and the figure); `tests/test_docs.py` checks that this page is the one
the JSON gives, and `tests/test_servo_speed.py` checks the criteria on runs.
"""


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--out", default=str(pages.DOCS / "servo_speed.md"))
    args = arguments.parse_args()
    results = map_in_pool(run, cases(), args.workers, "cases", "servo speed")
    out = Path(args.out)
    pages.write_page(out, page(results, args.workers), {"results": results})
    figures(results, out.parent / "figures" / "servo_speed")
    print(f"wrote {out}, {out.with_suffix('.json')} and its figure")


if __name__ == "__main__":
    main()
