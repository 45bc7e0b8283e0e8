"""dctval: decode DCT launch test logs, simulate the coupled launch model, validate one
against the other.

The public API is imported lazily so that ``dctval --help`` stays fast.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "Recording": "dctval.core.recording",
    "Signal": "dctval.core.recording",
    "FrameTable": "dctval.io.frames",
    "read_frames": "dctval.io.readers",
    "decode": "dctval.io.decode",
    "load_dbc": "dctval.io.decode",
    "load_recording": "dctval.io.decode",
    "simulate": "dctval.model.simulate",
    "detect_launches": "dctval.launch.detect",
    "launch_kpis": "dctval.launch.kpis",
    "LaunchKPIs": "dctval.launch.results",
    "detect_shifts": "dctval.launch.shifts",
    "iso18571": "dctval.validate.iso18571",
    "sprague_geers": "dctval.validate.metrics",
    "russell": "dctval.validate.metrics",
    "compare_log": "dctval.app.compare",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'dctval' has no attribute {name!r}")
    return getattr(import_module(module), name)


__all__ = [*_LAZY, "__version__"]
