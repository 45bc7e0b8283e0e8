"""Unit conversion to SI and the TOML channel map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dctval.core.channels import QUANTITIES, ChannelMap, load_channel_map, si_conversion, to_si
from dctval.core.errors import InputError


@pytest.mark.parametrize(
    ("unit", "value", "si_unit", "expected"),
    [
        ("rpm", 60.0, "rad/s", 2 * math.pi),
        ("km/h", 36.0, "m/s", 10.0),
        ("g", 1.0, "m/s²", 9.80665),
        ("%", 50.0, "1", 0.5),
        ("Nm", 12.5, "N·m", 12.5),
        ("bar", 2.0, "Pa", 2e5),
        ("degC", 0.0, "K", 273.15),
        ("KM/H", 3.6, "m/s", 1.0),
    ],
)
def test_to_si(unit: str, value: float, si_unit: str, expected: float) -> None:
    values, unit_out = to_si(np.array([value]), unit)
    assert unit_out == si_unit
    assert values[0] == pytest.approx(expected)


def test_unknown_unit_names_the_signal() -> None:
    with pytest.raises(InputError, match="ENG_1.Foo.*'furlongs'"):
        si_conversion("furlongs", "ENG_1.Foo")


def test_every_quantity_unit_is_si_and_known() -> None:
    for quantity, unit in QUANTITIES.items():
        si_unit, factor, offset = si_conversion(unit, quantity)
        assert (si_unit, factor, offset) == (unit, 1.0, 0.0)


def test_channel_map_loading_and_errors(tmp_path) -> None:
    good = tmp_path / "map.toml"
    good.write_text('[channels]\nengine_speed = "ENG_Speed"\n', encoding="utf-8")
    assert load_channel_map(good).channels == {"engine_speed": "ENG_Speed"}

    bad_key = tmp_path / "bad.toml"
    bad_key.write_text('[channels]\nengine_sped = "X"\n', encoding="utf-8")
    with pytest.raises(InputError, match="bad.toml.*channels.engine_sped.*unknown quantity"):
        load_channel_map(bad_key)

    no_table = tmp_path / "none.toml"
    no_table.write_text('engine_speed = "X"\n', encoding="utf-8")
    with pytest.raises(InputError, match=r"missing \[channels\]"):
        load_channel_map(no_table)

    syntax = tmp_path / "syntax.toml"
    syntax.write_text("[channels\n", encoding="utf-8")
    with pytest.raises(InputError, match="TOML syntax error"):
        load_channel_map(syntax)

    with pytest.raises(InputError, match="not found"):
        load_channel_map(tmp_path / "missing.toml")

    with pytest.raises(InputError, match="unknown quantity"):
        ChannelMap({"warp_speed": "X"})


def test_toml_syntax_error_names_line_and_column(tmp_path) -> None:
    from dctval.core.tomlfile import read_toml

    path = tmp_path / "x.toml"
    path.write_text('a = 1\nb = "unterminated\n', encoding="utf-8")
    with pytest.raises(InputError) as exc:
        read_toml(path, "test")
    assert exc.value.position == "line 2, column 18"
    assert str(exc.value) == f"{path}:line 2, column 18: TOML syntax error: Illegal character '\\n'"
