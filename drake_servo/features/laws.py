"""The control laws, by name: the registry the scenario, the command line and the builders read
(one definition of which laws exist and what each observes)."""

from __future__ import annotations

import enum

import numpy as np

from drake_servo.errors import ScenarioError
from drake_servo.features.tasks import DirectionTask, LimbTask, PoseTask


class Law(enum.StrEnum):
    """A control law; its value is its name in scenarios, robot files and on the command line.

    - ``limbs``: the leg-limb servo (3.70–3.74);
    - ``directions``: the leg-direction servo (3.56–3.60);
    - ``pose``: the 3D pose servo of the target on the end-effector (2.24).
    """

    LIMBS = "limbs"
    DIRECTIONS = "directions"
    POSE = "pose"

    @classmethod
    def named(cls, name: str, field: str = "law") -> Law:
        """The law called ``name``, or a ScenarioError listing the laws."""
        try:
            return cls(name)
        except ValueError:
            available = ", ".join(law.value for law in cls)
            raise ScenarioError(f"{field}: unknown law {name!r}; available: {available}") from None

    @property
    def observes_legs(self) -> bool:
        """True for the leg laws; the pose law observes the target."""
        return self is not Law.POSE

    @property
    def task(self) -> type[LimbTask | DirectionTask | PoseTask]:
        """The task class whose error and interaction matrix the law regulates."""
        return {Law.LIMBS: LimbTask, Law.DIRECTIONS: DirectionTask, Law.POSE: PoseTask}[self]


LAW_NAMES = tuple(law.value for law in Law)
LEG_LAWS = tuple(law for law in Law if law.observes_legs)


def leg_rows(law: Law, legs) -> np.ndarray:
    """The rows of a law's e and L that come from ``legs`` (0-based), in order (none for the
    pose law, whose rows come from the target)."""
    per_leg = law.task.rows_per_leg
    return np.concatenate(
        [np.arange(i * per_leg, (i + 1) * per_leg) for i in legs] + [np.zeros(0, dtype=int)]
    )
