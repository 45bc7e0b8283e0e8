"""The generic path: any python-can reader streamed into :class:`FrameTable` chunks.

``can.Message`` objects are turned into columns as they arrive and dropped; only chunks of
numpy arrays (:data:`CHUNK_FRAMES` rows each) are kept, so a multi-GB log is never held as
Python objects. Used for ``.trc``, ``.csv``, ``.db`` and ``.mf4`` (and by the ASC and candump
readers in :mod:`dctval.io.text_formats` for the rows they parse).
"""

from __future__ import annotations

import contextlib
import gc
import gzip
import logging
import math
import os
import sqlite3
import struct
import sys
import zlib
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import can
import numpy as np
from can.util import channel2int

from dctval.core.errors import InputError
from dctval.core.progress import Progress
from dctval.io.frames import MAX_DATA, FrameTable, ReadReport

#: Rows per chunk of the generic path.
CHUNK_FRAMES = 1 << 16

#: The array columns of a FrameTable.
COLUMNS = ("timestamp", "channel", "arbitration_id", "is_extended", "is_fd", "is_remote",
           "is_error", "dlc", "data")

#: Errors python-can readers raise on content they cannot parse (never OSError: a missing
#: or unreadable file is reported as such before parsing starts).
PARSE_ERRORS: tuple[type[BaseException], ...] = (
    ValueError, IndexError, KeyError, struct.error, zlib.error, EOFError, sqlite3.DatabaseError,
    gzip.BadGzipFile,
)


def parse_errors(fmt: str) -> tuple[type[BaseException], ...]:
    """The errors that mean "this file is damaged" for the library behind ``fmt``.

    :data:`PARSE_ERRORS` for python-can's own readers. For MF4, every ``Exception``:
    asammdf raises whatever its parser meets on a damaged file (``MdfException``, isal's
    ``IsalError`` and zlib errors from compressed blocks, ``OverflowError``, ``TypeError``,
    ``AttributeError``, ``MemoryError`` for an absurd block size …), and none of them is a
    bug of ours: each becomes an :class:`InputError` naming the file.
    """
    if fmt == "mf4":
        return (Exception,)
    return PARSE_ERRORS


class _LibraryNoise(logging.Handler):
    """Counts what a library logs at WARNING or above while it reads a file."""

    def __init__(self, report: ReadReport) -> None:
        super().__init__(logging.WARNING)
        self.report = report

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = record.getMessage().strip().splitlines()[0][:160]
        except Exception:  # a message that cannot be formatted is still a warning
            text = str(record.msg)[:160]
        self.report.problem(record.name, text, "library_warnings")


@contextlib.contextmanager
def quiet_library(report: ReadReport, logger: str = "asammdf") -> Iterator[None]:
    """Turn a library's warnings into counts and swallow its ``__del__`` tracebacks.

    asammdf logs damaged blocks (its logger's level: errors) with tracebacks on its own
    stderr handler and, when opening a file fails half-way, prints a traceback from
    ``MDF4.__del__``: while reading, the logged records are counted as ``library_warnings``
    (a data warning: part of the file was not read) instead of printed, and the destructor
    noise is dropped.
    """
    log = logging.getLogger(logger)
    handler = _LibraryNoise(report)
    propagate = log.propagate
    own = list(log.handlers)
    for h in own:
        log.removeHandler(h)
    log.addHandler(handler)
    log.propagate = False
    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        yield
    except BaseException:
        gc.collect(1)  # run the destructors of half-built (young) objects while quiet
        raise
    finally:
        sys.unraisablehook = hook
        log.removeHandler(handler)
        for h in own:
            log.addHandler(h)
        log.propagate = propagate


class FrameBuilder:
    """Collects frames one at a time into column chunks.

    Parameters
    ----------
    report
        The report the finished table carries.
    chunk
        Rows per chunk.
    """

    def __init__(self, report: ReadReport, chunk: int = CHUNK_FRAMES) -> None:
        self.report = report
        self.chunk = chunk
        self.tables: list[FrameTable] = []
        self._channel_names: dict[str, int] = {}
        self._channel_cache: dict[str, int | None] = {}
        self._new_chunk()

    def _new_chunk(self) -> None:
        self._ts: list[float] = []
        self._ch: list[int] = []
        self._id: list[int] = []
        self._flags: list[int] = []
        self._dlc: list[int] = []
        self._data = bytearray(self.chunk * MAX_DATA)

    def __len__(self) -> int:
        return sum(len(t) for t in self.tables) + len(self._ts)

    def channel_number(self, channel: Any) -> int | None:
        """The int32 channel of a python-can channel (int, ``"can1"`` …, or ``None`` → -1);
        ``None`` when it does not fit int32. Names are looked up once each."""
        if channel is None:
            return -1
        if isinstance(channel, int):
            return channel if -1 <= channel < 1 << 31 else None
        name = str(channel)
        if name in self._channel_cache:
            return self._channel_cache[name]
        number = channel2int(channel)
        if number is None:
            number = self._channel_names[name] = len(self._channel_names)
            self.report.problem("channel", f"channel name {name!r} numbered {number}",
                                "channel_names")
        elif not -1 <= number < 1 << 31:
            number = None
        self._channel_cache[name] = number
        return number

    def _reject(self, position: str | None, message: str, count_as: str) -> bool:
        self.report.problem(position or f"frame {len(self)}", message, count_as)
        return False

    def add(self, msg: can.Message, position: str | None = None) -> bool:
        """Append one message's fields; true when that completed a chunk.

        A frame is dropped (and counted, with ``position``) when its time is NaN or infinite
        (``bad_timestamps``), or its id (29 bits), channel (int32) or DLC (0…255) is out of
        range (``bad_fields``): one damaged line never aborts the whole file.
        """
        ts = msg.timestamp
        if not (isinstance(ts, (int, float)) and math.isfinite(ts)):
            return self._reject(position, f"time {ts!r} is not a finite number: frame dropped",
                                "bad_timestamps")
        if not 0 <= msg.arbitration_id < 1 << 29:
            return self._reject(position, f"id 0x{msg.arbitration_id:X} does not fit 29 bits: "
                                "frame dropped", "bad_fields")
        dlc = msg.dlc
        if not 0 <= dlc <= 255:
            return self._reject(position, f"DLC {dlc} out of range: frame dropped",
                                "bad_fields")
        channel = self.channel_number(msg.channel)
        if channel is None:
            return self._reject(position, f"channel {msg.channel!r} out of range: frame "
                                "dropped", "bad_fields")
        i = len(self._ts)
        self._ts.append(float(ts))
        self._ch.append(channel)
        self._id.append(msg.arbitration_id)
        self._flags.append(bool(msg.is_extended_id) | (bool(msg.is_fd) << 1)
                           | (bool(msg.is_remote_frame) << 2) | (bool(msg.is_error_frame) << 3))
        payload = msg.data or b""
        n = len(payload)
        if n > MAX_DATA or dlc > MAX_DATA:
            self.report.count("payload_over_64")
            n = min(n, MAX_DATA)
        if not msg.is_fd and dlc > 8 and n <= 8:
            # a classic frame carries at most 8 bytes (formats without an FD flag, like CSV,
            # keep longer payloads: those are kept whole)
            self.report.count("classic_dlc_over_8")
            dlc = 8
        self._dlc.append(min(dlc, MAX_DATA))
        self._data[i * MAX_DATA: i * MAX_DATA + n] = payload[:n]
        if i + 1 == self.chunk:
            self._flush()
            return True
        return False

    def add_all(self, messages: Iterable[can.Message]) -> None:
        """Append every message of ``messages``."""
        for msg in messages:
            self.add(msg)

    def _flush(self) -> None:
        n = len(self._ts)
        if not n:
            return
        flags = np.array(self._flags, np.uint8)
        self.tables.append(FrameTable(
            timestamp=np.array(self._ts, np.float64),
            channel=np.array(self._ch, np.int32),
            arbitration_id=np.array(self._id, np.uint32),
            is_extended=(flags & 1) != 0,
            is_fd=(flags & 2) != 0,
            is_remote=(flags & 4) != 0,
            is_error=(flags & 8) != 0,
            dlc=np.array(self._dlc, np.uint8),
            data=np.frombuffer(self._data, np.uint8, n * MAX_DATA).reshape(n, MAX_DATA).copy(),
            report=self.report,
        ))
        self._new_chunk()

    def table(self) -> FrameTable:
        """All frames collected so far as one table.

        The chunks are copied into one preallocated table and released one by one, so the
        peak is about the final table plus one chunk.
        """
        self._flush()
        if len(self.tables) == 1:
            return self.tables[0]
        table = FrameTable.empty(sum(len(t) for t in self.tables), self.report)
        row = 0
        chunks, self.tables = self.tables[::-1], []
        while chunks:
            chunk = chunks.pop()
            n = len(chunk)
            for name in COLUMNS:
                getattr(table, name)[row:row + n] = getattr(chunk, name)
            row += n
            del chunk
        self.tables = [table]
        return table

    def finish(self) -> FrameTable:
        """:meth:`table`, with ``frames`` and ``error_frames`` counted in the report."""
        table = self.table()
        self.report.count("frames", len(table))
        self.report.count("error_frames", int(np.count_nonzero(table.is_error)))
        return table


def _file_position(reader: Any) -> int | None:
    """Bytes of the underlying file consumed so far, where the reader's file can tell."""
    f = getattr(reader, "file", None)
    for candidate in (getattr(f, "buffer", None), f):
        tell = getattr(candidate, "tell", None)
        if tell is None:
            continue
        try:
            return int(tell())
        except (OSError, ValueError):
            continue
    return None


def read_with_logreader(path: str | os.PathLike[str], fmt: str, *,
                        progress: bool | None = None) -> FrameTable:
    """Read any format python-can's ``can.LogReader`` knows, in chunks.

    Parameters
    ----------
    path
        The log file.
    fmt
        Format name for the report (``"trc"``, ``"csv"``, ``"db"``, ``"mf4"``).
    progress
        Show a progress bar (default: only when stderr is a terminal).

    Raises
    ------
    InputError
        The file cannot be parsed before its first frame.
    """
    path = Path(path)
    report = ReadReport(path=str(path), format=fmt)
    with quiet_library(report) if fmt == "mf4" else contextlib.nullcontext():
        return _read_generic(path, fmt, report, progress)


def _read_generic(path: Path, fmt: str, report: ReadReport,
                  progress: bool | None) -> FrameTable:
    builder = FrameBuilder(report)
    bar = Progress(path.stat().st_size, f"read {fmt}", enabled=progress)
    errors = parse_errors(fmt)
    failure = ""
    try:
        reader = can.LogReader(path)
    except NotImplementedError as exc:  # MF4Reader without asammdf
        raise InputError(path, f"cannot read {fmt}: {exc} (pip install 'dctval[mf4]')") from None
    except errors as exc:
        failure = _one_line(exc)
    if failure:  # raised here, so that no traceback keeps the half-built reader alive
        raise InputError(path, f"not a valid {fmt} file: {failure}")
    last = 0
    try:
        for msg in reader:
            if builder.add(msg):  # a chunk was completed
                pos = _file_position(reader)
                if pos is not None:
                    bar.update(pos - last)
                    last = pos
    except errors as exc:
        failure = _one_line(exc)
    finally:
        with contextlib.suppress(*errors):
            reader.stop()
        bar.update(max(0.0, bar.total - bar.done))
        bar.close()
    del reader
    if failure:
        n = len(builder)
        if n == 0 and not report.counts:
            raise InputError(path, f"not a valid {fmt} file: {failure}", "frame 0")
        report.problem(f"frame {n}", f"reading stopped: {failure}", "parse_errors")
    table = builder.finish()
    if len(table) == 0:
        raise nothing_read(path, report)
    return table


def _one_line(exc: BaseException) -> str:
    """An exception as one line: its type when the message is empty, the first line else."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__


def nothing_read(path: str | os.PathLike[str], report: ReadReport) -> InputError:
    """The error for a log without a single frame, naming the first problem found."""
    if not report.problems:
        return InputError(path, "no CAN frames in file")
    position, first = report.problems[0]
    return InputError(path, f"no CAN frames in file: {first}", position)
