"""Mission progress for a re-plan (ours): which stops each robot did, where it is, whether it
is still available, and cells found blocked on the way; read from YAML or JSON and checked
against the plan it belongs to.

The file (robots numbered from 1 as in plan.json; a robot not listed did nothing yet, stands
at the start of its route and is available)::

    robots:
      - {robot: 1, done: 12}                       # its first 12 stops done, it is at stop 12
      - {robot: 2, done: 5, available: false}      # stopped after 5 stops
      - {robot: 3, done_guards: [4, 17], at: [12.5, 3.0]}
      - {robot: 4, missed_waypoints: [3]}          # Nav2 FollowWaypoints ran the list, missed pose 3
    blocked: [[10.0, 4.0, 11.0, 5.5]]              # x0, y0, x1, y1 (m): robots cannot drive there

``done: K``: the first K stops of the robot's route; ``done_guards``: guard ids (plan.json
``guards[].index``); ``missed_waypoints``: indices into the robot's Nav2 waypoints (its stops,
then its dock), every other pose done (up to ``done`` when given too); ``at``: x, y in metres
(default: its last done stop; after a whole Nav2 list its dock).

>>> p = parse_progress({"robots": [{"robot": 2, "done": 1}]}, [(0, 1), (2, 3)], 4)
>>> p.robots[1].done, p.robots[0].done
((2,), ())
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from gridplan.errors import ParamError

ROBOT_KEYS = ("robot", "done", "done_guards", "missed_waypoints", "at", "available")


@dataclasses.dataclass(frozen=True)
class RobotProgress:
    """One robot's state: ``done`` guard ids, ``at_xy`` (None: the stop named in ``at_guard``,
    or the start of its route when that is None too), ``available``."""

    done: tuple[int, ...] = ()
    at_xy: tuple[float, float] | None = None
    at_guard: int | None = None
    at_dock: bool = False
    available: bool = True


@dataclasses.dataclass(frozen=True)
class Progress:
    """Every robot's ``RobotProgress`` (index 0 is robot 1) and the blocked rectangles
    ``(x0, y0, x1, y1)`` in metres; ``data``: the progress as read (plan.json ``replan.progress``)."""

    robots: tuple[RobotProgress, ...]
    blocked_xy: tuple[tuple[float, float, float, float], ...] = ()
    data: dict = dataclasses.field(default_factory=dict)

    @property
    def done(self) -> set[int]:
        return {g for r in self.robots for g in r.done}


def read_progress(source, routes, n_guards: int) -> Progress:
    """A ``Progress`` from a YAML or JSON file (or an already parsed mapping), checked against
    the plan's ``routes`` (guard ids per robot) and its ``n_guards`` guards."""
    if isinstance(source, Progress):
        return source
    if isinstance(source, dict):
        return parse_progress(source, routes, n_guards)
    from gridplan.params import read_yaml     # YAML is a superset of JSON

    data = read_yaml(source, "progress file")
    return parse_progress(data, routes, n_guards, where=str(Path(source)))


def parse_progress(data, routes, n_guards: int, *, where: str = "progress") -> Progress:
    """A ``Progress`` from a parsed mapping; every bad value is a ``ParamError`` naming it."""
    if not isinstance(data, dict) or set(data) - {"robots", "blocked"}:
        extra = sorted(set(data) - {"robots", "blocked"}) if isinstance(data, dict) else None
        raise ParamError(f"{where}: expected a mapping with 'robots' (and 'blocked'), got "
                         f"{('unknown key ' + repr(extra[0])) if extra else type(data).__name__}")
    rows = data.get("robots") or []
    if not isinstance(rows, list):
        raise ParamError(f"{where}: 'robots' must be a list, got {type(rows).__name__}")
    robots = [RobotProgress() for _ in routes]
    seen: set[int] = set()
    for row in rows:
        k = _robot_number(row, len(routes), where)
        if k in seen:
            raise ParamError(f"{where}: robot {k + 1} is listed twice")
        seen.add(k)
        robots[k] = _robot(row, tuple(routes[k]), n_guards, f"{where}: robot {k + 1}")
    blocked = tuple(_rectangle(r, f"{where}: blocked[{i}]") for i, r in enumerate(_list(data, "blocked", where)))
    return Progress(tuple(robots), blocked, dict(data))


def _list(data: dict, key: str, where: str) -> list:
    value = data.get(key) or []
    if not isinstance(value, list):
        raise ParamError(f"{where}: '{key}' must be a list, got {value!r}")
    return value


def _robot_number(row, n_robots: int, where: str) -> int:
    if not isinstance(row, dict):
        raise ParamError(f"{where}: each robot entry must be a mapping, got {row!r}")
    unknown = sorted(set(row) - set(ROBOT_KEYS))
    if unknown:
        raise ParamError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(ROBOT_KEYS)})")
    k = row.get("robot")
    if not _is_int(k) or not 1 <= k <= n_robots:
        raise ParamError(f"{where}: robot {k!r} does not exist (the plan has robots 1..{n_robots})")
    return k - 1


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _index(value, high: int, what: str) -> int:
    if not _is_int(value) or not 0 <= value <= high:
        raise ParamError(f"{what} {value!r} does not exist (0..{high})")
    return value


def _robot(row: dict, route: tuple[int, ...], n_guards: int, where: str) -> RobotProgress:
    if "done" in row and "done_guards" in row:
        raise ParamError(f"{where}: give 'done' or 'done_guards', not both")
    if "done_guards" in row and "missed_waypoints" in row:
        raise ParamError(f"{where}: give 'done_guards' or 'missed_waypoints', not both")
    available = row.get("available", True)
    if not isinstance(available, bool):
        raise ParamError(f"{where}: available must be true or false, got {available!r}")
    at_xy = None if row.get("at") is None else _point(row["at"], f"{where}: at")
    if "done_guards" in row:
        ids = row["done_guards"]
        if not isinstance(ids, list):
            raise ParamError(f"{where}: done_guards must be a list of guard ids, got {ids!r}")
        done = tuple(dict.fromkeys(_index(g, n_guards - 1, f"{where}: guard") for g in ids))
        on_route = [g for g in route if g in done]
        last = on_route[-1] if on_route else (done[-1] if done else None)
        return RobotProgress(done, at_xy, last, False, available)
    reached = len(route) if "missed_waypoints" in row else 0    # a Nav2 list without done: run to its end
    if "done" in row:
        reached = _index(row["done"], len(route), f"{where}: stop count done =")
    if "missed_waypoints" not in row:
        done = route[:reached]
        return RobotProgress(done, at_xy, done[-1] if done else None, False, available)
    missed = row["missed_waypoints"]
    if not isinstance(missed, list):
        raise ParamError(f"{where}: missed_waypoints must be a list of waypoint indices, got {missed!r}")
    # waypoint indices: the route's stops 0..len-1, then the dock (len)
    missed = {_index(i, len(route), f"{where}: waypoint") for i in missed}
    done = tuple(g for i, g in enumerate(route[:reached]) if i not in missed)
    at_dock = "done" not in row and len(route) not in missed
    return RobotProgress(done, at_xy, done[-1] if done else None, at_dock, available)


def _point(value, what: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2 or not all(_finite(v) for v in value):
        raise ParamError(f"{what} must be two numbers [x, y] in metres, got {value!r}")
    return float(value[0]), float(value[1])


def _rectangle(value, what: str) -> tuple[float, float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 4 or not all(_finite(v) for v in value):
        raise ParamError(f"{what} must be four numbers [x0, y0, x1, y1] in metres, got {value!r}")
    x0, y0, x1, y1 = (float(v) for v in value)
    return min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
