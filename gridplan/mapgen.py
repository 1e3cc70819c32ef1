"""Seeded generator of office-like floor plans: rows of rooms on corridors, doors, halls.

A plan is a stack of horizontal stripes, top to bottom, each the full width of the building:
`R` a row of rooms, `C` a corridor, `O` an open hall (with pillars). Every room gets a door
onto an adjacent corridor or hall, cross corridors join the corridors and halls through the
room rows between them, and walls are `wall_m` thick (the outer wall `outer_wall_m`).
Everything random comes from `seed`; the same spec and seed give the same map.

>>> grid = generate_office(OfficeSpec(width_m=20, height_m=12, layout="RCR"), seed=1)
>>> grid.shape, grid.resolution_m
((240, 400), 0.05)
"""
from __future__ import annotations

import dataclasses
import logging
import math
from numbers import Integral, Real

import numpy as np

from gridplan.errors import ParamError
from gridplan.maps import GridMap

log = logging.getLogger(__name__)

STRIPE_KINDS = {"R": "rooms", "C": "corridor", "O": "hall"}


@dataclasses.dataclass(frozen=True)
class Stripe:
    """One horizontal stripe of the plan; `depth_m` None: corridors take `corridor_width_m`,
    rooms and halls share the height left over. `room_width_m` overrides the spec's for rooms."""

    kind: str
    depth_m: float | None = None
    room_width_m: tuple[float, float] | None = None


@dataclasses.dataclass(frozen=True)
class OfficeSpec:
    """Sizes in metres of a generated office floor (see the module docstring).

    layout: a string of R/C/O (top to bottom) or a tuple of `Stripe`.
    room_width_m: (min, max) width of a room along its corridor.
    pillar_spacing_m: pitch of the square pillars in halls and in rooms at least
    `large_room_m` on both sides (0 = no pillars).
    """

    width_m: float = 60.0
    height_m: float = 30.0
    layout: str | tuple[Stripe, ...] = "RCRCR"
    resolution_m: float = 0.05
    corridor_width_m: float = 2.4
    room_width_m: tuple[float, float] = (3.0, 5.0)
    wall_m: float = 0.2
    outer_wall_m: float = 0.4
    door_width_m: float = 1.0
    n_cross_corridors: int = 1
    pillar_spacing_m: float = 6.0
    pillar_m: float = 0.5
    large_room_m: float = 10.0

    def stripes(self) -> tuple[Stripe, ...]:
        if isinstance(self.layout, str):
            unknown = sorted(set(self.layout) - set(STRIPE_KINDS))
            if unknown or not self.layout:
                raise ParamError(f"layout {self.layout!r}: use the letters R (rooms), C (corridor), O (hall)")
            return tuple(Stripe(STRIPE_KINDS[ch]) for ch in self.layout)
        if not all(isinstance(s, Stripe) for s in self.layout) or not self.layout:
            raise ParamError(f"layout must be a string of R/C/O or a tuple of Stripe, got {self.layout!r}")
        return tuple(self.layout)


def generate_office(spec: OfficeSpec = OfficeSpec(), *, seed: int = 0) -> GridMap:
    """A `GridMap` of an office floor drawn from `spec` with randomness from `seed`."""
    if isinstance(seed, bool) or not isinstance(seed, Integral):
        raise ParamError(f"seed must be an integer, got {seed!r}")
    plan = _Plan(spec, np.random.default_rng(seed))
    grid = GridMap(
        free=plan.draw(),
        resolution_m=spec.resolution_m,
        source=f"generated office (seed {seed}, {spec.width_m:g} x {spec.height_m:g} m)",
    )
    log.info("generated %r with %d rooms", grid, plan.n_rooms)
    return grid


class _Plan:
    """Pixel geometry of one plan: free rectangles (rows r0:r1, cols c0:c1) drawn onto walls."""

    def __init__(self, spec: OfficeSpec, rng: np.random.Generator):
        _validate(spec)
        self.spec, self.rng = spec, rng
        px = self.px
        self.height_px, self.width_px = px(spec.height_m), px(spec.width_m)
        self.wall_px, self.outer_px = max(1, px(spec.wall_m)), max(1, px(spec.outer_wall_m))
        self.door_px = max(1, px(spec.door_width_m))
        self.free_rects: list[tuple[int, int, int, int]] = []
        self.pillar_rects: list[tuple[int, int, int, int]] = []
        self.n_rooms = 0
        self.stripes = spec.stripes()
        self.rows = self._stripe_rows()

    def px(self, metres: float) -> int:
        return int(round(metres / self.spec.resolution_m))

    def draw(self) -> np.ndarray:
        self._corridors_and_halls()
        cross = self._cross_corridors()
        for i, stripe in enumerate(self.stripes):
            if stripe.kind == "rooms":
                self._room_row(i, cross)
        free = np.zeros((self.height_px, self.width_px), dtype=bool)
        for r0, r1, c0, c1 in self.free_rects:
            free[r0:r1, c0:c1] = True
        for r0, r1, c0, c1 in self.pillar_rects:
            free[r0:r1, c0:c1] = False
        return free

    # --- layout ---------------------------------------------------------------------------

    def _stripe_rows(self) -> list[tuple[int, int]]:
        """(r0, r1) of each stripe; fixed depths first, the rest shared by the others."""
        spec, stripes = self.spec, self.stripes
        fixed = [
            self.px(s.depth_m) if s.depth_m is not None
            else self.px(spec.corridor_width_m) if s.kind == "corridor" else None
            for s in stripes
        ]
        inner_px = self.height_px - 2 * self.outer_px - (len(stripes) - 1) * self.wall_px
        n_shared = sum(d is None for d in fixed)
        left_px = inner_px - sum(d for d in fixed if d is not None)
        shared_px = left_px // n_shared if n_shared else 0
        min_px = 2 * self.door_px + 2 * self.wall_px
        if (n_shared and shared_px < min_px) or (not n_shared and left_px < 0):
            raise ParamError(f"height_m={spec.height_m:g} is too small for layout {spec.layout!r}")
        depths = [d if d is not None else shared_px for d in fixed]
        depths[-1] += inner_px - sum(depths) if n_shared else 0  # rounding to the last stripe
        rows, r = [], self.outer_px
        for depth in depths:
            rows.append((r, r + depth))
            r += depth + self.wall_px
        return rows

    def _open_neighbours(self, i: int) -> list[int]:
        """Indices of the corridor/hall stripes directly above and below stripe i."""
        return [j for j in (i - 1, i + 1) if 0 <= j < len(self.stripes) and self.stripes[j].kind != "rooms"]

    def _corridors_and_halls(self) -> None:
        c0, c1 = self.outer_px, self.width_px - self.outer_px
        for i, stripe in enumerate(self.stripes):
            if stripe.kind == "rooms":
                continue
            r0, r1 = self.rows[i]
            self.free_rects.append((r0, r1, c0, c1))
            if stripe.kind == "hall":
                self._pillars(r0, r1, c0, c1)
                for j in self._open_neighbours(i):  # wide openings onto an adjacent corridor
                    wall = (r0 - self.wall_px, r0) if j < i else (r1, r1 + self.wall_px)
                    pitch = max(self.px(self.spec.pillar_spacing_m), 4 * self.door_px)
                    for start in range(c0 + pitch // 4, c1 - 2 * self.door_px, pitch):
                        self.free_rects.append((*wall, start, min(start + pitch // 2, c1)))

    def _cross_corridors(self) -> list[tuple[int, int]]:
        """(c0, c1) of the cross corridors, spread along the width with some jitter."""
        open_stripes = [i for i, s in enumerate(self.stripes) if s.kind != "rooms"]
        n = self.spec.n_cross_corridors
        if n == 0 or len(open_stripes) < 2:
            return []
        top, bottom = self.rows[open_stripes[0]][0], self.rows[open_stripes[-1]][1]
        width_px = self.px(self.spec.corridor_width_m)
        inner = self.width_px - 2 * self.outer_px
        slot = inner / n
        spans = []
        for k in range(n):
            centre = self.outer_px + (k + 0.5 + self.rng.uniform(-0.25, 0.25)) * slot
            c0 = int(np.clip(centre - width_px / 2, self.outer_px, self.width_px - self.outer_px - width_px))
            spans.append((c0, c0 + width_px))
            self.free_rects.append((top, bottom, c0, c0 + width_px))
        return spans

    def _room_row(self, i: int, cross: list[tuple[int, int]]) -> None:
        """Split stripe i into rooms between the cross corridors, each with a door."""
        r0, r1 = self.rows[i]
        neighbours = self._open_neighbours(i)
        open_stripes = [j for j, s in enumerate(self.stripes) if s.kind != "rooms"]
        crossed = open_stripes[0] < i < open_stripes[-1]
        cuts = sorted(cross) if crossed else []
        starts = [self.outer_px] + [c1 + self.wall_px for _, c1 in cuts]
        ends = [c0 - self.wall_px for c0, _ in cuts] + [self.width_px - self.outer_px]
        width_m = self.stripes[i].room_width_m or self.spec.room_width_m
        for a, b in zip(starts, ends):
            for c0, c1 in self._split(a, b, width_m):
                self.free_rects.append((r0, r1, c0, c1))
                self.n_rooms += 1
                self._doors(i, neighbours, c0, c1)
                if min(r1 - r0, c1 - c0) >= self.px(self.spec.large_room_m):
                    self._pillars(r0, r1, c0, c1)

    def _split(self, a: int, b: int, width_m: tuple[float, float]) -> list[tuple[int, int]]:
        """Column spans of rooms filling [a, b) with walls between; slivers become wall."""
        lo, hi = self.px(width_m[0]), self.px(width_m[1])
        if b - a < lo:
            return [(a, b)] if b - a >= self.door_px + 2 * self.wall_px else []
        rooms, c = [], a
        while b - c >= lo:
            w = int(self.rng.integers(lo, hi + 1))
            if b - (c + w + self.wall_px) < lo:
                w = b - c
            rooms.append((c, c + w))
            c += w + self.wall_px
        return rooms

    def _doors(self, i: int, neighbours: list[int], c0: int, c1: int) -> None:
        """One door (two in rooms wider than `large_room_m`) onto a random adjacent stripe."""
        r0, r1 = self.rows[i]
        n_doors = 2 if c1 - c0 >= self.px(self.spec.large_room_m) else 1
        edges = np.linspace(c0, c1, n_doors + 1).astype(int)
        for lo, hi in zip(edges[:-1], edges[1:]):
            j = neighbours[int(self.rng.integers(len(neighbours)))]
            wall = (r0 - self.wall_px, r0) if j < i else (r1, r1 + self.wall_px)
            d_lo, d_hi = lo + self.wall_px, max(lo + self.wall_px, hi - self.wall_px - self.door_px)
            start = int(self.rng.integers(d_lo, d_hi + 1))
            self.free_rects.append((*wall, start, min(start + self.door_px, c1)))

    def _pillars(self, r0: int, r1: int, c0: int, c1: int) -> None:
        """Square pillars on a grid of `pillar_spacing_m`, centred, at least half a pitch from walls."""
        pitch, size = self.px(self.spec.pillar_spacing_m), max(1, self.px(self.spec.pillar_m))
        if pitch == 0:
            return
        rows, cols = _centred_grid(r0, r1, pitch, size), _centred_grid(c0, c1, pitch, size)
        self.pillar_rects += [(r, r + size, c, c + size) for r in rows for c in cols]


def _centred_grid(a: int, b: int, pitch: int, size: int) -> list[int]:
    """Start indices of `size`-wide items every `pitch` in [a, b), centred, margins >= pitch / 2."""
    n = (b - a) // pitch
    first = a + ((b - a) - (n - 1) * pitch) // 2 - size // 2
    return [first + k * pitch for k in range(n)]


def _validate(spec: OfficeSpec) -> None:
    for name in ("width_m", "height_m", "resolution_m", "corridor_width_m", "wall_m", "outer_wall_m",
                 "door_width_m", "pillar_m", "large_room_m"):
        _positive(getattr(spec, name), name)
    if not _is_number(spec.pillar_spacing_m) or spec.pillar_spacing_m < 0:
        raise ParamError(f"pillar_spacing_m must be a number >= 0, got {spec.pillar_spacing_m!r}")
    if isinstance(spec.n_cross_corridors, bool) or not isinstance(spec.n_cross_corridors, Integral) \
            or spec.n_cross_corridors < 0:
        raise ParamError(f"n_cross_corridors must be an integer >= 0, got {spec.n_cross_corridors!r}")
    stripes = spec.stripes()
    widths = [spec.room_width_m] + [s.room_width_m for s in stripes if s.room_width_m is not None]
    for lo, hi in widths:
        if not (_is_number(lo) and _is_number(hi) and spec.door_width_m + 2 * spec.wall_m < lo <= hi):
            raise ParamError(f"room_width_m must be (min, max) with door + 2 walls < min <= max, got {(lo, hi)!r}")
    for s in stripes:
        if s.kind not in STRIPE_KINDS.values():
            raise ParamError(f"stripe kind must be one of {sorted(STRIPE_KINDS.values())}, got {s.kind!r}")
        if s.depth_m is not None:
            _positive(s.depth_m, "depth_m")
    is_open = [s.kind != "rooms" for s in stripes]
    if not any(is_open):
        raise ParamError(f"layout {spec.layout!r} has no corridor or hall")
    for i in range(len(stripes)):
        if not (is_open[i] or any(is_open[j] for j in (i - 1, i + 1) if 0 <= j < len(stripes))):
            raise ParamError(f"layout {spec.layout!r}: room row {i} touches no corridor or hall")


def _is_number(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, Real) and math.isfinite(value)


def _positive(value, name) -> None:
    if not _is_number(value) or value <= 0:
        raise ParamError(f"{name} must be a finite number > 0, got {value!r}")


@dataclasses.dataclass(frozen=True)
class DrawingSpec:
    """A line drawing of a floor plan as an architectural tool exports it: the `building`
    (an office floor, closed outer wall, doors between its rooms) on a white page with a white
    `margin_m` on every side, a closed fixture symbol (a square outline of side `fixture_m`,
    white inside) in one of its rooms, and a scale bar (a closed outline `scale_bar_m` long) in
    the bottom margin (0: none). Outside and inside are both white (free), as in the drawings.
    `entrance`: a door in the left outer wall onto the first corridor or hall (the building is
    then joined to the page around it)."""

    building: OfficeSpec = OfficeSpec(width_m=16.0, height_m=10.0, layout="RCR", resolution_m=0.1)
    margin_m: float = 10.0
    fixture_m: float = 1.2
    scale_bar_m: float = 5.0
    entrance: bool = False

    def footprint_px(self) -> tuple[int, int, int, int]:
        """(r0, r1, c0, c1) of the building's outer wall on the page: rows r0:r1, cols c0:c1."""
        res = self.building.resolution_m
        m, h, w = (int(round(v / res)) for v in (self.margin_m, self.building.height_m, self.building.width_m))
        return m, m + h, m, m + w


def generate_drawing(spec: DrawingSpec = DrawingSpec(), *, seed: int = 0) -> GridMap:
    """A `GridMap` of a line drawing (`DrawingSpec`): the building drawn from `spec.building`
    and `seed`, its fixture symbol placed at random (same seed, same map).

    >>> spec = DrawingSpec()
    >>> generate_drawing(spec, seed=1).shape, spec.footprint_px()
    ((300, 360), (100, 200, 100, 260))
    """
    if isinstance(seed, bool) or not isinstance(seed, Integral):
        raise ParamError(f"seed must be an integer, got {seed!r}")
    for name in ("margin_m", "fixture_m"):
        _positive(getattr(spec, name), name)
    if not _is_number(spec.scale_bar_m) or spec.scale_bar_m < 0:
        raise ParamError(f"scale_bar_m must be a number >= 0, got {spec.scale_bar_m!r}")
    rng = np.random.default_rng(seed)
    plan = _Plan(spec.building, rng)
    building = plan.draw()
    wall_px = plan.wall_px
    _fixture(building, plan.px(spec.fixture_m), wall_px, rng)
    if spec.entrance:
        r0, r1 = plan.rows[next(i for i, s in enumerate(plan.stripes) if s.kind != "rooms")]
        top = (r0 + r1 - plan.door_px) // 2
        building[top:top + plan.door_px, :plan.outer_px] = True
    r0, r1, c0, c1 = spec.footprint_px()
    page = np.ones((r1 + r0, c1 + c0), dtype=bool)
    page[r0:r1, c0:c1] = building
    bar_px = plan.px(spec.scale_bar_m)
    if bar_px:
        height_px = max(3 * wall_px, plan.px(0.4))
        top = r1 + (r0 - height_px) // 2
        if bar_px + 2 > c1 - c0 or height_px + 2 > r0:
            raise ParamError(f"scale_bar_m={spec.scale_bar_m:g} does not fit in the margin under the building")
        _outline(page, top, top + height_px, c0, c0 + bar_px, wall_px)
    grid = GridMap(free=page, resolution_m=spec.building.resolution_m,
                   source=f"generated drawing (seed {seed}, {spec.building.width_m:g} x {spec.building.height_m:g} m "
                          f"building, {spec.margin_m:g} m margin)")
    log.info("generated %r", grid)
    return grid


def _outline(free: np.ndarray, r0: int, r1: int, c0: int, c1: int, wall_px: int) -> None:
    """Block the `wall_px` wide outline of the box rows r0:r1, cols c0:c1 (its inside stays)."""
    free[r0:r1, c0:c1] = False
    free[r0 + wall_px:r1 - wall_px, c0 + wall_px:c1 - wall_px] = True


def _fixture(building: np.ndarray, side_px: int, wall_px: int, rng: np.random.Generator) -> None:
    """A closed square outline of `side_px` in a free place of `building`, a cell off any wall."""
    import cv2

    size = side_px + 2
    room = cv2.erode(building.view(np.uint8), np.ones((size, size), np.uint8), anchor=(0, 0),
                     borderType=cv2.BORDER_CONSTANT, borderValue=0)
    corners = np.argwhere(room[: building.shape[0] - size + 1, : building.shape[1] - size + 1])
    if side_px <= 2 * wall_px or not len(corners):
        raise ParamError(f"fixture_m: a {side_px}-cell fixture fits in no room of the building")
    r, c = corners[int(rng.integers(len(corners)))] + 1
    _outline(building, r, r + side_px, c, c + side_px, wall_px)


@dataclasses.dataclass(frozen=True)
class BuildingSpec:
    """A generated building: ``floors`` floors of one footprint (``floor``'s size and
    resolution), each with its own rooms (its own seed; ``interiors[k]``: ``OfficeSpec`` fields
    that floor ``k`` changes, e.g. ``{"room_width_m": (2.0, 2.6)}`` or ``{"layout": "OCO"}``),
    and two lifts and one staircase at the same (x, y) on every floor, in the first corridor:
    the lifts at 10 % and 90 % of the width, the stairs at half of it. ``lift_time_s`` /
    ``stairs_time_s``: seconds per floor travelled."""

    floor: OfficeSpec = OfficeSpec(width_m=30.0, height_m=16.0, layout="RCR", n_cross_corridors=0)
    floors: int = 3
    interiors: tuple[dict, ...] | None = None
    lift_time_s: float = 15.0
    stairs_time_s: float = 40.0


@dataclasses.dataclass(frozen=True, eq=False)
class GeneratedBuilding:
    """``grids[k]``: floor ``k``'s map; ``connectors``: ``(name, kind, time_s, (x, y))``, the
    same (x, y) on every floor."""

    grids: tuple[GridMap, ...]
    connectors: tuple[tuple[str, str, float, tuple[float, float]], ...]


def generate_building(spec: BuildingSpec = BuildingSpec(), *, seed: int = 0) -> GeneratedBuilding:
    """Seeded floors of one footprint with different interiors, and their connectors.

    >>> b = generate_building(BuildingSpec(floors=2), seed=1)
    >>> [g.shape for g in b.grids], [c[0] for c in b.connectors]
    ([(320, 600), (320, 600)], ['lift1', 'lift2', 'stairs'])
    """
    if isinstance(spec.floors, bool) or not isinstance(spec.floors, Integral) or spec.floors < 1:
        raise ParamError(f"floors must be an integer >= 1, got {spec.floors!r}")
    interiors = spec.interiors or ({},) * spec.floors
    if len(interiors) != spec.floors:
        raise ParamError(f"interiors: {len(interiors)} entries for {spec.floors} floors")
    fixed = next((k for i in interiors for k in i if k in ("width_m", "height_m", "resolution_m")), None)
    if fixed is not None:
        raise ParamError(f"interiors: {fixed} is the building's footprint, the same on every floor")
    seeds = np.random.default_rng(seed).integers(0, 2**31 - 1, size=spec.floors)
    specs = [dataclasses.replace(spec.floor, **i) for i in interiors]
    grids = tuple(generate_office(s, seed=int(k)) for s, k in zip(specs, seeds))
    corridors = [i for i, s in enumerate(specs[0].stripes()) if s.kind == "corridor"]
    if not corridors:
        raise ParamError(f"layout {specs[0].layout!r} has no corridor for the lifts and stairs")
    plan = _Plan(specs[0], np.random.default_rng(0))
    r0, r1 = plan.rows[corridors[0]]
    res = spec.floor.resolution_m
    y = (plan.height_px - (r0 + r1) / 2) * res
    width = plan.width_px * res
    connectors = (("lift1", "lift", float(spec.lift_time_s), (round(0.1 * width, 3), round(y, 3))),
                  ("lift2", "lift", float(spec.lift_time_s), (round(0.9 * width, 3), round(y, 3))),
                  ("stairs", "stairs", float(spec.stairs_time_s), (round(0.5 * width, 3), round(y, 3))))
    for grid in grids:
        for _, _, _, xy in connectors:
            r, c = grid.world_to_cell(np.asarray(xy))
            if not grid.free[r, c]:
                raise ParamError(f"connector at {xy} falls in a wall of a generated floor (the interiors' "
                                 "corridors differ)")
    return GeneratedBuilding(grids, connectors)
