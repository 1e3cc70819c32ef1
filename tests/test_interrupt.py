"""Issue 7, nothing lost: real `gridplan sweep` and `gridplan plan` processes stopped by SIGINT
and SIGTERM leave every finished file intact and no partial or temporary file; the sweep
then resumes, skips what finished and completes. Exit status 130 (SIGINT) or 143 (SIGTERM),
one line on stderr.
"""
import csv
import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.maps import save_map
from gridplan.sweep import COLUMNS, read_results

PLACEMENTS, ROUTINGS = 15, 2
TOTAL = 2 * PLACEMENTS                  # tasks: 2 methods x placements


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("interrupt")
    grid = generate_office(OfficeSpec(width_m=14, height_m=9, layout="RCR", resolution_m=0.1), seed=2)
    save_map(grid, folder / "office.yaml")
    path = folder / "sweep.yaml"
    path.write_text(f"maps: [office.yaml]\nranges_m: [3]\nrobots: [2]\nmethods: [rds, bp]\n"
                    f"placements: {PLACEMENTS}\nroutings: {ROUTINGS}\n")
    return path


# `gridplan ARGS` as the script runs it (main() with no argv), with Ctrl-C handled even where
# a shell started the tests with SIGINT ignored (then Python would not install its handler)
SCRIPT = ("import signal, sys\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
          "from gridplan.cli import main\nsys.argv = ['gridplan', *sys.argv[1:]]\n"
          "print('ready', flush=True)\nsys.exit(main())\n")


def _start(args, env=None):
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, *args], text=True, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.readline().strip() == "ready"      # imports done, main() running
    return proc


def _task_files(results):
    folder = results / "tasks"
    return sorted(folder.glob("*.csv")) if folder.is_dir() else []


def _wait_for_tasks(proc, results, more_than, timeout=240):
    """Poll until more than `more_than` task files exist (the process must still be running)."""
    deadline = time.monotonic() + timeout
    while len(_task_files(results)) <= more_than:
        assert proc.poll() is None, f"the sweep ended before it could be interrupted: {proc.communicate()}"
        assert time.monotonic() < deadline, "no task finished in time"
        time.sleep(0.05)


def _assert_intact(results):
    """Every task file is complete and parseable, and no temporary or partial file is left."""
    leftovers = [p for p in results.rglob("*") if p.is_file() and (p.name.startswith(".") or p.suffix == ".tmp")]
    assert leftovers == []
    files = _task_files(results)
    assert {p.suffix for p in (results / "tasks").iterdir()} <= {".csv"}
    for path in files:
        rows = list(csv.DictReader(path.read_text().splitlines()))
        assert len(rows) == ROUTINGS and list(rows[0]) == COLUMNS, path
        assert all(float(r["coverage"]) == 1.0 and float(r["longest_m"]) > 0 for r in rows)
    assert not (results / "errors").exists() or not any((results / "errors").iterdir())
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in files}


def _stop(proc, sig, status, word):
    """Stop the process; it ends within 2 s (issue 30), whatever it computes."""
    sent = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert time.monotonic() - sent < 2.0
    assert proc.returncode == status, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and "Traceback" not in stderr, stderr
    return lines[0]


def _kill_a_worker(proc):
    """SIGKILL one worker process of the sweep (not the resource tracker); they are the
    grandchildren of the program (its supervised child runs the sweep, gridplan._stop)."""
    import psutil

    deadline = time.monotonic() + 60
    while True:
        workers = [c for c in psutil.Process(proc.pid).children(recursive=True)
                   if "spawn_main" in " ".join(c.cmdline()) and "resource_tracker" not in " ".join(c.cmdline())]
        if workers:
            workers[0].kill()
            return
        assert time.monotonic() < deadline, "no worker process found"
        time.sleep(0.05)


def test_sweep_stopped_by_sigint_sigterm_and_a_killed_worker_resumes_and_completes(sweep_file, tmp_path):
    """Stopped three ways, one after the other; each time the finished tasks stay as they were,
    nothing partial is left, and the next run carries on where the last one stopped."""
    results = tmp_path / "results"
    args = ["sweep", str(sweep_file), "--results", str(results), "--workers", "2", "--quiet"]
    kept = {}
    for how in ("SIGINT", "SIGTERM", "kill a worker"):
        proc = _start(args)
        _wait_for_tasks(proc, results, more_than=len(kept))
        if how == "SIGINT":
            assert "resume" in _stop(proc, signal.SIGINT, 130, "interrupted")
        elif how == "SIGTERM":
            assert "resume" in _stop(proc, signal.SIGTERM, 143, "terminated")
        else:
            _kill_a_worker(proc)
            _, stderr = proc.communicate(timeout=60)
            lines = stderr.strip().splitlines()
            assert proc.returncode == 1 and len(lines) == 1 and "worker process died" in lines[0], stderr
        now = _assert_intact(results)
        assert len(kept) < len(now) < TOTAL, how
        assert all(now[name] == before for name, before in kept.items()), how   # untouched
        kept = now

    final_run = subprocess.run([sys.executable, "-m", "gridplan.cli", *args[:-1]], capture_output=True, text=True,
                               timeout=300)
    assert final_run.returncode == 0, final_run.stderr
    done = re.search(r"(\d+) tasks: (\d+) already done, (\d+) finished now, (\d+) failed", final_run.stdout)
    assert done and tuple(map(int, done.groups())) == (TOTAL, len(kept), TOTAL - len(kept), 0)
    final = _assert_intact(results)
    assert len(final) == TOTAL
    assert all(final[name] == before for name, before in kept.items())
    assert len(read_results(results)) == TOTAL * ROUTINGS


@pytest.mark.parametrize("sig, status, word", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
                         ids=["SIGTERM", "SIGINT"])
def test_plan_stopped_mid_run_writes_nothing_partial(sweep_file, tmp_path, sig, status, word):
    """A plan stopped while it computes: the one-line message, its status, no file at all."""
    out = tmp_path / "out"
    proc = _start(["plan", str(sweep_file.parent / "office.yaml"), "--range", "2", "--robots", "3",
                   "--placements", "6", "--routings", "32", "--out", str(out), "--quiet"],
                  env=os.environ | {"GRIDPLAN_CACHE_DIR": "off"})   # it compiles: busy for a while
    time.sleep(1.0)
    assert proc.poll() is None
    _stop(proc, sig, status, word)
    leftovers = list(out.rglob("*")) if out.exists() else []
    assert leftovers == []


def test_a_write_stopped_halfway_leaves_the_old_file_and_no_temp(tmp_path, monkeypatch):
    """Files of an earlier run survive a write that is stopped halfway (atomic replace)."""
    import gridplan.outputs as outputs

    target = tmp_path / "plan.json"
    outputs.atomic_write(target, json.dumps({"ok": 1}).encode())

    def stop(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs.os, "fsync", stop)     # the new bytes are written, not yet renamed
    with pytest.raises(KeyboardInterrupt):
        outputs.atomic_write(target, b'{"ok": 2, "and much more": "..."}')
    assert json.loads(target.read_text()) == {"ok": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_signals_held_raises_the_stop_after_the_block():
    """A Ctrl-C inside ``_signals_held`` (C++ extensions loading) lets the block finish, then
    raises; the handler is the raising one again afterwards."""
    from gridplan import cli

    previous = signal.signal(signal.SIGINT, cli._raise_interrupted)
    cli._SIGNALS.clear()
    finished = False
    try:
        with pytest.raises(KeyboardInterrupt):
            with cli._signals_held():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)        # Python runs the handler here, between bytecodes
                finished = True
        assert finished and cli._SIGNALS == [signal.SIGINT]
        assert signal.getsignal(signal.SIGINT) is cli._raise_interrupted
    finally:
        signal.signal(signal.SIGINT, previous)
        cli._SIGNALS.clear()
