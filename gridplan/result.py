"""The result of planning: ``Plan`` (guards, one ``RobotRoute`` per robot, the certificate, the
figures of every ``RunRecord``), apart from the pipeline that makes it (``gridplan.plan``) and
from the files it is written to (``gridplan.outputs``, schema ``SCHEMA``).

Both import this module; it imports ``gridplan.outputs`` (the file formats) and, to draw,
``gridplan.plot``, none of which imports it back.

>>> import numpy as np
>>> route = RobotRoute((0,), np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]]), 10.0)
>>> route.length_m, SCHEMA
(10.0, 'gridplan.plan/1')
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from gridplan._version import __version__
from gridplan.maps import GridMap
from gridplan.outputs import SCHEMA, read_plan_json, write_plan

__all__ = ["SCHEMA", "Plan", "RobotRoute", "RunRecord"]


@dataclasses.dataclass(frozen=True)
class RobotRoute:
    """One robot's closed route: the guards it visits in order (indices into ``Plan.guards_xy``)
    and the collision-free path through them from its dock back to its dock.

    ``time_s``: its mission time (driving at the plan's speed plus the dwell at each guard), or
    None without a speed; ``dock_xy``: its start, or None for the plan's ``start_xy``."""

    guards: tuple[int, ...]
    path_xy: np.ndarray  # (k, 2) world metres, the dock at both ends
    length_m: float
    time_s: float | None = None
    dock_xy: tuple[float, float] | None = None


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """The figures of one placement seed x routing seed run: the longest route in metres, or
    under a time objective the longest mission in seconds (``*_s``; the metres are then None:
    only the kept plan's paths are measured)."""

    placement_seed: int
    routing_seed: int
    guards: int
    longest_paper_m: float | None
    longest_m: float | None
    longest_paper_s: float | None = None
    longest_s: float | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class Plan:
    """A certified inspection plan (see ``docs`` for the plan.json schema).

    ``objective``: what the routes minimise, ``{"kind": "length", "unit": "m"}`` (the paper's:
    the longest route) or ``{"kind": "time", "unit": "s", "speed_mps", "dwell_s", "lower_bound_s",
    "longest_paper_s"}`` (the longest mission time); ``lower_bound_m`` and ``longest_paper_m``
    are None under a time objective (the bound and the paper's figure are then in seconds)."""

    map_summary: dict
    start_xy: tuple[float, float]
    guards_rc: np.ndarray
    guards_xy: np.ndarray
    robots: tuple[RobotRoute, ...]
    lower_bound_m: float | None
    longest_paper_m: float | None
    certificate: dict
    seeds: dict
    params: dict
    timings_s: dict
    runs: tuple[RunRecord, ...]
    note: str = ""
    version: str = __version__
    grid: GridMap | None = dataclasses.field(default=None, repr=False)
    raw_unseen_rc: np.ndarray | None = dataclasses.field(default=None, repr=False)
    # the planner's ``Workspace`` (not written to files; ``plot`` uses it rather than make it again)
    workspace: object | None = dataclasses.field(default=None, repr=False)
    lower_bound_kind: str = "farthest"      # which bound lower_bound_m is (gridplan.routing)
    objective: dict = dataclasses.field(default_factory=lambda: {"kind": "length", "unit": "m"})
    zones: dict | None = None               # plan.json ``zones`` (gridplan.zones.zones_summary), None without
    # what the plan likely leaves out that the user expects covered, each with what to do (gridplan.alerts)
    warnings: tuple[str, ...] = ()
    routing: dict = dataclasses.field(default_factory=dict)   # time_limit_s, stopped_by, search_iterations
    # a re-plan's plan.json ``replan`` section (``gridplan.replan``): None for a plan from scratch
    replan: dict | None = None

    @property
    def longest_m(self) -> float:
        return max(r.length_m for r in self.robots)

    @property
    def longest_s(self) -> float | None:
        """The longest mission time (seconds), or None without a speed."""
        times = [r.time_s for r in self.robots]
        return None if None in times else max(times)

    @property
    def total_s(self) -> float | None:
        """The robots' mission times summed (seconds), or None without a speed."""
        times = [r.time_s for r in self.robots]
        return None if None in times else float(sum(times))

    @property
    def longest(self) -> float:
        """The longest route in the objective's unit (``objective["unit"]``)."""
        return self.longest_s if self.objective["kind"] == "time" else self.longest_m

    @property
    def lower_bound(self) -> float:
        """The MinMax lower bound in the objective's unit."""
        return self.objective["lower_bound_s"] if self.objective["kind"] == "time" else self.lower_bound_m

    @property
    def total_m(self) -> float:
        return float(sum(r.length_m for r in self.robots))

    @property
    def docks_xy(self) -> tuple[tuple[float, float], ...]:
        """Each robot's start (the shared ``start_xy`` unless it has a dock of its own)."""
        return tuple(r.dock_xy if r.dock_xy is not None else self.start_xy for r in self.robots)

    @property
    def gap(self) -> float:
        """Longest route over the MinMax lower bound, minus one (0 = provably optimal), in the
        objective's unit."""
        return self.longest / self.lower_bound - 1.0 if self.lower_bound > 0 else 0.0

    @property
    def coverage_fraction(self) -> float:
        return self.certificate["fraction"]

    def save(self, out_dir) -> list[Path]:
        """Write plan.json, routes.csv, routes.geojson, waypoints, runs.csv, plan.png/svg, plan.html."""
        return write_plan(self, Path(out_dir))

    @classmethod
    def load(cls, out_dir) -> "Plan":
        """Read a plan written by ``save`` (the map is reloaded from its source on plotting)."""
        return cls.from_dict(read_plan_json(Path(out_dir)))

    @classmethod
    def from_dict(cls, data: dict) -> "Plan":
        """The plan of a parsed plan.json (schema ``gridplan.plan/1``, ``gridplan.outputs``)."""
        return cls(
            map_summary=data["map"],
            start_xy=(data["start"]["x"], data["start"]["y"]),
            guards_rc=np.array([[g["row"], g["col"]] for g in data["guards"]], dtype=np.int64).reshape(-1, 2),
            guards_xy=np.array([[g["x"], g["y"]] for g in data["guards"]], dtype=float).reshape(-1, 2),
            robots=tuple(RobotRoute(tuple(r["guards"]), np.array(r["path"], dtype=float).reshape(-1, 2),
                                    r["length_m"], r.get("time_s"),
                                    (r["dock"]["x"], r["dock"]["y"]) if "dock" in r else None)
                         for r in data["robots"]),
            lower_bound_m=data["lower_bound_m"],
            longest_paper_m=data["longest_paper_m"],
            certificate=data["certificate"],
            seeds=data["seeds"],
            params=data["params"],
            timings_s=data["timings_s"],
            runs=tuple(RunRecord(**r) for r in data["runs"]),
            note=data.get("note", ""),
            lower_bound_kind=data.get("lower_bound_kind", "farthest"),
            objective=data.get("objective", {"kind": "length", "unit": "m"}),
            warnings=tuple(data.get("warnings", ())),
            version=data["version"],
            zones=data.get("zones"),
            routing=data.get("routing", {}),
            replan=data.get("replan"),
        )

    def plot(self, ax=None):
        """Draw the map, covered area, guards, routes and start on a matplotlib axes."""
        from gridplan.plot import plot_plan

        return plot_plan(self, ax=ax)
