"""Regenerate the project's maps A, B, C (PNG + ROS YAML, 0.05 m/px) in this folder.

In the spirit of the paper's maps: A a corridor with an open space and many offices (the
project's default map), B a corridor with three large offices, C several long corridors.

    python maps/make_maps.py            # writes maps/A.png, maps/A.yaml, ... deterministically
"""
import argparse
from pathlib import Path

from gridplan.mapgen import OfficeSpec, Stripe, generate_office
from gridplan.maps import save_map
from gridplan.workspace import make_workspace

MAPS = {
    "A": (OfficeSpec(
        width_m=64.0, height_m=40.0, n_cross_corridors=1,
        layout=(Stripe("rooms", 5.5), Stripe("corridor"), Stripe("rooms", 5.5), Stripe("hall"), Stripe("rooms", 5.5)),
    ), 1),
    "B": (OfficeSpec(
        width_m=60.0, height_m=28.0, corridor_width_m=3.0, room_width_m=(18.0, 21.0), n_cross_corridors=0,
        layout="RC",
    ), 2),
    "C": (OfficeSpec(width_m=80.0, height_m=56.0, layout="RCRRCRRCR", n_cross_corridors=2), 3),
}
"""name -> (spec, seed)."""


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parent, help="folder to write into")
    args = parser.parse_args(argv)
    for name, (spec, seed) in MAPS.items():
        grid = generate_office(spec, seed=seed)
        workspace = make_workspace(grid, robot_radius_m=0.3)
        if workspace.n_unreachable_free:
            raise SystemExit(f"map {name}: {workspace.n_unreachable_free} free cells unreachable")
        path = save_map(grid, args.out / f"{name}.yaml")
        print(f"{path}: {grid!r}, {path.with_suffix('.png').stat().st_size} bytes")


if __name__ == "__main__":
    main()
