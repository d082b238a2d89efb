"""Drake ``LeafSystem`` blocks of the servo loop: plant, camera, extraction, controller, IK.

Every block of the analytic loop is a ``TemplateSystem`` instantiated for float and AutoDiffXd,
so that ``Linearize`` runs on the real closed loop. Scalar lists exclude ``Expression`` on
purpose (docs/conventions.md §Scalar types).
"""

import sys

from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import Value
from pydrake.systems.framework import CacheEntry, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

SCALARS = [float, AutoDiffXd]


def template_system(name: str, module: str):
    """``TemplateSystem.define(name)`` over SCALARS, in the module named ``module`` (the caller's
    ``__name__``): named, pydrake does not look the module up through ``inspect.stack()``,
    which costs tens of milliseconds a block at start-up."""
    return TemplateSystem.define(name, T_list=SCALARS, scope=sys.modules[module])


def sample_axes(samples: int | None) -> tuple[int, ...]:
    """The leading axes of a block's values: () for one loop, (samples,) for a batch of loops
    (diagrams.scenario.stacked_setup)."""
    return () if samples is None else (samples,)


def declare_cached_value(system, description: str, compute, prerequisites) -> CacheEntry:
    """A cache entry of ``system`` holding ``compute(context)`` (any Python object), recomputed
    only when a prerequisite changes: for what several output ports of a block need."""
    return system.DeclareCacheEntry(
        description,
        ValueProducer(
            allocate=lambda: Value[object](),
            calc=lambda context, value: value.set_value(compute(context)),
        ),
        prerequisites_of_calc=prerequisites,
    )
