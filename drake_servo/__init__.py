"""drake_servo: vision-based control of parallel robots on Drake's systems framework.

The packages are layers: a module imports from its own layer and the layers below it only. The
order is declared once, in the layers contract of pyproject.toml (``[tool.importlinter]``, checked
by ``lint-imports``); from the top (``a | b``: independent of each other):

- ``cli``: the ``drake-servo`` command.
- ``visualization``: offline replays of a run, Meshcat animations in one HTML file.
- ``analysis``: simulation summaries, linearization, Monte Carlo studies, identification, figures.
- ``diagrams``: scenarios and the builders that wire the blocks.
- ``systems``: Drake ``LeafSystem`` blocks of the servo loop and the sinks that draw a run.
- ``rendering | dynamics``: scene geometry for Drake's renderer | the dynamic plant
  (MultibodyPlant).
- ``features``: visual features, their errors and interaction matrices, their image
  measurement, the control laws' registry.
- ``robots``: robot descriptions (typed YAML), kinematic models and camera models.
- ``math | progress | validation``: scalar-generic geometry (float and AutoDiffXd), no Drake
  systems | a progress line for long runs | the one number check of options and files.
- ``errors``: the exceptions for bad input (exit status 2 on the command line).
"""

__version__ = "0.1.0"
