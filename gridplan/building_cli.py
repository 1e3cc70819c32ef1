"""``gridplan plan BUILDING.yaml``: the command's part for building files (``gridplan.cli``
hands a file with a ``floors:`` key here). Everything is rendered before anything is written;
bad input raises ``GridplanError`` (one line, exit status 2, no files)."""
from __future__ import annotations

import sys


def summary(plan) -> str:
    """The command's summary of a ``BuildingPlan``: per floor guards and coverage, per robot
    minutes on each floor and in rides."""
    v, w = plan.objective["speed_mps"], plan.objective["dwell_s"]
    lines = [f"building   {plan.building.source} ({len(plan.floors)} floors, {len(plan.building.connectors)} connectors)"]
    for f in plan.floors:
        c = f.certificate
        lines.append(f"floor {f.name:<5} {len(f.guards_xy)} guards, coverage {c['fraction']:.4f} of "
                     f"{c['observable_cells']} observable cells (certified; {f.map_summary['unreachable_free_cells']} "
                     "unreachable)")
    lines.append(f"objective  longest mission time at {v:g} m/s, {w:g} s per stop, rides per floor travelled")
    lines.append(f"longest    {plan.longest_s / 60:.2f} min   lower bnd {plan.lower_bound_s / 60:.2f} min   "
                 f"gap {plan.gap:.1%}")
    for k, r in enumerate(plan.robots):
        per = ", ".join(f"{f} {t / 60:.1f}" for f, t in r.time_per_floor_s(v, w).items())
        lines.append(f"robot {k + 1:<4} {r.time_s / 60:7.2f} min  {r.stops:4d} stops  {len(r.legs)} legs  "
                     f"(min on floors: {per}; rides {r.ride_s / 60:.1f})")
    lines.append("time       " + ", ".join(f"{k[:-2]} {t:.2f} s" for k, t in plan.timings_s.items() if k != "compile_s"))
    if plan.note:
        lines.append(f"note       {plan.note}")
    return "\n".join(lines)


def plan_building_command(args, params, formats, out, signals_held) -> int:
    """Plan the building file ``args.map`` with ``params``; write ``formats`` (the map formats
    a building has no use for, svg, are left out) to ``out``. ``signals_held``: the command's
    context manager that holds stop signals while C++ extensions load (``gridplan.cli``)."""
    from gridplan.building import check_building, load_building, robot_starts
    from gridplan.building_outputs import FORMATS

    building = check_building(load_building(args.map))    # answered before JAX is imported
    robot_starts(params, building)
    with signals_held():
        from gridplan.building_plan import plan_building
        from gridplan.building_outputs import render_building_files
        from gridplan.outputs import atomic_write

    plan = plan_building(building, params)
    with signals_held():
        files = render_building_files(plan, [f for f in formats if f in FORMATS])
    for name, data in files.items():
        atomic_write(out / name, data)
    if not args.quiet:
        print(summary(plan))
        print(f"wrote      {out}/ ({len(files)} files)")
    sys.stdout.flush()
    return 0
