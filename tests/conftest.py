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


# The fast tier (``pytest -m "not slow"``, README): tests whose slowest case took >= 3 s in a
# full run (``pytest --durations=0``, 2-core VM, c79fd0c) are marked slow here, in one list, so
# that a new measurement re-marks them in one place. Kept fast on purpose though slower: one
# plan through every stage (test_plan.py) and one command writing every file (test_cli.py).
SLOW_TESTS = frozenset({
    "test_alerts.py::test_cli_info_lists_regions_with_a_point_inside_each",
    "test_alerts.py::test_default_plan_lies_inside_the_building",
    "test_alerts.py::test_outside_plans_the_exterior_and_warns_that_the_building_is_left_out",
    "test_bad_input.py::test_range_larger_than_the_map_works_with_few_guards",
    "test_bitset.py::test_bitset_ops_match_boolean_arrays",
    "test_cleanup.py::test_defaults_leave_a_drawn_plan_unchanged",
    "test_cleanup.py::test_paths_never_cross_a_raw_blocked_cell",
    "test_cli.py::test_cli_config_file_and_unknown_key",
    "test_cli.py::test_cli_plan_real_maps",
    "test_cli.py::test_cli_same_seed_same_plan",
    "test_determinism.py::test_routing_seeds_one_by_one_equal_batched",
    "test_determinism.py::test_two_fresh_processes_write_identical_files",
    "test_geodesic.py::test_distance_matrix_matches_brute_force",
    "test_interrupt.py::test_sweep_stopped_by_sigint_sigterm_and_a_killed_worker_resumes_and_completes",
    "test_missions.py::test_docks_and_mission_times_on_random_maps",
    "test_missions.py::test_plan_from_two_docks_in_seconds",
    "test_missions.py::test_som_rings_through_their_docks_padded_and_not",
    "test_missions.py::test_time_objective_shortens_the_longest_mission",
    "test_missions.py::test_two_docks_hit_the_brute_force_optimum",
    "test_plot_and_cache.py::test_a_plan_reports_its_compile_seconds",
    "test_plot_and_cache.py::test_compile_cache_on_by_default_and_off_by_environment",
    "test_properties.py::test_planner_on_random_noisy_maps",
    "test_properties.py::test_planner_on_random_office_maps",
    "test_route_first.py::test_argsort_orders_as_numbas_argsort",
    "test_scale.py::test_coarse_plan_certified_at_full_resolution",
    "test_solve_minmax.py::test_distances_matrix_is_used_for_lengths",
    "test_solve_minmax.py::test_improved_hits_brute_force_optimum_on_7_points",
    "test_solve_minmax.py::test_routes_visit_every_point_once_from_the_depot",
    "test_som.py::test_padded_problem_gives_the_unpadded_winners",
    "test_som.py::test_parallel_slices_equal_one_batch",
    "test_som.py::test_som_converges_and_assigns_distinct_neurons",
    "test_som.py::test_som_matches_numpy_reference",
    "test_som.py::test_som_vmap_equals_single_seed",
    "test_sweep.py::test_sweep_runs_resumes_and_reports",
    "test_sweep.py::test_sweep_task_error_is_recorded_and_others_finish",
    "test_visibility.py::test_visibility_jit_equals_plain_call",
    "test_visibility.py::test_visibility_numba_equals_jax_and_counts_gains",
    "test_zones.py::test_map_b_ignore_lowers_guards_and_is_reported",
    "test_zones.py::test_map_b_keepout_independent_check",
})


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.nodeid.split("[")[0].removeprefix("tests/") in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
