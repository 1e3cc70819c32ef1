"""The exact visibility relation and the coverage certificate."""
import numpy as np

from gridplan.certify import certify, crossed_cells, exact_visible, exact_window


def test_crossed_cells_corner_touch_is_not_a_crossing():
    """A diagonal through a grid corner crosses only the diagonal cells."""
    assert crossed_cells(2, 2).tolist() == [[0, 0], [1, 1], [2, 2]]
    assert crossed_cells(1, 3).tolist() == [[0, 0], [0, 1], [1, 2], [1, 3]]


def test_crossed_cells_are_symmetric_under_reversal():
    """The cells crossed from g to q are those crossed from q to g (visibility is symmetric)."""
    for dr, dc in [(3, 7), (-4, 5), (6, -1), (0, -5), (5, 5)]:
        forward = {tuple(c) for c in crossed_cells(dr, dc)}
        backward = {(dr + r, dc + c) for r, c in crossed_cells(-dr, -dc)}
        assert forward == backward


def test_exact_visible_diagonal_gap_between_touching_walls():
    """Two blocked cells that only touch at a corner do not block the diagonal between them."""
    free = np.ones((2, 2), bool)
    free[0, 1] = free[1, 0] = False
    assert exact_visible(free, (0, 0), (1, 1), 3.0)


def test_exact_window_matches_pairwise_test():
    rng = np.random.default_rng(0)
    free = rng.random((9, 11)) > 0.3
    g = tuple(np.argwhere(free)[0])
    window = exact_window(free, g, 4.0)
    for dr in range(-4, 5):
        for dc in range(-4, 5):
            t = (g[0] + dr, g[1] + dc)
            inside = 0 <= t[0] < 9 and 0 <= t[1] < 11
            want = inside and exact_visible(free, g, t, 4.0)
            assert window[dr + 4, dc + 4] == want


def test_certify_counts_unseen_targets():
    """Two rooms joined by a wall with no door: one guard sees only its own room."""
    free = np.ones((5, 11), bool)
    free[:, 5] = False
    cert = certify(free, free, np.array([[2, 2]]), 20.0)
    assert cert.n_targets == 50 and cert.n_seen == 25
    assert set(map(tuple, cert.unseen_rc)) == {(r, c) for r in range(5) for c in range(6, 11)}
    both = certify(free, free, np.array([[2, 2], [2, 8]]), 20.0)
    assert both.fraction == 1.0 and len(both.unseen_rc) == 0


def test_shadow_casting_is_the_segment_relation():
    """Every exact window (shadow casting) equals the segment walk of each cell in range, on
    random maps, ranges and guards (blocked guards, map edges and corner passes included)."""
    from gridplan.certify import _in_range
    from gridplan.kernels.exact import segments_from
    from gridplan.kernels.shadow import _cast, _half_widths, _scratch, shadow_window

    rng = np.random.default_rng(1)
    for _ in range(150):
        H, W = (int(x) for x in rng.integers(3, 45, 2))
        free = rng.random((H, W)) > rng.uniform(0.0, 0.5)
        range_px = float(rng.uniform(1.0, 25.0))
        R = int(range_px)
        padded = np.pad(free, R + 1)
        offsets = np.argwhere(_in_range(range_px)) - R
        for g in rng.integers(0, (H, W), (3, 2)):
            got = np.zeros((2 * R + 1, 2 * R + 1), bool)
            shadow_window(padded, g[0] + R + 1, g[1] + R + 1, _in_range(range_px), got)
            seen = segments_from(padded, g[0] + R + 1, g[1] + R + 1, offsets + g + R + 1)
            want = np.zeros_like(got)
            want[tuple((offsets[seen] + R).T)] = True
            assert (got == want).all()
            tiny = np.zeros_like(got)  # buffers of one interval: retried larger, the same window
            size = 1
            while not _cast(padded, g[0] + R + 1, g[1] + R + 1, _half_widths(_in_range(range_px)), padded, False,
                            tiny, *_scratch(size)):
                size *= 2
            assert (tiny == want).all()


def test_certify_equals_the_pairwise_relation():
    """The certificate's unseen cells are those no guard sees by ``exact_visible``."""
    rng = np.random.default_rng(3)
    free = rng.random((11, 13)) > 0.25
    targets = free & (rng.random(free.shape) > 0.3)
    guards = np.argwhere(free)[:: 31]
    cert = certify(free, targets, guards, 5.5)
    want = [tuple(t) for t in np.argwhere(targets)
            if not any(exact_visible(free, tuple(g), tuple(t), 5.5) for g in guards)]
    assert [tuple(t) for t in cert.unseen_rc] == want and cert.n_targets == int(targets.sum())


def test_segment_walk_is_the_crossed_cells_relation():
    """The numba walk (certify, complete_window, BP's path) tests exactly the crossed cells."""
    from gridplan.kernels.exact import segment_free, segments_from

    rng = np.random.default_rng(11)
    free = rng.random((41, 41)) > 0.04
    free[20, 20] = True
    offsets = [(dr, dc) for dr in range(-20, 21) for dc in range(-20, 21)]
    expected = []
    for dr, dc in offsets:
        cells = crossed_cells(dr, dc) + 20
        expected.append(bool(free[cells[:, 0], cells[:, 1]].all()))
    got = segments_from(free, 20, 20, np.array(offsets, dtype=np.int64) + 20)
    assert got.tolist() == expected
    assert not segment_free(free, 20, 20, 20, 45)  # off the array: blocked


def test_complete_window_search_equals_rings():
    """The breadth-first completion adds the same cells as the ring-by-ring reference."""
    from gridplan.placement._exact import complete_window, complete_window_rings, pad_free
    from gridplan.visibility import VisibilityKernel

    rng = np.random.default_rng(4)
    for _ in range(20):
        free = rng.random((40, 50)) > rng.uniform(0.0, 0.35)
        range_px = float(rng.uniform(1.0, 15.0))
        padded = pad_free(free, range_px)
        cells = np.argwhere(free)
        vps = cells[rng.choice(len(cells), 4, replace=False)]
        for rc, window in zip(vps, VisibilityKernel(free, range_px).windows(vps)):
            assert (complete_window(padded, rc, window, range_px) == complete_window_rings(padded, rc, window, range_px)).all()
