"""Whether numba's CPU kernels are compiled already: numba compiles each cached kernel once
after an install (about 40 s on a 2-core machine) and keeps it beside its source
(``kernels/__pycache__``, or ``$NUMBA_CACHE_DIR``); this module reads numba's own index of
that cache, so that the command can say so before a first plan instead of seeming to hang.

A kernel counts as compiled when its index holds at least one compiled signature for the
current source (numba's own freshness stamp). Reading the state imports numba and the kernel
modules (no JAX), about 1 s; nothing is compiled.

>>> state = kernel_state()
>>> 0 <= state.compiled <= state.total
True
"""
from __future__ import annotations

import dataclasses
import importlib
import threading
import time

# the kernel modules holding ``@njit(cache=True)`` kernels (tests/test_numba_cache.py checks
# that the list names every one of them)
CACHED_MODULES = ("exact", "geodesic_numba", "gridpath", "minmax_ls", "open_moves", "open_path", "ruin_recreate",
                  "shadow", "som_numba", "tsp", "two_opt", "visibility_numba")
# those a plan compiles (the open-route kernels are the re-plan's; the geodesic's radius-mode
# kernels compile only on maps of many corners, the shadow's whole window only when a plan
# repairs): a default plan on an empty cache leaves every kernel of these compiled (measured on
# a fresh clone), so the first-run line is said once
PLAN_MODULES = tuple(m for m in CACHED_MODULES
                     if not m.startswith("open_") and m not in ("geodesic_numba", "shadow"))
FIRST_RUN_NOTE = ("compiling the CPU kernels once after install (numba), about 40 s on 2 cores; "
                  "later runs start at once")


@dataclasses.dataclass(frozen=True)
class KernelState:
    """How many of the cached numba kernels have a compiled signature on disk."""

    compiled: int
    total: int

    @property
    def complete(self) -> bool:
        return self.compiled == self.total

    def describe(self) -> str:
        """One phrase for ``--version`` and ``info``."""
        if self.complete:
            return f"CPU kernels compiled ({self.total} numba kernels cached)"
        return (f"CPU kernels not yet compiled ({self.compiled} of {self.total} numba kernels cached; "
                "the first plan compiles them, about 40 s)")


def cached_kernels(modules=CACHED_MODULES) -> list:
    """Every numba dispatcher with an on-disk cache in the kernel ``modules`` (one per function),
    but those inlined into their callers (``inline="always"``: compiled inside them, never alone)."""
    from numba.core.registry import CPUDispatcher

    kernels = []
    for name in modules:
        module = importlib.import_module(f"gridplan.kernels.{name}")
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher) and value._cache.__class__.__name__ != "NullCache" \
                    and value.__module__ == module.__name__ and value.targetoptions.get("inline") != "always":
                kernels.append(value)
    return kernels


def kernel_state(modules=CACHED_MODULES) -> KernelState:
    """The compiled / total count of the cached numba kernels of ``modules`` (reads numba's
    cache index); ``PLAN_MODULES``: those a plan needs."""
    kernels = cached_kernels(modules)
    compiled = sum(1 for k in kernels if _has_compiled_signature(k))
    return KernelState(compiled, len(kernels))


_compiling = {"active": 0, "since": 0.0, "seconds": 0.0, "listening": False}
_compile_lock = threading.Lock()


def compile_seconds() -> float:
    """Wall seconds this process has spent compiling (or loading from the cache) numba kernels
    since the first call, any thread; overlapping compilations count once. Like JAX's
    (``gridplan.compile_cache.compile_seconds``), a time budget leaves them out."""
    with _compile_lock:
        if not _compiling["listening"]:
            from numba.core import event

            event.register("numba:compile", type("CompileClock", (event.Listener,), {
                "on_start": lambda self, ev: _compile_event(True), "on_end": lambda self, ev: _compile_event(False)})())
            _compiling["listening"] = True
        running = time.perf_counter() - _compiling["since"] if _compiling["active"] else 0.0
        return _compiling["seconds"] + running


def _compile_event(start: bool) -> None:
    """numba's ``numba:compile`` events (nested for callees, any thread) as one wall clock."""
    with _compile_lock:
        if start:
            if _compiling["active"] == 0:
                _compiling["since"] = time.perf_counter()
            _compiling["active"] += 1
        elif _compiling["active"]:
            _compiling["active"] -= 1
            if _compiling["active"] == 0:
                _compiling["seconds"] += time.perf_counter() - _compiling["since"]


def _has_compiled_signature(dispatcher) -> bool:
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:        # an unreadable or foreign index: numba recompiles, so count it as not compiled
        return False
