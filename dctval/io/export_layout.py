"""The Parquet export's layout: one channel group per message, as in the MF4 export.

A decoded log is a set of channel groups: the signals of one message on one channel share
their sample times (asammdf's channel groups, the MF4 export's groups). ``decode -o
out.parquet`` writes exactly that, one file, with these columns:

==================================  ==================  =========================================
column                              type                content
==================================  ==================  =========================================
``message``                         string              the message name (DBC); null for a signal
                                                        without a source message
``channel``                         int32               dctval's channel number; null when the
                                                        log has no channels
``time [s]``                        list<double>        the group's sample times, seconds relative
                                                        to ``start_time`` (full precision)
``Message.Signal[@ch] [unit]``      list<double>        one per signal: its values in the export
                                                        unit, as long as ``time [s]`` in the rows
                                                        of its group, null in every other row
==================================  ==================  =========================================

Each row holds a run of consecutive samples of one group, in the order decoded; a group may
span several rows (the streamed export writes one row per group and chunk of the log, the
in-memory one one row per group): concatenate them in file order. Every frame's sample is kept,
repeated times too. A message's signals normally form one group; a signal that short frames
cut, or a multiplexed one, has times of its own and so a group of its own. The schema metadata
(key ``dctval``) holds the absolute start and the source as before.
:func:`read_parquet_signals` gives each signal as a Series, :func:`read_parquet_export` the
wide table of the earlier layout (one row per distinct time, an outer join of the signals,
the first sample of a repeated time).

Why not the wide table itself: a log of 10 messages × 8 signals has a row per frame and 80 signal
columns of which 8 hold a value; Parquet writes a definition level for every one of those
cells, 10× the values, which capped the export at ~1 M frames/s. Grouped, only values are
written (``benchmarks/bench_stream.py``).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from dctval.core.arrow import bool_array, float64_array, int32_array, string_array

__all__ = ["GROUP_COLUMNS", "Group", "TIME_COLUMN", "group_table", "groups_of",
           "parquet_options", "parquet_schema", "read_parquet_export", "read_parquet_signals"]

#: The time column of both layouts (the wide table's index, each group's sample times).
TIME_COLUMN = "time [s]"

#: The columns before the signal columns.
GROUP_COLUMNS = ("message", "channel", TIME_COLUMN)

#: One group of a chunk: (message or None, channel or None, relative times [s],
#: {signal column name: values}).
Group = tuple[str | None, int | None, np.ndarray, dict[str, np.ndarray]]


def parquet_schema(signal_names: Sequence[str], metadata: dict[bytes, bytes] | None = None):
    """The export's Arrow schema for these signal column names, in this order."""
    import pyarrow as pa

    values = pa.list_(pa.float64())
    return pa.schema([pa.field("message", pa.string()), pa.field("channel", pa.int32()),
                      pa.field(TIME_COLUMN, values)]
                     + [pa.field(name, values) for name in signal_names], metadata=metadata)


def parquet_options(schema: Any) -> dict[str, Any]:
    """Parquet writer options of the exports for ``schema`` (a ``pyarrow.Schema``).

    Snappy and statistics as pyarrow's defaults; dictionary encoding for every column but the
    time: decoded CAN values are few distinct raw steps × a factor, so a dictionary halves
    them, while the times are all distinct and a dictionary on them is built only to be
    dropped when it outgrows its page. Measured on a row group of the grouped layout
    (263,000 frames of ``benchmarks/bench_stream.py``'s log, 19 MB of values): everything
    dictionary-encoded (pyarrow's default) 44 ms and 4.05 MB; without a dictionary on the
    time 34 ms and 3.75 MB; no dictionary at all 51 ms and 8.3 MB; uncompressed 13 ms but
    19 MB. The encodings are the plain and dictionary ones every Parquet reader knows.
    """
    import pyarrow as pa

    dictionary = []
    for field in schema:
        if field.name == TIME_COLUMN:
            continue
        # Parquet names a list's values <name>.list.element (pyarrow's compliant nesting)
        dictionary.append(f"{field.name}.list.element" if pa.types.is_list(field.type)
                          else field.name)
    return {"use_dictionary": dictionary}


def group_table(groups: Sequence[Group], schema: Any) -> Any:
    """The groups as one Arrow table of ``schema`` (one row per group), zero-copy for values.

    A signal column of ``schema`` that no group has is null in every row.
    """
    import pyarrow as pa

    rows = len(groups)
    lengths = np.array([g[2].size for g in groups], np.int64)
    offsets = np.zeros(rows + 1, np.int64)
    np.cumsum(lengths, out=offsets[1:])
    if offsets[-1] >= 2**31:
        raise ValueError("a chunk of more than 2**31 samples per column")
    times = (np.concatenate([np.asarray(g[2], np.float64) for g in groups]) if rows
             else np.zeros(0))
    list_type = pa.list_(pa.float64())
    arrays = [string_array([g[0] for g in groups]),
              int32_array([g[1] for g in groups]),
              pa.ListArray.from_arrays(int32_array(offsets), float64_array(times))]
    where = {}
    for r, g in enumerate(groups):
        for name in g[3]:
            where[name] = r
    empty = float64_array(np.zeros(0))
    for name in schema.names[len(GROUP_COLUMNS):]:
        r = where.get(name)
        if r is None:
            arrays.append(pa.nulls(rows, list_type))
            continue
        values = np.ascontiguousarray(groups[r][3][name], np.float64)
        if values.size != lengths[r]:
            raise ValueError(f"{name}: {values.size} values for {lengths[r]} times")
        # offsets: empty lists before row r, the values in row r, empty lists after it
        col_offsets = np.zeros(rows + 1, np.int32)
        col_offsets[r + 1:] = values.size
        validity = np.zeros(rows, bool)
        validity[r] = True
        arrays.append(pa.ListArray.from_arrays(
            int32_array(col_offsets), float64_array(values) if values.size else empty,
            mask=bool_array(~validity)))
    return pa.Table.from_arrays(arrays, schema=schema)


def groups_of(signals: Iterable[Any]) -> list[Group]:
    """The in-memory export's groups: signals of one (message, channel) with one time base.

    ``signals`` carry export names (``"name [unit]"``) and relative times; a signal without a
    source message, or whose times differ from its message's, is a group of its own.
    """
    out: list[list] = []
    index: dict[tuple, list[int]] = {}
    for s in signals:
        src = getattr(s, "source", None)
        message = None if src is None else src.message
        channel = None if src is None or src.channel is None else int(src.channel)
        t = np.asarray(s.t, np.float64)
        values = np.asarray(s.values, np.float64)
        candidates = index.setdefault((message, channel), []) if message is not None else []
        for i in candidates:
            if out[i][2].size == t.size and np.array_equal(out[i][2], t):
                out[i][3][s.name] = values
                break
        else:
            out.append([message, channel, t, {s.name: values}])
            if message is not None:
                candidates.append(len(out) - 1)
    return [tuple(g) for g in out]  # type: ignore[misc]


def read_parquet_signals(path: str | os.PathLike[str]) -> dict[str, Any]:
    """An export's signals: column name → Series of its values indexed by ``time [s]``.

    Every sample in file order (the rows of a signal's groups concatenated), in column order.
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    out = {}
    for name in table.column_names[len(GROUP_COLUMNS):]:
        column = table.column(name)
        rows = pc.invert(pc.is_null(column))
        t = pc.list_flatten(pc.filter(table.column(TIME_COLUMN), rows))
        values = pc.list_flatten(pc.filter(column, rows))
        t = t.to_numpy() if len(t) else np.zeros(0)
        values = values.to_numpy() if len(values) else np.zeros(0)
        if isinstance(t, pa.ChunkedArray):  # pragma: no cover - older pyarrow
            t, values = t.to_numpy(), values.to_numpy()
        out[name] = pd.Series(values, index=pd.Index(t, name=TIME_COLUMN), name=name)
    return out


def read_parquet_export(path: str | os.PathLike[str]) -> Any:
    """An export as the wide table: ``time [s]`` then one column per signal (file order).

    One row per distinct time (sorted), the first sample of a signal at a repeated time, NaN
    where a signal has no sample: what ``pd.read_parquet`` gave for the earlier layout.
    """
    import pandas as pd

    series = []
    for name, s in read_parquet_signals(path).items():
        t, idx = np.unique(s.index.to_numpy(), return_index=True)
        series.append(pd.Series(s.to_numpy()[idx], index=t, name=name))
    if not series:
        return pd.DataFrame(columns=[TIME_COLUMN])
    wide = pd.concat(series, axis=1).sort_index()
    wide.index.name = TIME_COLUMN
    return wide.reset_index()
