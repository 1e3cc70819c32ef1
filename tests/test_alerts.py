"""The warnings (gridplan.alerts) and the default plan of a line drawing: inside the building."""
import json

import numpy as np
import pytest

from gridplan.alerts import (building_left_out, dropped_targets, low_raw_coverage, plan_warnings,
                             small_region)
from gridplan.cli import main
from gridplan.mapgen import DrawingSpec, generate_drawing
from gridplan.maps import GridMap, load_map, save_map
from gridplan.params import MapParams, PlanParams
from gridplan.plan import Plan, _map_summary, plan, prepare

SPEC = DrawingSpec()
FAST = PlanParams(range_m=3.0, robots=2, routings=2)
REGION = {"kind": "interior", "index": 2, "count": 4, "cells": 900, "area_m2": 9.0, "share": 0.5,
          "building": 2, "left_out_m2": 900.0, "exterior_left_out_m2": 880.0, "interior_left_out_m2": 20.0}
CERT = {"raw_fraction": 1.0, "raw_reachable_cells": 1000, "raw_unseen_cells": 0, "target": 1.0}


def _inside(guards_rc, footprint):
    r0, r1, c0, c1 = footprint
    g = np.asarray(guards_rc).reshape(-1, 2)
    return (g[:, 0] > r0) & (g[:, 0] < r1) & (g[:, 1] > c0) & (g[:, 1] < c1)


def test_each_rule_fires_past_its_threshold_and_says_what_to_do():
    summary = {"region": REGION, "reachable_cells": 1000, "cleanup": {"dropped_target_cells": 50, "clean_m": 0.15}}
    assert plan_warnings(summary, CERT) == ()                             # 50 of 1000 is 5 %, not more
    small = small_region({"region": REGION | {"share": 0.0999}}, CERT)
    assert "holds only 9.99% of the free area inside buildings" in small and "--start X,Y" in small and "gridplan info" in small
    dropped = dropped_targets(summary | {"cleanup": {"dropped_target_cells": 51, "clean_m": 0.15}}, CERT)
    assert "51 of the 1000" in dropped and "--clean 0" in dropped
    raw = low_raw_coverage(summary, CERT | {"raw_fraction": 0.9499, "raw_unseen_cells": 51})
    assert "0.9499" in raw and "--clean 0 --speck 0" in raw and "--coverage" not in raw
    assert "--coverage 1" in low_raw_coverage(summary, CERT | {"raw_fraction": 0.9, "target": 0.9})
    outside = building_left_out({"region": REGION | {"kind": "exterior", "index": 1}}, CERT)
    assert "leaves out the building, region 2" in outside and "without --outside" in outside
    assert building_left_out({"region": REGION | {"kind": "exterior", "building": None}}, CERT) is None


@pytest.mark.parametrize("name", ["A", "B", "C"])
def test_region_and_cleanup_rules_silent_on_maps_a_b_c(name):
    """Without placing guards (map A's full plan is checked in test_cli; B and C see 1.0 of the raw map)."""
    grid, ws = prepare(f"maps/{name}.yaml", PlanParams())
    summary = _map_summary(grid, ws, 0)
    assert summary["region"]["share"] == 1.0 and summary["region"]["kind"] == "interior"
    assert plan_warnings(summary, CERT) == ()


@pytest.fixture(scope="module")
def drawing():
    return generate_drawing(SPEC, seed=1)


def test_default_plan_lies_inside_the_building(drawing):
    p = plan(drawing, FAST)
    assert _inside(p.guards_rc, SPEC.footprint_px()).all()
    for route in p.robots:                                              # every path sample inside too
        rc = drawing.world_to_cell(route.path_xy)
        assert _inside(rc, SPEC.footprint_px()).all()
    assert p.certificate["raw_fraction"] >= 0.99 and p.coverage_fraction == 1.0
    region = p.map_summary["region"]
    assert region["kind"] == "interior" and region["index"] == region["building"]
    assert region["exterior_left_out_m2"] > region["area_m2"] and p.warnings == ()


def test_outside_plans_the_exterior_and_warns_that_the_building_is_left_out(drawing):
    p = plan(drawing, FAST.replace(map=MapParams(outside=True)))
    assert not _inside(p.guards_rc, SPEC.footprint_px()).any() and p.certificate["raw_fraction"] >= 0.99
    assert p.map_summary["region"]["kind"] == "exterior"
    assert len(p.warnings) == 1 and "leaves out the building" in p.warnings[0]


def test_a_building_with_an_entrance_is_planned_with_its_page():
    """Joined to the page, the building is exterior: default and --outside plan both, as before."""
    grid = generate_drawing(DrawingSpec(entrance=True), seed=1)
    p = plan(grid, FAST)
    inside = _inside(p.guards_rc, SPEC.footprint_px())
    assert inside.any() and not inside.all() and p.certificate["raw_fraction"] >= 0.99
    assert p.map_summary["region"]["kind"] == "exterior" and p.map_summary["region"]["building"] is None
    assert p.warnings == ()


def test_cli_start_in_a_fixture_symbol_warns_and_exits_0(drawing, tmp_path, capsys):
    """The issue's case: a start inside a closed symbol plans a few cells, and says so."""
    path = save_map(drawing, tmp_path / "drawing.yaml")
    regions = prepare(path, PlanParams())[1].regions
    r0, r1, c0, c1 = SPEC.footprint_px()
    fixture = next(r for r in regions.regions if r.kind == "interior" and r.index != regions.building
                   and r0 < r.point_rc[0] < r1)
    out = tmp_path / "out"
    code = main(["plan", str(path), "--start", f"{fixture.point_xy[0]},{fixture.point_xy[1]}", "--robots", "1",
                 "--routings", "1", "--format", "json", "--out", str(out)])
    stdout = capsys.readouterr().out
    assert code == 0
    data = json.loads((out / "plan.json").read_text())
    assert len(data["warnings"]) == 1 and "the start's region" in data["warnings"][0]
    assert f"warning    {data['warnings'][0]}" in stdout.splitlines()
    assert f"region     interior {fixture.index} of 4" in stdout
    assert Plan.load(out).warnings == tuple(data["warnings"])


def test_cli_quiet_prints_warnings_on_stderr(tmp_path, capsys):
    """A room of 2-cell slits: the clean-up drops them (> 5 %), and coverage 0.9 sees < 0.95 raw."""
    free = np.zeros((44, 60), bool)
    free[2:22, 2:58] = True
    free[22:42, 3:58:4] = True                                            # 14 slits 1 cell wide, 20 long
    path = save_map(GridMap.from_array(free, resolution_m=0.05), tmp_path / "slits.yaml")
    code = main(["plan", str(path), "--coverage", "0.9", "--robots", "1", "--routings", "1", "--format", "json",
                 "--out", str(tmp_path / "out"), "--quiet"])
    captured = capsys.readouterr()
    assert code == 0 and captured.out == ""
    data = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert [w.split()[1] for w in data["warnings"]] == ["clean-up", "guards"]
    assert captured.err.splitlines() == [f"gridplan: warning: {w}" for w in data["warnings"]]


def test_cli_info_lists_regions_with_a_point_inside_each(drawing, tmp_path, capsys):
    path = save_map(drawing, tmp_path / "drawing.yaml")
    code = main(["info", str(path), "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0 and (tmp_path / "info.png").stat().st_size > 1000
    assert "regions      4 free regions (8-connected), building: region 2" in out
    grid, rows = load_map(path), [line.split() for line in out.splitlines() if line.startswith("  region ")]
    labels = prepare(path, PlanParams())[1].regions.labels
    assert [row[2] for row in rows] == ["exterior", "interior", "interior", "interior"]
    assert rows[1][-2:] == ["<-", "start"]
    for row in rows:
        x, y = (float(v) for v in " ".join(row[row.index("point") + 1:]).split(")")[0].strip("(").split(","))
        assert labels[tuple(grid.world_to_cell((x, y)))] == int(row[1])


def test_a_keepout_cutting_off_much_of_the_free_space_warns():
    from gridplan.alerts import keepout_cuts_off

    summary = {"reachable_cells": 950, "cleanup": {}}
    assert keepout_cuts_off({"cut_off_cells": 50, "cut_off_m2": 0.125}, summary) is None   # 5 %, not more
    line = keepout_cuts_off({"cut_off_cells": 51, "cut_off_m2": 0.1275}, summary)
    assert "cut 51 free cells" in line and "keepout" in line
    assert plan_warnings(summary, CERT, {"cut_off_cells": 51, "cut_off_m2": 0.1275}) == (line,)
    assert plan_warnings(summary, CERT, None) == ()
