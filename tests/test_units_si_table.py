"""The pint-free table of common unit spellings agrees with pint, and spares its import."""

from __future__ import annotations

import subprocess
import sys

import pytest

from dctval.core import units


@pytest.mark.parametrize("text", sorted(units.COMMON_UNITS))
@pytest.mark.parametrize("acceleration", [False, True])
def test_table_entry_equals_the_pint_reading(text, acceleration):
    fast = units.parse_unit(text, acceleration)
    units.parse_unit.cache_clear()
    saved = units.COMMON_UNITS.pop(text)
    try:
        slow = units.parse_unit(text, acceleration)     # through pint: the table is bypassed
    finally:
        units.COMMON_UNITS[text] = saved
        units.parse_unit.cache_clear()
    assert slow.is_unit
    assert fast == slow


def test_common_units_need_no_pint_and_others_still_do():
    code = ("import sys; from dctval.core.units import parse_unit; "
            "[parse_unit(u) for u in ('rad/s', 'N·m', 'm/s²', '1', 'J', 'rpm', 'km/h', 'degC', "
            "'Nm', '%', 'g', 'bar')]; "
            "print('pint' in sys.modules); parse_unit('mph'); print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True"]


def test_padded_text_still_goes_through_pint_and_keeps_its_spelling():
    conv = units.parse_unit(" rad/s ")
    assert conv.text == " rad/s " and conv.si_unit == "rad/s" and conv.factor == 1.0
    assert units.parse_unit("kW").factor == 1000.0
    assert units.parse_unit("KW").factor == 1000.0      # a German DBC's spelling


def test_milli_g_is_read_by_the_quantity_not_the_table():
    assert units.parse_unit("mg", acceleration=True).factor == pytest.approx(9.80665e-3)
    assert units.parse_unit("mg").si_unit == "kg"
