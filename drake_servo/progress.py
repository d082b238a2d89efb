"""A progress line for long runs: done of total, rate, time left, on a terminal only."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """One line on ``stream`` (stderr), rewritten in place: ``label: done/total unit, rate,
    time left``. Silent when the stream is not a terminal (piped, redirected to a log) unless
    ``enabled``, and during the first ``delay`` seconds (a short run shows nothing).

    Call it with what is done (and the total, if it changed); ``close()`` ends the line.
    """

    def __init__(
        self,
        total: float,
        unit: str,
        label: str = "",
        stream: TextIO | None = None,
        enabled: bool | None = None,
        delay: float = 2.0,
        interval: float = 0.25,
    ) -> None:
        self.total, self.unit, self.label = total, unit, label
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty()) if enabled is None else enabled
        self.delay, self.interval = delay, interval
        self.start = time.perf_counter()
        self._shown_at: float | None = None

    def __call__(self, done: float, total: float | None = None) -> None:
        if total is not None:
            self.total = total
        now = time.perf_counter()
        elapsed = now - self.start
        if not self.enabled or elapsed < self.delay:
            return
        recent = self._shown_at is not None and now - self._shown_at < self.interval
        if recent and done < self.total:  # the last update is always shown
            return
        self._shown_at = now
        rate = done / elapsed if elapsed > 0 else 0.0
        left = f"{(self.total - done) / rate:.0f} s left" if rate > 0 else "time left unknown"
        prefix = f"{self.label}: " if self.label else ""
        self.stream.write(
            f"\r{prefix}{done:.6g}/{self.total:.6g} {self.unit}, {rate:.3g} {self.unit}/s, "
            f"{left}\033[K"
        )
        self.stream.flush()

    def close(self) -> None:
        """End the line, if one was shown."""
        if self._shown_at is not None:
            self.stream.write("\n")
            self.stream.flush()
            self._shown_at = None
