"""Local process pools for studies: workers forked from a fork server, never from the caller.

``fork()`` from a process that runs threads (a Dask client, a pool's own management thread)
may deadlock, and Python 3.12 warns about it; Python 3.14 makes ``forkserver`` the default on
Linux. Every pool of the project is therefore started from ``multiprocessing``'s fork server, on
every supported Python: a clean, single-threaded process that has imported the project once
(``set_forkserver_preload``), so a worker starts in milliseconds and inherits none of the
caller's objects (among them the diagrams pydrake does not free, see docs/montecarlo.md).
A worker ends as soon as the caller ends, so killing a study (even with SIGKILL) leaves no
orphan worker, and with the workers the fork server goes too.
"""

from __future__ import annotations

import multiprocessing
import os
import select
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

# Imported once in the fork server, so that every worker starts with them loaded (warm_start:
# the study modules, with the kernels and AutoDiffXd blocks a first sample loads).
PRELOADED_MODULES = ["drake_servo.analysis.warm_start"]


def _exit_with(client: int) -> None:
    """Worker initializer: end this worker as soon as the process that made its pool (``client``)
    ends, however it ends (SIGKILL included), from a daemon thread that waits on it: a pidfd
    where the platform has one (Linux), otherwise a poll every half second. Ctrl-C is the
    client's to handle (it stops its workers, stop_pool): the worker ignores SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_wait_for_exit, args=(client,), daemon=True).start()


def _wait_for_exit(pid: int) -> None:
    try:
        descriptor = os.pidfd_open(pid)
    except (AttributeError, OSError):  # no pidfd: poll
        while _alive(pid):
            time.sleep(0.5)
    else:
        select.select([descriptor], [], [])
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # PermissionError: alive, under another user
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def process_pool(workers: int, max_tasks_per_child: int | None = None) -> ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` processes forked from the fork server (each
    replaced after ``max_tasks_per_child`` tasks if given: 1 is safe on every Python, larger
    values deadlock Python 3.11's executor, so the Monte Carlo replaces whole pools instead)."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(PRELOADED_MODULES)
    return ProcessPoolExecutor(
        workers,
        mp_context=context,
        initializer=_exit_with,
        initargs=(os.getpid(),),
        max_tasks_per_child=max_tasks_per_child,
    )


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: its queued tasks cancelled, its running ones killed with their workers
    (``kill_workers`` from Python 3.14; before, the executor's own process table)."""
    kill = getattr(pool, "kill_workers", None)
    if kill is not None:
        kill()
    else:
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.kill()
    pool.shutdown(wait=True, cancel_futures=True)


def map_in_pool(function, cases: list, workers: int, unit: str, label: str) -> list:
    """``function`` of every case, in order, on a :func:`process_pool` of ``workers``, with a
    drake_servo.progress line (``label``: done/total ``unit``)."""
    from drake_servo.progress import Progress

    progress = Progress(len(cases), unit, label)
    results = []
    with process_pool(workers) as pool:
        for result in pool.map(function, cases):
            results.append(result)
            progress(len(results))
    progress.close()
    return results
