"""`gridplan sweep` and `gridplan report`: resumable, failure-tolerant, local or on Dask."""
import csv
import json

import pytest

from gridplan.cli import main
from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.maps import save_map
from gridplan.report import summarise
from gridplan.sweep import SweepSpec, read_results, run_sweep


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    grid = generate_office(OfficeSpec(width_m=16, height_m=10, layout="RCR", resolution_m=0.1), seed=1)
    save_map(grid, folder / "tiny.yaml")
    path = folder / "tiny_sweep.yaml"
    path.write_text(
        "maps: [tiny.yaml]\n"
        "ranges_m: [3]\n"
        "robots: [1, 2]\n"
        "methods: [rds, bp]\n"
        "placements: 2\n"
        "routings: 2\n"
    )
    return path


def _rows(results):
    return sorted((r["method"], r["placement_seed"], r["m"], r["routing_seed"], r["guards"], r["longest_m"])
                  for r in read_results(results))


def test_sweep_runs_resumes_and_reports(sweep_file, tmp_path):
    """4 tasks x 2 robot counts x 2 routing seeds = 16 rows; a second run recomputes nothing."""
    spec = SweepSpec.from_yaml(sweep_file)
    results = tmp_path / "results"
    first = run_sweep(spec, results, workers=2)
    assert (first.total, first.finished, first.failed) == (4, 4, ())
    rows = read_results(results)
    assert len(rows) == 16 and all(r["coverage"] == 1.0 for r in rows)
    stamps = {p.name: p.stat().st_mtime_ns for p in (results / "tasks").iterdir()}
    again = run_sweep(spec, results, workers=2)
    assert (again.skipped, again.finished) == (4, 0)
    assert stamps == {p.name: p.stat().st_mtime_ns for p in (results / "tasks").iterdir()}
    table = summarise(rows)
    assert {(r["range_m"], r["m"]) for r in table} == {(3.0, 1), (3.0, 2)}
    assert all(r["rl_percent"] > 0 for r in table)
    assert main(["report", str(results)]) == 0
    report = (results / "report.md").read_text()
    assert "RL %" in report and (results / "rl.png").exists()
    assert "Settings: clean-up clean_m 0.15 m, speck_m2 0.02 m^2; coverage target 1" in report and "BP raw cov" in report
    assert len(list(csv.DictReader((results / "report.csv").read_text().splitlines()))) == 2

    # the same seeds on a Dask cluster on loopback give the same rows
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                      processes=True) as cluster:
        on_dask = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert on_dask.finished == 4
    assert _rows(tmp_path / "dask") == _rows(results)


def test_sweep_task_error_is_recorded_and_others_finish(sweep_file, tmp_path):
    """A map that cannot be read fails its own tasks only, with the error on file."""
    bad = sweep_file.parent / "with_missing.yaml"
    bad.write_text(sweep_file.read_text().replace("maps: [tiny.yaml]", "maps: [tiny.yaml, missing.yaml]")
                   .replace("methods: [rds, bp]", "methods: [rds]").replace("placements: 2", "placements: 1"))
    outcome = run_sweep(SweepSpec.from_yaml(bad), tmp_path / "r", workers=1)
    assert outcome.finished == 1 and len(outcome.failed) == 1
    error = json.loads(next((tmp_path / "r" / "errors").glob("*.json")).read_text())
    assert "missing.yaml" in error["error"]


@pytest.mark.parametrize("text, message", [
    ("maps: [a.yaml]\nranges_m: [3]\nrobots: [2]\nmethods: [rds]\nplacemnts: 2\n", "unknown key 'placemnts'"),
    ("maps: [a.yaml]\nranges_m: [3]\nrobots: [2]\n", "missing key 'methods'"),
    ("maps: [a.yaml]\nranges_m: [0]\nrobots: [2]\nmethods: [rds]\n", "range_m must be > 0"),
    ("maps: [a.yaml]\nranges_m: [3]\nrobots: [2]\nmethods: [magic]\n", "unknown placement method"),
    ("maps: [a.yaml\n", "not valid YAML"),
])
def test_sweep_file_typos_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    assert main(["sweep", str(path), "--results", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_sweep_plan_map_section_turns_the_cleanup_off(tmp_path):
    """`plan: {map: {clean_m: 0, speck_m2: 0}}` runs the methods on the raw map."""
    from gridplan import sweep

    entry = sweep.MapEntry(str(tmp_path / "x.yaml"), None, None)
    grid = generate_office(OfficeSpec(width_m=16, height_m=10, layout="RCR", resolution_m=0.1), seed=2)
    save_map(grid, entry.path)
    raw = sweep._workspace(entry, 0.0, json.dumps({"map": {"clean_m": 0, "speck_m2": 0, "resolution_m": None}}))
    cleaned = sweep._workspace(entry, 0.0, json.dumps({"map": {"resolution_m": None}}))
    assert raw.cleanup is None and cleaned.cleanup is not None
