"""Stop latency (issue 30): SIGTERM / SIGINT sent at random moments into ``gridplan plan``.

One complete run first writes the plan's files into a folder (and gives the plan's duration,
unless ``--window`` says how far into a run to draw the moments); then each sample starts
``gridplan plan`` again into that folder, sends the signal at a moment drawn uniformly from
(0.2 s, window) after the launch, and checks: exit status 143 (SIGTERM) or 130 (SIGINT)
within ``--limit`` seconds of the signal, one line on stderr and no traceback, no temporary
file left, and every file in the folder complete (the earlier run's or a new one: plan.json,
geojson parse; CSV, YAML parse; PNG ends with its IEND chunk, SVG with ``</svg>``). Prints
the latency distribution (signal to exit) per signal.

    python bench/stops.py                                   # willow-full-0.05, 5 m, 4 robots, 20 + 20
    python bench/stops.py --samples 5 --window 60 --write
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from _results import Capture, add_write_flag  # bench/ helper; the script's folder is on sys.path

ROOT = Path(__file__).resolve().parents[1]
WILLOW = ROOT.parent / "shared" / "maps" / "ros" / "willow-full-0.05.pgm"
STATUS = {"TERM": (signal.SIGTERM, 143, "terminated"), "INT": (signal.SIGINT, 130, "interrupted")}
# the program as installed (`gridplan ...`), with Ctrl-C handled even where the shell that
# started the bench ignores SIGINT
SCRIPT = ("import signal, sys\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
          "from gridplan.cli import main\nsys.argv = ['gridplan', *sys.argv[1:]]\nsys.exit(main())\n")


def plan_command(args, out: Path) -> list[str]:
    return [sys.executable, "-c", SCRIPT, "plan", str(args.map), "--range", str(args.range), "--robots",
            str(args.robots), "--out", str(out), "--quiet"]


def complete(path: Path) -> bool:
    """Whether a plan file is whole (it parses, or ends as its format ends)."""
    data = path.read_bytes()
    try:
        if path.suffix in (".json", ".geojson"):
            json.loads(data)
        elif path.suffix == ".yaml":
            return isinstance(yaml.safe_load(data), dict)
        elif path.suffix == ".csv":
            rows = list(csv.reader(data.decode().splitlines()))
            return len(rows) >= 2 and all(len(r) == len(rows[0]) for r in rows)
        elif path.suffix == ".png":
            return data.endswith(b"IEND\xaeB`\x82")
        elif path.suffix == ".svg":
            return data.rstrip().endswith(b"</svg>")
    except ValueError:
        return False
    return True


def one_stop(args, out: Path, name: str, delay_s: float) -> dict:
    sig, status, word = STATUS[name]
    proc = subprocess.Popen(plan_command(args, out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay_s)
    if proc.poll() is not None:
        return {"signal": name, "delay_s": delay_s, "finished_first": True}
    sent = time.monotonic()
    proc.send_signal(sig)
    try:
        _, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, stderr = proc.communicate()
    latency = time.monotonic() - sent
    lines = stderr.strip().splitlines()
    leftovers = [p.name for p in out.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"]
    broken = [p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".") and not complete(p)]
    ok = (proc.returncode == status and latency <= args.limit and len(lines) == 1 and word in lines[0]
          and "Traceback" not in stderr and not leftovers and not broken)
    return {"signal": name, "delay_s": delay_s, "latency_s": latency, "status": proc.returncode, "ok": ok,
            "stderr": stderr.strip()[-300:], "leftovers": leftovers, "broken": broken}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", type=Path, default=WILLOW)
    parser.add_argument("--range", type=float, default=5.0)
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--samples", type=int, default=20, help="stops per signal")
    parser.add_argument("--signals", default="TERM,INT")
    parser.add_argument("--window", type=float, help="seconds into a run to draw the moments from "
                                                     "(default: one complete run's duration)")
    parser.add_argument("--limit", type=float, default=2.0, help="seconds from the signal to the exit")
    parser.add_argument("--seed", type=int, default=0)
    add_write_flag(parser)
    args = parser.parse_args()
    out_text = Capture(args.write)
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        t0 = time.monotonic()
        subprocess.run(plan_command(args, out), check=True, capture_output=True)
        full_s = time.monotonic() - t0
        window = args.window or full_s
        print(f"- map {args.map.name}, range {args.range:g} m, {args.robots} robots: a complete run "
              f"{full_s:.1f} s; signals at moments uniform in (0.2, {window:.1f}) s after the launch")
        results = [one_stop(args, out, name, rng.uniform(0.2, window))
                   for name in args.signals.split(",") for _ in range(args.samples)]
    print("| signal | stops | ok | latency median s | p90 s | max s | finished before the signal |")
    print("|---|---|---|---|---|---|---|")
    for name in args.signals.split(","):
        rs = [r for r in results if r["signal"] == name and not r.get("finished_first")]
        lat = sorted(r["latency_s"] for r in rs)
        p90 = lat[min(len(lat) - 1, int(0.9 * len(lat)))] if lat else float("nan")
        print(f"| SIG{name} | {len(rs)} | {sum(r['ok'] for r in rs)} | "
              f"{statistics.median(lat) if lat else float('nan'):.2f} | {p90:.2f} | {max(lat, default=float('nan')):.2f} | "
              f"{sum(1 for r in results if r['signal'] == name and r.get('finished_first'))} |")
    for r in results:
        if not r.get("finished_first") and not r["ok"]:
            print(f"- FAILED: {r}")
    print(f"- measured under load from parallel work (load average {os.getloadavg()[0]:.1f})")
    out_text.done("Stops")


if __name__ == "__main__":
    main()
