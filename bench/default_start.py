"""Default start before and after the building rule (``gridplan.regions``), on every map of
``../shared/maps/`` and the project's A, B, C: the start as it was (the most clearance in the
largest free component anywhere: ``_default_depot`` without a region) against the start now
(inside the building where the map has one). No plan is run.

    python bench/default_start.py [--robot-radius 0]

One line per map: its free regions, the building's number, both starts (world metres) and
whether the start changed; the maps whose start changed are listed at the end.
"""
from __future__ import annotations

import argparse
import logging
from pathlib import Path

from gridplan.maps import load_map
from gridplan.workspace import _default_depot, make_workspace

SHARED = Path(__file__).resolve().parents[2] / "shared" / "maps"
PROJECT = Path(__file__).resolve().parents[1] / "maps"
MAPS = {  # path: resolution_m (None: the file's own) as MANIFEST.md gives it
    **{SHARED / "ros" / name: None for name in ("lse_arena.yaml", "depot.yaml", "warehouse.yaml", "tb3_sandbox.yaml",
                                                "brsu-c069/map.yaml", "wrs20-arena/map.yaml")},
    SHARED / "ros/willow-full.pgm": 0.1,
    SHARED / "ros/willow-full-0.05.pgm": 0.05,
    **{SHARED / "ipa" / name: 0.05 for name in ("office_a.png", "lab_ipa.png", "Freiburg79_scan.png")},
    SHARED / "stage/simple_rooms.png": 0.05,
    SHARED / "stage/autolab.png": 0.025,
    SHARED / "stage/hospital_section.png": 0.037,
    **{path: 0.01 for path in sorted((SHARED / "houseexpo").glob("*.png"))},
    **{path: 1.0 for path in sorted((SHARED / "movingai").glob("*.map"))},
    **{PROJECT / f"{name}.yaml": None for name in "ABC"},
}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot-radius", type=float, default=0.0)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    changed = []
    for path, resolution_m in MAPS.items():
        if not path.exists():
            print(f"{path.name:40s} missing")
            continue
        grid = load_map(path, resolution_m=resolution_m)
        ws = make_workspace(grid, robot_radius_m=args.robot_radius)
        fits = grid.free & (ws.distance_to_wall_m / grid.resolution_m >= args.robot_radius / grid.resolution_m - 1e-6)
        before = _default_depot(fits, ws.distance_to_wall_m)
        regions, now = ws.regions, ws.depot_rc
        was, is_ = regions.region_of(before), regions.region_of(now)
        name = str(path.relative_to(path.parents[1]))
        xy0, xy1 = grid.cell_to_world(before), grid.cell_to_world(now)
        print(f"{name:52s} {len(regions.regions):5d} regions, building {regions.building}: "
              f"before ({xy0[0]:.2f}, {xy0[1]:.2f}) {was.kind} {was.index}, now ({xy1[0]:.2f}, {xy1[1]:.2f}) "
              f"{is_.kind} {is_.index} ({is_.area_m2:,.1f} m2)" + ("  CHANGED" if before != now else ""))
        if before != now:
            changed.append(f"{name}: exterior {regions.area_m2_of('exterior'):,.1f} m2, building "
                           f"{is_.area_m2:,.1f} m2")
    print(f"start changed on {len(changed)} of {len(MAPS)} maps" + "".join(f"\n  {line}" for line in changed))


if __name__ == "__main__":
    main()
