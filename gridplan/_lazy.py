"""Names of a package that load on first use (``module.__getattr__``, PEP 562), so that
importing the package does not import JAX.

>>> import gridplan.routing
>>> "solve_minmax" in dir(gridplan.routing)
True
"""
from __future__ import annotations

import importlib
import sys


def lazy_exports(package: str, exports: dict[str, str], also=()):
    """``(__getattr__, __dir__)`` for ``package``: each name of ``exports`` is read from the
    module it maps to on first use, then kept in the package; ``also``: more names for dir()."""
    namespace = vars(sys.modules[package])

    def __getattr__(name):
        if name in exports:
            value = getattr(importlib.import_module(exports[name]), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(namespace) | set(exports) | set(also))

    return __getattr__, __dir__
