"""Plan files: plan.json (versioned schema), routes.csv, routes.geojson, Nav2 waypoints,
runs.csv, plan.png and plan.svg. Every file is rendered in memory first and then written
atomically (a temporary file in the same folder, then a rename), so a failed or interrupted
run leaves no half-written file. plan.html, a page to look at the plan in a browser, is
``gridplan.viewer``'s.

plan.json schema ``gridplan.plan/1`` (lengths in metres, coordinates in the map's world frame):
``schema, version, map{source, width_px, height_px, resolution_m, origin, free_cells,
reachable_cells, unreachable_free_cells, unobservable_cells, cspace_cells, planning{...},
cleanup{clean_m, speck_m2, clean_px, speck_cells, dropped_free_cells, specks,
speck_cells_transparent, dropped_target_cells}, region{kind (interior | exterior | free), index,
count, cells, area_m2, share, building, free_m2, left_out_m2, exterior_left_out_m2,
interior_left_out_m2}}, start{x, y},
guards[{index, x, y, row, col}], robots[{robot, guards, stops, length_m, time_s, dock{x, y},
path[[x, y], ...]}], objective{kind (length | time), unit (m | s), and for time: speed_mps,
dwell_s, longest_s, total_s, lower_bound_s, longest_paper_s}, longest_m, total_m,
lower_bound_m, lower_bound_kind ("farthest": twice the farthest guard;
"held_karp": the Lagrangian forest bound of ``gridplan.kernels.tsp``), gap (against the
objective's lower bound), longest_paper_m, certificate{fraction, target,
observable_cells, unobservable_cells, reachable_cells (the targets), raw_fraction,
raw_reachable_cells, raw_unseen_cells, method, resolution_m, range_px}, seeds{seed, placement_seed,
routing_seed, routes_from (som | route_first), placement_seeds, routing_seeds}, params, timings_s
(``routing_<phase>_s``: how routing's time was spent), routing{time_limit_s, stopped_by
(converged | budget), search_iterations},
runs[{placement_seed, routing_seed, guards, longest_paper_m, longest_m, longest_paper_s,
longest_s}], note, zones`` (null without zone files, else ``{keepout_cells, keepout_m2,
keepout_target_cells, cut_off_cells, cut_off_m2, ignore_cells, ignore_m2,
ignored_reachable_cells, files[{source, kind (keepout | ignore), format (nav2_mask | geojson |
image), cells, m2}]}``, ``gridplan.zones``), ``warnings[str, ...]`` and, for a re-plan
(``gridplan.replan``), ``replan{from, progress, done, remaining, covered, unreachable,
unavailable, starts[{robot, x, y}]}`` (guard ids; a robot's path then starts at its position in
``starts``; unavailable robots have no waypoints file). Under a time objective
(``objective.kind == "time"``) ``time_s`` is each robot's driving time plus its dwell, the
bound, the gap and the runs' ``*_s`` are in seconds,
and ``lower_bound_m``, ``longest_paper_m`` and the runs' ``*_m`` are null; otherwise
``time_s`` is null. ``start`` is robot 1's dock; ``dock`` is each robot's own.

``certificate.fraction`` is of the targets (the cleaned map's; of the observable ones when
``target`` is 1); ``raw_fraction`` is what the guards see exactly of the raw map's reachable
free cells with every blocked cell blocking; ``map.cleanup.dropped_target_cells`` counts the
reachable free cells that are not targets. With zones, the certificate's ``reachable_cells``
and ``raw_reachable_cells`` leave out the ignored cells; ``map.reachable_cells`` leaves out
what the keepout cuts off from the start (``zones.cut_off_cells``, in
``unreachable_free_cells``); keepout cells stay targets (``zones.keepout_target_cells``).
reachable free cells that are not targets. ``map.region`` is the free region of the start
(``gridplan.regions.region_summary``: its number by decreasing area among ``count``, the
building's number or null, the free area left out and the exterior's part of it);
``warnings`` are ``gridplan.alerts``' lines (empty when none fires).
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import secrets
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from gridplan import _stop
from gridplan.errors import GridplanError

SCHEMA = "gridplan.plan/1"
# libyaml's emitter where PyYAML has it: the same bytes as yaml.safe_dump here, 6x faster
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
FORMATS = ("json", "csv", "geojson", "nav2", "png", "svg", "html")


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file (announced to the command's
    supervisor, ``gridplan._stop``, which removes it if the command is killed) and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
        _stop.announce(tmp)
        try:    # created with 0o666 less the umask, as a plain open() would
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:
            _stop.retire(tmp)
        except BaseException:
            _stop.retire(tmp)
            raise
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        _stop.retire(tmp)


def _round(xy) -> list:
    return [[round(float(x), 4), round(float(y), 4)] for x, y in np.asarray(xy).reshape(-1, 2)]


def _rounded(value, digits: int = 4):
    return None if value is None else round(float(value), digits)


def _objective(plan) -> dict:
    objective = dict(plan.objective)
    if objective.get("kind") == "time":
        objective["longest_s"] = _rounded(plan.longest_s)
        objective["total_s"] = _rounded(plan.total_s)
        for key in ("lower_bound_s", "longest_paper_s"):
            objective[key] = _rounded(objective.get(key))
    return objective


def _robot_entries(plan) -> list[dict]:
    """plan.json ``robots``; an idle robot's dock and path rounded once per dock (100000 robots)."""
    idle: dict = {}
    entries = []
    for k, (route, dock) in enumerate(zip(plan.robots, plan.docks_xy)):
        if not route.guards and (route.time_s, dock) in idle:
            entries.append({"robot": k + 1} | idle[route.time_s, dock])
            continue
        entry = {"robot": k + 1, "guards": list(route.guards), "stops": len(route.guards),
                 "length_m": round(route.length_m, 4), "time_s": _rounded(route.time_s),
                 "dock": {"x": round(float(dock[0]), 4), "y": round(float(dock[1]), 4)},
                 "path": _round(route.path_xy)}
        if not route.guards:
            idle[route.time_s, dock] = {key: v for key, v in entry.items() if key != "robot"}
        entries.append(entry)
    return entries


_ROBOT = -987_654_321_987    # stands for the robot's number in an idle robot's JSON template


def _idle_json(cache: dict, key, k: int, make) -> str:
    """The JSON text of an idle robot's entry: ``make(_ROBOT)`` encoded once per ``key`` (its
    dock and figures), the robot number ``k`` put in; the C encoder formats floats at 15 us an
    entry, too slow 100000 times."""
    if key not in cache:
        cache[key] = json.dumps(make(_ROBOT)).split(str(_ROBOT))
    before, after = cache[key]
    return f"{before}{k}{after}"


def plan_json(data: dict) -> bytes:
    """``json.dumps(data, indent=1)``, but each idle robot's entry (no guards) on one line:
    the same JSON, the same bytes for a plan without idle robots, and 100000 robots written in
    a second (the indenting encoder takes 11 s)."""
    robots = data.get("robots") or []
    if all(r["guards"] for r in robots):
        return json.dumps(data, indent=1).encode()
    marker = json.dumps("\x00robots\x00")
    head = json.dumps(data | {"robots": "\x00robots\x00"}, indent=1)
    cache: dict = {}

    def entry(r) -> str:
        if r["guards"]:
            return json.dumps(r, indent=1).replace("\n", "\n  ")
        # the dock and path by identity: _robot_entries shares them between a dock's idle robots
        # (data holds them, so no two live objects share an id)
        key = (tuple(r), r["stops"], r["length_m"], r["time_s"], id(r["dock"]), id(r["path"]))
        return _idle_json(cache, key, r["robot"], lambda k: r | {"robot": k})

    return head.replace(marker, "[\n  " + ",\n  ".join(map(entry, robots)) + "\n ]", 1).encode()


def plan_to_dict(plan) -> dict:
    """plan.json of a ``gridplan.result.Plan`` as plain data (``Plan.from_dict`` reads it back)."""
    return {
        "schema": SCHEMA,
        "version": plan.version,
        "map": plan.map_summary,
        "start": {"x": plan.start_xy[0], "y": plan.start_xy[1]},
        "guards": [
            {"index": i, "x": round(float(x), 4), "y": round(float(y), 4), "row": int(r), "col": int(c)}
            for i, ((x, y), (r, c)) in enumerate(zip(plan.guards_xy, plan.guards_rc))
        ],
        "robots": _robot_entries(plan),
        "objective": _objective(plan),
        "longest_m": round(plan.longest_m, 4),
        "total_m": round(plan.total_m, 4),
        "lower_bound_m": _rounded(plan.lower_bound_m),
        "lower_bound_kind": plan.lower_bound_kind,
        "gap": round(plan.gap, 6),
        "longest_paper_m": _rounded(plan.longest_paper_m),
        "certificate": plan.certificate,
        "seeds": plan.seeds,
        "params": plan.params,
        "timings_s": plan.timings_s,
        "routing": plan.routing,
        "runs": [run.__dict__ for run in plan.runs],
        "note": plan.note,
        "zones": plan.zones,
        "warnings": list(plan.warnings),
        **({"replan": plan.replan} if plan.replan is not None else {}),
    }


def _csv(rows: list[list], header: list[str]) -> bytes:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue().encode()


def routes_csv(plan) -> bytes:
    """One row per stop: robot, order, x, y, guard (empty for the robot's dock)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["robot", "order", "x", "y", "guard"])
    idle: dict = {}     # an idle robot's two rows (dock, dock): its dock formatted once (100000 robots)
    for k, (route, dock) in enumerate(zip(plan.robots, plan.docks_xy)):
        if not _active(plan, k):
            continue
        if not route.guards and plan.replan is None:
            if dock not in idle:
                idle[dock] = f"{round(float(dock[0]), 4)},{round(float(dock[1]), 4)},"
            buf.write(f"{k + 1},0,{idle[dock]}\n{k + 1},1,{idle[dock]}\n")
            continue
        stops = [None, *route.guards, None]
        rows = []
        for order, g in enumerate(stops):
            x, y = _route_start(plan, k) if g is None and order == 0 else dock if g is None else plan.guards_xy[g]
            rows.append([k + 1, order, round(float(x), 4), round(float(y), 4), "" if g is None else g])
        writer.writerows(rows)
    return buf.getvalue().encode()


def _active(plan, robot: int) -> bool:
    """False for a robot a re-plan left out (``replan.unavailable``, numbered from 1)."""
    return plan.replan is None or robot + 1 not in plan.replan.get("unavailable", ())


def _route_start(plan, robot: int):
    """Where a robot's route starts: its dock, or after a re-plan its position then."""
    return plan.robots[robot].path_xy[0] if plan.replan is not None else plan.docks_xy[robot]


def runs_csv(plan) -> bytes:
    """One row per run; under a time objective the longest mission in seconds, not metres."""
    timed = plan.objective.get("kind") == "time"
    names = ("longest_paper_s", "longest_s") if timed else ("longest_paper_m", "longest_m")
    rows = [[r.placement_seed, r.routing_seed, r.guards, *(_rounded(getattr(r, n)) for n in names)]
            for r in plan.runs]
    return _csv(rows, ["placement_seed", "routing_seed", "guards", *names])


def routes_geojson(plan) -> bytes:
    """A LineString per robot (its whole path) and the guards and start as Points, in the
    map's world coordinates (metres, not longitude/latitude)."""
    def route_feature(k, route):
        return {"type": "Feature",
                "geometry": {"type": "LineString", "coordinates": _round(route.path_xy)},
                "properties": {"kind": "route", "robot": k, "length_m": round(route.length_m, 4),
                               "time_s": _rounded(route.time_s), "stops": len(route.guards)}}

    cache: dict = {}    # idle robots: one template per dock (100000 robots)
    pieces = [json.dumps(route_feature(k + 1, route)) if route.guards else
              _idle_json(cache, (dock, route.length_m, route.time_s), k + 1,
                         lambda number, route=route: route_feature(number, route))
              for k, (route, dock) in enumerate(zip(plan.robots, plan.docks_xy))]
    features = [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": _round(xy)[0]},
         "properties": {"kind": "guard", "index": i}}
        for i, xy in enumerate(plan.guards_xy)
    ]
    for xy, robots in _docks(plan).items():
        features.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": [float(v) for v in xy]},
                         "properties": {"kind": "start", "robots": robots}})
    pieces += [json.dumps(f) for f in features]
    return ('{"type": "FeatureCollection", "features": [' + ", ".join(pieces) + "]}").encode()


def _docks(plan) -> dict:
    """Each distinct dock ``(x, y)`` with the robots (1-based) that start there."""
    docks: dict = {}
    for k, xy in enumerate(plan.docks_xy):
        docks.setdefault(xy, []).append(k + 1)
    merged: dict = {}
    for xy, robots in docks.items():
        merged.setdefault(tuple(float(v) for v in xy), []).extend(robots)
    return merged


def nav2_waypoints(plan, robot: int) -> bytes:
    """Nav2 waypoint-follower poses (frame ``map``) for one robot: its guards, then its dock."""
    route = plan.robots[robot]
    stops = [plan.guards_xy[g] for g in route.guards] + [route.dock_xy or plan.start_xy]
    poses = [{"header": {"frame_id": "map"},
              "pose": {"position": {"x": round(float(x), 4), "y": round(float(y), 4), "z": 0.0},
                       "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}
             for x, y in stops]
    return yaml.dump({"robot": robot + 1, "frame_id": "map", "poses": poses}, Dumper=_YAML_DUMPER,
                     sort_keys=False).encode()


@contextlib.contextmanager
def plan_figure(plan):
    """``(fig, ax, bbox)``: ``plan.plot`` drawn once, and the tight bounding box its files are
    saved with (found with the map image hidden: it lies inside the axes); closed on exit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 10 * plan.map_summary["height_px"] / max(plan.map_summary["width_px"], 1) + 0.8))
    try:
        plan.plot(ax=ax)
        images = [im for im in ax.get_images() if im.get_visible()]
        for im in images:
            im.set_visible(False)
        fig.draw_without_rendering()
        bbox = fig.get_tightbbox().padded(matplotlib.rcParams["savefig.pad_inches"])
        for im in images:
            im.set_visible(True)
        yield fig, ax, bbox
    finally:
        plt.close(fig)


def _figure_bytes(plan, formats) -> dict[str, bytes]:
    """``plan.plot`` drawn once (:func:`plan_figure`), saved in each of ``formats`` (``png``,
    ``svg``): the map layer at the resolution the figure shows (``gridplan.plot.plot_map``),
    one bounding box for every format."""
    if not formats:
        return {}
    from gridplan.plot import SAVE_DPI

    saved = {}
    with plan_figure(plan) as (fig, _, bbox):
        for fmt in formats:
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, dpi=SAVE_DPI, bbox_inches=bbox)
            saved[fmt] = buf.getvalue()
    return saved


def check_formats(formats, known=FORMATS, of: str = "") -> tuple[str, ...]:
    """``formats`` as a tuple, or a GridplanError naming the first one not in ``known``
    (``of``: what they are for, in the message)."""
    formats = tuple(formats)
    unknown = sorted(set(formats) - set(known))
    if unknown:
        raise GridplanError(f"unknown output format {unknown[0]!r}{of}; known: {', '.join(known)}")
    return formats


def render_files(plan, formats=FORMATS) -> dict[str, bytes]:
    """Every output file of a plan, by name, rendered in memory."""
    check_formats(formats)
    data = plan_to_dict(plan)
    files = {"plan.json": plan_json(data), "runs.csv": runs_csv(plan)}
    if "csv" in formats:
        files["routes.csv"] = routes_csv(plan)
    if "geojson" in formats:
        files["routes.geojson"] = routes_geojson(plan)
    if "nav2" in formats:       # an idle robot has no mission: no file (remove_stale_waypoints)
        for k, route in enumerate(plan.robots):     # a re-plan's robot away from its dock drives home
            if _active(plan, k) and (route.guards or plan.replan is not None):
                files[f"waypoints_robot{k + 1}.yaml"] = nav2_waypoints(plan, k)
    # the page viewer (gridplan.viewer) on a second thread while matplotlib draws: its NumPy
    # and OpenCV work releases the GIL (the same bytes, in the same order of files)
    with ThreadPoolExecutor(1, thread_name_prefix="gridplan-page") as pool:
        page = pool.submit(_page, plan, data) if "html" in formats else None
        pictures = _figure_bytes(plan, [fmt for fmt in ("png", "svg") if fmt in formats])
        files.update({f"plan.{fmt}": data for fmt, data in pictures.items()})
        if page is not None:
            files["plan.html"] = page.result()
    return files


def _page(plan, data: dict) -> bytes:
    from gridplan.viewer import render_html

    return render_html(plan, data)


def remove_stale_waypoints(out_dir: Path, files) -> list[Path]:
    """Remove the ``waypoints_robot<N>.yaml`` in ``out_dir`` that ``files`` (this plan's, by
    name) does not hold: an earlier plan's mission for a robot that is idle now, or that this
    plan does not have, would otherwise be sent to it. Returns the paths removed."""
    stale = [p for p in Path(out_dir).glob("waypoints_robot*.yaml") if p.name not in files]
    for p in stale:
        p.unlink(missing_ok=True)
    return stale


def write_plan(plan, out_dir: Path, formats=FORMATS) -> list[Path]:
    """Render every file first, then write each atomically (and remove stale waypoint files,
    ``remove_stale_waypoints``); returns the paths written."""
    files = render_files(plan, formats)
    written = []
    for name, data in files.items():
        atomic_write(out_dir / name, data)
        written.append(out_dir / name)
    remove_stale_waypoints(out_dir, files)
    return written


def read_plan_json(out_dir: Path) -> dict:
    """The parsed ``out_dir/plan.json``, its schema checked (``Plan.load`` makes the plan of it)."""
    path = out_dir / "plan.json"
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise GridplanError(f"{path}: no plan.json in this folder") from None
    except (OSError, ValueError) as exc:
        raise GridplanError(f"{path}: not a readable plan ({exc})") from None
    if data.get("schema") != SCHEMA:
        raise GridplanError(f"{path}: schema {data.get('schema')!r} is not {SCHEMA!r}")
    return data
