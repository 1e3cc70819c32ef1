"""``gridplan sweep``: the paper's experiments as a resumable grid of tasks.

A sweep file (YAML) names maps, ranges, robot counts, methods and seed counts::

    maps:                        # paths relative to the sweep file's folder
      - ../maps/A.yaml
      - {path: office.png, resolution_m: 0.05, start_xy: [12.0, 4.5]}
    ranges_m: [2, 3, 4, 5]
    robots: [2, 3, 4]
    methods: [rds, bp]
    placements: 20               # placement seeds 0..19 (plus seed)
    routings: 20                 # routing seeds per placement and robot count, one batched call
    seed: 0
    plan: {robot_radius_m: 0.0, bp: {d_b_m: 1.0}}   # any other PlanParams
    # plan: {zones: {keepout: [keepout.yaml]}}     # zone files, also relative to the sweep file

One task per (map, range, method, placement seed) places the guards once and solves every
robot count with all routing seeds batched. Each finished task is written atomically to
``RESULTS/tasks/<task id>.csv`` (one row per routing run); a task that raises is written to
``RESULTS/errors/<task id>.json`` and the others go on. Started again, a sweep skips every
task whose file exists (the task id hashes everything the task depends on) and retries the
failed ones. Tasks run in local worker processes, or on a Dask distributed cluster given its
scheduler address.
"""
from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import logging
import multiprocessing
import re
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as local_as_completed
from functools import lru_cache
from pathlib import Path

from tqdm.auto import tqdm

from gridplan.errors import GridplanError, ParamError
from gridplan.outputs import atomic_write
from gridplan.params import PlanParams, read_yaml, zone_paths_from

log = logging.getLogger(__name__)

COLUMNS = ["map", "range_m", "m", "method", "placement_seed", "routing_seed", "guards",
           "longest_m", "longest_paper_m", "total_m", "lower_bound_m", "coverage",
           "placement_s", "distances_s", "routing_s", "raw_coverage"]


@dataclasses.dataclass(frozen=True)
class MapEntry:
    """One map of a sweep: its file, a resolution for bare images, an optional start."""

    path: str
    resolution_m: float | None = None
    start_xy: tuple[float, float] | None = None

    @property
    def name(self) -> str:
        p = Path(self.path)
        return p.parent.name if p.stem == "map" else p.stem


@dataclasses.dataclass(frozen=True)
class Task:
    """Place once on one map at one range with one method and seed; route every robot count."""

    map: MapEntry
    range_m: float
    method: str
    placement_seed: int
    robots: tuple[int, ...]
    routing_seeds: tuple[int, ...]
    plan: dict

    @property
    def task_id(self) -> str:
        key = json.dumps(dataclasses.asdict(self), sort_keys=True, default=str)
        digest = hashlib.sha1(key.encode()).hexdigest()[:10]
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", self.map.name)
        return f"{name}-r{self.range_m:g}-{self.method}-p{self.placement_seed}-{digest}"


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    maps: tuple[MapEntry, ...]
    ranges_m: tuple[float, ...]
    robots: tuple[int, ...]
    methods: tuple[str, ...]
    placements: int = 20
    routings: int = 20
    seed: int = 0
    plan: dict = dataclasses.field(default_factory=dict)

    @classmethod
    def from_yaml(cls, path) -> "SweepSpec":
        """Read and validate a sweep file; errors name the file and the key."""
        path = Path(path)
        data = read_yaml(path, "sweep file")
        if not isinstance(data, dict):
            raise ParamError(f"{path}: a sweep file is a mapping with keys {', '.join(_KEYS)}")
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ParamError(f"{path}: unknown key {unknown[0]!r} (known: {', '.join(_KEYS)})")
        missing = [k for k in ("maps", "ranges_m", "robots", "methods") if k not in data]
        if missing:
            raise ParamError(f"{path}: missing key {missing[0]!r}")
        maps = tuple(_map_entry(m, path) for m in _as_list(data["maps"], "maps", path))
        spec = cls(
            maps=maps,
            ranges_m=tuple(_as_list(data["ranges_m"], "ranges_m", path)),
            robots=tuple(_as_list(data["robots"], "robots", path)),
            methods=tuple(_as_list(data["methods"], "methods", path)),
            placements=data.get("placements", 20),
            routings=data.get("routings", 20),
            seed=data.get("seed", 0),
            plan=zone_paths_from(path, data.get("plan") or {}),
        )
        spec.validate(str(path))
        return spec

    def validate(self, where: str = "sweep") -> None:
        """Every combination must make valid PlanParams (checked before any task runs). The
        sweep measures the paper's objective, the longest route in metres: a speed or a dwell in
        ``plan`` is refused."""
        for key in ("speed_mps", "dwell_s"):
            if self.plan.get(key):
                raise ParamError(f"{where}: plan: {key} is not a sweep setting (a sweep measures the longest "
                                 "route in metres)")
        for r in self.ranges_m:
            for m in self.robots:
                for method in self.methods:
                    PlanParams.from_dict({**self.plan, "range_m": r, "robots": m, "method": method,
                                          "placements": self.placements, "routings": self.routings,
                                          "seed": self.seed}, where=where)

    def tasks(self) -> list[Task]:
        routing_seeds = tuple(self.seed + j for j in range(self.routings))
        return [Task(m, float(r), method, self.seed + i, tuple(self.robots), routing_seeds, self.plan)
                for m in self.maps for r in self.ranges_m for method in self.methods
                for i in range(self.placements)]


_KEYS = ("maps", "ranges_m", "robots", "methods", "placements", "routings", "seed", "plan")


def _as_list(value, key, path):
    if not isinstance(value, list) or not value:
        raise ParamError(f"{path}: {key} must be a non-empty list, got {value!r}")
    return value


def _map_entry(entry, sweep_path: Path) -> MapEntry:
    if isinstance(entry, str):
        entry = {"path": entry}
    if not isinstance(entry, dict) or "path" not in entry:
        raise ParamError(f"{sweep_path}: each map is a path or a mapping with a 'path', got {entry!r}")
    unknown = sorted(set(entry) - {"path", "resolution_m", "start_xy"})
    if unknown:
        raise ParamError(f"{sweep_path}: map {entry['path']!r}: unknown key {unknown[0]!r}")
    path = Path(entry["path"])
    if not path.is_absolute():
        path = (sweep_path.parent / path).resolve()
    start = entry.get("start_xy")
    return MapEntry(str(path), entry.get("resolution_m"), tuple(start) if start else None)


@lru_cache(maxsize=4)
def _workspace(entry: MapEntry, robot_radius_m: float, params_key: str):
    from gridplan.plan import prepare

    params = PlanParams.from_dict({**json.loads(params_key), "start_xy": entry.start_xy})
    return prepare(entry.path, params)[1]


def run_task(task: Task) -> list[dict]:
    """Run one task (in a worker process): one row per robot count x routing seed."""
    from gridplan.compile_cache import enable_compilation_cache
    from gridplan.plan import place_guards, route_guards

    enable_compilation_cache()

    # the plan's map section (clean_m, speck_m2: 0 runs the methods on the raw map) with the
    # map entry's own resolution
    base = {k: v for k, v in task.plan.items() if k != "start_xy"}
    base["map"] = {**(task.plan.get("map") or {}), "resolution_m": task.map.resolution_m}
    params = PlanParams.from_dict({**base, "range_m": task.range_m, "method": task.method,
                                   "start_xy": task.map.start_xy})
    ws = _workspace(task.map, params.robot_radius_m, json.dumps(base, sort_keys=True))
    placed = place_guards(ws, params, task.placement_seed)
    rows = []
    for m in task.robots:
        t0 = time.perf_counter()
        result = route_guards(placed, m, task.routing_seeds, params)
        routing_s = time.perf_counter() - t0
        for k, seed in enumerate(result.seeds):
            rows.append({
                "map": task.map.name, "range_m": task.range_m, "m": m, "method": task.method,
                "placement_seed": task.placement_seed, "routing_seed": seed,
                "guards": placed.placement.n_guards,
                "longest_m": round(float(result.per_seed_longest[k]), 4),
                "longest_paper_m": round(float(result.paper.per_seed_longest[k]), 4),
                "total_m": round(float(result.improved.per_seed_total[k]), 4),
                "lower_bound_m": round(float(result.lower_bound), 4),
                "coverage": placed.placement.coverage_fraction,
                "placement_s": round(placed.placement_s, 3), "distances_s": round(placed.distances_s, 3),
                "routing_s": round(routing_s / len(result.seeds), 4),
                "raw_coverage": round(placed.placement.raw_fraction, 6),
            })
    return rows


def _task_safely(task: Task):
    """Run a task; an exception comes back as data so that one bad task stops nothing."""
    try:
        return task.task_id, run_task(task), None
    except Exception as exc:  # recorded per task, by design
        return task.task_id, None, {"error": f"{type(exc).__name__}: {exc}",
                                    "traceback": traceback.format_exc(), "task": dataclasses.asdict(task)}


def _ignore_sigint():
    """Worker initializer: Ctrl-C in a terminal reaches every process of the group; the main
    process handles it and stops the workers, so that they print no traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the workers: they hold no result that is not written (the main process
    writes each finished task), and unfinished tasks run again when the sweep is resumed."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()


def rows_to_csv(rows: list[dict]) -> bytes:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue().encode()


def read_results(results_dir) -> list[dict]:
    """Every finished row of a results folder (numbers parsed)."""
    rows = []
    for path in sorted(Path(results_dir, "tasks").glob("*.csv")):
        with path.open() as f:
            for row in csv.DictReader(f):
                for key in COLUMNS:
                    if key not in ("map", "method") and key in row:  # results of older versions lack some
                        row[key] = float(row[key]) if "." in row[key] or "e" in row[key] else int(row[key])
                rows.append(row)
    return rows


@dataclasses.dataclass(frozen=True)
class SweepOutcome:
    total: int
    skipped: int
    finished: int
    failed: tuple[str, ...]


def run_sweep(spec: SweepSpec, results_dir, *, workers: int = 2, scheduler: str | None = None,
              progress: bool = False) -> SweepOutcome:
    """Run every task of ``spec`` not finished yet in ``results_dir``."""
    results_dir = Path(results_dir)
    tasks = spec.tasks()
    done = {p.stem for p in (results_dir / "tasks").glob("*.csv")}
    todo = [t for t in tasks if t.task_id not in done]
    results_dir.mkdir(parents=True, exist_ok=True)
    atomic_write(results_dir / "sweep.json", json.dumps(dataclasses.asdict(spec), indent=1, default=str).encode())
    failed = []
    bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc="sweep", unit="task",
               disable=not progress)

    def collect(task_id, rows, error):
        err_path = results_dir / "errors" / f"{task_id}.json"
        if error is None:
            atomic_write(results_dir / "tasks" / f"{task_id}.csv", rows_to_csv(rows))
            err_path.unlink(missing_ok=True)
        else:
            atomic_write(err_path, json.dumps(error, indent=1, default=str).encode())
            failed.append(task_id)
            log.warning("task %s failed: %s", task_id, error["error"])
        bar.update(1)

    if todo and scheduler:
        from distributed import Client, as_completed

        with Client(scheduler) as client:
            futures = [client.submit(_task_safely, t, pure=False) for t in todo]
            for fut in as_completed(futures):
                collect(*fut.result())
    elif todo:
        context = multiprocessing.get_context("spawn")  # JAX does not survive fork
        pool = ProcessPoolExecutor(max_workers=max(1, workers), mp_context=context, initializer=_ignore_sigint)
        try:
            futures = [pool.submit(_task_safely, t) for t in todo]
            for fut in local_as_completed(futures):
                collect(*fut.result())
        except BaseException:  # Ctrl-C, SIGTERM, a dead worker: stop now, not after every task
            _stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    bar.close()
    return SweepOutcome(len(tasks), len(tasks) - len(todo), len(todo) - len(failed), tuple(failed))


def check_results_dir(path) -> Path:
    path = Path(path)
    if not (path / "tasks").is_dir():
        raise GridplanError(f"{path}: not a sweep results folder (no tasks/ inside)")
    return path
