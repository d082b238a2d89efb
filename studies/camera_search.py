"""Camera placement for a robot file (not a test): the camera poses about the file's own, ranked
by the conditioning of the limb law's interaction matrix at the goal, among those that keep
every leg's two ends at least a margin inside the image along the straight start–goal paths (the
file's default and its trials'). The proposed camera of robots/space.yaml was chosen with it
(docs/robots/space.md).

    python studies/camera_search.py [--robot space] [--margin-px 40] [--law limbs] [--show 8]
        [--position=X,Y,Z --look-at X,Y,Z]

The candidates, about a camera pose (the file's, or --position and --look-at, base frame, m): the
look-at point raised or lowered by 0.1 m, the camera on a sphere about it at 1 to 1.45 times its
distance, its azimuth and elevation turned by up to 20° and 10°.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import itertools

import numpy as np

from drake_servo.analysis.linearization import true_interaction_matrix
from drake_servo.analysis.trials import path_image_margin
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import load_robot_description

SCALES = (1.0, 1.1, 1.2, 1.3, 1.45)
AZIMUTHS_DEG = (-20, -10, 0, 10, 20)
ELEVATIONS_DEG = (-10, -5, 0, 5, 10)
LOOK_AT_SHIFTS_M = (-0.1, 0.0, 0.1)


def paths(setup, description) -> list[tuple]:
    """The start–goal paths the camera must see: the file's default one and its trials'."""
    trials = description.trials.values()
    return [(setup.start, setup.goal)] + [(t.start, t.goal) for t in trials]


def evaluate(base, description, position, look_at) -> tuple[float, float]:
    """(image margin, condition number of the law's interaction matrix at the goal)."""
    camera = PinholeCamera.from_description(
        dc.replace(description.camera, position_B=list(position), look_at_B=list(look_at))
    )
    setup = base.with_camera(camera)
    margin = min(path_image_margin(setup.model, camera, a, b) for a, b in paths(setup, description))
    if not np.isfinite(margin):
        return margin, np.inf
    singular = np.linalg.svd(true_interaction_matrix(setup, setup.goal), compute_uv=False)
    return margin, float(singular[0] / singular[-1])


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--robot", default="space")
    arguments.add_argument("--law", default="limbs")
    arguments.add_argument("--margin-px", type=float, default=40.0)
    arguments.add_argument("--show", type=int, default=8)
    arguments.add_argument("--position", default="", help="x,y,z (default: the file's)")
    arguments.add_argument("--look-at", default="", help="x,y,z (default: the file's)")
    args = arguments.parse_args()
    description = load_robot_description(args.robot)
    base = resolve(Scenario(robot=args.robot, law=LawConfig(name=args.law)))
    position = np.array(
        args.position.split(",") if args.position else description.camera.position_B, dtype=float
    )
    look = np.array(
        args.look_at.split(",") if args.look_at else description.camera.look_at_B, dtype=float
    )
    margin, cond = evaluate(base, description, position, look)
    print(f"the search's centre: margin {margin:.1f} px, cond {cond:.4g}")
    distance = np.linalg.norm(position - look)
    azimuth = np.arctan2(position[1] - look[1], position[0] - look[0])
    elevation = np.arcsin((position[2] - look[2]) / distance)
    found = []
    for scale, turn, tilt, lift in itertools.product(
        SCALES, np.radians(AZIMUTHS_DEG), np.radians(ELEVATIONS_DEG), LOOK_AT_SHIFTS_M
    ):
        target = look + np.array([0.0, 0.0, lift])
        a, e = azimuth + turn, elevation + tilt
        candidate = target + scale * distance * np.array(
            [np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)]
        )
        margin, cond = evaluate(base, description, candidate, target)
        if margin >= args.margin_px:
            found.append((cond, margin, np.round(candidate, 3).tolist(), target.tolist()))
    found.sort()
    print(f"{len(found)} candidates keep every leg end {args.margin_px:g} px inside the image:")
    for cond, margin, candidate, target in found[: args.show]:
        print(
            f"  cond {cond:.4g}, margin {margin:.1f} px: position_B {candidate}, look_at_B {target}"
        )


if __name__ == "__main__":
    main()
