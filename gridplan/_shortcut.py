"""Taut paths out of a Dijkstra tree: greedy line-of-sight shortcuts over each path's nodes."""
from __future__ import annotations

import numpy as np

from gridplan._los import segments_free_doubled


def shortcut_paths(skip, skip_t, xy2, pred, src, dst):
    """For each pair k (tree ``src[k]``, node ``dst[k]``, reachable), walk from ``dst`` towards
    ``src`` and keep a node only where the next one is out of free sight of the last kept node.

    Returns ``(lengths, chains)``: the shortened lengths (cells) and, per pair, the kept node
    indices from ``src`` to ``dst``. Never longer than the tree path (triangle inequality).
    """
    m = src.size
    kept_pair, kept_node = [np.arange(m)], [dst.copy()]
    anchor, cand = dst.copy(), pred[src, dst].astype(np.int64)
    active = np.arange(m)
    while active.size:
        done = cand[active] == src[active]
        kept_pair.append(active[done])
        kept_node.append(src[active[done]])
        active = active[~done]
        if not active.size:
            break
        nxt = pred[src[active], cand[active]].astype(np.int64)
        ok = segments_free_doubled(skip, skip_t, xy2[anchor[active]], xy2[nxt])
        stuck = active[~ok]
        kept_pair.append(stuck)
        kept_node.append(cand[stuck])
        anchor[stuck] = cand[stuck]
        cand[active] = nxt
    pair = np.concatenate(kept_pair)
    node = np.concatenate(kept_node)
    order = np.lexsort((-np.arange(pair.size), pair))  # per pair: src first, dst last
    pair, node = pair[order], node[order]
    seg = xy2[node[1:]] - xy2[node[:-1]]
    same = pair[1:] == pair[:-1]
    lengths = np.bincount(pair[1:][same], weights=0.5 * np.hypot(*seg[same].T), minlength=m)
    starts = np.searchsorted(pair, np.arange(m + 1))
    return lengths, [node[starts[k]:starts[k + 1]] for k in range(m)]
