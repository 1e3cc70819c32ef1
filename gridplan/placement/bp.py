"""Boundary Placement (ALGORITHMS.md section 5; paper section 2.2).

1. Cover boundary: the contour (opencv) of ``D >= d_b``, ``D`` the distance to the nearest
   wall; internal regions are the components of ``D > d_b`` inside it, external ones the rest.
2. Boundary: random uncovered boundary cells become guards until the boundary is covered.
3. Internal regions, one by one (a part that splits off is covered on its own): small ones
   (area below ``small_region_factor * pi * range^2``) get one guard seeing them close to
   their two nearest guards; large ones the 2d-circle/arc rule.
4. External regions: large ones as in 3; small ones the shortest-path rule.
5. Crumbs *(ours)*: parts of fewer than ``crumb_cells`` cells (raster effects: the thin
   shadows of scan specks) are left to RDS steps after 4 (ALGORITHMS.md section 5, step 5),
   which pick the guard by its gain over all of them instead of one crumb at a time.
Then ``place`` certifies exactly and repairs. Whenever a rule has no proposal or makes no
progress on a region, one RDS step on a border cell of the region does (it always covers at
least that cell).

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> from gridplan.placement import place
>>> hall = GridMap.from_array(np.ones((20, 60), bool), resolution_m=0.1)
>>> p = place(hall, range_m=1.0, method="bp", seed=0)
>>> p.coverage_fraction, list(p.phase_s)[:4]
(1.0, ['setup', 'boundary', 'internal', 'external'])
"""
from __future__ import annotations

import logging
import math
import time

import cv2
import numpy as np

from gridplan.placement._bp_rules import arc_rule, path_rule, small_region_rule
from gridplan.placement._regions import components, still_one
from gridplan.placement._registry import register
from gridplan.placement._state import CoverState, border_of
from gridplan.placement.params import DEFAULT_MAX_D_B_M, BPParams  # noqa: F401  (re-export; defined without JAX)
from gridplan.placement.rds import cover_by_rds, random_cell, rds_step

log = logging.getLogger(__name__)

def cover_boundary(reachable: np.ndarray, distance_px: np.ndarray, d_b_px: float):
    """(boundary, internal): the contour cells of ``D >= d_b`` and the cells inside it."""
    inside = reachable & (distance_px >= d_b_px - 1e-6)
    contours, _ = cv2.findContours(inside.astype(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    drawn = np.zeros(inside.shape, dtype=np.uint8)
    cv2.drawContours(drawn, contours, -1, 1, thickness=1)
    boundary = drawn.view(bool) & inside
    return boundary, inside & ~boundary


def _cover_boundary_cells(state: CoverState, boundary: np.ndarray, rng: np.random.Generator) -> None:
    """Random uncovered boundary cells become guards until none is left.

    Taking the next uncovered cell of one random permutation is the same as drawing a random
    uncovered cell each time; windows are computed 32 at a time ahead of use.
    """
    cells = np.argwhere(boundary & state.cspace)
    cells = cells[rng.permutation(len(cells))]
    i = 0
    while i < len(cells):
        batch = []
        while i < len(cells) and len(batch) < 32:
            if state.uncovered[cells[i, 0], cells[i, 1]]:
                batch.append(cells[i])
            i += 1
        if not batch:
            return
        for cell, window in zip(batch, state.kernel.windows(np.array(batch))):
            if state.uncovered[cell[0], cell[1]]:
                state.add_guard(cell, window)


def _cover_regions(state: CoverState, phase_mask: np.ndarray, rng, params: BPParams, *, external: bool) -> None:
    """Cover the uncovered cells of ``phase_mask`` region by region (parts that split off are
    pushed back and covered on their own)."""
    small_area = params.small_region_factor * math.pi * state.range_px**2
    stack = _one_each(components(state.uncovered & phase_mask), state)
    stack = [stack[i] for i in rng.permutation(len(stack))]
    while stack:
        region = stack.pop()
        region.mask &= state.uncovered[region.box]
        if region.area < params.crumb_cells:  # so is every part of it: all left to the crumbs
            continue
        if region.connected_at < 0 or not still_one(region, state.changed[region.connected_at:], state.radius_px):
            parts = _one_each(components(region.mask, region.r0, region.c0), state)
            if len(parts) != 1:
                stack.extend(parts)
                continue
        region.connected_at = len(state.changed)
        before = region.area
        if before < params.crumb_cells:
            continue
        if before >= small_area:
            placed = arc_rule(state, region, rng)
        elif external:
            placed = path_rule(state, region, rng, params.segment_samples)
        else:
            placed = small_region_rule(state, region, rng, params.k)
        if not placed or np.count_nonzero(region.mask & state.uncovered[region.box]) == before:
            border = np.zeros(state.shape, dtype=bool)
            border[region.box] = border_of(region.mask)
            rds_step(state, random_cell(border, rng), rng, params.k)
        stack.append(region)


def _one_each(parts, state: CoverState):
    """Fresh components, marked as one component each as of the state's change log."""
    for part in parts:
        part.connected_at = len(state.changed)
    return parts


class BP:
    """The registry entry for Boundary Placement."""

    name = "bp"
    params_type = BPParams

    def run(self, state: CoverState, params: BPParams, rng: np.random.Generator) -> dict[str, float]:
        res = state.workspace.grid.resolution_m
        d_b_px = params.d_b_for(state.range_px * res) / res
        phase_s = {}
        start = time.perf_counter()
        distance_px = state.workspace.distance_to_wall_m / res
        boundary, internal = cover_boundary(state.targets, distance_px, d_b_px)
        _cover_boundary_cells(state, boundary, rng)
        n_boundary = len(state.guards)
        phase_s["boundary"] = time.perf_counter() - start
        start = time.perf_counter()
        _cover_regions(state, internal, rng, params, external=False)
        n_internal = len(state.guards) - n_boundary
        phase_s["internal"] = time.perf_counter() - start
        start = time.perf_counter()
        _cover_regions(state, state.targets & ~internal, rng, params, external=True)
        n_external = len(state.guards) - n_boundary - n_internal
        phase_s["external"] = time.perf_counter() - start
        start = time.perf_counter()
        cover_by_rds(state, rng, params.k)  # the crumbs (with crumb_cells = 0 a safety net only)
        phase_s["crumbs"] = time.perf_counter() - start
        log.info("bp: d_b %.1f px; %d boundary, %d internal, %d external, %d crumb guards, %d dropped", d_b_px,
                 n_boundary, n_internal, n_external, len(state.guards) - n_boundary - n_internal - n_external,
                 len(state.deferred))
        return phase_s


register(BP())
