"""Monte Carlo robustness studies: estimated geometry and image noise drawn per sample, results
stored as they arrive in SQLite, resumable, reproducible from a seed whatever runs them.

A study is data (:class:`MonteCarloStudy`). Sample i's inputs depend only on (seed, i): the
estimated robot and camera (the hats), the start pose and the noise seed. Samples run through any
``concurrent.futures.Executor``: inline (1 worker), a local process pool, or Dask distributed
(``dask.distributed.Client(address).get_executor()``); the diagram is built inside the worker
(diagrams cannot be pickled). The unit of work is a batch of consecutive samples
(``batch_size``), integrated together (analysis.simulation.simulate_batch); batches are fixed by
the sample indices, so results do not depend on what runs them.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import gc
import itertools
import json
import sqlite3
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, as_completed
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import SimulatorConfig

from drake_servo.analysis.linearization import goal_state_matrices, linearize_at_goal, margin_of
from drake_servo.analysis.pools import process_pool, stop_pool
from drake_servo.analysis.simulation import OUTCOMES, SimulationResult, simulate, simulate_batch
from drake_servo.diagrams.scenario import (
    DynamicPlantConfig,
    KinematicPlantConfig,
    LawConfig,
    NoiseConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    ServoSetup,
    check_pose,
    resolve,
)
from drake_servo.math.pose import pose_error, pose_from_coordinates
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import (
    RobotDescription,
    load_robot_description,
    with_shifted_base_points,
)
from drake_servo.robots.model import ParallelRobotModel
from drake_servo.systems import pydrake_frees_systems


@dc.dataclass
class ParameterErrors:
    """Standard deviations of the Gaussian errors of the estimated parameters (the hats).

    Args:
        base_point_m: each coordinate of each base point A0i, m.
        camera_position_m: each coordinate of the camera position, m.
        camera_rotation_rad: each angle of a roll-pitch-yaw error of the camera orientation.
        focal_relative: relative error of α_u and α_v (the same for both).
        principal_point_px: each coordinate of (u0, v0), px.
    """

    base_point_m: float = 0.0
    camera_position_m: float = 0.0
    camera_rotation_rad: float = 0.0
    focal_relative: float = 0.0
    principal_point_px: float = 0.0


@dc.dataclass
class MonteCarloStudy:
    """A Monte Carlo study.

    Args:
        robot, law, gain, duration, tolerance, joint_sensors, legs: as in Scenario.
        samples: number of samples.
        seed: the study's seed; sample i draws from (seed, i) only.
        errors: the estimated parameters' errors.
        limb_noise_deg: amplitude of the limb noise (0: none).
        start_spread_m, start_spread_rad: the start is the goal plus uniform offsets of these
            amplitudes (translation, each angle), redrawn until the pose is reachable and seen.
        accuracy, max_step_size: the RK5 integrator's settings. Looser than a single run's
            (1e-8, 0.1 s): the step is then set by the error control, ~6× fewer steps on a
            noiseless loop, with final errors within 1 % and the same verdicts
            (tests/test_montecarlo.py); 1e-8 and 0.1 give the single run's settings.
        max_wall_time_s: a sample whose simulation takes longer than this (wall time, s) is
            stopped and recorded as failed with that reason, so one crawling integrator cannot
            stall a study.
        batch_size: samples i with the same i // batch_size run as one batch: one diagram whose
            blocks evaluate them all at once. Each is integrated at least as accurately as alone
            (the batch takes the steps of its most demanding sample); 1 runs every sample
            alone. On the dynamic plant every sample runs alone; the batch is then only the
            samples one task runs.
        plant, friction: as in Scenario. On the dynamic plant a sample's margin is that of its
            loop on the kinematic plant (Drake's Linearize; the MultibodyPlant's SAP step is
            not differentiated, docs/dynamics.md): the kinematic prediction beside the dynamic
            outcome.
    """

    robot: str = "gough-stewart"
    law: str = "limbs"
    samples: int = 100
    seed: int = 0
    gain: float = 1.0
    duration: float | None = None
    tolerance: float = 1e-4
    joint_sensors: bool = True
    legs: list[int] = dc.field(default_factory=list)
    errors: ParameterErrors = dc.field(default_factory=ParameterErrors)
    limb_noise_deg: float = 0.0
    start_spread_m: float = 0.05
    start_spread_rad: float = 0.1
    accuracy: float = 1e-6
    max_step_size: float = 1.0
    max_wall_time_s: float = 60.0
    batch_size: int = 64
    plant: str = "kinematic"
    friction: bool = True

    def to_json(self) -> str:
        return json.dumps(dc.asdict(self), sort_keys=True)

    def scenario(self) -> Scenario:
        """The scenario every sample runs (before its own start, noise seed and estimates)."""
        return Scenario(
            robot=self.robot,
            law=LawConfig(
                name=self.law, gain=self.gain, joint_sensors=self.joint_sensors, legs=self.legs
            ),
            plant=DynamicPlantConfig(friction=self.friction)
            if self.plant == "dynamic"
            else KinematicPlantConfig(),
            noise=NoiseConfig(limb_noise_deg=self.limb_noise_deg),
            run=RunConfig(
                duration=self.duration,
                tolerance=self.tolerance,
                max_wall_time_s=self.max_wall_time_s,
                simulator=SimulatorConfig(
                    integration_scheme="runge_kutta5",
                    accuracy=self.accuracy,
                    max_step_size=self.max_step_size,
                ),
            ),
        )


def _perturbed_camera(camera: PinholeCamera, errors: ParameterErrors, rng) -> PinholeCamera:
    K = camera.K.copy()
    K[0, 0] *= 1.0 + errors.focal_relative * rng.normal()
    K[1, 1] = K[1, 1] * (K[0, 0] / camera.K[0, 0])
    K[:2, 2] += errors.principal_point_px * rng.normal(size=2)
    dX = RigidTransform(
        RollPitchYaw(errors.camera_rotation_rad * rng.normal(size=3)),
        errors.camera_position_m * rng.normal(size=3),
    )
    return dc.replace(camera, K=K, X_BC=camera.X_BC.multiply(dX))


@functools.lru_cache(maxsize=8)
def _description(robot: str) -> RobotDescription:
    """The robot file, parsed once per worker (the YAML costs more than a noiseless sample's
    linearization); callers copy it (with_shifted_base_points), never change it."""
    return load_robot_description(robot)


def _reference_setup(study: MonteCarloStudy) -> ServoSetup:
    """The study's set-up (its scenario: robot, law, gain, sensors, legs, noise) with the true
    estimates and the robot file's start, built once per worker; each sample replaces the start,
    the noise seed and the estimates."""
    return _setup_of_study(study.to_json())


@functools.lru_cache(maxsize=8)
def _setup_of_study(study_json: str) -> ServoSetup:
    return resolve(_study_from_json(study_json).scenario())


def sample_inputs(study: MonteCarloStudy, index: int) -> dict:
    """Sample ``index``'s inputs, a pure function of (study, index): JSON-ready."""
    rng = np.random.default_rng([study.seed, index])
    description = _description(study.robot)
    offsets = study.errors.base_point_m * rng.normal(size=(len(description.legs), 3))
    reference = _reference_setup(study)
    camera_hat = _perturbed_camera(reference.camera, study.errors, rng)
    dof = reference.model.dof
    spread = np.r_[np.full(3, study.start_spread_m), np.full(dof - 3, study.start_spread_rad)]
    for _ in range(1000):
        start = reference.goal + rng.uniform(-1.0, 1.0, dof) * spread
        try:
            check_pose(reference, start, "start")
            break
        except ValueError:
            continue
    else:
        raise ScenarioError(f"no reachable, visible start within the spread of {study}")
    return {
        "base_point_offsets_B": offsets.tolist(),
        "camera_K": camera_hat.K.tolist(),
        "camera_X_BC": camera_hat.X_BC.GetAsMatrix4().tolist(),
        "start": start.tolist(),
        "noise_seed": int(rng.integers(2**31)),
    }


# The fraction of samples whose margin Drake's Linearize also computes in a batch (and every
# study's sample 0), chosen from (seed, index); where both exist they agree to this (relative to
# the margin, at least 1/s).
LINEARIZE_CHECK_FRACTION = 0.05
MARGIN_AGREEMENT = 1e-6


def checked_by_linearize(study: MonteCarloStudy, index: int) -> bool:
    """Whether sample ``index`` is in the study's random subsample checked by Linearize."""
    draw = np.random.default_rng([study.seed, index, 1]).random()
    return index == 0 or draw < LINEARIZE_CHECK_FRACTION


def _drake_margin(setup: ServoSetup, row: dict) -> float:
    """Drake's Linearize of the sample's own loop (noise off); NaN, with the reason in
    ``row["margin_failure"]``, when it fails."""
    try:
        return linearize_at_goal(setup.updated({"noise.limb_noise_deg": 0.0})).margin
    except (Exception, SystemExit) as error:  # docs/conventions.md §Linearize failures
        row["margin_failure"] = str(error)
        return float("nan")


def _batch_margins(setups: list[ServoSetup]) -> list[float] | None:
    """Every loop's margin from goal_state_matrices (one batched diagram); None when the batch
    cannot be differentiated so (a sampled camera, or a block that raises at a goal)."""
    try:
        return [margin_of(A) for A in goal_state_matrices(setups)]
    except (Exception, SystemExit):
        return None


def run_sample(study_json: str, index: int) -> dict:
    """Run one sample alone (in a worker): its inputs, outcome and linearized margin."""
    return run_batch(study_json, [index], batch=False)[0]


def run_batch(study_json: str, indices: list[int], batch: bool = True) -> list[dict]:
    """Run samples (in a worker), together as one batch (alone without ``batch``): per sample
    its inputs, outcome and linearized margin at the goal. For two samples or more the margins
    come from the state matrices of their loops (goal_state_matrices, one batched diagram) and,
    for the random subsample of :func:`checked_by_linearize`, also from Drake's Linearize of the
    sample's own loop (``drake_linearize_margin``); for one sample (``--batch-size 1``, where
    Linearize costs no more), or when the loops cannot be differentiated so, from Drake's
    Linearize. The batches are fixed by the indices, so each sample's method is too. On the
    dynamic plant each sample runs alone and its margin is its kinematic loop's (Linearize)."""
    study = _study_from_json(study_json)
    inputs = [sample_inputs(study, index) for index in indices]
    setups = [sample_setup(study, sample) for sample in inputs]
    batch = batch and study.plant == "kinematic"  # one MultibodyPlant per sample
    kinematic = [setup.updated({"plant": KinematicPlantConfig()}) for setup in setups]
    margins = _batch_margins(kinematic) if len(setups) > 1 and batch else None
    rows = []
    for k, (index, sample, setup) in enumerate(zip(indices, inputs, kinematic, strict=True)):
        row = {"sample": index, "inputs": sample, "drake_linearize_margin": None}
        if margins is None or checked_by_linearize(study, index):
            row["drake_linearize_margin"] = _drake_margin(setup, row)
        row["linearized_margin"] = row["drake_linearize_margin"] if margins is None else margins[k]
        rows.append(row)
    results = simulate_batch(setups) if batch else [simulate(setup) for setup in setups]
    for row, result in zip(rows, results, strict=True):
        summary = result.summary
        row.update(
            converged=summary["converged"],
            outcome=summary["outcome"],
            final_feature_error=summary["final_feature_error"],
            final_translation_error_m=summary["final_translation_error_m"],
            final_rotation_error_rad=summary["final_rotation_error_rad"],
            time_to_converge_s=interpolated_time_to_converge(result, study.tolerance),
            failure=summary["failure"],
            wall_time_s=summary["wall_time_s"],
        )
    return rows


def sample_setup(study: MonteCarloStudy, inputs: dict) -> ServoSetup:
    """The set-up of a sample: the study's, with the sample's start, noise seed and estimates.
    (The start was checked, reachable, regular and seen, by sample_inputs on the same set-up.)"""
    setup = _reference_setup(study).updated(
        {"start": list(inputs["start"]), "noise.seed": int(inputs["noise_seed"])}
    )
    model_hat = ParallelRobotModel(
        with_shifted_base_points(_description(study.robot), inputs["base_point_offsets_B"])
    )
    camera_hat = dc.replace(
        setup.camera,
        K=np.array(inputs["camera_K"]),
        X_BC=RigidTransform(np.array(inputs["camera_X_BC"])),
    )
    return setup.with_estimates(model_hat, camera_hat)


def interpolated_time_to_converge(result: SimulationResult, tolerance: float) -> float | None:
    """The time at which the pose error enters the tolerance for good, interpolated log-linearly
    between the two logged steps around it (the error decays exponentially there), so that it
    does not depend on the integrator's step size; None when the run did not converge."""
    logged = result.summary["time_to_converge_s"]
    if logged is None:
        return None
    times, poses = result.logs["pose_log"].times, result.logs["pose_log"].values
    k = int(np.searchsorted(times, logged))
    if k == 0:
        return logged
    dof = result.setup.model.dof
    X_goal = pose_from_coordinates(result.setup.goal, dof)
    before, after = (
        np.log(max(np.max(pose_error(pose_from_coordinates(poses[j], dof), X_goal)), 1e-300))
        - np.log(tolerance)
        for j in (k - 1, k)
    )
    return float(times[k - 1] + (times[k] - times[k - 1]) * before / (before - after))


def _study_from_json(text: str) -> MonteCarloStudy:
    data = json.loads(text)
    data["errors"] = ParameterErrors(**data["errors"])
    return MonteCarloStudy(**data)


# Storage -------------------------------------------------------------------------------------
SCHEMA = """
CREATE TABLE IF NOT EXISTS studies (
    id INTEGER PRIMARY KEY, description TEXT UNIQUE NOT NULL, created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS samples (
    study INTEGER NOT NULL REFERENCES studies(id), sample INTEGER NOT NULL,
    inputs TEXT NOT NULL, converged INTEGER NOT NULL, final_translation_error_m REAL,
    final_rotation_error_rad REAL, time_to_converge_s REAL, linearized_margin REAL,
    failure TEXT, wall_time_s REAL, outcome TEXT, final_feature_error REAL,
    drake_linearize_margin REAL, PRIMARY KEY (study, sample));
"""
# Columns added since the first schema, with their types: added to older files on opening.
ADDED_COLUMNS = {
    "outcome": "TEXT",
    "final_feature_error": "REAL",
    "drake_linearize_margin": "REAL",
}


def _refuse_other_batch_size(connection, study: MonteCarloStudy) -> None:
    """On --resume of a study stored with another batch size (the default was 32 before), say
    so instead of starting it again: the batches are part of a study's results."""
    for (stored,) in connection.execute("SELECT description FROM studies"):
        other = _study_from_json(stored)
        if other.batch_size != study.batch_size and (
            dc.replace(other, batch_size=study.batch_size) == study
        ):
            raise ScenarioError(
                f"the study to resume was stored with --batch-size {other.batch_size} (this "
                f"run's is {study.batch_size}): pass --batch-size {other.batch_size} to finish it"
            )


class StudyStore:
    """One SQLite file of studies and their samples (one row per sample, written as its batch
    arrives; each batch is its own transaction, so a killed run leaves only whole batches)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.connection = sqlite3.connect(self.path)
        self.connection.executescript(SCHEMA)
        present = {row[1] for row in self.connection.execute("PRAGMA table_info(samples)")}
        with self.connection:
            for name, kind in ADDED_COLUMNS.items():
                if name not in present:
                    self.connection.execute(f"ALTER TABLE samples ADD COLUMN {name} {kind}")
            if "outcome" not in present:  # a converged sample's outcome is known
                self.connection.execute(
                    "UPDATE samples SET outcome = 'converged' WHERE converged = 1"
                )

    def study_id(self, study: MonteCarloStudy, resume: bool) -> int:
        description = study.to_json()
        # A study stored by an older version lacks the fields added since: read with today's
        # defaults, it is the same study.
        found = next(
            (
                (identifier,)
                for identifier, stored in self.connection.execute(
                    "SELECT id, description FROM studies"
                )
                if _study_from_json(stored).to_json() == description
            ),
            None,
        )
        if resume and not found:
            _refuse_other_batch_size(self.connection, study)
        if found and not resume:
            raise ScenarioError(
                f"{self.path} already holds this study (id {found[0]}): finish it with --resume "
                "(resume=True in Python), or use another database file"
            )
        if found:
            return found[0]
        with self.connection:
            cursor = self.connection.execute(
                "INSERT INTO studies (description, created) VALUES (?, ?)",
                (description, time.time()),
            )
        return cursor.lastrowid

    def completed(self, study_id: int) -> set[int]:
        rows = self.connection.execute("SELECT sample FROM samples WHERE study = ?", (study_id,))
        return {r[0] for r in rows}

    def add(self, study_id: int, rows: list[dict]) -> None:
        """Store rows (a batch's) in one transaction: all of them or, killed, none."""
        with self.connection:
            self.connection.executemany(
                "INSERT OR REPLACE INTO samples (study, sample, inputs, converged, "
                "final_translation_error_m, final_rotation_error_rad, time_to_converge_s, "
                "linearized_margin, failure, wall_time_s, outcome, final_feature_error, "
                "drake_linearize_margin) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        study_id,
                        row["sample"],
                        json.dumps(row["inputs"]),
                        int(row["converged"]),
                        row["final_translation_error_m"],
                        row["final_rotation_error_rad"],
                        row["time_to_converge_s"],
                        row["linearized_margin"],
                        row["failure"],
                        row["wall_time_s"],
                        row["outcome"],
                        row["final_feature_error"],
                        row["drake_linearize_margin"],
                    )
                    for row in rows
                ],
            )

    def rows(self, study_id: int) -> list[dict]:
        cursor = self.connection.execute(
            "SELECT * FROM samples WHERE study = ? ORDER BY sample", (study_id,)
        )
        names = [c[0] for c in cursor.description]
        return [dict(zip(names, values, strict=True)) for values in cursor.fetchall()]

    def dataframe(self, study_id: int):
        """The study's samples as a pandas DataFrame indexed by sample (``inputs`` as JSON)."""
        import pandas as pd

        return pd.DataFrame(self.rows(study_id)).set_index("sample")

    def export(self, study_id: int, path: str | Path) -> Path:
        """Write the study's samples to ``path``: CSV (.csv) or Parquet (.parquet, pyarrow)."""
        path = Path(path)
        check_export_path(path)
        frame = self.dataframe(study_id)
        if path.suffix == ".csv":
            frame.to_csv(path)
        else:
            frame.to_parquet(path)
        return path


EXPORT_SUFFIXES = (".csv", ".parquet")


def check_export_path(path: str | Path) -> None:
    """Reject an export file whose format is unknown (before a study runs)."""
    if Path(path).suffix not in EXPORT_SUFFIXES:
        raise ScenarioError(f"export to {path}: expected a {' or '.join(EXPORT_SUFFIXES)} file")


def read_export(path: str | Path):
    """A DataFrame written by :meth:`StudyStore.export`, indexed by sample as it was."""
    import pandas as pd

    path = Path(path)
    check_export_path(path)
    if path.suffix == ".csv":
        return pd.read_csv(path, index_col="sample")
    return pd.read_parquet(path)


# Running -------------------------------------------------------------------------------------
# Where pydrake keeps every diagram built (drake 1.51: it never frees a Python LeafSystem whose
# port callbacks refer to it, RobotLocomotion/drake#22515, #24162), about 0.6 MB per sample
# (benchmarks/memory.py), a worker is replaced after about this many samples (whole batches).
# Where it frees them (drake 1.58, systems.pydrake_frees_systems: the blocks hold no cycle it
# hides, dynamics.multibody.PlantElement), a worker runs the whole study.
SAMPLES_PER_WORKER = 128


def run_study(
    study: MonteCarloStudy,
    db: str | Path,
    executor: Executor | None = None,
    workers: int = 1,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Run (or finish, with ``resume``) every sample not yet in ``db``; returns the summary.
    ``progress`` is called with (samples done, samples to do) as batches arrive
    (drake_servo.progress.Progress on a terminal).

    ``executor``: any concurrent.futures.Executor (e.g. a Dask client's ``get_executor()``);
    without one, a local pool of ``workers`` processes (1 included: a serial study runs in one
    child process; where pydrake keeps every diagram, replaced every SAMPLES_PER_WORKER samples,
    so that its memory stays bounded). A pool's workers import the script that started them, as
    Python's process pools do: a script keeps its work under ``if __name__ == "__main__":``.
    ``workers=0`` runs the samples in this process instead, one batch after the other (small
    studies; its memory grows with them where pydrake keeps every diagram).
    """
    # Collected here, in the calling thread: pydrake objects left by earlier runs of this
    # process, if a garbage collection in another thread (an executor's, Dask's) destroyed them,
    # have aborted the process on drake 1.58 (nanobind).
    gc.collect()
    store = StudyStore(db)
    study_id = store.study_id(study, resume)
    todo = sorted(set(range(study.samples)) - store.completed(study_id))
    batches = [
        list(batch) for _, batch in itertools.groupby(todo, key=lambda i: i // study.batch_size)
    ]
    text = study.to_json()
    start = time.perf_counter()
    if executor is None and workers == 0:
        results = (run_batch(text, batch) for batch in batches)
    elif executor is None:
        per_worker = (
            max(1, len(batches))
            if pydrake_frees_systems()
            else max(1, SAMPLES_PER_WORKER // study.batch_size)
        )
        results = _local_pool_results(text, batches, workers, per_worker)
    else:
        futures = [executor.submit(run_batch, text, batch) for batch in batches]
        results = _as_completed_results(futures, None)
    done = 0
    try:
        for rows in results:
            store.add(study_id, rows)
            done += len(rows)
            if progress:
                progress(done, len(todo))
    finally:  # interrupted: stop the workers now, not when the generators are collected
        close = getattr(results, "close", None)
        if close is not None:
            close()
    return summarize(store.rows(study_id), study, time.perf_counter() - start, len(todo))


def _local_pool_results(text: str, batches: list[list[int]], workers: int, per_worker: int):
    """The batches on local process pools of ``workers``, a fresh pool for every ``per_worker``
    batches per worker (Python 3.11's ``max_tasks_per_child`` > 1 deadlocks)."""
    wave = workers * per_worker
    for begin in range(0, len(batches), wave):
        pool = process_pool(workers)
        futures = [pool.submit(run_batch, text, batch) for batch in batches[begin : begin + wave]]
        yield from _as_completed_results(futures, pool)


def _as_completed_results(futures, owned: Executor | None):
    """The futures' results as they complete. Interrupted (Ctrl-C) or failing, the futures left
    are cancelled and an ``owned`` pool is stopped at once, its running batches killed (their
    samples are not stored; the stored ones are whole batches)."""
    finished = False
    try:
        for future in as_completed(futures):
            yield future.result()
        finished = True
    finally:
        for future in futures:
            future.cancel()
        if owned is not None:
            if finished:
                owned.shutdown()
            else:
                stop_pool(owned)


def _percentiles(values: Iterable[float]) -> dict:
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)])
    if v.size == 0:
        return {"p50": None, "p95": None, "max": None}
    return {
        "p50": float(np.percentile(v, 50)),
        "p95": float(np.percentile(v, 95)),
        "max": float(v.max()),
    }


def _outcome_counts(rows: list[dict]) -> dict[str, int]:
    """Samples per outcome; "unknown" for the samples of an older database that did not
    converge (stored before outcomes were)."""
    counts = {name: sum(r["outcome"] == name for r in rows) for name in OUTCOMES}
    unknown = sum(r["outcome"] is None for r in rows)
    return {**counts, "unknown": unknown} if unknown else counts


def _margin_check(rows: list[dict]) -> dict:
    """How many samples' margins Drake's Linearize also computed, and the largest difference."""
    pairs = [
        (r["linearized_margin"], r["drake_linearize_margin"])
        for r in rows
        if r.get("drake_linearize_margin") is not None
    ]
    finite = [(a, b) for a, b in pairs if np.isfinite(a) and np.isfinite(b)]
    differences = [abs(a - b) for a, b in finite]
    return {
        "checked": len(pairs),
        "largest_difference": max(differences) if differences else None,
        "agree": all(abs(a - b) <= MARGIN_AGREEMENT * max(1.0, abs(b)) for a, b in finite),
    }


def summarize(rows: list[dict], study: MonteCarloStudy, wall_time: float, ran: int) -> dict:
    """The ``drake-servo montecarlo --json`` summary."""
    return {
        "robot": study.robot,
        "law": study.law,
        "samples": study.samples,
        "completed": len(rows),
        "converged_fraction": float(np.mean([r["converged"] for r in rows])) if rows else 0.0,
        "outcomes": _outcome_counts(rows),
        "final_translation_error_m": _percentiles(r["final_translation_error_m"] for r in rows),
        "final_rotation_error_rad": _percentiles(r["final_rotation_error_rad"] for r in rows),
        "linearized_stable_fraction": float(np.mean([r["linearized_margin"] < 0 for r in rows]))
        if rows
        else 0.0,
        "margin_check": _margin_check(rows),
        "failures": sum(r["failure"] is not None for r in rows),
        "wall_time_s": wall_time,
        "samples_per_second": ran / wall_time if wall_time > 0 else 0.0,
    }
