"""The one number formatter (dctval.core.numbers)."""

import math

import numpy as np

from dctval.core.numbers import format_number


def test_significant_digits_and_missing_values():
    assert format_number(1234.5678) == "1235"
    assert format_number(0.000123456, 3) == "0.000123"
    assert format_number(None) == "–" and format_number(math.nan) == "–"
    assert format_number(math.nan, missing="n/a") == "n/a"
    assert format_number(math.inf) == "∞" and format_number(-math.inf) == "−∞"
    assert format_number(True) == "yes" and format_number(False) == "no"
    assert format_number(np.float32(2.5)) == "2.5" and format_number(np.int64(7)) == "7"
    assert format_number("text") == "text"


def test_a_miss_is_never_printed_as_its_limit():
    # 0.50004 rounds to "0.5" at 4 digits: printed with the digits that show the miss
    assert format_number(0.50004, limit=0.5) == "0.50004"
    assert format_number(0.5, limit=0.5) == "0.5"            # equal to the limit: as it is
    assert format_number(0.4999, limit=0.5) == "0.4999"      # already distinct
    assert format_number(1.0 + 1e-13, limit=1.0) == "1"      # the 12-digit cap holds
