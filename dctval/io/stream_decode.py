"""Decode a long log chunk by chunk straight into a CSV, Parquet or MF4 export.

:func:`decode_to_file` is :func:`dctval.io.decode.decode` followed by
:func:`dctval.io.writers.write_recording` in bounded memory: each chunk of
:func:`dctval.io.stream.frame_chunks` is decoded with the same vectorised decoder and
converted with the same :func:`~dctval.io.writers.export_signals`; its rows are appended to
the output (Parquet: one row group per chunk). The result has the same columns, names, units
and time convention (seconds relative to the first frame, the absolute start in the metadata)
as the in-memory export, as long as the log's timestamps never go back across a chunk boundary
(the in-memory export sorts the whole log by time, the streamed one each chunk; a log whose
timestamps go back is warned about either way).

Column set and order are only known at the end (a message may first appear late; a message on
two channels is named after its busiest one). Rows are therefore spooled into Parquet
segment files beside the output; a new segment starts only when a chunk brings a column the
current one lacks. At the end the single segment is renamed into place when its columns are
the final ones (the usual case), otherwise the segments are rewritten, row group by row group,
into the final schema. CSV is written from the segments in one further pass. MF4 is appended
directly (asammdf keeps appended samples on disk).

Every count is summed over the chunks: frames read and decoded, unknown ids per id, error and
remote frames, short and long frames per message, values out of range, and the reader's own
counts (one report for the whole file).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.atomic import atomic_path
from dctval.core.channels import ChannelMap
from dctval.core.errors import InputError
from dctval.core.recording import Recording, RecordingMetadata, Signal
from dctval.io.decode import (
    DECODE_COUNTS,
    _channel_number,
    _decode,
    _hash_in_background,
    channel_counts,
)
from dctval.io.frames import FrameTable
from dctval.io.stream import DEFAULT_CHUNK_FRAMES, frame_chunks
from dctval.io.writers import POSIX_AFTER, _utc, check_export_path, export_signals

__all__ = ["SignalStats", "StreamResult", "decode_to_file"]

#: Samples of each signal kept for the summary's unit and quantity checks.
SKETCH_SAMPLES = 1024

#: A column's identity: (message, signal, channel or -1).
Key = tuple[str, str, int]


@dataclass
class SignalStats:
    """What the summary says about one decoded signal of a streamed log.

    Attributes
    ----------
    samples
        Samples decoded.
    first, last
        Time of the first and last sample [s], absolute as the frames'.
    rate
        Median sample rate of the first chunk that had ≥ 2 samples [Hz].
    out_of_range
        Samples outside the DBC's [minimum, maximum].
    unit
        The DBC's unit text.
    """

    samples: int = 0
    first: float = float("nan")
    last: float = float("nan")
    rate: float = float("nan")
    out_of_range: int = 0
    unit: str = ""


@dataclass
class StreamResult:
    """The outcome of :func:`decode_to_file`.

    Attributes
    ----------
    output
        The written file.
    metadata
        Counts and facts summed over the whole log, as ``Recording.metadata`` of the in-memory
        decode has them.
    signals
        Signal name (``"Message.Signal"``, ``"@<channel>"`` when not on the message's busiest
        channel) → :class:`SignalStats`, in the export's column order.
    sketch
        A Recording of the first :data:`SKETCH_SAMPLES` samples of each signal with the
        metadata and channel map, for the data warnings that look at units and quantities.
    chunks
        Chunks decoded.
    segments
        Parquet segment files spooled (1 when the columns never changed).
    """

    output: Path
    metadata: RecordingMetadata
    signals: dict[str, SignalStats]
    sketch: Recording
    chunks: int = 0
    segments: int = 0


@dataclass
class _Column:
    order: tuple  # (frame_id, is_extended, channel, position in message)
    unit: str     # export unit
    frames: dict[int, int] = field(default_factory=dict)


class _Totals:
    """Counts summed over the chunks."""

    def __init__(self) -> None:
        self.counts = dict.fromkeys(DECODE_COUNTS, 0)
        self.unknown: dict[str, int] = {}
        self.dlc_mismatch: dict[str, dict] = {}
        self.channels: dict[int, int] = {}
        self.message_frames: dict[str, dict[int, int]] = {}  # message → channel → frames

    def add(self, rec: Recording, chunk: FrameTable) -> None:
        c = rec.metadata.counts
        for name in DECODE_COUNTS:
            self.counts[name] += int(c.get(name, 0))
        extra = rec.metadata.extra
        for label, n in extra["unknown_ids"].items():
            self.unknown[label] = self.unknown.get(label, 0) + int(n)
        for name, m in extra["dlc_mismatch"].items():
            entry = self.dlc_mismatch.setdefault(name, {"dbc_length": m["dbc_length"],
                                                        "frames": 0, "short": 0, "long": 0,
                                                        "lengths": {}})
            for k in ("frames", "short", "long"):
                entry[k] += m[k]
            for length, n in m["lengths"].items():
                entry["lengths"][length] = entry["lengths"].get(length, 0) + n
        for ch, n in channel_counts(chunk).items():
            self.channels[ch] = self.channels.get(ch, 0) + n


def _message_frames(rec: Recording) -> dict[tuple[str, int], int]:
    """(message, channel) → frames of that message in the chunk (its longest signal)."""
    out: dict[tuple[str, int], int] = {}
    for sig in rec:
        src = sig.source
        if src is None:
            continue
        key = (src.message, -1 if src.channel is None else int(src.channel))
        out[key] = max(out.get(key, 0), len(sig))
    return out


def decode_to_file(log_path: str | PathLike[str], dbc: Any, output: str | PathLike[str], *,
                   channel_map: ChannelMap | None = None, channel: int | str | None = None,
                   chunk_frames: int = DEFAULT_CHUNK_FRAMES,
                   progress: bool | None = None) -> StreamResult:
    """Decode ``log_path`` with ``dbc`` chunk by chunk into the export ``output``.

    Parameters
    ----------
    log_path
        Any log :func:`dctval.io.readers.read_frames` reads (BLF streamed natively, the
        others read whole and decoded in chunks; see :mod:`dctval.io.stream`).
    dbc
        A cantools database (or DBC path / list of paths). One DBC for all channels.
    output
        ``.parquet``, ``.csv`` or ``.mf4``; written atomically.
    channel_map
        The quantity map: mapped signals are written as their quantity in SI, as
        :func:`~dctval.io.writers.export_signals` does.
    channel
        Decode only this channel (dctval's number or the log's name for it).
    chunk_frames
        Frames per chunk; memory grows with it, speed hardly.
    progress
        Progress bar on a terminal.

    Raises
    ------
    InputError
        Unreadable log, a bad output path, or a DBC that matches none of the log's ids.
    """
    from dctval.io.decode import load_dbc

    output = check_export_path(output)
    if isinstance(dbc, (str, PathLike, list, tuple)):
        dbc = load_dbc(dbc)
    if isinstance(dbc, Mapping):
        raise InputError(None, "streamed decoding takes one DBC (for --bus-dbc decode in "
                         "memory)")
    log_path = Path(log_path)
    hasher = _hash_in_background(log_path)
    suffix = output.suffix.lower()
    totals = _Totals()
    columns: dict[Key, _Column] = {}
    stats: dict[Key, SignalStats] = {}
    sketch: dict[Key, Signal] = {}
    start: float | None = None
    meta: dict | None = None
    chunks = 0
    report = None
    channel_no: int | None = None
    sink: _ParquetSpool | _Mf4Sink
    with atomic_path(output) as tmp:
        sink = _Mf4Sink(tmp) if suffix == ".mf4" else _ParquetSpool(tmp)
        try:
            for chunk in frame_chunks(log_path, chunk_frames=chunk_frames, progress=progress):
                report = chunk.report
                if not len(chunk):
                    continue
                if chunks == 0 and channel is not None:
                    channel_no = _channel_number(channel, chunk)
                if start is None:
                    start = float(chunk.timestamp[0])
                chunks += 1
                rec = _decode(chunk, dbc, channel_map=channel_map, channel=channel_no,
                              progress=False, hasher=(None, {}), require_match=False)
                totals.add(rec, chunk)
                for (message, ch), n in _message_frames(rec).items():
                    per = totals.message_frames.setdefault(message, {})
                    per[ch] = per.get(ch, 0) + n
                rows = _chunk_columns(rec, dbc, start, columns, stats, sketch)
                if meta is None:
                    meta = _export_meta(start, log_path, hasher)
                sink.add(rows, _names(columns, totals.message_frames),
                         {k: c.order for k, c in columns.items()}, meta)
            if report is None or start is None:
                raise InputError(log_path, "no CAN frames in file")
            _check_matched(log_path, dbc, totals, channel_no, report.format)
            names = _names(columns, totals.message_frames)
            final = sorted(columns, key=lambda k: columns[k].order)
            assert meta is not None
            sink.finish(final, names, meta, suffix)
        finally:
            sink.close()
    metadata = _metadata(log_path, start, totals, report, hasher, dbc, channel_no)
    named = {names[k].rpartition(" [")[0]: k for k in final}
    signal_stats = {name: stats[k] for name, k in named.items()}
    sketch_rec = Recording([_rename(sketch[k], name) for name, k in named.items()],
                           metadata=metadata, channel_map=channel_map)
    return StreamResult(output, metadata, signal_stats, sketch_rec, chunks,
                        getattr(sink, "segments", 0))


def _rename(sig: Signal, name: str) -> Signal:
    import dataclasses

    return dataclasses.replace(sig, name=name)


def _check_matched(log_path: Path, dbc: Any, totals: _Totals, channel: int | None,
                   fmt: str) -> None:
    """The whole log's checks that :func:`_decode` makes on one table."""
    from dctval.core.channels import bus_label
    from dctval.io.dbc import dbc_label

    c = totals.counts
    if channel is not None and c["other_channel"] and not any(
            n for ch, n in totals.channels.items() if ch == channel):
        raise InputError(log_path, f"no data frames on channel {bus_label(channel, fmt)}; "
                         "the log has channel(s) "
                         + ", ".join(bus_label(ch, fmt) for ch in sorted(totals.channels)))
    if not c["frames_decoded"] and c["unknown_id"]:
        top = sorted(totals.unknown.items(), key=lambda kv: (-kv[1], kv[0]))[:5]
        raise InputError(dbc_label(dbc), f"matches none of the {len(totals.unknown)} frame "
                         f"ids in {log_path} (is it the DBC of this bus?); the log's busiest "
                         "ids: " + ", ".join(f"{k} ({v} frames)" for k, v in top))


def _chunk_columns(rec: Recording, dbc: Any, start: float, columns: dict[Key, _Column],
                   stats: dict[Key, SignalStats], sketch: dict[Key, Signal]
                   ) -> dict[Key, tuple[np.ndarray, np.ndarray]]:
    """The chunk's export columns: key → (relative times [s], values in export units)."""
    positions = {m.name: {s.name: i for i, s in enumerate(m.signals)} for m in dbc.messages}
    frame_ids = {m.name: (int(m.frame_id), bool(m.is_extended_frame)) for m in dbc.messages}
    out: dict[Key, tuple[np.ndarray, np.ndarray]] = {}
    relative: dict[int, np.ndarray] = {}  # a message's signals share their time array
    raw_signals = list(rec)
    for raw, exported in zip(raw_signals, export_signals(rec)):
        src = raw.source
        ch = -1 if src.channel is None else int(src.channel)
        key = (src.message, src.signal, ch)
        if key not in columns:
            fid, ext = frame_ids[src.message]
            columns[key] = _Column((fid, ext, ch, positions[src.message][src.signal]),
                                   exported.name.rpartition(" [")[2][:-1])
        st = stats.setdefault(key, SignalStats(unit=raw.unit))
        n = len(raw)
        if n:
            if not st.samples:
                st.first = float(raw.t[0])
            st.last = float(raw.t[-1])
            st.samples += n
            if st.rate != st.rate and n >= 2:
                st.rate = raw.sample_rate
            if raw.out_of_range is not None:
                st.out_of_range += int(np.count_nonzero(raw.out_of_range))
        if key not in sketch:
            sketch[key] = Signal(name=raw.name, t=raw.t[:SKETCH_SAMPLES].copy(),
                                 values=np.asarray(raw.values)[:SKETCH_SAMPLES].copy(),
                                 unit=raw.unit, choices=raw.choices, source=raw.source)
        t = relative.get(id(exported.t))
        if t is None:
            t = relative[id(exported.t)] = exported.t - start
        out[key] = (t, np.asarray(exported.values, np.float64))
    return out


def _names(columns: dict[Key, _Column], message_frames: dict[str, dict[int, int]]
           ) -> dict[Key, str]:
    """Export column names (``"Message.Signal[@ch] [unit]"``) as decode names them."""
    busiest = {m: max(chs, key=lambda c: (chs[c], -c)) for m, chs in message_frames.items()}
    out = {}
    for (message, signal, ch), col in columns.items():
        suffix = "" if busiest.get(message, ch) == ch else f"@{ch}"
        out[(message, signal, ch)] = f"{message}.{signal}{suffix} [{col.unit or '1'}]"
    return out


def _export_meta(start: float, log_path: Path, hasher) -> dict:
    thread, digest = hasher
    if thread is not None:
        thread.join()
    clock = "POSIX" if start >= POSIX_AFTER else "logger clock"
    return {"start_time": start, "clock": clock,
            "start_time_utc": _utc(start) if clock == "POSIX" else None,
            "time": "seconds relative to start_time", "source_file": str(log_path),
            "sha256": digest.get("sha256")}


def _metadata(log_path: Path, start: float | None, totals: _Totals, report, hasher, dbc,
              channel: int | None) -> RecordingMetadata:
    """The whole log's metadata, shaped as :func:`dctval.io.decode.decode` shapes it."""
    from dctval.io.dbc import dbc_sources

    counts = dict(totals.counts)
    counts["truncated"] = counts["short_frames"]
    for name, value in report.counts.items():
        counts[name if name not in counts else f"reader_{name}"] = int(value)
    _, digest = hasher
    return RecordingMetadata(
        source_file=str(log_path), sha256=digest.get("sha256"), start_time=start or 0.0,
        counts=counts,
        extra={
            "unknown_ids": dict(sorted(totals.unknown.items(), key=lambda kv: (-kv[1], kv[0]))),
            "format": report.format,
            "read_problems": list(report.problems),
            "read_counts": dict(report.counts),
            "read_first": dict(report.first),
            "dlc_mismatch": totals.dlc_mismatch,
            "dbc": [{"path": p, "sha256": h} for p, h in dbc_sources(dbc)],
            "channel": channel,
            "channels": dict(sorted(totals.channels.items())),
        })


# -- sinks -------------------------------------------------------------------------------------
def _wide(rows: dict[Key, tuple[np.ndarray, np.ndarray]], keys: list[Key]):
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


#: Parquet writer options: dictionary encoding costs ~10 % of the write time and saves little
#: on float columns of decoded signals.
PARQUET_OPTIONS = {"use_dictionary": False}


class _ParquetSpool:
    """Chunks as Parquet row groups in segment files beside the output."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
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
            schema = pa.schema([pa.field("time [s]", pa.float64())]
                               + [pa.field(seg_names[k], pa.float64()) for k in self.keys],
                               metadata={b"dctval": json.dumps(meta).encode()})
            self.writer = pq.ParquetWriter(path, schema, **PARQUET_OPTIONS)
        times, columns = _wide(rows, self.keys)
        arrays = [pa.array(times)]
        for _, col in columns:
            arrays.append(pa.nulls(times.size, pa.float64()) if col is None else col)
        table = pa.Table.from_arrays(arrays, schema=self.writer.schema)
        self._wait()
        self.pending = self.pool.submit(self.writer.write_table, table)

    def finish(self, final: list[Key], names: dict[Key, str], meta: dict, suffix: str) -> None:
        import pyarrow as pa

        self._close_writer()
        schema = pa.schema([pa.field("time [s]", pa.float64())]
                           + [pa.field(names[k], pa.float64()) for k in final])
        schema = schema.with_metadata({b"dctval": json.dumps(meta).encode()})
        if suffix == ".csv":
            self._csv(final, names, meta)
            return
        if (len(self.files) == 1 and self.files[0][1] == final
                and all(self.files[0][2][k] == names[k] for k in final)):
            os.replace(self.files[0][0], self.tmp)  # the one segment is the export
            return
        self._rewrite(schema, final)

    def _tables(self, final: list[Key], names: dict[Key, str]):
        """The spooled row groups in the final schema, one at a time."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        for path, _keys, seg_names in self.files:
            pf = pq.ParquetFile(path)
            for i in range(pf.num_row_groups):
                table = pf.read_row_group(i)
                n = table.num_rows
                arrays = [table.column("time [s]")]
                for k in final:
                    arrays.append(table.column(seg_names[k]) if k in seg_names
                                  else pa.chunked_array([pa.nulls(n, pa.float64())]))
                yield pa.Table.from_arrays(arrays, names=["time [s]"]
                                           + [names[k] for k in final])
            pf.close()

    def _rewrite(self, schema, final: list[Key]) -> None:
        import pyarrow.parquet as pq

        names = dict(zip(final, schema.names[1:]))
        with pq.ParquetWriter(self.tmp, schema, **PARQUET_OPTIONS) as writer:
            for table in self._tables(final, names):
                writer.write_table(table.cast(schema))

    def _csv(self, final: list[Key], names: dict[Key, str], meta: dict) -> None:
        start = meta["start_time"]
        when = (f"s POSIX ({meta['start_time_utc']})" if meta["clock"] == "POSIX"
                else "s of the logger's clock")
        with open(self.tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(f"# dctval export: time [s] relative to start_time = {start!r} "
                     f"{when}; source {meta['source_file']}\n")
            first = True
            for table in self._tables(final, names):
                frame = table.to_pandas().set_index("time [s]")
                frame.to_csv(fh, header=first)
                first = False
            if first:  # no rows at all: the header alone
                import pandas as pd

                pd.DataFrame(columns=[names[k] for k in final],
                             index=pd.Index([], name="time [s]")).to_csv(fh)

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


class _Mf4Sink:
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
        self.mdf.header.comment = ("<HDcomment><TX>dctval export: " + json.dumps(meta)
                                   .replace("&", "&amp;").replace("<", "&lt;")
                                   + "</TX></HDcomment>")
        self.mdf.save(self.tmp, overwrite=True)

    def close(self) -> None:
        self.mdf.close()

