"""Issue 30, limits that hold: Hypothesis draws command-line values (robots, range,
resolution, clean, speck, coverage, placements, routings, start), typos and extremes among
them, for ``gridplan plan`` on a small PNG. Each run either writes a plan that checks out
(certified coverage, every guard visited once, one route per robot, closed at the start) or
exits 2 with one line: never a hang, a traceback or a memory blow-up.

The runs go to ONE worker process (JAX and numba load once) under an address-space limit
(``RLIMIT_AS``, set by ``preexec_fn``): a blow-up becomes a MemoryError, which the worker
reports as a traceback, and the test fails. The limit: JAX and numba reserve about 2.3 GiB of
virtual memory on this map (VmPeak measured; their resident memory is about 0.7 GiB), so
4 GiB leaves room for the plan and none for a blow-up. Each run has ``RUN_LIMIT_S`` seconds;
the worker is started afresh after a failed run. Few examples, derandomized: the JAX
compilation cache holds their shapes after the first run of the suite.
"""
import json
import subprocess
import sys
import textwrap

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

ADDRESS_SPACE_BYTES = 4 * 1024 ** 3
RUN_LIMIT_S = 120

# the limit is set by the worker itself, before it imports anything: a preexec_fn would make
# subprocess fork this (JAX-loaded, threaded) process, which JAX warns about
WORKER = textwrap.dedent(f"""
    import resource
    resource.setrlimit(resource.RLIMIT_AS, ({ADDRESS_SPACE_BYTES}, {ADDRESS_SPACE_BYTES}))
    import contextlib, io, json, sys, traceback
    from gridplan.cli import main
    for line in sys.stdin:
        argv = json.loads(line)
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                status = main(argv)
        except BaseException:
            status, err = "traceback", io.StringIO(err.getvalue() + traceback.format_exc())
        print(json.dumps({{"status": status, "stderr": err.getvalue()}}), flush=True)
    """)


class Worker:
    """One ``gridplan.cli.main`` process that runs command lines sent to it, one at a time."""

    def __init__(self):
        self.proc = None

    def run(self, argv) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.proc.stdin.write(json.dumps(argv) + "\n")
        self.proc.stdin.flush()
        import selectors

        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            if not sel.select(RUN_LIMIT_S):
                self.close()
                pytest.fail(f"no answer in {RUN_LIMIT_S} s (a hang?): {argv}")
        line = self.proc.stdout.readline()
        if not line:
            stderr = self.proc.stderr.read()
            self.close()
            pytest.fail(f"the worker died (status {self.proc.returncode}; memory?): {argv}\n{stderr[-2000:]}")
        return json.loads(line)

    def close(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.communicate()
            self.proc = None


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.close()


@pytest.fixture(scope="module")
def map_png(tmp_path_factory):
    """40 x 60 cells: two rooms joined by a door, a pillar."""
    free = np.ones((40, 60), np.uint8) * 255
    free[[0, -1], :] = free[:, [0, -1]] = 0
    free[:, 30] = 0
    free[18:22, 30] = 255
    free[10:14, 12:16] = 0
    path = tmp_path_factory.mktemp("limits") / "rooms.png"
    cv2.imwrite(str(path), free)
    return path


# extremes beside ordinary values (the map is 3 x 2 m at 0.05 m/px), and at most one typo
ROBOTS = st.sampled_from([1, 2, 3, 5000])
RANGES = st.sampled_from(["1.5", "3", "1e6"])
RESOLUTIONS = st.sampled_from([None, "0.05", "0.1", "1e-6"])
CLEANS = st.sampled_from([None, "0", "0.5"])
SPECKS = st.sampled_from([None, "0", "5"])
COVERAGES = st.sampled_from([None, "0.9", "1"])
PLACEMENTS = st.sampled_from([None, "1", "2"])
ROUTINGS = st.sampled_from([None, "1", "2"])
STARTS = st.sampled_from([None, "0.7,1.0", "2.2,1.0"])
TYPOS = st.sampled_from([None, None, None, ("--robots", "0"), ("--range", "1e-9"), ("--range", "nan"),
                         ("--resolution", "1e6"), ("--coverage", "1.5"), ("--routings", "x"), ("--speck", "inf"),
                         ("--clean", "100"), ("--placements", "0"), ("--start", "100,100")])


@settings(max_examples=10, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(robots=ROBOTS, range_m=RANGES, resolution=RESOLUTIONS, clean=CLEANS, speck=SPECKS, coverage=COVERAGES,
       placements=PLACEMENTS, routings=ROUTINGS, start=STARTS, typo=TYPOS)
# the cases, always: more robots than guards, and a resolution typo with an absurd range
@example(robots=5000, range_m="3", resolution=None, clean=None, speck=None, coverage=None, placements=None,
         routings="2", start=None, typo=None)
@example(robots=3, range_m="1e6", resolution="1e-6", clean=None, speck=None, coverage=None, placements=None,
         routings=None, start=None, typo=None)
def test_any_command_line_plans_or_exits_2_with_one_line(worker, map_png, tmp_path_factory, robots, range_m,
                                                          resolution, clean, speck, coverage, placements,
                                                          routings, start, typo):
    out = tmp_path_factory.mktemp("out")
    flags = {"--robots": str(robots), "--range": range_m, "--resolution": resolution, "--clean": clean,
             "--speck": speck, "--coverage": coverage, "--placements": placements, "--routings": routings,
             "--start": start}
    if typo is not None:
        flags[typo[0]] = typo[1]
    argv = ["plan", str(map_png), "--out", str(out), "--format", "json,csv", "--quiet",
            *(word for flag, value in flags.items() if value is not None for word in (flag, value))]
    answer = worker.run(argv)
    lines = answer["stderr"].strip().splitlines()
    assert answer["status"] in (0, 2), answer
    if answer["status"] == 2:
        assert len(lines) == 1 and lines[0].startswith("gridplan: error: "), answer
        assert not out.exists() or not any(out.iterdir())
        return
    plan = json.loads((out / "plan.json").read_text())
    assert len(plan["robots"]) == robots
    target = float(flags["--coverage"] or 1)
    assert plan["certificate"]["fraction"] >= min(target, 1.0) - 1e-9
    visited = sorted(g for r in plan["robots"] for g in r["guards"])
    assert visited == list(range(len(plan["guards"])))
    dock = [plan["start"]["x"], plan["start"]["y"]]
    for r in plan["robots"]:
        assert np.allclose(r["path"][0], dock, atol=1e-3) and np.allclose(r["path"][-1], dock, atol=1e-3)
    assert plan["longest_m"] >= plan["lower_bound_m"] - 1e-6
    idle = sum(1 for r in plan["robots"] if not r["guards"])
    if robots > len(plan["guards"]):
        assert f"{idle} robots stay at the depot" in plan["note"]
    diagonal_m = float(np.hypot(plan["map"]["width_px"], plan["map"]["height_px"]) * plan["map"]["resolution_m"])
    assert plan["certificate"]["range_px"] * plan["map"]["resolution_m"] <= diagonal_m + 1e-9
