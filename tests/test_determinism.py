"""Issue 7, determinism: the same inputs and seeds give the same plan, byte for byte.

- Two fresh `gridplan plan` processes, one with the compilation cache off and one with it on,
  write byte-identical plan.json (the timings block aside), routes, runs and waypoints.
- Routing seeds solved one by one (`solve_minmax(..., seeds=[s])`, through
  `plan.route_guards`) give what the batched call (`seeds=[...]`) gives for each seed.
- Local processes vs a Dask cluster: `tests/test_sweep.py::test_sweep_runs_resumes_and_reports`
  runs the same sweep both ways and compares every row (guards, longest route per seed).
"""
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.maps import save_map
from gridplan.params import PlanParams
from gridplan.plan import place_guards, prepare, route_guards

TIMINGS = re.compile(rb'\n "timings_s": \{[^}]*\},')


@pytest.fixture(scope="module")
def office(tmp_path_factory):
    folder = tmp_path_factory.mktemp("office")
    grid = generate_office(OfficeSpec(width_m=14, height_m=9, layout="RCR", resolution_m=0.1), seed=4)
    return save_map(grid, folder / "office.yaml")


def test_two_fresh_processes_write_identical_files(office, tmp_path):
    """Cache off in one process, on in the other: the same bytes (timings aside)."""
    args = ["plan", str(office), "--range", "3", "--robots", "3", "--placements", "2", "--routings", "4",
            "--seed", "5", "--method", "rds", "--format", "json,csv,geojson,nav2", "--quiet"]
    procs = []
    for name, cache in (("off", "off"), ("on", None)):      # "on": the user's cache, warm if run before
        env = {k: v for k, v in os.environ.items() if k != "GRIDPLAN_CACHE_DIR"}
        env |= {"GRIDPLAN_CACHE_DIR": cache} if cache else {}
        procs.append(subprocess.Popen([sys.executable, "-m", "gridplan.cli", *args, "--out", str(tmp_path / name)],
                                      env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE))
    for proc in procs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err.decode()
    a, b = tmp_path / "off", tmp_path / "on"
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    assert {"plan.json", "routes.csv", "runs.csv", "routes.geojson", "waypoints_robot1.yaml"} <= set(names)
    for name in names:
        data_a, data_b = (a / name).read_bytes(), (b / name).read_bytes()
        if name == "plan.json":
            assert len(TIMINGS.findall(data_a)) == 1
            data_a, data_b = TIMINGS.sub(b"", data_a), TIMINGS.sub(b"", data_b)
        assert data_a == data_b, name


def test_routing_seeds_one_by_one_equal_batched(office):
    """Each seed alone gives the routes and lengths the batched call gives for it."""
    params = PlanParams(range_m=3.0, robots=3, method="bp")
    _, ws = prepare(office, params)
    placed = place_guards(ws, params, seed=1)
    seeds = (0, 1, 2, 3, 4, 5)
    batched = route_guards(placed, 3, seeds, params)
    assert batched.seeds == seeds
    for k, s in enumerate(seeds):
        alone = route_guards(placed, 3, [s], params)
        assert alone.per_seed_longest[0] == batched.per_seed_longest[k]
        assert alone.paper.per_seed_longest[0] == batched.paper.per_seed_longest[k]
        assert alone.improved.per_seed_total[0] == batched.improved.per_seed_total[k]
        if s == batched.best_seed:
            assert alone.routes == batched.routes
    # and the order of the seeds in the batch does not matter
    reordered = route_guards(placed, 3, seeds[::-1], params)
    assert np.array_equal(reordered.per_seed_longest[::-1], batched.per_seed_longest)

