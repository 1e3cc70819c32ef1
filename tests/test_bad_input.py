"""Issue 7, bad input end to end: every case through the CLI (one line on stderr naming the
problem and the file, exit status 2, no traceback, nothing written) and through the API (the
library's exception type). A few run as real processes to prove there is no traceback.
Two edge cases must work instead: a range larger than the map, more robots than guards.
"""
import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

import gridplan
from gridplan.cli import main
from gridplan.errors import GridplanError, MapError, ParamError
from gridplan.params import MapParams, PlanParams
from gridplan.sweep import SweepSpec

ROS = {"image": "room.png", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
       "occupied_thresh": 0.65, "free_thresh": 0.196}
FAST = ["--routings", "2", "--quiet"]


def _yaml(meta: dict) -> str:
    return "".join(f"{k}: {json.dumps(v)}\n" for k, v in meta.items())


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Every broken input, and a good 3 x 4 m room (0.1 m cells) with a closet too small for a robot."""
    d = tmp_path_factory.mktemp("bad")
    room = np.zeros((32, 42), np.uint8)
    room[1:31, 1:31] = 255                      # the room, 3 x 3 m
    room[14:16, 36:38] = 255                    # a 2 x 2 cell closet, walled off
    cv2.imwrite(str(d / "room.png"), room)
    (d / "room.yaml").write_text(_yaml(ROS))
    good_png = (d / "room.png").read_bytes()
    f = {"dir": d, "room_png": d / "room.png", "room_yaml": d / "room.yaml"}

    f["missing"] = d / "no_such_map.yaml"
    (d / "folder.png").mkdir()
    f["directory"] = d / "folder.png"
    (d / "empty.png").write_bytes(b"")
    f["empty"] = d / "empty.png"
    (d / "trunc.png").write_bytes(good_png[: len(good_png) // 2])
    f["truncated"] = d / "trunc.png"
    (d / "text.png").write_text("this is not an image\n")
    f["text"] = d / "text.png"
    (d / "zero.pgm").write_bytes(b"P5\n0 0\n255\n")
    f["zero_px"] = d / "zero.pgm"
    cv2.imwrite(str(d / "one.png"), np.full((1, 1), 255, np.uint8))
    f["one_px"] = d / "one.png"
    cv2.imwrite(str(d / "black.png"), np.zeros((20, 20), np.uint8))
    f["no_free"] = d / "black.png"
    specks = np.zeros((30, 30), np.uint8)
    specks[2::4, 2::4] = 255                    # isolated free pixels
    cv2.imwrite(str(d / "specks.png"), specks)
    f["specks"] = d / "specks.png"
    (d / "notyaml.yaml").write_text("image: [room.png\n  resolution: : 0.1\n")
    f["not_yaml"] = d / "notyaml.yaml"
    for key in ROS:
        (d / f"no_{key}.yaml").write_text(_yaml({k: v for k, v in ROS.items() if k != key}))
        f[f"no_{key}"] = d / f"no_{key}.yaml"
    for name, change in {
        "missing_image": {"image": "gone.png"},
        "res_zero": {"resolution": 0},
        "res_negative": {"resolution": -0.1},
        "mode": {"mode": "fancy"},
        "free_thresh_high": {"free_thresh": 1.5},
        "occ_thresh_negative": {"occupied_thresh": -0.1},
        "free_above_occ": {"free_thresh": 0.8, "occupied_thresh": 0.3},
    }.items():
        (d / f"{name}.yaml").write_text(_yaml(ROS | change))
        f[name] = d / f"{name}.yaml"
    (d / "config_typo.yaml").write_text("range_m: 2\nrobtos: 2\n")
    f["config_typo"] = d / "config_typo.yaml"
    (d / "config_nested_typo.yaml").write_text("bp:\n  d_bm: 1.0\n")
    f["config_nested_typo"] = d / "config_nested_typo.yaml"
    (d / "config_neighbours.yaml").write_text("local_search:\n  neighbours: 0\n")
    f["config_neighbours"] = d / "config_neighbours.yaml"
    (d / "config_not_yaml.yaml").write_text("range_m: [2\n")
    f["config_not_yaml"] = d / "config_not_yaml.yaml"
    return f


def _api(path_key, exc, **params):
    """The same case through `gridplan.plan(path, PlanParams(...))`."""
    def call(f):
        with pytest.raises(exc):
            gridplan.plan(f[path_key], PlanParams(routings=2, **params))
    return call


def _params(exc, **params):
    def call(f):
        with pytest.raises(exc):
            PlanParams(**params)
    return call


def _map_params(**kwargs):
    def call(f):
        with pytest.raises(ParamError):
            MapParams(**kwargs)
    return call


def _config(key):
    def call(f):
        with pytest.raises(ParamError):
            PlanParams.from_yaml(f[key])
    return call


# id: (CLI args with {key} for fixture paths, words the one line must hold, API check)
ROOM = ["{room_yaml}"]
CASES = {
    "missing file": (["{missing}"], ["{missing}", "no such file"], _api("missing", MapError)),
    "a directory": (["{directory}"], ["{directory}", "is a directory"], _api("directory", MapError)),
    "zero-byte file": (["{empty}"], ["{empty}", "empty"], _api("empty", MapError)),
    "truncated png": (["{truncated}"], ["{truncated}", "not a readable image"], _api("truncated", MapError)),
    "text named .png": (["{text}"], ["{text}", "not a readable image"], _api("text", MapError)),
    "image of 0 pixels": (["{zero_px}"], ["{zero_px}"], _api("zero_px", MapError)),
    "image of 1 pixel": (["{one_px}"], ["{one_px}", "1 pixel"], _api("one_px", MapError)),
    "no free cell": (["{no_free}"], ["{no_free}", "no free cell"], _api("no_free", MapError)),
    "specks smaller than robot": (["{specks}", "--robot-radius", "0.2"], ["{specks}", "fits nowhere"],
                                  _api("specks", MapError, robot_radius_m=0.2)),
    "yaml not yaml": (["{not_yaml}"], ["{not_yaml}", "not valid YAML"], _api("not_yaml", MapError)),
    **{f"yaml missing {key}": ([f"{{no_{key}}}"], [f"{{no_{key}}}", "missing required key", key],
                               _api(f"no_{key}", MapError)) for key in ROS},
    "yaml names a missing image": (["{missing_image}"], ["{missing_image}", "gone.png", "no such file"],
                                   _api("missing_image", MapError)),
    "yaml resolution 0": (["{res_zero}"], ["{res_zero}", "resolution must be > 0"], _api("res_zero", MapError)),
    "yaml resolution < 0": (["{res_negative}"], ["{res_negative}", "resolution must be > 0"],
                            _api("res_negative", MapError)),
    "flag resolution 0": (["{room_png}", "--resolution", "0"], ["resolution", "> 0"],
                          _api("room_png", ParamError, map=MapParams(resolution_m=0.0))),
    "flag resolution < 0": (["{room_png}", "--resolution", "-0.05"], ["resolution", "> 0"],
                            _api("room_png", ParamError, map=MapParams(resolution_m=-0.05))),
    "unknown mode": (["{mode}"], ["{mode}", "unknown mode", "fancy"], _api("mode", MapError)),
    "free_thresh above 1": (["{free_thresh_high}"], ["{free_thresh_high}", "free_thresh", "[0, 1]"],
                            _api("free_thresh_high", MapError)),
    "occupied_thresh below 0": (["{occ_thresh_negative}"], ["{occ_thresh_negative}", "occupied_thresh", "[0, 1]"],
                                _api("occ_thresh_negative", MapError)),
    "free above occupied": (["{free_above_occ}"], ["{free_above_occ}", "above occupied_thresh"],
                            _api("free_above_occ", MapError)),
    "start outside the map": ([*ROOM, "--start", "50,1"], ["{room_yaml}", "outside"],
                              _api("room_yaml", ParamError, start_xy=(50.0, 1.0))),
    "start in a wall": ([*ROOM, "--start", "0.05,0.05"], ["{room_yaml}", "wall"],
                        _api("room_yaml", ParamError, start_xy=(0.05, 0.05))),
    "start where the robot does not fit": ([*ROOM, "--start", "3.65,1.65", "--robot-radius", "0.15"],
                                           ["{room_yaml}", "robot radius"],
                                           _api("room_yaml", ParamError, start_xy=(3.65, 1.65), robot_radius_m=0.15)),
    "second dock in a wall": ([*ROOM, "--robots", "2", "--start", "1,1", "--start", "0.05,0.05"],
                              ["{room_yaml}", "start 2", "(0.05, 0.05)", "wall"],
                              _api("room_yaml", ParamError, robots=2, start_xy=((1.0, 1.0), (0.05, 0.05)))),
    "docks in different components": ([*ROOM, "--robots", "2", "--start", "1,1", "--start", "3.65,1.65"],
                                      ["{room_yaml}", "start 2", "(3.65, 1.65)", "cannot reach start 1"],
                                      _api("room_yaml", ParamError, robots=2,
                                           start_xy=((1.0, 1.0), (3.65, 1.65)))),
    "dock count not 1 or robots": ([*ROOM, "--robots", "3", "--start", "1,1", "--start", "2,2"],
                                   ["start", "2 docks for 3 robots"],
                                   _params(ParamError, robots=3, start_xy=((1.0, 1.0), (2.0, 2.0)))),
    "dwell < 0": ([*ROOM, "--speed", "0.5", "--dwell", "-1"], ["dwell_s", ">= 0", "-1"],
                  _params(ParamError, speed_mps=0.5, dwell_s=-1.0)),
    "speed 0": ([*ROOM, "--speed", "0"], ["speed_mps", "> 0", "0"], _params(ParamError, speed_mps=0.0)),
    "dwell without a speed": ([*ROOM, "--dwell", "5"], ["dwell_s", "needs speed_mps"],
                              _params(ParamError, dwell_s=5.0)),
    "range 0": ([*ROOM, "--range", "0"], ["range_m", "> 0"], _params(ParamError, range_m=0.0)),
    "range < 0": ([*ROOM, "--range", "-2"], ["range_m", "> 0"], _params(ParamError, range_m=-2.0)),
    "range NaN": ([*ROOM, "--range", "nan"], ["range_m", "finite"], _params(ParamError, range_m=float("nan"))),
    "range infinite": ([*ROOM, "--range", "inf"], ["range_m", "finite"], _params(ParamError, range_m=float("inf"))),
    "range not a number": ([*ROOM, "--range", "3m"], ["not a number", "3m"], _params(ParamError, range_m="3m")),
    "range below one cell": ([*ROOM, "--range", "0.05"], ["range_m", "smaller than one cell"],
                             _api("room_yaml", ParamError, range_m=0.05)),
    "robots 0": ([*ROOM, "--robots", "0"], ["robots", ">= 1"], _params(ParamError, robots=0)),
    "robots negative": ([*ROOM, "--robots", "-2"], ["robots", ">= 1"], _params(ParamError, robots=-2)),
    "robots not an integer": ([*ROOM, "--robots", "2.5"], ["not an integer", "2.5"], _params(ParamError, robots=2.5)),
    "coverage 0": ([*ROOM, "--coverage", "0"], ["coverage", "(0, 1]", "0.0"], _params(ParamError, coverage=0.0)),
    "coverage 1.5": ([*ROOM, "--coverage", "1.5"], ["coverage", "(0, 1]", "1.5"], _params(ParamError, coverage=1.5)),
    "clean < 0": ([*ROOM, "--clean", "-1"], ["clean_m", ">= 0", "-1"],
                  _map_params(clean_m=-1.0)),
    "speck NaN": ([*ROOM, "--speck", "nan"], ["speck_m2", "finite", "nan"], _map_params(speck_m2=float("nan"))),
    "unknown method": ([*ROOM, "--method", "magic"], ["unknown placement method 'magic'"],
                       _params(ParamError, method="magic")),
    "unknown config key": ([*ROOM, "--config", "{config_typo}"], ["{config_typo}", "unknown key 'robtos'"],
                           _config("config_typo")),
    "unknown nested config key": ([*ROOM, "--config", "{config_nested_typo}"],
                                  ["{config_nested_typo}", "unknown key 'd_bm'"], _config("config_nested_typo")),
    "local search neighbours 0": ([*ROOM, "--config", "{config_neighbours}"],
                                  ["{config_neighbours}", "neighbours must be an integer >= 1"],
                                  _config("config_neighbours")),
    "config not yaml": ([*ROOM, "--config", "{config_not_yaml}"], ["{config_not_yaml}", "not valid YAML"],
                        _config("config_not_yaml")),
    "missing config file": ([*ROOM, "--config", "{missing}"], ["{missing}", "not found"], _config("missing")),
}


def _fill(items, f):
    return [item.format(**{k: v for k, v in f.items()}) for item in items]


def _assert_nothing_written(folder):
    assert not folder.exists() or not any(folder.rglob("*")), sorted(folder.rglob("*"))


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bad_input_cli_one_line_exit_2_nothing_written(files, tmp_path, monkeypatch, capsys, case):
    args, words, _ = CASES[case]
    monkeypatch.chdir(tmp_path)           # the default ./gridplan-out must not appear either
    out = tmp_path / "out"
    code = main(["plan", *_fill(args, files), "--out", str(out), *FAST])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("gridplan: error: "), err
    for word in _fill(words, files):
        assert word in lines[0], (word, lines[0])
    assert "Traceback" not in err
    _assert_nothing_written(out)
    assert list(tmp_path.iterdir()) == []
    assert not list(files["dir"].glob("*.tmp")) and not list(files["dir"].glob(".*"))


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bad_input_api_raises_library_error(files, case):
    CASES[case][2](files)


PROCESS_CASES = ["truncated png", "start in a wall", "robots 0", "sweep typo"]


def test_bad_input_real_processes_no_traceback(files, tmp_path):
    """`python -m gridplan.cli plan ...` as processes (started together, to save time):
    exit 2, one line on stderr, nothing on stdout, nothing written."""
    procs = {}
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(_sweep_text(files, "robts: [2]\n"))
    for k, case in enumerate(PROCESS_CASES):
        cwd = tmp_path / f"cwd{k}"
        cwd.mkdir()
        if case == "sweep typo":
            args, words = ["sweep", str(sweep), "--results", str(cwd / "results"), "--quiet"], [str(sweep), "'robts'"]
        else:
            args, words, _ = CASES[case]
            args = ["plan", *_fill(args, files), "--out", str(cwd / "out"), *FAST]
            words = _fill(words, files)
        cmd = [sys.executable, "-m", "gridplan.cli", *args]
        procs[case] = (subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True),
                       words, cwd)
    for case, (proc, words, cwd) in procs.items():
        stdout, stderr = proc.communicate(timeout=180)
        assert proc.returncode == 2, (case, stderr)
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in stderr, (case, stderr)
        assert all(word in lines[0] for word in words), (case, lines[0])
        assert stdout == ""
        assert list(cwd.iterdir()) == [], case


# --- edge cases that must work --------------------------------------------------------------


def test_range_larger_than_the_map_works_with_few_guards(files, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["plan", str(files["room_yaml"]), "--range", "100", "--robots", "2", "--out", str(out),
                 "--format", "json", *FAST])
    assert code == 0, capsys.readouterr().err
    data = json.loads((out / "plan.json").read_text())
    assert data["certificate"]["fraction"] == 1.0
    assert 1 <= len(data["guards"]) <= 2


def test_robot_radius_above_zero_plans(files, tmp_path, capsys):
    """A robot radius > 0 plans (it once failed inside place() for any radius but 0)."""
    out = tmp_path / "out"
    code = main(["plan", str(files["room_yaml"]), "--range", "3", "--robots", "2", "--robot-radius", "0.15",
                 "--out", str(out), "--format", "json", *FAST])
    assert code == 0, capsys.readouterr().err
    assert json.loads((out / "plan.json").read_text())["certificate"]["fraction"] == 1.0


def test_more_robots_than_guards_works_and_says_so(files, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["plan", str(files["room_yaml"]), "--range", "5", "--robots", "4", "--out", str(out),
                 "--routings", "2"])
    stdout = capsys.readouterr().out
    assert code == 0
    data = json.loads((out / "plan.json").read_text())
    idle = sum(1 for r in data["robots"] if not r["guards"])
    assert len(data["robots"]) == 4 and idle >= 3
    assert f"{idle} robots stay at the depot" in data["note"]
    assert "stay at the depot" in stdout
    for r in data["robots"]:                # an idle robot's route is the start point alone
        start = [data["start"]["x"], data["start"]["y"]]
        assert np.allclose(r["path"][0], start, atol=1e-3) and np.allclose(r["path"][-1], start, atol=1e-3)


# --- sweep files ----------------------------------------------------------------------------

SWEEP_OK = "maps: [{room}]\nranges_m: [3]\nrobots: [2]\nmethods: [bp]\nplacements: 1\nroutings: 2\n"
SWEEP_TYPOS = {
    "top-level key": ("placemnts: 1\n", "unknown key 'placemnts'"),
    "map entry key": ("maps: [{{path: {room}, resolution: 0.1}}]\n", "unknown key 'resolution'"),
    "plan section key": ("plan: {{robot_radius: 0.1}}\n", "unknown key 'robot_radius'"),
    "robots not a list": ("robots: 2\n", "robots must be a non-empty list"),
    "robots 0": ("robots: [0]\n", "robots must be an integer >= 1"),
    "placements 0": ("placements: 0\n", "placements must be an integer >= 1"),
    "range NaN": ("ranges_m: [.nan]\n", "range_m must be a finite number"),
    "method typo": ("methods: [bpp]\n", "unknown placement method 'bpp'"),
    "speed in a sweep": ("plan: {{speed_mps: 0.5}}\n", "speed_mps is not a sweep setting"),
}


def _sweep_text(files, typo: str) -> str:
    lines = {line.split(":")[0]: line for line in SWEEP_OK.format(room=files["room_yaml"]).splitlines()}
    typo = typo.format(room=files["room_yaml"])
    key = typo.split(":")[0]
    if key in lines:
        lines[key] = typo.rstrip("\n")
        return "\n".join(lines.values()) + "\n"
    return "\n".join(lines.values()) + "\n" + typo


@pytest.mark.parametrize("typo", SWEEP_TYPOS, ids=list(SWEEP_TYPOS))
def test_sweep_file_typo_cli_and_api(files, tmp_path, capsys, typo):
    text, message = SWEEP_TYPOS[typo]
    path = tmp_path / "sweep.yaml"
    path.write_text(_sweep_text(files, text))
    results = tmp_path / "results"
    assert main(["sweep", str(path), "--results", str(results), "--quiet"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and str(path) in lines[0], lines
    assert not results.exists()
    with pytest.raises(ParamError):
        SweepSpec.from_yaml(path)


def test_every_library_error_is_a_value_error_subclass():
    """Callers may catch GridplanError (or ValueError) for every documented bad input."""
    assert issubclass(MapError, GridplanError) and issubclass(ParamError, GridplanError)
    assert issubclass(GridplanError, ValueError)
