"""JAX's persistent compilation cache, so that a second process reuses compiled kernels.

The command line and sweep workers turn it on; library users may call it themselves. The
folder is ``$GRIDPLAN_CACHE_DIR``, else ``$XDG_CACHE_HOME/gridplan/jax``, else
``~/.cache/gridplan/jax``; ``GRIDPLAN_CACHE_DIR=off`` leaves the cache off.

>>> enable_compilation_cache("off") is None
True
"""
from __future__ import annotations

import os
from pathlib import Path

import jax


def default_cache_dir() -> str:
    explicit = os.environ.get("GRIDPLAN_CACHE_DIR")
    if explicit:
        return explicit
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(base) / "gridplan" / "jax")


def enable_compilation_cache(path: str | None = None) -> Path | None:
    """Keep compiled kernels on disk (kernels that took over half a second to compile)."""
    path = path or default_cache_dir()
    if path == "off":
        return None
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    return Path(path)
