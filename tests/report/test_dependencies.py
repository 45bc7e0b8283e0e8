"""``pip install .`` alone runs every README command: MF4 (asammdf), Parquet (pyarrow) and the
interactive figures (plotly, whose plotly.js ships inside the wheel) are core dependencies."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_core_dependencies_cover_the_readme_commands():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    core = {re.split(r"[<>=\[ ]", d, maxsplit=1)[0].lower() for d in project["dependencies"]}
    assert {"asammdf", "pyarrow", "plotly", "jinja2", "matplotlib"} <= core
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert ".mf4" in readme and ".parquet" in readme      # what those dependencies are for


def test_plotly_js_ships_offline():
    from dctval.report.interactive import plotly_js, plotly_script

    js = plotly_js()
    assert len(js) > 1_000_000 and "Plotly" in js[:5000]
    assert plotly_script("../plotly.min.js") == '<script src="../plotly.min.js"></script>'
