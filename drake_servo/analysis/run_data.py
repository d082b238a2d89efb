"""A run's logged signals as one table, written as CSV and Parquet beside its summary (JSON), so
that a run can be analysed without Python (``drake-servo simulate --out DIR``).

One row per integrator step. Columns, with their units in the names:

- ``time_s``: simulated time.
- ``x_m``, ``y_m``, ``z_m`` and, by DOF, ``roll_rad``, ``pitch_rad``, ``yaw_rad`` (6 DOF) or
  ``theta_rad`` (4 DOF): the platform's coordinates in the base frame B (docs/conventions.md).
- ``translation_error_m``, ``rotation_error_rad``: the pose error to the goal (what
  ``--tolerance`` is compared with; the last row's are the summary's final errors).
- ``q<i>_m`` or ``q<i>_rad``: leg i's actuated joint (m for leg lengths and slides, rad for
  motors); ``q<i>_second_rad``: its second actuator (Space). ``qdot<i>_m_per_s`` (or
  ``_rad_per_s``): the commanded joint velocities.
- ``effort<i>_N`` or ``effort<i>_N_m`` (``effort<i>_second_N_m``): the dynamic plant's drive
  forces or torques (``--plant dynamic`` only).
- ``v_x_m_per_s`` … ``w_z_rad_per_s``: the controller's twist V of the platform, at the point
  that coincides with the camera's optical centre, in the camera frame (6 DOF: v, ω; 4 DOF:
  v, ω_z; 3 DOF: v).
- ``feature_error_<k>``: the law's feature error e = s − s* (limbs and directions: unitless;
  pose: m for the translation entries, rad for θu).
- ``leg<i>_visible``: 1 when leg i's features were seen (the rendered camera: measured valid).
- ``running``: 1 while the controller drives the robot, 0 once it stopped it (the summary's
  ``failure`` says why).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from drake_servo.analysis.simulation import SimulationResult, pose_errors
from drake_servo.math.pose import COORDINATE_NAMES

_VELOCITIES = ("v_x_m_per_s", "v_y_m_per_s", "v_z_m_per_s")
TWIST_NAMES = {
    6: (*_VELOCITIES, "w_x_rad_per_s", "w_y_rad_per_s", "w_z_rad_per_s"),
    4: (*_VELOCITIES, "w_z_rad_per_s"),
    3: _VELOCITIES,
}
RUN_FILES = ("run.csv", "run.parquet", "summary.json")


def _joint_names(model) -> list[str]:
    unit = "m" if model.actuator_kind in ("leg_length", "base_slide") else "rad"
    names = []
    for leg in range(1, model.leg_count + 1):
        names.append(f"q{leg}_{unit}")
        if model.has_second_actuator:
            names.append(f"q{leg}_second_rad")
    return names


def run_table(result: SimulationResult):
    """The run's logs as a pandas DataFrame, one row per logged step (columns: module doc)."""
    import pandas as pd

    logs, model = result.logs, result.setup.model
    dof = model.dof
    times = logs["pose_log"].times
    for name, log in logs.items():
        if len(log.times) != len(times):
            raise RuntimeError(f"{name} has {len(log.times)} samples, the pose log {len(times)}")
    pose_units = ["m"] * 3 + ["rad"] * (dof - 3)
    joints = _joint_names(model)
    columns = {"time_s": times}
    for k, (name, unit) in enumerate(zip(COORDINATE_NAMES[dof], pose_units, strict=True)):
        columns[f"{name}_{unit}"] = logs["pose_log"].values[:, k]
    errors = pose_errors(logs["pose_log"].values, result.setup.goal, dof)
    columns["translation_error_m"], columns["rotation_error_rad"] = errors[:, 0], errors[:, 1]
    for k, name in enumerate(joints):
        columns[name] = logs["joint_log"].values[:, k]
    for k, name in enumerate(joints):
        speed = name.replace("q", "qdot", 1).replace("_m", "_m_per_s").replace("_rad", "_rad_per_s")
        columns[speed] = logs["joint_velocity_log"].values[:, k]
    if "effort_log" in logs:
        for k, name in enumerate(joints):
            effort = name.replace("q", "effort", 1).replace("_m", "_N").replace("_rad", "_N_m")
            columns[effort] = logs["effort_log"].values[:, k]
    for k, name in enumerate(TWIST_NAMES[dof]):
        columns[name] = logs["twist_log"].values[:, k]
    for k in range(logs["feature_error_log"].values.shape[1]):
        columns[f"feature_error_{k + 1}"] = logs["feature_error_log"].values[:, k]
    for leg in range(model.leg_count):
        columns[f"leg{leg + 1}_visible"] = (logs["visibility_log"].values[:, leg] > 0.5).astype(
            np.int8
        )
    columns["running"] = (logs["status_log"].values[:, 0] > 0.5).astype(np.int8)
    return pd.DataFrame(columns)


def write_run_data(result: SimulationResult, summary: dict, folder: str | Path) -> list[Path]:
    """Write run.csv, run.parquet (the run table) and summary.json into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    table = run_table(result)
    csv, parquet, summary_path = (folder / name for name in RUN_FILES)
    table.to_csv(csv, index=False)
    table.to_parquet(parquet, index=False)
    summary_path.write_text(json.dumps(json_safe(summary), indent=1, allow_nan=False) + "\n")
    return [csv, parquet, summary_path]


def json_safe(value):
    """``value`` with every non-finite float replaced by None (JSON has no NaN or Infinity)."""
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(item) for item in value]
    if isinstance(value, float | np.floating):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value
