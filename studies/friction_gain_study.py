"""Joint friction and the servo gain on the dynamic Gough-Stewart (issue 16, study (a)):
the thesis's gain study (T. Dallej, doctoral thesis, LASMEA, §2.2.3.2, Tab. 2.5 and 2.6; §4.1.5,
Fig. 4.9–4.17) on the dynamic plant with the robot file's proposed friction
(docs/friction.md, docs/friction.json).

Two drives: the robot file's velocity loops (a stiff PI), and a proportional velocity loop
without integral action (drake_servo.analysis.dynamic_plant.P_LOOP_GAIN, ours). For each: the
pose law without joint sensors at λ = 1, 3, 8 and the thesis's adaptive gain
λ = 0.8 + (8 − 0.8) exp(−200‖e‖) (Tab. 2.5), and the limb law at λ = 1, 1.5, 2 (§4.1.5); then
the pose law at λ = 1 with the friction scaled from 0 to 4 times the file's (where the stall
appears). Every run: the file's default start, 15 s (ours).

    python studies/friction_gain_study.py [--workers 2] [--out docs/friction.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from drake_servo.analysis.dynamic_plant import DRIVES, P_LOOP_GAIN, friction_run
from drake_servo.analysis.figures import save_figure
from drake_servo.analysis.pools import map_in_pool
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import Scenario, resolve

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

ROBOT = "gough-stewart"
DURATION = 15.0  # s (ours: the thesis does not give its runs' lengths)
POSE_GAINS = (1.0, 3.0, 8.0, "adaptive")
LIMB_GAINS = (1.0, 1.5, 2.0)
FRICTION_FACTORS = (0.0, 0.5, 1.0, 2.0, 4.0)
# The thesis's final errors (mm, degrees), Essai 1 and Essai 2 (Tab. 2.5, 2.6).
THESIS = {
    1.0: ((7.8, 2.35), (5.2, 1.41)),
    3.0: ((1.4, 0.45), (1.4, 0.23)),
    8.0: ((0.6, 0.19), (1.2, 0.2)),
    "adaptive": ((0.7, 0.23), (1.26, 0.3)),
}


def run(case: tuple) -> dict:
    """One run, built inside the worker (diagrams cannot be pickled)."""
    drive, law, gain, factor = case
    summary = simulate(friction_run(ROBOT, law, gain, drive, factor, DURATION)).summary
    return {
        "drive": drive,
        "law": law,
        "gain": gain,
        "friction_factor": factor,
        "final_translation_mm": 1e3 * summary["final_translation_error_m"],
        "final_rotation_deg": float(np.degrees(summary["final_rotation_error_rad"])),
        "failure": summary["failure"],
    }


def cases() -> list[tuple]:
    found = []
    for drive in DRIVES:
        found += [(drive, "pose", gain, 1.0) for gain in POSE_GAINS]
        found += [(drive, "limbs", gain, 1.0) for gain in LIMB_GAINS]
        found += [(drive, "pose", 1.0, f) for f in FRICTION_FACTORS if f != 1.0]
    return found


def _gain_label(gain) -> str:
    return "adaptive" if gain == "adaptive" else f"λ = {gain:g}"


def figures(results: list[dict], folder: Path) -> list[Path]:
    """The pose law's final translation error against the gain (beside Tab. 2.5, 2.6) and
    against the friction level, for both drives."""
    by = {(r["drive"], r["law"], r["gain"], r["friction_factor"]): r for r in results}
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ticks = np.arange(len(POSE_GAINS))
    for k, essai in enumerate(("Essai 1 (Tab. 2.5)", "Essai 2 (Tab. 2.6)")):
        errors = [THESIS[gain][k][0] for gain in POSE_GAINS]
        axes[0].plot(ticks, errors, "k" + "^v"[k], linestyle="none", label=f"thesis, {essai}")
    for j, drive in enumerate(DRIVES):
        errors = [by[(drive, "pose", gain, 1.0)]["final_translation_mm"] for gain in POSE_GAINS]
        axes[0].plot(ticks, errors, "o-", color=f"C{j}", label=f"ours, {drive}")
        sweep = [by[(drive, "pose", 1.0, f)]["final_translation_mm"] for f in FRICTION_FACTORS]
        axes[1].plot(FRICTION_FACTORS, sweep, "o-", color=f"C{j}", label=f"ours, {drive}")
    axes[0].set_xticks(ticks, [_gain_label(gain) for gain in POSE_GAINS])
    axes[0].set(
        yscale="log", ylabel="final translation error (mm)",
        title="Pose law without joint sensors, after 15 s",
    )  # fmt: skip
    axes[1].set(
        yscale="log", xlabel="friction / the robot file's", ylabel="final translation error (mm)",
        title="Pose law, λ = 1: the friction scaled",
    )  # fmt: skip
    for ax in axes:
        ax.legend(fontsize=8)
    figure.tight_layout()
    return save_figure(figure, folder, "friction_gain", formats=("png",))


# The page's opening, which no result changes.
INTRODUCTION = """\
# Friction and the servo gain

The thesis's Gough-Stewart experiments with the pose law and no joint sensors stopped short of
the goal at low gain: 7.8 mm / 2.35° and 5.2 mm / 1.41° left at λ = 1 (T. Dallej, doctoral
thesis, LASMEA, §2.2.3.2, Tab. 2.5 and 2.6). The thesis puts this down to friction in the
prismatic joints at low speed, and to the kinematic control law ignoring the robot's dynamics.
Higher gains or the adaptive gain λ = 0.8 + (8 − 0.8) exp(−200‖e‖) closed the gap. This page
runs that study on the [dynamic plant](dynamics.md)."""


def set_up(friction, loop) -> str:
    """The page's set-up: the runs, the file's friction and the two drives."""
    return f"""\
## Set-up

Every run starts from the robot file's default start, 9.9 cm and 15.7° from the goal (Essai 1
started 94 mm and 17.9° away, Tab. 2.5). Each run lasts {DURATION:g} s (our choice; the thesis
does not give its runs' lengths). The geometry is exact.

The friction is the robot file's proposal for every jack:

- viscous {friction.viscous:g} N·s/m;
- Coulomb {friction.coulomb:g} N;
- breakaway {friction.static:g} N;
- Stribeck velocity {friction.stribeck_velocity:g} m/s.

Two drives are compared:

- **file**: the robot file's velocity loops, a PI with Kp = {loop.proportional_gain:g} N·s/m
  and Ki = {loop.integral_gain:g} N/m.
- **P velocity loop**: τ = Kp (q̇* − q̇) with Kp = {P_LOOP_GAIN:g} N·s/m and no integral action
  (ours). At rest the jacks' friction holds the robot against gravity."""


def reading(results: list[dict], by: dict) -> str:
    """What the tables show, from their numbers."""
    p_loop = {g: by[("P velocity loop", "pose", g, 1.0)] for g in POSE_GAINS}
    stall = p_loop[1.0]["final_translation_mm"]
    to_8 = stall / p_loop[8.0]["final_translation_mm"]
    to_adaptive = stall / p_loop["adaptive"]["final_translation_mm"]
    file_worst = max(r["final_translation_mm"] for r in results if r["drive"] == "file")
    file_worst_factor_1 = max(
        r["final_translation_mm"]
        for r in results
        if r["drive"] == "file" and r["friction_factor"] == 1.0
    )
    gravity_only = by[("P velocity loop", "pose", 1.0, 0.0)]["final_translation_mm"]
    p_rotation = max(p_loop[g]["final_rotation_deg"] for g in POSE_GAINS)
    return f"""\
## Reading

- **P velocity loop**: it gives the shape of the thesis's finding. At λ = 1 the robot stops
  {stall:.3g} mm from the goal, {to_8:.3g} times farther than at λ = 8 and {to_adaptive:.3g} times
  farther than with the adaptive gain. Tab. 2.5 gives 7.8 mm, 13 and 11 times. Near the goal the
  commanded joint velocities, λ times the error, ask the drives for less force than the
  breakaway, and nothing in the loop builds the force up. A higher gain raises the command at a
  given error, so the robot stalls nearer the goal; the stall error falls roughly as 1/λ.
- **The adaptive gain** (our reading of its formula): it can only help when the stall at
  λ∞ = 0.8 lies where the gain has already risen, ‖e‖ below about 1/200.
- **Rotation**: our stalls leave at most {p_rotation:.2g}° of rotation, against the thesis's
  0.19° to 2.35°: the shape holds in translation only. Our friction is the same in every jack;
  the thesis does not give its robot's.
- **Without friction** (first row of the last table), the P loop still ends
  {gravity_only:.3g} mm away: gravity, which the loop carries with a velocity error.
- **The file's stiff PI**: its integral builds up the force that the breakaway needs. The file's
  friction then leaves at most {file_worst_factor_1:.2g} mm at every gain, and 4 times that
  friction at most {file_worst:.2g} mm. In this model the stall needs friction and a drive
  without integral action. The thesis names friction in the prismatic joints, and a kinematic
  law that ignores the robot's dynamics (§2.2.3.2)."""


def page(results: list[dict], workers: int) -> str:
    """docs/friction.md from the study's results."""
    setup = resolve(Scenario(robot=ROBOT))
    friction = setup.model.dynamics.friction
    loop = setup.model.dynamics.joint_loop
    by = {(r["drive"], r["law"], r["gain"], r["friction_factor"]): r for r in results}

    def cell(r: dict) -> str:
        if r["failure"]:
            return f"failed: {r['failure']}"
        return f"{r['final_translation_mm']:.3g} mm / {r['final_rotation_deg']:.3g}°"

    pose_rows = [
        [
            _gain_label(gain),
            *(f"{mm} mm / {deg}°" for mm, deg in THESIS[gain]),
            *(cell(by[(drive, "pose", gain, 1.0)]) for drive in DRIVES),
        ]
        for gain in POSE_GAINS
    ]
    limb_rows = [
        [_gain_label(gain), *(cell(by[(drive, "limbs", gain, 1.0)]) for drive in DRIVES)]
        for gain in LIMB_GAINS
    ]
    sweep_rows = [
        [
            f"{factor:g} × ({factor * friction.coulomb:g} N, {factor * friction.static:g} N)",
            *(cell(by[(drive, "pose", 1.0, factor)]) for drive in DRIVES),
        ]
        for factor in FRICTION_FACTORS
    ]
    blocks = [
        INTRODUCTION,
        set_up(friction, loop),
        "## The pose law without joint sensors (Tab. 2.5, 2.6)",
        pages.table(
            ["gain", "thesis, Essai 1 (Tab. 2.5)", "thesis, Essai 2 (Tab. 2.6)", *DRIVES], pose_rows
        ),
        "![Final errors against the gain and the friction](figures/friction/friction_gain.png)",
        "## The limb law (§4.1.5, Fig. 4.9–4.17)",
        pages.table(["gain", *DRIVES], limb_rows),
        "## Where the stall appears: the pose law at λ = 1, friction scaled",
        pages.table(["friction (Coulomb, breakaway)", *DRIVES], sweep_rows),
        reading(results, by),
        f"""\
Made by `{pages.command(__file__, f"--workers {workers}")}` (also writes
`docs/friction.json` and the figure); `tests/test_dynamics.py` checks the ordering at λ = 1, 8
and adaptive with the P velocity loop.""",
    ]
    return "\n\n".join(blocks) + "\n"


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--out", default=str(pages.DOCS / "friction.md"))
    args = arguments.parse_args()
    todo = cases()
    results = map_in_pool(run, todo, args.workers, "runs", "friction")
    out = Path(args.out)
    pages.write_page(out, page(results, args.workers), results)
    figures(results, out.parent / "figures" / "friction")
    print(f"wrote {out}, {out.with_suffix('.json')} and its figure")


if __name__ == "__main__":
    main()
