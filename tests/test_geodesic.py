"""Geodesic distances: hand-checked maps, exact segment checks and a brute-force reference."""
from fractions import Fraction
from itertools import product
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.sparse import csgraph, csr_matrix

from gridplan.errors import GridplanError
from gridplan.los import (pad_blocked, pad_blocked_cone, segments_free,
                           segments_free_doubled)
from gridplan.geodesic import distance_matrix


# ---------- a slow exact reference, sharing no code with the library ----------

def ref_segment_free(free, p, q):
    """Every point of p-q in a closed free cell, by exact rational clipping against each cell."""
    h, w = free.shape
    (y0, x0), (y1, x1) = [(Fraction(a).limit_denominator(4), Fraction(b).limit_denominator(4))
                          for a, b in (p, q)]
    def crosses_interior(r, c):
        lo, hi = Fraction(0), Fraction(1)
        for a0, a1, cell in ((y0, y1, r), (x0, x1, c)):
            d = a1 - a0
            if d == 0:
                if not cell < a0 < cell + 1:
                    return False
                continue
            t0, t1 = (cell - a0) / d, (cell + 1 - a0) / d
            lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
        return lo < hi
    for r, c in product(range(-1, h + 1), range(-1, w + 1)):
        blocked = not (0 <= r < h and 0 <= c < w and free[r, c])
        if blocked and crosses_interior(r, c):
            return False
    def is_free(r, c):
        return 0 <= r < h and 0 <= c < w and free[r, c]
    # a piece lying on a grid line needs a free cell on one side of it
    if y0 == y1 and y0.denominator == 1:
        for c in range(math.floor(min(x0, x1)), math.ceil(max(x0, x1))):
            if not (is_free(int(y0) - 1, c) or is_free(int(y0), c)):
                return False
    if x0 == x1 and x0.denominator == 1:
        for r in range(math.floor(min(y0, y1)), math.ceil(max(y0, y1))):
            if not (is_free(r, int(x0) - 1) or is_free(r, int(x0))):
                return False
    return True


def ref_lengths(free, pts):
    """Dijkstra over all cell centres and all lattice points touching a free cell."""
    h, w = free.shape
    nodes = [(r + 0.5, c + 0.5) for r, c in pts]
    for i, j in product(range(h + 1), range(w + 1)):
        if any(0 <= r < h and 0 <= c < w and free[r, c] for r in (i - 1, i) for c in (j - 1, j)):
            nodes.append((float(i), float(j)))
    n = len(nodes)
    rows, cols, vals = [], [], []
    for a in range(n):
        for b in range(a + 1, n):
            if ref_segment_free(free, nodes[a], nodes[b]):
                rows.append(a), cols.append(b)
                vals.append(math.dist(nodes[a], nodes[b]))
    g = csr_matrix((vals, (rows, cols)), shape=(n, n))
    d = csgraph.dijkstra(g, directed=False, indices=np.arange(len(pts)))
    return d[:, : len(pts)]


def check_paths(free, res):
    """Every path is free segment by segment and as long as its matrix entry."""
    n = len(res.points_rc)
    for i, j in product(range(n), repeat=2):
        poly = res.path(i, j)
        if not np.isfinite(res.lengths_px[i, j]):
            assert poly.shape == (0, 2)
            continue
        assert np.allclose(poly[0], res.points_rc[i] + 0.5)
        assert np.allclose(poly[-1], res.points_rc[j] + 0.5)
        for p, q in zip(poly[:-1], poly[1:]):
            assert ref_segment_free(free, p, q), (i, j, p, q)
        assert math.isclose(np.hypot(*np.diff(poly, axis=0).T).sum(), res.lengths_px[i, j],
                            rel_tol=1e-12, abs_tol=1e-12)


# ---------- hand-checked maps ----------

def test_distance_matrix_empty_room_is_euclidean():
    """In an empty room every length is the straight-line distance."""
    free = np.ones((20, 30), bool)
    pts = np.random.default_rng(0).integers(0, [20, 30], size=(25, 2))
    res = distance_matrix(free, pts)
    assert res.exact
    euclid = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    assert np.allclose(res.lengths_px, euclid, rtol=0, atol=1e-12)


def test_distance_matrix_l_corridor():
    """An L corridor: the path bends once, at the inner corner."""
    free = np.zeros((10, 10), bool)
    free[0:3, :] = True   # top arm, rows 0-2
    free[:, 7:10] = True  # right arm, cols 7-9
    res = distance_matrix(free, [[1, 0], [9, 8]])
    # (1.5, 0.5) -> inner corner (3, 7) -> (9.5, 8.5)
    expect = math.hypot(1.5, 6.5) + math.hypot(6.5, 1.5)
    assert math.isclose(res.lengths_px[0, 1], expect, rel_tol=1e-12)
    assert res.path(0, 1).tolist() == [[1.5, 0.5], [3.0, 7.0], [9.5, 8.5]]


def test_distance_matrix_wall_with_door():
    """Two rooms and a one-cell door: the path goes through the door's two corners."""
    free = np.ones((9, 9), bool)
    free[:, 4] = False
    free[6, 4] = True  # door at row 6
    res = distance_matrix(free, [[0, 0], [0, 8]])
    expect = 2 * math.hypot(6 - 0.5, 4 - 0.5) + 1.0
    assert math.isclose(res.lengths_px[0, 1], expect, rel_tol=1e-12)
    check_paths(free, res)


def test_distance_matrix_diagonal_pinch_is_passable():
    """Two free cells that touch only at a corner are connected through it."""
    free = np.array([[1, 0], [0, 1]], bool)
    res = distance_matrix(free, [[0, 0], [1, 1]])
    assert math.isclose(res.lengths_px[0, 1], math.sqrt(2))


def test_distance_matrix_unreachable_is_inf():
    """Points in separate components get inf and an empty path, no crash."""
    free = np.ones((5, 7), bool)
    free[:, 3] = False
    res = distance_matrix(free, [[0, 0], [4, 6], [2, 1]])
    assert np.isinf(res.lengths_px[0, 1]) and np.isinf(res.lengths_px[1, 2])
    assert np.isfinite(res.lengths_px[0, 2])
    assert res.path(0, 1).shape == (0, 2)


def test_distance_matrix_duplicate_points():
    """Repeated points are 0 apart and share their other lengths."""
    free = np.ones((6, 6), bool)
    free[2:4, 2:4] = False
    res = distance_matrix(free, [[0, 0], [5, 5], [0, 0]])
    assert res.lengths_px[0, 2] == 0.0
    assert res.lengths_px[0, 1] == res.lengths_px[2, 1] == res.lengths_px[1, 2]
    check_paths(free, res)


def test_distance_matrix_grid_fallback_when_the_graph_falls_apart():
    """A U corridor whose bend corners are farther apart than the corner radius: the pair is
    routed on the grid, on a free path no shorter than the exact one."""
    free = np.zeros((20, 20), bool)
    free[0:3, :] = True
    free[:, 17:] = True
    free[17:, :] = True
    pts = np.array([[1, 0], [18, 0]])
    res = distance_matrix(free, pts, corner_radius_px=2.0)
    assert res.fallback == ((0, 1),)
    check_paths(free, res)
    exact = distance_matrix(free, pts, corner_radius_px=np.inf)
    assert res.lengths_px[0, 1] >= exact.lengths_px[0, 1] - 1e-9


@pytest.mark.parametrize("free, pts, match", [
    (np.ones((4, 4), int), [[0, 0]], "bool"),
    (np.ones((4, 4), bool), [[0.0, 0.0]], "int"),
    (np.ones((4, 4), bool), [[4, 0]], r"\[4, 0\]"),
    (np.eye(4, dtype=bool), [[0, 1]], r"\[0, 1\].*blocked"),
])
def test_distance_matrix_bad_input(free, pts, match):
    """Wrong types, points outside the map or on blocked cells raise, naming the value."""
    with pytest.raises(GridplanError, match=match):
        distance_matrix(free, np.asarray(pts))


# ---------- random maps against the reference ----------

maps = st.integers(3, 6).flatmap(lambda h: st.integers(3, 6).flatmap(lambda w: st.tuples(
    st.lists(st.booleans(), min_size=h * w, max_size=h * w).map(
        lambda v: np.array(v).reshape(h, w)),
    st.integers(0, 2**31))))


@settings(max_examples=40, deadline=None)
@given(maps)
def test_segments_free_matches_exact_reference(case):
    """The integer march agrees with exact rational clipping on random segments."""
    free, seed = case
    h, w = free.shape
    rng = np.random.default_rng(seed)
    p = rng.integers(0, [2 * h + 1, 2 * w + 1], size=(30, 2)) / 2.0
    q = rng.integers(0, [2 * h + 1, 2 * w + 1], size=(30, 2)) / 2.0
    q[:10, 0] = p[:10, 0]  # axis-aligned ones, often on grid lines
    q[10:15, 1] = p[10:15, 1]
    got = segments_free(free, p, q)
    want = [ref_segment_free(free, a, b) and _endpoint_free(free, a) and _endpoint_free(free, b)
            for a, b in zip(p, q)]
    assert got.tolist() == want


@settings(max_examples=40, deadline=None)
@given(maps)
def test_cone_skips_give_the_same_flags(case):
    """The longer forward-cone skips change no flag of the march (small maps, and a sparse
    40x60 one where the skips are long)."""
    free, seed = case
    rng = np.random.default_rng(seed)
    if seed % 2:
        free = rng.random((40, 60)) > rng.uniform(0.01, 0.1)
    h, w = free.shape
    a2 = rng.integers(0, [2 * h + 1, 2 * w + 1], size=(200, 2))
    b2 = rng.integers(0, [2 * h + 1, 2 * w + 1], size=(200, 2))
    cheb = segments_free_doubled(*pad_blocked(free), a2, b2)
    cone = segments_free_doubled(*pad_blocked_cone(free), a2, b2)
    assert cone.tolist() == cheb.tolist()


def _endpoint_free(free, p):
    h, w = free.shape
    rows = {math.floor(p[0] - 1e-9), math.floor(p[0])}
    cols = {math.floor(p[1] - 1e-9), math.floor(p[1])}
    return any(0 <= r < h and 0 <= c < w and free[r, c] for r in rows for c in cols)


@settings(max_examples=25, deadline=None)
@given(maps)
def test_distance_matrix_matches_brute_force(case):
    """Exact mode equals Dijkstra over every corner and cell centre; paths are valid."""
    free, seed = case
    cells = np.argwhere(free)
    if len(cells) < 2:
        return
    rng = np.random.default_rng(seed)
    pts = cells[rng.choice(len(cells), size=min(4, len(cells)), replace=False)]
    res = distance_matrix(free, pts)
    want = ref_lengths(free, pts)
    assert np.array_equal(np.isinf(res.lengths_px), np.isinf(want))
    fin = np.isfinite(want)
    assert np.allclose(res.lengths_px[fin], want[fin], rtol=1e-12, atol=1e-12)
    assert np.array_equal(res.lengths_px, res.lengths_px.T)
    check_paths(free, res)


@settings(max_examples=15, deadline=None)
@given(maps)
def test_distance_matrix_radius_limited_is_upper_bound(case):
    """With a small corner radius the lengths are real paths, never below the true ones."""
    free, seed = case
    cells = np.argwhere(free)
    if len(cells) < 2:
        return
    rng = np.random.default_rng(seed)
    pts = cells[rng.choice(len(cells), size=min(4, len(cells)), replace=False)]
    res = distance_matrix(free, pts, corner_radius_px=1.5)
    want = ref_lengths(free, pts)
    assert np.array_equal(np.isinf(res.lengths_px), np.isinf(want))
    fin = np.isfinite(want)
    assert np.all(res.lengths_px[fin] >= want[fin] - 1e-9)
    check_paths(free, res)
