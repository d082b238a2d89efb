"""Offline replays of a servo run: its logged poses as a Meshcat animation in one HTML file (the
live view is the systems.meshcat_view block).

Float-only by nature, like the rendering package (docs/conventions.md §Float-only code): drawing
is not part of the analytic loop that ``Linearize`` differentiates.
"""
