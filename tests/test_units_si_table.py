"""The pint-free table of dctval's own SI spellings agrees with pint, and skips pint."""

from __future__ import annotations

import subprocess
import sys

import pytest

from dctval.core import units


@pytest.mark.parametrize("text", sorted(units.SI_DIMENSIONS))
def test_si_table_entry_equals_the_pint_reading(text):
    fast = units.parse_unit(text)
    units.parse_unit.cache_clear()
    saved = units.SI_DIMENSIONS.pop(text)
    try:
        slow = units.parse_unit(text)           # through pint: the table is bypassed
    finally:
        units.SI_DIMENSIONS[text] = saved
        units.parse_unit.cache_clear()
    assert slow.is_unit
    assert (fast.si_unit, fast.factor, fast.offset, fast.dimension) == (
        slow.si_unit, slow.factor, slow.offset, slow.dimension)


def test_si_units_need_no_pint_and_others_still_do():
    code = ("import sys; from dctval.core.units import parse_unit; "
            "[parse_unit(u) for u in ('rad/s', 'N·m', 'm/s²', '1', 'J')]; "
            "print('pint' in sys.modules); parse_unit('rpm'); print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True"]


def test_padded_or_case_changed_si_text_still_goes_through_pint():
    # ' rad/s ' is not dctval's spelling: its text is kept as written, and pint reads it
    conv = units.parse_unit(" rad/s ")
    assert conv.text == " rad/s " and conv.si_unit == "rad/s" and conv.factor == 1.0
    assert units.parse_unit("kW").factor == 1000.0
    assert units.parse_unit("KW").factor == 1000.0      # a German DBC's spelling
