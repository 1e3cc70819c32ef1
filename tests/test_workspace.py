"""gridplan.workspace: depot, reachable component, configuration space, default depot, bad input."""
import math

import numpy as np
import pytest

from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap, load_map
from gridplan.workspace import distance_to_wall_m, make_workspace


def grid_from(rows, resolution_m=1.0):
    """A map from strings: '.' free, '#' blocked."""
    return GridMap.from_array(np.array([[ch == "." for ch in row] for row in rows]), resolution_m=resolution_m)


def xy(grid, r, c):
    return tuple(grid.cell_to_world((r, c)))


CLOSED_ROOM = grid_from([
    ".....#...",
    ".....#...",
    ".....#...",
])


def test_closed_room_behind_wall_is_unreachable_and_counted():
    ws = make_workspace(CLOSED_ROOM, depot_xy=xy(CLOSED_ROOM, 1, 1))
    assert ws.depot_rc == (1, 1) and ws.n_reachable == 15 and ws.n_unreachable_free == 9
    assert ws.reachable[:, :5].all() and not ws.reachable[:, 5:].any()
    np.testing.assert_array_equal(ws.cspace, ws.reachable)  # radius 0: cspace = workspace


def test_components_are_8_connected():
    """Two cells touching only at a corner are one component."""
    grid = grid_from([".#", "#."])
    assert make_workspace(grid, depot_xy=xy(grid, 0, 0)).n_reachable == 2


def test_depot_xy_is_centre_of_depot_cell():
    grid = grid_from(["...", "..."], resolution_m=0.5)
    ws = make_workspace(grid, depot_xy=(1.4, 0.1))
    assert ws.depot_rc == (1, 2) and ws.depot_xy == (1.25, 0.25)


def test_distance_to_wall_counts_outside_as_blocked():
    grid = grid_from(["....."] * 5, resolution_m=0.1)
    distance = distance_to_wall_m(grid)
    assert distance[0, 0] == pytest.approx(0.1) and distance[2, 2] == pytest.approx(0.3)
    assert distance[1, 1] == pytest.approx(0.2)


def test_cspace_keeps_cells_far_enough_from_walls():
    """A 7x7 room with radius 2 cells: the border ring leaves (outside the map counts as blocked)."""
    grid = grid_from(["......."] * 7)
    ws = make_workspace(grid, robot_radius_m=2.0)
    assert ws.depot_rc == (3, 3)
    assert ws.cspace.sum() == 25 and ws.cspace[1:6, 1:6].all()
    assert ws.n_reachable == 49  # targets stay all workspace cells


def test_radius_an_exact_multiple_of_the_resolution_fits():
    """7 cells of 0.05 m are 0.35 m: a cell at that distance is in the cspace despite rounding."""
    grid = grid_from(["." * 13] * 13, resolution_m=0.05)
    ws = make_workspace(grid, robot_radius_m=0.35)
    assert ws.cspace[6, 6] and ws.n_cspace == 1


def test_door_narrower_than_robot_cuts_cspace_not_targets():
    """A one-cell door: with a radius of 2 cells the room behind it leaves the cspace."""
    rows = ["#######"] + ["#.....#"] * 5 + ["###.###"] + ["#.....#"] * 5 + ["#######"]
    grid = grid_from(rows)
    ws = make_workspace(grid, depot_xy=xy(grid, 3, 3), robot_radius_m=2.0)
    assert ws.n_reachable == 51 and ws.n_unreachable_free == 0
    assert ws.cspace[:6].any() and not ws.cspace[7:].any()


def test_default_depot_is_farthest_from_walls_in_largest_component():
    grid = grid_from(["...#....."] * 5)
    assert make_workspace(grid).depot_rc == (2, 6)


def test_default_depot_largest_cspace_component():
    """With a radius the depot goes to the biggest area where the robot fits."""
    rows = ["#" * 15] + ["#...#.........#"] * 5 + ["#" * 15]
    grid = grid_from(rows)
    assert make_workspace(grid, robot_radius_m=1.0).depot_rc[1] > 5


def test_workspace_is_frozen_and_read_only():
    ws = make_workspace(CLOSED_ROOM)
    assert not ws.reachable.flags.writeable and not ws.cspace.flags.writeable
    with pytest.raises(Exception):
        ws.depot_rc = (0, 0)


@pytest.mark.parametrize(
    "depot, match",
    [((-1.0, 0.5), "outside"), ((0.5, 3.5), "outside"), ((5.5, 1.5), "wall"), ((0.5,), "depot_xy"),
     ((math.nan, 1.0), "depot_xy"), ("here", "depot_xy")],
)
def test_bad_depot_raises(depot, match):
    with pytest.raises(ParamError, match=match):
        make_workspace(CLOSED_ROOM, depot_xy=depot)


def test_depot_where_robot_does_not_fit():
    """The depot cell is free but closer to a wall than the robot radius."""
    grid = grid_from(["......."] * 7)
    with pytest.raises(ParamError, match="closer than the robot radius"):
        make_workspace(grid, depot_xy=xy(grid, 0, 0), robot_radius_m=2.0)


@pytest.mark.parametrize("radius", [-0.1, math.nan, math.inf, "0.3", True])
def test_bad_robot_radius(radius):
    with pytest.raises(ParamError, match="robot_radius_m"):
        make_workspace(CLOSED_ROOM, robot_radius_m=radius)


def test_free_space_only_specks_smaller_than_robot():
    grid = grid_from(["..#..#..", "..#..#..", "########", "..#..#.."])
    with pytest.raises(MapError, match="fits nowhere"):
        make_workspace(grid, robot_radius_m=1.5)


def test_line_drawing_default_depot_is_inside(shared_maps):
    """autolab.png: the white outside is a separate component; the larger inside gets the depot."""
    ws = make_workspace(load_map(shared_maps / "stage" / "autolab.png"))
    assert ws.n_unreachable_free > 100_000
    assert not ws.reachable[0].any() and not ws.reachable[:, 0].any()
