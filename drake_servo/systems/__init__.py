"""Drake ``LeafSystem`` blocks of the servo loop: plant, camera, extraction, controller, IK, and
the sinks that draw a run (Meshcat view, camera frame recorder).

Every block of the analytic loop is a ``TemplateSystem`` instantiated for float and AutoDiffXd,
so that ``Linearize`` runs on the real closed loop. Scalar lists exclude ``Expression`` on
purpose (docs/conventions.md §Scalar types).
"""

import functools
import gc
import sys
import weakref
from collections.abc import Callable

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


def unowned(method: Callable) -> Callable:
    """``method``, a bound method of a system, called through a weak reference to its system:
    for the callbacks that pydrake keeps in C++ without telling Python's garbage collector (on
    drake 1.58: an abstract output port's calc and a cache entry's). Given the bound method
    itself, such a callback holds its system, and with it the whole diagram, alive for ever
    (600 kB per Monte Carlo sample). Vector output ports and events need not (pydrake breaks
    their cycle); on drake 1.51 every callback holds its system, which this does not undo."""
    weak = weakref.WeakMethod(method)
    return lambda *arguments: weak()(*arguments)


@functools.cache
def pydrake_frees_systems() -> bool:
    """Whether this pydrake frees a Python system whose vector output port calls one of its
    methods once nothing refers to it (drake 1.58: yes; 1.51: no, it keeps every Python system
    and its diagram). Where it does, the project's blocks are freed too (:func:`unowned`,
    :class:`CachedValue`; tests/test_memory.py), and a worker need not be replaced to bound
    its memory (analysis.montecarlo.run_study)."""
    from pydrake.systems.framework import LeafSystem

    class Probe(LeafSystem):
        def __init__(self) -> None:
            super().__init__()
            self.DeclareVectorOutputPort("y", 1, self._calc)

        def _calc(self, context, output) -> None:
            output.SetAtIndex(0, 0.0)

    probe = weakref.ref(Probe())
    gc.collect()
    return probe() is None


class CachedValue:
    """A cache entry of a system (:func:`declare_cached_value`), held by its index: a stored
    ``CacheEntry`` keeps its system alive on drake 1.58, like the callbacks of :func:`unowned`."""

    def __init__(self, system, entry: CacheEntry) -> None:
        self._system = system
        self._index = entry.cache_index()
        self._ticket = entry.ticket()

    def ticket(self):
        """The entry's dependency ticket, for the prerequisites of what reads it."""
        return self._ticket

    def Eval(self, context):  # pydrake's name, as CacheEntry.Eval
        """The value at ``context`` (recomputed only when a prerequisite changed)."""
        return self._system.get_cache_entry(self._index).Eval(context)


def declare_cached_value(system, description: str, compute: Callable, prerequisites) -> CachedValue:
    """A cache entry of ``system`` holding ``compute(context)`` (any Python object; ``compute``
    a bound method of ``system``), recomputed only when a prerequisite changes: for what several
    output ports of a block need."""
    calc = unowned(compute)
    entry = system.DeclareCacheEntry(
        description,
        ValueProducer(
            allocate=lambda: Value[object](),
            calc=lambda context, value: value.set_value(calc(context)),
        ),
        prerequisites_of_calc=prerequisites,
    )
    return CachedValue(system, entry)
