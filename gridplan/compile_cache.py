"""JAX's persistent compilation cache, so that a second process reuses compiled kernels, and a
clock of the seconds spent compiling.

The cache is on by default, for the command line and for library users alike: the first plan
of a process (``gridplan.plan``) and the first import of the visibility kernels turn it on
(``enable_default``). The folder is ``$GRIDPLAN_CACHE_DIR``, else
``$XDG_CACHE_HOME/gridplan/jax``, else ``~/.cache/gridplan/jax``. Turn it off with
``GRIDPLAN_COMPILE_CACHE=0`` (or ``GRIDPLAN_CACHE_DIR=off``) in the environment, or
``disable_compilation_cache()`` before the first plan. A cache folder set in JAX's own config
(``jax_compilation_cache_dir``) is left as it is.

This module imports JAX only inside its functions (the command's start-up does not need it).

>>> enable_compilation_cache("off") is None
True
"""
from __future__ import annotations

import os
import sys
import threading
from pathlib import Path

_OFF_WORDS = ("0", "off", "false", "no")
MIN_COMPILE_S = 0.1   # 0.5 left the small jitted ops (concatenate, slices) to compile in every process
_state = {"default_done": False, "disabled": False}
_lock = threading.Lock()

# jax.monitoring duration events that together make a compilation: tracing to a jaxpr, lowering
# to MLIR, and the backend compile (or the read of the persistent cache, timed inside it)
COMPILE_EVENTS = ("/jax/core/compile/jaxpr_trace_duration",
                  "/jax/core/compile/jaxpr_to_mlir_module_duration",
                  "/jax/core/compile/backend_compile_duration")
_clock = {"seconds": 0.0, "listening": False}
_clock_lock = threading.Lock()


def default_cache_dir() -> str:
    explicit = os.environ.get("GRIDPLAN_CACHE_DIR")
    if explicit:
        return explicit
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(base) / "gridplan" / "jax")


def cache_wanted() -> bool:
    """False when the environment turns the cache off (``GRIDPLAN_COMPILE_CACHE=0`` or
    ``GRIDPLAN_CACHE_DIR=off``) or ``disable_compilation_cache`` was called."""
    if _state["disabled"]:
        return False
    if os.environ.get("GRIDPLAN_COMPILE_CACHE", "").strip().lower() in _OFF_WORDS:
        return False
    return os.environ.get("GRIDPLAN_CACHE_DIR") != "off"


def enable_compilation_cache(path: str | None = None) -> Path | None:
    """Keep compiled kernels on disk (those that took over ``MIN_COMPILE_S`` to compile) in
    ``path`` (default ``default_cache_dir()``, unless ``cache_wanted()`` says no); ``"off"``
    leaves the cache off. Returns the folder."""
    if path is None and not cache_wanted():
        return None
    path = path or default_cache_dir()
    if path == "off":
        return None
    import jax

    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_S)
    return Path(path)


def enable_default() -> Path | None:
    """Turn the cache on once per process unless the environment, ``disable_compilation_cache``
    or the user's own JAX config says otherwise; returns the folder in use (None: off)."""
    with _lock:
        if _state["default_done"]:
            return _current_dir()
        _state["default_done"] = True
        if not cache_wanted():
            return None
        import jax

        if jax.config.jax_compilation_cache_dir:  # the user's own choice
            return Path(jax.config.jax_compilation_cache_dir)
        return enable_compilation_cache()


def disable_compilation_cache() -> None:
    """No persistent cache in this process from now on (call it before the first plan: a
    kernel compiled already may have been written)."""
    with _lock:
        _state["disabled"] = True
        _state["default_done"] = True
        if "jax" in sys.modules:
            import jax

            jax.config.update("jax_compilation_cache_dir", None)


def _current_dir() -> Path | None:
    if "jax" not in sys.modules or _state["disabled"]:
        return None
    import jax

    value = jax.config.jax_compilation_cache_dir
    return Path(value) if value else None


def _on_duration(event: str, duration_secs: float, **kwargs) -> None:
    if event in COMPILE_EVENTS:
        with _clock_lock:
            _clock["seconds"] += duration_secs


def compile_seconds() -> float:
    """Seconds this process has spent compiling JAX kernels since the clock started (its first
    call starts it, and returns 0); every thread's compilations count."""
    with _clock_lock:
        if not _clock["listening"]:
            import jax.monitoring

            jax.monitoring.register_event_duration_secs_listener(_on_duration)
            _clock["listening"] = True
        return _clock["seconds"]
