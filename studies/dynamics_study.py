"""The dynamic plant of every robot file (issue 16): its MultibodyPlant against the kinematic
model, at rest under gravity, and the servo laws on it against the kinematic plant, without
friction (docs/dynamics.md, docs/dynamics.json).

For each robot: the tree's size; the worst difference between the MultibodyPlant's forward
kinematics (chains closed by Newton's method) and the model's at 50 seeded configurations; the
drift and closure residual of 10 s at rest with the joint loops holding; for each law it observes,
the largest pose deviation between the two plants at λ = 0.5 over 6 s and the dynamic run's final
errors from the default start at λ = 1 (15 s); for the limb law with the robot file's camera and a
latency of 0 or 1 frame, the sampled loop's largest stable gain, predicted from its frame map and
checked by simulation.

    python studies/dynamics_study.py [--workers 2] [--out docs/dynamics.md]
"""

from __future__ import annotations

import argparse
import sys
import zlib
from pathlib import Path

import numpy as np

from drake_servo.analysis.dynamic_plant import both_plants, configurations_about_goal, rest_run
from drake_servo.analysis.dynamic_stability import stability_check
from drake_servo.analysis.pools import map_in_pool
from drake_servo.analysis.simulation import simulate
from drake_servo.diagrams.scenario import (
    AnalyticCameraConfig,
    DynamicPlantConfig,
    LawConfig,
    RunConfig,
    SamplingConfig,
    Scenario,
    resolve,
)
from drake_servo.dynamics.multibody import robot_multibody
from drake_servo.features.laws import LAW_NAMES
from drake_servo.robots.description import available_robots, load_robot_description
from drake_servo.robots.model import ParallelRobotModel

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a file: the root too
from studies import pages

LAWS = LAW_NAMES
UNOBSERVABLE = {("i4l", "directions")}  # §3.5.2
CONFIGURATIONS = 50
LOW_GAIN, FOLLOW_DURATION = 0.5, 6.0
LATENCIES = (0, 1)  # frames, for the sampled loop's stability


MODEL_COLUMNS = (
    "robot", "bodies", "positions", "actuators", "constraints (ball + coupler)",
    "moving mass (kg)", "forward kinematics vs model", "drift at rest, 10 s",
    "closure at rest (m)",
)  # fmt: skip
STABILITY_COLUMNS = (
    "robot", "law", "frame rate (Hz)", "latency (frames)", "largest stable λ·T, kinematic loop",
    "largest stable λ·T, dynamic loop", "offset growth at 0.9 λ*", "at 1.1 λ*",
)  # fmt: skip
LOOP_COLUMNS = (
    "robot", "law", "deviation (mm)", "deviation (°)", "final translation (mm)",
    "final rotation (°)", "converged",
)  # fmt: skip


def tree_summary(name: str) -> dict:
    """The MultibodyPlant's size and mass (cheap: tests/test_docs.py checks it)."""
    model = ParallelRobotModel(load_robot_description(name))
    robot = robot_multibody(model, model.dynamics)
    plant = robot.plant
    return {
        "positions": plant.num_positions(),
        "velocities": plant.num_velocities(),
        "bodies": plant.num_bodies() - 1,
        "actuators": len(robot.actuated),
        "friction_brakes": len(robot.brakes),
        "ball_constraints": len(robot.closures),
        "coupler_constraints": len(robot.couplers),
        "moving_mass_kg": round(float(plant.CalcTotalMass(plant.CreateDefaultContext())), 6),
        "time_step_s": plant.time_step(),
    }


def forward_kinematics_error(name: str) -> float:
    model = ParallelRobotModel(load_robot_description(name))
    robot = robot_multibody(model, model.dynamics)
    context = robot.plant.CreateDefaultContext()
    seed = zlib.crc32(name.encode())
    return max(
        float(np.abs(robot.assemble(context, model.joint_positions(x), model.home) - x).max())
        for x in configurations_about_goal(model, CONFIGURATIONS, seed)
    )


def run(case: tuple[str, str, str]) -> dict:
    """One case, built inside the worker (diagrams cannot be pickled)."""
    kind, robot, law = case
    if kind == "robot":
        model = ParallelRobotModel(load_robot_description(robot))
        rest = rest_run(model)
        return {
            "kind": kind,
            "robot": robot,
            "forward_kinematics_error": forward_kinematics_error(robot),
            "rest_drift": rest.drift,
            "rest_closure_m": rest.closure_m,
        }
    if kind == "follow":
        report = both_plants(
            Scenario(
                robot=robot,
                law=LawConfig(name=law, gain=LOW_GAIN),
                plant=DynamicPlantConfig(friction=False),
                run=RunConfig(duration=FOLLOW_DURATION),
            )
        )
        return {
            "kind": kind,
            "robot": robot,
            "law": law,
            "deviation_m": report["deviation_m"],
            "deviation_rad": report["deviation_rad"],
            "failure": report["dynamic"]["failure"],
        }
    if kind.startswith("stability"):
        latency = int(kind.split("-")[1])
        setup = resolve(
            Scenario(
                robot=robot,
                law=LawConfig(name=law),
                camera=AnalyticCameraConfig(sampled=True),
                sampling=SamplingConfig(latency_frames=latency),
            )
        )
        return {"kind": kind, **stability_check(setup)}
    summary = simulate(
        Scenario(robot=robot, law=LawConfig(name=law), plant=DynamicPlantConfig(friction=False))
    ).summary
    return {
        "kind": kind,
        "robot": robot,
        "law": law,
        "final_translation_error_m": summary["final_translation_error_m"],
        "final_rotation_error_rad": summary["final_rotation_error_rad"],
        "converged": summary["converged"],
        "failure": summary["failure"],
    }


# The page's prose that no result changes.
INTRODUCTION = """\
# The dynamic plant

`--plant dynamic` (Python: `Scenario(plant="dynamic")`) replaces the kinematic plant, whose
joints follow their velocity set-points exactly, by the robot file's robot as a Drake
MultibodyPlant: rigid bodies with masses and inertias, closed chains, and actuated joints that
track the commanded velocities with velocity loops. The camera, extraction, estimation,
controller and IK blocks are the same; the plant block has the same ports. This is the first of
the thesis's perspectives (T. Dallej, doctoral thesis, LASMEA, "Perspectives": "Commande
dynamique des robots parallèles par observation des éléments cinématiques").

## The model

Built from the robot file alone (`drake_servo.dynamics.multibody`):

- **Legs**: each leg is a chain from the base.
  - The actuated body comes first: the jack's cylinder of a `leg_length` leg, hinged at A1i; the
    slider of a `base_slide` leg, on a prismatic joint along its axis; the arm of a
    `base_revolute` leg, on a revolute joint about its motor axis.
  - Then a hinge of two revolute joints at A1i (a universal joint). For the Space its first
    axis is the motorised one, (3.31)–(3.34).
  - Then the observed element: the jack's rod, on a prismatic joint whose coordinate is the leg
    length, or the forearm of length L.
- **Nacelle**: it hangs from the base by joints whose coordinates are the robot's.
  - Rigid nacelle: a floating joint in x, y, z, roll, pitch, yaw.
  - Translating nacelle: three prismatic joints.
  - 4-DOF nacelles: the carrier translates. Its rotating element (the link, or the pinion) turns
    by θ about z. One part per lever λ_i ≠ 0 is held by a coupler constraint at λ_i R_z(θ) y_B
    (rotating link, (2.49), (A.8)) or −λ_i θ x_B (rack and pinion, (A.11)) from the carrier.
- **Closure**: a ball constraint puts each observed element's far end on its nacelle joint.
  Drake's SAP solver is used; it is the solver that handles these constraints.
- **Parallelograms**: a parallelogram forearm is one body with the mass of its bars. The
  nacelle's joints to the base keep its orientation, which is what the parallelograms do on the
  real robots. Those joints are ideal: they do no work. So the actuated joints move under given
  efforts as the real mechanism with the same masses would (d'Alembert's principle); only the
  internal forces differ.
- **Dynamic parameters**: the robot files' `dynamics` sections. The thesis gives none, so every
  value there is our proposal: platform, actuated-body and observed-element masses, jack lengths,
  and loop gains. An inertia that a file does not give comes from the body's shape: a uniform
  solid cylinder of the leg radius for legs and arms, a disc for the platform.
- **Joint loops**: each actuator tracks q̇* with a PI loop, τ = Kp (q̇* − q̇) + Ki ∫(q̇* − q̇) dt,
  limited to ±effort_limit.
  - This is Drake's implicit PD actuator, −K_p(q − q_d) − K_d(q̇ − q̇_d), with q_d = ∫q̇* (block
    `joint_velocity_loops`). The solver integrates it implicitly, so stiff loops stay stable at
    the plant's step.
  - Drake's K_p is the PI's integral gain Ki, and K_d its proportional gain Kp.
  - A drive takes set-points up to its `velocity_limit`; a larger command is scaled down with
    all the others (ours: the robot keeps the commanded direction of motion, only slower). The
    plant's output `drive_efforts` gives the drives' forces and torques (logged by
    `drake-servo simulate --out` as `effort<i>_N` or `effort<i>_N_m`).
  - A run starts at rest with the loops in their steady state: the integral holds the robot
    against gravity. That holding effort comes from the static balance of the closed chains,
    B τ + g(q) + J_cᵀ λ = 0.
- **Joint friction** acts in the actuated joints: viscous, and Coulomb with a static breakaway
  (the robot files' `friction`; `--no-friction` leaves it out).
  f(q̇) = b q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) sign(q̇), and any |f| ≤ F_s at rest.
  - Viscous friction is Drake's joint damping, integrated implicitly.
  - Coulomb friction and its breakaway are a brake on the joint: a second actuator with Drake's
    implicit PD gains (0, 10⁷), desired velocity 0 and effort limit F_s. SAP solves it within the
    step, so it is exactly set-valued: at rest it gives any force up to F_s, and sliding it gives
    F_s. There is no regularization velocity to choose and no chattering. It creeps by a few µm/s
    at 0.9 F_s, which is SAP's regularization.
  - The fall from F_s to F_c with speed is an explicit generalized force,
    (F_s − F_c) sign(q̇) (1 − exp(−(q̇/v_s)²)), from the previous step's velocity. Its slope is
    0 at rest and at most 0.86 (F_s − F_c)/v_s. This is why the files' Stribeck velocities are
    1 cm/s (or rad/s).
  - `tests/test_dynamics.py` pushes a friction slider below and above its breakaway. Below, it
    stays put; above, it slides against F_c + b q̇ (velocity within 2 % of the closed form)."""
LOOPS_READING = """\
Without friction the dynamic loop converges as the kinematic one does, to the same tolerance.
The kinematic plant's joints jump to λ e at t = 0, while the dynamic plant's must accelerate, and
the gravity load changes along the way, which the loops' integrals take up: both make the dynamic
robot lag a little behind the kinematic one."""
SAMPLED_LOOP = """\
## Stability of the sampled loop

The camera gives one frame per period T (the robot file's frame rate), held until the next
frame, and a latency of d frames delays it. The kinematic loop's largest stable λ·T is 2 for
d = 0 (`drake-servo linearize`, analysis.sampled). The dynamic loop adds the joints' velocity
loops and the robot's inertia (`drake_servo.analysis.dynamic_stability`):

- **Prediction**: over one frame, the loop's discrete state (the plant's positions and
  velocities, the loops' integrals, the held features) goes to its next value by a map F. F is
  simulated and its Jacobian at the goal taken by central differences (step 1e-4 on the plant's
  state and 1e-7 on the held image-line normals, whose first components are ~1e-3; each
  perturbed plant state is first projected back onto the chains' constraints; steps 3 times
  smaller or larger give λ* within 0.2 % for the Gough-Stewart); Drake's `Linearize` does
  not apply, because the SAP solver is float only. The Jacobian is affine in λ, so two of them
  give its spectral radius at every λ, and bisection gives the largest stable λ*. Friction is
  left out: its brakes stick at rest, which makes the map non-smooth.
- **Check against simulation**: the loop is run at 0.9 λ* and at 1.1 λ*, from a 1 mm offset
  along x, for 120 frames. The growth columns give the largest error over the last 10 frames
  divided by that over the first 10. Below 1 the offset decays; above 1 (inf: it passed 20 mm)
  the loop diverges."""


def model_table(by: dict, trees: dict[str, dict]) -> str:
    """Each robot's MultibodyPlant: its tree, and its kinematics and rest against the model."""
    rows = []
    for name in sorted(trees):
        t, r = trees[name], by[("robot", name, None)]
        rows.append(
            [
                name, t["bodies"], t["positions"], t["actuators"],
                f"{t['ball_constraints']} + {t['coupler_constraints']}",
                f"{t['moving_mass_kg']:.2f}", f"{r['forward_kinematics_error']:.1e}",
                f"{r['rest_drift']:.1e}", f"{r['rest_closure_m']:.1e}",
            ]
        )  # fmt: skip
    return pages.table(MODEL_COLUMNS, rows)


def loop_table(by: dict, robots: list[str]) -> str:
    """Each law a robot observes: the two plants' deviation, the dynamic run's final errors."""
    rows = []
    for name in robots:
        for law in LAWS:
            if (name, law) in UNOBSERVABLE:
                continue
            f, c = by[("follow", name, law)], by[("converge", name, law)]
            rows.append(
                [
                    name, law, f"{1e3 * f['deviation_m']:.2f}",
                    f"{np.degrees(f['deviation_rad']):.3f}",
                    f"{1e3 * c['final_translation_error_m']:.1e}",
                    f"{np.degrees(c['final_rotation_error_rad']):.1e}",
                    "yes" if c["converged"] else "no: " + str(c["failure"]),
                ]
            )  # fmt: skip
    return pages.table(LOOP_COLUMNS, rows)


def stability_table(by: dict, robots: list[str]) -> str:
    """The limb law's sampled loop at each latency: the predicted largest stable λ·T of both
    plants, and the growth of an offset just below and above the dynamic one."""
    rows = []
    for name in robots:
        for latency in LATENCIES:
            r = by[(f"stability-{latency}", name, "limbs")]
            rows.append(
                [
                    name, "limbs", f"{r['frame_rate_hz']:g}", latency,
                    f"{r['kinematic_gain_period']:.3f}", f"{r['dynamic_gain_period']:.3f}",
                    f"{r['growth_below']:.2g}", f"{r['growth_above']:.3g}",
                ]
            )  # fmt: skip
    return pages.table(STABILITY_COLUMNS, rows)


def stability_verdict(checks: list[dict]) -> str:
    """Whether the predictions hold in simulation, and the robots whose joint loops cost most."""
    misses = []
    for r in checks:
        if r["growth_above"] < 1.0:
            misses.append(f"the {r['robot']}'s loop is still stable at 1.1 λ*")
        elif r["growth_below"] >= 1.0:
            misses.append(f"the {r['robot']}'s loop is already unstable at 0.9 λ*")
    verdict = (
        f"The prediction holds within 10 % in {len(checks) - len(misses)} of {len(checks)} cases"
        + (f"; {'; '.join(misses)}." if misses else ".")
    )
    lowest = {}  # the smallest dynamic λ·T of each robot, robots by it
    for r in sorted(checks, key=lambda r: r["dynamic_gain_period"]):
        lowest.setdefault(r["robot"], r["dynamic_gain_period"])
    return verdict + (
        " The joint loops' lag costs most on the "
        + " and the ".join(f"{name} (λ·T {value:.2f})" for name, value in list(lowest.items())[:2])
        + "."
    )


def page(results: list[dict], trees: dict[str, dict], workers: int) -> str:
    """docs/dynamics.md from the study's results and the robots' trees."""
    by = {(r["kind"], r["robot"], r.get("law")): r for r in results}
    robots = sorted(trees)
    checks = [r for r in results if r["kind"].startswith("stability")]
    blocks = [
        INTRODUCTION,
        model_table(by, trees),
        f"""\
The forward-kinematics column is the worst coordinate difference over {CONFIGURATIONS} seeded
configurations (within ±5 cm and ±0.15 rad of the goal). The plant's joints are set to q(x) and
its chains closed by Newton's method from the goal. Drift and closure are the worst over 10 s with
zero commands and the file's friction (m, or rad for θ).""",
        f"""\
## The servo laws on it, without friction

Each law the robot observes is run on both plants, with the default start and exact geometry.

- **Deviation**: λ = {LOW_GAIN}, the first {FOLLOW_DURATION:g} s (the error falls by e⁻³). The
  table gives the largest distance between the two platform trajectories (the kinematic one
  interpolated at the dynamic one's steps) and the largest difference of an angle coordinate.
- **Final errors**: the dynamic run at λ = 1 for 15 s. The loop's blocks are evaluated at every
  step of the plant, {1e3 * trees[robots[0]]["time_step_s"]:g} ms; its speed is measured by
  `python benchmarks/dynamic_speed.py` ([Speed](speed.md)).""",
        loop_table(by, robots),
        LOOPS_READING,
        SAMPLED_LOOP,
        stability_table(by, robots),
        stability_verdict(checks),
        f"""\
Made by `{pages.command(__file__, f"--workers {workers}")}` (also writes
`docs/dynamics.json`); `tests/test_dynamics.py` checks the same acceptance figures, and
`tests/test_docs.py` checks the tree sizes and masses above against the code.""",
    ]
    return "\n\n".join(blocks) + "\n"


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--workers", type=int, default=2)
    arguments.add_argument("--out", default=str(pages.DOCS / "dynamics.md"))
    args = arguments.parse_args()
    robots = available_robots()
    cases = [("robot", name, "") for name in robots]
    for name in robots:
        for law in LAWS:
            if (name, law) not in UNOBSERVABLE:
                cases += [("follow", name, law), ("converge", name, law)]
        cases += [(f"stability-{latency}", name, "limbs") for latency in LATENCIES]
    trees = {name: tree_summary(name) for name in robots}
    results = map_in_pool(run, cases, args.workers, "cases", "dynamics")
    results.sort(key=lambda r: (r["kind"], r["robot"], r.get("law", "")))
    out = Path(args.out)
    pages.write_page(out, page(results, trees, args.workers), {"trees": trees, "results": results})
    print(f"wrote {out} and {out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
