"""The one number check of the command line, scenarios and robot files: a finite number (or an
integer) within bounds, else an error that names the field, the bounds and the value given."""

from __future__ import annotations

import math
from numbers import Integral, Real

from drake_servo.errors import InputError


def describe_number(
    kind: type = float,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
) -> str:
    """What :func:`checked_number` accepts, in words: "a finite number > 0 and ≤ 1000"."""
    what = "an integer" if kind is int else "a finite number"
    bounds = [
        f"{sign} {bound if kind is int else f'{bound:g}'}"
        for sign, bound in ((">", above), ("≥", at_least), ("≤", at_most))
        if bound is not None
    ]
    return what + (" " + " and ".join(bounds) if bounds else "")


def checked_number(
    value: object,
    name: str = "",
    *,
    kind: type = float,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
    error: type[Exception] = InputError,
) -> float | int:
    """``value`` as a finite ``kind`` (float or int) with ``> above``, ``≥ at_least`` and
    ``≤ at_most`` where given; else ``error("NAME: expected …, got VALUE")`` (no prefix when
    ``name`` is empty). Booleans are not numbers; an int field takes integers only."""
    if kind is int:
        ok = isinstance(value, Integral) and not isinstance(value, bool)
        number = int(value) if ok else None
    else:
        ok = isinstance(value, Real) and not isinstance(value, bool)
        number = float(value) if ok else None
    valid = (
        number is not None
        and math.isfinite(number)
        and (above is None or number > above)
        and (at_least is None or number >= at_least)
        and (at_most is None or number <= at_most)
    )
    if not valid:
        prefix = f"{name}: " if name else ""
        raise error(
            f"{prefix}expected {describe_number(kind, above, at_least, at_most)}, got {value!r}"
        )
    return number
