"""``gridplan report``: a sweep's results in the layout of the paper's Tables 1-4.

Per map, range and robot count: the number of guards (average and standard deviation over
placement seeds) per method, the longest route (average and deviation over all placement x
routing runs) per method, and ``RL %`` = BP's average longest route relative to RDS's.
The longest route is the improved pipeline's (SOM + 2-opt + MinMax moves); ``RL paper %``
is the same ratio for the paper's own pipeline (SOM + 2-opt).
Written as ``report.md`` and ``report.csv``, with ``rl.png`` (RL % against range, one line
per robot count, one panel per map).
"""
from __future__ import annotations

import csv
import io
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from gridplan.outputs import atomic_write
from gridplan.sweep import check_results_dir, read_results

HEADER = ["map", "range_m", "m", "rds_guards_avg", "rds_guards_dev", "bp_guards_avg", "bp_guards_dev",
          "rds_longest_avg", "rds_longest_dev", "bp_longest_avg", "bp_longest_dev", "rl_percent",
          "rds_paper_avg", "bp_paper_avg", "rl_paper_percent",
          "rds_place_s", "bp_place_s", "rds_raw_coverage", "bp_raw_coverage", "runs"]


def summarise(rows: list[dict]) -> list[dict]:
    """One summary row per (map, range, m), the paper's statistics per method."""
    groups = defaultdict(list)
    for row in rows:
        groups[(row["map"], float(row["range_m"]), int(row["m"]))].append(row)
    table = []
    for (map_name, range_m, m), members in sorted(groups.items()):
        out = {"map": map_name, "range_m": range_m, "m": m, "runs": len(members)}
        for method in ("rds", "bp"):
            mine = [r for r in members if r["method"] == method]
            guards = {r["placement_seed"]: r["guards"] for r in mine}
            place_s = {r["placement_seed"]: r["placement_s"] for r in mine}
            longest = np.array([r["longest_m"] for r in mine], dtype=float)
            paper = np.array([r["longest_paper_m"] for r in mine], dtype=float)
            out[f"{method}_paper_avg"] = float(paper.mean()) if len(paper) else float("nan")
            out[f"{method}_guards_avg"] = float(np.mean(list(guards.values()))) if guards else float("nan")
            out[f"{method}_guards_dev"] = float(np.std(list(guards.values()))) if guards else float("nan")
            out[f"{method}_longest_avg"] = float(longest.mean()) if len(longest) else float("nan")
            out[f"{method}_longest_dev"] = float(longest.std()) if len(longest) else float("nan")
            out[f"{method}_place_s"] = float(np.median(list(place_s.values()))) if place_s else float("nan")
            raw = [r["raw_coverage"] for r in mine if "raw_coverage" in r]
            out[f"{method}_raw_coverage"] = float(np.mean(raw)) if raw else float("nan")
        out["rl_percent"] = 100.0 * out["bp_longest_avg"] / out["rds_longest_avg"]
        out["rl_paper_percent"] = 100.0 * out["bp_paper_avg"] / out["rds_paper_avg"]
        table.append(out)
    return table


def _fmt(v, digits=2) -> str:
    return "-" if isinstance(v, float) and np.isnan(v) else f"{v:.{digits}f}"


def settings_line(spec: dict | None) -> str:
    """The clean-up, coverage target and placement options of a sweep (its ``sweep.json``)."""
    from gridplan.params import PlanParams

    if spec is None:
        return "Settings: unknown (no sweep.json in the results folder)."
    plan = spec.get("plan") or {}
    p = PlanParams.from_dict({k: v for k, v in plan.items() if k != "start_xy"}, where="sweep.json")
    cleanup = ("off (raw map)" if p.map.clean_m == 0 and p.map.speck_m2 == 0
               else f"clean_m {p.map.clean_m:g} m, speck_m2 {p.map.speck_m2:g} m^2")
    return (f"Settings: clean-up {cleanup}; coverage target {p.coverage:g}; RDS prune {p.rds.prune}; "
            f"BP prune {p.bp.prune}, crumb_cells {p.bp.crumb_cells}; {spec.get('placements')} placements x "
            f"{spec.get('routings')} routings. Raw cov = exact fraction of the raw map's reachable free cells seen.")


def to_markdown(table: list[dict], spec: dict | None = None) -> str:
    lines = [settings_line(spec), ""]
    for map_name in sorted({r["map"] for r in table}):
        lines += [f"### {map_name}", "",
                  "| d (m) | n | RDS guards Avg | Dev | BP guards Avg | Dev | RDS longest Avg | Dev "
                  "| BP longest Avg | Dev | RL % | RL paper % | RDS place s | BP place s | RDS raw cov | BP raw cov |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in table if r["map"] == map_name):
            lines.append(
                f"| {r['range_m']:g} | {r['m']} | {_fmt(r['rds_guards_avg'], 1)} | {_fmt(r['rds_guards_dev'])} "
                f"| {_fmt(r['bp_guards_avg'], 1)} | {_fmt(r['bp_guards_dev'])} | {_fmt(r['rds_longest_avg'])} "
                f"| {_fmt(r['rds_longest_dev'])} | {_fmt(r['bp_longest_avg'])} | {_fmt(r['bp_longest_dev'])} "
                f"| {_fmt(r['rl_percent'], 1)} | {_fmt(r['rl_paper_percent'], 1)} | {_fmt(r['rds_place_s'])} | {_fmt(r['bp_place_s'])} "
                f"| {_fmt(r['rds_raw_coverage'], 4)} | {_fmt(r['bp_raw_coverage'], 4)} |")
        lines.append("")
    return "\n".join(lines)


def _csv_bytes(table) -> bytes:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=HEADER, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    return buf.getvalue().encode()


def _rl_plot(table) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps = sorted({r["map"] for r in table})
    fig, axes = plt.subplots(1, len(maps), figsize=(4 * len(maps), 3.5), squeeze=False)
    for ax, map_name in zip(axes[0], maps):
        rows = [r for r in table if r["map"] == map_name]
        for m in sorted({r["m"] for r in rows}):
            pts = sorted((r["range_m"], r["rl_percent"]) for r in rows if r["m"] == m)
            ax.plot(*zip(*pts), marker="o", label=f"{m} robots")
        ax.axhline(100, color="grey", linewidth=0.8, linestyle="--")
        ax.set_title(map_name)
        ax.set_xlabel("range (m)")
        ax.set_ylabel("RL % (BP / RDS longest route)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    return buf.getvalue()


def write_report(results_dir, out_dir=None) -> list[Path]:
    """Summarise a results folder into report.md, report.csv and rl.png."""
    results_dir = check_results_dir(results_dir)
    out_dir = Path(out_dir) if out_dir else results_dir
    table = summarise(read_results(results_dir))
    spec_path = results_dir / "sweep.json"
    spec = json.loads(spec_path.read_text()) if spec_path.exists() else None
    files = {"report.md": to_markdown(table, spec).encode(), "report.csv": _csv_bytes(table)}
    if table:
        files["rl.png"] = _rl_plot(table)
    for name, data in files.items():
        atomic_write(out_dir / name, data)
    return [out_dir / name for name in files]
