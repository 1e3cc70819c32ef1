"""The ray-casting kernel against hand-checked maps and the exact reference."""
import jax
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from gridplan.certify import exact_window
from gridplan.errors import ParamError
from gridplan.kernels.visibility import octant_tables, visibility_from_windows
from gridplan.visibility import Coverage, VisibilityKernel, _windows, visibility_windows, visibility_windows_jax


def _grid(rows: str) -> np.ndarray:
    """'.' free, '#' blocked."""
    return np.array([[ch == "." for ch in row] for row in rows.split()], dtype=bool)


def _window_to_map(window, free, rc):
    """Paste a window back onto map coordinates (cells off the map dropped)."""
    R = window.shape[0] // 2
    out = np.zeros_like(free)
    padded = np.zeros((free.shape[0] + 2 * R, free.shape[1] + 2 * R), bool)
    padded[rc[0] : rc[0] + 2 * R + 1, rc[1] : rc[1] + 2 * R + 1] = window
    out[:] = padded[R : R + free.shape[0], R : R + free.shape[1]]
    return out


ROOM = _grid("""
#######
#.....#
#.....#
#.....#
#######
""")

L_CORRIDOR = _grid("""
#######
#.....#
####..#
   #..#
   #..#
   ####
""".replace(" ", "#"))

TWO_ROOMS = _grid("""
#########
#...#...#
#.......#
#...#...#
#########
""")

PILLAR = _grid("""
#######
#.....#
#..#..#
#.....#
#.....#
#######
""")


def test_visibility_one_room_sees_everything():
    """In a room smaller than the range every free cell is visible from every free cell."""
    for rc in np.argwhere(ROOM):
        seen = _window_to_map(visibility_windows(ROOM, rc[None], 10.0)[0], ROOM, rc)
        assert (seen == ROOM).all()


def _check_hand_map(free, rc, expected_rows, kernel_must_see):
    """The exact reference equals the hand-checked answer; the kernel never claims more."""
    expected = _grid(expected_rows)
    exact = _window_to_map(exact_window(free, rc, 10.0), free, rc)
    assert (exact == expected).all()
    seen = _window_to_map(visibility_windows(free, np.array([rc]), 10.0)[0], free, rc)
    assert not (seen & ~exact).any()
    assert seen[kernel_must_see].all()


def test_visibility_l_corridor_hides_the_far_leg():
    """From the end of the top leg the vertical leg is hidden: every line to it enters the
    wall cell (2, 3) just past the corner point."""
    _check_hand_map(L_CORRIDOR, (1, 1), """
        #######
        #.....#
        #######
        #######
        #######
        #######
        """, (1, slice(1, 6)))


def test_visibility_two_rooms_through_the_door():
    """Through a one-cell door the far room is seen along the door's row and, grazing the
    door's corners, in its far corners; its near corners are behind the wall."""
    _check_hand_map(TWO_ROOMS, (2, 2), """
        #########
        #...###.#
        #.......#
        #...###.#
        #########
        """, (2, slice(1, 8)))


def test_visibility_pillar_casts_a_shadow():
    """A pillar right below the viewpoint hides the cells behind it in a small room."""
    _check_hand_map(PILLAR, (1, 3), """
        #######
        #.....#
        #..#..#
        #.###.#
        #######
        #######
        """, (slice(1, 3), 1))


def test_visibility_range_limit_and_map_edge():
    """Cells beyond the range and outside the map are never visible; the viewpoint sees itself."""
    free = np.ones((30, 30), bool)
    w = visibility_windows(free, np.array([[0, 0], [15, 15]]), 7.5)
    R = 7
    rr, cc = np.mgrid[-R : R + 1, -R : R + 1]
    disk = rr**2 + cc**2 <= 7.5**2
    assert (w[1] == disk).all()
    assert (w[0] == (disk & (rr >= 0) & (cc >= 0))).all()
    assert w[:, R, R].all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), density=st.floats(0.05, 0.45), range_px=st.sampled_from([1.0, 2.5, 4.0, 6.5, 9.0]))
def test_visibility_kernel_never_claims_hidden_cells(seed, density, range_px):
    """On random cluttered maps the kernel is a subset of the exact relation, missing a few
    shadow-edge cells."""
    rng = np.random.default_rng(seed)
    free = rng.random((14, 16)) > density
    cells = np.argwhere(free)
    if len(cells) == 0:
        return
    vps = cells[rng.choice(len(cells), size=min(5, len(cells)), replace=False)]
    got = visibility_windows(free, vps, range_px)
    exact = np.stack([exact_window(free, v, range_px) for v in vps])
    assert not (got & ~exact).any()
    assert got.sum() >= 0.6 * exact.sum()  # clutter is all shadow edges; real maps: bench


def test_visibility_jit_equals_plain_call():
    """The jit-compiled kernel equals the same function run op by op."""
    rng = np.random.default_rng(3)
    free = rng.random((20, 20)) > 0.2
    R = 5
    padded = np.pad(free, R)
    vps = np.argwhere(free)[:32]
    wins = np.stack([padded[r : r + 2 * R + 1, c : c + 2 * R + 1] for r, c in vps])
    tables = octant_tables(R, 5.0)
    with jax.disable_jit():
        plain = np.asarray(visibility_from_windows(wins, tables))
    jitted = np.asarray(jax.jit(lambda w: visibility_from_windows(w, tables))(wins))
    assert (plain == jitted).all()


def test_visibility_jax_new_batch_same_shape_does_not_recompile():
    """A second call of the JAX kernel with other viewpoints of the same batch size reuses
    the compiled kernel."""
    free = np.ones((40, 40), bool)
    visibility_windows_jax(free, np.array([[5, 5], [6, 7], [8, 9]]), 6.0)
    before = _windows._cache_size()
    visibility_windows_jax(free, np.array([[20, 20], [30, 31], [1, 2]]), 6.0)
    visibility_windows_jax(free, np.array([[10, 10], [11, 12]]), 6.0)  # same bucket of 32
    assert _windows._cache_size() == before


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), density=st.floats(0.0, 0.5), range_px=st.floats(1.0, 40.0),
       n=st.integers(1, 140))
def test_visibility_numba_equals_jax_and_counts_gains(seed, density, range_px, n):
    """The numba kernel gives the JAX kernel's windows bit for bit (batches over 64 too), and
    its gains are the visible cells of the uncovered set / of a crop."""
    rng = np.random.default_rng(seed)
    H, W = rng.integers(3, 70, 2)
    free = rng.random((H, W)) >= density
    vps = np.stack([rng.integers(0, H, n), rng.integers(0, W, n)], axis=1)
    kernel = VisibilityKernel(free, range_px)
    got = kernel.windows(vps)
    assert (got == visibility_windows_jax(free, vps, range_px)).all()
    R = kernel.radius_px
    uncovered = rng.random((H, W)) > 0.4
    padded = np.pad(uncovered, R)
    expected = [np.count_nonzero(got[b] & padded[r : r + 2 * R + 1, c : c + 2 * R + 1]) for b, (r, c) in enumerate(vps)]
    gains, packed = kernel.gains(vps, Coverage(uncovered, R))
    assert gains.tolist() == expected
    assert all((packed[b] == got[b]).all() for b in range(n))
    r0, c0 = int(rng.integers(0, H)), int(rng.integers(0, W))
    crop = uncovered[r0 : r0 + 9, c0 : c0 + 13]
    only = np.zeros_like(padded)
    only[r0 + R : r0 + R + crop.shape[0], c0 + R : c0 + R + crop.shape[1]] = crop
    expected = [np.count_nonzero(got[b] & only[r : r + 2 * R + 1, c : c + 2 * R + 1]) for b, (r, c) in enumerate(vps)]
    assert kernel.gains_in(vps, crop, (r0, c0))[0].tolist() == expected


def test_coverage_subtract_keeps_mask_and_bits_together():
    rng = np.random.default_rng(5)
    targets = rng.random((30, 45)) > 0.2
    cov = Coverage(targets, 4)
    for r, c in [(0, 0), (29, 44), (10, 20), (3, 40)]:
        window = rng.random((9, 9)) > 0.5
        cov.subtract((r, c), window)
        targets[max(r - 4, 0) : r + 5, max(c - 4, 0) : c + 5] &= ~window[max(4 - r, 0) : 9 - max(r + 5 - 30, 0), max(4 - c, 0) : 9 - max(c + 5 - 45, 0)]
    assert (cov.uncovered == targets).all()
    assert cov.count == targets.sum()
    from gridplan.kernels.visibility_numba import row_bits
    assert (cov.bits == row_bits(np.pad(targets, 4))).all()


def test_visibility_rejects_bad_range_and_viewpoints():
    free = np.ones((5, 5), bool)
    with pytest.raises(ParamError, match="range"):
        visibility_windows(free, np.array([[1, 1]]), 0.5)
    with pytest.raises(ParamError, match="range"):
        visibility_windows(free, np.array([[1, 1]]), float("nan"))
    with pytest.raises(ParamError, match="outside"):
        visibility_windows(free, np.array([[9, 1]]), 2.0)
