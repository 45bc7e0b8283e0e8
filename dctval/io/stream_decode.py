"""Decode a long log chunk by chunk straight into a CSV, Parquet or MF4 export.

:func:`decode_to_file` is :func:`dctval.io.decode.decode` followed by
:func:`dctval.io.writers.write_recording` in bounded memory: each chunk of
:func:`dctval.io.stream.frame_chunks` is decoded with the same vectorised decoder and
converted with the same :func:`~dctval.io.writers.export_signals`; its rows are appended to
the output (Parquet: one row group per chunk, a row per channel group of the chunk, the layout of
:mod:`dctval.io.export_layout`; CSV: the wide table). The result has the same columns, names, units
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
from dctval.io.stream import frame_chunks
from dctval.io.stream_sinks import Key, Mf4Sink, ParquetSpool
from dctval.io.writers import (
    POSIX_AFTER,
    _utc,
    check_export_path,
    check_parquet_layout,
    export_signals,
)

__all__ = ["CSV_CHUNK_FRAMES", "EXPORT_CHUNK_FRAMES", "SignalStats", "StreamResult",
           "decode_to_file"]

#: Frames per chunk of a Parquet or MF4 export: ~25 MB of frame columns, as much again for the
#: decoded values; a quarter of it makes the per-chunk work (plans, conversions, one row group)
#: cost ~20 % more time (2.4 vs 1.9 M frames/s in ``benchmarks/bench_stream.py``).
EXPORT_CHUNK_FRAMES = 1 << 18

#: Frames per chunk of a CSV export: its wide table takes 8 B per row and signal (~20 MB for
#: 80 signals), spooled through Parquet before the text is written.
CSV_CHUNK_FRAMES = 1 << 15

#: Samples of each signal kept for the summary's unit and quantity checks.
SKETCH_SAMPLES = 1024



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
                                                        "truncated_signals": 0,
                                                        "lengths": {}})
            for k in ("frames", "short", "long", "truncated_signals"):
                entry[k] += m.get(k, 0)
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
                   chunk_frames: int | None = None,
                   progress: bool | None = None,
                   parquet_layout: str = "groups") -> StreamResult:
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
        Frames per chunk; memory grows with it. Default: :data:`EXPORT_CHUNK_FRAMES` for
        Parquet and MF4, :data:`CSV_CHUNK_FRAMES` for CSV (whose wide table takes 8 B per row
        and signal).
    progress
        Progress bar on a terminal.
    parquet_layout
        ``"groups"`` (default): one channel group per message (:mod:`dctval.io.export_layout`);
        ``"wide"``: the flat table of the CSV export (a row per distinct time, null where a
        signal has no sample), readable by any Parquet tool as it is, 2–4× slower to write.

    Raises
    ------
    InputError
        Unreadable log, a bad output path, or a DBC that matches none of the log's ids.
    """
    from dctval.io.decode import load_dbc

    output = check_export_path(output)
    check_parquet_layout(parquet_layout)
    if isinstance(dbc, (str, PathLike, list, tuple)):
        dbc = load_dbc(dbc)
    if isinstance(dbc, Mapping):
        raise InputError(None, "streamed decoding takes one DBC (for --bus-dbc decode in "
                         "memory)")
    log_path = Path(log_path)
    hasher = _hash_in_background(log_path)
    suffix = output.suffix.lower()
    if chunk_frames is None:
        chunk_frames = CSV_CHUNK_FRAMES if suffix == ".csv" else EXPORT_CHUNK_FRAMES
    totals = _Totals()
    columns: dict[Key, _Column] = {}
    stats: dict[Key, SignalStats] = {}
    sketch: dict[Key, Signal] = {}
    start: float | None = None
    meta: dict | None = None
    chunks = 0
    report = None
    channel_no: int | None = None
    plans: dict = {}  # the messages' decoding plans, built once for all chunks
    sink: ParquetSpool | Mf4Sink
    with atomic_path(output) as tmp:
        sink = (Mf4Sink(tmp) if suffix == ".mf4"
                else ParquetSpool(tmp, grouped=suffix == ".parquet"
                                  and parquet_layout == "groups"))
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
                              progress=False, hasher=(None, {}), require_match=False,
                              plans=plans)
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
