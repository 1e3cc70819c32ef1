"""Placement state shared by the methods: guards so far and the uncovered target cells.

Guard windows are kernel windows completed exactly at their shadow edges
(``_exact.complete_window``), so they stay subsets of the exact windows. The uncovered set lives twice: packed
along the rows with the window margin (``Coverage``, for batched gains) and as a plain mask
(``uncovered``, for sampling), updated together by ``add_guard``. ``border`` (uncovered
cells with a 4-neighbour that is covered, blocked or off the map) is kept up to date locally.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> from gridplan.workspace import make_workspace
>>> st = CoverState(make_workspace(GridMap.from_array(np.ones((4, 4), bool), resolution_m=1.0)), 5.0)
>>> st.add_guard((1, 1), st.kernel.windows([(1, 1)])[0]); int(st.uncovered.sum())
0
"""
from __future__ import annotations

import numpy as np

from gridplan.placement._exact import complete_window, pad_free
from gridplan.visibility import Coverage, VisibilityKernel
from gridplan.workspace import Workspace

def border_of(mask: np.ndarray, region=None) -> np.ndarray:
    """Cells of ``mask`` (within ``region``, a (rows, cols) pair of slices; default all) with a
    4-neighbour outside ``mask`` or off the array; returns an array of the region's shape.

    >>> border_of(np.ones((3, 3), bool)).astype(int).tolist()
    [[1, 1, 1], [1, 0, 1], [1, 1, 1]]
    """
    H, W = mask.shape
    rs, cs = region if region is not None else (slice(0, H), slice(0, W))
    r0, r1, c0, c1 = rs.start, rs.stop, cs.start, cs.stop
    pad = np.zeros((r1 - r0 + 2, c1 - c0 + 2), dtype=bool)
    pad[max(1 - r0, 0) : pad.shape[0] - max(r1 + 1 - H, 0), max(1 - c0, 0) : pad.shape[1] - max(c1 + 1 - W, 0)] = (
        mask[max(r0 - 1, 0) : min(r1 + 1, H), max(c0 - 1, 0) : min(c1 + 1, W)]
    )
    all_in = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    return pad[1:-1, 1:-1] & ~all_in


class WindowGeometry:
    """One workspace at one range: its masks, the visibility kernel, and where a guard's
    window of radius ``radius_px`` lies on the map (what ``repair`` needs of a state)."""

    def __init__(self, workspace: Workspace, range_px: float):
        self.workspace = workspace
        self.free = workspace.sight_free
        self.targets = workspace.targets
        self.cspace = workspace.cspace
        self.range_px = float(range_px)
        self.kernel = VisibilityKernel(self.free, self.range_px)
        self.radius_px = self.kernel.radius_px

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    def clip(self, rc, radius: int | None = None):
        """(map slice, window slice) of the square of ``radius`` (default R) around ``rc``."""
        R = self.radius_px if radius is None else radius
        H, W = self.shape
        r, c = int(rc[0]), int(rc[1])
        r0, r1, c0, c1 = max(r - R, 0), min(r + R + 1, H), max(c - R, 0), min(c + R + 1, W)
        return (slice(r0, r1), slice(c0, c1)), (slice(r0 - r + R, r1 - r + R), slice(c0 - c + R, c1 - c + R))

    def cells_in_window(self, rc, window: np.ndarray) -> np.ndarray:
        """Map cells (int (n, 2)) of a window centred on ``rc``."""
        local = np.argwhere(window)
        return local + np.asarray(rc, dtype=np.int64) - self.radius_px


class CoverState(WindowGeometry):
    """Guards placed so far on one workspace and range, and what they leave uncovered."""

    def __init__(self, workspace: Workspace, range_px: float):
        super().__init__(workspace, range_px)
        self.coverage = Coverage(self.targets, self.radius_px)
        self.padded_free = pad_free(self.free, self.range_px)
        self.uncovered = np.array(self.targets, dtype=bool)
        self.border = border_of(self.uncovered)
        self.guards: list[tuple[int, int]] = []
        self.windows: list[np.ndarray] = []
        self._guard_index: dict[tuple[int, int], int] = {}
        self.deferred: list[tuple[int, int]] = []
        self.changed: list[tuple[int, int, int, int]] = []  # (r0, r1, c0, c1): where uncovered shrank

    def cspace_cells_seeing(self, rc, window=None) -> np.ndarray:
        """Configuration-space cells (int (n, 2)) that the kernel says see cell ``rc``
        (visibility is symmetric, so these are the cells ``rc`` sees); ``window``: the kernel
        window of ``rc`` when known already."""
        if window is None:
            window = self.kernel.windows(np.asarray(rc, dtype=np.int64)[None])[0]
        ms, ws = self.clip(rc)
        sees = np.zeros_like(window)
        sees[ws] = window[ws] & self.cspace[ms]
        return self.cells_in_window(rc, sees)

    def add_guard(self, rc, window: np.ndarray, *, exact: bool = False) -> None:
        """Place a guard at ``rc`` that covers the cells of ``window`` (centred on ``rc``; a
        kernel window, completed here at its shadow edges, or an ``exact`` one)."""
        rc = (int(rc[0]), int(rc[1]))
        window = np.asarray(window, dtype=bool)
        if not exact:
            window = complete_window(self.padded_free, rc, window, self.range_px)
        self.coverage.subtract(rc, window)
        self._remove(rc, window)
        if rc in self._guard_index:  # a rule proposed a cell that is a guard already: one guard
            i = self._guard_index[rc]
            self.windows[i] = self.windows[i] | window
            return
        self._guard_index[rc] = len(self.guards)
        self.guards.append(rc)
        self.windows.append(window)

    def keep_guards(self, indices) -> None:
        """Keep only the guards at ``indices`` (in that order) with their windows; the
        uncovered set is left as it is (the caller keeps the union of the claims)."""
        self.guards = [self.guards[i] for i in indices]
        self.windows = [self.windows[i] for i in indices]
        self._guard_index = {rc: i for i, rc in enumerate(self.guards)}

    def drop(self, rc) -> None:
        """Take one target cell out of the uncovered set without a guard (left to the repair)."""
        rc = (int(rc[0]), int(rc[1]))
        size = 2 * self.radius_px + 1
        window = np.zeros((size, size), dtype=bool)
        window[self.radius_px, self.radius_px] = True
        self.coverage.subtract(rc, window)
        self._remove(rc, window)
        self.deferred.append(rc)

    def _remove(self, rc, window):
        ms, ws = self.clip(rc)
        self.uncovered[ms] &= ~window[ws]
        self.changed.append((ms[0].start, ms[0].stop, ms[1].start, ms[1].stop))
        grown, _ = self.clip(rc, self.radius_px + 1)
        self.border[grown] = border_of(self.uncovered, grown)
