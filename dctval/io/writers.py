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
