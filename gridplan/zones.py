"""Keep-out and ignore zones *(ours)*: where robots must not go, and what need not be seen.

A zone file is one of
- a Nav2 costmap filter mask (``.yaml``/``.yml``): a map_server YAML and its image, at any
  resolution and origin; a mask pixel is in the zone where its occupancy, read as map_server
  reads it (``mode``, ``negate``; ``gridplan.maps.ros_occupancy``), is at or above the YAML's
  ``occupied_thresh`` (black in a trinary mask);
- a GeoJSON file (``.geojson``/``.json``) of ``Polygon`` / ``MultiPolygon`` features (holes
  allowed) in the map's world frame, in metres;
- an image of exactly the map's size (any other suffix): a pixel darker than mid-grey
  (grey < 128 of 255, alpha ignored) is in the zone, pixel ``(r, c)`` = map cell ``(r, c)``.

Onto the map's grid (world coordinates, ``docs/ARCHITECTURE.md``):
- **keepout**: every map cell whose square overlaps the zone (conservative, so that a robot
  never enters any part of it), then kept ``robot_radius_m`` away from: the configuration space
  holds cells whose whole square is at least the radius from every keepout cell's square
  (``keepout_clearance_m``; walls keep their centre-to-centre clearance). Keepout cells do not
  block sight and stay targets, unless also ignored.
- **ignore**: every map cell whose centre lies in the zone; those cells are not targets (the
  certificate counts targets without them); robots may drive there.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> grid = GridMap.from_array(np.ones((4, 6), bool), resolution_m=1.0)
>>> rasterise_polygons(grid, [_shapely().box(1.5, 1.0, 3.0, 2.0)], "keepout").astype(int).tolist()
[[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0, 1, 1, 0, 0, 0], [0, 0, 0, 0, 0, 0]]
"""
from __future__ import annotations

import dataclasses
import json
import logging
import math
from pathlib import Path

import cv2
import numpy as np
import yaml

from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap, _grey_and_alpha, _read_image, read_ros_yaml, ros_occupancy
from gridplan.regions import component_of

log = logging.getLogger(__name__)

KINDS = ("keepout", "ignore")
IMAGE_ZONE_GREY = 128
"""A pixel of a zone image is in the zone below this grey level (0-255)."""
_EPS = 1e-9


@dataclasses.dataclass(frozen=True, eq=False)
class Zone:
    """One zone file on the map's grid: ``cells`` bool (H, W), read-only."""

    source: str
    kind: str
    format: str  # "nav2_mask" | "geojson" | "image"
    cells: np.ndarray

    @property
    def n_cells(self) -> int:
        return int(np.count_nonzero(self.cells))


@dataclasses.dataclass(frozen=True, eq=False)
class Zones:
    """Every zone of a plan: ``keepout`` and ``ignore`` (bool (H, W), the union of each kind)."""

    zones: tuple[Zone, ...]
    keepout: np.ndarray
    ignore: np.ndarray

    def names(self, kind: str, where: np.ndarray | tuple | None = None) -> str:
        """The sources of the zones of ``kind`` (those holding cell ``where``, or any cell of
        the mask ``where``), comma-separated."""
        def hit(z):
            if where is None:
                return True
            return bool(z.cells[where]) if isinstance(where, tuple) else bool((z.cells & where).any())
        return ", ".join(z.source for z in self.zones if z.kind == kind and hit(z))


def load_zones(grid: GridMap, params) -> Zones | None:
    """The zones of ``params`` (a ``ZoneParams``) on ``grid``, or None when there are none.

    Raises MapError naming the file for a file that does not parse or does not overlap the map."""
    files = [(kind, path) for kind in KINDS for path in getattr(params, kind)]
    if not files:
        return None
    zones = tuple(read_zone(grid, path, kind) for kind, path in files)
    union = {kind: np.zeros(grid.shape, dtype=bool) for kind in KINDS}
    for zone in zones:
        union[zone.kind] |= zone.cells
        if not zone.n_cells:
            log.warning("%s: the %s zone covers no cell of the map", zone.source, zone.kind)
    for array in union.values():
        array.setflags(write=False)
    return Zones(zones, union["keepout"], union["ignore"])


def read_zone(grid: GridMap, path, kind: str) -> Zone:
    """One zone file rasterised onto ``grid`` (the format follows the suffix)."""
    if kind not in KINDS:
        raise ParamError(f"zone kind must be one of {', '.join(KINDS)}, got {kind!r}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        cells, fmt = mask_cells(grid, path, kind), "nav2_mask"
    elif suffix in (".geojson", ".json"):
        cells, fmt = rasterise_polygons(grid, read_polygons(path), kind, str(path)), "geojson"
    else:
        cells, fmt = image_cells(grid, path), "image"
    cells.setflags(write=False)
    return Zone(str(path), kind, fmt, cells)


# --- Nav2 costmap filter masks --------------------------------------------------------------

def mask_cells(grid: GridMap, path, kind: str) -> np.ndarray:
    """The map cells of a Nav2 mask's zone: overlapping a zone pixel (keepout) or with their
    centre in one (ignore)."""
    ros = read_ros_yaml(path)
    occupancy = ros_occupancy(ros)
    in_zone = np.nan_to_num(occupancy, nan=0.0) >= ros.occupied_thresh - _EPS
    h, w = in_zone.shape
    mx0, my0 = ros.origin[0], ros.origin[1]
    _check_overlap(grid, (mx0, my0, mx0 + w * ros.resolution_m, my0 + h * ros.resolution_m), path, "mask")
    H, W = grid.shape
    res, ox, oy = grid.resolution_m, grid.origin[0], grid.origin[1]
    # map cell edges, in mask pixels from the mask's left edge (x) and bottom edge (y)
    x_edges = (ox + np.arange(W + 1) * res - mx0) / ros.resolution_m
    y_edges = (oy + (H - np.arange(H + 1)) * res - my0) / ros.resolution_m   # row r spans y_edges[r+1]..[r]
    if kind == "ignore":
        col = np.floor((x_edges[:-1] + x_edges[1:]) / 2).astype(np.int64)
        row = h - 1 - np.floor((y_edges[:-1] + y_edges[1:]) / 2).astype(np.int64)
        inside = (row[:, None] >= 0) & (row[:, None] < h) & (col[None] >= 0) & (col[None] < w)
        return inside & in_zone[np.clip(row, 0, h - 1)[:, None], np.clip(col, 0, w - 1)[None]]
    # keepout: any zone pixel in the block of mask pixels each map cell overlaps
    j0 = np.floor(x_edges[:-1] + _EPS).astype(np.int64)
    j1 = np.ceil(x_edges[1:] - _EPS).astype(np.int64) - 1
    b0 = np.floor(y_edges[1:] + _EPS).astype(np.int64)        # lowest mask row (from the bottom)
    b1 = np.ceil(y_edges[:-1] - _EPS).astype(np.int64) - 1
    i0, i1 = h - 1 - b1, h - 1 - b0                             # the same rows from the top
    rows_ok = (i1 >= 0) & (i0 < h)
    cols_ok = (j1 >= 0) & (j0 < w)
    i0, i1 = np.clip(i0, 0, h - 1), np.clip(i1, 0, h - 1)
    j0, j1 = np.clip(j0, 0, w - 1), np.clip(j1, 0, w - 1)
    table = np.zeros((h + 1, w + 1), dtype=np.int64)
    table[1:, 1:] = in_zone.cumsum(axis=0).cumsum(axis=1)
    count = (table[(i1 + 1)[:, None], (j1 + 1)[None]] - table[i0[:, None], (j1 + 1)[None]]
             - table[(i1 + 1)[:, None], j0[None]] + table[i0[:, None], j0[None]])
    return (count > 0) & rows_ok[:, None] & cols_ok[None]


def _check_overlap(grid: GridMap, bounds, path, what: str) -> None:
    """MapError unless the world rectangle ``bounds`` (x0, y0, x1, y1) overlaps the map's."""
    H, W = grid.shape
    ox, oy = grid.origin[0], grid.origin[1]
    mx0, my0, mx1, my1 = bounds
    if mx1 <= ox or mx0 >= ox + W * grid.resolution_m or my1 <= oy or my0 >= oy + H * grid.resolution_m:
        raise MapError(
            f"{path}: the {what} (x {mx0:g}..{mx1:g}, y {my0:g}..{my1:g} m) does not overlap the map "
            f"(x {ox:g}..{ox + W * grid.resolution_m:g}, y {oy:g}..{oy + H * grid.resolution_m:g} m)")


# --- GeoJSON polygons -----------------------------------------------------------------------

def _shapely():
    import shapely

    return shapely


def read_polygons(path) -> list:
    """The polygons of a GeoJSON file (FeatureCollection, Feature or bare geometry), each ring
    checked: at least 3 points, closed (first point repeated last), a valid polygon."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MapError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"{path}: cannot read ({exc.__class__.__name__})") from None
    except json.JSONDecodeError as exc:
        raise MapError(f"{path}: not valid GeoJSON (JSON error at line {exc.lineno}: {exc.msg})") from None
    geometries = _geometries(data, path)
    polygons = []
    for k, geometry in enumerate(geometries):
        kind = geometry.get("type") if isinstance(geometry, dict) else None
        coords = geometry.get("coordinates") if isinstance(geometry, dict) else None
        where = f"{path}: geometry {k + 1}"
        if kind == "Polygon":
            parts = [coords]
        elif kind == "MultiPolygon" and isinstance(coords, list):
            parts = coords
        else:
            raise MapError(f"{where} is a {kind!r}; zones are Polygon or MultiPolygon geometries")
        polygons += [_polygon(part, f"{where}" + (f" polygon {i + 1}" if kind == "MultiPolygon" else ""))
                     for i, part in enumerate(parts)]
    if not polygons:
        raise MapError(f"{path}: no Polygon or MultiPolygon in the file")
    return polygons


def _geometries(data, path) -> list:
    kind = data.get("type") if isinstance(data, dict) else None
    if kind == "FeatureCollection" and isinstance(data.get("features"), list):
        features = data["features"]
        if not all(isinstance(f, dict) for f in features):
            raise MapError(f"{path}: every feature must be a GeoJSON Feature object")
        return [f.get("geometry") for f in features]
    if kind == "Feature":
        return [data.get("geometry")]
    if kind == "GeometryCollection" and isinstance(data.get("geometries"), list):
        return data["geometries"]
    if kind in ("Polygon", "MultiPolygon"):
        return [data]
    raise MapError(f"{path}: not a GeoJSON FeatureCollection, Feature or Polygon (type {kind!r})")


def _polygon(rings, where: str):
    shapely = _shapely()
    if not isinstance(rings, list) or not rings:
        raise MapError(f"{where}: a Polygon's coordinates must be a list of rings")
    checked = []
    for i, ring in enumerate(rings):
        name = f"{where} ring {i + 1}"
        try:
            points = np.asarray(ring, dtype=np.float64)
        except (TypeError, ValueError):
            raise MapError(f"{name}: positions must be [x, y] numbers") from None
        if points.ndim != 2 or points.shape[1] not in (2, 3) or not np.isfinite(points).all():
            raise MapError(f"{name}: positions must be [x, y] numbers")
        points = points[:, :2]
        if len(points) < 2 or not np.array_equal(points[0], points[-1]):
            raise MapError(f"{name} is not closed: its last point must repeat its first "
                           f"{points[0].tolist() if len(points) else []}")
        distinct = len(np.unique(points[:-1], axis=0))
        if distinct < 3:
            raise MapError(f"{name} has {distinct} distinct point(s); a polygon needs at least 3")
        checked.append(points)
    polygon = shapely.Polygon(checked[0], checked[1:])
    if not polygon.is_valid:
        raise MapError(f"{where} is not a valid polygon ({shapely.is_valid_reason(polygon)})")
    if polygon.area <= 0:
        raise MapError(f"{where} has no area")
    return polygon


def rasterise_polygons(grid: GridMap, polygons, kind: str, source: str = "polygons") -> np.ndarray:
    """Map cells of the polygons (world metres): for ``ignore`` the cells whose centre lies
    inside; for ``keepout`` also every cell whose open square a polygon's boundary crosses, so
    every cell overlapping a polygon."""
    shapely = _shapely()
    union_bounds = np.array([p.bounds for p in polygons])
    _check_overlap(grid, (*union_bounds[:, :2].min(axis=0), *union_bounds[:, 2:].max(axis=0)), source,
                   "polygons' extent")
    H, W = grid.shape
    res, ox, oy = grid.resolution_m, grid.origin[0], grid.origin[1]
    cells = np.zeros((H, W), dtype=bool)
    for polygon in polygons:
        x0, y0, x1, y1 = polygon.bounds
        c0, c1 = max(int(math.floor((x0 - ox) / res)), 0), min(int(math.ceil((x1 - ox) / res)), W)
        r0, r1 = max(int(math.floor(H - (y1 - oy) / res)), 0), min(int(math.ceil(H - (y0 - oy) / res)), H)
        if c0 >= c1 or r0 >= r1:
            continue
        cc, rr = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
        inside = shapely.contains_xy(polygon, ox + (cc + 0.5) * res, oy + (H - rr - 0.5) * res)
        cells[r0:r1, c0:c1] |= inside
        if kind == "keepout":
            for ring in [polygon.exterior, *polygon.interiors]:
                xy = np.asarray(ring.coords)
                rc = np.stack([H - (xy[:, 1] - oy) / res, (xy[:, 0] - ox) / res], axis=1)
                hit = _crossed_cells(rc)
                ok = (hit[:, 0] >= 0) & (hit[:, 0] < H) & (hit[:, 1] >= 0) & (hit[:, 1] < W)
                cells[hit[ok, 0], hit[ok, 1]] = True
    return cells


def _crossed_cells(rc: np.ndarray) -> np.ndarray:
    """Cells (int (n, 2)) whose open square a polyline (continuous (row, col), cell units)
    passes through; a piece running along a grid line enters neither side.

    >>> _crossed_cells(np.array([[0.5, 0.5], [0.5, 2.5]])).tolist()
    [[0, 0], [0, 1], [0, 2]]
    """
    out = []
    for a, b in zip(rc[:-1], rc[1:]):
        d = b - a
        ts = [np.array([0.0, 1.0])]
        for axis in (0, 1):
            if abs(d[axis]) > _EPS:
                lo, hi = sorted((a[axis], b[axis]))
                lines = np.arange(math.ceil(lo), math.floor(hi) + 1, dtype=np.float64)
                ts.append((lines - a[axis]) / d[axis])
        t = np.unique(np.clip(np.concatenate(ts), 0.0, 1.0))
        mid = a + ((t[:-1] + t[1:]) / 2)[:, None] * d
        on_line = np.any(np.abs(mid - np.rint(mid)) < 1e-7, axis=1)
        out.append(np.floor(mid[~on_line]).astype(np.int64))
    return np.unique(np.vstack(out), axis=0) if out else np.zeros((0, 2), np.int64)


# --- zone images ----------------------------------------------------------------------------

def image_cells(grid: GridMap, path) -> np.ndarray:
    """The dark pixels (grey < ``IMAGE_ZONE_GREY``) of an image of the map's own size."""
    path = Path(path)
    if not path.is_file():
        raise MapError(f"{path}: no such file")
    grey, _, max_value = _grey_and_alpha(_read_image(path), include_alpha=False)
    if grey.shape != grid.shape:
        raise MapError(f"{path}: a zone image must have the map's size {grid.shape[1]}x{grid.shape[0]} px, "
                       f"got {grey.shape[1]}x{grey.shape[0]}")
    return grey * (255.0 / max_value) < IMAGE_ZONE_GREY


# --- what the workspace does with them ------------------------------------------------------

def keepout_clearance_m(keepout: np.ndarray, resolution_m: float) -> np.ndarray:
    """Distance (metres, float32) from each cell's square to the nearest keepout cell's square
    (0 on and beside the keepout; +inf without one): the centre distance to the keepout grown
    by one cell, which is exactly the distance between the squares.

    >>> k = np.zeros((1, 5), bool); k[0, 0] = True
    >>> keepout_clearance_m(k, 1.0).tolist()
    [[0.0, 0.0, 1.0, 2.0, 3.0]]
    """
    if not keepout.any():
        return np.full(keepout.shape, np.inf, dtype=np.float32)
    grown = cv2.dilate(np.ascontiguousarray(keepout).view(np.uint8), np.ones((3, 3), np.uint8))
    distance_px = cv2.distanceTransform((grown == 0).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return distance_px * np.float32(resolution_m)


def check_start(zones: Zones, rc: tuple[int, int], clearance_m: float, radius_m: float, where: str) -> None:
    """ParamError when a start cell lies in a keepout zone, or closer to one than the radius."""
    if zones.keepout[rc]:
        raise ParamError(f"{where} is in the keepout zone {zones.names('keepout', rc)}")
    if clearance_m < radius_m - 1e-6:
        raise ParamError(f"{where} is {clearance_m:.3g} m from a keepout zone ({zones.names('keepout')}), "
                         f"closer than the robot radius {radius_m:g} m")


def reachable_cells(zones: Zones, free: np.ndarray, depot_rc: tuple[int, int]) -> np.ndarray:
    """The depot's 8-connected component of the free cells outside the keepout, with the
    keepout cells joined to it (seen from outside); what lies beyond the keepout is cut off."""
    drivable = component_of(free & ~zones.keepout, depot_rc)
    return component_of(drivable | (free & zones.keepout), depot_rc)


def zone_targets(zones: Zones, targets: np.ndarray, source: str, depot_xy) -> np.ndarray:
    """The targets without the ignored cells; ParamError when none is left, or when none lies
    outside the keepout (the keepout cuts the start off from every target)."""
    kept = targets & ~zones.ignore
    if not kept.any():
        raise ParamError(f"{source}: the ignore zone(s) {zones.names('ignore')} remove every target "
                         f"({int(np.count_nonzero(targets))} cells)")
    if not (kept & ~zones.keepout).any():
        raise ParamError(f"{source}: the keepout zone(s) {zones.names('keepout')} cut the start "
                         f"({depot_xy[0]:.2f}, {depot_xy[1]:.2f}) off from every target")
    kept.setflags(write=False)
    return kept


def zones_summary(ws) -> dict:
    """plan.json ``zones`` of a workspace with zones: the cells and square metres of each kind,
    the keepout cells still to be seen, the reachable cells the ignore zones take out of the
    targets, the free cells the keepout cuts off from the start, and each file's figures."""
    zones, res2 = ws.zones, ws.grid.resolution_m ** 2
    raw = component_of(ws.grid.free, ws.depot_rc)
    keep_reach = zones.keepout & ws.reachable
    cut_off = int(np.count_nonzero(raw & ~ws.reachable))
    n_keepout, n_ignore = int(np.count_nonzero(zones.keepout)), int(np.count_nonzero(zones.ignore))
    return {
        "keepout_cells": n_keepout,
        "keepout_m2": round(n_keepout * res2, 4),
        "keepout_target_cells": int(np.count_nonzero(keep_reach & ws.targets)),
        "cut_off_cells": cut_off,
        "cut_off_m2": round(cut_off * res2, 4),
        "ignore_cells": n_ignore,
        "ignore_m2": round(n_ignore * res2, 4),
        "ignored_reachable_cells": int(np.count_nonzero(zones.ignore & ws.reachable)),
        "files": [{"source": z.source, "kind": z.kind, "format": z.format, "cells": z.n_cells,
                   "m2": round(z.n_cells * res2, 4)} for z in zones.zones],
    }


def keepout_mask_files(grid: GridMap, keepout: np.ndarray, yaml_path) -> dict[Path, bytes]:
    """A Nav2 keepout filter mask of ``keepout`` on the map's grid: a trinary map_server YAML
    at ``yaml_path`` and its PGM beside it (keepout black = occupied 100, elsewhere white =
    free 0), rendered in memory; ``read_zone`` reads it back to the same cells."""
    yaml_path, pgm_path = mask_paths(yaml_path)
    ok, encoded = cv2.imencode(".pgm", np.where(keepout, 0, 255).astype(np.uint8))
    if not ok:
        raise MapError(f"{pgm_path}: could not encode the keepout mask")
    meta = {"image": pgm_path.name, "mode": "trinary", "resolution": grid.resolution_m,
            "origin": list(grid.origin), "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    return {pgm_path: encoded.tobytes(), yaml_path: yaml.safe_dump(meta, sort_keys=False).encode()}


def mask_paths(yaml_path) -> tuple[Path, Path]:
    """The YAML and PGM paths of a keepout mask to write; ParamError unless a ``.yaml`` path."""
    yaml_path = Path(yaml_path)
    if yaml_path.suffix.lower() not in (".yaml", ".yml"):
        raise ParamError(f"{yaml_path}: the keepout mask is a map_server YAML: give a .yaml path")
    return yaml_path, yaml_path.with_suffix(".pgm")
