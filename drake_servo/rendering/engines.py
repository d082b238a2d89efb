"""Drake's render engines the rendered camera can use, what each needs, and the automatic choice
(no Drake import: the scenario checks its options with it before anything is built)."""

from __future__ import annotations

import os
import re
from pathlib import Path

# "auto" (GL where an X display is available, else VTK), RenderEngineVtk (no display needed) and
# RenderEngineGl (faster; needs an X display).
RENDER_ENGINES = ("auto", "vtk", "gl")
# A local X display (":N" or ":N.S") and its server's socket.
_LOCAL_DISPLAY = re.compile(r"^(?:unix)?:(\d+)(?:\.\d+)?$")
X_SOCKETS = Path("/tmp/.X11-unix")


def display_available() -> bool:
    """DISPLAY is set and, for a local display, its X server's socket exists (a remote one is
    taken on trust)."""
    display = os.environ.get("DISPLAY", "")
    if not display:
        return False
    local = _LOCAL_DISPLAY.match(display)
    return local is None or (X_SOCKETS / f"X{local.group(1)}").exists()


def check_render_engine(renderer: str) -> None:
    """Refuse an unknown engine, and GL without an X display (ValueError, one line each)."""
    if renderer not in RENDER_ENGINES:
        raise ValueError(f"unknown renderer {renderer!r}; available: {', '.join(RENDER_ENGINES)}")
    if renderer == "gl" and not display_available():
        raise ValueError(
            "renderer gl needs an X display and DISPLAY does not name a running one (on a "
            "headless machine: Xvfb :99 & export DISPLAY=:99), or use the vtk renderer"
        )


def resolve_render_engine(renderer: str) -> str:
    """The engine ``renderer`` names ("vtk" or "gl"; "auto": GL where an X display is available,
    VTK otherwise), checked (:func:`check_render_engine`)."""
    check_render_engine(renderer)
    if renderer == "auto":
        return "gl" if display_available() else "vtk"
    return renderer
