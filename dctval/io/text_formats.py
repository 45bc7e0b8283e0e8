"""Line-oriented logs: Vector ASC (``.asc``), SocketCAN candump (``.log``), PEAK TRC (``.trc``).

All are parsed line by line with python-can's own parsing code, but unlike python-can a line
that cannot be parsed does not stop (candump) or vanish (ASC, TRC): it is counted as
``garbage_lines`` with its line number and reading goes on. A line whose fields parse but do
not fit (a NaN or infinite time, an id beyond 29 bits, a channel beyond int32, a DLC beyond
255) is dropped and counted too (``bad_timestamps``, ``bad_fields``), never an error for the
whole file.

ASC specifics
-------------
* Timestamps are **absolute**: the ``Begin Triggerblock <date>`` line, or else the header's
  ``date`` line, plus the line's time since the start of measurement. The date is the logging
  PC's local time and is read as local time of this machine, the same way python-can's
  ``ASCReader(relative_timestamp=False)`` and ``ASCWriter`` treat it. Without a date line the
  timestamps stay relative (counted as ``no_start_date``).
* ``base hex|dec`` and ``timestamps absolute|relative`` header settings are honoured
  (``relative``: each line holds the time since the previous event).
* Lines with a negative time are kept and counted (python-can drops them, issue #1595).
* Event lines that are not CAN frames (statistics, chip status, J1939 …) are counted as
  ``events_skipped``; the ``Start of measurement`` marker is not an event and is not counted.
* A file that ends inside a trigger block (``Begin Triggerblock`` without its
  ``End TriggerBlock``) was most likely cut off at a line boundary: counted as
  ``unterminated_block`` (a data warning) with the last line's number.
* A frame line with fewer or more data bytes than its DLC says is a damaged line
  (``garbage_lines``), as in TRC; a candump file's last line without its line break is
  ``unterminated_line`` (candump lines carry no DLC to check).

TRC specifics
-------------
* The header (``;$FILEVERSION``, ``;$STARTTIME``, ``;$COLUMNS``) is read by python-can's
  ``TRCReader``; each later line is parsed with its column parser.
* Lines of the non-frame record types PEAK writes (status ``ST``, error counter ``EC``,
  error frame ``ER``, event ``EV``, v1 ``Warng`` / ``Error``, the v1.0 bus-info id
  ``FFFFFFFF``) are counted as ``events_skipped``; any other unparsable line is a
  ``garbage_lines`` loss with its line number (python-can drops those without a count).
"""

from __future__ import annotations

import gzip
import io
import os
import re
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TextIO

from can.io.asc import ASCReader
from can.io.canutils import CanutilsLogReader
from can.io.trc import TRCFileVersion, TRCReader

from dctval.core.errors import InputError
from dctval.core.progress import Progress
from dctval.io.frames import FrameTable, ReadReport
from dctval.io.logreader import FrameBuilder, nothing_read

_DATE = re.compile(r"date\s+\w+\s+(?P<date>.+)", re.IGNORECASE)
_BASE = re.compile(r"base\s+(?P<base>hex|dec)(?:\s+timestamps\s+(?P<ts>absolute|relative))?",
                   re.IGNORECASE)
_TRIGGER = re.compile(r"begin\s+triggerblock(?:\s+\w+\s+(?P<date>.+))?", re.IGNORECASE)
_EVENT = re.compile(r"(?P<ts>-?\d+(?:\.\d*)?)\s+(?P<rest>.*)")
_CAN_LINE = re.compile(r"(\d+\s+(\w+\s+(Tx|Rx)|ErrorFrame)|CANFD\s)", re.ASCII | re.IGNORECASE)
#: An ASC event line that is meant to be a CAN frame: a direction word, a channel number
#: followed by anything but a known channel event, or a hex number first (an id or data).
#: Other buses' lines (``Li``, ``Fr``, ``ETH`` …), ``CAN 1 Status:``, ``SV:`` stay events.
_FRAME_LIKE = re.compile(r"((Rx|Tx)(\s|$)|\d|[0-9A-F]+x?(\s|$))", re.ASCII | re.IGNORECASE)
#: … or, anywhere, a hex id followed by a direction (``!  6EB  Rx``), unless the line is
#: another bus's (LIN ``Li``, FlexRay ``Fr``, Ethernet ``ETH``).
_ID_AND_DIRECTION = re.compile(r"\s[0-9A-F]+x?\s+(Rx|Tx)(\s|$)", re.ASCII | re.IGNORECASE)
_OTHER_BUS = re.compile(r"(Li|Fr|FR|ETH|Eth|MOST|LIN)\s", re.ASCII)
_CHANNEL_EVENT = re.compile(r"\d+\s+(statistic:|j1939tp|overload|errorframe|error\b|"
                            r"busstatistic|chip|sv:|ev:)", re.ASCII | re.IGNORECASE)
_HEADER_WORDS = ("internal events logged", "no internal events logged", "end triggerblock")


def _open_text(path: Path) -> TextIO:
    if path.suffix.lower() == ".gz":
        return gzip.open(path, "rt", encoding="utf-8", errors="replace")
    return open(path, encoding="utf-8", errors="replace")


#: Errors of a broken gzip stream (truncated or corrupt ``.asc.gz`` / ``.log.gz``).
GZIP_ERRORS = (EOFError, zlib.error, gzip.BadGzipFile)


class _CountingLines:
    """A line iterator over a text file that knows the current line number and byte count.

    A broken gzip stream ends the iteration like the end of the file; the error is kept in
    :attr:`stream_error` for the reader to report (see :func:`_report_stream_error`).
    """

    def __init__(self, f: TextIO) -> None:
        self.f = f
        self.lineno = 0
        self.chars = 0
        self.current = ""
        self.stream_error: BaseException | None = None
        self.terminated = True  # the last line read ended with a line break

    def __iter__(self) -> Iterator[str]:
        return self

    def __next__(self) -> str:
        try:
            line = next(self.f)
        except GZIP_ERRORS as exc:
            self.stream_error = exc
            raise StopIteration from None
        self.lineno += 1
        self.chars += len(line)
        self.current = line
        self.terminated = line.endswith(("\n", "\r"))
        return line

    def close(self) -> None:
        """python-can readers close their file when done; the caller owns ours."""


def _short_data(msg: Any) -> str:
    """Why a parsed ASC / TRC frame's data do not match its DLC ("" when they do)."""
    if msg.is_remote_frame or msg.is_error_frame:
        return ""
    expected = msg.dlc if msg.is_fd else min(msg.dlc, 8)  # python-can: FD dlc = bytes
    n = len(msg.data or b"")
    return "" if n == expected else f" ({n} data bytes for DLC {msg.dlc})"


def _garbage(report: ReadReport, lineno: int, line: str, why: str = "") -> None:
    text = line.strip()
    shown = text if len(text) <= 60 else text[:57] + "..."
    report.problem(f"line {lineno}", f"unparsable line{why}: {shown!r}", "garbage_lines")


def _report_stream_error(lines: _CountingLines, report: ReadReport,
                         last_line_break: bool = False) -> None:
    """Count a broken gzip stream; with ``last_line_break``, a last line cut off before its
    line break.

    candump ends every line, and its lines carry no length, so a last line without a line
    break was cut off even when it parses (with fewer data bytes): ``unterminated_line``.
    (ASC and TRC lines carry their DLC, checked against the data instead: PEAK's own TRC
    files end without a final line break.)
    """
    if lines.stream_error is not None:
        report.problem(f"line {lines.lineno + 1}",
                       f"compressed stream broken: {lines.stream_error}", "gzip_errors")
        return
    if not last_line_break:
        return
    last = lines.current.strip()
    if not lines.terminated and last and not last.lower().startswith(
            ("end triggerblock", ";", "//")):
        report.problem(f"line {lines.lineno}", "the last line has no line break: the file "
                       "was probably cut off in it", "unterminated_line")


def _finish(builder: FrameBuilder, path: Path) -> FrameTable:
    table = builder.finish()
    report = builder.report
    if len(table) == 0:
        garbage = report.counts.get("garbage_lines", 0)
        if not garbage:
            raise nothing_read(path, report)
        position, first = next((pm for pm in report.problems if pm[1].startswith("unparsable")),
                               report.problems[0])
        raise InputError(path, f"no CAN frames in file: {garbage} unparsable lines, the first: "
                         f"{first}", position)
    return table


def read_asc(path: str | os.PathLike[str], *, progress: bool | None = None) -> FrameTable:
    """Read a Vector ASC log with absolute timestamps.

    Parameters
    ----------
    path
        ``.asc`` or ``.asc.gz`` file.
    progress
        Show a progress bar (default: only when stderr is a terminal).

    Returns
    -------
    FrameTable
        ``timestamp`` [s] POSIX time (header date + line time); channel as python-can numbers
        it (ASC channel − 1).
    """
    path = Path(path)
    report = ReadReport(path=str(path), format="asc")
    builder = FrameBuilder(report)
    parser = ASCReader(io.StringIO(""))  # python-can's frame parsing, fed line by line
    start: float | None = None
    relative_steps = False
    last_time = 0.0
    seen_event = False
    in_block = False  # inside Begin Triggerblock … End TriggerBlock
    bar = Progress(path.stat().st_size, "read ASC", enabled=progress)
    with _open_text(path) as f:
        lines = _CountingLines(f)
        for raw in lines:
            if lines.lineno % 65536 == 0:
                bar.update(lines.chars - bar.done)
            line = raw.strip()
            if not line or line.startswith("//"):
                continue
            event = _EVENT.match(line)
            if event is None:
                low = line.lower()
                if low.startswith("begin triggerblock"):
                    in_block = True
                elif low.startswith("end triggerblock"):
                    in_block = False
                start, relative_steps, ok = _asc_header_line(
                    line, parser, start, relative_steps, seen_event, report, lines.lineno)
                if not ok:
                    _garbage(report, lines.lineno, line)
                continue
            seen_event = True
            time = float(event.group("ts"))
            if relative_steps:
                time += last_time
            last_time = time
            rest = event.group("rest")
            if not _CAN_LINE.match(rest + " "):
                if ((_FRAME_LIKE.match(rest) or _ID_AND_DIRECTION.search(" " + rest))
                        and not _CHANNEL_EVENT.match(rest) and not _OTHER_BUS.match(rest)):
                    _garbage(report, lines.lineno, line, " (a frame line without its fields)")
                elif not rest.lower().startswith("start of measurement"):
                    report.count("events_skipped")
                continue
            if time < 0:
                report.problem(f"line {lines.lineno}", f"negative time {time} kept",
                               "negative_timestamps")
            kwargs: dict[str, Any] = {"timestamp": time + (start or 0.0)}
            try:
                channel, frame = rest.split(None, 1)
                if channel.upper() == "CANFD":
                    kwargs["is_fd"] = True
                    msg = parser._process_fd_can_frame(frame, kwargs)
                else:
                    kwargs["channel"] = int(channel) - 1
                    msg = parser._process_classic_can_frame(frame, kwargs)
            except (ValueError, IndexError) as exc:
                _garbage(report, lines.lineno, line, f" ({exc})")
                continue
            short = _short_data(msg)
            if short:
                _garbage(report, lines.lineno, line, short)
                continue
            builder.add(msg, f"line {lines.lineno}")
        bar.update(lines.chars - bar.done)
        _report_stream_error(lines, report)
        if in_block and lines.stream_error is None:
            report.problem(f"line {lines.lineno}", "the file ends inside a trigger block "
                           "(no 'End TriggerBlock' line): it was probably cut off",
                           "unterminated_block")
    bar.close()
    if start is None:
        report.problem("header", "no date line: timestamps are relative", "no_start_date")
    return _finish(builder, path)


def _asc_header_line(line: str, parser: ASCReader, start: float | None, relative_steps: bool,
                     seen_event: bool, report: ReadReport,
                     lineno: int) -> tuple[float | None, bool, bool]:
    """Interpret a non-event ASC line; returns (start, relative_steps, understood)."""
    low = line.lower()
    if low.startswith(_HEADER_WORDS):
        return start, relative_steps, True
    trigger = _TRIGGER.match(line)
    date = _DATE.match(line) if trigger is None else None
    if trigger is not None or date is not None:
        text = (trigger or date).group("date")
        if text is None:
            return start, relative_steps, True
        try:
            stamp = ASCReader._datetime_to_timestamp(text.strip())
        except ValueError:
            report.problem(f"line {lineno}", f"unreadable date {text.strip()!r}", "bad_dates")
            return start, relative_steps, True
        # The trigger block's date is the start of measurement; the header date only when no
        # trigger block follows.
        if trigger is not None or start is None:
            start = stamp
        return start, relative_steps, True
    base = _BASE.match(line)
    if base is not None and not seen_event:
        parser.base = base.group("base").lower()
        parser._converted_base = parser._check_base(parser.base)
        relative_steps = (base.group("ts") or "absolute").lower() == "relative"
        return start, relative_steps, True
    return start, relative_steps, False


def read_candump(path: str | os.PathLike[str], *, progress: bool | None = None) -> FrameTable:
    """Read a SocketCAN candump ``-L`` log (``(1700000000.123456) can0 123#DEADBEEF``).

    Lines python-can's ``CanutilsLogReader`` cannot parse are counted with their line numbers
    (``garbage_lines``); reading goes on with the next line.

    Parameters
    ----------
    path
        ``.log`` or ``.log.gz`` file.
    progress
        Show a progress bar (default: only when stderr is a terminal).

    Returns
    -------
    FrameTable
        ``timestamp`` [s] POSIX time as written by candump; channel ``canN`` → N.

    Raises
    ------
    InputError
        No line of the file is a CAN frame (the first unparsable line is named).
    """
    path = Path(path)
    report = ReadReport(path=str(path), format="candump")
    builder = FrameBuilder(report)
    bar = Progress(path.stat().st_size, "read candump", enabled=progress)
    with _open_text(path) as f:
        lines = _CountingLines(f)
        while True:
            reader = CanutilsLogReader(lines)
            try:
                for msg in reader:
                    builder.add(msg, f"line {lines.lineno}")
                    if lines.lineno % 65536 == 0:
                        bar.update(lines.chars - bar.done)
                break
            except (ValueError, IndexError) as exc:
                _garbage(report, lines.lineno, lines.current, f" ({exc})")
        bar.update(lines.chars - bar.done)
        _report_stream_error(lines, report, last_line_break=True)
    bar.close()
    return _finish(builder, path)


#: TRC record types that are not frames (PEAK's status, error counter, error frame, event
#: records; the v1.x warning and error lines).
TRC_EVENT_TYPES = frozenset({"ST", "EC", "ER", "EV", "Warng", "Error"})


def read_trc(path: str | os.PathLike[str], *, progress: bool | None = None) -> FrameTable:
    """Read a PEAK PCAN-View / PCAN-Explorer TRC log (versions 1.0 to 2.1).

    Parameters
    ----------
    path
        ``.trc`` or ``.trc.gz`` file.
    progress
        Show a progress bar (default: only when stderr is a terminal).

    Returns
    -------
    FrameTable
        Frames as python-can's ``TRCReader`` yields them (``timestamp`` [s] POSIX from the
        ``;$STARTTIME`` header plus the line's offset); every line that is neither a frame
        nor a known non-frame record is counted in ``garbage_lines`` with its number.

    Raises
    ------
    InputError
        A broken header, or no line of the file is a CAN frame.
    """
    path = Path(path)
    report = ReadReport(path=str(path), format="trc")
    builder = FrameBuilder(report)
    bar = Progress(path.stat().st_size, "read TRC", enabled=progress)
    with _open_text(path) as f:
        lines = _CountingLines(f)
        parser = TRCReader(lines)
        try:
            first = parser._extract_header()
        except (ValueError, IndexError, NotImplementedError) as exc:
            raise InputError(path, f"not a valid TRC header: {exc}",
                             f"line {lines.lineno}") from None
        pending = [first] if first else []
        for raw in _chain(pending, lines):
            if lines.lineno % 65536 == 0:
                bar.update(lines.chars - bar.done)
            line = raw.strip()
            if not line or line.startswith(";"):
                continue
            try:
                cols = tuple(line.split(maxsplit=parser._num_columns))
                msg = parser._parse_cols(cols)
            except (ValueError, IndexError, KeyError) as exc:
                _garbage(report, lines.lineno, line, f" ({type(exc).__name__}: {exc})")
                continue
            if msg is None:
                if _trc_record_type(parser, cols) in TRC_EVENT_TYPES or "FFFFFFFF" in cols[:3]:
                    report.count("events_skipped")
                else:
                    _garbage(report, lines.lineno, line, " (unknown record type)")
                continue
            short = _short_data(msg)
            if short:
                _garbage(report, lines.lineno, line, short)
                continue
            builder.add(msg, f"line {lines.lineno}")
        bar.update(lines.chars - bar.done)
        _report_stream_error(lines, report)
    bar.close()
    return _finish(builder, path)


def _chain(first: list[str], rest: Iterator[str]) -> Iterator[str]:
    yield from first
    yield from rest


def _trc_record_type(parser: TRCReader, cols: tuple[str, ...]) -> str:
    """The record-type column of a TRC line (``DT``, ``Rx``, ``ST`` …), or ""."""
    if "T" in parser.columns:
        index = parser.columns["T"]
    else:  # v1.1: "1) 1.2 Rx 0300 …"; v1.3: "1) 1.2 1 Rx 0300 …"
        index = 3 if parser.file_version == TRCFileVersion.V1_3 else 2
    return cols[index] if index < len(cols) else ""
