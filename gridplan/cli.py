"""The ``gridplan`` command: a thin shell over the library.

    gridplan plan [MAP] [--range 3] [--robots 3] [--start X,Y] ... [--out DIR]
    gridplan info MAP
    gridplan sweep SWEEP.yaml [--results DIR] [--workers 2] [--scheduler tcp://host:port]
    gridplan report RESULTS_DIR [--out DIR]
    gridplan view PLAN_DIR [--map MAP]
    gridplan replan PLAN_DIR --progress PROGRESS --out DIR [--speed V] [--dwell S]

Bad input ends with one line naming the problem on stderr, exit status 2, and no files.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import logging
import os
import sys
from pathlib import Path

from gridplan.errors import GridplanError

EXIT_BAD_INPUT = 2
LARGE_MAP_CELLS = 4_000_000   # maps of at least this many cells get the memory estimate before planning


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit status 2."""

    def error(self, message):
        raise GridplanError(message)


def _number_pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    return x, y


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


class _VersionAction(argparse.Action):
    """``--version``: the version and the numba kernels' compile state (``gridplan.numba_cache``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        with _signals_held():            # numba's extensions load here
            from gridplan._version import __version__
            from gridplan.numba_cache import PLAN_MODULES, kernel_state

            state = kernel_state(PLAN_MODULES)     # a plan's kernels (a re-plan's compile on first use)
        print(f"gridplan {__version__}; {state.describe()}")
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gridplan", description="Multi-robot inspection planning on floor plans.")
    parser.add_argument("--version", action=_VersionAction, nargs=0,
                        help="print the version and whether the CPU kernels are compiled, then exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="place sensing locations and plan MinMax routes")
    p.add_argument("map", nargs="?", help="ROS map YAML, image or Moving AI grid (default: the project's map A), or a "
                                          "building file (YAML with floors:, needs --speed)")
    p.add_argument("--range", dest="range_m", type=_number, help="sensing range in metres (default 3)")
    p.add_argument("--robots", type=_integer, help="number of robots (default 3)")
    p.add_argument("--start", dest="start_xy", type=_number_pair, action="append",
                   help="start point X,Y in metres (world frame); once for all robots, or once per robot "
                        "(each robot's own dock)")
    p.add_argument("--speed", dest="speed_mps", type=_number,
                   help="robot speed in m/s: minimise the longest mission time instead of the longest route")
    p.add_argument("--dwell", dest="dwell_s", type=_number,
                   help="seconds spent at each sensing location (default 0; needs --speed)")
    p.add_argument("--resolution", dest="resolution_m", type=_number, help="metres per pixel of a bare image or grid (default 0.05)")
    p.add_argument("--method", help="placement method: bp or rds (default bp)")
    p.add_argument("--coverage", type=_number,
                   help="fraction of the targets to see, in (0, 1] (default 1; below 1: fewer guards, faster)")
    _cleanup_flags(p)
    p.add_argument("--robot-radius", dest="robot_radius_m", type=_number, help="robot radius in metres (default 0)")
    _zone_flags(p)
    p.add_argument("--placements", type=_integer, help="placement seeds (default 1)")
    p.add_argument("--routings", type=_integer, help="routing seeds per placement, batched (default 16)")
    p.add_argument("--seed", type=_integer, help="first seed (default 0)")
    p.add_argument("--time-limit", dest="time_limit_s", type=_number,
                   help="seconds routing may take (default 10; the search stops sooner when it converges)")
    p.add_argument("--cell", dest="cell_m", type=_number,
                   help="planning cell in metres, a multiple of the map's resolution: placement and routes on "
                        "that coarser grid, certificate at the map's own (default: the map's, or coarser "
                        "above max_cells)")
    p.add_argument("--memory-budget", dest="memory_budget_gib", type=_number,
                   help="refuse maps estimated to need more GiB (default 8)")
    p.add_argument("--config", help="YAML file of PlanParams; flags given here override it")
    p.add_argument("--out", help="output folder (default ./gridplan-out/<map name>/)")
    p.add_argument("--format", default=",".join(_formats()),
                   help="comma-separated outputs among json,csv,geojson,nav2,png,svg,html (plan.json is always written)")
    p.add_argument("--no-html", dest="no_html", action="store_true", help="do not write plan.html (the page viewer)")
    p.add_argument("--quiet", action="store_true", help="no progress bars, no summary")

    i = sub.add_parser("info", help="what the loader sees in a map, and a picture of it")
    i.add_argument("map")
    i.add_argument("--resolution", dest="resolution_m", type=_number)
    i.add_argument("--start", dest="start_xy", type=_number_pair)
    i.add_argument("--robot-radius", dest="robot_radius_m", type=_number, default=0.0)
    _cleanup_flags(i)
    i.add_argument("--out", help="folder for info.png (default ./gridplan-out/<map name>/)")

    s = sub.add_parser("sweep", help="run a grid of maps x ranges x robots x methods x seeds, resumably")
    s.add_argument("sweep_file")
    s.add_argument("--results", help="results folder (default ./gridplan-sweeps/<sweep name>/)")
    s.add_argument("--workers", type=_integer, default=2, help="local worker processes (default 2)")
    s.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")
    s.add_argument("--quiet", action="store_true")

    q = sub.add_parser("replan", help="re-plan a saved plan's remaining stops from where the robots are")
    q.add_argument("plan_dir", help="folder of the plan (its plan.json)")
    q.add_argument("--progress", required=True, help="YAML or JSON: per robot the stops done, where it is, "
                                                     "whether it is available (README: Re-planning)")
    q.add_argument("--speed", dest="speed_mps", type=_number, help="robot speed in m/s (default: the plan's)")
    q.add_argument("--dwell", dest="dwell_s", type=_number, help="seconds at each sensing location (default: the plan's)")
    q.add_argument("--routings", type=_integer, default=0,
                   help="SOM routing seeds on the pair-node matrix, a second start for the open routes' search "
                        "(default 0: routes built by insertion only, no JAX)")
    q.add_argument("--kicks", type=_integer, default=100, help="ruin-and-recreate rounds of the open routes (default 100)")
    q.add_argument("--seed", type=_integer, help="first routing seed (default: the plan's)")
    q.add_argument("--skip-unreachable", action="store_true",
                   help="plan the guards that can be reached and list the others (default: an error)")
    q.add_argument("--out", required=True, help="output folder for the re-plan")
    q.add_argument("--format", default=",".join(_formats()), help="as for plan")
    q.add_argument("--quiet", action="store_true", help="no summary")

    r = sub.add_parser("report", help="the paper's Tables 1-4 from a sweep's results")
    r.add_argument("results_dir")
    r.add_argument("--out", help="folder for report.md, report.csv, rl.png (default: the results folder)")

    v = sub.add_parser("view", help="rewrite PLAN_DIR/plan.html (the page viewer) from its plan.json")
    v.add_argument("plan_dir")
    v.add_argument("--map", help="the plan's map file (default: plan.json's map.source)")
    return parser


def _cleanup_flags(p) -> None:
    p.add_argument("--clean", dest="clean_m", type=_number,
                   help="scan clean-up: free slivers narrower than this many metres stop being targets "
                        "(default 0.15; 0 = off)")
    p.add_argument("--speck", dest="speck_m2", type=_number,
                   help="scan clean-up: blocked islands smaller than this many square metres stop blocking "
                        "sight (default 0.02; 0 = off)")
    p.add_argument("--outside", action="store_const", const=True, default=None,
                   help="the default start may lie outside the building (the largest free region anywhere), "
                        "for outdoor yards; without it, a drawn plan's building is planned")


def _zone_flags(p) -> None:
    zone_file = "a Nav2 costmap filter mask (YAML), a GeoJSON file of polygons (world metres) or an image of the map's size"
    p.add_argument("--keepout", action="append", metavar="FILE",
                   help=f"cells robots must not enter (no guard, no path; still seen): {zone_file}; repeatable")
    p.add_argument("--ignore", action="append", metavar="FILE",
                   help=f"cells that need not be seen (robots may drive there): {zone_file}; repeatable")
    p.add_argument("--write-keepout", dest="write_keepout", metavar="PATH.yaml",
                   help="also write the plan's keepout as a Nav2 keepout filter mask (map_server YAML + PGM)")


def _zone_overrides(args) -> dict:
    """Zone flags replace the config's list of the same kind."""
    return {k: getattr(args, k) for k in ("keepout", "ignore") if getattr(args, k)}


def _map_overrides(args) -> dict:
    return {k: getattr(args, k) for k in ("resolution_m", "clean_m", "speck_m2", "outside")
            if getattr(args, k) is not None}


def _formats():
    from gridplan.outputs import FORMATS

    return FORMATS


def _out_dir(args, map_path) -> Path:
    if args.out:
        return Path(args.out)
    name = Path(map_path).stem if map_path else "A"
    return Path("gridplan-out") / name


def _is_building_file(path) -> bool:
    from gridplan.building import is_building_file

    return is_building_file(path)


def _plan_params(args):
    from gridplan.params import PlanParams

    base = PlanParams.from_yaml(args.config) if args.config else PlanParams()
    overrides = {k: getattr(args, k) for k in ("range_m", "robots", "start_xy", "method", "coverage",
                                               "speed_mps", "dwell_s", "robot_radius_m", "placements",
                                               "routings", "seed", "cell_m", "memory_budget_gib",
                                               "time_limit_s")
                 if getattr(args, k) is not None}
    data = base.to_dict() | overrides
    data["map"] = data["map"] | _map_overrides(args)
    data["zones"] = data["zones"] | _zone_overrides(args)
    return PlanParams.from_dict(data, where="command line")


def _summary(plan) -> str:
    import numpy as np

    from gridplan.regions import region_line

    lines = [
        f"map        {plan.map_summary['source']} ({plan.map_summary['width_px']}x{plan.map_summary['height_px']} px, "
        f"{plan.map_summary['resolution_m']:g} m/px)",
        f"guards     {len(plan.guards_xy)}",
        *([f"planning   {plan.map_summary['planning']['cell_m']:g} m cells (certificate at the map's resolution)"]
          if plan.map_summary.get("planning", {}).get("factor", 1) > 1 else []),
        _coverage_line(plan),
        f"raw map    {plan.certificate['raw_fraction']:.4f} of {plan.certificate['raw_reachable_cells']} reachable "
        f"free cells seen (exact, on the uncleaned map)",
        *([_cleanup_line(plan.map_summary["cleanup"])] if plan.map_summary.get("cleanup", {}).get("clean_m")
          or plan.map_summary.get("cleanup", {}).get("speck_m2") else []),
        *([_zones_line(plan.zones)] if plan.zones else []),
        *([f"region     {region_line(plan.map_summary['region'])}"] if "region" in plan.map_summary else []),
        *_objective_lines(plan),
    ]
    several = len(set(plan.docks_xy)) > 1
    for k, (r, dock) in enumerate(zip(plan.robots, plan.docks_xy)):
        if not r.guards:
            continue
        minutes = "" if r.time_s is None else f"  {r.time_s / 60:7.2f} min"
        at = f"  from ({dock[0]:.2f}, {dock[1]:.2f})" if several else ""
        lines.append(f"robot {k + 1:<4} {r.length_m:8.2f} m  {len(r.guards):4d} stops{minutes}{at}")
    idle = [k + 1 for k, r in enumerate(plan.robots) if not r.guards]
    if idle:    # one line for all of them (there may be 100000)
        lines.append(f"idle       {len(idle)} robot{'s' if len(idle) > 1 else ''} ({_number_ranges(idle)}) "
                     f"stay at {'their docks' if several else 'the depot'}, 0 m")
    timed = plan.objective.get("kind") == "time"
    longest = np.array([run.longest_s if timed else run.longest_m for run in plan.runs])
    unit = "s" if timed else "m"
    if len(longest) > 1:
        lines.append(f"runs       {len(longest)}: longest avg {longest.mean():.2f} {unit}, dev {longest.std():.2f} "
                     f"{unit}, best {longest.min():.2f} {unit}")
    stages = {k: v for k, v in plan.timings_s.items() if k != "compile_s" and not _routing_phase(k)}
    compile_note = (f" (of which JAX compilation {plan.timings_s['compile_s']:.2f} s)"
                    if "compile_s" in plan.timings_s else "")
    lines.append("time       " + ", ".join(f"{k[:-2]} {v:.2f} s" for k, v in stages.items()) + compile_note)
    if "memory_estimate_gib" in plan.map_summary:
        from gridplan.limits import peak_rss_gib

        lines.append(f"memory     {peak_rss_gib():.2f} GiB peak of this process "
                     f"(estimated {plan.map_summary['memory_estimate_gib']:.2f} GiB)")
    lines += _routing_lines(plan)
    if plan.note:
        lines.append(f"note       {plan.note}")
    lines += [f"warning    {line}" for line in plan.warnings]
    return "\n".join(lines)


def _number_ranges(numbers: list[int], most: int = 4) -> str:
    """Ascending robot numbers as ranges, the first ``most`` of them.

    >>> _number_ranges([3, 4, 5, 9, 11, 12])
    '3-5, 9, 11-12'
    """
    runs: list[list[int]] = []
    for n in numbers:
        if runs and n == runs[-1][1] + 1:
            runs[-1][1] = n
        else:
            runs.append([n, n])
    text = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in runs[:most])
    return text + (", ..." if len(runs) > most else "")


def _routing_phase(key: str) -> bool:
    """``routing_<phase>_s``: a part of ``routing_s`` (the bound's runs beside the others)."""
    return key.startswith("routing_") and key != "routing_s"


def _routing_lines(plan) -> list[str]:
    """How routing's time was spent: the search's end and the phases' seconds."""
    r = plan.routing
    if not r:
        return []
    phases = ", ".join(f"{k[8:-2]} {v:.2f} s" for k, v in plan.timings_s.items() if _routing_phase(k))
    limit = "no limit" if r["time_limit_s"] is None else f"limit {r['time_limit_s']:g} s"
    search = (f"search {r['stopped_by']} after {r['search_iterations']} iterations"
              if plan.params.get("search", {}).get("enabled", True) else "search off")
    return [f"routing    {search} ({limit})" + (f": {phases}" if phases else "")]


def _file_list(names) -> str:
    """The files written, the robots' waypoint files counted in one entry when there are many.

    >>> _file_list(["plan.json", *(f"waypoints_robot{k}.yaml" for k in range(1, 9)), "plan.png"])
    'plan.json, waypoints_robot1..8.yaml (8 files), plan.png'
    """
    names = list(names)
    waypoints = [n for n in names if n.startswith("waypoints_robot")]
    if len(waypoints) <= 4:
        return ", ".join(names)
    first = names.index(waypoints[0])
    rest = [n for n in names if not n.startswith("waypoints_robot")]
    entry = (f"{waypoints[0].removesuffix('.yaml')}..{waypoints[-1].removeprefix('waypoints_robot')} "
             f"({len(waypoints)} files)")
    return ", ".join([*rest[:first], entry, *rest[first:]])


def _objective_lines(plan) -> list[str]:
    """The objective, its bound and gap, in the objective's unit."""
    if plan.objective.get("kind") != "time":
        paper = "" if plan.longest_paper_m is None else f"   (paper SOM+2-opt {plan.longest_paper_m:.2f} m)"
        return [f"longest    {plan.longest_m:.2f} m{paper}",
                f"total      {plan.total_m:.2f} m",
                f"lower bnd  {plan.lower_bound_m:.2f} m   gap {plan.gap:.1%}"]
    o = plan.objective
    return [f"objective  longest mission time at {o['speed_mps']:g} m/s, {o['dwell_s']:g} s per stop",
            f"longest    {plan.longest_s / 60:.2f} min"
            + ("" if o.get("longest_paper_s") is None else f"   (paper SOM+2-opt {o['longest_paper_s'] / 60:.2f} min)"),
            f"total      {plan.total_m:.2f} m, {plan.total_s / 60:.2f} robot-min",
            f"lower bnd  {o['lower_bound_s'] / 60:.2f} min   gap {plan.gap:.1%}"]


def _coverage_line(plan) -> str:
    cert = plan.certificate
    of = (f"{cert['observable_cells']} observable target cells" if cert.get("target", 1.0) >= 1.0
          else f"{cert['reachable_cells']} target cells, target {cert['target']:g}")
    return (f"coverage   {plan.coverage_fraction:.4f} of {of} (certified; {cert['unobservable_cells']} "
            f"unobservable, {plan.map_summary['unreachable_free_cells']} unreachable)")


def _cleanup_line(report: dict) -> str:
    return (f"clean-up   {report['dropped_target_cells']} free cells not targets (opening {report['clean_m']:g} m), "
            f"{report['specks']} specks ({report['speck_cells_transparent']} cells < {report['speck_m2']:g} m^2) "
            f"transparent")


def _zones_line(zones: dict) -> str:
    """The zones' figures: keepout cells (still targets), what it cuts off, ignored cells."""
    files = {kind: sum(f["kind"] == kind for f in zones["files"]) for kind in ("keepout", "ignore")}
    return (f"zones      keepout {files['keepout']} file(s), {zones['keepout_cells']} cells ({zones['keepout_m2']:g} m2; "
            f"{zones['keepout_target_cells']} still targets), {zones['cut_off_cells']} free cells "
            f"({zones['cut_off_m2']:g} m2) cut off from the start; ignore {files['ignore']} file(s), "
            f"{zones['ignore_cells']} cells ({zones['ignore_m2']:g} m2; {zones['ignored_reachable_cells']} "
            f"reachable cells not targets)")


def _output_formats(args) -> tuple[str, ...]:
    """``--format``'s comma-separated names, each known (``gridplan.outputs.check_formats``)."""
    from gridplan.outputs import check_formats

    return check_formats(f.strip() for f in args.format.split(",") if f.strip())


def _cmd_plan(args) -> int:
    with _signals_held():           # OpenCV's and NumPy's extensions load here
        from gridplan.limits import check_sizes
        from gridplan.maps import default_map_path, load_map
        from gridplan.outputs import atomic_write, remove_stale_waypoints, render_files
        from gridplan.zones import keepout_mask_files, mask_paths

    params = _plan_params(args)
    formats = tuple(f for f in _output_formats(args) if not (args.no_html and f == "html"))
    out = _out_dir(args, args.map)
    if args.map is not None and _is_building_file(args.map):
        from gridplan.building_cli import plan_building_command

        return plan_building_command(args, params, formats, out, _signals_held)
    if args.write_keepout:
        mask_paths(args.write_keepout)
        if not params.zones.keepout:
            raise GridplanError(f"--write-keepout {args.write_keepout}: the plan has no keepout zone (--keepout FILE)")
    # the map is read before the planner (and JAX) is imported: a bad file is answered at once
    grid = load_map(default_map_path() if args.map is None else Path(args.map),
                    resolution_m=params.map.resolution_m, free_threshold=params.map.free_threshold)
    check_sizes(grid, params)       # absurd sizes answered before JAX loads (gridplan.limits)
    with _signals_held():    # jaxlib's C++ start-up aborts the process if a signal's exception crosses it
        from gridplan.numba_cache import FIRST_RUN_NOTE, PLAN_MODULES, kernel_state
        from gridplan.plan import plan as run_plan
        from gridplan.warmup import import_in_background

        if not args.quiet and not kernel_state(PLAN_MODULES).complete:
            print(f"gridplan: {FIRST_RUN_NOTE}", file=sys.stderr, flush=True)
        if not args.quiet and grid.shape[0] * grid.shape[1] >= LARGE_MAP_CELLS:
            from gridplan.plan import memory_estimate_gib

            print(f"gridplan: {grid.shape[1]}x{grid.shape[0]}-cell map ({grid.shape[0] * grid.shape[1] / 1e6:.1f} M "
                  f"cells): about {memory_estimate_gib(grid, params):.1f} GiB of memory estimated "
                  f"(memory_budget_gib {params.memory_budget_gib})", file=sys.stderr, flush=True)

    # the pictures' libraries load on the second core while the planner works (gridplan.warmup)
    warmup = import_in_background() if {"png", "svg", "html"} & set(formats) else None
    result = run_plan(grid, params, progress=not args.quiet and sys.stderr.isatty())
    # everything rendered before anything is written (matplotlib's extensions load here), and
    # a stop signal received so far writes nothing
    with _signals_held():
        files = render_files(result, formats)
    if warmup is not None:
        warmup.join()
    mask_files = {}
    if args.write_keepout:
        mask_files = keepout_mask_files(result.grid, result.workspace.zones.keepout, Path(args.write_keepout))
    for name, data in files.items():
        atomic_write(out / name, data)
    for path, data in mask_files.items():
        atomic_write(path, data)
    remove_stale_waypoints(out, files)
    if not args.quiet:
        print(_summary(result))
        print(f"wrote      {out}/ ({_file_list(files)})")
        if mask_files:
            print(f"wrote      keepout mask {', '.join(str(p) for p in mask_files)}")
    for line in result.warnings if args.quiet else ():
        print(f"gridplan: warning: {line}", file=sys.stderr)
    return 0


def _cmd_info(args) -> int:
    import io

    with _signals_held():           # matplotlib's and scikit-image's extensions load here
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from skimage.measure import label

        from gridplan.cleanup import map_cleanup
        from gridplan.maps import load_map
        from gridplan.numba_cache import PLAN_MODULES, kernel_state
        from gridplan.outputs import atomic_write
        from gridplan.params import MapParams, PlanParams
        from gridplan.plot import DROPPED_RGB, SPECK_RGB, plot_map, plot_region_numbers
        from gridplan.workspace import make_workspace

        kernels = kernel_state(PLAN_MODULES)    # numba's extensions load here
    map_params = MapParams(**_map_overrides(args))
    grid = load_map(args.map, resolution_m=map_params.resolution_m)
    cleanup = map_cleanup(grid, PlanParams(map=map_params))
    ws = make_workspace(grid, depot_xy=args.start_xy, robot_radius_m=args.robot_radius_m, cleanup=cleanup,
                        outside=map_params.outside)
    unknown = int(grid.unknown.sum()) if grid.unknown is not None else 0
    n_components = int(label(grid.free, connectivity=2).max())
    H, W = grid.shape
    print(f"map          {grid.source}")
    print(f"size         {W}x{H} px, {W * grid.resolution_m:.1f} x {H * grid.resolution_m:.1f} m at {grid.resolution_m:g} m/px")
    print(f"origin       {tuple(round(v, 4) for v in grid.origin)}")
    if grid.origin[2] != 0.0:
        from gridplan.maps import yaw_warning

        print(f"warning      {yaw_warning(grid.origin[2])}")
    print(f"cells        {int(grid.free.sum())} free, {unknown} unknown, {H * W - int(grid.free.sum()) - unknown} blocked")
    print(f"components   {n_components} free components (8-connected)")
    print(f"start        ({ws.depot_xy[0]:.2f}, {ws.depot_xy[1]:.2f}) m = cell {tuple(int(v) for v in ws.depot_rc)}"
          f"{'' if args.start_xy else f' (default: farthest from walls in {_default_start_where(ws, map_params)})'}")
    print(*_region_lines(ws), sep="\n")
    print(f"reachable    {ws.n_reachable} cells; {ws.n_unreachable_free} free cells unreachable from the start")
    marks = []
    if cleanup is None:
        print("clean-up     off")
    else:
        dropped = ws.reachable & ~ws.targets
        print(f"clean-up     opening {cleanup.clean_m:g} m ({cleanup.clean_px}x{cleanup.clean_px} cells): "
              f"{ws.n_dropped_targets} reachable free cells ({ws.n_dropped_targets / max(ws.n_reachable, 1):.2%}) "
              f"would not be targets; {cleanup.n_specks} specks < {cleanup.speck_m2:g} m^2 "
              f"({cleanup.n_speck_cells} cells) would not block sight")
        print(f"targets      {ws.n_targets} cells")
        marks = [(dropped, DROPPED_RGB, f"not targets ({ws.n_dropped_targets} cells)"),
                 (cleanup.specks, SPECK_RGB, f"transparent specks ({cleanup.n_specks})")]
    fig, ax = plt.subplots(figsize=(10, 10 * H / max(W, 1) + 0.5))
    plot_map(grid, reachable=ws.targets, start_xy=ws.depot_xy, marks=marks, ax=ax)
    plot_region_numbers(ax, ws.regions, INFO_REGIONS)
    ax.set_title(f"{Path(str(grid.source)).name}: targets tinted, regions numbered"
                 + (", clean-up marked" if marks else ""))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    out = _out_dir(args, args.map) / "info.png"
    atomic_write(out, buf.getvalue())
    print(f"kernels      {kernels.describe()}")
    print(f"wrote        {out}")
    return 0


def _default_start_where(ws, map_params) -> str:
    building = ws.regions.building
    if building is not None and not map_params.outside and ws.regions.region_of(ws.depot_rc).index == building:
        return f"the building, region {building}"
    return "the largest component"


INFO_REGIONS = 12   # the free regions `gridplan info` lists and numbers, the largest first


def _region_lines(ws) -> list[str]:
    """`gridplan info`'s list of the largest free regions: kind, area, a point inside (metres)."""
    from gridplan.regions import region_line, region_summary

    regions = ws.regions
    if not regions.classified:
        building = "not classified (the map has unknown cells)"
    elif regions.building is not None:
        building = f"building: region {regions.building}"
    elif not regions.cells_of("exterior"):
        building = "no exterior (no free cell on the image border)"
    else:
        building = "no building (no interior region holds 5 % of the free cells and 4 m2)"

    lines = [f"regions      {len(regions.regions)} free regions (8-connected), {building}",
             f"planned      {region_line(region_summary(regions, ws.depot_rc))}"]
    start = regions.region_of(ws.depot_rc).index
    for r in regions.regions[:INFO_REGIONS]:
        lines.append(f"  region {r.index:<4} {r.kind:<9} {r.area_m2:12,.2f} m2  point ({r.point_xy[0]:.2f}, "
                     f"{r.point_xy[1]:.2f}){'  <- start' if r.index == start else ''}")
    rest = regions.regions[INFO_REGIONS:]
    if rest:
        lines.append(f"  and {len(rest)} smaller regions, {sum(r.area_m2 for r in rest):,.2f} m2 in all")
    return lines


def _cmd_replan(args) -> int:
    with _signals_held():           # jaxlib, OpenCV, matplotlib: as in plan
        from gridplan.outputs import atomic_write, render_files
        from gridplan.replan import plan_params, replan, summary
        from gridplan.result import Plan

    formats = _output_formats(args)
    plan = Plan.load(args.plan_dir)
    overrides = {k: getattr(args, k) for k in ("speed_mps", "dwell_s", "seed") if getattr(args, k) is not None}
    params = plan_params(plan).replace(**overrides) if overrides else None
    result = replan(plan, args.progress, params, routings=args.routings, kicks=args.kicks,
                    skip_unreachable=args.skip_unreachable)
    result = dataclasses.replace(result, replan=result.replan | {"from": str(args.plan_dir)})
    with _signals_held():
        files = render_files(result, formats)
    for name, data in files.items():
        atomic_write(Path(args.out) / name, data)
    if not args.quiet:
        print(summary(result))
        print(f"wrote      {args.out}/ ({', '.join(files)})")
    return 0


def _cmd_sweep(args) -> int:
    with _signals_held():
        from gridplan.sweep import SweepSpec, run_sweep

    spec = SweepSpec.from_yaml(args.sweep_file)
    results = Path(args.results) if args.results else Path("gridplan-sweeps") / Path(args.sweep_file).stem
    outcome = run_sweep(spec, results, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.quiet and sys.stderr.isatty())
    if not args.quiet:
        print(f"sweep      {outcome.total} tasks: {outcome.skipped} already done, {outcome.finished} finished now, "
              f"{len(outcome.failed)} failed (see {results}/errors/)")
        print(f"results    {results}/tasks/")
    return 1 if outcome.failed else 0


def _cmd_view(args) -> int:
    with _signals_held():           # OpenCV's, NumPy's and numba's extensions load here
        from gridplan.view import write_page

    print(write_page(args.plan_dir, args.map))
    return 0


def _cmd_report(args) -> int:
    with _signals_held():
        from gridplan.report import write_report

    for path in write_report(args.results_dir, args.out):
        print(f"wrote      {path}")
    return 0


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that it unwinds like Ctrl-C (temp files removed)."""


_SIGNALS: list[int] = []  # stop signals received by this process, in order


def _raise_terminated(signum, frame):
    _SIGNALS.append(signum)
    raise _Terminated()


def _raise_interrupted(signum, frame):
    _SIGNALS.append(signum)
    raise KeyboardInterrupt


def _check_signals() -> None:
    """Raise again a stop signal whose exception was lost: Python ignores an exception raised
    inside a garbage-collector callback (JAX registers one), so a signal landing there would
    otherwise let the command run on and write its files."""
    import signal

    if _SIGNALS:
        raise _Terminated() if _SIGNALS[-1] == signal.SIGTERM else KeyboardInterrupt


@contextlib.contextmanager
def _signals_held():
    """Hold stop signals while the block runs (record them, raise nothing), then raise the last
    one received so far: an exception raised while a C++ extension initialises is not unwound
    but aborts the process (jaxlib's: status -6 or -11 instead of 130 or 143) or fails its
    import with a traceback (pybind11's).

    >>> with _signals_held():
    ...     import jax
    """
    import signal

    held = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)
            if signal.getsignal(sig) in (_raise_interrupted, _raise_terminated)}
    for sig in held:
        signal.signal(sig, _record_signal)
    try:
        yield
    finally:
        for sig, handler in held.items():
            signal.signal(sig, handler)
    _check_signals()


def _record_signal(signum, frame):
    _SIGNALS.append(signum)


def _unraisable_hook(default):
    """``sys.unraisablehook`` that keeps quiet about a stop signal lost in a callback (it is
    recorded and raised again by ``_check_signals``); anything else goes to ``default``."""
    def hook(unraisable):
        if not isinstance(unraisable.exc_value, (KeyboardInterrupt, _Terminated)):
            default(unraisable)
    return hook


def main(argv=None) -> int:
    """Entry point of the ``gridplan`` script; returns the exit status. The program itself (no
    ``argv``) runs the command in a supervised child process that a stop signal ends within a
    moment, whatever it computes (``gridplan._stop``); ``main(argv)`` runs it here."""
    from gridplan import _stop

    if argv is None and _stop.can_supervise():
        return _stop.supervise(lambda: _run(None), _stop_line(_command_of(None)))
    return _run(argv)


def _stop_line(command: str | None) -> str:
    return ("files already written are complete, nothing half-written"
            f"{' (run the sweep again to resume)' if command == 'sweep' else ''}")


def _run(argv=None) -> int:
    """The command of ``argv`` (None: ``sys.argv``) with its stop signals and errors handled."""
    import signal
    import threading
    from concurrent.futures.process import BrokenProcessPool

    logging.basicConfig(level=logging.ERROR, format="gridplan: %(message)s")
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    # Ctrl-C as Python's own handler would raise it, recorded too (a shell that starts the
    # program with SIGINT ignored keeps it ignored)
    interrupt = in_main_thread and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if interrupt:
        signal.signal(signal.SIGINT, _raise_interrupted)
    default_hook = sys.unraisablehook
    sys.unraisablehook = _unraisable_hook(default_hook)
    try:
        args = build_parser().parse_args(argv)
        commands = {"plan": _cmd_plan, "info": _cmd_info, "sweep": _cmd_sweep, "report": _cmd_report,
                    "view": _cmd_view,
                    "replan": _cmd_replan}
        status = commands[args.command](args)
        _check_signals()
        if argv is None and args.command in ("plan", "info", "view", "replan"):
            _leave(status)
        return status
    except GridplanError as exc:
        print(f"gridplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (KeyboardInterrupt, _Terminated) as exc:
        what = "interrupted" if isinstance(exc, KeyboardInterrupt) else "terminated"
        print(f"gridplan: {what}; {_stop_line(_command_of(argv))}", file=sys.stderr)
        status = 130 if isinstance(exc, KeyboardInterrupt) else 143
        if argv is None:  # the program itself: leave now; finalising the interpreter after a signal
            # landed inside JAX can crash it (status 139, not 130/143). Every file is written already.
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(status)
        return status
    except BrokenProcessPool:
        print("gridplan: a worker process died (killed, or out of memory); finished tasks are kept, "
              "run the sweep again to resume", file=sys.stderr)
        return 1
    finally:
        if in_main_thread and previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if interrupt:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.unraisablehook = default_hook


def _leave(status: int) -> None:
    """End the program now that every file is written (atomically, fsynced) and the output
    flushed: tearing down the interpreter with JAX, XLA and numba loaded takes 1.5-2 s."""
    sys.stdout.flush()
    sys.stderr.flush()
    logging.shutdown()
    os._exit(status)


def _command_of(argv) -> str | None:
    """The subcommand named on the command line (for messages), or None."""
    words = sys.argv[1:] if argv is None else list(argv)
    return next((w for w in words if w in ("plan", "info", "sweep", "report", "view", "replan")), None)


if __name__ == "__main__":
    sys.exit(main())
