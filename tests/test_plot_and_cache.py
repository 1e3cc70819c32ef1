"""Issue 18: the map layer drawn at the figure's resolution (marks kept), the compile cache on
by default with a way off, compile seconds in a plan's timings."""
import subprocess
import sys

import numpy as np

from gridplan.maps import GridMap
from gridplan.plot import map_image, map_reduction


def test_map_image_full_resolution_is_one_colour_per_cell():
    free = np.array([[1, 0, 1], [1, 1, 0]], bool)
    grid = GridMap.from_array(free, resolution_m=1.0)
    reach = free.copy()
    reach[0, 0] = False
    mark = np.zeros_like(free)
    mark[1, 1] = True
    image = map_image(grid, reachable=reach, marks=[(mark, (1.0, 0.0, 0.0))])
    assert image.shape == (2, 3, 4) and image.dtype == np.uint8 and (image[..., 3] == 255).all()
    assert tuple(image[0, 0, :3]) == (255, 255, 255)        # free, not tinted
    assert tuple(image[0, 1, :3]) == (64, 64, 64)           # blocked
    assert image[0, 2, 0] < 255 and image[0, 2, 2] == 255   # tinted blue
    assert tuple(image[1, 1, :3]) == (255, 0, 0)            # the mark


def test_map_image_blocks_average_and_keep_every_mark():
    free = np.ones((5, 7), bool)
    free[:, 3] = False                                      # a wall one cell thick
    grid = GridMap.from_array(free, resolution_m=1.0)
    mark = np.zeros_like(free)
    mark[4, 6] = True                                       # a single cell, in a block past the edge
    image = map_image(grid, marks=[(mark, (1.0, 0.0, 0.0))], factor=2)
    assert image.shape == (3, 4, 4)
    assert tuple(image[2, 3, :3]) == (255, 0, 0)            # the mark shows in its (1-cell) block
    assert image[0, 1, 0] == round((255 + 63.75) / 2)       # half wall, half free: the mean
    assert image[0, 0, 0] == 255


def test_map_reduction_follows_the_figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 8))
    try:
        assert map_reduction((800, 1280), ax) == 1          # map A: every cell drawn
        assert map_reduction((3268, 3746), ax) == 2         # HouseExpo at 0.01 m
    finally:
        plt.close(fig)


def _fresh(code: str, **env) -> str:
    import os

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={k: v for k, v in os.environ.items() if not k.startswith("GRIDPLAN_")} | env)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().splitlines()[-1]


def test_compile_cache_on_by_default_and_off_by_environment(tmp_path):
    code = ("from gridplan import compile_cache as c; import jax\n"
            "c.enable_default(); print(jax.config.jax_compilation_cache_dir)")
    assert _fresh(code, GRIDPLAN_CACHE_DIR=str(tmp_path)) == str(tmp_path)
    assert _fresh(code, GRIDPLAN_CACHE_DIR=str(tmp_path), GRIDPLAN_COMPILE_CACHE="0") == "None"
    assert _fresh(code, GRIDPLAN_CACHE_DIR="off") == "None"
    assert _fresh("from gridplan import compile_cache as c; import jax\n"
                  "c.disable_compilation_cache(); c.enable_default(); print(jax.config.jax_compilation_cache_dir)",
                  GRIDPLAN_CACHE_DIR=str(tmp_path)) == "None"


def test_a_plan_reports_its_compile_seconds(tmp_path):
    code = ("import numpy as np, gridplan\nfrom gridplan.params import PlanParams\n"
            "room = gridplan.GridMap.from_array(np.pad(np.ones((20, 30), bool), 1), resolution_m=0.1)\n"
            "p = gridplan.plan(room, PlanParams(range_m=1.0, robots=2, routings=2))\n"
            "t = p.timings_s; print(0 < t['compile_s'] <= t['total_s'])")
    assert _fresh(code, GRIDPLAN_CACHE_DIR=str(tmp_path / "cache")) == "True"
