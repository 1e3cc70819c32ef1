"""The fast tier's list of slow tests (conftest.SLOW_TESTS) names tests that exist, so a renamed
test cannot silently move back into the fast tier."""
import ast
from pathlib import Path

from conftest import SLOW_TESTS

TESTS = Path(__file__).resolve().parent


def test_every_slow_entry_names_a_test_function():
    missing = []
    for entry in sorted(SLOW_TESTS):
        file, _, name = entry.partition("::")
        path = TESTS / file
        if not name:            # a whole module
            if not path.exists():
                missing.append(entry)
            continue
        names = {n.name for n in ast.walk(ast.parse(path.read_text()))
                 if isinstance(n, ast.FunctionDef)} if path.exists() else set()
        if name not in names:
            missing.append(entry)
    assert not missing
