"""``read_frames(path)``: any CAN log into a :class:`~dctval.io.frames.FrameTable`.

The reader is chosen by the file suffix from one registry, :data:`FRAME_READERS` (the same
idea as python-can's ``MESSAGE_READERS``); ``.gz`` is read through for every format but
``.db``. There is no guessing: an unknown suffix is an error listing the supported ones, and a
known log format we cannot read gets a hint on how to convert it.

=============  ==============================================================================
suffix         reader
=============  ==============================================================================
``.blf``       :func:`dctval.io.blf.read_blf` -- vectorised, python-can-exact, counts the rest
``.asc``       :func:`dctval.io.text_formats.read_asc` -- absolute timestamps from the header
``.log``       :func:`dctval.io.text_formats.read_candump` -- garbage lines counted
``.trc``       :func:`dctval.io.text_formats.read_trc` -- unparsable lines counted
``.csv``       python-can ``CSVReader`` through :func:`dctval.io.logreader.read_with_logreader`
``.db``        python-can ``SqliteReader`` (chunked)
``.mf4``       python-can ``MF4Reader`` (needs asammdf: ``pip install 'dctval[mf4]'``)
(any)          :func:`dctval.io.gvret.read_gvret` -- SavvyCAN GVRET CSV, recognised by its
               header line whatever the suffix
=============  ==============================================================================

A ``.csv`` file is read by python-can only when its header is python-can's
(:data:`CSV_DIALECTS`); any other header is an error naming the header seen and the dialects
known.

After reading, timestamps that go backwards are counted (``timestamps_backwards``, first
positions listed) and kept in file order.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from dctval.core.errors import InputError
from dctval.io.frames import FrameTable

#: A frame reader: ``reader(path, *, progress=None) -> FrameTable``.
FrameReader = Callable[..., FrameTable]


def _blf(path: Path, *, progress: bool | None = None) -> FrameTable:
    from dctval.io.blf import read_blf

    return read_blf(path, progress=progress)


def _asc(path: Path, *, progress: bool | None = None) -> FrameTable:
    from dctval.io.text_formats import read_asc

    return read_asc(path, progress=progress)


def _candump(path: Path, *, progress: bool | None = None) -> FrameTable:
    from dctval.io.text_formats import read_candump

    return read_candump(path, progress=progress)


def _gvret(path: Path, *, progress: bool | None = None) -> FrameTable:
    from dctval.io.gvret import read_gvret

    return read_gvret(path, progress=progress)


#: CSV dialects read → their header line.
CSV_DIALECTS: dict[str, str] = {
    "python-can CSV": "timestamp,arbitration_id,extended,remote,error,dlc,data",
    "SavvyCAN GVRET": "Time Stamp,ID,Extended,Dir,Bus,LEN,D1,D2,D3,D4,D5,D6,D7,D8",
}


def _csv(path: Path, *, progress: bool | None = None) -> FrameTable:
    """A ``.csv`` log: GVRET (dispatched before) or python-can's CSV, by the header."""
    from dctval.io.gvret import first_line

    header = first_line(path)
    fields = [f.strip().lower() for f in header.lstrip("\ufeff").split(",")]
    if fields != CSV_DIALECTS["python-can CSV"].split(","):
        raise InputError(path, f"unknown CSV dialect: header {header[:100]!r}; known dialects: "
                         + "; ".join(f"{k} ({v})" for k, v in CSV_DIALECTS.items()), "line 1")
    return _generic(path, fmt="csv", progress=progress)


def _trc(path: Path, *, progress: bool | None = None) -> FrameTable:
    from dctval.io.text_formats import read_trc

    return read_trc(path, progress=progress)


def _generic(path: Path, *, fmt: str, progress: bool | None = None) -> FrameTable:
    from dctval.io.logreader import read_with_logreader

    return read_with_logreader(path, fmt, progress=progress)


#: File suffix → reader. Every suffix can also carry ``.gz`` except those in :data:`NO_GZIP`.
FRAME_READERS: dict[str, FrameReader] = {
    ".blf": _blf,
    ".asc": _asc,
    ".log": _candump,
    ".trc": _trc,
    ".csv": _csv,
    ".db": partial(_generic, fmt="db"),
    ".mf4": partial(_generic, fmt="mf4"),
}

#: Suffixes whose gzip variant cannot be read (sqlite needs a real file).
NO_GZIP = frozenset({".db"})

#: Known log or description formats we do not read, with what to do instead.
HINTS: dict[str, str] = {
    ".vsb": "a Vector logger card recording: convert it to BLF or MF4 with Vector's logger "
            "tools (e.g. Vector Logger Suite / CANoe)",
    ".clf": "a Vector/GiN logger file: convert it to BLF or MF4 with Vector's logger tools",
    ".mdf": "MDF 3: convert it to MF4 (MDF 4) with Vector's logger tools or asammdf "
            "(MDF(path).convert('4.10').save('out.mf4'))",
    ".dat": "a raw logger/INCA data file: export it as MF4 or BLF",
    ".mf3": "MDF 3: convert it to MF4 with asammdf",
    ".pcap": "a packet capture: convert with `candump`-style tools to a .log file",
    ".pcapng": "a packet capture: convert with `candump`-style tools to a .log file",
    ".ascii": "rename it to .asc if it is a Vector ASC log",
    ".dbc": "a CAN database, not a log: pass it with --dbc",
    ".arxml": "an AUTOSAR description, not a log",
    ".ldf": "a LIN description, not a log",
}


def supported_suffixes() -> list[str]:
    """The suffixes :func:`read_frames` accepts, ``.gz`` variants included."""
    plain = list(FRAME_READERS)
    return plain + [s + ".gz" for s in plain if s not in NO_GZIP]


def reader_for(path: str | os.PathLike[str]) -> FrameReader:
    """The reader of ``path`` by its suffix.

    Raises
    ------
    InputError
        Unknown suffix (the message lists the supported ones) or a known format we cannot
        read (the message says how to convert it).
    """
    path = Path(path)
    suffixes = [s.lower() for s in path.suffixes]
    suffix = suffixes[-1] if suffixes else ""
    gz = suffix == ".gz"
    if gz:
        suffix = suffixes[-2] if len(suffixes) > 1 else ""
    reader = FRAME_READERS.get(suffix)
    if reader is not None and not (gz and suffix in NO_GZIP):
        return reader
    shown = suffix + (".gz" if gz else "") or "(none)"
    if suffix in HINTS:
        raise InputError(path, f"cannot read {shown} files: {HINTS[suffix]}")
    raise InputError(path, f"unknown log format {shown}; supported: "
                     + " ".join(supported_suffixes()))


def read_frames(path: str | os.PathLike[str], *, progress: bool | None = None) -> FrameTable:
    """Read every CAN frame of a log file.

    Parameters
    ----------
    path
        ``.blf .asc .log .trc .csv .db .mf4`` (and ``.gz`` variants but ``.db.gz``), or a
        GVRET CSV under any name.
    progress
        Show a progress bar on stderr (default: only when it is a terminal).

    Returns
    -------
    FrameTable
        One row per frame in file order; ``timestamp`` [s] absolute where the format stores a
        start time; ``report`` counts everything that did not become a frame and problems with
        their positions (line numbers, byte offsets, frame indices).

    Raises
    ------
    InputError
        Missing file, unknown suffix, empty log or no CAN frames, or content that cannot be
        parsed at all.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(path, "file not found")
    if path.is_dir():
        raise InputError(path, "is a directory, not a log file")
    reader = _gvret if _is_gvret(path) else reader_for(path)
    if path.stat().st_size == 0:
        raise InputError(path, "no CAN frames in file (the file is empty)", "byte 0")
    try:
        table = reader(path, progress=progress)
    except PermissionError:
        raise InputError(path, "permission denied") from None
    count_backwards(table)
    return table


def _is_gvret(path: Path) -> bool:
    """Whether the file starts with a GVRET CSV header (any suffix; not for binary formats)."""
    suffixes = [s.lower() for s in path.suffixes]
    if suffixes[-1:] in ([".blf"], [".mf4"], [".db"]) or not path.is_file():
        return False
    from dctval.io.gvret import first_line, is_gvret_header

    return is_gvret_header(first_line(path))


def count_backwards(table: FrameTable) -> int:
    """Count (and report the first positions of) timestamps smaller than their predecessor.

    The frames are kept in file order; the count lands in ``table.report`` as
    ``timestamps_backwards``.
    """
    if len(table) < 2:
        return 0
    back = np.flatnonzero(np.diff(table.timestamp) < 0) + 1
    if back.size:
        report = table.report
        for k, i in enumerate(back[:10].tolist()):
            jump = table.timestamp[i - 1] - table.timestamp[i]
            report.problem(f"frame {i}", f"timestamp goes back by {jump:.6f} s (kept)",
                           None if k else "timestamps_backwards", int(back.size))
    return int(back.size)
