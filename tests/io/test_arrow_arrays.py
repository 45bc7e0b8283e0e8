"""The Arrow constructors that avoid ``pyarrow.array`` (and its pandas import) build the same
arrays as ``pyarrow.array``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pyarrow as pa
import pytest

from dctval.core.arrow import bool_array, float64_array, int32_array, string_array


@pytest.mark.parametrize("values", [np.zeros(0), np.array([1.5, np.nan, -np.inf, 2**60]),
                                    np.arange(10, dtype=np.int64), np.arange(12.0)[::3]])
def test_float64(values):
    got = float64_array(values)
    assert got.type == pa.float64() and got.null_count == 0
    reference = pa.array(np.asarray(values, np.float64), from_pandas=False)
    assert np.array_equal(got.to_numpy(), reference.to_numpy(), equal_nan=True)
    assert got.is_null().equals(reference.is_null())


@pytest.mark.parametrize("values", [[], [1, None, -5, 2**31 - 1], np.array([0, 7], np.int64)])
def test_int32(values):
    assert int32_array(values).equals(pa.array(list(values), pa.int32()))


def test_int32_out_of_range():
    with pytest.raises(OverflowError):
        int32_array([2**31])


@pytest.mark.parametrize("values", [[], ["ECM_Engine", None, "", "Mötor<x>", "a" * 1000]])
def test_strings(values):
    assert string_array(values).equals(pa.array(values, pa.string()))


def test_bools():
    flags = np.array([True, False, True] * 7)
    assert bool_array(flags).equals(pa.array(flags))


def test_no_pandas_import():
    code = ("import sys, numpy as np\nfrom dctval.core.arrow import *\n"
            "float64_array(np.zeros(3)); int32_array([1, None]); string_array(['a'])\n"
            "bool_array(np.ones(2, bool)); print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "False", out.stderr
