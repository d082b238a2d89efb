"""Cold-start time of the command line (not a test): ``drake-servo robots`` and the README demo,
each in a fresh interpreter, median of several runs; the time pydrake spends looking up the
calling module through ``inspect.stack()`` while a ``simulate`` starts (the blocks'
``TemplateSystem`` definitions name their module; pydrake's own scalar-conversion methods do
not); and the time to import the six blocks of the loop.

    python benchmarks/startup.py [--repeats 5]

To compare with another checkout, run it with that checkout first on the path:
``PYTHONPATH=/path/to/checkout python benchmarks/startup.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

BLOCKS = ("camera", "controller", "estimation", "extraction", "inverse_kinematics", "plant")
IMPORT_BLOCKS = (
    "import time, numpy, pydrake.systems.framework; t = time.perf_counter(); "
    + "; ".join(f"import drake_servo.systems.{block}" for block in BLOCKS)
    + "; print(time.perf_counter() - t)"
)


# Runs `simulate --duration 0.1` with pydrake's stack look-up timed.
STACK_LOOKUPS = """
import sys, time
import pydrake.common.cpp_template as cpp_template
import pydrake.systems.scalar_conversion as scalar_conversion
original, spent = cpp_template._get_module_from_stack, []
def timed(*args, **kwargs):
    start = time.perf_counter()
    try:
        return original(*args, **kwargs)
    finally:
        spent.append(time.perf_counter() - start)
cpp_template._get_module_from_stack = scalar_conversion._get_module_from_stack = timed
from drake_servo.cli import main
main(["simulate", "--duration", "0.1"])
print(len(spent), sum(spent), file=sys.stderr)
"""


# The children run from here, so that the drake_servo they import is the installed one (or the
# PYTHONPATH's), never one in the current folder.
NEUTRAL = tempfile.gettempdir()


def _python(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter from the neutral folder; its output captured."""
    return subprocess.run(
        [sys.executable, "-c", code], check=True, text=True, capture_output=True, cwd=NEUTRAL
    )


def wall_time(command: list[str], repeats: int) -> float:
    """Median wall time of ``command`` over ``repeats`` runs, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=NEUTRAL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    arguments = argparse.ArgumentParser(description=__doc__)
    arguments.add_argument("--repeats", type=int, default=5)
    args = arguments.parse_args()
    cli = [sys.executable, "-m", "drake_servo.cli"]
    import drake_servo

    print(
        f"drake_servo from {os.path.dirname(drake_servo.__file__)}, Python {sys.version.split()[0]}"
    )
    print(f"  drake-servo robots: {wall_time([*cli, 'robots'], args.repeats):.2f} s")
    with tempfile.TemporaryDirectory() as out:
        demo = [*cli, "simulate", "--robot", "gough-stewart", "--law", "limbs", "--out", out]
        print(f"  the README demo:    {wall_time(demo, args.repeats):.2f} s")
    imports = [float(_python(IMPORT_BLOCKS).stdout) for _ in range(args.repeats)]
    print(f"  importing the six blocks: {1e3 * statistics.median(imports):.0f} ms")
    lookups = [_python(STACK_LOOKUPS).stderr.split()[-2:] for _ in range(args.repeats)]
    calls = int(lookups[0][0])
    seconds = statistics.median(float(spent) for _, spent in lookups)
    print(f"  inspect.stack() look-ups while simulate starts: {calls}, {1e3 * seconds:.0f} ms")


if __name__ == "__main__":
    main()
