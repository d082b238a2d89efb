"""Drake's render engines the rendered camera can use, and what each needs (no Drake import:
the scenario checks its options with it before anything is built)."""

from __future__ import annotations

import os

# RenderEngineVtk (no display needed) and RenderEngineGl (faster; needs an X display).
RENDER_ENGINES = ("vtk", "gl")


def check_render_engine(renderer: str) -> None:
    """Refuse an unknown engine, and GL without an X display (ValueError, one line each)."""
    if renderer not in RENDER_ENGINES:
        raise ValueError(f"unknown renderer {renderer!r}; available: {', '.join(RENDER_ENGINES)}")
    if renderer == "gl" and not os.environ.get("DISPLAY"):
        raise ValueError(
            "renderer gl needs an X display and DISPLAY is not set (on a headless machine: "
            "Xvfb :99 & export DISPLAY=:99), or use the vtk renderer"
        )
