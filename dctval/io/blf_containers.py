"""The top level of a BLF file: its containers, how far to trust them, inflating them.

A BLF file is a file header followed by objects, nearly all ``LOG_CONTAINER`` s whose payload
(zlib, or none) is the stream of frame objects :mod:`dctval.io.blf_objects` parses.
:func:`scan_containers` walks the top level and counts every object that is not a container
(:func:`classify_objects` decides which are warnings); :func:`inflate` decompresses one
container with a cap (:data:`MAX_CONTAINER`); :func:`expected_size` is how many bytes a
container may be believed to inflate to when sizing the output. See :mod:`dctval.io.blf`
for what each count means to a user.

Inflating is most of a BLF read's CPU. Where the ``deflate`` package (libdeflate; installed
with asammdf on x86-64) is present, a container whose declared size holds its payload is
inflated by libdeflate in one call, ~1.6× faster than zlib (measured on the 128 KiB
containers of ``benchmarks/bench_stream.py``'s log: 247 against 389 µs of CPU each; both
release the GIL). libdeflate decodes a complete stream only, checksum verified, into at most
the declared size: anything else it refuses — a truncated or damaged stream, a declared size
too small, a zip bomb — goes through zlib exactly as without it, so the payloads and
statuses are the same either way.
"""

from __future__ import annotations

import mmap
import struct
import zlib
from dataclasses import dataclass

from dctval.io import blf_objects as obj
from dctval.io.frames import ReadReport

try:  # libdeflate: optional, a faster inflate of complete streams (see the module docstring)
    from deflate import DeflateError as _DeflateError
    from deflate import zlib_decompress as _fast_inflate
except ImportError:  # pragma: no cover - not on every platform
    _fast_inflate = None

    class _DeflateError(Exception):  # type: ignore[no-redef]
        pass

#: signature, header size, header version, object size, object type.
OBJECT_HEADER = struct.Struct("<4sHHLL")
#: compression method, uncompressed size.
CONTAINER_HEADER = struct.Struct("<H6xL4x")

NO_COMPRESSION = 0
ZLIB_DEFLATE = 2

#: Largest decompressed container accepted [bytes]; writers use 128 KiB.
MAX_CONTAINER = 8 << 20
#: Largest inflation of a container's compressed bytes trusted when sizing the output
#: columns (CAN traffic deflates 3-10×, so a genuine container's declared size is used as
#: is; a declared size beyond this is not believed, and the columns grow if need be).
EXPANSION = 64

#: Object types Vector's ``binlog_objects.h`` defines (1…128, plus 129-131 of newer
#: versions), less its reserved / unassigned numbers.
DEFINED_OBJECT_TYPES = frozenset(range(1, 132)) - {26, 27, 28, 52, 53, 108, 116, 117}
#: Metadata a CAN logger (or CANoe) writes besides frames, counted without a warning:
#: CAN_STATISTIC, APP_TRIGGER, CAN_DRIVER_ERROR, CAN_DRIVER_SYNC, REALTIMECLOCK, APP_TEXT,
#: SYS_VARIABLE, CAN_DRIVER_ERROR_EXT, EVENT_COMMENT, GLOBAL_MARKER (numbers of
#: ``binlog_objects.h``), and type 115, "reserved" there but written by Vector's tools at the
#: end of every file: the restore-point index (Tobias Lorenz' vector_blf,
#: ``RestorePointContainer``; python-can's Vector-made test files hold two). Kept short on
#: purpose: a frame whose type field is damaged into one of these is lost without a warning
#: (see docs/fuzzing.md).
METADATA_TYPES = frozenset({4, 5, 31, 44, 51, 65, 72, 74, 92, 96, 115})
#: The logger's own markers of lost data: OVERRUN_ERROR, DATA_LOST_BEGIN, DATA_LOST_END.
DATA_LOST_TYPES = frozenset({91, 125, 126})


@dataclass
class Container:
    """One ``LOG_CONTAINER`` object of the file.

    Attributes
    ----------
    offset
        Byte offset of the object in the file [bytes].
    method
        Compression method (0 none, 2 zlib).
    size
        Declared uncompressed size [bytes].
    start, end
        Byte range of its (compressed) payload in the file; ``end`` is clipped at EOF.
    truncated
        The file ends inside this container.
    """

    offset: int
    method: int
    size: int
    start: int
    end: int
    truncated: bool


def scan_containers(content: bytes | mmap.mmap, header_size: int,
                     report: ReadReport) -> tuple[list[Container], int]:
    """Walk the top-level objects; count everything that is not a container.

    Returns the containers and where the last object ends by its declared size [bytes]
    (beyond the file's end when it was truncated).
    """
    size = len(content)
    containers: list[Container] = []
    pos = header_size
    last_end = pos
    while pos < size:
        if pos + OBJECT_HEADER.size > size:
            report.problem(f"byte {pos}", "file ends inside an object header")
            return containers, pos + OBJECT_HEADER.size
        signature, _, _, obj_size, obj_type = OBJECT_HEADER.unpack_from(content, pos)
        too_small = obj_size < OBJECT_HEADER.size or (
            obj_type == obj.LOG_CONTAINER and obj_size < OBJECT_HEADER.size + CONTAINER_HEADER.size)
        if signature != b"LOBJ" or too_small:
            nxt = content.find(b"LOBJ", pos + 1)
            nxt = size if nxt < 0 else nxt
            report.problem(f"byte {pos}", f"no object header; skipped {nxt - pos} bytes",
                           "skipped_regions")
            report.count("bytes_skipped", nxt - pos)
            pos = nxt
            continue
        end = last_end = pos + obj_size
        if obj_type == obj.LOG_CONTAINER:
            if pos + OBJECT_HEADER.size + CONTAINER_HEADER.size > size:
                report.problem(f"byte {pos}", "file ends inside a container header")
                return containers, end
            payload = pos + OBJECT_HEADER.size + CONTAINER_HEADER.size
            after = end + obj_size % 4
            if end > size or (after + 4 <= size and content[after:after + 4] != b"LOBJ"):
                # The size misses the next object: is there a container before that end?
                nxt = _next_container(content, payload, min(end, size))
                if nxt is not None:
                    report.problem(f"byte {pos}", f"container declares {obj_size} bytes but "
                                   f"the next one starts at byte {nxt}", "oversized_objects")
                    end = last_end = after = nxt
                    obj_size = nxt - pos
            method, uncompressed = CONTAINER_HEADER.unpack_from(content, pos + OBJECT_HEADER.size)
            containers.append(Container(pos, method, uncompressed, payload, min(end, size),
                                        end > size))
            if end > size:
                return containers, end
            pos = after
            continue
        name = obj.OBJECT_NAMES.get(obj_type, f"type_{obj_type}")
        report.count(f"objects_skipped.{name}")
        classify_objects(report, obj_type, 1, f"byte {pos}")
        if end > size:
            return containers, end
        pos = end + obj_size % 4
    return containers, last_end


def classify_objects(report: ReadReport, obj_type: int, n: int, where: str) -> None:
    """Count ``n`` skipped objects of ``obj_type`` as a data warning unless they are a CAN
    logger's metadata (:data:`METADATA_TYPES`)."""
    if obj_type in METADATA_TYPES:
        return
    if obj_type not in DEFINED_OBJECT_TYPES:
        report.problem(where, f"{n} object(s) of undefined type {obj_type}",
                       "bogus_object_types", n)
    elif obj_type in DATA_LOST_TYPES:
        report.problem(where, f"{n} data-lost / overrun marker(s) of the logger (type "
                       f"{obj_type})", "logger_data_lost", n)
    else:
        report.problem(where, f"{n} object(s) of type {obj_type}, not CAN",
                       "other_bus_objects", n)


def _next_container(content: bytes | mmap.mmap, start: int, stop: int) -> int | None:
    """Offset of the first plausible container object header in ``content[start:stop]``."""
    k = content.find(b"LOBJ", start, stop)
    while k >= 0 and k + OBJECT_HEADER.size <= len(content):
        _, header_size, version, obj_size, obj_type = OBJECT_HEADER.unpack_from(content, k)
        if header_size == 16 and version == 1 and obj_type == obj.LOG_CONTAINER and \
                obj_size >= OBJECT_HEADER.size + CONTAINER_HEADER.size:
            return k
        k = content.find(b"LOBJ", k + 1, stop)
    return None


def expected_size(c: Container) -> int:
    """Bytes ``c`` may inflate to, for sizing the output: what is there, not what it claims
    [bytes]."""
    present = max(0, c.end - c.start)
    if c.method != ZLIB_DEFLATE:
        return present
    return min(c.size, MAX_CONTAINER, present * EXPANSION)


def in_flight_size(c: Container) -> int:
    return min(c.size, MAX_CONTAINER) if c.method == ZLIB_DEFLATE else c.end - c.start


def inflate(content: bytes | mmap.mmap, c: Container) -> tuple[bytes | None, str]:
    """The decompressed payload of ``c`` and how it went.

    The status is ``"ok"``; ``"short"`` (the zlib stream ended early: what it held is
    returned); ``"oversized"`` (more than :data:`MAX_CONTAINER` bytes: inflation stops
    there, nothing is returned); ``"corrupt"``; or ``"unsupported"`` (a compression method
    other than none or zlib).
    """
    raw = memoryview(content)[c.start:c.end]
    try:
        if c.method == NO_COMPRESSION:
            return bytes(raw), "ok"
        if c.method != ZLIB_DEFLATE:
            return None, "unsupported"
        if _fast_inflate is not None and 0 < c.size <= MAX_CONTAINER:
            try:
                return _fast_inflate(raw, c.size), "ok"
            except _DeflateError:
                pass  # not a complete stream within the declared size: zlib decides below
        # A decompressobj (like python-can) also returns what a truncated stream holds;
        # max_length bounds the memory a zip bomb can take.
        inflater = zlib.decompressobj()
        payload = inflater.decompress(raw, MAX_CONTAINER + 1)
        if len(payload) > MAX_CONTAINER:
            return None, "oversized"
        return payload, "ok" if inflater.eof else "short"
    except zlib.error:
        return None, "corrupt"
    finally:
        raw.release()
