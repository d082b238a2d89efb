"""The project's exceptions for bad input: what a user gave (a robot or scenario file, an
option, a pose) cannot be run. The command line reports these in one line with exit status 2;
any other exception is a bug (exit 3). Every module may import this one (it imports nothing)."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input, refused with a message that names what is wrong and what would be accepted.

    A ``ValueError`` so that callers that handle invalid values keep handling these; the
    converse does not hold: a plain ``ValueError`` (a shape bug, say) is not bad input."""


class RobotFileError(InputError):
    """A robot file that cannot be read or describes an impossible robot."""


class ScenarioError(InputError):
    """A scenario that cannot be run (unknown law, bad option, invisible legs, ...)."""


class UnreachablePoseError(InputError):
    """A pose that needs a joint outside its range, or that no assembly of the legs reaches."""


class SingularConfigurationError(InputError):
    """A configuration where the inverse kinematic matrix D_inv is (nearly) singular; ``sample``:
    which loop of a batch met it (None for one loop)."""

    def __init__(self, message: str, sample: int | None = None) -> None:
        super().__init__(message)
        self.sample = sample
