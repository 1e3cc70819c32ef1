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
