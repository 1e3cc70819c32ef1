"""Viewer benchmark (issue 28): the page of a large plan opens and becomes interactive in
<= 3 s in headless Chromium and is <= 15 MB.

The plan is synthetic (planning the 200 m office of ``bench/scale.py`` takes ~6 min quiet):
that office map (4000 x 4000 cells at 0.05 m, its real workspace and clean-up), ``--guards``
guards on a lattice of its configuration space, 8 robots, each route its sector's guards in
nearest-neighbour order joined by straight lines (not collision-free: only the page's load is
measured), unseen cells the targets farther than the range from every guard.

    python bench/viewer.py                   # 2000 guards, 3 page loads, median
    python bench/viewer.py --map ../shared/maps/houseexpo/1eb932a28c3b80449c06b59a35fbf549.png --resolution 0.01 --guards 60 --range 3
    python bench/viewer.py --write           # also replace the Viewer section of bench/RESULTS.md

Figures: seconds to write the page (``gridplan.viewer.render_html``), its size, and per load
the time from navigation start to ``gridplanViewer.ready`` (the overview decoded and drawn,
every handler attached), then frames per second while panning (60 frames of a 10 px drag, every
guard and route on screen), the first frame after a zoom, the time until the
full-resolution tiles under the zoomed view are drawn, and the time the page takes to count
the cells a guard sees (what hovering it shows).
"""
from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from _results import Capture, add_write_flag  # bench/ helper; the script's folder is on sys.path



def chromium():
    """Debian's headless Chromium through its chromedriver (as ``tests/test_viewer.py``)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--force-device-scale-factor=1", "--window-size=1600,1000"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)


def synthetic_plan(grid, n_guards: int, robots: int = 8, range_m: float = 5.0):
    import cv2

    from gridplan.cleanup import map_cleanup
    from gridplan.params import PlanParams
    from gridplan.result import Plan, RobotRoute
    from gridplan.workspace import make_workspace

    ws = make_workspace(grid, cleanup=map_cleanup(grid, PlanParams()))
    cells = np.argwhere(ws.cspace)
    step = max(1, int(np.sqrt(len(cells) / n_guards)))
    lattice = cells[(cells[:, 0] % step == 0) & (cells[:, 1] % step == 0)]
    rng = np.random.default_rng(0)
    guards_rc = lattice[np.sort(rng.choice(len(lattice), size=min(n_guards, len(lattice)), replace=False))]
    guards_xy = np.array([grid.cell_to_world(rc) for rc in guards_rc])
    depot = np.asarray(ws.depot_xy, dtype=float)
    sector = ((np.arctan2(*(guards_xy - depot).T[::-1]) + np.pi) / (2 * np.pi) * robots).astype(int) % robots
    routes = []
    for k in range(robots):
        todo, order, at = list(np.flatnonzero(sector == k)), [], depot
        while todo:
            j = int(np.argmin(np.linalg.norm(guards_xy[todo] - at, axis=1)))
            order.append(int(todo.pop(j)))
            at = guards_xy[order[-1]]
        path = np.vstack([depot, guards_xy[order], depot]) if order else np.vstack([depot, depot])
        routes.append(RobotRoute(tuple(order), path, float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())))
    range_px = range_m / grid.resolution_m
    marks = np.full(grid.shape, 255, np.uint8)
    marks[tuple(guards_rc.T)] = 0
    far = cv2.distanceTransform(marks, cv2.DIST_L2, 5) > range_px
    raw_unseen = np.argwhere(far & ws.reachable)
    H, W = grid.shape
    return Plan(
        map_summary={"source": grid.source, "width_px": W, "height_px": H, "resolution_m": grid.resolution_m,
                     "origin": list(grid.origin)},
        start_xy=tuple(depot), guards_rc=guards_rc, guards_xy=guards_xy, robots=tuple(routes),
        lower_bound_m=0.0, longest_paper_m=None,
        certificate={"fraction": 1.0, "raw_fraction": 1 - len(raw_unseen) / ws.n_reachable, "range_px": range_px},
        seeds={}, params={"range_m": range_m}, timings_s={}, runs=(),
        note="synthetic plan for bench/viewer.py", grid=grid, raw_unseen_rc=raw_unseen, workspace=ws)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guards", type=int, default=2000)
    parser.add_argument("--loads", type=int, default=3)
    parser.add_argument("--map", help="a map file instead of the 200 m office (synthetic guards on it too)")
    parser.add_argument("--resolution", type=float, help="metres per pixel of a bare image")
    parser.add_argument("--range", dest="range_m", type=float, default=5.0)
    add_write_flag(parser)
    args = parser.parse_args(argv)
    out = Capture(args.write)

    from gridplan.outputs import plan_to_dict
    from gridplan.viewer import render_html

    from gridplan.maps import load_map
    from scale import office  # bench/scale.py's 200 m office

    t0 = time.perf_counter()
    grid = office(200.0) if args.map is None else load_map(args.map, resolution_m=args.resolution)
    plan = synthetic_plan(grid, args.guards, range_m=args.range_m)
    made_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    page = render_html(plan, plan_to_dict(plan))
    write_s = time.perf_counter() - t0
    folder = Path(tempfile.mkdtemp(prefix="gridplan-viewer-"))
    (folder / "plan.html").write_bytes(page)

    driver = chromium()
    ready, zoom_frame, full_res, counted, stages, pan_fps = [], [], [], [], [], []
    try:
        for _ in range(args.loads):
            driver.get("about:blank")
            driver.get((folder / "plan.html").as_uri())
            t = time.perf_counter()
            while not driver.execute_script("return !!(window.gridplanViewer && gridplanViewer.ready)"):
                if time.perf_counter() - t > 60:
                    raise SystemExit("the page did not become ready in 60 s")
                time.sleep(0.02)
            ready.append(driver.execute_script("return gridplanViewer.readyMs") / 1000)
            stages.append(driver.execute_script("return [gridplanViewer.parsedMs, gridplanViewer.builtMs]"))
            pan_fps.append(driver.execute_script(  # 60 frames, each a drag by 10 px (at the fit's zoom)
                "let n = 0; const t = performance.now();"
                "return new Promise(r => { const f = () => { gridplanViewer.panBy(-10, 0);"
                " if (++n < 60) requestAnimationFrame(f);"
                " else requestAnimationFrame(() => r(60000 / (performance.now() - t))); }; requestAnimationFrame(f); })"))
            zoom_frame.append(driver.execute_script(
                "const t = performance.now(); gridplanViewer.zoomAt(400, 300, 8);"
                "return new Promise(r => requestAnimationFrame(() => r((performance.now() - t) / 1000)))"))
            full_res.append(driver.execute_script(
                "const t = performance.now(); return new Promise(r => { const f = () => {"
                " gridplanViewer.draw(); if (gridplanViewer.levelShown === 1) r((performance.now() - t) / 1000);"
                " else setTimeout(f, 10); }; f(); })"))
            counted.append(driver.execute_script(
                "const t = performance.now();"
                "return gridplanViewer.sight(arguments[0]).then(() => (performance.now() - t) / 1000)",
                len(plan.guards_xy) // 2))
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    finally:
        driver.quit()
    size_mb = len(page) / 1e6
    load = statistics.median(ready)
    name = "the 200 m office" if args.map is None else Path(args.map).name
    print(f"| synthetic plan on | guards | cells | range m | page MB | write s | ready s (median of {args.loads}) "
          "| pan frames/s | zoom frame s | full resolution s | a guard's cells counted s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print(f"| {name} | {len(plan.guards_xy)} | {plan.grid.shape[1]}x{plan.grid.shape[0]} | {args.range_m:g} "
          f"| {size_mb:.1f} | {write_s:.1f} | {load:.2f} | {statistics.median(pan_fps):.0f} | {statistics.median(zoom_frame):.3f} "
          f"| {statistics.median(full_res):.2f} | {statistics.median(counted):.2f} |")
    parsed, built = (statistics.median(v[k] for v in stages) / 1000 for k in (0, 1))
    print(f"of the ready time: {parsed:.2f} s until the data was parsed (navigation, HTML, JSON), "
          f"{built:.2f} s until the page was built and drawn once, the rest decoding the overview")
    print(f"targets: ready <= 3 s {'met' if load <= 3 else 'NOT met'} ({load:.2f} s); "
          f"<= 15 MB {'met' if size_mb <= 15 else 'NOT met'} ({size_mb:.1f} MB); the synthetic plan took "
          f"{made_s:.1f} s to make; console errors: {len(errors)}")
    out.done("Viewer")


if __name__ == "__main__":
    main()
