"""gridplan.mapgen and the committed maps A, B, C: determinism, reachability, scale, bad specs."""
import time

import numpy as np
import pytest

from gridplan.data.make_maps import MAPS
from gridplan.errors import ParamError
from gridplan.mapgen import OfficeSpec, Stripe, generate_office
from gridplan.maps import GridMap, default_map_path, load_map, save_map
from gridplan.workspace import make_workspace

SMALL = OfficeSpec(width_m=30.0, height_m=20.0, layout="RCRCR")


def assert_all_reachable(grid, robot_radius_m=0.3):
    """Every free cell is in the depot's component, and so is every cell where the robot fits."""
    ws = make_workspace(grid, robot_radius_m=robot_radius_m)
    assert ws.n_unreachable_free == 0
    fits = grid.free & (ws.distance_to_wall_m >= robot_radius_m)
    assert ws.n_cspace == np.count_nonzero(fits)


def test_same_seed_same_map_other_seed_other_map():
    a, b = generate_office(SMALL, seed=7), generate_office(SMALL, seed=7)
    np.testing.assert_array_equal(a.free, b.free)
    assert not np.array_equal(a.free, generate_office(SMALL, seed=8).free)


def test_size_and_resolution():
    grid = generate_office(SMALL, seed=0)
    assert grid.shape == (400, 600) and grid.resolution_m == 0.05
    assert not grid.free[0].any() and not grid.free[:, -1].any()  # closed outer wall


@pytest.mark.parametrize("layout", ["RC", "CR", "RCR", "RCRRCR", "RCOR", "ROCR", "RCOCR", "O"])
@pytest.mark.parametrize("seed", [0, 1])
def test_every_room_reachable_by_a_robot(layout, seed):
    """Each room has a door a 0.3 m robot passes, and cross corridors join the corridors."""
    spec = OfficeSpec(width_m=30.0, height_m=24.0, layout=layout, n_cross_corridors=2)
    assert_all_reachable(generate_office(spec, seed=seed))


def test_stripes_with_fixed_depths_and_large_rooms():
    spec = OfficeSpec(
        width_m=40.0, height_m=30.0,
        layout=(Stripe("rooms", 4.0), Stripe("corridor", 3.0), Stripe("rooms", room_width_m=(12.0, 14.0))),
    )
    grid = generate_office(spec, seed=3)
    assert_all_reachable(grid)
    assert not grid.free[8 + 80 + 4 + 60 + 2].all()  # the 3 m corridor sits under the 4 m rooms


def test_generates_200_m_square_in_seconds():
    spec = OfficeSpec(width_m=200.0, height_m=200.0, layout="R" + "CRR" * 8 + "CR", n_cross_corridors=4)
    start = time.perf_counter()
    grid = generate_office(spec, seed=0)
    assert grid.shape == (4000, 4000)
    assert time.perf_counter() - start < 5.0


@pytest.mark.parametrize(
    "changes, match",
    [
        (dict(width_m=0.0), "width_m"),
        (dict(height_m=float("nan")), "height_m"),
        (dict(layout="RXC"), "layout"),
        (dict(layout="RRC"), "touches no corridor"),
        (dict(layout="RRR"), "no corridor"),
        (dict(height_m=3.0), "too small"),
        (dict(room_width_m=(5.0, 4.0)), "room_width_m"),
        (dict(room_width_m=(0.5, 4.0)), "room_width_m"),
        (dict(n_cross_corridors=-1), "n_cross_corridors"),
        (dict(resolution_m=-0.05), "resolution_m"),
    ],
)
def test_bad_spec_raises_paramerror(changes, match):
    spec = OfficeSpec(**{**SMALL.__dict__, **changes})
    with pytest.raises(ParamError, match=match):
        generate_office(spec)


def test_bad_seed():
    with pytest.raises(ParamError, match="seed"):
        generate_office(SMALL, seed=1.5)


def test_save_map_round_trip(tmp_path):
    """save_map writes PNG + trinary YAML that load back to the same cells, unknown included."""
    free = np.zeros((4, 5), bool)
    free[1:3, 1:4] = True
    unknown = np.zeros_like(free)
    unknown[0, :2] = True
    for grid in (GridMap.from_array(free, resolution_m=0.1, origin=(2.0, -1.0)),
                 GridMap(free, 0.1, (2.0, -1.0, 0.0), "test", unknown)):
        loaded = load_map(save_map(grid, tmp_path / "m.yaml"))
        np.testing.assert_array_equal(loaded.free, grid.free)
        assert loaded.resolution_m == 0.1 and loaded.origin == (2.0, -1.0, 0.0)
    np.testing.assert_array_equal(loaded.unknown, unknown)


@pytest.mark.parametrize("name", sorted(MAPS))
def test_committed_maps_match_the_generator(name):
    """maps/A, B, C are what maps/make_maps.py makes, 0.05 m/px, all reachable."""
    spec, seed = MAPS[name]
    loaded = load_map(default_map_path().with_name(f"{name}.yaml"))
    np.testing.assert_array_equal(loaded.free, generate_office(spec, seed=seed).free)
    assert loaded.resolution_m == 0.05 and 40 <= max(loaded.shape) * 0.05 <= 80
    assert_all_reachable(loaded)


def test_default_map_is_a():
    assert default_map_path().name == "A.yaml" and default_map_path().is_file()
