"""Rendered images of the robots: scene geometry for Drake's SceneGraph and RenderEngineVtk.

Float-only by nature (docs/conventions.md §Float-only code): the analytic camera stays the
differentiable stand-in.
"""
