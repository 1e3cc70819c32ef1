"""Placement methods by name: each is a small object with a params type and a ``run``.

>>> import gridplan.placement
>>> sorted(METHODS)
['bp', 'rds']
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

from gridplan.errors import ParamError
from gridplan.placement._state import CoverState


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


def get_method(name) -> PlacementMethod:
    """The registered method called ``name``; ParamError listing the known ones otherwise."""
    if not isinstance(name, str) or name not in METHODS:
        raise ParamError(f"unknown placement method {name!r}; known: {', '.join(sorted(METHODS))}")
    return METHODS[name]
