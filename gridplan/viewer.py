"""A plan as one self-contained web page (``plan.html``): the map raster embedded as PNG tiles
(a pyramid: downsampled for the overview, full resolution when zoomed in), guards and routes
as SVG, the script and style inlined from ``gridplan/viewer_assets``. No network access.

The page's data is one JSON blob (``<script id="plan-data" type="application/json">``):
``map{width_px, height_px, resolution_m, origin, extent[x0, x1, y0, y1]}``, ``layers`` (per
raster layer, in drawing order, its ``label``, ``colour`` and the levels of ``_levels``:
``{factor, tiles[{x, y, w, h, png}]}``, in level pixels, grey PNGs: the map's grey, or the
alpha of the layer's colour, an empty overlay tile left out; zones are layers too),
``guards[[x, y, robot, stop, row, col], ...]`` (robot and stop 1-based, 0 when no robot visits
it), ``robots[{robot, colour, length_m, time_s, stops, dock, path}]``, ``range_m``,
``range_px``, ``sight`` (the certificate's masks as tiles, ``sight_tiles``: the page counts the
target cells a hovered guard sees, exactly, and those no other guard sees, and shows them),
``summary`` lines, and plan.json's optional ``floors`` (``[{name}]``; a guard or robot whose
plan.json entry has a ``floor`` key, a floor's name or index, shows on that floor only; the
raster is the plan's one map).

>>> _levels((800, 1280))
[1, 2]
"""
from __future__ import annotations

import base64
import html
import json
import re
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from gridplan.plot import DROPPED_RGB, RAW_UNSEEN_RGB, REACHABLE_ALPHA, REACHABLE_RGB, ROUTE_COLOURS, plan_layers

TILE_PX = 1024        # tiles of a level are at most this many pixels a side
OVERVIEW_PX = 1024    # the coarsest level fits in this many pixels a side
ASSETS = ("viewer.html", "viewer.css", "viewer.js")
IGNORE_RGB = (0.78, 0.78, 0.78)   # zones, as gridplan.plot draws them: ignored cells grey,
KEEPOUT_RGB = (0.6, 0.0, 0.0)     # keepout dark red, see-through (its cells stay targets)
KEEPOUT_ALPHA = 0.45


def _levels(shape) -> list[int]:
    """Cells per side of a level's pixel, finest first: 1, 2, 4, ... until the level fits
    ``OVERVIEW_PX`` a side."""
    factors = [1]
    while max(-(-shape[0] // factors[-1]), -(-shape[1] // factors[-1])) > OVERVIEW_PX:
        factors.append(2 * factors[-1])
    return factors


def _halve(image: np.ndarray, *, keep_any: bool) -> np.ndarray:
    """The next level of a uint8 level image: each 2 x 2 block's mean (rounded), or with
    ``keep_any`` its maximum (a mark stays where any of its cells is); an odd edge padded
    with its own last row or column."""
    H, W = image.shape
    even = cv2.copyMakeBorder(image, 0, H % 2, 0, W % 2, cv2.BORDER_REPLICATE)
    if keep_any:    # the maximum of strided views: 20x numpy's max over a reshaped block axis
        rows = np.maximum(even[0::2], even[1::2])
        return np.maximum(rows[:, 0::2], rows[:, 1::2])
    return cv2.resize(even, (even.shape[1] // 2, even.shape[0] // 2), interpolation=cv2.INTER_AREA)


# zlib's fastest level with run-length matches after the "up" filter: a map's rows repeat, so
# this is 3-4x faster than libpng's adaptive filters and 3x smaller (the same pixels)
PNG_PARAMS = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP,
              cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE]


def _png(image: np.ndarray) -> str:
    """A grey uint8 image as a base64 PNG (``PNG_PARAMS``)."""
    ok, data = cv2.imencode(".png", image, PNG_PARAMS)
    assert ok
    return base64.b64encode(data.tobytes()).decode("ascii")


def _tiles(image: np.ndarray, *, skip_empty: bool) -> list[dict]:
    """The ``TILE_PX`` tiles of one level's grey image, each a base64 PNG; with ``skip_empty``
    the all-zero ones left out."""
    tiles = []
    for y in range(0, image.shape[0], TILE_PX):
        for x in range(0, image.shape[1], TILE_PX):
            tile = image[y:y + TILE_PX, x:x + TILE_PX]
            if not skip_empty or tile.any():
                tiles.append({"x": x, "y": y, "w": tile.shape[1], "h": tile.shape[0], "png": _png(tile)})
    return tiles


def _grey_map(grid) -> np.ndarray:
    """The map layer's grey levels, ``gridplan.plot.map_image``'s colours: free white,
    unknown grey, blocked dark."""
    grey = np.where(np.asarray(grid.free, dtype=bool), np.uint8(255), np.uint8(round(0.25 * 255)))
    if grid.unknown is not None:
        grey[np.asarray(grid.unknown, dtype=bool)] = round(0.6 * 255)
    return grey


def raster_layers(grid, ws, unseen) -> dict:
    """The page's raster layers in drawing order, each a label, a colour and a pyramid of grey
    tiles (``_levels``): the map itself, and the alpha of a colour over it (the page paints it)
    for the targets (a tint, averaged over a block), the cells not targets, the unseen ones and,
    when the workspace has zones (``ws.zones.keepout`` / ``.ignore`` masks), the zones (each
    shown where any cell of a block is)."""
    dropped = ws.raw_targets & ~ws.targets      # not the ignored cells: a layer of their own
    layers = [("map", "map", _grey_map(grid), None, False),
              ("targets", f"targets ({int(ws.targets.sum())} cells)", _alpha(ws.targets, REACHABLE_ALPHA),
               REACHABLE_RGB, False),
              ("dropped", f"not targets, clean-up ({int(dropped.sum())} cells)", _alpha(dropped), DROPPED_RGB, True),
              ("unseen", f"unseen on the raw map ({int(unseen.sum())} cells)", _alpha(unseen), RAW_UNSEEN_RGB, True)]
    zones = getattr(ws, "zones", None)
    if zones is not None:
        ignore, keepout = zones.ignore & grid.free, zones.keepout
        layers += [("ignore", f"ignore zones ({int(ignore.sum())} cells)", _alpha(ignore), IGNORE_RGB, True),
                   ("keepout", f"keepout zones ({int(keepout.sum())} cells)", _alpha(keepout, KEEPOUT_ALPHA),
                    KEEPOUT_RGB, True)]
    out = {}
    for name, label, image, rgb, keep_any in layers:
        levels, empty = [], rgb is not None and not image.any()
        for f in _levels(grid.shape):
            if f > 1 and not empty:
                image = _halve(image, keep_any=keep_any)
            levels.append({"factor": f, "tiles": [] if empty else _tiles(image, skip_empty=rgb is not None)})
        out[name] = {"label": label, "colour": None if rgb is None else [round(255 * v) for v in rgb],
                     "levels": levels}
    return out


def _alpha(mask, alpha: float = 1.0) -> np.ndarray:
    """A mask as the grey alpha of its layer's colour: ``alpha`` on its cells, 0 elsewhere."""
    return np.asarray(mask, dtype=np.uint8) * np.uint8(round(255 * alpha))


def sight_tiles(ws) -> list[dict]:
    """The certificate's masks at full resolution for the page to count a guard's cells
    exactly (its script walks the same segments as ``gridplan.kernels.exact``): one grey
    level per cell, 0 blocks sight, 1 free (does not block sight), 2 a target, in
    ``TILE_PX`` PNG tiles."""
    free = np.asarray(ws.sight_free, dtype=bool)
    return _tiles(free.astype(np.uint8) + (np.asarray(ws.targets, dtype=bool) & free), skip_empty=False)


def _stops(plan) -> tuple[np.ndarray, np.ndarray]:
    """Each guard's robot and stop number (1-based; 0 where no robot visits it)."""
    robot = np.zeros(len(plan.guards_xy), dtype=np.int64)
    stop = np.zeros(len(plan.guards_xy), dtype=np.int64)
    for k, route in enumerate(plan.robots):
        g = np.asarray(route.guards, dtype=np.int64)
        robot[g] = k + 1
        stop[g] = np.arange(1, len(g) + 1)
    return robot, stop


def page_data(plan, plan_json: dict) -> dict:
    """The page's JSON blob of a plan (``plan_json``: its plan.json, for the optional keys)."""
    grid, ws, unseen = plan_layers(plan)
    x0, y0 = float(grid.origin[0]), float(grid.origin[1])
    H, W = grid.shape
    res = float(grid.resolution_m)
    robot, stop = _stops(plan)
    guards = [[round(float(x), 3), round(float(y), 3), int(k), int(s), int(r), int(c)]
              for (x, y), k, s, (r, c) in zip(plan.guards_xy, robot, stop, plan.guards_rc)]
    robots = [{"robot": k + 1, "colour": ROUTE_COLOURS[k % len(ROUTE_COLOURS)],
               "length_m": round(route.length_m, 2), "time_s": None if route.time_s is None else round(route.time_s, 1),
               "stops": len(route.guards), "dock": [round(float(v), 3) for v in dock],
               "path": [[round(float(x), 3), round(float(y), 3)] for x, y in route.path_xy],
               **({"floor": r["floor"]} if "floor" in r else {})}
              for k, (route, dock, r) in enumerate(zip(plan.robots, plan.docks_xy, plan_json["robots"]))]
    cert = plan.certificate
    return {
        "title": f"{Path(str(plan.map_summary['source'])).name}: {len(plan.robots)} robots, "
                 f"{len(plan.guards_xy)} guards, range {plan.params['range_m']:g} m",
        "map": {"width_px": W, "height_px": H, "resolution_m": res, "origin": [x0, y0],
                "extent": [x0, x0 + W * res, y0, y0 + H * res]},
        "range_m": float(plan.params["range_m"]),
        "range_px": float(plan.certificate.get("range_px", plan.params["range_m"] / res)),
        "layers": raster_layers(grid, ws, unseen),
        "sight": sight_tiles(ws),
        "guards": guards,
        "robots": robots,
        "summary": [f"coverage {cert['fraction']:.2%} of the targets (certified), raw map "
                    f"{cert.get('raw_fraction', cert['fraction']):.2%}",
                    f"longest route {plan.longest_m:.1f} m, total {plan.total_m:.1f} m"
                    + ("" if plan.longest_s is None else f", longest mission {plan.longest_s / 60:.1f} min")],
        "warnings": list(plan.warnings),        # gridplan.alerts: shown above everything else
        "guard_floors": ([g.get("floor") for g in plan_json["guards"]]
                         if any("floor" in g for g in plan_json["guards"]) else None),
        "floors": plan_json.get("floors"),
    }


def _asset(name: str) -> str:
    return resources.files("gridplan").joinpath("viewer_assets", name).read_text(encoding="utf-8")


def render_html(plan, plan_json: dict) -> bytes:
    """The page of a plan: the template with its style, script, title and data inlined."""
    template, style, script = (_asset(name) for name in ASSETS)
    data = page_data(plan, plan_json)
    parts = {"/*STYLE*/": style, "/*SCRIPT*/": script, "__TITLE__": html.escape(data["title"]),
             "/*DATA*/": json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")}  # no tag in the blob
    return re.sub("|".join(re.escape(k) for k in parts), lambda m: parts[m.group(0)], template).encode("utf-8")

