"""Arrow arrays straight from numpy buffers, without ``pyarrow.array``.

``pyarrow.array(x)`` first asks whether ``x`` is a pandas object, and for that imports pandas
(~0.25 s) whatever ``x`` is. The exports build their arrays through these constructors, which
wrap the numpy buffer (zero-copy where the dtype already matches), so writing Parquet imports
no pandas. Checked against ``pyarrow.array`` in ``tests/io/test_arrow_arrays.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["bool_array", "float64_array", "int32_array", "string_array"]


def _primitive(values: Any, dtype: str, arrow_type: Any, mask: np.ndarray | None = None):
    import pyarrow as pa

    data = np.ascontiguousarray(values, dtype)
    validity = None
    if mask is not None and mask.any():
        validity = pa.py_buffer(np.packbits(~mask, bitorder="little"))
    return pa.Array.from_buffers(arrow_type, data.size, [validity, pa.py_buffer(data)])


def float64_array(values: Any) -> Any:
    """A float64 Arrow array of ``values`` (NaN stays a value, not a null)."""
    import pyarrow as pa

    return _primitive(values, "<f8", pa.float64())


def int32_array(values: Sequence[int | None] | np.ndarray) -> Any:
    """An int32 Arrow array; ``None`` entries are nulls."""
    import pyarrow as pa

    if isinstance(values, np.ndarray):
        return _primitive(values, "<i4", pa.int32())
    mask = np.array([v is None for v in values], bool)
    data = np.array([0 if v is None else v for v in values], np.int64)
    if data.size and (data.min() < -(2**31) or data.max() >= 2**31):
        raise OverflowError("value out of the int32 range")
    return _primitive(data, "<i4", pa.int32(), mask)


def bool_array(values: np.ndarray) -> Any:
    """A boolean Arrow array of ``values`` (bit-packed)."""
    import pyarrow as pa

    flags = np.ascontiguousarray(values, bool)
    bits = pa.py_buffer(np.packbits(flags, bitorder="little"))
    return pa.Array.from_buffers(pa.bool_(), flags.size, [None, bits])


def string_array(values: Sequence[str | None]) -> Any:
    """A UTF-8 string Arrow array; ``None`` entries are nulls."""
    import pyarrow as pa

    encoded = [b"" if v is None else v.encode("utf-8") for v in values]
    offsets = np.zeros(len(encoded) + 1, np.int64)
    np.cumsum([len(b) for b in encoded], out=offsets[1:])
    if offsets[-1] >= 2**31:
        raise OverflowError("more than 2 GiB of text in one string array")
    mask = np.array([v is None for v in values], bool)
    validity = (pa.py_buffer(np.packbits(~mask, bitorder="little")) if mask.any() else None)
    return pa.Array.from_buffers(pa.string(), len(encoded),
                                 [validity, pa.py_buffer(offsets.astype("<i4")),
                                  pa.py_buffer(b"".join(encoded))])
