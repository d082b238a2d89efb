"""Write docs/ports.md, the port reference of the servo loop's blocks, from the loop itself:
every block's input and output ports with their sizes for one robot and law, what each carries
(PORTS, the one description of each port) and the range of its components at the goal.

    python docs/make_ports.py
"""

from __future__ import annotations

import numpy as np

from drake_servo.analysis.linearization import goal_context
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.features.laws import LAW_NAMES

PAGE = "docs/ports.md"
# The loop the sizes are given for (L legs and a 6-DOF platform: sizes per leg below).
ROBOT = "gough-stewart"
# What each port carries, by its name (the same name means the same signal at every block).
PORTS = {
    "actuated_joint_velocities": "q̇, the actuated joints' velocity set-points (m/s, rad/s), one "
    "per actuator",
    "platform_pose": "x, the platform's coordinates in the robot's convention (6 DOF: x, y, z "
    "m; roll, pitch, yaw rad; docs/conventions.md)",
    "joint_positions": "q, the joints' positions (m or rad), the actuated ones first per leg",
    "image_limbs": "the limbs the TRUE camera sees: per leg and limb the unit normal ⁱᵐnᵢʲ of "
    "the limb's image line in pixel coordinates (legs × 2 × 3; 3.7–3.9); a unified camera's: "
    "the pixels of each limb's two ends (legs × 2 × 2 × 2)",
    "target_pose": "the target frame's pose in the TRUE camera frame: [p_CP (m); R_CP "
    "row-major] (12)",
    "leg_visibility": "1 for each leg whose observed element's ends are in the field of view "
    "and project inside the image, else 0",
    "limbs": "the measured limb features with the ESTIMATED camera (legs × 2 × 3): a "
    "pinhole's ⁱᵐnᵢʲ renormalised, a unified camera's great-circle normals ᶜnᵢʲ; held per "
    "frame, noisy and late when the camera is sampled",
    "leg_directions_C": "ᶜuᵢ, each leg's unit direction in the camera frame (legs × 3), from "
    "its two limbs (3.7 with K̂, then 3.10)",
    "target_pose_C": "the measured target pose [p_CP (m); R_CP row-major] (12)",
    "estimated_kinematics": "a drake_servo.robots.kinematics.Kinematics (abstract): legs, q, "
    "G₁, G¹₂, D̂_inv, M of the estimated model at the measured configuration",
    "leg_validity": "1 for each leg whose features are valid this frame, else 0",
    "target_validity": "1 when the target's pose was measured this frame",
    "platform_twist_at_Co_in_C": "V, the platform's reduced twist at the camera origin in the "
    "camera frame (m/s, rad/s): the law's output (3.59, 3.73, 2.24)",
    "servo_status": "1 while the controller servoes, 0 once it has stopped the robot",
    "feature_error": "e, the law's feature error (limbs: 3 per limb, 3.55; directions: 3 per "
    "leg, 3.54; pose: 6, 2.6)",
}


# Components below this are rounding errors of zeros.
ROUNDING = 1e-12


def _range(value) -> str:
    """The range of a vector's absolute components, "" for an abstract value."""
    if not isinstance(value, np.ndarray) or value.size == 0:
        return ""
    magnitudes = np.abs(np.asarray(value, dtype=float))
    nonzero = magnitudes[magnitudes > ROUNDING]
    if nonzero.size == 0:
        return "0"
    low, high = nonzero.min(), nonzero.max()
    return f"{high:.2g}" if np.isclose(low, high) else f"{low:.2g} – {high:.2g}"


def _loop(law: str):
    setup = resolve(Scenario(robot=ROBOT, law=LawConfig(name=law)))
    diagram = build_servo_diagram(setup, with_loggers=False)
    return diagram, goal_context(diagram, setup)


def block_tables(law: str) -> list[str]:
    """One table per block of the ``law``'s loop on ROBOT, ports in declaration order."""
    diagram, context = _loop(law)
    lines = []
    for system in diagram.GetSystems():
        own = system.GetMyContextFromRoot(context)
        lines += [
            f"### `{system.get_name()}`",
            "",
            "| port | | size | carries | abs. components at the goal |",
            "|---|---|---|---|---|",
        ]
        for k in range(system.num_input_ports()):
            port = system.get_input_port(k)
            size = port.size() or "abstract"
            lines.append(f"| `{port.get_name()}` | in | {size} | {PORTS[port.get_name()]} | |")
        for k in range(system.num_output_ports()):
            port = system.get_output_port(k)
            size = port.size() or "abstract"
            scale = _range(port.Eval(own))
            lines.append(
                f"| `{port.get_name()}` | out | {size} | {PORTS[port.get_name()]} | {scale} |"
            )
        lines.append("")
    return lines


def error_sizes() -> list[str]:
    """The controller's feature error size under each law (the other ports do not change)."""
    rows = ["| law | `feature_error` size |", "|---|---|"]
    for law in LAW_NAMES:
        diagram, _ = _loop(law)
        size = diagram.GetSubsystemByName("controller").GetOutputPort("feature_error").size()
        rows.append(f"| {law} | {size} |")
    return rows


def page() -> str:
    lines = [
        "# Ports of the servo loop",
        "",
        "Every block of the analytic loop (`build_servo_diagram`, or `add_servo_loop` in a "
        "builder of one's own: [tutorial](tutorial.md#your-own-block-in-the-loop)) with its "
        f"ports, for the {ROBOT} (6 legs, 6 DOF: sizes per leg times 6) at its goal. A port's "
        "name means the same signal at every block. The last column is the range of the "
        "absolute values of its nonzero components at the goal (the limbs' normals are unit "
        "vectors in pixel coordinates: two components about 1/f, one about 1).",
        "",
        "Inserts (`add_servo_loop(..., inserts={...})`) are keyed by an input port, as "
        "`block.port`.",
        "",
    ]
    lines += [
        f"The blocks of the {LAW_NAMES[0]} law's loop, as `build_servo_diagram` adds them:",
        "",
        *block_tables(LAW_NAMES[0]),
        "The other laws' loops have the same blocks and ports; the feature error's size is the "
        "law's:",
        "",
        *error_sizes(),
        "",
    ]
    lines.append("Made by `python docs/make_ports.py`.")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    from pathlib import Path

    (Path(__file__).resolve().parents[1] / PAGE).write_text(page())
