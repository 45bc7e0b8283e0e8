"""Vectorised reading of Vector BLF (binary logging format) files.

The result is, column for column, what python-can's ``BLFReader`` yields for the same file
(timestamps from the object's 10 µs / 1 ns flag plus the file header's start time, ids,
extended / remote / FD flags, ``dlc``, data, channel numbered as python-can gives it: the stored
channel minus one). Unlike python-can it never drops anything silently:

* error frames (``CAN_ERROR``, ``CAN_ERROR_EXT``, ``CAN_FD_ERROR_64``) become rows with
  ``is_error`` (python-can keeps only ``CAN_ERROR_EXT``, issue #1586) and are counted per type;
* overload frames and every other object type are counted by type;
* a truncated file keeps what was read and reports ``bytes_lost``;
* a corrupt zlib container is counted with its byte offset and reading goes on with the next;
* a container with a compression method other than 0 (none) or 2 (zlib) is counted as
  ``unsupported_compression`` with its byte offset.

Two deliberate differences from python-can, both counted: a classic frame whose DLC byte is
above 8 gets ``dlc = 8`` (the bytes that exist; python-can keeps the raw DLC with 8 data bytes),
and an FD frame claiming more than 64 valid bytes is clipped to 64.

Damage never costs more memory than the bytes that are there, nor the rest of the file:

* a container inflates to at most :data:`MAX_CONTAINER` bytes (Vector and python-can write
  128 KiB); one that holds more is skipped and counted (``oversized_containers``, its offset),
  and one whose data differs from its declared size is counted (``container_size_mismatch``);
* the output columns are sized from the declared sizes only as far as the compressed bytes
  present can hold them (at most :data:`EXPANSION` × their size, and 8 MiB, per container)
  and grow as frames arrive;
* containers are inflated at most :data:`READ_AHEAD` containers and (by their declared,
  capped sizes) :data:`READ_AHEAD_BYTES` ahead;
* an object declaring an impossible size is passed over and parsing resynchronises on the
  next ``b"LOBJ"`` (``oversized_objects``, see :func:`~dctval.io.blf_objects.parse_objects`),
  as does a top-level container whose size runs past the next container;
* objects that are not CAN frames are counted per type (``objects_skipped.<TYPE>``). The
  metadata a CAN logger writes (:data:`METADATA_TYPES`: ``APP_TEXT``, ``GLOBAL_MARKER``,
  ``CAN_STATISTIC``, driver errors, triggers, comments …) are counted without a warning, so a
  genuine log passes ``--fail-on-warning``. Everything else is a data warning: a type no BLF
  version defines (``bogus_object_types``), the logger's own "data lost" / overrun markers
  (``logger_data_lost``), and objects of other buses (LIN, FlexRay, MOST, Ethernet …:
  ``other_bus_objects``), since a corrupt type field turns a CAN frame into one of those
  and the frame would be lost without a word.

Speed: the file is memory-mapped, containers are decompressed by a small thread pool (zlib
releases the GIL) while the compiled :func:`~dctval.io.blf_objects.parse_objects` fills the
output columns.
"""

from __future__ import annotations

import mmap
import os
import struct
import zlib
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from decimal import Decimal
from pathlib import Path

import numpy as np

from dctval.core.errors import InputError
from dctval.core.progress import Progress
from dctval.io import blf_objects as obj
from dctval.io.blf_containers import (
    MAX_CONTAINER,
    NO_COMPRESSION,
    ZLIB_DEFLATE,
    Container,
    classify_objects,
    expected_size,
    in_flight_size,
    inflate,
    scan_containers,
)
from dctval.io.frames import MAX_DATA, FrameTable, ReadReport

#: signature, header size, application id/version (4 B), bin log version (4 B), file size,
#: uncompressed size, object count, objects read, start and stop SYSTEMTIME (python-can layout).
FILE_HEADER = struct.Struct("<4sLBBBBBBBBQQLL8H8H")
#: The smallest object that becomes a frame: CAN_MESSAGE with a version-1 header [bytes].
MIN_FRAME_OBJECT = 48
#: Bytes of the next payload spliced onto an object that spans two containers, beyond the
#: object's declared size (room for the largest fixed part python-can unpacks) [bytes].
SPLICE_BYTES = 256
#: Containers decompressed ahead of the parser (at most).
READ_AHEAD = 16
#: Decompressed bytes (declared, each capped at MAX_CONTAINER) in flight at most [bytes].
READ_AHEAD_BYTES = 32 << 20


def systemtime_to_timestamp(systemtime: tuple[int, ...]) -> float:
    """POSIX time [s] of a BLF header's SYSTEMTIME, read as UTC, as python-can reads it.

    ``systemtime`` is (year, month, day of week, day, hour, minute, second, millisecond);
    the day of week is ignored. A date that does not exist gives 0 (python-can's
    ``systemtime_to_timestamp`` too; the frames' times are then relative to the logger's
    start). Written here so that reading a BLF imports no python-can, whose import pulls in
    asammdf (~0.5 s).
    """
    import datetime

    year, month, _, day, hour, minute, second, millisecond = systemtime[:8]
    try:
        return datetime.datetime(year, month, day, hour, minute, second, millisecond * 1000,
                                 tzinfo=datetime.UTC).timestamp()
    except (ValueError, OverflowError):
        return 0


def read_blf(path: str | os.PathLike[str], *, progress: bool | None = None) -> FrameTable:
    """Read every CAN frame of a BLF file (also ``.blf.gz``) into a :class:`FrameTable`.

    Parameters
    ----------
    path
        The ``.blf`` file.
    progress
        Show a progress bar (default: only when stderr is a terminal).

    Returns
    -------
    FrameTable
        Frames in file order; ``report.counts`` holds what did not become a frame.

    Raises
    ------
    InputError
        Not a BLF file, or nothing at all could be read from it.
    """
    path = Path(path)
    if path.suffix.lower() == ".gz":
        content, error = _gunzip(path)
        table = parse_blf(content, path=path, progress=progress)
        if error:
            table.report.problem(f"byte {len(content)} (decompressed)",
                                 f"compressed stream broken: {error}", "gzip_errors")
        return table
    with open(path, "rb") as f:
        if os.fstat(f.fileno()).st_size == 0:
            raise InputError(path, "no CAN frames in file (the file is empty)", "byte 0")
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as content:
            return parse_blf(content, path=path, progress=progress)


def _gunzip(path: Path, block: int = 1 << 20) -> tuple[bytes, str]:
    """The decompressed bytes of a ``.gz`` file and the error that ended it early (or "").

    Streamed through zlib (gzip members one after another, zero padding after the last one
    ignored), so a truncated or corrupt stream keeps everything decompressed before the break.
    """
    blocks: list[bytes] = []
    error = ""
    inflater = zlib.decompressobj(wbits=31)
    in_member = False  # the current gzip member has started but not ended
    with open(path, "rb") as f:
        try:
            while raw := f.read(block):
                while raw:
                    if not in_member and not raw.strip(b"\0"):
                        break  # padding after the last member
                    blocks.append(inflater.decompress(raw))
                    in_member = not inflater.eof
                    raw = b""
                    if inflater.eof:
                        raw = inflater.unused_data
                        inflater = zlib.decompressobj(wbits=31)
            if in_member:
                error = "compressed file ended before the end of its gzip stream"
        except zlib.error as exc:
            error = str(exc)
    content = b"".join(blocks)
    if error and not content:
        raise InputError(path, f"corrupt gzip stream: {error}", "byte 0")
    return content, error


def parse_blf(
    content: bytes | mmap.mmap,
    *,
    path: str | os.PathLike[str] = "<memory>",
    progress: bool | None = None,
) -> FrameTable:
    """Parse the bytes of a BLF file; see :func:`read_blf`."""
    report = ReadReport(path=str(path), format="blf")
    size = len(content)
    if size < FILE_HEADER.size:
        raise InputError(path, f"not a BLF file: only {size} bytes, shorter than the header",
                         "byte 0")
    header = FILE_HEADER.unpack_from(content, 0)
    if header[0] != b"LOGG":
        raise InputError(path, f"not a BLF file: signature {header[0]!r} instead of b'LOGG'",
                         "byte 0")
    header_size = header[1]
    declared_size = header[10]
    start_timestamp = systemtime_to_timestamp(header[14:22])

    containers, structure_end = scan_containers(content, header_size, report)
    lost = max(declared_size, structure_end) - size
    if lost > 0:
        report.problem(f"byte {size}", f"file truncated: {lost} bytes missing", "bytes_lost",
                       lost)

    capacity = sum(expected_size(c) for c in containers) // MIN_FRAME_OBJECT + 16
    table = FrameTable.empty(capacity, report)
    filler = _Filler(table, start_timestamp)
    bar = Progress(size, "read BLF", enabled=progress)
    for c, payload, status in inflated_containers(content, containers):
        bar.update(c.end - c.offset)
        feed_container(report, filler, c, payload, status)
    bar.update(size - bar.done)  # header, padding and skipped objects
    bar.close()
    filler.break_stream("end")
    result = filler.finish()
    _count_missing_objects(report, declared_objects=header[12])
    if len(result) == 0:
        raise _nothing_read(path, report)
    return result


def inflated_containers(content: bytes | mmap.mmap, containers: list[Container]
                        ) -> Iterator[tuple[Container, bytes | None, str]]:
    """``(container, payload, status)`` of each container in file order, inflated in worker
    threads at most :data:`READ_AHEAD` containers and :data:`READ_AHEAD_BYTES` ahead of the
    consumer (:func:`~dctval.io.blf_containers.inflate` gives payload and status)."""
    with ThreadPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1))) as pool:
        pending: deque[tuple[Container, Future[tuple[bytes | None, str]]]] = deque()
        queue = iter(containers)
        in_flight = 0
        while True:
            while len(pending) < READ_AHEAD and (not pending or in_flight < READ_AHEAD_BYTES):
                c = next(queue, None)
                if c is None:
                    break
                pending.append((c, pool.submit(inflate, content, c)))
                in_flight += in_flight_size(c)
            if not pending:
                return
            c, future = pending.popleft()
            in_flight -= in_flight_size(c)
            payload, status = future.result()
            yield c, payload, status


def feed_container(report: ReadReport, filler: _Filler, c: Container, payload: bytes | None,
                   status: str) -> None:
    """Feed one inflated container (:func:`~dctval.io.blf_containers.inflate`'s ``payload``
    and ``status``) into ``filler``, counting what it loses: skipped containers, size
    mismatches, resyncs, impossible object sizes. Shared by :func:`parse_blf` and the
    streamed reader (:mod:`dctval.io.stream`), so both count alike."""
    if status == "oversized":
        report.problem(f"byte {c.offset}", f"container inflates beyond "
                       f"{MAX_CONTAINER >> 20} MiB (declares {c.size} bytes): skipped",
                       "oversized_containers")
        filler.break_stream(f"byte {c.offset}")
        return
    if payload is None:
        if c.method in (NO_COMPRESSION, ZLIB_DEFLATE):
            report.problem(f"byte {c.offset}", "corrupt zlib container skipped "
                           f"({c.size} bytes of objects lost)", "corrupt_containers")
        else:
            report.problem(f"byte {c.offset}",
                           f"unsupported compression method {c.method}: container "
                           f"skipped ({c.size} bytes of objects lost)",
                           "unsupported_compression")
        report.count("container_bytes_skipped", c.size)
        filler.break_stream(f"byte {c.offset}")
        return
    if c.truncated:
        report.count("truncated_containers")
    elif status == "short" or (c.method == ZLIB_DEFLATE and len(payload) != c.size):
        report.problem(f"byte {c.offset}", f"container holds {len(payload)} bytes, "
                       f"declares {c.size}", "container_size_mismatch")
    before = filler.stats.copy()
    filler.feed(payload)
    where = f"byte {c.offset}"
    if filler.stats[obj.ST_RESYNCS] > before[obj.ST_RESYNCS]:
        skipped = filler.stats[obj.ST_SKIPPED_BYTES] - before[obj.ST_SKIPPED_BYTES]
        message = ("object stream out of step in this container: skipped "
                   f"{skipped} bytes to the next object")
        report.problem(where, message)  # counted as resyncs from the parser's stats
        report.first.setdefault("resyncs", (where, message))
    for stat, name, what in ((obj.ST_OVERSIZED, "oversized_objects",
                              "object(s) with an impossible size in this container"),
                             (obj.ST_BAD_SIZE, "bad_object_size",
                              "object(s) smaller than a header in this container")):
        if filler.stats[stat] > before[stat] and name not in report.first:
            report.first[name] = (where, f"{filler.stats[stat] - before[stat]} {what}")


#: Counts that say part of a BLF file was not read.
LOSS_COUNTS = ("bytes_lost", "corrupt_containers", "unsupported_compression",
               "truncated_objects", "skipped_regions", "oversized_containers",
               "oversized_objects", "container_size_mismatch", "resyncs", "bad_object_size")


def _count_missing_objects(report: ReadReport, declared_objects: int) -> None:
    """After a loss, compare the objects read with the object count of the file header.

    Writers (python-can, Vector) store how many objects they wrote; when part of the file
    was lost, the difference says how many objects (frames, mostly) went with it. Only
    reported after a loss, as writers differ in what they count.
    """
    if declared_objects <= 0 or not any(report.counts.get(k) for k in LOSS_COUNTS):
        return
    c = report.counts
    # objects_skipped.<type> holds the other objects, inside containers and between them
    seen = (c.get("frames", 0) + c.get("overload_frames", 0) + c.get("unknown_header_version", 0)
            + sum(v for k, v in c.items() if k.startswith("objects_skipped.")))
    missing = declared_objects - seen
    if missing > 0:
        report.problem("header", f"the file header declares {declared_objects} objects, "
                       f"{seen} were read: {missing} lost", "objects_missing", missing)


def _nothing_read(path: str | os.PathLike[str], report: ReadReport) -> InputError:
    """The error for a BLF file without a single frame, at its first problem."""
    if not report.problems:
        return InputError(path, "no CAN frames in file")
    position, first = report.problems[0]
    missing = report.counts.get("objects_missing")
    more = f"; {missing} objects the header declares are lost" if missing else ""
    return InputError(path, f"no CAN frames in file: {first}{more}", position)


class _Filler:
    """Feeds decompressed container payloads to the compiled parser, carrying the tail."""

    def __init__(self, table: FrameTable, start_timestamp: float) -> None:
        self.table = table
        self.start_timestamp = float(start_timestamp)
        self.row = 0
        self.tail = b""
        self.stats = np.zeros(obj.N_STATS, np.int64)
        self.other_types: list[np.ndarray] = []
        self.big_rows: list[np.ndarray] = []
        self.big_raw: list[np.ndarray] = []
        self.big_ten_us: list[np.ndarray] = []

    def feed(self, payload: bytes) -> None:
        """Parse one container's decompressed payload (without copying it).

        Only an object that spans from the previous payload into this one is spliced
        together from the carried tail and the first bytes of ``payload``.
        """
        if not payload:
            return
        start = 0
        if self.tail:
            tail = self.tail
            need = SPLICE_BYTES
            if len(tail) >= 12 and tail[:4] == b"LOBJ":
                declared = min(int.from_bytes(tail[8:12], "little"), obj.MAX_OBJECT)
                need = max(need, declared + SPLICE_BYTES)
            head = payload[: max(0, need - len(tail))]
            splice = tail + head
            consumed = self._parse(splice)
            if consumed >= len(tail):
                start = consumed - len(tail)
            elif len(head) == len(payload):  # the object needs more than this payload
                self.tail = splice[consumed:]
                return
            else:  # the spliced object was not complete: fall back to a full join
                stream = tail + payload
                consumed = self._parse(stream)
                self.tail = stream[consumed:]
                return
        self.tail = payload[start + self._parse(payload, start):]

    def _parse(self, stream: bytes, start: int = 0) -> int:
        """Run the compiled parser over ``stream[start:]``; return the bytes consumed."""
        buf = np.frombuffer(stream, np.uint8)[start:]
        scratch = buf.size // 16 + 1
        big_rows = np.empty(scratch, np.int64)
        big_raw = np.empty(scratch, np.uint64)
        big_ten_us = np.empty(scratch, np.bool_)
        other = np.empty(scratch, np.uint32)
        done = 0
        while True:
            t = self.table
            status, consumed, row, n_big, n_other = obj.parse_objects(
                buf[done:], self.start_timestamp, self.row, t.timestamp, t.channel,
                t.arbitration_id, t.is_extended, t.is_fd, t.is_remote, t.is_error, t.dlc,
                t.data, big_rows, big_raw, big_ten_us, other, self.stats)
            self.row = row
            if n_big:
                self.big_rows.append(big_rows[:n_big].copy())
                self.big_raw.append(big_raw[:n_big].copy())
                self.big_ten_us.append(big_ten_us[:n_big].copy())
            if n_other:
                self.other_types.append(other[:n_other].copy())
            done += consumed
            if status == obj.DONE:
                return done
            self._grow()

    def break_stream(self, position: str) -> None:
        """The stream is interrupted at ``position`` (a skipped container, or ``"end"``): the
        incomplete object carried over from the previous container is lost.

        When the carried bytes hold further objects, the carried object's size was wrong
        (it claimed bytes that are objects of their own): it is counted as
        ``oversized_objects`` and the bytes after its signature are parsed.
        """
        tail = self.tail
        if len(tail) > 20 and tail.find(b"LOBJ", 4) > 0:
            self.stats[obj.ST_OVERSIZED] += 1
            self.tail = tail[4 + self._parse(tail, 4):]
        if self.tail:
            report = self.table.report
            what = "last object" if position == "end" else "object before this container"
            report.problem(position, f"{what} incomplete ({len(self.tail)} bytes): lost",
                           "truncated_objects")
            report.count("incomplete_object_bytes", len(self.tail))
        self.tail = b""

    def _grow(self) -> None:
        t = self.table
        new = FrameTable.empty(max(16, len(t) * 3 // 2), t.report)
        for name in ("timestamp", "channel", "arbitration_id", "is_extended", "is_fd",
                     "is_remote", "is_error", "dlc", "data"):
            getattr(new, name)[: self.row] = getattr(t, name)[: self.row]
        self.table = new

    def finish(self) -> FrameTable:
        t = self.table
        n = self.row
        for name in ("timestamp", "channel", "arbitration_id", "is_extended", "is_fd",
                     "is_remote", "is_error", "dlc"):
            getattr(t, name).resize(n, refcheck=False)
        t.data.resize((n, MAX_DATA), refcheck=False)
        self._exact_timestamps(t)
        self._count(t.report)
        return t

    def _exact_timestamps(self, t: FrameTable) -> None:
        """Rows with raw timestamps ≥ 2**53: convert exactly, as python-can does with Decimal."""
        if not self.big_rows:
            return
        rows = np.concatenate(self.big_rows)
        raws = np.concatenate(self.big_raw)
        ten_us = np.concatenate(self.big_ten_us)
        for r, raw, tus in zip(rows.tolist(), raws.tolist(), ten_us.tolist()):
            factor = Decimal("1e-5") if tus else Decimal("1e-9")
            t.timestamp[r] = float(Decimal(raw) * factor) + self.start_timestamp

    def _count(self, report: ReadReport) -> None:
        s = self.stats
        report.count("frames", self.row)
        errors = int(s[obj.ST_ERROR_EXT] + s[obj.ST_ERROR] + s[obj.ST_FD_ERROR64])
        report.count("error_frames", errors)
        report.count("error_frames.CAN_ERROR_EXT", int(s[obj.ST_ERROR_EXT]))
        report.count("error_frames.CAN_ERROR", int(s[obj.ST_ERROR]))
        report.count("error_frames.CAN_FD_ERROR_64", int(s[obj.ST_FD_ERROR64]))
        report.count("overload_frames", int(s[obj.ST_OVERLOAD]))
        report.count("unknown_header_version", int(s[obj.ST_UNKNOWN_HEADER]))
        report.count("bad_object_size", int(s[obj.ST_BAD_SIZE]))
        report.count("oversized_objects", int(s[obj.ST_OVERSIZED]))
        report.count("resyncs", int(s[obj.ST_RESYNCS]))
        report.count("bytes_skipped", int(s[obj.ST_SKIPPED_BYTES]))
        report.count("classic_dlc_over_8", int(s[obj.ST_DLC_OVER_8]))
        report.count("fd_payload_over_64", int(s[obj.ST_FD_OVER_64]))
        if self.other_types:
            types, counts = np.unique(np.concatenate(self.other_types), return_counts=True)
            report.count("unknown_objects", int(counts.sum()))
            for typ, cnt in zip(types.tolist(), counts.tolist()):
                report.count(f"objects_skipped.{obj.OBJECT_NAMES.get(typ, f'type_{typ}')}", cnt)
                classify_objects(report, typ, cnt, "containers")
