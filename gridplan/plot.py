"""Pictures of maps and plans (matplotlib; every function takes ``ax=None``)."""
from __future__ import annotations

import math

import numpy as np

ROUTE_COLOURS = ["#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6",
                 "#9a6324", "#800000", "#469990", "#000075", "#808000"]
REACHABLE_RGB = (0.55, 0.8, 1.0)    # tint of the reachable (and, in a plan, covered) area
REACHABLE_ALPHA = 0.35
DROPPED_RGB = (1.0, 0.65, 0.0)      # free cells the clean-up took out of the targets
SPECK_RGB = (0.85, 0.2, 0.85)       # blocked specks the clean-up made transparent
RAW_UNSEEN_RGB = (0.9, 0.1, 0.1)    # reachable free cells the guards do not see on the raw map
IGNORE_RGB = (0.78, 0.78, 0.78)     # ignore zones: cells that need not be seen (gridplan.zones)
KEEPOUT_RGB = (0.6, 0.0, 0.0)       # the hatching and outline of keepout zones
DONE_RGB = (0.55, 0.55, 0.55)       # a re-plan's done stops
COVERED_RGB = (0.85, 0.85, 0.85)    # a re-plan's guards that the done stops' view made needless
SAVE_DPI = 150                      # the dpi of plan.png (``gridplan.outputs``)
MAP_PX_PER_FIGURE_PX = 2            # the map layer has at most this many pixels per figure pixel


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
    # the longest 1, 2 or 5 x 10^k m within a fifth of the width, at any scale (a 0.3 mm map
    # with a 0.5 m bar made a figure too large to allocate)
    decade = 10.0 ** math.floor(math.log10(width_m / 5))
    length = float(f"{max(n for n in (1, 2, 5, 10) if n * decade <= width_m / 5 * (1 + 1e-9)) * decade:.6g}")
    # beside the axes (under the legend), so that it never hides the map
    ax.add_artist(AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower left",
                                  pad=0.4, frameon=False, size_vertical=width_m / 300,
                                  bbox_to_anchor=(1.01, 0.0), bbox_transform=ax.transAxes))


def map_reduction(shape, ax) -> int:
    """Cells per side of the blocks that ``plot_map`` draws as one image pixel: 1 unless the map
    has more than ``MAP_PX_PER_FIGURE_PX`` cells per pixel of the figure (at ``SAVE_DPI``)."""
    fig = ax.figure
    dpi = max(fig.dpi, SAVE_DPI)
    width_px, height_px = fig.get_figwidth() * dpi, fig.get_figheight() * dpi
    return max(1, math.ceil(shape[1] / (MAP_PX_PER_FIGURE_PX * width_px)),
               math.ceil(shape[0] / (MAP_PX_PER_FIGURE_PX * height_px)))


def _block_count(mask: np.ndarray, f: int) -> np.ndarray:
    """Sum of ``mask`` (bool, or small unsigned values) over each ``f`` x ``f`` block (blocks
    past the map's edge hold fewer cells), from ``f * f`` strided views."""
    H, W = mask.shape
    out = np.zeros((-(-H // f), -(-W // f)), dtype=np.uint32)
    for i in range(f):
        for j in range(f):
            part = mask[i::f, j::f]
            out[:part.shape[0], :part.shape[1]] += part
    return out


def _block_cells(shape, f: int) -> np.ndarray:
    """Cells in each ``f`` x ``f`` block of a map of ``shape`` (fewer past its edge)."""
    rows = np.minimum(f, shape[0] - f * np.arange(-(-shape[0] // f)))
    cols = np.minimum(f, shape[1] - f * np.arange(-(-shape[1] // f)))
    return np.outer(rows, cols)


_GREY = np.array([1.0, 0.6, 0.25])    # free, unknown, blocked


def map_image(grid, *, reachable=None, marks=(), factor: int = 1) -> np.ndarray:
    """The map layer as an RGBA uint8 image of ``ceil(H / factor) x ceil(W / factor)`` pixels:
    blocked dark, unknown grey, free white, ``reachable`` tinted, each pixel the mean colour of
    the cells of its ``factor`` x ``factor`` block; a block that holds any cell of a mark shows
    the mark (``marks``: (bool mask, rgb) pairs, painted in order)."""
    free = np.asarray(grid.free, dtype=bool)
    # each cell one of three greys, tinted towards REACHABLE_RGB where reachable
    kind = np.where(free, np.uint8(0), np.uint8(2))
    if grid.unknown is not None:
        np.copyto(kind, np.uint8(1), where=np.asarray(grid.unknown, dtype=bool))
    tint = None if reachable is None else np.asarray(reachable, dtype=bool)
    if factor == 1:
        if tint is not None:
            kind += tint.view(np.uint8) * np.uint8(3)
        grey = _GREY[:, None] * np.ones(3)
        colours = np.vstack([grey, (1 - REACHABLE_ALPHA) * grey + REACHABLE_ALPHA * np.asarray(REACHABLE_RGB)])
        rgb = np.rint(colours * 255).astype(np.uint8)[kind]
    else:
        rgb = _block_colours(kind, tint, factor)
    for mask, colour in marks:
        mask = np.asarray(mask, dtype=bool)
        rgb[mask if factor == 1 else _block_count(mask, factor) > 0] = np.rint(np.asarray(colour) * 255).astype(np.uint8)
    image = np.empty((*rgb.shape[:2], 4), dtype=np.uint8)
    image[..., :3] = rgb
    image[..., 3] = 255
    return image


def _block_colours(kind: np.ndarray, tint: np.ndarray | None, f: int) -> np.ndarray:
    """The mean colour (rounded, uint8 RGB) of each ``f`` x ``f`` block of cells of grey
    ``_GREY[kind]``, tinted where ``tint``: a cell's colour is ``g + t * alpha * (RGB - g)``,
    so a block's mean needs only the sums of ``g``, of ``t * g`` and of ``t`` (integers:
    4 * 255 * g is whole)."""
    grey4 = np.rint(_GREY * 4 * 255).astype(np.uint16)[kind]
    quarter_n = 4 * _block_cells(kind.shape, f).astype(np.float32)
    base = _block_count(grey4, f) / quarter_n                         # the mean grey, 0-255
    rgb = np.empty((*base.shape, 3), dtype=np.uint8)
    if tint is None:
        rgb[...] = np.rint(base)[..., None]
        return rgb
    t = _block_count(tint, f) / (quarter_n / 4)                       # the tinted share
    base -= REACHABLE_ALPHA * (_block_count(np.where(tint, grey4, np.uint16(0)), f) / quarter_n)
    for c, v in enumerate(REACHABLE_RGB):
        rgb[..., c] = np.rint(base + np.float32(REACHABLE_ALPHA * 255 * v) * t)
    return rgb


def plot_map(grid, *, reachable=None, start_xy=None, marks=(), ax=None):
    """The map in world metres: blocked dark, free white, the reachable area tinted; ``marks``:
    (bool mask, rgb, legend label) painted over it in order. A map with more cells than the
    figure has pixels is drawn in blocks (``map_reduction``, ``map_image``): each the mean
    colour of its cells, a mark shown wherever one of its cells lies."""
    ax = _axes(ax)
    f = map_reduction(grid.shape, ax)
    image = map_image(grid, reachable=reachable, marks=[(m, rgb) for m, rgb, _ in marks], factor=f)
    for _, rgb, label in marks:
        ax.plot([], [], "s", color=rgb, label=label)
    x0, x1, y0, y1 = _extent(grid)
    H, W = grid.shape
    h, w = image.shape[:2]          # blocks past the edge reach beyond the map by < f cells
    # "none": Agg draws it as "nearest" (the same pixels), SVG embeds it as it is (no resampling)
    ax.imshow(image, extent=[x0, x0 + w * f * grid.resolution_m, y1 - h * f * grid.resolution_m, y1],
              interpolation="none")
    if (h * f, w * f) != (H, W):
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    if start_xy is not None:
        ax.plot(*start_xy, marker="*", markersize=16, color="gold", markeredgecolor="black",
                linestyle="none", label="start", zorder=6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    _scale_bar(ax, grid)
    return ax


def plan_layers(plan):
    """``(grid, workspace, unseen)`` a plan is drawn with: the planner's own map and workspace,
    or for a plan read back from files the map reloaded from ``map.source`` and the same
    workspace made again; ``unseen`` (bool HxW) the reachable free cells unseen on the raw map."""
    from gridplan.cleanup import map_cleanup
    from gridplan.maps import load_map
    from gridplan.params import PlanParams
    from gridplan.workspace import make_workspace
    from gridplan.zones import load_zones

    ws = getattr(plan, "workspace", None)   # the planner's own (a plan fresh from gridplan.plan)
    grid = plan.grid if ws is None else ws.grid
    if grid is None:
        grid = load_map(plan.map_summary["source"], resolution_m=plan.map_summary["resolution_m"])
    if ws is None:  # a plan read back from files: the same workspace, made again
        data = dict(plan.params)  # a plan written before the clean-up existed was planned on the raw map
        data["map"] = {"clean_m": 0.0, "speck_m2": 0.0} | dict(data.get("map") or {})
        params = PlanParams.from_dict(data, where="plan params")
        ws = make_workspace(grid, depot_xy=plan.docks_xy[0], robot_radius_m=params.robot_radius_m,
                            cleanup=map_cleanup(grid, params), zones=load_zones(grid, params.zones))
    unseen = np.zeros(grid.shape, dtype=bool)
    unseen[tuple(_raw_unseen_rc(plan, grid, ws).T)] = True
    return grid, ws, unseen


def plot_plan(plan, ax=None):
    """The map, the certified covered area shaded, guards, each robot's route, the start."""
    grid, ws, unseen = plan_layers(plan)
    marks = [(ws.raw_targets & ~ws.targets, DROPPED_RGB, "not targets (clean-up)")] if ws.cleanup is not None else []
    if ws.zones is not None and ws.zones.ignore.any():
        marks.insert(0, (ws.zones.ignore & grid.free, IGNORE_RGB, f"ignore zones ({int(ws.zones.ignore.sum())} cells)"))
    marks.append((unseen, RAW_UNSEEN_RGB, f"unseen on the raw map ({int(unseen.sum())} cells)"))
    ax = plot_map(grid, reachable=ws.targets, marks=marks, ax=ax)
    if ws.zones is not None and ws.zones.keepout.any():
        plot_keepout(grid, ws.zones.keepout, ax)
    n_idle = sum(1 for route in plan.robots if not route.guards)
    for k, route in enumerate(plan.robots):
        if not route.guards:        # at its dock: drawn as the dock, counted in one legend entry
            continue
        colour = ROUTE_COLOURS[k % len(ROUTE_COLOURS)]
        if len(route.path_xy):
            minutes = "" if route.time_s is None else f", {route.time_s / 60:.1f} min"
            ax.plot(route.path_xy[:, 0], route.path_xy[:, 1], color=colour, linewidth=1.6,
                    label=f"robot {k + 1}: {route.length_m:.1f} m{minutes}", zorder=4)
        g = np.asarray(route.guards, dtype=int)
        if len(g):
            ax.plot(plan.guards_xy[g, 0], plan.guards_xy[g, 1], "o", color=colour, markersize=4,
                    markeredgecolor="black", markeredgewidth=0.4, zorder=5)
    if n_idle:
        ax.plot([], [], linestyle="none", label=f"{n_idle} robot{'s' if n_idle > 1 else ''} idle at the dock")
    if getattr(plan, "replan", None):
        _replan_marks(ax, plan)
    ax.plot([], [], "o", color="white", markeredgecolor="black", label=f"{len(plan.guards_xy)} guards")
    docks = np.array(sorted(set(plan.docks_xy), key=plan.docks_xy.index), dtype=float).reshape(-1, 2)
    ax.plot(docks[:, 0], docks[:, 1], marker="*", markersize=16, color="gold", markeredgecolor="black",
            linestyle="none", label="start" if len(docks) == 1 else f"{len(docks)} docks", zorder=6)
    ax.plot([], [], "s", color=REACHABLE_RGB, alpha=0.6,
            label=f"targets ({plan.coverage_fraction:.1%} seen, certified; raw map "
                  f"{plan.certificate.get('raw_fraction', plan.coverage_fraction):.1%})")
    ax.set_title(f"{len(plan.robots)} robots, range {plan.params['range_m']:g} m, " + _objective_title(plan))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    return ax


def plot_keepout(grid, keepout, ax) -> None:
    """Keepout cells hatched and outlined (at the blocks of ``map_reduction``: a block with any
    keepout cell is drawn as keepout)."""
    f = map_reduction(grid.shape, ax)
    blocks = _block_count(np.asarray(keepout, dtype=bool), f) > 0
    x0, _, _, y1 = _extent(grid)
    step = f * grid.resolution_m
    h, w = blocks.shape
    padded = np.pad(blocks.astype(np.float32), 1)       # closed outlines at the map's edge
    xs = x0 + (np.arange(-1, w + 1) + 0.5) * step
    ys = y1 - (np.arange(-1, h + 1) + 0.5) * step
    ax.contourf(xs, ys, padded, levels=[0.5, 1.5], colors="none", hatches=["////"], zorder=3)
    ax.contour(xs, ys, padded, levels=[0.5], colors=[KEEPOUT_RGB], linewidths=0.8, zorder=3)
    ax.fill([], [], facecolor="none", edgecolor=KEEPOUT_RGB, hatch="////", linewidth=0.8,
            label=f"keepout ({int(np.count_nonzero(keepout))} cells)")


def _replan_marks(ax, plan) -> None:
    """A re-plan's done stops grey, the guards their view made needless light grey, and each
    available robot's position (where its route starts) a triangle."""
    info = plan.replan
    for key, colour, label in (("done", DONE_RGB, "done"), ("covered", COVERED_RGB, "seen by done stops")):
        g = np.asarray(info.get(key, []), dtype=int)
        if len(g):
            ax.plot(plan.guards_xy[g, 0], plan.guards_xy[g, 1], "o", color=colour, markersize=4,
                    markeredgecolor="dimgrey", markeredgewidth=0.4, label=f"{len(g)} {label}", zorder=5)
    here = np.array([[s["x"], s["y"]] for s in info.get("starts", [])], dtype=float).reshape(-1, 2)
    ax.plot(here[:, 0], here[:, 1], "^", color="white", markeredgecolor="black", markersize=8,
            linestyle="none", label="robots now", zorder=6)


def _objective_title(plan) -> str:
    """The objective in its unit: the longest route (m) or the longest mission (min)."""
    objective = plan.objective
    if objective.get("kind") == "time":
        return (f"longest mission {plan.longest_s / 60:.1f} min at {objective['speed_mps']:g} m/s, "
                f"{objective['dwell_s']:g} s per stop (lower bound {objective['lower_bound_s'] / 60:.1f} min)")
    return f"longest route {plan.longest_m:.1f} m (lower bound {plan.lower_bound_m:.1f} m)"


def _raw_unseen_rc(plan, grid, ws) -> np.ndarray:
    """The plan's raw-map unseen cells; recomputed exactly for a plan read back from files."""
    if plan.raw_unseen_rc is not None:
        return np.asarray(plan.raw_unseen_rc, dtype=np.int64).reshape(-1, 2)
    from gridplan.certify import certify

    range_px = plan.certificate.get("range_px", plan.params["range_m"] / grid.resolution_m)
    return certify(grid.free, ws.raw_targets, plan.guards_rc, range_px).unseen_rc


REGION_COLOURS = {"interior": "#1f5fbf", "exterior": "#c05a00", "free": "#333333"}


def plot_region_numbers(ax, regions, count: int) -> None:
    """The numbers of the ``count`` largest free regions (``gridplan.regions``) at their points,
    coloured by kind (interior blue, exterior orange), so a user can pick a start in one."""
    for region in regions.regions[:count]:
        ax.annotate(str(region.index), region.point_xy, ha="center", va="center", fontsize=9, weight="bold",
                    color="white", zorder=7,
                    bbox={"boxstyle": "circle,pad=0.25", "fc": REGION_COLOURS[region.kind], "ec": "black", "lw": 0.5})
    for kind, colour in REGION_COLOURS.items():
        if any(r.kind == kind for r in regions.regions[:count]):
            ax.plot([], [], "o", color=colour, label=f"{kind} region (number)")
