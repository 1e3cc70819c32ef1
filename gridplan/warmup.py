"""The output stage's libraries imported in a background thread while the planner computes:
matplotlib with its Agg and SVG back ends and the page viewer are ~0.55 s of CPU that a
``gridplan plan`` process would otherwise spend after the plan, before its first picture. The
planner's kernels release the GIL, so on a second core this costs the plan next to nothing.
Imports only, nothing drawn: Python's module locks make the main thread's own import of a
module wait until the thread has finished it, so the order of events changes no result.

>>> thread = import_in_background(("json",))
>>> thread.join(); thread.is_alive()
False
"""
from __future__ import annotations

import importlib
import logging
import threading

log = logging.getLogger(__name__)

OUTPUT_MODULES = ("matplotlib.pyplot", "matplotlib.backends.backend_agg", "matplotlib.backends.backend_svg",
                  "mpl_toolkits.axes_grid1.anchored_artists", "gridplan.plot", "gridplan.viewer")
"""What ``gridplan.outputs.render_files`` imports to draw plan.png, plan.svg and plan.html."""


def import_in_background(modules=OUTPUT_MODULES) -> threading.Thread:
    """Start a thread importing ``modules`` in order; returns it. Not a daemon: an interpreter
    that ends (after an error, say) waits for it rather than cut an import off half-way. A
    failing import is only logged: the main thread's own import of it raises the error."""
    def run() -> None:
        for name in modules:
            try:
                importlib.import_module(name)
            except Exception as exc:   # noqa: BLE001 (the main thread's import reports it)
                log.debug("background import of %s failed: %s", name, exc)
                return

    thread = threading.Thread(target=run, name="gridplan-warmup")
    thread.start()
    return thread
