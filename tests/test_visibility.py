"""The ray-casting kernel against hand-checked maps and the exact reference."""
import jax
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from gridplan.certify import exact_window
from gridplan.errors import ParamError
from gridplan.kernels.visibility import octant_tables, visibility_from_windows
from gridplan.visibility import VisibilityKernel, _windows, visibility_windows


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


def test_visibility_new_batch_same_shape_does_not_recompile():
    """A second call with other viewpoints of the same batch size reuses the compiled kernel."""
    free = np.ones((40, 40), bool)
    kernel = VisibilityKernel(free, 6.0)
    kernel.windows(np.array([[5, 5], [6, 7], [8, 9]]))
    before = _windows._cache_size()
    kernel.windows(np.array([[20, 20], [30, 31], [1, 2]]))
    kernel.windows(np.array([[10, 10], [11, 12]]))  # same bucket of 32
    assert _windows._cache_size() == before


def test_visibility_rejects_bad_range_and_viewpoints():
    free = np.ones((5, 5), bool)
    with pytest.raises(ParamError, match="range"):
        visibility_windows(free, np.array([[1, 1]]), 0.5)
    with pytest.raises(ParamError, match="range"):
        visibility_windows(free, np.array([[1, 1]]), float("nan"))
    with pytest.raises(ParamError, match="outside"):
        visibility_windows(free, np.array([[9, 1]]), 2.0)
