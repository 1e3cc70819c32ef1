"""``gridplan view PLAN_DIR``: the page of a saved plan (``gridplan.viewer``) written again from
its plan.json, the map reloaded from its file.

>>> write_page("no/such/folder")
Traceback (most recent call last):
...
gridplan.errors.GridplanError: no/such/folder/plan.json: no plan.json in this folder
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from gridplan.errors import GridplanError, MapError
from gridplan.maps import load_map
from gridplan.outputs import atomic_write, read_plan_json
from gridplan.result import Plan
from gridplan.viewer import render_html


def write_page(plan_dir, map_path=None) -> Path:
    """Rewrite ``plan_dir/plan.html`` from its plan.json (a plan saved before, or edited) and
    return its path. The raster comes from the map file: ``map_path``, or plan.json's
    ``map.source``; a missing file or one of another size is a ``MapError`` naming it."""
    plan_dir = Path(plan_dir)
    data = read_plan_json(plan_dir)
    try:
        plan = Plan.from_dict(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise GridplanError(f"{plan_dir / 'plan.json'}: not a readable plan (missing or bad {exc})") from None
    source = Path(map_path if map_path is not None else str(data["map"]["source"]))
    if not source.is_file():
        raise MapError(f"{source}: the plan's map file is not there (plan.json map.source); "
                       "give it with --map")
    grid = load_map(source, resolution_m=data["map"]["resolution_m"],
                    free_threshold=(plan.params.get("map") or {}).get("free_threshold"))
    if grid.shape != (data["map"]["height_px"], data["map"]["width_px"]):
        raise MapError(f"{source}: {grid.shape[1]}x{grid.shape[0]} px, but the plan was made on a "
                       f"{data['map']['width_px']}x{data['map']['height_px']} px map")
    page = render_html(dataclasses.replace(plan, grid=grid), data)
    atomic_write(plan_dir / "plan.html", page)
    return plan_dir / "plan.html"
