"""Write a :class:`~dctval.io.frames.FrameTable` as a CAN log with python-can's writers.

The writer is chosen by suffix (:data:`WRITERS`). Two of python-can's writers stamp the
wall-clock time into the file, which would make every file different; here both are given the
log's own start instead, so the same frames always give the same bytes:

- ASC: the ``date`` header line is the time of the first frame (local time, as python-can's
  ``Begin Triggerblock`` line and its reader use), not the time of writing.
- MF4: the measurement start of the MDF header is the first frame's time rounded down to the
  whole second, and frame times are stored relative to it.

BLF is deterministic by itself: python-can stamps the file header with the first and last
frame times (when they are POSIX times after 1990) and each object with its offset [ns].
"""

from __future__ import annotations

import os
from collections.abc import Callable
from datetime import UTC, datetime
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.atomic import atomic_path, target_of
from dctval.core.encoding import dumps
from dctval.core.errors import InputError
from dctval.core.progress import Progress
from dctval.io.frames import FrameTable


def _messages(frames: FrameTable, progress: Progress | None = None):
    import can

    ts = frames.timestamp.tolist()
    ids = frames.arbitration_id.tolist()
    ext = frames.is_extended.tolist()
    fd = frames.is_fd.tolist()
    rtr = frames.is_remote.tolist()
    err = frames.is_error.tolist()
    dlc = frames.dlc.tolist()
    ch = frames.channel.tolist()
    data = frames.data
    for i in range(len(frames)):
        n = dlc[i]
        yield can.Message(
            timestamp=ts[i], arbitration_id=ids[i], is_extended_id=ext[i], is_fd=fd[i],
            is_remote_frame=rtr[i], is_error_frame=err[i], dlc=n,
            data=data[i, :n].tobytes() if not rtr[i] else None,
            channel=ch[i] if ch[i] >= 0 else None, check=False,
        )
        if progress is not None and i % 4096 == 4095:
            progress.update(4096)


def _write_blf(frames: FrameTable, path: Path, progress: Progress | None) -> None:
    import can

    with can.BLFWriter(path) as writer:
        for msg in _messages(frames, progress):
            writer.on_message_received(msg)


_DAYS = ("Mon", "Tue", "Wed", "Thu", "Fri", "Sat", "Sun")
_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def asc_date(timestamp: float) -> str:
    """An ASC header date (``Tue Nov 14 22:13:20.007 2023``) in local time.

    English names regardless of locale, and milliseconds written with three digits: python-can
    4.6 writes ``20.7`` for 7 ms, which its own reader (``%f``) reads back as 700 ms.

    Parameters
    ----------
    timestamp
        POSIX time [s]; rounded down to the millisecond.
    """
    dt = datetime.fromtimestamp(np.floor(timestamp * 1000.0) / 1000.0)
    return (f"{_DAYS[dt.weekday()]} {_MONTHS[dt.month - 1]} {dt.day:02d} "
            f"{dt.hour:02d}:{dt.minute:02d}:{dt.second:02d}.{dt.microsecond // 1000:03d} "
            f"{dt.year}")


def _write_asc(frames: FrameTable, path: Path, progress: Progress | None) -> None:
    import can

    # The measurement starts at the first frame's millisecond, which the header can hold
    # exactly; frame times are written relative to it with microsecond resolution.
    start = float(np.floor(frames.timestamp[0] * 1000.0) / 1000.0) if len(frames) else 0.0
    date = asc_date(start)
    writer = can.ASCWriter(path)
    try:
        writer.started = writer.last_timestamp = start
        writer.file.write(f"Begin Triggerblock {date}\n")
        writer.header_written = True
        writer.log_event("Start of measurement", start)
        for msg in _messages(frames, progress):
            writer.on_message_received(msg)
    finally:
        writer.stop()
    text = path.read_text()
    first, rest = text.split("\n", 1)
    if not first.startswith("date "):
        raise RuntimeError(f"unexpected ASC header line {first!r} from python-can")
    path.write_text(f"date {date}\n{rest}")


def _write_mf4(frames: FrameTable, path: Path, progress: Progress | None) -> None:
    import can
    from asammdf.blocks.v4_blocks import FileHistory

    from dctval import __version__

    start = float(np.floor(frames.timestamp[0])) if len(frames) else 0.0
    start_dt = datetime.fromtimestamp(start, tz=UTC)
    writer = can.MF4Writer(path)
    # python-can stamps datetime.now() (and asammdf the time of saving into its file history);
    # use the log's own start instead so the same frames give the same bytes.
    writer._mdf.header.start_time = start_dt
    writer._start_time = writer.last_timestamp = start
    try:
        _mf4_data_frames(writer, frames, start, progress)
        special = frames.is_error | frames.is_remote
        if special.any():  # rare: python-can's own per-frame path
            for msg in _messages(frames.select(special)):
                writer.on_message_received(msg)
        history = FileHistory()
        history.time_stamp = start_dt
        history.comment = (
            "<FHcomment>\n    <TX>created</TX>\n    <tool_id>dctval</tool_id>\n"
            f"    <tool_vendor>dctval</tool_vendor>\n    <tool_version>{__version__}"
            "</tool_version>\n</FHcomment>"
        )
        writer._mdf.file_history.append(history)
        writer._mdf.save(writer.file, compression=writer._compression_level,
                         add_history_block=False)
        writer._mdf.close()
    finally:
        super(can.MF4Writer, writer).stop()


#: Data frames per appended MF4 chunk.
_MF4_CHUNK = 65536


def _mf4_data_frames(writer: Any, frames: FrameTable, start: float,
                     progress: Progress | None) -> None:
    """Append all data frames to the writer's CAN_DataFrame group in chunks.

    The records are exactly those python-can's ``MF4Writer.on_message_received`` builds one
    frame at a time (same dtype, same field values); appending them in chunks is ~50× faster.
    """
    from can.io.mf4 import STD_DTYPE
    from can.util import len2dlc

    len_to_dlc = np.array([len2dlc(n) for n in range(65)], dtype=np.uint8)
    rows = np.flatnonzero(~(frames.is_error | frames.is_remote))
    for lo in range(0, rows.size, _MF4_CHUNK):
        idx = rows[lo:lo + _MF4_CHUNK]
        rec = np.zeros(idx.size, dtype=STD_DTYPE)
        ch = frames.channel[idx]
        rec["CAN_DataFrame.BusChannel"] = np.where(ch >= 0, ch, 0).astype(np.uint8)
        rec["CAN_DataFrame.ID"] = frames.arbitration_id[idx]
        rec["CAN_DataFrame.IDE"] = frames.is_extended[idx]
        dlc = frames.dlc[idx]
        fd = frames.is_fd[idx]
        rec["CAN_DataFrame.DataLength"] = dlc
        rec["CAN_DataFrame.DLC"] = np.where(fd, len_to_dlc[np.minimum(dlc, 64)], dlc)
        rec["CAN_DataFrame.EDL"] = fd
        rec["CAN_DataFrame.DataBytes"] = frames.data[idx]
        ts = frames.timestamp[idx] - start
        writer._mdf.extend(0, [(ts, None), (rec, None)])
        if progress is not None:
            progress.update(idx.size)


def _simple(cls_name: str) -> Callable[[FrameTable, Path, Progress | None], None]:
    def write(frames: FrameTable, path: Path, progress: Progress | None) -> None:
        import can

        writer = getattr(can, cls_name)(path)
        if hasattr(writer, "filepath"):     # TRC names its file in the header: the real name
            writer.filepath = os.path.abspath(target_of(path))
        try:
            for msg in _messages(frames, progress):
                writer.on_message_received(msg)
        finally:
            writer.stop()

    return write


#: File suffix → writer function.
WRITERS: dict[str, Callable[[FrameTable, Path, Progress | None], None]] = {
    ".blf": _write_blf,
    ".asc": _write_asc,
    ".mf4": _write_mf4,
    ".trc": _simple("TRCWriter"),
    ".log": _simple("CanutilsLogWriter"),
    ".csv": _simple("CSVWriter"),
}


def write_log(frames: FrameTable, path: str | PathLike[str], *,
              progress: bool | None = None) -> None:
    """Write ``frames`` to a CAN log whose format follows the suffix of ``path``.

    Parameters
    ----------
    frames
        The frames, sorted by time [s].
    path
        ``.blf``, ``.asc``, ``.mf4``, ``.trc``, ``.log`` (candump) or ``.csv``.
    progress
        Show a progress bar (default: only on a terminal).

    Raises
    ------
    InputError
        The suffix is not one of :data:`WRITERS`.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    writer = WRITERS.get(suffix)
    if writer is None:
        raise InputError(path, f"cannot write {suffix or 'files without a suffix'!r}; "
                         f"supported: {', '.join(WRITERS)}")
    if len(frames) and np.any(np.diff(frames.timestamp) < 0):
        raise ValueError("frames must be sorted by timestamp")
    with Progress(len(frames), label=f"write {path.name}", enabled=progress) as bar:
        with atomic_path(path) as tmp:  # no half-written log left behind, ever
            writer(frames, tmp, bar)


# -- exports of decoded recordings -------------------------------------------------------------
#: Export suffix → what it needs beyond numpy/pandas: (module, extra to install).
EXPORT_FORMATS: dict[str, tuple[str | None, str | None]] = {
    ".csv": (None, None),
    ".parquet": ("pyarrow", "parquet"),
    ".mf4": ("asammdf", "mf4"),
}


#: A start time after this [s since the POSIX epoch, 1980-01-01] is a POSIX time; an earlier one
#: is a logger's own clock (SavvyCAN's µs counter, a relative ASC).
POSIX_AFTER = 315532800.0


def check_export_path(path: str | PathLike[str]) -> Path:
    """Fail now, in one line, if ``path`` cannot be written as an export.

    Checked before any log is read: the suffix, the folder (exists, is a folder, writable),
    the path itself (not a folder) and the library the format needs.

    Raises
    ------
    InputError
        Naming the path and the problem.
    """
    import importlib.util
    import os

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in EXPORT_FORMATS:
        raise InputError(path, f"unsupported output suffix {path.suffix or '(none)'!r}; "
                         "supported: " + ", ".join(EXPORT_FORMATS))
    folder = path.parent
    if not folder.exists():
        raise InputError(path, f"output folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise InputError(path, f"{str(folder)!r} is not a folder")
    if path.is_dir():
        raise InputError(path, "is a folder; give a file name")
    if not os.access(folder, os.W_OK):
        raise InputError(path, f"output folder {str(folder)!r} is not writable")
    module, extra = EXPORT_FORMATS[suffix]
    if module is not None and importlib.util.find_spec(module) is None:
        raise InputError(path, f"{suffix} export needs {module}: pip install "
                         f"'dctval[{extra}]'")
    return path


def export_signals(rec: Any) -> list[Any]:
    """The signals an export writes, each converted and named ``"name [unit]"``.

    A signal that is the source of a mapped quantity is written as that quantity in SI (the
    map's scale, offset and unit applied); any other signal in SI when its unit is a physical
    unit, else raw with the DBC's text (``flag``, ``-``, a value table). A mapped quantity whose
    unit cannot give its dimension is written raw too (the data warnings name it): an export
    never fails on units.
    """
    from dctval.core.channels import QUANTITIES
    from dctval.core.errors import DctvalError

    mapped: dict[str, str] = {}
    for quantity in rec.channel_map.entries:
        if quantity in QUANTITIES:
            source = rec.quantity_source(quantity)
            if source is not None:
                mapped.setdefault(source, quantity)
    out = []
    for sig in rec:
        converted = None
        if sig.name in mapped:
            try:
                converted = rec.quantity(mapped[sig.name])
            except DctvalError:
                converted = None
        if converted is None:
            converted = sig.to_si()
        unit = converted.unit or "1"
        out.append(_replace(converted, name=f"{sig.name} [{unit}]"))
    return out


def _replace(sig: Any, **changes: Any) -> Any:
    import dataclasses

    return dataclasses.replace(sig, **changes)


#: Layouts of a Parquet export without resampling (see :func:`write_recording`).
PARQUET_LAYOUTS = ("groups", "wide")


def check_parquet_layout(layout: str) -> str:
    """``layout`` if it is one of :data:`PARQUET_LAYOUTS`, else :class:`InputError`."""
    if layout not in PARQUET_LAYOUTS:
        raise InputError(None, f"unknown Parquet layout {layout!r}; choose "
                         f"{' or '.join(PARQUET_LAYOUTS)}", "--parquet-layout")
    return layout


def write_recording(rec: Any, path: str | PathLike[str], *, rate: float | None = None,
                    parquet_layout: str = "groups") -> Path:
    """Write a decoded :class:`~dctval.core.recording.Recording` as CSV, Parquet or MF4.

    Time is written in full precision as seconds relative to the recording's start (the first
    frame, ``metadata.start_time``), with that absolute start [s since the POSIX epoch] kept
    alongside: in a ``#`` comment line above the CSV header, in the Parquet schema metadata
    (key ``dctval``), in the MF4 header's start time and comment. Values are written as
    :func:`export_signals` says, one column ``name [unit]`` per signal; every float is written
    so that it reads back to the same float64. The file appears only when complete (written
    beside it, then renamed).

    Layouts: CSV is one wide table (a row per distinct time, an outer join, empty where a signal
    has no sample); Parquet without ``rate`` holds one channel group per message (see
    :mod:`dctval.io.export_layout`; :func:`~dctval.io.export_layout.read_parquet_export` reads
    it back as the wide table), with ``rate`` the wide table; MF4 one channel group per time base.

    Parameters
    ----------
    rec
        The recording.
    path
        ``.csv``, ``.parquet`` or ``.mf4``.
    rate
        Resample onto one uniform time base of this rate [Hz] (CSV and Parquet); ``None``
        keeps every sample time (an outer join, empty where a signal has no sample).
    parquet_layout
        Parquet without ``rate``: ``"groups"`` (one channel group per message, the default)
        or ``"wide"`` (the CSV's flat table, null where a signal has no sample: what any
        Parquet tool reads as a table, 2–4× slower to write for a log of many messages).

    Returns
    -------
    Path
        The written file.
    """

    path = check_export_path(path)
    check_parquet_layout(parquet_layout)
    start = float(rec.metadata.start_time)
    signals = [_replace(s, t=s.t - start) for s in export_signals(rec)]
    clock = "POSIX" if start >= POSIX_AFTER else "logger clock"
    meta = {"start_time": start, "clock": clock,
            "start_time_utc": _utc(start) if clock == "POSIX" else None,
            "time": "seconds relative to start_time", "source_file": rec.metadata.source_file,
            "sha256": rec.metadata.sha256}
    with atomic_path(path) as tmp:
        suffix = path.suffix.lower()
        if suffix == ".mf4":
            _export_mf4(signals, tmp, start, meta)
        elif suffix == ".parquet" and rate is None and parquet_layout == "groups":
            _export_parquet_groups(signals, tmp, meta)
        else:
            frame = _frame(signals, rate)
            if suffix == ".csv":
                with open(tmp, "w", encoding="utf-8", newline="") as fh:
                    fh.write(csv_comment(meta))
                    fh.write(csv_header([str(c) for c in frame.columns]))
                    times = frame.index.to_numpy(np.float64)
                    columns = [frame[c].to_numpy(np.float64) for c in frame.columns]
                    for lo in range(0, times.size, _CSV_ROWS):
                        fh.write(csv_rows(times[lo:lo + _CSV_ROWS],
                                          [c[lo:lo + _CSV_ROWS] for c in columns]))
            else:
                _export_parquet(frame, tmp, meta)
    return path


def csv_comment(meta: dict) -> str:
    """The ``#`` line above a CSV export's header: the absolute start and the source."""
    when = (f"s POSIX ({meta['start_time_utc']})" if meta["clock"] == "POSIX"
            else "s of the logger's clock")
    return (f"# dctval export: time [s] relative to start_time = {meta['start_time']!r} "
            f"{when}; source {meta['source_file']}\n")


def csv_header(names: list[str]) -> str:
    """The CSV header line (``time [s]`` and the column names, quoted where needed)."""
    import csv
    import io

    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerow(["time [s]", *names])
    return text.getvalue()


def csv_rows(times: np.ndarray, columns: list[np.ndarray]) -> str:
    """Rows of a wide CSV export: the time, then each column's value, empty where NaN.

    The text pandas' ``to_csv`` writes for float64 columns (shortest round-trip ``repr``,
    ``na_rep=""``), ~20× faster: the rows are formatted per pattern of filled columns (in a
    decoded log a row is filled in one message's columns, so there are few patterns) with one
    ``%`` template, and each float is formatted once.
    """
    n = times.size
    if n == 0:
        return ""
    m = len(columns)
    valid = np.empty((n, m), bool)
    for j, col in enumerate(columns):
        np.logical_not(np.isnan(col), out=valid[:, j])
    packed = np.packbits(valid, axis=1)
    keys = np.ascontiguousarray(packed).view(np.dtype((np.void, packed.shape[1]))).ravel()
    patterns, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    out = np.empty(n, object)
    order = np.argsort(inverse, kind="stable")
    bounds = np.searchsorted(inverse[order], np.arange(patterns.size + 1))
    for p in range(patterns.size):
        rows = order[bounds[p]:bounds[p + 1]]
        filled = set(np.flatnonzero(valid[first[p]]).tolist())
        template = "%s" + "".join(",%s" if j in filled else "," for j in range(m)) + "\n"
        fields = [_reprs(times[rows])] + [_reprs(columns[j][rows]) for j in sorted(filled)]
        out[rows] = [template % row for row in zip(*fields)]
    return "".join(out.tolist())


def _reprs(values: np.ndarray) -> list[str]:
    """``repr`` of each float, each distinct value formatted once (decoded signals repeat a few
    raw steps; a shortest round-trip repr costs ~1 µs)."""
    if values.size < 64:
        return [repr(v) for v in values.tolist()]
    # distinct bit patterns: -0.0 and 0.0 are written differently
    bits, inverse = np.unique(np.ascontiguousarray(values, np.float64).view(np.int64),
                              return_inverse=True)
    if bits.size * 2 > values.size:
        return [repr(v) for v in values.tolist()]
    texts = np.array([repr(v) for v in bits.view(np.float64).tolist()], dtype=object)
    return texts[inverse.ravel()].tolist()


def _utc(start: float) -> str:
    return datetime.fromtimestamp(start, tz=UTC).isoformat(timespec="microseconds")


def _frame(signals: list[Any], rate: float | None) -> Any:
    import pandas as pd

    from dctval.core.recording import Recording

    names = [s.name for s in signals]
    if rate is not None:
        return Recording(signals).to_dataframe(rate=rate, names=names)
    series = []
    for s in signals:
        t, idx = np.unique(s.t, return_index=True)
        series.append(pd.Series(np.asarray(s.values, np.float64)[idx], index=t, name=s.name))
    frame = pd.concat(series, axis=1).sort_index() if series else pd.DataFrame()
    frame.index.name = "time [s]"
    return frame


def _export_parquet(frame: Any, path: Path, meta: dict) -> None:

    import pyarrow as pa
    import pyarrow.parquet as pq

    from dctval.io.export_layout import parquet_options

    table = pa.Table.from_pandas(frame.reset_index(), preserve_index=False)
    schema_meta = dict(table.schema.metadata or {})
    schema_meta[b"dctval"] = dumps(meta, indent=None).encode()
    pq.write_table(table.replace_schema_metadata(schema_meta), path,
                   **parquet_options(table.schema))


def _export_parquet_groups(signals: list[Any], path: Path, meta: dict) -> None:
    """The channel-group layout of :mod:`dctval.io.export_layout`, one row per group."""
    import pyarrow.parquet as pq

    from dctval.io.export_layout import group_table, groups_of, parquet_options, parquet_schema

    schema = parquet_schema([s.name for s in signals],
                            {b"dctval": dumps(meta, indent=None).encode()})
    pq.write_table(group_table(groups_of(signals), schema), path, **parquet_options(schema))


#: Rows of a CSV export formatted at a time (bounds the text held in memory).
_CSV_ROWS = 65536

def _export_mf4(signals: list[Any], path: Path, start: float, meta: dict) -> None:

    from asammdf import MDF
    from asammdf import Signal as MdfSignal

    mdf = MDF(version="4.10")
    mdf.header.start_time = datetime.fromtimestamp(start, tz=UTC)
    mdf.header.comment = ("<HDcomment><TX>dctval export: " + dumps(meta, indent=None)
                          .replace("&", "&amp;").replace("<", "&lt;") + "</TX></HDcomment>")
    groups: dict[bytes, list[Any]] = {}
    for s in signals:
        name, _, unit = s.name.rpartition(" [")
        groups.setdefault(s.t.tobytes(), []).append(MdfSignal(
            samples=np.asarray(s.values, dtype=np.float64), timestamps=s.t, name=name,
            unit=unit[:-1]))
    for sigs in groups.values():
        mdf.append(sigs)
    mdf.save(path, overwrite=True)
    mdf.close()
