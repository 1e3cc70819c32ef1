"""Grid paths for the rare pair that a reduced corner graph cannot connect."""
from __future__ import annotations

import numpy as np
from skimage.graph import MCP_Geometric

from gridplan.los import pad_blocked, segments_free_doubled

_LOOKAHEAD = 512


def string_pull(skips, cells_rc: np.ndarray) -> np.ndarray:
    """Greedy shortcut of a chain of 8-adjacent free cells: from each kept vertex, jump to the
    farthest of the next ``_LOOKAHEAD`` cells in free line of sight (``skips``: the skip grids
    of :func:`gridplan.los.pad_blocked`). Returns the kept cell centres (float (k, 2))."""
    blocked, blocked_t = skips
    c2 = 2 * np.asarray(cells_rc, dtype=np.int64) + 1
    keep = [0]
    while keep[-1] < len(c2) - 1:
        a = keep[-1]
        later = np.arange(a + 1, min(a + 1 + _LOOKAHEAD, len(c2)))
        ok = segments_free_doubled(blocked, blocked_t, np.repeat(c2[a:a + 1], later.size, 0),
                                   c2[later])
        keep.append(int(later[np.nonzero(ok)[0].max()]))  # the next cell is always in sight
    return c2[keep] / 2.0


def grid_path(free: np.ndarray, start_rc: np.ndarray, targets_rc: np.ndarray,
              skips=None) -> list:
    """String-pulled 8-connected shortest paths from ``start_rc`` to each target cell
    (``skips``: ``pad_blocked(free)`` or the like, if already at hand)."""
    skips = pad_blocked(free) if skips is None else skips
    cost = np.where(free, 1.0, np.inf)
    mcp = MCP_Geometric(cost, fully_connected=True)
    mcp.find_costs([tuple(start_rc)], [tuple(t) for t in targets_rc])
    return [string_pull(skips, np.asarray(mcp.traceback(tuple(t)))) for t in targets_rc]
