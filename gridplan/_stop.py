"""Stop signals that end a command within a moment, whatever it is computing (issue 30).

A Python signal handler runs only in the main thread, between bytecodes, with the GIL: a
numba kernel or a NumPy call that holds the GIL for seconds (6 s measured in a willow plan)
holds it off, so no thread inside the planning process can promise a prompt stop. The
program therefore runs each command in a forked child (its own process group) and stays a
small supervisor that always has its GIL: on SIGINT or SIGTERM it kills the child's group
(the child and a sweep's worker processes) with SIGKILL, removes the temporary files of the
child's atomic writes in flight (``announce`` / ``retire``, through a pipe), prints one line
and ends with 130 or 143. A final file is only ever made by renaming a complete, fsynced
temporary file (``gridplan.outputs.atomic_write``): it is the old one or the new one.

    status = supervise(run, stop_line)    # run() -> exit status, in the child

Where ``fork`` is missing, or the caller has threads (forking would copy their locks), the
command runs in the caller's process as before (``can_supervise``).
"""
from __future__ import annotations

import os
import select
import signal
import sys
import threading
import time

_STOPS = {signal.SIGINT: 130, signal.SIGTERM: 143}
_announce_fd: int | None = None     # set in the child: the write end of the supervisor's pipe


class _Stop(BaseException):
    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_stop(signum, frame):
    raise _Stop(signum)


def announce(tmp_path) -> None:
    """Tell the supervisor (if any) that ``tmp_path`` is about to be created and may be left
    behind by a kill; ``retire`` once it is renamed or removed."""
    _send(b"+", tmp_path)


def retire(tmp_path) -> None:
    _send(b"-", tmp_path)


def _send(kind: bytes, tmp_path) -> None:
    if _announce_fd is not None:
        # one write of less than PIPE_BUF bytes: never interleaved with another
        os.write(_announce_fd, kind + os.fsencode(str(tmp_path)) + b"\0")


def can_supervise() -> bool:
    """Whether ``supervise`` can fork here: POSIX, the main thread, no other thread."""
    return (hasattr(os, "fork") and threading.current_thread() is threading.main_thread()
            and threading.active_count() == 1)


def supervise(run, stop_line: str) -> int:
    """Run ``run()`` (returns an exit status) in a forked child and wait for it; a stop signal
    to this process kills the child's process group at once, removes the temporary files it
    announced, prints ``gridplan: interrupted|terminated; `` + ``stop_line`` and returns 130
    or 143. A child killed by another signal: one line, status 128 + the signal."""
    previous = {sig: signal.signal(sig, _raise_stop) for sig in _STOPS}
    pipe = child = None
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        read_fd, write_fd = os.pipe()
        pipe = _InFlight(read_fd)
        # no stop between the fork and knowing the child's pid (it would be left running)
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS)
        try:
            child = os.fork()
            if child == 0:
                _child(run, read_fd, write_fd, previous, blocked)      # never returns
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        os.close(write_fd)
        try:
            os.setpgid(child, child)        # as the child does: no window where a kill misses its group
        except OSError:
            pass
        return _wait(child, pipe)
    except _Stop as stop:
        for sig in _STOPS:                  # a second signal must not cut the clean-up short
            signal.signal(sig, signal.SIG_IGN)
        if child:
            _kill_group(child)
        if pipe is not None:
            pipe.remove_left()
        what = "interrupted" if stop.signum == signal.SIGINT else "terminated"
        print(f"gridplan: {what}; {stop_line}", file=sys.stderr, flush=True)
        return _STOPS[stop.signum]
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if pipe is not None:
            os.close(pipe.fd)


def _child(run, read_fd: int, write_fd: int, previous: dict, mask) -> None:
    """The forked command: its own process group (a terminal's Ctrl-C and ``timeout`` reach the
    supervisor only), killed with its parent (Linux), the default stop handlers until the
    command installs its own; leaves with ``os._exit``, never back into the caller's stack."""
    global _announce_fd
    status = 1
    try:
        os.close(read_fd)
        _announce_fd = write_fd
        os.setpgid(0, 0)
        _die_with_parent()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        status = run()
    except SystemExit as exc:
        status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:       # noqa: BLE001 -- the child must not unwind into the caller
        import traceback

        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when the supervisor dies (killed with SIGKILL itself)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))      # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() == 1:        # the supervisor died before prctl
        os._exit(1)


def _wait(child: int, pipe: "_InFlight") -> int:
    """Wait for the child, following its temporary files in flight; its exit status."""
    open_pipe = True
    while True:
        if open_pipe:
            ready, _, _ = select.select([pipe.fd], [], [], 0.05)
            if ready:       # a stop raised halfway through would lose what was read
                blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS)
                try:
                    open_pipe = pipe.read()
                finally:
                    signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        else:
            time.sleep(0.05)
        pid, status = os.waitpid(child, os.WNOHANG)
        if pid:
            break
    if os.WIFEXITED(status):
        return os.WEXITSTATUS(status)
    signum = os.WTERMSIG(status)
    _kill_group(child)                  # a sweep's workers, if the child died alone
    pipe.remove_left()
    try:
        name = signal.Signals(signum).name
    except ValueError:
        name = f"signal {signum}"
    print(f"gridplan: the planning process was killed by {name}"
          f"{' (out of memory?)' if signum == signal.SIGKILL else ''}; files already written are complete",
          file=sys.stderr, flush=True)
    return 128 + signum


class _InFlight:
    """The read end of the child's pipe and the temporary files it announced, not yet retired."""

    def __init__(self, fd: int):
        self.fd = fd
        self.paths: set[str] = set()
        self._pending = b""

    def read(self) -> bool:
        """Read what the child announced; False at the end of the pipe."""
        data = os.read(self.fd, 1 << 16)
        *records, self._pending = (self._pending + data).split(b"\0")
        for record in records:
            path = os.fsdecode(record[1:])
            if record[:1] == b"+":
                self.paths.add(path)
            else:
                self.paths.discard(path)
        return bool(data)

    def remove_left(self) -> None:
        """The child is dead: read what is left in the pipe, remove the files still in flight."""
        os.set_blocking(self.fd, False)
        try:
            while self.read():
                pass
        except BlockingIOError:
            pass
        for path in self.paths:
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass
        self.paths.clear()


def _kill_group(child: int) -> None:
    """SIGKILL the child's process group (the child, a sweep's worker processes) and reap the
    child."""
    for target in (lambda: os.killpg(child, signal.SIGKILL), lambda: os.kill(child, signal.SIGKILL)):
        try:
            target()
        except (ProcessLookupError, PermissionError):
            pass
    try:
        os.waitpid(child, 0)
    except ChildProcessError:
        pass
