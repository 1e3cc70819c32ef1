"""``PlanParams``: every stage's parameters in one frozen dataclass, loadable from YAML.

The YAML file (the convention of ROS users) holds the same names as the dataclasses; nested
sections hold a stage's own params. Unknown keys are errors that name the key.

>>> p = PlanParams.from_dict({"range_m": 2.5, "robots": 2, "bp": {"d_b_m": 1.0}})
>>> p.range_m, p.robots, p.bp.d_b_m
(2.5, 2, 1.0)
"""
from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path

import yaml

from gridplan.cleanup import DEFAULT_CLEAN_M, DEFAULT_SPECK_M2, check_clean_m, check_speck_m2
from gridplan.errors import ParamError
from gridplan.kernels.som_params import SOMParams
from gridplan.placement._registry import check_method_name
from gridplan.placement.params import BPParams, RDSParams, check_coverage
from gridplan.routing.params import LocalSearchParams, RouteFirstParams, SearchParams, check_time_limit_s


@dataclasses.dataclass(frozen=True)
class MapParams:
    """How to read the map: ``resolution_m`` for a bare image or grid (a YAML's own value
    wins unless given), ``free_threshold`` (0-255 grey) for bare images; and how to clean it
    (``gridplan.cleanup``, ours): ``clean_m`` the side of the opening of the free space (free
    slivers narrower stop being targets), ``speck_m2`` the area below which blocked islands
    stop blocking sight; 0 turns each off (``clean_m: 0, speck_m2: 0``: the raw map, as
    published). ``outside``: the default start may lie outside the building (the largest
    free component anywhere, as before; ``gridplan.regions``), for outdoor yards; False: in
    the building when the map has one."""

    resolution_m: float | None = None
    free_threshold: float | None = None
    clean_m: float = DEFAULT_CLEAN_M
    speck_m2: float = DEFAULT_SPECK_M2
    outside: bool = False

    def __post_init__(self):
        check_clean_m(self.clean_m)
        check_speck_m2(self.speck_m2)
        if not isinstance(self.outside, bool):
            raise ParamError(f"outside must be true or false, got {self.outside!r}")


def _check_paths(name, value) -> tuple[str, ...]:
    """One path or a list of paths as a tuple of non-empty strings."""
    paths = (value,) if isinstance(value, (str, Path)) else value
    if not isinstance(paths, (list, tuple)) or not all(isinstance(v, (str, Path)) and str(v) for v in paths):
        raise ParamError(f"zones: {name} must be a file path or a list of file paths, got {value!r}")
    return tuple(str(v) for v in paths)


@dataclasses.dataclass(frozen=True)
class ZoneParams:
    """Zone files (``gridplan.zones``, ours): ``keepout``, where robots must not go (no guard,
    no path; still seen unless also ignored), and ``ignore``, what need not be seen. Each a
    list of file paths (relative to the working directory): a Nav2 costmap filter mask (YAML),
    a GeoJSON file of polygons in the map's world frame, or an image of the map's size."""

    keepout: tuple[str, ...] = ()
    ignore: tuple[str, ...] = ()

    def __post_init__(self):
        for kind in ("keepout", "ignore"):
            object.__setattr__(self, kind, _check_paths(kind, getattr(self, kind)))


@dataclasses.dataclass(frozen=True)
class PlanParams:
    """What to plan: sensing range, robots, start, method, and how many seeds.

    ``start_xy``: the depot in the map's world frame (metres), ``(x, y)`` for every robot or
    one ``(x, y)`` per robot (each robot's own dock, ours); None picks the default depot
    (``gridplan.workspace``). ``placements`` x ``routings`` runs: placement seeds ``seed + i``,
    routing seeds ``seed + j`` (each placement's routings are one batched call).

    ``speed_mps`` / ``dwell_s`` (ours): with a speed the objective is the longest mission time,
    driving plus ``dwell_s`` at each sensing location (``gridplan.routing.costs``); None: the
    longest route in metres, as published (a dwell needs a speed).

    ``coverage``: the fraction of the targets to see, 0 < coverage <= 1 (below 1, ours: the
    approximate but fast plan; ``gridplan.placement.place``).

    ``cell_m``: planning resolution, a multiple of the map's (placement and routes on that grid,
    the certificate and its repair at the map's own; ``gridplan.coarse``); None: the map's own,
    unless it has more than ``max_cells`` cells (None: never coarser). ``memory_budget_gib``:
    a plan estimated to need more is refused up front (None: no check).

    ``zones`` (ours): keep-out and ignore zone files (``ZoneParams``, ``gridplan.zones``).
    ``time_limit_s`` (ours): routing's share of the plan, the seconds each placement's routing
    call may take (``placements`` calls share it equally; None: no limit, the search runs to
    convergence); ``search``: the anytime search it bounds (``gridplan.routing.search``).
    """

    range_m: float = 3.0
    robots: int = 3
    start_xy: tuple | None = None
    robot_radius_m: float = 0.0
    method: str = "bp"
    coverage: float = 1.0
    speed_mps: float | None = None
    dwell_s: float = 0.0
    placements: int = 1
    routings: int = 16
    seed: int = 0
    cell_m: float | None = None
    max_cells: int | None = 6_000_000
    memory_budget_gib: float | None = 8.0
    map: MapParams = MapParams()
    zones: ZoneParams = ZoneParams()
    rds: RDSParams = RDSParams()
    bp: BPParams = BPParams()
    som: SOMParams = SOMParams()
    local_search: LocalSearchParams = LocalSearchParams()
    route_first: RouteFirstParams = RouteFirstParams()
    search: SearchParams = SearchParams()
    time_limit_s: float | None = 10.0

    def __post_init__(self):
        _check_number("range_m", self.range_m, positive=True)
        try:
            check_time_limit_s(self.time_limit_s)
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        _check_number("robot_radius_m", self.robot_radius_m, positive=False)
        for name in ("robots", "placements", "routings"):
            _check_count(name, getattr(self, name))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParamError(f"seed must be a non-negative integer, got {self.seed!r}")
        if self.start_xy is not None:
            object.__setattr__(self, "start_xy", _check_starts(self.start_xy, self.robots))
        if self.speed_mps is not None:
            _check_number("speed_mps", self.speed_mps, positive=True)
        _check_number("dwell_s", self.dwell_s, positive=False)
        if self.dwell_s and self.speed_mps is None:
            raise ParamError(f"dwell_s = {self.dwell_s!r} needs speed_mps (the objective is then the "
                             "longest mission time)")
        if self.cell_m is not None:
            _check_number("cell_m", self.cell_m, positive=True)
        if self.max_cells is not None:
            _check_count("max_cells", self.max_cells)
        if self.memory_budget_gib is not None:
            _check_number("memory_budget_gib", self.memory_budget_gib, positive=True)
        check_coverage(self.coverage)
        check_method_name(self.method)  # the registry names the known methods (importing none)

    @property
    def placement_params(self):
        """The params dataclass of the chosen placement method."""
        return getattr(self, self.method, None)

    def replace(self, **changes) -> "PlanParams":
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict, *, where: str = "config") -> "PlanParams":
        """Build from a plain mapping (a parsed YAML file); ``where`` names it in errors."""
        return _build(cls, data, where)

    @classmethod
    def from_yaml(cls, path) -> "PlanParams":
        """Load from a YAML config file; errors name the file and the key."""
        data = read_yaml(path, "config file")
        return cls.from_dict(zone_paths_from(path, {} if data is None else data), where=str(path))

    def to_dict(self) -> dict:
        """Plain data (for plan.json and config files)."""
        return dataclasses.asdict(self)


def zone_paths_from(path, data):
    """``data`` (a mapping of PlanParams keys read from the file ``path``) with the relative
    paths of its ``zones`` section made relative to that file's folder.

    >>> zone_paths_from("site/plan.yaml", {"zones": {"keepout": ["keepout.yaml"]}})
    {'zones': {'keepout': ['site/keepout.yaml']}}
    """
    zones = data.get("zones") if isinstance(data, dict) else None
    if not isinstance(zones, dict):
        return data
    folder = Path(path).parent
    fixed = {kind: [str(folder / v) if isinstance(v, str) and not Path(v).is_absolute() else v
                    for v in ([paths] if isinstance(paths, str) else paths)]
             if isinstance(paths, (str, list, tuple)) else paths
             for kind, paths in zones.items()}
    return {**data, "zones": fixed}


def read_yaml(path, what: str):
    """Parse a YAML file; a missing, unreadable or malformed file is a ParamError naming it."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ParamError(f"{path}: {what} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamError(f"{path}: cannot read {what} ({exc})") from None
    except yaml.YAMLError as exc:
        raise ParamError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None


def _check_number(name, value, *, positive, allow_negative=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParamError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ParamError(f"{name} must be > 0, got {value!r}")
    if not positive and not allow_negative and value < 0:
        raise ParamError(f"{name} must be >= 0, got {value!r}")


def _check_starts(start, robots: int):
    """``(x, y)``, or a tuple of ``(x, y)``: one start for all robots or one per robot."""
    def pair(xy, what):
        if isinstance(xy, (str, bytes)) or not hasattr(xy, "__len__") or len(xy) != 2:
            raise ParamError(f"{what} must be two numbers x, y in metres, got {xy!r}")
        for v in xy:
            _check_number(what, v, positive=False, allow_negative=True)
        return tuple(xy)

    if isinstance(start, (list, tuple)) and start and all(isinstance(s, (list, tuple)) for s in start):
        if len(start) == 1:
            return pair(start[0], "start")
        if len(start) != robots:
            raise ParamError(f"start: {len(start)} docks for {robots} robots (give one start for all, "
                             "or one per robot)")
        return tuple(pair(s, f"start {k + 1}") for k, s in enumerate(start))
    return pair(start, "start")


def _check_count(name, value):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ParamError(f"{name} must be an integer >= 1, got {value!r}")


def _build(cls, data, where: str):
    """A (nested) frozen dataclass from a mapping, refusing unknown keys and bad values."""
    if not isinstance(data, dict):
        raise ParamError(f"{where}: expected a mapping of {cls.__name__} keys, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ParamError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(fields))})")
    values = {}
    for key, value in data.items():
        hint = hints[key]
        if dataclasses.is_dataclass(hint):
            values[key] = _build(hint, value or {}, f"{where}: {key}")
        elif key == "start_xy" and isinstance(value, (list, tuple)):
            values[key] = tuple(tuple(v) if isinstance(v, (list, tuple)) else v for v in value)
        else:
            values[key] = value
    try:
        return cls(**values)
    except ParamError as exc:
        raise ParamError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ParamError(f"{where}: {exc}") from None
