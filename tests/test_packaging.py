"""The package list in pyproject.toml must name every package, or a wheel silently lacks it."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_python_package_is_listed_in_pyproject() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(config["tool"]["setuptools"]["packages"])
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "dctval").rglob("__init__.py")
        if "__pycache__" not in init.parts
    }
    assert found - listed == set(), "add these to [tool.setuptools] packages"
    assert "dctval.dbc" in listed


def test_bundled_dbc_and_map_exist_where_the_cli_looks() -> None:
    from dctval.core.resources import default_channel_map, default_dbc

    assert default_dbc().is_file()
    assert default_channel_map().is_file()
