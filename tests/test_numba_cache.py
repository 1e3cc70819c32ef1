"""numba's kernel cache: the state the command reports (``--version``, ``info``) and the line a
first plan prints before numba compiles the CPU kernels once after an install."""
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from gridplan import cli, numba_cache
from gridplan.numba_cache import KernelState, kernel_state

KERNELS = Path(__file__).resolve().parents[1] / "kernels"


def test_the_module_list_names_every_kernel_module_with_a_disk_cache():
    cached = set()
    for path in KERNELS.glob("*.py"):
        text = path.read_text()
        if re.search(r"cache\s*=\s*True|\"cache\"\s*:\s*True", text):
            cached.add(path.stem)
    assert cached == set(numba_cache.CACHED_MODULES)
    assert kernel_state().total == len(numba_cache.cached_kernels()) > 20


def test_an_empty_cache_reads_as_not_compiled(tmp_path):
    code = "from gridplan.numba_cache import kernel_state; s = kernel_state(); print(s.compiled, s.total)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=os.environ | {"NUMBA_CACHE_DIR": str(tmp_path)}).stdout.split()
    compiled, total = map(int, out)
    assert compiled == 0 and total > 20
    assert "not yet compiled" in KernelState(compiled, total).describe()


def test_version_says_whether_the_kernels_are_compiled(tmp_path):
    out = subprocess.run([sys.executable, "-m", "gridplan.cli", "--version"], capture_output=True, text=True,
                         env=os.environ | {"NUMBA_CACHE_DIR": str(tmp_path)})
    assert out.returncode == 0, out.stderr
    assert re.fullmatch(r"gridplan \d+\.\d+\.\d+; CPU kernels not yet compiled \(0 of \d+ numba kernels "
                        r"cached; the first plan compiles them, about 40 s\)\n", out.stdout)


def test_a_first_plan_says_it_compiles_before_it_starts(tmp_path, capsys, monkeypatch):
    free = np.pad(np.ones((30, 40), np.uint8) * 255, 1)
    import cv2
    cv2.imwrite(str(tmp_path / "room.png"), free)
    monkeypatch.setattr(numba_cache, "kernel_state", lambda modules: KernelState(3, 32))
    args = ["plan", str(tmp_path / "room.png"), "--resolution", "0.1", "--range", "2", "--robots", "1",
            "--routings", "1", "--out", str(tmp_path / "out"), "--format", "json"]
    assert cli.main(args) == 0
    err = capsys.readouterr().err
    assert err.startswith(f"gridplan: {numba_cache.FIRST_RUN_NOTE}\n")
    monkeypatch.setattr(numba_cache, "kernel_state", lambda modules: KernelState(32, 32))
    assert cli.main(args) == 0
    assert numba_cache.FIRST_RUN_NOTE not in capsys.readouterr().err
