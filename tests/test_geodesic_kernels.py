"""The numba kernels of the geodesic stage against the NumPy / scipy code they replaced, and
BP's local split test against the components it saves."""
import importlib

import cv2
import numpy as np
import pytest
from scipy.sparse import coo_matrix, csgraph, random as sparse_random
from scipy.spatial import cKDTree

from gridplan.geodesic._corners import find_corners
from gridplan.geodesic._shortcut import taut_trees
from gridplan.geodesic._trees import shortest_trees, tree_nodes
from gridplan.geodesic._visgraph import _TANGENT, _corner_pairs, _sign_code
from gridplan.kernels.geodesic_numba import segments_free_pairs
from gridplan.los import pad_blocked, pad_blocked_cone, segments_free_doubled
from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.placement import place
from gridplan.placement._regions import Region, still_one
from gridplan.workspace import make_workspace

SEEDS = range(12)


def _map(seed, shape=(40, 60)):
    rng = np.random.default_rng(seed)
    return rng.random(shape) > rng.uniform(0.02, 0.3)


def _graph(seed, n=60, ties=True):
    """A random symmetric graph, some of it disconnected; with ``ties``, equal path lengths."""
    g = sparse_random(n, n, density=0.06, random_state=seed, format="csr")
    g.data = np.round(g.data * 10, 1) + 0.1 if ties else g.data + 0.1
    return (g + g.T).tocsr()


@pytest.mark.parametrize("seed", SEEDS)
def test_segments_free_pairs_equals_the_numpy_march(seed):
    free = _map(seed)
    rng = np.random.default_rng(seed)
    a2 = rng.integers(0, [81, 121], size=(400, 2))
    b2 = rng.integers(0, [81, 121], size=(400, 2))
    b2[:40, 0] = a2[:40, 0]  # along grid lines and zero length
    b2[40:60] = a2[40:60]
    for skips in (pad_blocked(free), pad_blocked_cone(free)):
        want = segments_free_doubled(*skips, a2, b2)
        assert segments_free_pairs(*skips, a2, b2).tolist() == want.tolist()


@pytest.mark.parametrize("seed", SEEDS)
def test_shortest_trees_equal_scipy(seed):
    """Distances as scipy's; each predecessor chain is a shortest path; a stopped tree still
    has every point after its source."""
    g = _graph(seed)
    n_points = 25
    src = np.arange(n_points)
    full = csgraph.dijkstra(g, directed=True, indices=src)
    want = full[:, :n_points]
    dist, pred = shortest_trees(g, src, n_points)
    assert np.array_equal(np.isinf(dist), np.isinf(want))
    assert np.allclose(dist[np.isfinite(want)], want[np.isfinite(want)], rtol=1e-12)
    for s in src:
        for j in np.flatnonzero(np.isfinite(want[s])):
            if j != s:
                assert np.isclose(dist[s, j], full[s, pred[s, j]] + g[pred[s, j], j], rtol=1e-12)
    part, _ = shortest_trees(g, src, n_points, stop_px=-1.0)
    upper = np.triu(np.ones((n_points, n_points), bool))
    assert np.array_equal(part[upper], dist[upper])


@pytest.mark.parametrize("seed", SEEDS)
def test_tree_nodes_are_the_nodes_on_paths_to_points(seed):
    """The marked nodes: exactly those on tree paths to the points within the limit (no ties:
    one shortest-path tree)."""
    g = _graph(seed, ties=False)
    n_points, limit = 20, 6.0
    src = np.arange(0, n_points, 3)
    keep = tree_nodes(g, src, n_points, limit)
    dist, pred = csgraph.dijkstra(g, directed=True, indices=src, limit=limit, return_predecessors=True)
    want = np.zeros(g.shape[0], bool)
    for row, s in enumerate(src):
        want[s] = True
        for j in np.flatnonzero(np.isfinite(dist[row, :n_points])):
            while j != s:
                want[j] = True
                j = pred[row, j]
    assert np.array_equal(keep, want)
    assert want.sum() > len(src)


def _taut_reference(skips, xy2, pred, s, j):
    """The rule, one path at a time: bends from the root down."""
    path = [j]
    while path[-1] != s:
        path.append(pred[s, path[-1]])
    path = path[::-1]
    anchor = {path[0]: path[0]}
    for u, v in zip(path[:-1], path[1:]):
        a = anchor[u]
        sees = u != s and segments_free_doubled(*skips, xy2[a][None], xy2[v][None])[0]
        anchor[v] = a if sees else u
    poly = [j]
    while poly[-1] != s:
        poly.append(anchor[poly[-1]])
    return float(np.hypot(*np.diff(xy2[poly] / 2.0, axis=0).T).sum())


@pytest.mark.parametrize("seed", SEEDS[:6])
def test_taut_trees_equal_the_rule_path_by_path(seed):
    free = _map(seed, (30, 30))
    rng = np.random.default_rng(seed)
    cells = np.argwhere(free)
    pts = np.unique(cells[rng.choice(len(cells), 12, replace=False)], axis=0)
    corners = find_corners(free).ij
    xy2 = np.concatenate([2 * pts + 1, 2 * corners]).astype(np.int64)
    tree = cKDTree(xy2 / 2.0)
    a, b = tree.query_pairs(3.0, output_type="ndarray").T
    skips = pad_blocked(free)
    ok = segments_free_doubled(*skips, xy2[a], xy2[b])
    a, b = a[ok], b[ok]
    w = 0.5 * np.hypot(*(xy2[a] - xy2[b]).T)
    g = coo_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(len(xy2),) * 2).tocsr()
    n = len(pts)
    dist, pred = shortest_trees(g, np.arange(n), n)
    wanted = np.isfinite(dist) & ~np.eye(n, dtype=bool)
    _, lengths = taut_trees(*skips, xy2, pred, wanted)
    assert np.isinf(lengths[~wanted]).all()
    for s, j in zip(*np.nonzero(wanted)):
        want = _taut_reference(skips, xy2, pred, s, j)
        assert np.isclose(lengths[s, j], want, rtol=1e-12)
        assert lengths[s, j] <= dist[s, j] + 1e-9


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("radius_px", [4.0, np.inf])
def test_corner_pairs_equal_the_vectorised_candidates(seed, radius_px):
    """The bucketed kernel finds the pairs the former code did: all pairs within the radius,
    taut at both ends (table look-up), free."""
    free = _map(seed, (24, 36))
    corners = find_corners(free)
    skips = pad_blocked_cone(free)
    got = _corner_pairs(*skips, corners, radius_px)
    k = len(corners.ij)
    if np.isfinite(radius_px):
        ia, ib = cKDTree(corners.ij).query_pairs(radius_px, output_type="ndarray").T
    else:
        ia, ib = np.triu_indices(k, 1)
    y, x = corners.ij.T
    quad9 = 9 * _sign_code(*corners.quadrant.astype(np.int32).T)
    d = _sign_code(y[ib] - y[ia], x[ib] - x[ia])
    ok = _TANGENT[quad9[ia] + d] & _TANGENT[quad9[ib] + 8 - d]
    ia, ib = ia[ok], ib[ok]
    ok = segments_free_doubled(*skips, 2 * corners.ij[ia], 2 * corners.ij[ib])
    want = {(int(a), int(b)) for a, b in zip(ia[ok], ib[ok])}
    assert {(min(a, b), max(a, b)) for a, b in got.tolist()} == want
    assert len(got) == len(want)


@pytest.mark.parametrize("seed", range(40))
def test_still_one_never_misses_a_split(seed):
    """Windows taken out of one component: True only when one component is left."""
    rng = np.random.default_rng(seed)
    mask = rng.random((50, 70)) > 0.25
    n, labels = cv2.connectedComponents(mask.view(np.uint8), connectivity=8)
    big = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    mask = labels == big
    region = Region(3, 5, mask.copy())  # offsets: boxes come in map coordinates
    boxes = []
    for _ in range(rng.integers(1, 4)):
        r, c, s = rng.integers(0, 50), rng.integers(0, 70), rng.integers(1, 8)
        region.mask[max(r - s, 0):r + s + 1, max(c - s, 0):c + s + 1] &= rng.random((min(r + s + 1, 50) - max(r - s, 0), min(c + s + 1, 70) - max(c - s, 0))) > 0.7
        boxes.append((max(r - s, 0) + 3, r + s + 4, max(c - s, 0) + 5, c + s + 6))
    parts, _ = cv2.connectedComponents(region.mask.view(np.uint8), connectivity=8)
    if still_one(region, boxes, margin=int(rng.integers(1, 10))):
        assert parts - 1 == 1


@pytest.mark.parametrize("seed", [0, 1])
def test_bp_same_guards_without_the_local_split_test(monkeypatch, seed):
    """The local test only saves components: on a generated office (corridors that split as
    they are covered) BP places the same guards with every region's components computed, and
    the test answered for many regions."""
    bp = importlib.import_module("gridplan.placement.bp")
    spec = OfficeSpec(width_m=32.0, height_m=32.0, layout="RCRRCR", resolution_m=0.1, n_cross_corridors=2)
    ws = make_workspace(generate_office(spec, seed=seed))
    answered = []
    real = bp.still_one
    monkeypatch.setattr(bp, "still_one", lambda *a: answered.append(real(*a)) or answered[-1])
    fast = place(ws, range_m=3.0, method="bp", seed=3)
    monkeypatch.setattr(bp, "still_one", lambda *a: False)
    slow = place(ws, range_m=3.0, method="bp", seed=3)
    assert np.array_equal(fast.guards_rc, slow.guards_rc)
    assert sum(answered) >= 10
