"""Shared fixtures: the real maps in ../shared/maps beside the checkout (never copied here)."""
import re
from pathlib import Path

import pytest
from hypothesis import settings

# Hypothesis profiles (issue 7): "ci" is the default, `pytest --hypothesis-profile=long` runs
# many more examples. Tests that set their own max_examples keep it.
settings.register_profile("ci", max_examples=100, deadline=None, print_blob=True)
settings.register_profile("long", max_examples=2000, deadline=None, print_blob=True)
settings.load_profile("ci")

SHARED_MAPS = Path(__file__).parents[1].parent / "shared" / "maps"
MAP_SUFFIXES = {".yaml", ".yml", ".map", ".png", ".pgm", ".bmp"}


def _shared_map_files():
    if not SHARED_MAPS.is_dir():
        return []
    return sorted(p for p in SHARED_MAPS.rglob("*") if p.is_file() and p.suffix.lower() in MAP_SUFFIXES)


def _manifest_resolutions() -> dict[str, float]:
    """{relative path: m/px} for the MANIFEST.md rows whose m/px column starts with a number."""
    manifest = SHARED_MAPS / "MANIFEST.md"
    resolutions = {}
    for line in manifest.read_text().splitlines() if manifest.exists() else []:
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and (match := re.match(r"([0-9.]+)\b", cells[2])):
            resolutions[cells[0].split(" ")[0]] = float(match.group(1))
    return resolutions


@pytest.fixture(scope="session")
def shared_maps() -> Path:
    """The folder of real maps; the tests that need it skip when the checkout has no ../shared."""
    if not SHARED_MAPS.is_dir():
        pytest.skip(f"no shared maps at {SHARED_MAPS}")
    return SHARED_MAPS


@pytest.fixture(scope="session")
def manifest_resolutions() -> dict[str, float]:
    return _manifest_resolutions()


def pytest_generate_tests(metafunc):
    """Parametrise `shared_map_file` over every map file in ../shared/maps."""
    if "shared_map_file" in metafunc.fixturenames:
        files = _shared_map_files()
        ids = [str(p.relative_to(SHARED_MAPS)) for p in files]
        metafunc.parametrize("shared_map_file", files or [pytest.param(None, marks=pytest.mark.skip("no ../shared/maps"))], ids=ids or None)


# The fast tier (``pytest -m "not slow"``, README): tests whose slowest case took >= 1.5 s in a
# full run (``pytest --durations=0``, the 2-core VM quiet, 3fe16a7: 645 tests in 185 s) are
# marked slow here, in one list (a file name: the whole module), so that a new measurement
# re-marks them in one place. Kept fast on purpose though slower: one plan through every stage
# (test_plan.py) and one command writing every file (test_cli.py).
SLOW_TESTS = frozenset({
    "test_bad_input.py::test_bad_input_real_processes_no_traceback",
    "test_bitset.py::test_bitset_ops_match_boolean_arrays",
    "test_building.py::test_every_floor_certified_every_guard_visited_once",
    "test_cleanup.py::test_defaults_leave_a_drawn_plan_unchanged",
    "test_cli.py::test_cli_config_file_and_unknown_key",
    "test_cli.py::test_cli_same_seed_same_plan",
    "test_determinism.py::test_two_fresh_processes_write_identical_files",
    "test_geodesic.py::test_distance_matrix_matches_brute_force",
    "test_geodesic.py::test_distance_matrix_radius_limited_is_upper_bound",
    "test_imports.py::test_lazy_exports_keep_the_public_names",
    "test_interrupt.py::test_sweep_stopped_by_sigint_sigterm_and_a_killed_worker_resumes_and_completes",
    "test_limits_properties.py::test_any_command_line_plans_or_exits_2_with_one_line",
    "test_numba_cache.py::test_an_empty_cache_reads_as_not_compiled",
    "test_numba_cache.py::test_version_says_whether_the_kernels_are_compiled",
    "test_plot_and_cache.py::test_a_plan_reports_its_compile_seconds",
    "test_plot_and_cache.py::test_compile_cache_on_by_default_and_off_by_environment",
    "test_properties.py::test_planner_on_random_noisy_maps",
    "test_properties.py::test_planner_on_random_office_maps",
    "test_route_first.py::test_argsort_orders_as_numbas_argsort",
    "test_som.py::test_padded_problem_gives_the_unpadded_winners",
    "test_som.py::test_parallel_slices_equal_one_batch",
    "test_som.py::test_som_vmap_equals_single_seed",
    "test_som_numba.py::test_numba_routes_equal_jax_routes",
    "test_sweep.py::test_sweep_runs_resumes_and_reports",
    "test_sweep.py::test_sweep_task_error_is_recorded_and_others_finish",
    "test_viewer.py",        # the whole module: one browser and one plan of map A, ~12 s
    "test_visibility.py::test_visibility_jit_equals_plain_call",
    "test_visibility.py::test_visibility_numba_equals_jax_and_counts_gains",
    "test_zones.py::test_map_b_keepout_independent_check",
})


def pytest_collection_modifyitems(config, items):
    for item in items:
        path, _, name = item.nodeid.split("[")[0].removeprefix("tests/").partition("::")
        if path in SLOW_TESTS or f"{path}::{name}" in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
