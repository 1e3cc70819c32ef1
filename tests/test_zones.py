"""Issue 23, keep-out and ignore zones: reading the three formats onto the map's grid, what the
workspace does with them, the bad inputs through the CLI, and map B planned with a keepout
rectangle across its corridor plus a Nav2 mask at another resolution and origin, checked by
test code of its own (plain NumPy and SciPy, not the planner's): no guard and no path sample
within the robot radius of a keepout, every independently computed target certified seen.
"""
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from scipy import ndimage

from gridplan.cli import main
from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap, load_map, save_map
from gridplan.params import MapParams, PlanParams, ZoneParams, zone_paths_from
from gridplan.plan import plan
from gridplan.workspace import make_workspace
from gridplan.zones import keepout_mask_files, load_zones, read_zone

MAP_B = str(Path(__file__).parents[1] / "maps" / "B.yaml")
RAW = MapParams(clean_m=0.0, speck_m2=0.0)


def _polygon_file(path, *rings):
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": list(rings)}}]}))
    return path


def _rect(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]


def _mask_file(path, image, resolution_m, origin, **meta):
    cv2.imwrite(str(path.with_suffix(".png")), image)
    path.write_text(yaml.safe_dump({"image": path.with_suffix(".png").name, "mode": "trinary",
                                    "resolution": resolution_m, "origin": list(origin), "negate": 0,
                                    "occupied_thresh": 0.65, "free_thresh": 0.196, **meta}))
    return path


# --- independent references (test code: plain NumPy over cell edges) -------------------------

def _overlap_rect(grid, x0, y0, x1, y1):
    """Cells whose open square overlaps the open rectangle."""
    H, W = grid.shape
    res, ox, oy = grid.resolution_m, grid.origin[0], grid.origin[1]
    c = np.arange(W)
    r = np.arange(H)
    cols = (ox + c * res < x1 - 1e-9) & (ox + (c + 1) * res > x0 + 1e-9)
    rows = (oy + (H - r - 1) * res < y1 - 1e-9) & (oy + (H - r) * res > y0 + 1e-9)
    return rows[:, None] & cols[None]


def _centre_in_rect(grid, x0, y0, x1, y1):
    H, W = grid.shape
    res, ox, oy = grid.resolution_m, grid.origin[0], grid.origin[1]
    x = ox + (np.arange(W) + 0.5) * res
    y = oy + (H - np.arange(H) - 0.5) * res
    return ((y > y0) & (y < y1))[:, None] & ((x > x0) & (x < x1))[None]


def _distance_to_rect(xy, rect):
    x0, y0, x1, y1 = rect
    dx = np.maximum.reduce([x0 - xy[:, 0], np.zeros(len(xy)), xy[:, 0] - x1])
    dy = np.maximum.reduce([y0 - xy[:, 1], np.zeros(len(xy)), xy[:, 1] - y1])
    return np.hypot(dx, dy)


def _dense(path_xy, step_m=0.005):
    pieces = [path_xy[:1]]
    for a, b in zip(path_xy[:-1], path_xy[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        pieces.append(a + (np.arange(1, n + 1) / n)[:, None] * (b - a))
    return np.vstack(pieces)


def _component(mask, rc):
    labels, _ = ndimage.label(mask, structure=np.ones((3, 3)))
    return labels == labels[rc]


# --- the small map of the unit tests: two 4 x 5 m rooms and a door, 0.1 m cells ---------------

@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("zones")
    free = np.zeros((52, 102), bool)
    free[1:51, 1:101] = True
    free[:, 50:52] = False
    free[20:30, 50:52] = True                               # the door, y 2.2..3.2 m
    grid = GridMap.from_array(free, resolution_m=0.1, origin=(0.0, 0.0, 0.0))
    return {"dir": d, "yaml": save_map(grid, d / "two_rooms.yaml"), "grid": grid}


def test_polygon_keepout_overlap_and_ignore_centres(small, tmp_path):
    """Keepout takes every cell the polygon overlaps, ignore the cells whose centre is inside;
    both match a reference over cell edges, a hole stays out, a bare Polygon file reads too."""
    grid = small["grid"]
    outer, hole = (1.23, 0.87, 3.61, 2.94), (2.0, 1.5, 2.55, 2.2)
    path = _polygon_file(tmp_path / "z.geojson", _rect(*outer), _rect(*hole))
    keep = read_zone(grid, path, "keepout")
    ign = read_zone(grid, path, "ignore")
    np.testing.assert_array_equal(keep.cells, _overlap_rect(grid, *outer) & ~_inside_rect_cells(grid, hole))
    np.testing.assert_array_equal(ign.cells, _centre_in_rect(grid, *outer) & ~_centre_in_rect(grid, *hole))
    assert _inside_rect_cells(grid, hole).sum() == 5 * 7           # 5 whole columns x 7 rows: out of the keepout
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps({"type": "Polygon", "coordinates": [_rect(*outer)]}))
    np.testing.assert_array_equal(read_zone(grid, bare, "keepout").cells, _overlap_rect(grid, *outer))


def _inside_rect_cells(grid, rect):
    H, W = grid.shape
    res, ox, oy = grid.resolution_m, grid.origin[0], grid.origin[1]
    x0, y0, x1, y1 = rect
    c, r = np.arange(W), np.arange(H)
    cols = (ox + c * res >= x0 - 1e-9) & (ox + (c + 1) * res <= x1 + 1e-9)
    rows = (oy + (H - r - 1) * res >= y0 - 1e-9) & (oy + (H - r) * res <= y1 + 1e-9)
    return rows[:, None] & cols[None]


def test_mask_other_resolution_and_origin(small, tmp_path):
    """A Nav2 mask at 0.07 m from another origin: keepout = map cells overlapping a black mask
    pixel, ignore = cells whose centre lies in one; grey (unknown) pixels are no zone."""
    grid = small["grid"]
    res, origin = 0.07, (-0.53, -0.29)
    image = np.full((90, 160), 255, np.uint8)
    image[40:55, 30:47] = 0                     # black: occupancy 1 >= occupied_thresh
    image[10:20, 100:120] = 128                 # grey: between the thresholds, unknown
    path = _mask_file(tmp_path / "mask.yaml", image, res, origin)
    h = image.shape[0]
    rect = (origin[0] + 30 * res, origin[1] + (h - 55) * res, origin[0] + 47 * res, origin[1] + (h - 40) * res)
    np.testing.assert_array_equal(read_zone(grid, path, "keepout").cells, _overlap_rect(grid, *rect))
    np.testing.assert_array_equal(read_zone(grid, path, "ignore").cells, _centre_in_rect(grid, *rect))
    raw = _mask_file(tmp_path / "raw.yaml", np.where(image == 0, 100, 0).astype(np.uint8), res, origin, mode="raw")
    np.testing.assert_array_equal(read_zone(grid, raw, "keepout").cells, _overlap_rect(grid, *rect))
    negated = _mask_file(tmp_path / "neg.yaml", np.where(image == 0, 255, 0).astype(np.uint8), res, origin, negate=1)
    np.testing.assert_array_equal(read_zone(grid, negated, "ignore").cells, _centre_in_rect(grid, *rect))


def test_image_zone_and_written_mask_round_trip(small, tmp_path):
    """A zone image of the map's size: dark pixels are the zone; the keepout mask written for
    Nav2 reads back to the same cells."""
    grid = small["grid"]
    image = np.full(grid.shape, 255, np.uint8)
    image[5:12, 60:90] = 30
    cv2.imwrite(str(tmp_path / "zone.png"), image)
    zone = read_zone(grid, tmp_path / "zone.png", "keepout")
    np.testing.assert_array_equal(zone.cells, image < 128)
    for path, data in keepout_mask_files(grid, zone.cells, tmp_path / "out" / "keepout.yaml").items():
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(data)
    back = read_zone(grid, tmp_path / "out" / "keepout.yaml", "keepout")
    np.testing.assert_array_equal(back.cells, zone.cells)
    assert (tmp_path / "out" / "keepout.pgm").read_bytes().startswith(b"P5")


def test_workspace_keepout_blocks_robot_not_sight_and_ignore_drops_targets(small, tmp_path):
    """The keepout leaves the sight mask alone and stays a target; the configuration space
    keeps the radius from every keepout square; ignored cells are no targets."""
    grid = small["grid"]
    rect = (6.0, 2.0, 7.0, 3.0)
    keep = _polygon_file(tmp_path / "k.geojson", _rect(*rect))
    ign = _polygon_file(tmp_path / "i.geojson", _rect(8.0, 0.0, 10.2, 1.5))
    zones = load_zones(grid, ZoneParams(keepout=(str(keep),), ignore=(str(ign),)))
    ws = make_workspace(grid, depot_xy=(2.0, 2.5), robot_radius_m=0.25, zones=zones)
    plain = make_workspace(grid, depot_xy=(2.0, 2.5), robot_radius_m=0.25)
    np.testing.assert_array_equal(ws.sight_free, grid.free)
    assert (ws.targets & zones.keepout).sum() == (zones.keepout & grid.free).sum()
    assert not (ws.targets & zones.ignore).any() and (plain.targets & zones.ignore).any()
    centres = grid.cell_to_world(np.argwhere(ws.cspace))
    half = grid.resolution_m / 2             # the whole square of each cspace cell keeps the radius
    assert _distance_to_rect(centres, rect).min() >= 0.25 + half - 1e-9
    assert ws.n_raw_targets == ws.n_reachable - int((zones.ignore & ws.reachable).sum())


def test_keepout_across_the_door_cuts_the_far_room_off(small, tmp_path):
    """A keepout across the door: the far room is no target any more, and is reported."""
    grid = small["grid"]
    keep = _polygon_file(tmp_path / "door.geojson", _rect(4.8, 1.8, 5.4, 3.4))
    zones = load_zones(grid, ZoneParams(keepout=(str(keep),)))
    ws = make_workspace(grid, depot_xy=(2.0, 2.5), zones=zones)
    far = np.zeros(grid.shape, bool)
    far[:, 52:] = True
    assert not (ws.targets & far & ~zones.keepout).any()
    from gridplan.zones import zones_summary

    summary = zones_summary(ws)
    assert summary["cut_off_cells"] == int((grid.free & far & ~zones.keepout).sum())
    assert summary["keepout_target_cells"] == int((zones.keepout & grid.free).sum())


def test_config_and_sweep_paths_are_relative_to_their_file(tmp_path):
    """``zones:`` in a config file: paths relative to the file, a single path accepted."""
    config = tmp_path / "site" / "plan.yaml"
    config.parent.mkdir()
    config.write_text("zones:\n  keepout: keepout.yaml\n  ignore: [/abs/ignore.geojson]\n")
    p = PlanParams.from_yaml(config)
    assert p.zones == ZoneParams(keepout=(str(config.parent / "keepout.yaml"),), ignore=("/abs/ignore.geojson",))
    assert zone_paths_from("a/b.yaml", {"range_m": 2}) == {"range_m": 2}
    with pytest.raises(ParamError, match="zones: keepout must be a file path"):
        PlanParams.from_dict({"zones": {"keepout": [3]}})


# --- bad input: one line, exit 2, nothing written ---------------------------------------------

def _bad(small, tmp_path, case):
    d = tmp_path
    start = ["--start", "2.0,2.5"]
    if case == "geojson_syntax":
        (d / "z.geojson").write_text('{"type": "Polygon", "coordinates": [[[0, 0], [1, 0]')
        return ["--keepout", str(d / "z.geojson"), *start], "not valid GeoJSON"
    if case == "mask_yaml":
        (d / "m.yaml").write_text("image: [m.png\n resolution: : 1\n")
        return ["--keepout", str(d / "m.yaml"), *start], "not valid YAML"
    if case == "mask_outside":
        _mask_file(d / "far.yaml", np.zeros((10, 10), np.uint8), 0.1, (100.0, 100.0))
        return ["--keepout", str(d / "far.yaml"), *start], "does not overlap the map"
    if case == "two_points":
        _polygon_file(d / "p.geojson", [[1, 1], [2, 2], [1, 1], [1, 1]])
        return ["--keepout", str(d / "p.geojson"), *start], "has 2 distinct point(s); a polygon needs at least 3"
    if case == "not_closed":
        _polygon_file(d / "o.geojson", [[1, 1], [2, 1], [2, 2], [1, 2]])
        return ["--ignore", str(d / "o.geojson"), *start], "is not closed"
    if case == "ignore_all":
        _polygon_file(d / "all.geojson", _rect(-1, -1, 20, 20))
        return ["--ignore", str(d / "all.geojson"), *start], "remove every target"
    if case == "cut_off":
        _polygon_file(d / "ring.geojson", _rect(1.0, 1.5, 3.0, 3.5), _rect(1.5, 2.0, 2.5, 3.0))
        _polygon_file(d / "pocket.geojson", _rect(1.3, 1.8, 2.7, 3.2))
        return (["--keepout", str(d / "ring.geojson"), "--ignore", str(d / "pocket.geojson"), *start],
                "cut the start (2.05, 2.45) off from every target")
    if case == "depot_in_keepout":
        _polygon_file(d / "dock.geojson", _rect(1.5, 2.0, 2.5, 3.0))
        return ["--keepout", str(d / "dock.geojson"), *start], f"is in the keepout zone {d / 'dock.geojson'}"
    if case == "dock_in_keepout":
        _polygon_file(d / "dock2.geojson", _rect(7.5, 2.0, 8.5, 3.0))
        return (["--keepout", str(d / "dock2.geojson"), "--robots", "2", *start, "--start", "8.0,2.5"],
                f"start 2 (8.0, 2.5) (cell 27, 80) is in the keepout zone {d / 'dock2.geojson'}")
    if case == "image_size":
        cv2.imwrite(str(d / "small.png"), np.zeros((5, 5), np.uint8))
        return ["--keepout", str(d / "small.png"), *start], "must have the map's size 102x52 px"
    if case == "write_without_keepout":
        return ["--write-keepout", str(d / "k.yaml"), *start], "the plan has no keepout zone"
    raise AssertionError(case)


BAD = ["geojson_syntax", "mask_yaml", "mask_outside", "two_points", "not_closed", "ignore_all", "cut_off",
       "depot_in_keepout", "dock_in_keepout", "image_size", "write_without_keepout"]


@pytest.mark.parametrize("case", BAD)
def test_bad_zone_input_one_line_exit_2_nothing_written(small, tmp_path, capsys, case):
    """Each bad zone input: one line on stderr naming it, exit status 2, no output folder."""
    args, message = _bad(small, tmp_path, case)
    out = tmp_path / "out"
    mask = ["--write-keepout", str(tmp_path / "mask_out.yaml")] if "--keepout" in args else []
    status = main(["plan", str(small["yaml"]), "--routings", "1", "--quiet", "--out", str(out), *mask, *args])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not out.exists() and not (tmp_path / "mask_out.yaml").exists()


def test_unknown_geometry_and_missing_file(small, tmp_path):
    """A LineString is no zone; a missing zone file names itself."""
    (tmp_path / "l.geojson").write_text(json.dumps({"type": "Feature", "geometry": {
        "type": "LineString", "coordinates": [[0, 0], [1, 1]]}}))
    with pytest.raises(MapError, match="is a 'LineString'; zones are Polygon"):
        read_zone(small["grid"], tmp_path / "l.geojson", "keepout")
    with pytest.raises(MapError, match="nothere.yaml: no such file"):
        read_zone(small["grid"], tmp_path / "nothere.yaml", "ignore")


# --- map B: the judged case --------------------------------------------------------------------

RADIUS_M = 0.2
CORRIDOR_KEEPOUT = (20.0, 0.0, 22.0, 4.0)          # across the corridor (y 0.5..3.5 m), x 20..22 m
MASK_RES, MASK_ORIGIN = 0.07, (-1.13, -0.61)
MASK_PIXELS = (200, 230, 640, 690)                 # rows, cols of the black block: room 3
IGNORE = (43.0, 9.0, 57.0, 25.0)                   # most of room 3


@pytest.fixture(scope="module")
def b_zones(tmp_path_factory):
    d = tmp_path_factory.mktemp("b_zones")
    keep = _polygon_file(d / "corridor.geojson", _rect(*CORRIDOR_KEEPOUT))
    image = np.full((430, 880), 255, np.uint8)
    r0, r1, c0, c1 = MASK_PIXELS
    image[r0:r1, c0:c1] = 0
    mask = _mask_file(d / "lab_mask.yaml", image, MASK_RES, MASK_ORIGIN)
    h = image.shape[0]
    mask_rect = (MASK_ORIGIN[0] + c0 * MASK_RES, MASK_ORIGIN[1] + (h - r1) * MASK_RES,
                 MASK_ORIGIN[0] + c1 * MASK_RES, MASK_ORIGIN[1] + (h - r0) * MASK_RES)
    ignore = _polygon_file(d / "ignore.geojson", _rect(*IGNORE))
    params = PlanParams(robots=2, routings=1, robot_radius_m=RADIUS_M, map=RAW,
                        zones=ZoneParams(keepout=(str(keep), str(mask))))
    with_keepout = plan(MAP_B, params)
    with_ignore = plan(MAP_B, params.replace(zones=ZoneParams(keepout=(str(keep), str(mask)), ignore=(str(ignore),))))
    return {"plan": with_keepout, "ignored": with_ignore, "rects": (CORRIDOR_KEEPOUT, mask_rect)}


def _expected_targets(grid, start_xy, keep_rects, ignore_rect=None):
    """The targets by the issue's rules, from scratch: the start's component of the free cells
    outside the keepout, the keepout cells joined to it, less the ignored cells."""
    keep = np.zeros(grid.shape, bool)
    for rect in keep_rects:
        keep |= _overlap_rect(grid, *rect)
    start = tuple(int(v) for v in grid.world_to_cell(start_xy))
    drivable = _component(grid.free & ~keep, start)
    targets = _component(drivable | (grid.free & keep), start)
    if ignore_rect is not None:
        targets &= ~_centre_in_rect(grid, *ignore_rect)
    return targets, keep


def _seen_by_sampling(grid, guards_rc, cells_rc, range_px):
    """Cells seen by some guard within range along a densely sampled centre-to-centre segment
    crossing no blocked cell (grazing a blocked cell's boundary is allowed)."""
    blocked = ~grid.free
    seen = np.zeros(len(cells_rc), bool)
    t = np.linspace(0.0, 1.0, 4 * int(range_px) + 1)
    for i, p in enumerate(cells_rc + 0.5):
        g = guards_rc + 0.5
        near = g[np.hypot(*(g - p).T) <= range_px + 1e-9]
        for q in near:
            pts = p + t[:, None] * (q - p)
            lo = np.floor(pts + 1e-6).astype(int)
            hi = np.floor(pts - 1e-6).astype(int)
            if not (blocked[lo[:, 0], lo[:, 1]] & blocked[hi[:, 0], hi[:, 1]]
                    & blocked[lo[:, 0], hi[:, 1]] & blocked[hi[:, 0], lo[:, 1]]).any():
                seen[i] = True
                break
    return seen


def test_map_b_keepout_independent_check(b_zones):
    """No guard and no path sample within the robot radius of either keepout (the corridor
    rectangle, the 0.07 m mask's block); every independently derived target certified seen."""
    p = b_zones["plan"]
    grid = load_map(MAP_B)
    for rect in b_zones["rects"]:
        assert _distance_to_rect(p.guards_xy, rect).min() >= RADIUS_M
        for robot in p.robots:
            assert _distance_to_rect(_dense(robot.path_xy), rect).min() >= RADIUS_M - 1e-9
    targets, keep = _expected_targets(grid, p.start_xy, b_zones["rects"])
    cert = p.certificate
    assert cert["fraction"] == 1.0 and cert["unobservable_cells"] == 0
    assert cert["observable_cells"] == int(targets.sum())
    assert p.zones["keepout_cells"] == int(keep.sum())
    assert p.zones["cut_off_cells"] == int((_component(grid.free, tuple(grid.world_to_cell(p.start_xy)))
                                            & ~targets).sum()) > 200_000     # room 1 and the corridor's end
    rng = np.random.default_rng(0)
    cells = np.argwhere(targets)
    sample = cells[rng.choice(len(cells), 300, replace=False)]
    assert _seen_by_sampling(grid, p.guards_rc, sample, cert["range_px"]).all()


def test_map_b_ignore_lowers_guards_and_is_reported(b_zones, capsys):
    """The ignore zone takes its cells out of the certified targets, needs fewer guards, and
    the summary's zones line and plan.json say how much."""
    from gridplan.cli import _summary
    from gridplan.outputs import plan_to_dict

    p, q = b_zones["plan"], b_zones["ignored"]
    grid = load_map(MAP_B)
    targets, _ = _expected_targets(grid, q.start_xy, b_zones["rects"], IGNORE)
    assert len(q.guards_xy) < len(p.guards_xy)
    assert q.certificate["fraction"] == 1.0 and q.certificate["observable_cells"] == int(targets.sum())
    data = plan_to_dict(q)["zones"]
    assert data["ignore_cells"] == int(_centre_in_rect(grid, *IGNORE).sum())
    assert [f["format"] for f in data["files"]] == ["geojson", "nav2_mask", "geojson"]
    line = next(s for s in _summary(q).splitlines() if s.startswith("zones"))
    assert f"{data['ignore_cells']} cells" in line and "cut off from the start" in line


def test_map_b_keepout_on_a_coarser_planning_grid(tmp_path):
    """Planned on 0.15 m cells (placement and routes there, certificate at 0.05 m): the routes
    through the planning grid keep the radius from the keepout too."""
    keep = _polygon_file(tmp_path / "corridor.geojson", _rect(*CORRIDOR_KEEPOUT))
    p = plan(MAP_B, PlanParams(robots=2, routings=1, robot_radius_m=RADIUS_M, map=RAW, cell_m=0.15,
                               zones=ZoneParams(keepout=(str(keep),))))
    assert p.map_summary["planning"]["factor"] == 3 and p.certificate["fraction"] == 1.0
    assert _distance_to_rect(p.guards_xy, CORRIDOR_KEEPOUT).min() >= RADIUS_M
    for robot in p.robots:
        assert _distance_to_rect(_dense(robot.path_xy), CORRIDOR_KEEPOUT).min() >= RADIUS_M - 1e-9


def test_sweep_file_zone_paths(tmp_path, small):
    """A sweep file's ``plan: {zones: ...}`` reads like a config: paths relative to the file,
    every combination validated up front."""
    from gridplan.sweep import SweepSpec

    sweep = tmp_path / "sweeps" / "s.yaml"
    sweep.parent.mkdir()
    sweep.write_text(f"maps: [{small['yaml']}]\nranges_m: [2]\nrobots: [2]\nmethods: [bp]\n"
                     "plan: {zones: {keepout: [k.geojson]}}\n")
    spec = SweepSpec.from_yaml(sweep)
    assert spec.plan["zones"]["keepout"] == [str(sweep.parent / "k.geojson")]
