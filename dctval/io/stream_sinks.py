"""Where :mod:`dctval.io.stream_decode` puts each decoded chunk: Parquet segments or MF4.

A chunk arrives as ``{key: (relative times [s], values)}`` with ``key`` = (message, signal,
channel or -1). :class:`ParquetSpool` builds the chunk's table zero-copy into Arrow — for
Parquet one row per channel group (:func:`dctval.io.export_layout.group_table`), for CSV the
wide table (the outer join on time of :func:`dctval.io.writers.write_recording`, column by
column) — and appends it as one row group; a chunk that brings a new column starts a new segment
file. :meth:`ParquetSpool.finish` renames the single segment into place or rewrites the
segments into the final columns, or writes the CSV. :class:`Mf4Sink` appends to asammdf.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.arrow import float64_array
from dctval.core.encoding import dumps
from dctval.io.export_layout import (
    GROUP_COLUMNS,
    TIME_COLUMN,
    Group,
    group_table,
    parquet_options,
    parquet_schema,
)

__all__ = ["Key", "Mf4Sink", "ParquetSpool", "wide_columns"]

#: A column's identity: (message, signal, channel or -1).
Key = tuple[str, str, int]


def wide_columns(rows: dict[Key, tuple[np.ndarray, np.ndarray]], keys: list[Key]):
    """One chunk as sorted unique times and an iterator of (key, Arrow column or ``None``).

    Per signal the first sample of a repeated time is kept, as the in-memory export does;
    a NaN value becomes null, as ``pyarrow.Table.from_pandas`` makes it. Columns are built
    one at a time (zero-copy into Arrow) so that a chunk's memory is its Arrow table only.
    """
    import pyarrow as pa

    uniq: dict[Key, tuple[np.ndarray, np.ndarray]] = {}
    by_t: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for key in keys:
        if key not in rows:
            continue
        t, v = rows[key]
        cached = by_t.get(id(t))
        if cached is None:
            tu, idx = np.unique(t, return_index=True)
            if idx.size == t.size:  # no repeated time (the usual case): nothing to pick
                idx = None
            cached = by_t[id(t)] = (tu, idx)
        uniq[key] = (cached[0], v if cached[1] is None else v[cached[1]])
    distinct = {id(tu): tu for tu, _ in by_t.values()}
    times = (np.unique(np.concatenate(list(distinct.values()))) if len(distinct) > 1
             else next(iter(distinct.values()), np.zeros(0)))
    n = times.size
    positions = {k: np.searchsorted(times, tu) for k, tu in distinct.items()}
    full = {k: pos.size == n for k, pos in positions.items()}

    bitmaps: dict[int, Any] = {}  # per time array: validity of its rows (all values valid)

    def bitmap(tu: np.ndarray):
        if id(tu) not in bitmaps:
            mask = np.zeros(n, bool)
            mask[positions[id(tu)]] = True
            bitmaps[id(tu)] = pa.py_buffer(np.packbits(mask, bitorder="little"))
        return bitmaps[id(tu)]

    def columns():
        for key in keys:
            if key not in uniq:
                yield key, None
                continue
            tu, v = uniq[key]
            has_nan = bool(np.isnan(v).any())
            if full[id(tu)]:
                col = np.ascontiguousarray(v, np.float64)
                bits = None
            else:
                # slots of rows without a sample stay uninitialised: they are null, and
                # Parquet stores no value for a null
                col = np.empty(n)
                col[positions[id(tu)]] = v
                bits = bitmap(tu)
            if has_nan:  # a NaN value becomes null too (as from_pandas makes it)
                mask = np.zeros(n, bool)
                mask[positions[id(tu)]] = ~np.isnan(v)
                bits = pa.py_buffer(np.packbits(mask, bitorder="little"))
            yield key, pa.Array.from_buffers(pa.float64(), n, [bits, pa.py_buffer(col)])

    return times, columns()


def _groups(rows: dict[Key, tuple[np.ndarray, np.ndarray]], keys: list[Key],
            names: dict[Key, str]) -> list[Group]:
    """The chunk's channel groups: signals of one message and channel sharing one time array
    (a signal missing from short frames, or a multiplexed one, may have its own), in column
    order."""
    groups: dict[tuple[str, int, int], Group] = {}
    for key in keys:
        if key not in rows:
            continue
        t, v = rows[key]
        g = groups.get((key[0], key[2], id(t)))
        if g is None:
            g = groups[(key[0], key[2], id(t))] = (key[0], None if key[2] < 0 else key[2],
                                                   t, {})
        g[3][names[key]] = v
    return list(groups.values())


class ParquetSpool:
    """Chunks as Parquet row groups in segment files beside the output.

    ``grouped``: the Parquet export's channel-group layout (:mod:`dctval.io.export_layout`,
    one row per group and chunk); otherwise the wide table of the CSV export.
    """

    def __init__(self, tmp: Path, *, grouped: bool = True) -> None:
        self.tmp = tmp
        self.grouped = grouped
        self.segments = 0
        self.files: list[tuple[Path, list[Key], dict[Key, str]]] = []
        self.writer = None
        self.keys: list[Key] = []
        # Parquet encoding releases the GIL: one thread writes chunk k while chunk k+1 is
        # read and decoded; at most one table waits (bounded memory).
        from concurrent.futures import ThreadPoolExecutor

        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="dctval-parquet")
        self.pending = None

    def _wait(self) -> None:
        if self.pending is not None:
            pending, self.pending = self.pending, None
            pending.result()

    def _close_writer(self) -> None:
        self._wait()
        if self.writer is not None:
            self.writer.close()
            self.writer = None

    def _segment_path(self, k: int) -> Path:
        return self.tmp.with_name(f"{self.tmp.name}.seg{k}.parquet")

    def add(self, rows: dict[Key, tuple[np.ndarray, np.ndarray]], names: dict[Key, str],
            order: dict[Key, tuple], meta: dict) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        if not rows:
            return
        new = [k for k in rows if k not in self.keys]
        if new or self.writer is None or any(self.files[-1][2][k] != names[k]
                                             for k in self.keys):
            self._close_writer()
            self.keys = sorted(set(self.keys) | set(rows), key=lambda k: order[k])
            path = self._segment_path(self.segments)
            self.segments += 1
            seg_names = {k: names[k] for k in self.keys}
            self.files.append((path, list(self.keys), seg_names))
            schema = self._schema([seg_names[k] for k in self.keys], meta)
            self.writer = pq.ParquetWriter(path, schema, **parquet_options(schema))
        if self.grouped:
            table = group_table(_groups(rows, self.keys, names), self.writer.schema)
        else:
            times, columns = wide_columns(rows, self.keys)
            arrays = [float64_array(times)]
            for _, col in columns:
                arrays.append(pa.nulls(times.size, pa.float64()) if col is None else col)
            table = pa.Table.from_arrays(arrays, schema=self.writer.schema)
        self._wait()
        self.pending = self.pool.submit(self.writer.write_table, table)

    def _schema(self, signal_names: list[str], meta: dict):
        import pyarrow as pa

        metadata = {b"dctval": dumps(meta, indent=None).encode()}
        if self.grouped:
            return parquet_schema(signal_names, metadata)
        return pa.schema([pa.field(TIME_COLUMN, pa.float64())]
                         + [pa.field(name, pa.float64()) for name in signal_names],
                         metadata=metadata)

    def finish(self, final: list[Key], names: dict[Key, str], meta: dict, suffix: str) -> None:

        self._close_writer()
        schema = self._schema([names[k] for k in final], meta)
        if suffix == ".csv":
            self._csv(final, names, meta)
            return
        if (len(self.files) == 1 and self.files[0][1] == final
                and all(self.files[0][2][k] == names[k] for k in final)):
            os.replace(self.files[0][0], self.tmp)  # the one segment is the export
            return
        self._rewrite(schema, final)

    def _tables(self, final: list[Key], names: dict[Key, str], batch_rows: int | None = None):
        """The spooled row groups (or slices of ``batch_rows`` rows) in the final schema, one
        at a time."""
        import pyarrow.parquet as pq

        for path, _keys, seg_names in self.files:
            pf = pq.ParquetFile(path)
            for i in range(pf.num_row_groups):
                group = pf.read_row_group(i)
                step = batch_rows or max(group.num_rows, 1)
                for lo in range(0, group.num_rows, step):
                    yield self._final(group.slice(lo, step), final, names, seg_names)
            pf.close()

    def _final(self, table, final: list[Key], names: dict[Key, str],
               seg_names: dict[Key, str]):
        """A spooled table in the final schema."""
        import pyarrow as pa

        n = table.num_rows
        lead = list(GROUP_COLUMNS) if self.grouped else [TIME_COLUMN]
        arrays = [table.column(c) for c in lead]
        for k in final:
            arrays.append(table.column(seg_names[k]) if k in seg_names
                          else pa.chunked_array([pa.nulls(n, arrays[-1].type if self.grouped
                                                          else pa.float64())]))
        return pa.Table.from_arrays(arrays, names=lead + [names[k] for k in final])

    def _rewrite(self, schema, final: list[Key]) -> None:
        import pyarrow.parquet as pq

        names = dict(zip(final, schema.names[len(GROUP_COLUMNS) if self.grouped else 1:]))
        with pq.ParquetWriter(self.tmp, schema, **parquet_options(schema)) as writer:
            for table in self._tables(final, names):
                writer.write_table(table.cast(schema))

    def _csv(self, final: list[Key], names: dict[Key, str], meta: dict) -> None:
        from dctval.io.writers import csv_comment, csv_header, csv_rows

        with open(self.tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(csv_comment(meta))
            fh.write(csv_header([names[k] for k in final]))
            # in batches of 8192 rows: the text and the columns as floats stay small
            for table in self._tables(final, names, batch_rows=8192):
                columns = [c.to_numpy() for c in table.itercolumns()]  # null → NaN
                fh.write(csv_rows(columns[0], columns[1:]))

    def close(self) -> None:
        try:
            self._close_writer()
        finally:
            self.pool.shutdown()
        for path, _, _ in self.files:
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass


class Mf4Sink:
    """Chunks appended to an MF4 file: one channel group per message and channel."""

    def __init__(self, tmp: Path) -> None:
        from asammdf import MDF

        self.tmp = tmp
        self.mdf = MDF(version="4.10")
        self.groups: dict[tuple, int] = {}
        self.start_set = False

    def add(self, rows: dict[Key, tuple[np.ndarray, np.ndarray]], names: dict[Key, str],
            order: dict[Key, tuple], meta: dict) -> None:
        from datetime import UTC, datetime

        from asammdf import Signal as MdfSignal

        if not self.start_set:
            self.mdf.header.start_time = datetime.fromtimestamp(meta["start_time"], tz=UTC)
            self.start_set = True
        by_time: dict[tuple[str, int, int], list[Key]] = {}
        for key, (t, _) in rows.items():
            by_time.setdefault((key[0], key[2], id(t)), []).append(key)
        for (message, ch, _), keys in by_time.items():
            gkey = (message, ch, tuple(keys))
            t = rows[keys[0]][0]
            if gkey not in self.groups:
                sigs = []
                for k in keys:
                    name, _, unit = names[k].rpartition(" [")
                    sigs.append(MdfSignal(samples=rows[k][1], timestamps=t, name=name,
                                          unit=unit[:-1]))
                index = self.mdf.append(sigs)
                self.groups[gkey] = (index if index is not None
                                     else len(self.mdf.groups) - 1)
            else:
                self.mdf.extend(self.groups[gkey], [(t, None)]
                                + [(rows[k][1], None) for k in keys])

    def finish(self, final: list[Key], names: dict[Key, str], meta: dict, suffix: str) -> None:
        self.mdf.header.comment = ("<HDcomment><TX>dctval export: " + dumps(meta, indent=None)
                                   .replace("&", "&amp;").replace("<", "&lt;")
                                   + "</TX></HDcomment>")
        self.mdf.save(self.tmp, overwrite=True)

    def close(self) -> None:
        self.mdf.close()

