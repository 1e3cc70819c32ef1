"""Issue 30, stops: the supervisor of ``gridplan._stop`` ends a command within 2 s of SIGTERM or
SIGINT even while the command holds the GIL in a long C call (which a Python signal handler
in the command's own process would wait for), removes the temporary file of a write in
flight, and passes the command's own exit status through. No JAX: each test takes < 2 s."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

# sum() over a range runs in C with the GIL held and no signal check: a stand-in for a long
# numba or NumPy call
BUSY = "sum(range(10 ** 13))"


def _start(body: str, *args):
    script = textwrap.dedent(body)
    proc = subprocess.Popen([sys.executable, "-c", script, *args], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.readline().strip() == "busy"
    time.sleep(0.2)
    return proc


def _stopped(proc, sig):
    sent = time.monotonic()
    proc.send_signal(sig)
    try:
        _, stderr = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()         # its busy child dies with it (PR_SET_PDEATHSIG)
        raise
    return proc.returncode, time.monotonic() - sent, stderr.strip().splitlines()


@pytest.mark.parametrize("sig, status, word", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
                         ids=["SIGTERM", "SIGINT"])
def test_a_stop_ends_a_command_that_holds_the_gil_within_2_s(sig, status, word):
    proc = _start(f"""
        import sys
        from gridplan import _stop
        def run():
            print("busy", flush=True)
            {BUSY}
            return 0
        sys.exit(_stop.supervise(run, "the stop line"))
        """)
    code, latency_s, lines = _stopped(proc, sig)
    assert code == status and latency_s < 2.0
    assert lines == [f"gridplan: {word}; the stop line"]


def test_a_write_in_flight_is_removed_and_the_old_file_kept(tmp_path):
    """Killed between writing the temporary file and renaming it: the old file as it was, no
    temporary file left."""
    target = tmp_path / "plan.json"
    target.write_text('{"old": 1}')
    proc = _start(f"""
        import sys
        from pathlib import Path
        from gridplan import _stop, outputs
        def busy_fsync(fd):
            print("busy", flush=True)
            {BUSY}
        def run():
            outputs.os.fsync = busy_fsync
            outputs.atomic_write(Path(sys.argv[1]), b'{{"new": 2, "and more": "..."}}')
            return 0
        sys.exit(_stop.supervise(run, "stopped"))
        """, str(target))
    assert len(list(tmp_path.iterdir())) == 2              # the temporary file exists now
    code, latency_s, _ = _stopped(proc, signal.SIGTERM)
    assert code == 143 and latency_s < 2.0
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"] and target.read_text() == '{"old": 1}'


def test_the_commands_status_passes_through_and_a_killed_command_says_so(tmp_path):
    run = subprocess.run([sys.executable, "-c", "import sys\nfrom gridplan import _stop\n"
                          "sys.exit(_stop.supervise(lambda: sys.exit(3), 'x'))"], capture_output=True, text=True)
    assert run.returncode == 3 and run.stderr == ""
    proc = _start("""
        import os, signal, sys
        from gridplan import _stop
        def run():
            print("busy", flush=True)
            os.kill(os.getpid(), signal.SIGKILL)      # as the kernel's out-of-memory killer would
        sys.exit(_stop.supervise(run, "x"))
        """)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGKILL
    assert stderr.strip().splitlines() == [
        "gridplan: the planning process was killed by SIGKILL (out of memory?); files already written are complete"]


def test_supervise_is_not_used_where_threads_run():
    """Forking copies other threads' locks, not the threads: the command then runs in place."""
    import threading

    from gridplan import _stop

    assert _stop.can_supervise() == (threading.active_count() == 1 and hasattr(os, "fork"))
    event = threading.Event()
    thread = threading.Thread(target=event.wait)
    thread.start()
    try:
        assert not _stop.can_supervise()
    finally:
        event.set()
        thread.join()
