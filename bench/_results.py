"""Write one benchmark's section of ``bench/RESULTS.md`` (the bench scripts' ``--write``).

``write_section("Visibility", table, "python bench/visibility.py --ranges 50")`` replaces the
section that starts with the line ``## Visibility`` (up to the next ``## `` heading), or appends
it, stamped with the command, the machine and ``git rev-parse --short HEAD``::

    ## Visibility

    - command: `python bench/visibility.py --ranges 50`
    - machine: shared 2-core x86-64 VM, no GPU
    - commit: 1a2b3c4 (2026-12-14)

    <body_markdown>

A bench script starts ``out = Capture(args.write)`` and ends with ``out.done("Visibility")``:
what it prints still goes to stdout and, with ``--write``, becomes the section's body (table
rows as they are, other lines as bullets).
"""
from __future__ import annotations

import io
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "RESULTS.md"
MACHINE = "shared 2-core x86-64 VM, no GPU"


def command_line() -> str:
    """The command that runs this process, as ``python bench/<script> <args>``."""
    script = Path(sys.argv[0]).resolve()
    try:
        script = script.relative_to(ROOT)
    except ValueError:
        pass
    return " ".join(["python", str(script), *(a for a in sys.argv[1:] if a != "--write")])


def _commit() -> str:
    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)

    head = git("rev-parse", "--short", "HEAD").stdout.strip() or "unknown"
    if git("diff", "--quiet", "HEAD", "--", "gridplan", "kernels").returncode != 0:
        head += ", with uncommitted changes to gridplan/ or kernels/"
    return f"{head} ({time.strftime('%Y-%m-%d')})"


def write_section(name: str, body_markdown: str, command: str | None = None, *,
                  machine: str = MACHINE, path: Path = RESULTS) -> None:
    """Replace (or append) the section ``## name`` of ``path`` with ``body_markdown``, stamped
    with ``command`` (default: this process's command line), ``machine`` and the commit."""
    section = (f"## {name}\n\n- command: `{command or command_line()}`\n- machine: {machine}\n"
               f"- commit: {_commit()}\n\n{body_markdown.strip()}\n")
    lines = path.read_text().splitlines(keepends=True) if path.exists() else ["# Benchmark results\n"]
    heading = f"## {name}"
    start = next((i for i, line in enumerate(lines) if line.rstrip() == heading), None)
    if start is None:
        text = "".join(lines).rstrip("\n") + "\n\n" + section
    else:
        end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
        after = "".join(lines[end:])
        text = "".join(lines[:start]) + section + ("\n" + after if after else "")
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def add_write_flag(parser) -> None:
    parser.add_argument("--write", action="store_true",
                        help="also write the printed table as this benchmark's section of bench/RESULTS.md")


def as_markdown(printed: str) -> str:
    """Table rows kept, other non-empty lines as bullets, a blank line between the two kinds."""
    out, prev_table = [], None
    for line in printed.splitlines():
        if not line.strip():
            continue
        is_table = line.lstrip().startswith("|")
        if prev_table is not None and is_table != prev_table:
            out.append("")
        out.append(line if is_table else "- " + line.lstrip("# "))
        prev_table = is_table
    return "\n".join(out)


class Capture(io.TextIOBase):
    """With ``write`` true, everything printed from now on is also kept; ``done(name)`` then
    writes it as section ``name`` (a run that fails before ``done`` writes nothing)."""

    def __init__(self, write: bool):
        self.enabled, self.stream, self.kept = write, sys.stdout, io.StringIO()
        if write:
            sys.stdout = self

    def write(self, text):
        self.kept.write(text)
        return self.stream.write(text)

    def flush(self):
        self.stream.flush()

    def isatty(self):
        return self.stream.isatty()

    def fileno(self):
        return self.stream.fileno()

    def done(self, name: str, command: str | None = None) -> None:
        if not self.enabled:
            return
        sys.stdout = self.stream
        write_section(name, as_markdown(self.kept.getvalue()), command)
        print(f"wrote section '{name}' of {RESULTS}")
