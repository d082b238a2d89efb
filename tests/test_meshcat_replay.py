"""Meshcat replays of servo runs: self-contained HTML files whose animation follows the logged
poses, for every shipped robot; the view system records one frame per publish; the replay draws
a non-blank WebGL scene in a real headless browser (Debian's chromium) with no network."""

from __future__ import annotations

import base64
import json
import os
import re
import select
import subprocess
import tempfile
import time
from pathlib import Path

import msgpack  # comes with dask[distributed] (the test extra)
import numpy as np
import pytest
from PIL import Image  # comes with matplotlib
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_servo.diagrams.scenario import RunConfig, Scenario, resolve
from drake_servo.diagrams.servo import add_meshcat_view
from drake_servo.robots.description import available_robots
from drake_servo.systems.meshcat_view import DEFAULT_FRAMES_PER_SECOND, local_meshcat, rod_pose
from drake_servo.visualization.replay import record_replay, write_replay

DURATION_S = 1.0
FRAMES = int(np.ceil(DURATION_S * DEFAULT_FRAMES_PER_SECOND)) + 1
CHROMIUM = Path("/usr/bin/chromium")
INSTALL_CHROMIUM = "apt-get update && apt-get install -y chromium"


@pytest.fixture(scope="module")
def meshcat():
    return local_meshcat()


@pytest.fixture(scope="module")
def replays(tmp_path_factory, meshcat):
    """robot → (replay path, simulation result) of a DURATION_S limb-servo run."""
    folder = tmp_path_factory.mktemp("replays")
    runs = {}
    for robot in available_robots(variants=True):
        scenario = Scenario(robot=robot, run=RunConfig(duration=DURATION_S))
        path = folder / f"{robot}.html"
        runs[robot] = (path, record_replay(resolve(scenario), path, meshcat=meshcat))
    return runs


def embedded_commands(html: str) -> list[dict]:
    """The Meshcat commands a StaticHtml file carries (msgpack in base64 ``data:`` URIs)."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [msgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def animation_tracks(html: str) -> dict[tuple[str, str], list[dict]]:
    """(path, track name) → keyframes of the file's animation."""
    animations = [c for c in embedded_commands(html) if c.get("type") == "set_animation"]
    assert len(animations) == 1, "expected exactly one recorded animation"
    return {
        (a["path"], track["name"]): track["keys"]
        for a in animations[0]["animations"]
        for track in a["clip"]["tracks"]
    }


@pytest.mark.parametrize("robot", available_robots(variants=True))
def test_replay_is_a_self_contained_animation_of_the_run(robot, replays):
    path, result = replays[robot]
    assert result.summary["failure"] is None
    html = path.read_text(encoding="utf-8")
    assert path.stat().st_size > 100_000
    # Nothing fetched from the network: every src/href of a tag is inline (data:) or absent.
    for tag in re.findall(r"<(?:script|link|img|iframe|source)\b[^>]*>", html, re.IGNORECASE):
        for url in re.findall(r"\b(?:src|href)\s*=\s*[\"']?([^\"'\s>]+)", tag, re.IGNORECASE):
            assert url.startswith("data:"), f"external resource {url!r} in {tag!r}"
    inline = re.findall(r"<script[^>]*>(.*?)</script>", html, re.DOTALL)
    assert max(len(code) for code in inline) > 1_000_000, "the meshcat viewer is not inline"
    assert "handle_command_bytearray" in html
    assert "MeshCat" in html

    tracks = animation_tracks(html)
    model, pose_log = result.setup.model, result.logs["pose_log"]
    final_legs = model.legs(pose_log.values[-1])
    for i in range(model.leg_count):
        keys = tracks[(f"/servo/legs/{i}", ".position")]
        assert [k["time"] for k in keys] == list(range(FRAMES))
        assert len(tracks[(f"/servo/legs/{i}", ".quaternion")]) == FRAMES
        # The last frame is the last logged pose: the leg's middle, and its length when it changes.
        X, length = rod_pose(final_legs.p_FA1[i], final_legs.p_FA2[i])
        np.testing.assert_allclose(keys[-1]["value"], X.translation(), atol=1e-9)
        scale = tracks.get((f"/servo/legs/{i}/unit", ".scale"))
        if model.actuator_kind == "leg_length":
            np.testing.assert_allclose(scale[-1]["value"], [1.0, 1.0, length], atol=1e-9)
        else:
            assert scale is None  # fixed-length legs are scaled once, outside the animation
    assert len(tracks[("/servo/target", ".position")]) == FRAMES
    start = tracks[("/servo/target", ".position")][0]["value"]
    np.testing.assert_allclose(start, model.target_pose(result.setup.start)[1], atol=1e-9)


def test_view_system_records_one_frame_per_publish(replays):
    """MeshcatServoView in a diagram, fed the logged poses: frames 0, 1, ..., none overwritten."""
    _, result = replays["gough-stewart"]
    log = result.logs["pose_log"]
    keep = np.r_[np.diff(log.times) > 0.0, True]
    trajectory = PiecewisePolynomial.FirstOrderHold(log.times[keep], log.values[keep].T)
    meshcat = local_meshcat()
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(trajectory))
    add_meshcat_view(builder, source.get_output_port(), result.setup, meshcat)
    simulator = Simulator(builder.Build())
    meshcat.StartRecording(DEFAULT_FRAMES_PER_SECOND, set_visualizations_while_recording=False)
    simulator.AdvanceTo(DURATION_S)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    keys = animation_tracks(meshcat.StaticHtml())[("/servo/legs/0", ".position")]
    assert [k["time"] for k in keys] == list(range(FRAMES))
    legs = result.setup.model.legs(trajectory.value(DURATION_S).ravel())
    X, _ = rod_pose(legs.p_FA1[0], legs.p_FA2[0])
    np.testing.assert_allclose(keys[-1]["value"], X.translation(), atol=1e-9)


# Flags of a headless chromium that renders WebGL in software (SwiftShader: no GPU here) and
# cannot reach the network (every host name fails to resolve; no background services).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--window-size=800,600",
)

# Resolves once Meshcat has loaded the replay's animation and is not playing it (never started,
# or played to its end), and two more frames have been drawn.
SCENE_SETTLED_JS = """new Promise((resolve) => {
  const settled = () => typeof viewer !== "undefined" && viewer.animator.duration > 0
    && !viewer.animator.playing;
  const poll = () => settled()
    ? requestAnimationFrame(() => requestAnimationFrame(() => resolve(true)))
    : setTimeout(poll, 50);
  poll();
})"""


class DevToolsPipe:
    """A headless chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe:
    it reads JSON commands on its fd 3 and answers on its fd 4, messages ending with NUL).

    ``--screenshot`` with ``--virtual-time-budget`` hung in about one run out of seven here; this
    waits for the scene itself instead of for a time budget."""

    def __init__(self, timeout_s: float = 30.0) -> None:
        self._profile = tempfile.TemporaryDirectory()
        command = [str(CHROMIUM), *CHROMIUM_FLAGS, f"--user-data-dir={self._profile.name}"]
        command += ["--remote-debugging-pipe", "about:blank"]
        self._process = subprocess.Popen(
            ["/bin/sh", "-c", 'exec "$@" 3<&0 4>&1 </dev/null >/dev/null', "sh", *command],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )
        self._timeout_s = timeout_s
        self._buffer = b""
        self._next_id = 0
        self._events: list[dict] = []
        page = next(t for t in self.call("Target.getTargets")["targetInfos"] if t["type"] == "page")
        attached = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)
        self._session = attached["sessionId"]

    def _message(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            ready, _, _ = select.select([self._process.stdout], [], [], max(remaining, 0.0))
            if not ready:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self._process.stdout.fileno(), 1 << 20)
            if not chunk:
                raise RuntimeError(f"chromium exited (code {self._process.poll()})")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, session: bool = False, **params) -> dict:
        """Send one command (to the attached page when ``session``) and return its result."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        self._process.stdin.write(json.dumps(message).encode() + b"\0")
        self._process.stdin.flush()
        deadline = time.monotonic() + self._timeout_s
        while True:
            answer = self._message(deadline)
            if answer.get("id") == self._next_id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]
            self._events.append(answer)

    def _wait_for_event(self, method: str) -> None:
        deadline = time.monotonic() + self._timeout_s
        while not any(e.get("method") == method for e in self._events):
            self._events.append(self._message(deadline))

    def screenshot(self, html: Path, png: Path) -> np.ndarray:
        """Open ``html``, wait until its Meshcat scene has settled, and return its RGB pixels."""
        self._events.clear()
        self.call("Page.enable", session=True)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            session=True,
            width=800,
            height=600,
            deviceScaleFactor=1,
            mobile=False,
        )
        self.call("Page.navigate", session=True, url=html.resolve().as_uri())
        self._wait_for_event("Page.loadEventFired")
        self.call("Runtime.evaluate", session=True, expression=SCENE_SETTLED_JS, awaitPromise=True)
        shot = self.call("Page.captureScreenshot", session=True, format="png")
        png.write_bytes(base64.b64decode(shot["data"]))
        return np.asarray(Image.open(png).convert("RGB"), dtype=float)

    def close(self) -> None:
        try:
            self.call("Browser.close")
            self._process.wait(timeout=10)
        except (OSError, RuntimeError, TimeoutError, subprocess.TimeoutExpired):
            self._process.kill()
            self._process.wait()
        self._profile.cleanup()


def test_replay_draws_in_headless_chromium(replays, tmp_path):
    if not CHROMIUM.is_file():
        pytest.fail(f"{CHROMIUM} is missing: install Debian's chromium with `{INSTALL_CHROMIUM}`")
    path, result = replays["gough-stewart"]
    still = write_replay(result, tmp_path / "still.html", meshcat=local_meshcat(), autoplay=False)
    browser = DevToolsPipe()
    try:
        start = browser.screenshot(still, tmp_path / "start.png")  # the start pose, unplayed
        end = browser.screenshot(path, tmp_path / "end.png")  # played to its end (1 s)
    finally:
        browser.close()
    for pixels in (start, end):
        # A page without WebGL is uniformly white (std 0); an empty Meshcat scene is grey (0.05 %
        # of saturated pixels, its axes); the robot's coloured legs and frustum give ~1.6 %.
        assert pixels.std() > 5.0, "blank screenshot: no WebGL canvas drawn"
        saturated = np.mean(pixels.max(axis=2) - pixels.min(axis=2) > 60.0)
        assert saturated > 0.005, f"the robot is not drawn ({saturated:.2%} coloured pixels)"
    # The animation plays: the robot drawn at the end of the run is not the one at its start.
    assert np.mean(np.abs(end - start)) > 0.2
