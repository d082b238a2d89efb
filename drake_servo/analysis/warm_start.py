"""What the fork server of the project's pools loads before it forks a worker
(analysis.pools.PRELOADED_MODULES): the study modules, and what a worker's first sample loads —
numba's compiled kernels from their cache, pydrake's AutoDiffXd copies of the blocks — by running
one small batch of the reference Monte Carlo study (the Gough-Stewart limb law) and a sample
alone, and discarding them. Without it every worker spends about 1.5 s loading them itself, and
a Python 3.11 study replaces its workers every 128 samples (analysis.montecarlo)."""

from __future__ import annotations

import contextlib

from drake_servo.analysis.montecarlo import MonteCarloStudy, run_batch


def warm_up() -> None:
    """Run two samples together and one alone of a short reference study; keep nothing."""
    study = MonteCarloStudy(samples=3, seed=0, duration=0.5, batch_size=2)
    run_batch(study.to_json(), [0, 1])
    run_batch(study.to_json(), [2])


with contextlib.suppress(Exception):  # a worker meets the same failure and reports it
    warm_up()
