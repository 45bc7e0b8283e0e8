"""SavvyCAN's GVRET CSV: the export of many low-cost CAN loggers.

::

    Time Stamp,ID,Extended,Dir,Bus,LEN,D1,D2,D3,D4,D5,D6,D7,D8
    166064000,0000021A,false,Rx,0,8,FE,36,12,FE,69,05,07,AD,
    166064120,18FF5001,true,Rx,1,3,01,02,03,

Time in microseconds from an arbitrary origin, ids as hexadecimal (usually 8 digits),
``true``/``false`` for the extended flag, ``Rx``/``Tx``, the bus number (SavvyCAN counts from 0),
the data length and the data bytes in hexadecimal, with a trailing comma on every line. Several
buses share one file.

The format is recognised by its header line, whatever the file's suffix
(:func:`is_gvret_header`). A line that is not a frame is counted (``garbage_lines``, with its
line number) and reading goes on; blank lines are counted as ``blank_lines``, lines with more
data bytes than their LEN as ``bytes_past_len`` (the frame keeps LEN bytes). Frames the logger
sent itself (``Tx``) are kept and counted as ``tx_frames``.
"""

from __future__ import annotations

import gzip
import os
import re
import zlib
from pathlib import Path
from typing import TextIO

import numpy as np

from dctval.core.errors import InputError
from dctval.core.progress import Progress
from dctval.io.frames import MAX_DATA, FrameTable, ReadReport

#: The first six columns of a GVRET header, lower case.
HEADER = ("time stamp", "id", "extended", "dir", "bus", "len")

#: The header line as SavvyCAN writes it.
HEADER_LINE = "Time Stamp,ID,Extended,Dir,Bus,LEN,D1,D2,D3,D4,D5,D6,D7,D8"

_BOOL = {"true": True, "false": False, "1": True, "0": False}
_GZIP_ERRORS = (EOFError, zlib.error, gzip.BadGzipFile, OSError)


#: A well-formed line as SavvyCAN writes it (two-digit bytes, each with its comma): parsed
#: with one match; any other line goes through :func:`_parse`, which also says what is wrong.
_FAST_LINE = re.compile(r"(\d+),([0-9A-Fa-f]{1,8}),(true|false),([RT]x),(\d+),(\d{1,2}),"
                        r"((?:[0-9A-Fa-f]{2},)*)\r?\n?")


def _parse_fast(line: str) -> tuple[float, int, bool, bool, int, bytes, bool] | None:
    """:func:`_parse` of a line :data:`_FAST_LINE` matches exactly, else ``None``."""
    match = _FAST_LINE.fullmatch(line)
    if match is None:
        return None
    stamp, ident, ext, direction, bus, length, data = match.groups()
    extended = ext == "true"
    frame_id = int(ident, 16)
    n = int(length)
    payload = bytes.fromhex(data.replace(",", ""))
    if n > MAX_DATA or len(payload) < n or frame_id > (0x1FFFFFFF if extended else 0x7FF):
        return None                                   # let _parse name the problem
    return (int(stamp) * 1e-6, frame_id, extended, direction == "Tx", int(bus), payload[:n],
            len(payload) > n)


def _fields(line: str) -> list[str]:
    return [f.strip() for f in line.strip().lstrip("\ufeff").split(",")]


def is_gvret_header(line: str) -> bool:
    """Whether ``line`` is a GVRET CSV header (``Time Stamp,ID,Extended,Dir,Bus,LEN,D1…``)."""
    fields = [f.lower() for f in _fields(line)]
    while fields and not fields[-1]:
        fields.pop()
    data = fields[len(HEADER):]
    return (tuple(fields[:len(HEADER)]) == HEADER and bool(data)
            and all(f.startswith("d") and f[1:].isdigit() for f in data))


def _open_text(path: Path) -> TextIO:
    if path.suffix.lower() == ".gz":
        return gzip.open(path, "rt", encoding="utf-8", errors="replace", newline="")
    return open(path, encoding="utf-8", errors="replace", newline="")


def first_line(path: str | os.PathLike[str], limit: int = 4096) -> str:
    """The first line of a (possibly gzipped) text file, at most ``limit`` characters;
    ``""`` when the file is not readable as text."""
    path = Path(path)
    try:
        with _open_text(path) as f:
            return f.readline(limit).rstrip("\r\n")
    except (*_GZIP_ERRORS, UnicodeError):
        return ""


def _bad(report: ReadReport, lineno: int, line: str, why: str) -> None:
    text = line.strip()
    shown = text if len(text) <= 60 else text[:57] + "..."
    report.problem(f"line {lineno}", f"unparsable line ({why}): {shown!r}", "garbage_lines")


def _parse(fields: list[str]) -> tuple[float, int, bool, bool, int, bytes, bool] | str:
    """One data line's (time [s], id, extended, tx, bus, data, bytes past LEN ignored), or why
    it is not a frame."""
    while fields and not fields[-1]:
        fields.pop()                                  # the trailing comma
    if len(fields) < len(HEADER):
        return f"{len(fields)} fields, at least {len(HEADER)} needed"
    stamp, ident, ext, direction, bus, length = fields[:len(HEADER)]
    try:
        micros = int(stamp)
    except ValueError:
        return f"time stamp {stamp!r} is not a whole number of microseconds"
    if micros < 0:
        return f"negative time stamp {stamp}"
    extended = _BOOL.get(ext.lower())
    if extended is None:
        return f"extended flag {ext!r} is not true/false"
    try:
        frame_id = int(ident, 16)
    except ValueError:
        return f"id {ident!r} is not hexadecimal"
    if frame_id < 0 or frame_id > (0x1FFFFFFF if extended else 0x7FF):
        return f"id {ident} out of range for {'an extended' if extended else 'a standard'} id"
    if direction.lower() not in ("rx", "tx"):
        return f"direction {direction!r} is not Rx/Tx"
    if not bus.isdigit():
        return f"bus {bus!r} is not a number"
    if not length.isdigit() or int(length) > MAX_DATA:
        return f"length {length!r} is not 0…{MAX_DATA}"
    n = int(length)
    data = fields[len(HEADER):]
    if len(data) < n:
        return f"{len(data)} data bytes, LEN says {n}"
    try:
        payload = bytes(int(b, 16) for b in data[:n])
    except ValueError:
        return "a data byte is not hexadecimal"
    if any(len(b) > 2 or not b for b in data[:n]) or any(v > 255 for v in payload):
        return "a data byte is not one hexadecimal byte"
    extra = any(data[n:])
    return micros * 1e-6, frame_id, extended, direction.lower() == "tx", int(bus), payload, extra


def read_gvret(path: str | os.PathLike[str], *, progress: bool | None = None) -> FrameTable:
    """Read a SavvyCAN GVRET CSV log.

    Parameters
    ----------
    path
        The file (any suffix, ``.gz`` read through).
    progress
        Show a progress bar (default: only when stderr is a terminal).

    Returns
    -------
    FrameTable
        ``timestamp`` [s] = time stamp [µs] · 1e-6 (the logger's origin, not POSIX time);
        ``channel`` = the bus number; every line that is no frame counted in ``report``.

    Raises
    ------
    InputError
        The first line is not a GVRET header, or no line is a frame (the first bad line named).
    """
    path = Path(path)
    report = ReadReport(path=str(path), format="gvret")
    ts: list[float] = []
    ids: list[int] = []
    ext: list[bool] = []
    buses: list[int] = []
    payloads: list[bytes] = []
    tx = 0
    bar = Progress(path.stat().st_size, "read gvret", enabled=progress)
    lineno = 0
    chars = 0
    try:
        with _open_text(path) as f:
            header = f.readline()
            lineno = 1
            if not is_gvret_header(header):
                raise InputError(path, f"not a GVRET CSV header: {header.strip()[:80]!r}",
                                 "line 1")
            for lineno, line in enumerate(f, start=2):
                chars += len(line)
                if not line.strip():
                    report.count("blank_lines")
                    continue
                parsed = _parse_fast(line) or _parse(_fields(line))
                if isinstance(parsed, str):
                    _bad(report, lineno, line, parsed)
                    continue
                t, frame_id, extended, is_tx, bus, payload, extra = parsed
                if extra:
                    report.problem(f"line {lineno}", "data bytes past LEN ignored",
                                   "bytes_past_len")
                ts.append(t)
                ids.append(frame_id)
                ext.append(extended)
                buses.append(bus)
                payloads.append(payload)
                tx += is_tx
                if lineno % 65536 == 0:
                    bar.update(max(0.0, min(chars, bar.total) - bar.done))
    except _GZIP_ERRORS as exc:
        report.problem(f"line {lineno + 1}", f"compressed stream broken: {exc}", "gzip_errors")
    finally:
        bar.update(max(0.0, bar.total - bar.done))
        bar.close()
    report.count("tx_frames", tx)
    if not ts:
        garbage = report.counts.get("garbage_lines", 0)
        first = report.problems[0] if report.problems else ("line 2", "")
        detail = (f": {garbage} unparsable line(s), the first: {first[1]}" if garbage
                  else f": {first[1]}" if first[1] else " (only the header)")
        raise InputError(path, "no CAN frames in file" + detail, first[0])
    n = len(ts)
    table = FrameTable.empty(n, report)
    table.timestamp[:] = ts
    table.arbitration_id[:] = ids
    table.is_extended[:] = ext
    table.channel[:] = buses
    lengths = np.fromiter((len(p) for p in payloads), np.int64, n)
    table.dlc[:] = lengths
    table.is_fd[:] = lengths > 8
    flat = np.frombuffer(b"".join(payloads), np.uint8)
    rows = np.repeat(np.arange(n), lengths)
    cols = np.arange(flat.size) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    table.data[rows, cols] = flat
    report.count("frames", n)
    return table
