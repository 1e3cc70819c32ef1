"""Pictures of maps and plans (matplotlib; every function takes ``ax=None``)."""
from __future__ import annotations

import numpy as np

ROUTE_COLOURS = ["#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6",
                 "#9a6324", "#800000", "#469990", "#000075", "#808000"]
REACHABLE_RGB = (0.55, 0.8, 1.0)    # tint of the reachable (and, in a plan, covered) area
REACHABLE_ALPHA = 0.35
DROPPED_RGB = (1.0, 0.65, 0.0)      # free cells the clean-up took out of the targets
SPECK_RGB = (0.85, 0.2, 0.85)       # blocked specks the clean-up made transparent
RAW_UNSEEN_RGB = (0.9, 0.1, 0.1)    # reachable free cells the guards do not see on the raw map


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(10, 8))
    return ax


def _extent(grid) -> list[float]:
    x0, y0, _ = grid.origin
    H, W = grid.shape
    return [x0, x0 + W * grid.resolution_m, y0, y0 + H * grid.resolution_m]


def _scale_bar(ax, grid) -> None:
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    width_m = grid.shape[1] * grid.resolution_m
    nice = [0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500]
    length = max([n for n in nice if n <= width_m / 5] or [nice[0]])
    # beside the axes (under the legend), so that it never hides the map
    ax.add_artist(AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower left",
                                  pad=0.4, frameon=False, size_vertical=width_m / 300,
                                  bbox_to_anchor=(1.01, 0.0), bbox_transform=ax.transAxes))


def plot_map(grid, *, reachable=None, start_xy=None, marks=(), ax=None):
    """The map in world metres: blocked dark, free white, the reachable area tinted; ``marks``:
    (bool mask, rgb, legend label) painted over it in order."""
    ax = _axes(ax)
    grey = np.where(grid.free, 1.0, 0.25).astype(np.float32)
    if grid.unknown is not None:
        grey = np.where(grid.unknown, 0.6, grey).astype(np.float32)
    image = np.repeat(grey[..., None], 3, axis=-1)
    if reachable is not None:      # one RGB image, the tint blended in (one image to resample)
        image[reachable] = (1 - REACHABLE_ALPHA) * image[reachable] + REACHABLE_ALPHA * np.float32(REACHABLE_RGB)
    for mask, rgb, label in marks:
        image[mask] = np.float32(rgb)
        ax.plot([], [], "s", color=rgb, label=label)
    ax.imshow(image, extent=_extent(grid), interpolation="nearest")
    if start_xy is not None:
        ax.plot(*start_xy, marker="*", markersize=16, color="gold", markeredgecolor="black",
                linestyle="none", label="start", zorder=6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    _scale_bar(ax, grid)
    return ax


def plot_plan(plan, ax=None):
    """The map, the certified covered area shaded, guards, each robot's route, the start."""
    from gridplan.maps import load_map
    from gridplan.params import PlanParams
    from gridplan.plan import map_cleanup
    from gridplan.workspace import make_workspace

    grid = plan.grid
    if grid is None:
        grid = load_map(plan.map_summary["source"], resolution_m=plan.map_summary["resolution_m"])
    data = dict(plan.params)  # a plan written before the clean-up existed was planned on the raw map
    data["map"] = {"clean_m": 0.0, "speck_m2": 0.0} | dict(data.get("map") or {})
    params = PlanParams.from_dict(data, where="plan params")
    ws = make_workspace(grid, depot_xy=plan.start_xy, robot_radius_m=params.robot_radius_m,
                        cleanup=map_cleanup(grid, params))
    unseen = np.zeros(grid.shape, dtype=bool)
    unseen[tuple(_raw_unseen_rc(plan, grid, ws).T)] = True
    marks = [(ws.reachable & ~ws.targets, DROPPED_RGB, "not targets (clean-up)")] if ws.cleanup is not None else []
    marks.append((unseen, RAW_UNSEEN_RGB, f"unseen on the raw map ({int(unseen.sum())} cells)"))
    ax = plot_map(grid, reachable=ws.targets, marks=marks, ax=ax)
    for k, route in enumerate(plan.robots):
        colour = ROUTE_COLOURS[k % len(ROUTE_COLOURS)]
        if len(route.path_xy):
            ax.plot(route.path_xy[:, 0], route.path_xy[:, 1], color=colour, linewidth=1.6,
                    label=f"robot {k + 1}: {route.length_m:.1f} m", zorder=4)
        g = np.asarray(route.guards, dtype=int)
        if len(g):
            ax.plot(plan.guards_xy[g, 0], plan.guards_xy[g, 1], "o", color=colour, markersize=4,
                    markeredgecolor="black", markeredgewidth=0.4, zorder=5)
    ax.plot([], [], "o", color="white", markeredgecolor="black", label=f"{len(plan.guards_xy)} guards")
    ax.plot(*plan.start_xy, marker="*", markersize=16, color="gold", markeredgecolor="black",
            linestyle="none", label="start", zorder=6)
    ax.plot([], [], "s", color=REACHABLE_RGB, alpha=0.6,
            label=f"targets ({plan.coverage_fraction:.1%} seen, certified; raw map "
                  f"{plan.certificate.get('raw_fraction', plan.coverage_fraction):.1%})")
    ax.set_title(f"{len(plan.robots)} robots, range {plan.params['range_m']:g} m, "
                 f"longest route {plan.longest_m:.1f} m (lower bound {plan.lower_bound_m:.1f} m)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    return ax


def _raw_unseen_rc(plan, grid, ws) -> np.ndarray:
    """The plan's raw-map unseen cells; recomputed exactly for a plan read back from files."""
    if plan.raw_unseen_rc is not None:
        return np.asarray(plan.raw_unseen_rc, dtype=np.int64).reshape(-1, 2)
    from gridplan.certify import certify

    range_px = plan.certificate.get("range_px", plan.params["range_m"] / grid.resolution_m)
    return certify(grid.free, ws.reachable, plan.guards_rc, range_px).unseen_rc
