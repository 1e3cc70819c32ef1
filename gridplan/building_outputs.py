"""Files of a building plan, rendered in memory (``render_building_files``) and then written
atomically by the caller (``gridplan.outputs.atomic_write``): nothing is written before every
file is rendered.

plan.json schema ``gridplan.building/1`` (seconds and metres; coordinates in each floor's own
world frame): ``schema, version, source, objective{kind: time, unit: s, speed_mps, dwell_s,
rides, longest_s, total_s, lower_bound_s}, lower_bound_kind, gap, floors[{name, index, map{...},
certificate{...}, guards[{index, x, y, row, col}], anchors{label: [x, y]}}],
connectors[{name, kind, time_s (per floor travelled), at{floor: [x, y]}}],
robots[{robot, start{floor, x, y}, time_s, length_m, stops, ride_s, time_per_floor_s{floor: s},
legs[{floor, stops, length_m, time_s (driving + dwell on the leg), path[[x, y], ...],
connector, kind, to_floor, ride_s}]}], seeds, params, timings_s, runs, note``. A leg's
``connector`` (null on the last leg) is taken at the leg's end, to ``to_floor``.

Files: plan.json, routes.csv (one row per point of interest: a leg's start, each stop, its end,
with a ``floor`` column), routes.geojson (one LineString per leg, points with a ``floor``
property), ``waypoints_robot{R}_leg{L}.yaml`` (Nav2 poses of one leg on its floor's map, then
the connector to take), ``plan_{K}_{floor}.png`` (one picture per floor) and ``overview.png``
(each robot's time per floor and in rides).
"""
from __future__ import annotations

import io
import json

import numpy as np
import yaml

from gridplan._version import __version__
from gridplan.outputs import _csv, _round, _rounded, check_formats

FORMATS = ("json", "csv", "geojson", "nav2", "png")
SCHEMA = "gridplan.building/1"
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _kind(plan, connector: str | None) -> str | None:
    return None if connector is None else next(c.kind for c in plan.building.connectors if c.name == connector)


def building_to_dict(plan) -> dict:
    """plan.json of a ``BuildingPlan`` as plain data."""
    v, w = plan.objective["speed_mps"], plan.objective["dwell_s"]
    floors = []
    for k, f in enumerate(plan.floors):
        floors.append({
            "name": f.name, "index": k, "map": f.map_summary, "certificate": f.certificate,
            "guards": [{"index": i, "x": round(float(x), 4), "y": round(float(y), 4), "row": int(r), "col": int(c)}
                       for i, ((x, y), (r, c)) in enumerate(zip(f.guards_xy, f.guards_rc))],
            "anchors": {label: [round(float(x), 4), round(float(y), 4)] for label, (x, y) in f.anchors.items()},
        })
    robots = []
    for k, r in enumerate(plan.robots):
        robots.append({
            "robot": k + 1, "start": {"floor": r.start[0], "x": r.start[1][0], "y": r.start[1][1]},
            "time_s": round(r.time_s, 4), "length_m": round(r.length_m, 4), "stops": r.stops,
            "ride_s": round(r.ride_s, 4),
            "time_per_floor_s": {f: round(t, 4) for f, t in r.time_per_floor_s(v, w).items()},
            "legs": [{"floor": leg.floor, "stops": list(leg.stops), "length_m": round(leg.length_m, 4),
                      "time_s": round(leg.length_m / v + len(leg.stops) * w, 4), "path": _round(leg.path_xy),
                      "connector": leg.connector, "kind": _kind(plan, leg.connector), "to_floor": leg.to_floor,
                      "ride_s": round(leg.ride_s, 4)} for leg in r.legs],
        })
    objective = dict(plan.objective) | {"longest_s": _rounded(plan.longest_s), "total_s": _rounded(plan.total_s),
                                        "lower_bound_s": _rounded(plan.lower_bound_s)}
    return {
        "schema": SCHEMA, "version": __version__, "source": plan.building.source, "objective": objective,
        "lower_bound_kind": plan.lower_bound_kind, "gap": round(plan.gap, 6), "floors": floors,
        "connectors": [{"name": c.name, "kind": c.kind, "time_s": c.time_s,
                        "at": {f: list(xy) for f, xy in c.at.items()}} for c in plan.building.connectors],
        "robots": robots, "seeds": plan.seeds, "params": plan.params, "timings_s": plan.timings_s,
        "runs": list(plan.runs), "note": plan.note,
    }


def _leg_points(plan, leg, k: int, robot) -> list[tuple]:
    """A leg's points of interest: (x, y, guard or "", what) from its start to its end."""
    floor = plan.floor(leg.floor)
    first_leg, last_leg = k == 0, k == len(robot.legs) - 1
    pts = []
    if len(leg.path_xy):
        x, y = leg.path_xy[0]
        pts.append((x, y, "", "start" if first_leg else "arrive"))
    pts += [(*floor.guards_xy[g], g, "guard") for g in leg.stops]
    if len(leg.path_xy):
        x, y = leg.path_xy[-1]
        pts.append((x, y, "", "dock" if last_leg else "connector"))
    return pts


def building_routes_csv(plan) -> bytes:
    """One row per point of interest of every leg: robot, leg, floor, order, x, y, guard, what
    (start | arrive | guard | connector | dock), connector (the one taken at the leg's end)."""
    rows = []
    for r, robot in enumerate(plan.robots):
        for k, leg in enumerate(robot.legs):
            for order, (x, y, g, what) in enumerate(_leg_points(plan, leg, k, robot)):
                rows.append([r + 1, k + 1, leg.floor, order, round(float(x), 4), round(float(y), 4), g, what,
                             leg.connector or ""])
    return _csv(rows, ["robot", "leg", "floor", "order", "x", "y", "guard", "what", "connector"])


def building_geojson(plan) -> bytes:
    """A LineString per leg and Points for guards, connectors and starts, each with ``floor``
    (world metres of that floor's map)."""
    features = []
    for r, robot in enumerate(plan.robots):
        for k, leg in enumerate(robot.legs):
            features.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": _round(leg.path_xy)},
                             "properties": {"kind": "leg", "robot": r + 1, "leg": k + 1, "floor": leg.floor,
                                            "length_m": round(leg.length_m, 4), "stops": len(leg.stops),
                                            "connector": leg.connector, "to_floor": leg.to_floor}})
    for f in plan.floors:
        features += [{"type": "Feature", "geometry": {"type": "Point", "coordinates": _round(xy)[0]},
                      "properties": {"kind": "guard", "floor": f.name, "index": i}} for i, xy in enumerate(f.guards_xy)]
        features += [{"type": "Feature", "geometry": {"type": "Point", "coordinates": [float(v) for v in xy]},
                      "properties": {"kind": "start" if label == "start" else "connector", "floor": f.name,
                                     "name": label}} for label, xy in f.anchors.items()]
    return json.dumps({"type": "FeatureCollection", "features": features}).encode()


def nav2_leg(plan, r: int, k: int) -> bytes:
    """Nav2 waypoint-follower poses (frame ``map``) of robot ``r``'s leg ``k`` on its floor:
    its guards, then the leg's end (the connector, or the dock); ``then`` names the connector
    and the floor whose map the follower loads there (null on the last leg)."""
    robot = plan.robots[r]
    leg = robot.legs[k]
    floor = plan.floor(leg.floor)
    pts = [p for p in _leg_points(plan, leg, k, robot) if p[3] in ("guard", "connector", "dock")]
    poses = [{"header": {"frame_id": "map"},
              "pose": {"position": {"x": round(float(x), 4), "y": round(float(y), 4), "z": 0.0},
                       "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}} for x, y, _, _ in pts]
    then = None if leg.connector is None else {"connector": leg.connector, "kind": _kind(plan, leg.connector),
                                               "to_floor": leg.to_floor, "ride_s": round(leg.ride_s, 4),
                                               "map": plan.floor(leg.to_floor).map_summary["source"]}
    return yaml.dump({"robot": r + 1, "leg": k + 1, "floor": leg.floor, "map": floor.map_summary["source"],
                      "frame_id": "map", "poses": poses, "then": then}, Dumper=_YAML_DUMPER, sort_keys=False).encode()


def _floor_picture(plan, f) -> bytes:
    import matplotlib.pyplot as plt

    from gridplan.plot import ROUTE_COLOURS, SAVE_DPI, plot_map

    H, W = f.grid.shape
    fig, ax = plt.subplots(figsize=(10, 10 * H / max(W, 1) + 0.8))
    try:
        plot_map(f.grid, reachable=f.workspace.targets, ax=ax)
        for r, robot in enumerate(plan.robots):
            colour = ROUTE_COLOURS[r % len(ROUTE_COLOURS)]
            legs = [leg for leg in robot.legs if leg.floor == f.name]
            for j, leg in enumerate(legs):
                if len(leg.path_xy):
                    ax.plot(leg.path_xy[:, 0], leg.path_xy[:, 1], color=colour, linewidth=1.4, zorder=4,
                            label=f"robot {r + 1}" if j == 0 else None)
                g = np.asarray(leg.stops, int)
                if len(g):
                    ax.plot(f.guards_xy[g, 0], f.guards_xy[g, 1], "o", color=colour, markersize=4,
                            markeredgecolor="black", markeredgewidth=0.4, zorder=5)
        for label, (x, y) in f.anchors.items():
            marker = "*" if label == "start" else "s"
            ax.plot(x, y, marker=marker, markersize=12, color="gold", markeredgecolor="black", zorder=6)
            ax.annotate(label, (x, y), textcoords="offset points", xytext=(6, 6), fontsize=8, zorder=7)
        ax.set_title(f"floor {f.name}: {len(f.guards_xy)} guards, {f.certificate['fraction']:.1%} certified")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=SAVE_DPI // 2, bbox_inches="tight")
        return buf.getvalue()
    finally:
        plt.close(fig)


def _overview_picture(plan) -> bytes:
    """Stacked bars: each robot's minutes on each floor, and in rides."""
    import matplotlib.pyplot as plt

    from gridplan.plot import ROUTE_COLOURS

    v, w = plan.objective["speed_mps"], plan.objective["dwell_s"]
    names = [f.name for f in plan.floors]
    fig, ax = plt.subplots(figsize=(8, 1.2 + 0.5 * len(plan.robots)))
    try:
        for r, robot in enumerate(plan.robots):
            left = 0.0
            per = robot.time_per_floor_s(v, w)
            for k, name in enumerate(names):
                t = per.get(name, 0.0) / 60
                ax.barh(r, t, left=left, color=ROUTE_COLOURS[k % len(ROUTE_COLOURS)],
                        label=f"floor {name}" if r == 0 else None)
                left += t
            ax.barh(r, robot.ride_s / 60, left=left, color="grey", hatch="//", label="rides" if r == 0 else None)
        ax.set_yticks(range(len(plan.robots)), [f"robot {r + 1}" for r in range(len(plan.robots))])
        ax.invert_yaxis()
        ax.set_xlabel("mission time (min)")
        ax.set_title(f"longest mission {plan.longest_s / 60:.1f} min (lower bound {plan.lower_bound_s / 60:.1f} min)")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
        return buf.getvalue()
    finally:
        plt.close(fig)


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)


def render_building_files(plan, formats=FORMATS) -> dict[str, bytes]:
    """Every output file of a building plan, by name, rendered in memory (plan.json always)."""
    check_formats(formats, FORMATS, " for a building")
    files = {"plan.json": json.dumps(building_to_dict(plan), indent=1).encode()}
    if "csv" in formats:
        files["routes.csv"] = building_routes_csv(plan)
    if "geojson" in formats:
        files["routes.geojson"] = building_geojson(plan)
    if "nav2" in formats:
        for r, robot in enumerate(plan.robots):
            for k in range(len(robot.legs)):
                files[f"waypoints_robot{r + 1}_leg{k + 1}.yaml"] = nav2_leg(plan, r, k)
    if "png" in formats:
        import matplotlib

        matplotlib.use("Agg")
        for k, f in enumerate(plan.floors):
            files[f"plan_{k + 1}_{_safe(f.name)}.png"] = _floor_picture(plan, f)
        files["overview.png"] = _overview_picture(plan)
    return files
