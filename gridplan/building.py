"""Building files: several floors, the connectors (lifts, stairs) between them, the robots' starts.

A building file is YAML with a ``floors:`` key (that is how ``gridplan plan`` tells it from a
map)::

    floors:
      - {name: ground, map: B.yaml}              # paths relative to the building file
      - {name: first, map: C.yaml, resolution_m: 0.05, clean_m: 0.1}
    connectors:
      - {name: lift1, kind: lift, time_s: 20, at: {ground: [10.0, 10.0], first: [10.0, 10.0]}}
    start: {floor: ground, xy: [8.0, 8.0]}       # or starts: [{floor, xy}, ...], one per robot

A floor takes the ``gridplan.params.MapParams`` names (``resolution_m``, ``free_threshold``,
``clean_m``, ``speck_m2``) as its own map options. A connector's ``time_s`` is seconds per
floor travelled, floors counted in the file's order: a ride from the first floor to the third
on a lift of ``time_s: 20`` takes 40 s. Floors may differ in size, resolution and origin; a
connector's ``at`` gives its world ``[x, y]`` on each floor it serves (two floors at least).

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> hall = GridMap.from_array(np.pad(np.ones((20, 30), bool), 1), resolution_m=0.5)
>>> b = Building((Floor("g", hall), Floor("f1", hall)),
...              (Connector("lift", "lift", 20.0, {"g": (2.0, 2.0), "f1": (2.0, 2.0)}),), (("g", (3.0, 3.0)),))
>>> check_building(b).ride_s("lift", "g", "f1")
20.0
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap

CONNECTOR_KINDS = ("lift", "stairs")
_MAP_OPTIONS = ("resolution_m", "free_threshold", "clean_m", "speck_m2")


@dataclasses.dataclass(frozen=True, eq=False)
class Floor:
    """One floor: its ``name``, its map (a ``GridMap`` or a map file) and its map options
    (``MapParams`` names, over the plan's own)."""

    name: str
    map: GridMap | Path
    options: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class Connector:
    """A lift or a staircase: ``at[floor] = (x, y)`` on each floor it serves, ``time_s`` per
    floor travelled."""

    name: str
    kind: str
    time_s: float
    at: dict


@dataclasses.dataclass(frozen=True, eq=False)
class Building:
    """Floors (in order, bottom to top or as the file lists them), connectors and starts:
    ``starts`` one ``(floor, (x, y))`` for every robot, or one per robot."""

    floors: tuple[Floor, ...]
    connectors: tuple[Connector, ...]
    starts: tuple[tuple[str, tuple[float, float]], ...]
    source: str = "building"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.floors)

    def floor_index(self, name: str) -> int:
        return self.names.index(name)

    def ride_s(self, connector: str, from_floor: str, to_floor: str) -> float:
        """Seconds of a ride on ``connector`` between two floors it serves."""
        c = next(c for c in self.connectors if c.name == connector)
        return abs(self.floor_index(from_floor) - self.floor_index(to_floor)) * float(c.time_s)


def is_building_file(path) -> bool:
    """True for a YAML file whose top level is a mapping with a ``floors`` key."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml") or not path.is_file():
        return False
    from gridplan.params import read_yaml

    data = read_yaml(path, "building file")
    return isinstance(data, dict) and "floors" in data


def load_building(path) -> Building:
    """Read and check a building file (see the module text); every error one line naming it."""
    from gridplan.params import read_yaml

    path = Path(path)
    data = read_yaml(path, "building file")
    where = str(path)
    if not isinstance(data, dict):
        raise ParamError(f"{where}: a building file is a mapping with floors, connectors and start")
    unknown = sorted(set(data) - {"floors", "connectors", "start", "starts"})
    if unknown:
        raise ParamError(f"{where}: unknown key {unknown[0]!r} (known: connectors, floors, start, starts)")
    floors = tuple(_floor(f, k, path.parent, where) for k, f in enumerate(_list(data, "floors", where)))
    connectors = tuple(_connector(c, k, where) for k, c in enumerate(_list(data, "connectors", where)))
    if ("start" in data) == ("starts" in data):
        raise ParamError(f"{where}: give either start: {{floor, xy}} (every robot) or starts: [...] (one per robot)")
    raw = [data["start"]] if "start" in data else _list(data, "starts", where)
    starts = tuple(_start(s, k, where) for k, s in enumerate(raw))
    return Building(floors, connectors, starts, where)


def check_building(b: Building) -> Building:
    """The checks that need no map: names, connectors, starts, every floor reachable. Returns
    ``b``. (Positions are checked against each floor's map when planning.)"""
    where = b.source
    names = b.names
    if not names:
        raise ParamError(f"{where}: no floors")
    dup = next((n for k, n in enumerate(names) if n in names[:k]), None)
    if dup is not None:
        raise ParamError(f"{where}: floor name {dup!r} appears twice")
    cnames = [c.name for c in b.connectors]
    cdup = next((n for k, n in enumerate(cnames) if n in cnames[:k]), None)
    if cdup is not None:
        raise ParamError(f"{where}: connector name {cdup!r} appears twice")
    for c in b.connectors:
        bad = next((f for f in c.at if f not in names), None)
        if bad is not None:
            raise ParamError(f"{where}: connector {c.name!r} is at floor {bad!r}, which is not a floor "
                             f"(floors: {', '.join(names)})")
        if len(c.at) < 2:
            raise ParamError(f"{where}: connector {c.name!r} is on one floor only ({', '.join(c.at)}); "
                             "a connector joins two floors at least")
    if not b.starts:
        raise ParamError(f"{where}: no start")
    for floor, _ in b.starts:
        if floor not in names:
            raise ParamError(f"{where}: start on floor {floor!r}, which is not a floor (floors: {', '.join(names)})")
    reached = {f for f, _ in b.starts}
    grown = True
    while grown:
        grown = False
        for c in b.connectors:
            if reached & set(c.at) and not set(c.at) <= reached:
                reached |= set(c.at)
                grown = True
    lost = next((n for n in names if n not in reached), None)
    if lost is not None:
        raise MapError(f"{where}: floor {lost!r} is unreachable from every start (no connector leads there)")
    return b


def robot_starts(params, b: Building) -> tuple[tuple[str, tuple[float, float]], ...]:
    """Each robot's start ``(floor, (x, y))``; a ParamError for a plan without a speed, with
    ``start_xy`` (a building's starts are in its file) or with starts that do not match the robots."""
    if params.speed_mps is None:
        raise ParamError("a building plan needs a speed (--speed / speed_mps): its rides are in seconds")
    if params.start_xy is not None:
        raise ParamError("start_xy: a building's starts are in its file (start: {floor, xy} or starts: [...])")
    if len(b.starts) not in (1, params.robots):
        raise ParamError(f"{b.source}: {len(b.starts)} starts for {params.robots} robots (give one start for "
                         "all, or one per robot)")
    return b.starts * params.robots if len(b.starts) == 1 else b.starts


def _list(data: dict, key: str, where: str) -> list:
    value = data.get(key, [])
    if not isinstance(value, list):
        raise ParamError(f"{where}: {key} must be a list, got {type(value).__name__}")
    return value


def _mapping(value, what: str, where: str, required: tuple[str, ...], allowed: tuple[str, ...]) -> dict:
    if not isinstance(value, dict):
        raise ParamError(f"{where}: {what} must be a mapping, got {value!r}")
    missing = next((k for k in required if k not in value), None)
    if missing is not None:
        raise ParamError(f"{where}: {what} has no {missing!r}")
    unknown = sorted(set(value) - set(required) - set(allowed))
    if unknown:
        raise ParamError(f"{where}: {what}: unknown key {unknown[0]!r} (known: {', '.join(required + allowed)})")
    return value


def _name(value, what: str, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ParamError(f"{where}: {what} name must be a non-empty string, got {value!r}")
    return value


def _xy(value, what: str, where: str) -> tuple[float, float]:
    ok = isinstance(value, (list, tuple)) and len(value) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    if not ok:
        raise ParamError(f"{where}: {what} must be [x, y] in metres, got {value!r}")
    return float(value[0]), float(value[1])


def _floor(value, k: int, folder: Path, where: str) -> Floor:
    f = _mapping(value, f"floor {k + 1}", where, ("name", "map"), _MAP_OPTIONS)
    name = _name(f["name"], f"floor {k + 1}", where)
    if not isinstance(f["map"], str):
        raise ParamError(f"{where}: floor {name!r}: map must be a file name, got {f['map']!r}")
    path = Path(f["map"])
    path = path if path.is_absolute() else folder / path
    if not path.is_file():
        raise ParamError(f"{where}: floor {name!r}: map {path} not found")
    return Floor(name, path, {k: v for k, v in f.items() if k in _MAP_OPTIONS})


def _connector(value, k: int, where: str) -> Connector:
    c = _mapping(value, f"connector {k + 1}", where, ("name", "kind", "time_s", "at"), ())
    name = _name(c["name"], f"connector {k + 1}", where)
    if c["kind"] not in CONNECTOR_KINDS:
        raise ParamError(f"{where}: connector {name!r}: kind must be lift or stairs, got {c['kind']!r}")
    t = c["time_s"]
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
        raise ParamError(f"{where}: connector {name!r}: time_s must be a number >= 0 (seconds per floor), got {t!r}")
    if not isinstance(c["at"], dict) or not c["at"]:
        raise ParamError(f"{where}: connector {name!r}: at must map floor names to [x, y], got {c['at']!r}")
    at = {str(f): _xy(xy, f"connector {name!r} at {f!r}", where) for f, xy in c["at"].items()}
    return Connector(name, c["kind"], float(t), at)


def _start(value, k: int, where: str) -> tuple[str, tuple[float, float]]:
    s = _mapping(value, f"start {k + 1}", where, ("floor", "xy"), ())
    return str(s["floor"]), _xy(s["xy"], f"start {k + 1} xy", where)


def cell_of(grid: GridMap, xy, what: str, where: str) -> tuple[int, int]:
    """The free cell of world ``xy`` on ``grid``; a MapError naming ``what`` when it is off the
    map or in a wall."""
    rc = grid.world_to_cell(np.asarray(xy, np.float64))
    r, c = int(rc[0]), int(rc[1])
    if not grid.contains(rc):
        h, w = grid.shape
        raise MapError(f"{where}: {what} {tuple(xy)} is off the floor's {w}x{h} map")
    if not grid.free[r, c]:
        raise MapError(f"{where}: {what} {tuple(xy)} (cell {r}, {c}) is in a wall or unknown space")
    return r, c


def building_of(generated, *, start=None, names=None, source: str = "generated building") -> Building:
    """The ``Building`` of a ``gridplan.mapgen.GeneratedBuilding``: floors named ``names``
    (default ``F0, F1, ...``), its connectors on every floor, one start for every robot
    (``(floor, (x, y))``; default: at the first lift on the first floor)."""
    names = tuple(names or (f"F{k}" for k in range(len(generated.grids))))
    floors = tuple(Floor(n, g) for n, g in zip(names, generated.grids))
    connectors = tuple(Connector(name, kind, t, {n: xy for n in names}) for name, kind, t, xy in generated.connectors)
    start = start or (names[0], generated.connectors[0][3])
    return Building(floors, connectors, (start,), source)


def save_building(b: Building, yaml_path) -> Path:
    """Write ``b`` as a building file: each floor given as a ``GridMap`` is saved beside it as
    ``<stem>_<floor>.yaml`` (a ROS map); returns the building file's path."""
    import yaml

    from gridplan.maps import save_map

    yaml_path = Path(yaml_path)
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    floors = []
    for f in b.floors:
        if isinstance(f.map, GridMap):
            name = save_map(f.map, yaml_path.parent / f"{yaml_path.stem}_{f.name}.yaml").name
        else:
            name = str(f.map)
        floors.append({"name": f.name, "map": name, **f.options})
    data = {"floors": floors,
            "connectors": [{"name": c.name, "kind": c.kind, "time_s": c.time_s,
                            "at": {f: list(xy) for f, xy in c.at.items()}} for c in b.connectors]}
    starts = [{"floor": f, "xy": list(xy)} for f, xy in b.starts]
    data |= {"start": starts[0]} if len(starts) == 1 else {"starts": starts}
    yaml_path.write_text(yaml.safe_dump(data, sort_keys=False))
    return yaml_path
