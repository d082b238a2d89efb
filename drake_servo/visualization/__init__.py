"""Meshcat views of a servo run: the robot drawn live in Drake's Meshcat, or as an offline replay.

Float-only by nature, like the rendering package (docs/conventions.md §Float-only code): drawing
is not part of the analytic loop that ``Linearize`` differentiates.
"""
