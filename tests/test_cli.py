"""The `gridplan` command end to end, as a new user runs it."""
import csv
import json

import numpy as np
import pytest
import yaml

from gridplan.cli import main

FAST = ["--routings", "4", "--quiet"]


def _run(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _polyline_length(path):
    path = np.asarray(path, dtype=float)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def _check_outputs(out, robots):
    names = {p.name for p in out.iterdir()}
    expected = {"plan.json", "routes.csv", "routes.geojson", "runs.csv", "plan.png", "plan.svg", "plan.html"}
    expected |= {f"waypoints_robot{k}.yaml" for k in range(1, robots + 1)}
    assert expected <= names
    assert not [n for n in names if n.endswith(".tmp")]
    data = json.loads((out / "plan.json").read_text())
    assert data["schema"] == "gridplan.plan/1"
    assert data["certificate"]["fraction"] == 1.0
    start = [data["start"]["x"], data["start"]["y"]]
    assert len(data["robots"]) == robots
    visited = sorted(g for r in data["robots"] for g in r["guards"])
    assert visited == list(range(len(data["guards"])))
    for r in data["robots"]:
        assert np.allclose(r["path"][0], start, atol=1e-3) and np.allclose(r["path"][-1], start, atol=1e-3)
        assert r["length_m"] == pytest.approx(_polyline_length(r["path"]), rel=1e-4, abs=1e-3)
    assert data["longest_m"] == pytest.approx(max(r["length_m"] for r in data["robots"]))
    assert data["longest_m"] >= data["lower_bound_m"] - 1e-6
    rows = list(csv.DictReader((out / "routes.csv").read_text().splitlines()))
    assert {int(r["robot"]) for r in rows} == set(range(1, robots + 1))
    geo = json.loads((out / "routes.geojson").read_text())
    assert sum(f["geometry"]["type"] == "LineString" for f in geo["features"]) == robots
    assert yaml.safe_load((out / "waypoints_robot1.yaml").read_text())["frame_id"] == "map"
    return data


def _png_colours(path):
    import matplotlib.image as mpimg

    img = mpimg.imread(path)[..., :3]
    assert img.shape[0] > 200 and img.shape[1] > 200
    saturated = img[(img.max(-1) - img.min(-1)) > 0.4]  # route colours, not grey map or pale tint
    return len(np.unique((saturated * 8).astype(int), axis=0))


def test_cli_plan_default_map_writes_every_file(tmp_path, capsys):
    """`gridplan plan` with no map plans on the project's map A and writes every output."""
    out = tmp_path / "A"
    code, stdout, stderr = _run(["plan", "--out", str(out), "--routings", "4", "--robots", "3"], capsys)
    assert code == 0, stderr
    assert "longest" in stdout and "coverage   1.0000" in stdout
    assert "region     interior 1 of 1, 2,383 m2" in stdout and "warning" not in stdout   # silent on map A
    assert _check_outputs(out, robots=3)["warnings"] == []
    assert _png_colours(out / "plan.png") >= 3  # the map plus coloured routes


@pytest.mark.parametrize("rel, extra", [
    ("ros/brsu-c069/map.yaml", []),
    ("ipa/lab_ipa.png", ["--resolution", "0.05"]),
])
def test_cli_plan_real_maps(shared_maps, tmp_path, capsys, rel, extra):
    """A ROS scan and a drawn floor plan from ../shared plan end to end."""
    out = tmp_path / "out"
    code, _, stderr = _run(["plan", str(shared_maps / rel), "--range", "3", "--robots", "2",
                            "--out", str(out), *extra, *FAST], capsys)
    assert code == 0, stderr
    _check_outputs(out, robots=2)


def test_cli_same_seed_same_plan(tmp_path, capsys):
    """Two runs with the same seed write the same plan.json apart from timings."""
    plans = []
    for name in ("a", "b"):
        code, _, err = _run(["plan", "maps/B.yaml", "--range", "4", "--robots", "2", "--seed", "3",
                             "--out", str(tmp_path / name), *FAST], capsys)
        assert code == 0, err
        data = json.loads((tmp_path / name / "plan.json").read_text())
        data.pop("timings_s")
        plans.append(data)
    assert plans[0] == plans[1]


@pytest.mark.parametrize("args, message", [
    (["plan", "no/such/map.yaml"], "no such file"),
    (["plan", "--range", "0"], "range_m must be > 0"),
    (["plan", "--range", "abc"], "not a number"),
    (["plan", "--range", "nan"], "finite"),
    (["plan", "--robots", "0"], "robots must be an integer >= 1"),
    (["plan", "--robots", "2.5"], "not an integer"),
    (["plan", "--method", "magic"], "unknown placement method 'magic'"),
    (["plan", "--start", "1000,1000"], "outside"),
    (["plan", "--start", "0.1,0.1"], "wall"),
    (["plan", "--start", "1,2,3"], "X,Y"),
])
def test_cli_bad_input_exits_2_with_one_line(tmp_path, capsys, args, message):
    """Each bad input: exit 2, one line naming the problem, no traceback, nothing written."""
    out = tmp_path / "out"
    code, _, stderr = _run([*args, "--out", str(out), "--quiet"], capsys)
    assert code == 2
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], stderr
    assert "Traceback" not in stderr
    assert not out.exists()


def test_cli_config_file_and_unknown_key(tmp_path, capsys):
    """A YAML config is read; a key that does not exist is named, exit 2."""
    good = tmp_path / "good.yaml"
    good.write_text("range_m: 4\nrobots: 2\nroutings: 2\nbp:\n  d_b_m: 1.0\n")
    code, _, err = _run(["plan", "maps/B.yaml", "--config", str(good), "--out", str(tmp_path / "o"), "--quiet"], capsys)
    assert code == 0, err
    assert json.loads((tmp_path / "o" / "plan.json").read_text())["params"]["bp"]["d_b_m"] == 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("range_m: 4\nrobtos: 2\n")
    code, _, err = _run(["plan", "--config", str(bad), "--out", str(tmp_path / "p"), "--quiet"], capsys)
    assert code == 2 and "unknown key 'robtos'" in err and not (tmp_path / "p").exists()


def test_cli_info_prints_summary_and_picture(shared_maps, tmp_path, capsys):
    code, out, err = _run(["info", str(shared_maps / "stage" / "autolab.png"), "--resolution", "0.025",
                           "--out", str(tmp_path)], capsys)
    assert code == 0, err
    assert "components" in out and "start" in out and (tmp_path / "info.png").stat().st_size > 1000


def test_cli_large_map_states_its_memory_estimate_before_planning(tmp_path, capsys, monkeypatch):
    """A map of at least LARGE_MAP_CELLS cells: the estimate is printed on stderr before the
    plan (here every map counts as large) and the summary sets the process's peak beside it."""
    import gridplan.cli as cli

    monkeypatch.setattr(cli, "LARGE_MAP_CELLS", 0)
    code, out, err = _run(["plan", "maps/B.yaml", "--range", "4", "--robots", "2", "--routings", "2",
                           "--out", str(tmp_path), "--no-html"], capsys)
    assert code == 0, err
    data = json.loads((tmp_path / "plan.json").read_text())
    estimate = data["map"]["memory_estimate_gib"]
    assert 0 < estimate < 8
    assert f"GiB of memory estimated (memory_budget_gib 8.0)" in err
    line = next(l for l in out.splitlines() if l.startswith("memory"))
    assert f"(estimated {estimate:.2f} GiB)" in line and "GiB peak of this process" in line
