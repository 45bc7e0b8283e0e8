"""Chunked frame sources: a long log as a sequence of bounded :class:`FrameTable` chunks.

:func:`frame_chunks` yields the frames of a log in file order, at most ``chunk_frames``
frames at a time (a little more for BLF, which is cut between containers), all chunks sharing
one :class:`~dctval.io.frames.ReadReport` that ends up with the same counts as
:func:`dctval.io.readers.read_frames` gives for the whole file (``frames``, error frames,
losses, ``timestamps_backwards`` across chunk boundaries too).

* BLF (``.blf``): container by container; memory holds the chunk plus the containers being
  inflated, never the file. The reader's internals are reached through ONE adapter,
  :func:`_blf_chunks`, the only place that knows :mod:`dctval.io.blf`'s private names.
* Every other format (``.asc``, ``.trc``, candump ``.log``, ``.csv``, ``.mf4``, ``.db``, any
  ``.gz``): read whole with :func:`~dctval.io.readers.read_frames`, then handed out in
  slices. Decoding and export are still bounded per chunk, reading is not.
"""

from __future__ import annotations

import mmap
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from dctval.core.errors import InputError
from dctval.io.frames import FrameTable, ReadReport

__all__ = ["DEFAULT_CHUNK_FRAMES", "frame_chunks", "streams_natively"]

#: Frames per chunk by default: ~6 MB of frame columns; the export's wide table of a chunk
#: takes 8 B per row and column on top (~40 MB for 80 signals).
DEFAULT_CHUNK_FRAMES = 1 << 16

_COLUMNS = ("timestamp", "channel", "arbitration_id", "is_extended", "is_fd", "is_remote",
            "is_error", "dlc")


def streams_natively(path: str | os.PathLike[str]) -> bool:
    """Whether :func:`frame_chunks` reads ``path`` chunk by chunk (BLF) rather than whole."""
    return Path(path).suffix.lower() == ".blf"


def frame_chunks(path: str | os.PathLike[str], *, chunk_frames: int = DEFAULT_CHUNK_FRAMES,
                 progress: bool | None = None) -> Iterator[FrameTable]:
    """The frames of a log, in file order, in chunks of about ``chunk_frames`` frames.

    Parameters
    ----------
    path
        Any log :func:`dctval.io.readers.read_frames` reads.
    chunk_frames
        Target frames per chunk (BLF chunks end at the first container boundary past it).
    progress
        Progress bar on a terminal.

    Yields
    ------
    FrameTable
        Consecutive chunks; ``chunk.report`` is the one report of the whole read, complete
        once the iterator is exhausted.

    Raises
    ------
    InputError
        As :func:`~dctval.io.readers.read_frames`: missing, empty or unreadable file, or no
        frame at all.
    """
    if chunk_frames < 1:
        raise ValueError("chunk_frames must be positive")
    path = Path(path)
    if not path.exists():
        raise InputError(path, "file not found")
    if path.is_dir():
        raise InputError(path, "is a directory, not a log file")
    if path.stat().st_size == 0:
        raise InputError(path, "no CAN frames in file (the file is empty)", "byte 0")
    if streams_natively(path):
        return _count_backwards(_blf_chunks(path, chunk_frames, progress))
    return _slices(path, chunk_frames, progress)


def _slices(path: Path, chunk_frames: int, progress: bool | None) -> Iterator[FrameTable]:
    """The fallback: the whole log read at once, handed out in slices."""
    from dctval.io.readers import read_frames

    table = read_frames(path, progress=progress)  # counts backwards timestamps itself
    for lo in range(0, len(table), chunk_frames):
        yield table.select(slice(lo, lo + chunk_frames))


def _count_backwards(chunks: Iterator[FrameTable]) -> Iterator[FrameTable]:
    """Count timestamps smaller than their predecessor, across chunk boundaries too.

    The same count and positions (``frame <index in the file>``) as
    :func:`dctval.io.readers.count_backwards` on the whole table.
    """
    last = None
    offset = 0
    positions = 0
    report = None
    total = 0
    for chunk in chunks:
        report = chunk.report
        t = chunk.timestamp
        if t.size:
            back = np.flatnonzero(np.diff(t) < 0) + 1
            if last is not None and t[0] < last:
                back = np.concatenate([[0], back])
            for i in back[: max(0, 10 - positions)].tolist():
                prev = t[i - 1] if i else last
                report.problem(f"frame {offset + i}", f"timestamp goes back by "
                               f"{prev - t[i]:.6f} s (kept)",
                               None if positions else "timestamps_backwards", 0)
                positions += 1
            total += int(back.size)
            last = t[-1]
        offset += t.size
        yield chunk
    if report is not None and total:
        report.count("timestamps_backwards", total)


def _release(content: mmap.mmap, end: int) -> None:
    """Drop the mapped pages before byte ``end`` from this process's memory.

    They were read once; without this the resident set would grow with the file (the page
    cache keeps them for other readers either way). No-op where ``madvise`` is missing.
    """
    advice = getattr(mmap, "MADV_DONTNEED", None)
    if advice is None or not hasattr(content, "madvise"):
        return
    length = end - end % mmap.PAGESIZE
    if length > 0:
        content.madvise(advice, 0, length)


def _blf_chunks(path: Path, chunk_frames: int,
                progress: bool | None) -> Iterator[FrameTable]:
    """BLF container by container: the one adapter to :mod:`dctval.io.blf`'s internals.

    Uses ``FILE_HEADER``, :func:`~dctval.io.blf_containers.scan_containers` and
    :func:`~dctval.io.blf_containers.inflate`, :func:`~dctval.io.blf.feed_container` (the
    per-container counting :func:`dctval.io.blf.parse_blf` uses too), ``_Filler`` (its
    ``break_stream``, ``_exact_timestamps`` and ``_count`` and its ``table``/``row`` fields),
    ``_count_missing_objects``, ``_nothing_read`` and the read-ahead limits, so that every
    count equals the whole-file read. If the BLF module's internals are renamed, only this
    function changes.
    """
    from dctval.core.progress import Progress
    from dctval.io import blf
    from dctval.io.blf_containers import scan_containers

    report = ReadReport(path=str(path), format="blf")
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as content:
        size = len(content)
        if size < blf.FILE_HEADER.size:
            raise InputError(path, f"not a BLF file: only {size} bytes, shorter than the "
                             "header", "byte 0")
        header = blf.FILE_HEADER.unpack_from(content, 0)
        if header[0] != b"LOGG":
            raise InputError(path, f"not a BLF file: signature {header[0]!r} instead of "
                             "b'LOGG'", "byte 0")
        start_timestamp = blf.systemtime_to_timestamp(header[14:22])
        # the scan reads one header per container: no read-ahead of the payloads between
        # (which would make the whole file resident), and nothing kept mapped after it
        if hasattr(mmap, "MADV_RANDOM") and hasattr(content, "madvise"):
            content.madvise(mmap.MADV_RANDOM)
        containers, structure_end = scan_containers(content, header[1], report)
        _release(content, size)
        if hasattr(mmap, "MADV_SEQUENTIAL") and hasattr(content, "madvise"):
            content.madvise(mmap.MADV_SEQUENTIAL)
        lost = max(header[10], structure_end) - size
        if lost > 0:
            report.problem(f"byte {size}", f"file truncated: {lost} bytes missing",
                           "bytes_lost", lost)
        # room for one chunk plus one container's frames (a 128 KiB container holds ≤ 2731)
        capacity = chunk_frames + 4096
        filler = blf._Filler(FrameTable.empty(capacity, report), start_timestamp)
        frames = 0
        bar = Progress(size, "read BLF", enabled=progress)

        def cut() -> FrameTable:
            """The rows filled so far as a chunk; the filler gets a fresh table."""
            nonlocal frames
            t, n = filler.table, filler.row
            chunk = FrameTable(*(getattr(t, c)[:n] for c in _COLUMNS),
                               data=t.data[:n], report=report)  # type: ignore[misc]
            filler._exact_timestamps(chunk)
            filler.big_rows, filler.big_raw, filler.big_ten_us = [], [], []
            filler.table = FrameTable.empty(capacity, report)
            filler.row = 0
            frames += n
            return chunk

        for c, payload, status in blf.inflated_containers(content, containers):
            bar.update(c.end - c.offset)
            blf.feed_container(report, filler, c, payload, status)
            if filler.row >= chunk_frames:
                _release(content, c.end)
                yield cut()
        bar.update(size - bar.done)
        bar.close()
        filler.break_stream("end")
        last = cut() if filler.row else None
        filler.row = frames          # _count reports the frames of the whole file
        filler._count(report)
        blf._count_missing_objects(report, declared_objects=header[12])
        if frames == 0:
            raise blf._nothing_read(path, report)
        if last is not None:
            yield last

