"""Placement methods by name: each is a small object with a params type and a ``run``.

The built-in methods (``bp``, ``rds``) register themselves when their module is imported;
``get_method`` imports them on first use, and ``check_method_name`` knows their names without
importing them (their modules import JAX), so that reading a config stays light.

>>> from gridplan.placement import METHODS
>>> sorted(METHODS)
['bp', 'rds']
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Protocol

import numpy as np

from gridplan.errors import ParamError

if TYPE_CHECKING:
    from gridplan.placement._state import CoverState

BUILT_IN = {"bp": "gridplan.placement.bp", "rds": "gridplan.placement.rds"}


class PlacementMethod(Protocol):
    """A strategy that places guards until the kernel says every target is covered.

    ``run`` adds guards to ``state`` (``state.add_guard``; targets it gives up on go to
    ``state.drop``) and returns seconds per phase. The exact certificate and the repair come
    after it, in ``place``. ``params_type`` must have a ``k`` field: RDS candidates per step,
    also used by the repair.
    """

    name: str
    params_type: type

    def run(self, state: CoverState, params, rng: np.random.Generator) -> dict[str, float]: ...


METHODS: dict[str, PlacementMethod] = {}


def register(method: PlacementMethod) -> PlacementMethod:
    """Add ``method`` to the registry under ``method.name``."""
    METHODS[method.name] = method
    return method


def load_built_ins() -> dict[str, PlacementMethod]:
    """Import (and so register) the built-in methods; returns the registry."""
    for module in BUILT_IN.values():
        importlib.import_module(module)
    return METHODS


def check_method_name(name) -> str:
    """``name`` if it names a registered or built-in method (imports nothing); ParamError
    listing the known ones otherwise."""
    known = set(METHODS) | set(BUILT_IN)
    if not isinstance(name, str) or name not in known:
        raise ParamError(f"unknown placement method {name!r}; known: {', '.join(sorted(known))}")
    return name


def get_method(name) -> PlacementMethod:
    """The registered method called ``name``; ParamError listing the known ones otherwise."""
    check_method_name(name)
    if name not in METHODS:
        load_built_ins()
    return METHODS[name]
