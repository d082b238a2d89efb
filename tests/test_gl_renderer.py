"""RenderEngineGl (issue 17), the faster of Drake's two render engines, which needs an X display:
under Xvfb (Debian's xvfb; skipped where it is not installed) the rendered camera's tests of the
pixel convention, the extraction accuracy over 100 poses, the LimbExtractor's tracking and the
target's supersampled window, and the multisampled images, extraction and loop
(tests/test_multisampling.py) pass with it, and its image of the Gough-Stewart at the goal is
VTK's (mean difference < 1/255). With a display, VTK renders through it and both engines live in
one process, VTK's first (drake_servo.systems.rendered_camera), and "auto" takes GL."""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
XVFB = shutil.which("Xvfb")

# Renders the Gough-Stewart at its goal with the engine argv[1] into the file argv[2] (.npy).
RENDER_GOAL = """
import sys
import numpy as np
from drake_servo.diagrams.scenario import Scenario, resolve
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.rendered_camera import build_rendered_camera
setup = resolve(Scenario())
diagram = build_rendered_camera(setup.model, setup.camera, supersampling=2, renderer=sys.argv[1])
context = diagram.CreateDefaultContext()
diagram.GetInputPort("platform_pose").FixValue(context, setup.goal)
np.save(sys.argv[2], grey_image(diagram.GetOutputPort("color_image").Eval(context)))
"""

# Renders the Gough-Stewart at its goal with VTK, GL and "auto" in one process: the mean
# difference to VTK's image of each, and the engine "auto" took.
RENDER_ALL_IN_ONE = """
import numpy as np
from drake_servo.diagrams.scenario import Scenario, resolve
from drake_servo.rendering.engines import resolve_render_engine
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.rendered_camera import build_rendered_camera
setup = resolve(Scenario())
images = []
for renderer in ("vtk", "gl", "auto"):
    diagram = build_rendered_camera(setup.model, setup.camera, renderer=renderer)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("platform_pose").FixValue(context, setup.goal)
    images.append(grey_image(diagram.GetOutputPort("color_image").Eval(context)).astype(float))
print(resolve_render_engine("auto"), *(np.abs(image - images[0]).mean() for image in images[1:]))
"""


@pytest.fixture(scope="module")
def display():
    """An Xvfb server of its own for the module: its DISPLAY. Xvfb picks a free display number
    itself and writes it to a pipe once it accepts connections (``-displayfd``), so two test
    processes (-n 2) never race for one."""
    read, write = os.pipe()
    server = subprocess.Popen(
        [XVFB, "-displayfd", str(write), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    try:
        ready, _, _ = select.select([read], [], [], 10.0)
        number = os.read(read, 64).decode().strip() if ready else ""
        assert number.isdigit(), "Xvfb did not start"
        yield f":{number}"
    finally:
        os.close(read)
        server.terminate()
        server.wait(timeout=10)


pytestmark = pytest.mark.skipif(XVFB is None, reason="Xvfb is not installed (Debian's xvfb)")


def test_the_rendered_camera_tests_pass_with_the_gl_engine(display):
    environment = {**os.environ, "DISPLAY": display, "DRAKE_SERVO_TEST_RENDERER": "gl"}
    chosen = (
        "principal_point or accuracy_100 or extractor_tracks or whole_image_supersampled_there "
        "or multisampl"
    )
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-k",
            chosen,
            str(HERE / "test_rendered_extraction.py"),
            str(HERE / "test_supersampling_region.py"),
            str(HERE / "test_multisampling.py"),
        ],
        env=environment,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert " passed" in result.stdout and "skipped" not in result.stdout.splitlines()[-1]


def test_the_gl_image_is_the_vtk_image(display, tmp_path):
    images = {}
    for renderer in ("vtk", "gl"):
        environment = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
        if renderer == "gl":
            environment["DISPLAY"] = display
        path = tmp_path / f"{renderer}.npy"
        subprocess.run(
            [sys.executable, "-c", RENDER_GOAL, renderer, str(path)],
            env=environment,
            check=True,
            capture_output=True,
        )
        images[renderer] = np.load(path).astype(float)
    difference = np.abs(images["gl"] - images["vtk"])
    print(f"GL against VTK: mean {difference.mean():.3f}/255, max {difference.max():.0f}/255")
    assert difference.mean() < 1.0
    assert np.mean(difference > 32) < 0.01


def test_vtk_and_gl_render_in_one_process_where_there_is_a_display(display):
    result = subprocess.run(
        [sys.executable, "-c", RENDER_ALL_IN_ONE],
        env={**os.environ, "DISPLAY": display},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    auto, gl_difference, auto_difference = result.stdout.split()[-3:]
    assert auto == "gl"
    assert float(gl_difference) < 1.0 and float(auto_difference) < 1.0
