"""Offline replays of a servo run: the logged poses as a Meshcat animation in one HTML file.

:func:`write_replay` turns the pose log of a run (``drake_servo.analysis.simulation.simulate``)
into a Meshcat animation of the :class:`~drake_servo.systems.meshcat_view.ServoScene`, one
frame per 1/fps s, and writes Meshcat's ``StaticHtml``: the viewer's JavaScript, the scene and the
animation inline (``data:`` URIs), so the file opens offline. :func:`record_replay` simulates and
writes in one go. Frames are written into the recording with explicit frame numbers, so no second
simulation is needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from drake_servo.analysis.simulation import SimulationResult, simulate
from drake_servo.diagrams.scenario import ServoSetup
from drake_servo.systems.meshcat_view import (
    DEFAULT_FRAMES_PER_SECOND,
    DEFAULT_PREFIX,
    ServoScene,
    local_meshcat,
)


def resample(times: np.ndarray, values: np.ndarray, frames_per_second: float):
    """Frame times 0, 1/fps, ... up to the last logged time (the last frame at that time) and the
    values linearly interpolated there: ((k,), (k, size))."""
    keep = np.r_[np.diff(times) > 0.0, True]  # integrator logs can repeat a time
    times, values = times[keep], values[keep]
    count = int(np.ceil((times[-1] - times[0]) * frames_per_second - 1e-9)) + 1
    frame_times = np.minimum(times[0] + np.arange(count) / frames_per_second, times[-1])
    columns = [np.interp(frame_times, times, values[:, j]) for j in range(values.shape[1])]
    return frame_times, np.column_stack(columns)


def write_replay(
    result: SimulationResult,
    path: str | Path,
    frames_per_second: float = DEFAULT_FRAMES_PER_SECOND,
    meshcat: Meshcat | None = None,
    prefix: str = DEFAULT_PREFIX,
    autoplay: bool = True,
) -> Path:
    """Write the run's logged poses as a self-contained HTML Meshcat replay; returns the path.

    The animation has one frame per 1/fps s of simulated time (poses interpolated between the
    integrator's steps) and plays once on opening (``autoplay``; else from Meshcat's "Open
    Controls" panel); the scene shows the start pose before it. A given ``meshcat`` loses what
    it had under ``prefix`` and its recording; by default a private one, served on localhost,
    is used and dropped.
    """
    setup = result.setup
    meshcat = meshcat or local_meshcat(announce=False)
    meshcat.Delete(f"/{prefix.strip('/')}")
    meshcat.DeleteRecording()
    scene = ServoScene(setup.model, setup.camera, setup.goal, meshcat, prefix)
    log = result.logs["pose_log"]
    _, poses = resample(log.times, log.values, frames_per_second)
    meshcat.StartRecording(frames_per_second, set_visualizations_while_recording=False)
    animation = meshcat.get_mutable_recording()
    for frame, x in enumerate(poses):
        scene.record(animation, frame, x)
    meshcat.StopRecording()
    animation.set_autoplay(autoplay)
    scene.draw(poses[0])
    meshcat.PublishRecording()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path


def record_replay(
    setup: ServoSetup,
    path: str | Path,
    frames_per_second: float = DEFAULT_FRAMES_PER_SECOND,
    meshcat: Meshcat | None = None,
) -> SimulationResult:
    """Simulate ``setup`` (``simulate``) and write its replay to ``path`` (:func:`write_replay`);
    returns the run's result."""
    result = simulate(setup)
    write_replay(result, path, frames_per_second, meshcat)
    return result
