"""gridplan.regions, the default start in the building, and mapgen's line drawings."""
import numpy as np
import pytest

from gridplan.errors import ParamError
from gridplan.mapgen import DrawingSpec, generate_drawing
from gridplan.maps import GridMap
from gridplan.params import PlanParams
from gridplan.regions import label_regions, region_line, region_summary
from gridplan.workspace import _default_depot, make_workspace

SPEC = DrawingSpec()   # a 16 x 10 m building at 0.1 m/px with a 10 m margin: 360 x 300 cells


def _boxed(n=30, box=(5, 25), fixture=None, resolution_m=1.0):
    """An n x n page: free everywhere, a 1-cell wall round rows/cols box[0]:box[1], a closed
    1-cell outline round ``fixture`` (r0, r1, c0, c1) inside the box."""
    free = np.ones((n, n), bool)
    a, b = box
    free[a:b, a:b] = False
    free[a + 1:b - 1, a + 1:b - 1] = True
    if fixture is not None:
        r0, r1, c0, c1 = fixture
        free[r0:r1, c0:c1] = False
        free[r0 + 1:r1 - 1, c0 + 1:c1 - 1] = True
    return GridMap.from_array(free, resolution_m=resolution_m)


def test_regions_numbered_by_area_exterior_touches_the_border():
    grid = _boxed(fixture=(10, 14, 10, 14))
    regions = label_regions(grid)
    kinds = [(r.index, r.kind, r.cells) for r in regions.regions]
    assert kinds == [(1, "exterior", 30 * 30 - 20 * 20), (2, "interior", 18 * 18 - 16), (3, "interior", 4)]
    assert regions.building == 2 and regions.classified
    for r in regions.regions:
        assert regions.labels[r.point_rc] == r.index
        assert np.allclose(r.point_xy, grid.cell_to_world(r.point_rc))
        assert np.count_nonzero(regions.mask(r.index)) == r.cells
    assert (regions.labels > 0).sum() == grid.n_free and not regions.labels[~grid.free].any()
    assert regions.region_of((0, 0)).kind == "exterior"


def test_building_rule_needs_an_exterior_5_percent_and_4_m2():
    no_page = GridMap.from_array(np.pad(np.ones((20, 20), bool), 1), resolution_m=1.0)
    assert label_regions(no_page).building is None                       # the building touches the border
    small = _boxed(n=60, box=(5, 17))                                     # 10 x 10 of 3,456 free cells < 5 %
    assert label_regions(small).regions[1].kind == "interior" and label_regions(small).building is None
    tiny = _boxed(n=30, box=(5, 25), resolution_m=0.1)                    # 18 x 18 cells = 3.24 m2 < 4 m2
    assert label_regions(tiny).building is None
    assert label_regions(_boxed(resolution_m=0.2)).building == 2          # 12.96 m2, 39 % of the free cells


def test_a_map_with_unknown_cells_is_not_classified():
    grid = _boxed()
    unknown = np.zeros(grid.shape, bool)
    unknown[5, 5] = True                                                  # one wall cell marked unknown
    scan = GridMap(free=grid.free, resolution_m=1.0, unknown=unknown)
    regions = label_regions(scan)
    assert not regions.classified and regions.building is None
    assert {r.kind for r in regions.regions} == {"free"}
    summary = region_summary(regions, (0, 0))
    assert summary["kind"] == "free" and summary["share"] == pytest.approx(500 / 824, abs=1e-6)
    assert region_line(summary) == "free 1 of 2, 500 m2; other regions 324 m2 left out"


def test_default_start_in_the_building_unless_outside():
    grid = generate_drawing(SPEC, seed=1)
    r0, r1, c0, c1 = SPEC.footprint_px()
    ws = make_workspace(grid)
    regions = ws.regions
    assert regions.building is not None and regions.region_of(ws.depot_rc).index == regions.building
    assert r0 < ws.depot_rc[0] < r1 and c0 < ws.depot_rc[1] < c1
    assert ws.n_reachable == regions.regions[regions.building - 1].cells
    outside = make_workspace(grid, outside=True)
    assert regions.region_of(outside.depot_rc).kind == "exterior"
    assert outside.depot_rc == _default_depot(grid.free, outside.distance_to_wall_m)   # as before
    given = make_workspace(grid, depot_xy=grid.cell_to_world((5, 5)))
    assert given.depot_rc == (5, 5)                                       # a given start is kept


def test_robot_too_wide_for_the_building_starts_outside_as_before():
    free = _boxed(n=80, box=(2, 24)).free.copy()
    free[4:22:3, 4:22:3] = False                      # pillars: no cell of the building is 3 cells off them
    ws = make_workspace(GridMap.from_array(free, resolution_m=1.0), robot_radius_m=3.0)
    assert ws.regions.building == 2 and ws.regions.region_of(ws.depot_rc).kind == "exterior"


def test_region_summary_names_what_is_left_out():
    grid = generate_drawing(SPEC, seed=1)
    ws = make_workspace(grid)
    summary = region_summary(ws.regions, ws.depot_rc)
    exterior = ws.regions.area_m2_of("exterior")
    assert summary["kind"] == "interior" and summary["index"] == 2 and summary["count"] == 4
    assert summary["exterior_left_out_m2"] == pytest.approx(exterior, abs=1e-3) and exterior > summary["area_m2"]
    assert summary["share"] > 0.98 and summary["building"] == 2
    assert summary["left_out_m2"] == pytest.approx(summary["free_m2"] - summary["area_m2"], abs=1e-2)
    assert region_line(summary).startswith(f"interior 2 of 4, {summary['area_m2']:,.0f} m2; exterior "
                                           f"{exterior:,.0f} m2 left out; other interior")


def test_generate_drawing_page_fixture_scale_bar():
    a, b = generate_drawing(SPEC, seed=3), generate_drawing(SPEC, seed=3)
    np.testing.assert_array_equal(a.free, b.free)
    assert not np.array_equal(a.free, generate_drawing(SPEC, seed=4).free)
    r0, r1, c0, c1 = SPEC.footprint_px()
    assert a.shape == (r1 + r0, c1 + c0) and (c1 - c0) * a.resolution_m == pytest.approx(16.0)
    assert not a.free[r0, c0:c1].any() and not a.free[r0:r1, c1 - 1].any()   # closed outer wall
    assert a.free[:r0].all() and a.free[:, :c0].all()                         # white margins
    regions = label_regions(a)
    inner = [r for r in regions.regions if r.kind == "interior"]
    fixture = next(r for r in inner if r0 < r.point_rc[0] < r1 and r.index != regions.building)
    assert fixture.area_m2 == pytest.approx((1.2 - 0.4) ** 2, abs=0.05)        # 12 cells less two walls
    bar = next(r for r in inner if r.point_rc[0] >= r1)
    assert bar.area_m2 < 1.0
    with pytest.raises(ParamError, match="scale_bar_m"):
        generate_drawing(DrawingSpec(margin_m=0.5), seed=0)


def test_generate_drawing_entrance_joins_the_building_to_the_page():
    grid = generate_drawing(DrawingSpec(entrance=True), seed=1)
    regions = label_regions(grid)
    assert regions.regions[0].kind == "exterior" and regions.building is None
    assert regions.regions[0].cells > label_regions(generate_drawing(SPEC, seed=1)).regions[0].cells + 10_000


def test_outside_in_yaml_params():
    assert PlanParams.from_dict({"map": {"outside": True}}).map.outside is True
    assert PlanParams().map.outside is False
    with pytest.raises(ParamError, match="outside must be true or false, got 'yes'"):
        PlanParams.from_dict({"map": {"outside": "yes"}})
