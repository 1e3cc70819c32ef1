"""The three guard rules of Boundary Placement (ALGORITHMS.md section 5, steps 3 and 4).

Each rule proposes one guard for a region (``_regions.Region``, its uncovered cells) and adds
it to the ``CoverState``; it returns False when it has no proposal (BP then falls back to an
RDS step, which always makes progress). Distances to guards are Euclidean *(ours)*.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gridplan.certify import crossed_cells, exact_visible
from gridplan.placement._paths import last_segment_to_nearest_guard
from gridplan.placement._regions import Region
from gridplan.placement._state import CoverState, border_of


def _region_gains(state: CoverState, region: Region, candidates: np.ndarray):
    """Kernel gains counted inside the region only (its cells are uncovered ones), and the
    candidates' packed windows; the region is read in its bounding box, so the cost does not
    grow with the map (a map-sized coverage mask per call made BP quadratic on large maps)."""
    return state.kernel.gains_in(candidates, region.mask, (region.r0, region.c0))


def _add(state: CoverState, guard, window, seen_rc=None) -> None:
    """Add the guard; ``seen_rc`` (a cell the guard sees by the exact test) is counted too."""
    window = window.copy()
    if seen_rc is not None:
        window[tuple(np.asarray(seen_rc) - guard + state.radius_px)] = True
    state.add_guard(guard, window)


def _sum_two_nearest(guards_rc: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Sum of the Euclidean distances (cells) from each cell to its two nearest guards."""
    if len(guards_rc) == 0:
        return np.zeros(len(cells))
    k = min(2, len(guards_rc))
    d, _ = cKDTree(guards_rc).query(cells, k=k)
    return d.reshape(len(cells), k).sum(axis=1)


def small_region_rule(state: CoverState, region: Region, rng: np.random.Generator, k: int) -> bool:
    """One guard that sees the whole region (by the kernel), as close as possible to its two
    nearest guards; when no candidate sees all of it, the one that sees most (then closest).

    Candidates: cells of the configuration space that see the region cell nearest to its
    centroid; the k/2 closest to the guards plus k/2 random ones.
    """
    cells = region.cells()
    q = cells[int(np.argmin(((cells - cells.mean(axis=0)) ** 2).sum(axis=1)))]
    pool = state.cspace_cells_seeing(q)
    if len(pool) == 0:
        return False
    pool = pool[rng.permutation(len(pool))[: 20 * k]]
    closeness = _sum_two_nearest(np.array(state.guards).reshape(-1, 2), pool)
    nearest = np.argsort(closeness, kind="stable")[: k // 2]
    others = np.setdiff1d(np.arange(len(pool)), nearest)[: k - len(nearest)]
    pick = np.concatenate([nearest, others])
    candidates, closeness = pool[pick], closeness[pick]
    gains, packed = _region_gains(state, region, candidates)
    best = int(np.lexsort((closeness, -np.minimum(gains, region.area)))[0])
    _add(state, candidates[best], packed[best], seen_rc=q)
    return True


def _nearest_cspace_cell(state: CoverState, rc) -> np.ndarray | None:
    r, c = int(rc[0]), int(rc[1])
    radius = 4
    while radius <= 4 * state.radius_px + 4:
        (rs, cs), _ = state.clip((r, c), radius)
        local = np.argwhere(state.cspace[rs, cs]) + (rs.start, cs.start)
        if len(local):
            return local[int(np.argmin(((local - (r, c)) ** 2).sum(axis=1)))]
        radius *= 2
    return None


def arc_rule(state: CoverState, region: Region, rng: np.random.Generator) -> bool:
    """A random border cell g of the region; the circle of radius 2d around g; the midpoint c
    of its longest arc inside the region; the guard at the middle of g-c (nearest cell of the
    configuration space). Without an arc, c is the region cell farthest from g within 2d."""
    border = np.argwhere(border_of(region.mask)) + (region.r0, region.c0)
    g = border[rng.integers(len(border))]
    two_d = 2.0 * state.range_px
    # only the region's cells within 2d + 1 of g can be on the circle or within 2d: the same
    # cells in the same order as over the whole region, at the cost of that square
    reach = int(np.ceil(two_d)) + 1
    r0, c0 = max(int(g[0]) - reach - region.r0, 0), max(int(g[1]) - reach - region.c0, 0)
    near = region.mask[r0 : int(g[0]) + reach + 1 - region.r0, c0 : int(g[1]) + reach + 1 - region.c0]
    cells = np.argwhere(near) + (region.r0 + r0, region.c0 + c0)
    offset = cells - g
    dist = np.hypot(offset[:, 0], offset[:, 1])
    on_circle = np.abs(dist - two_d) <= 0.75
    if on_circle.any():
        c = _arc_midpoint(g, cells[on_circle], two_d)
    else:
        within = np.flatnonzero(dist <= two_d)
        c = cells[within[int(np.argmax(dist[within]))]]
    guard = _nearest_cspace_cell(state, np.round((g + c) / 2.0))
    if guard is None:
        return False
    _add(state, guard, state.kernel.windows(guard[None])[0])
    return True


def _arc_midpoint(g: np.ndarray, circle_cells: np.ndarray, radius_px: float) -> np.ndarray:
    """The middle cell (by angle) of the longest run of circle cells around g."""
    offset = circle_cells - g
    angle = np.arctan2(offset[:, 0], offset[:, 1])
    order = np.argsort(angle)
    angle = angle[order]
    gaps = np.diff(np.concatenate([angle, angle[:1] + 2 * np.pi]))
    breaks = np.flatnonzero(gaps > 2.0 / radius_px)  # more than about two cells apart
    if len(breaks) == 0:
        return circle_cells[order[len(order) // 2]]
    starts = (breaks + 1) % len(angle)
    lengths = (np.roll(breaks, -1) - breaks) % len(angle)
    lengths[lengths == 0] = len(angle)
    i = int(np.argmax(lengths))
    return circle_cells[order[(starts[i] + lengths[i] // 2) % len(angle)]]


def path_rule(state: CoverState, region: Region, rng: np.random.Generator, n_samples: int) -> bool:
    """A random region border cell p next to covered (not blocked) space; the shortest path
    from the nearest guard to p; of the cells along its last segment v(n-1)-p (within range of
    p), the one whose kernel window covers most of the region."""
    H, W = state.shape
    cells = region.cells()
    covered_next = np.zeros(len(cells), dtype=bool)
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        r, c = cells[:, 0] + dr, cells[:, 1] + dc
        ok = (r >= 0) & (r < H) & (c >= 0) & (c < W)
        hit = np.zeros(len(cells), dtype=bool)
        hit[ok] = state.targets[r[ok], c[ok]] & ~state.uncovered[r[ok], c[ok]]
        covered_next |= hit
    if not covered_next.any():
        return False
    p = cells[rng.choice(np.flatnonzero(covered_next))]
    guards = np.array(state.guards).reshape(-1, 2)
    v = last_segment_to_nearest_guard(state.cspace, p, guards, state.radius_px)
    if v is None:
        return False
    segment = crossed_cells(*(p - v)) + v
    segment = segment[((segment - p) ** 2).sum(axis=1) <= state.range_px**2]
    segment = segment[state.cspace[segment[:, 0], segment[:, 1]]]
    if len(segment) == 0:
        return False
    pick = np.unique(np.linspace(0, len(segment) - 1, min(n_samples, len(segment))).round().astype(int))
    candidates = segment[pick]
    gains, packed = _region_gains(state, region, candidates)
    best = int(np.argmax(gains))
    guard = candidates[best]
    sees_p = exact_visible(state.free, guard, p, state.range_px)
    _add(state, guard, packed[best], seen_rc=p if sees_p else None)
    return True
