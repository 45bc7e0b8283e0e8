"""Loading DBC files with cantools: one or several merged, with one-line errors.

``load_dbc("rig.dbc")`` or ``load_dbc(["rig.dbc", "vehicle.dbc"])`` returns one cantools
``Database``. A syntax error becomes an :class:`~dctval.core.errors.InputError` naming the file and
the line; a missing file, an unreadable one or a frame id defined twice with different
contents (two DBCs that disagree) are errors too.

cantools accepts some damage silently, so every ``.dbc`` is also scanned line by line
(:func:`scan_dbc`): a signal name used twice in one message and a message cut off inside a
line (a ``BO_`` or ``SG_`` line that does not parse, or the file ending inside one without
its line break) are errors naming the line; a signal that reaches beyond its message's length
is a warning naming the line (:func:`dbc_file_warnings`, shown with the log's data warnings),
as its bits would read as 0. The paths and sha256 of the files are kept
on the database as ``db.dctval_sources`` (a list of ``(path, sha256)``) so that decoding can
name them in its provenance and errors.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from functools import lru_cache
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

from dctval.core.errors import InputError

if TYPE_CHECKING:
    from cantools.database import Database

#: DBC-like formats cantools reads, by suffix.
DBC_SUFFIXES = (".dbc", ".kcd", ".sym", ".arxml", ".xml")

PathArg = str | PathLike[str]

_LINE_RE = re.compile(r"line (\d+), column (\d+)")
_BO = re.compile(r"BO_\s+(?P<id>\d+)\s+(?P<name>\w+)\s*:\s*(?P<length>\d+)\s+\S+\s*$")
_SG = re.compile(r"SG_\s+(?P<name>\w+)\s*(?:M|m\d+M?)?\s*:\s*(?P<start>\d+)\|(?P<length>\d+)"
                 r"@(?P<order>[01])[+-]\s*\([^,()]+,[^,()]+\)\s*\[[^|\]]*\|[^|\]]*\]\s*"
                 r"\"[^\"]*\"\s*.*$")


def file_sha256(path: PathArg, chunk: int = 1 << 20) -> str:
    """SHA-256 hex digest of a file's bytes, read in ``chunk``-byte blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while block := handle.read(chunk):
            digest.update(block)
    return digest.hexdigest()


def _parse_error(path: Path, exc: Exception) -> InputError:
    """Turn cantools' UnsupportedDatabaseFormatError into one line with the position."""
    inner = None
    for attr in ("e_dbc", "e_kcd", "e_sym", "e_arxml", "e_cdd"):
        candidate = getattr(exc, attr, None)
        if candidate is not None:
            inner = candidate
            break
    line = getattr(inner, "line", None)
    column = getattr(inner, "column", None)
    text = str(inner if inner is not None else exc)
    if line is None:
        match = _LINE_RE.search(text)
        if match:
            line, column = int(match.group(1)), int(match.group(2))
    position = f"line {line}" if line is not None else None
    if position and column is not None:
        position += f", column {column}"
    problem = "DBC syntax error"
    snippet = text.split(": ", 1)[1] if ": " in text and line is not None else text
    snippet = snippet.strip().replace("\n", " ")
    if snippet:
        problem += f" near {snippet[:120]}"
    return InputError(path, problem, position)


def _signal_bits(start: int, length: int, little_endian: bool) -> int:
    """One past the last payload bit a signal uses, counted from byte 0 [bits]."""
    if little_endian:
        return start + length
    # big endian (Motorola): start is the MSB in DBC sawtooth numbering
    return (start // 8) * 8 + (7 - start % 8) + length


def scan_dbc(path: PathArg) -> tuple[list[InputError], list[str]]:
    """Scan a ``.dbc`` file's message and signal lines for damage cantools lets through.

    Returns
    -------
    errors, warnings
        Errors (as :class:`InputError` naming the line): a signal name used twice in one
        message; a last ``BO_`` / ``SG_`` line that does not parse or lacks its line break
        (the file was cut off inside a message). A cut exactly at a line boundary leaves a
        valid DBC and cannot be told. Warnings, as
        ``"<file>:line <n>: <problem>"``: a signal reaching beyond its message's length.
    """
    path = Path(path)
    errors: list[InputError] = []
    warnings: list[str] = []
    text = path.read_bytes().decode("utf-8", errors="replace")
    lines = text.splitlines()
    last = max((i for i, line in enumerate(lines, 1) if line.strip()), default=0)
    message = None  # (name, length [bytes], {signal name: line})
    for number, raw in enumerate(lines, 1):
        line = raw.strip()
        if line.startswith("BO_ ") or line == "BO_":
            bo = _BO.match(line)
            if bo is None:
                if number == last:  # elsewhere a syntax error, for cantools to report
                    errors.append(InputError(path, f"incomplete message definition "
                                             f"{line[:60]!r} (file cut off?)", f"line {number}"))
                message = None
                continue
            message = (bo.group("name"), int(bo.group("length")), {})
        elif line.startswith("SG_ ") or line == "SG_":
            sg = _SG.match(line)
            if sg is None:
                if number == last:
                    errors.append(InputError(path, f"incomplete signal definition "
                                             f"{line[:60]!r} (file cut off?)", f"line {number}"))
                continue
            if message is None:
                continue  # cantools reports a signal outside a message
            name, length, seen = message
            signal = sg.group("name")
            if signal in seen:
                errors.append(InputError(path, f"signal {signal} defined twice in message "
                                         f"{name} (first on line {seen[signal]})",
                                         f"line {number}"))
            seen.setdefault(signal, number)
            end = _signal_bits(int(sg.group("start")), int(sg.group("length")),
                               sg.group("order") == "1")
            if end > 8 * length:
                warnings.append(f"{path}:line {number}: signal {signal} of message {name} "
                                f"needs {(end + 7) // 8} bytes, the message has {length}: its "
                                "bits past the message are missing")
        elif line and not line.startswith(("SG_", "BO_")):
            message = None if not raw[:1].isspace() else message
    if text and not text.endswith(("\n", "\r")) and lines and \
            lines[-1].strip().startswith(("BO_", "SG_")) and not errors:
        errors.append(InputError(path, "the file ends inside a message definition without "
                                 "a line break (file cut off?)", f"line {len(lines)}"))
    return errors, warnings


@lru_cache(maxsize=64)
def _cached_scan(path: str, sha256: str) -> tuple[str, ...]:
    try:
        return tuple(scan_dbc(path)[1])
    except OSError:
        return ()


def dbc_file_warnings(path: PathArg, sha256: str = "") -> list[str]:
    """The warnings of :func:`scan_dbc` for a ``.dbc`` file (cached by path and sha256).

    Empty for other database formats and for a file that is gone.
    """
    if Path(path).suffix.lower() != ".dbc":
        return []
    return list(_cached_scan(str(path), sha256))


def _load_one(path: Path, strict: bool):
    import cantools

    if not path.is_file():
        raise InputError(path, "DBC file not found")
    if path.suffix.lower() not in DBC_SUFFIXES:
        raise InputError(path, f"unsupported database suffix {path.suffix!r}; supported: "
                         + ", ".join(DBC_SUFFIXES))
    try:
        db = cantools.database.load_file(str(path), strict=strict)
    except cantools.database.UnsupportedDatabaseFormatError as exc:
        raise _parse_error(path, exc) from None
    except UnicodeDecodeError as exc:
        raise InputError(path, f"not a text DBC file ({exc.reason})",
                         f"byte {exc.start}") from None
    except cantools.database.Error as exc:
        raise InputError(path, f"invalid database: {exc}") from None
    if path.suffix.lower() == ".dbc":  # what cantools let through
        try:
            errors, _ = scan_dbc(path)
        except OSError as exc:
            raise InputError(path, f"cannot read DBC: {exc.strerror or exc}") from None
        if errors:
            raise errors[0]
    return db


def _message_key(message) -> tuple[int, bool]:
    return int(message.frame_id), bool(message.is_extended_frame)


def _same_layout(a, b) -> bool:
    def sig(m) -> list[tuple]:
        return [(s.name, s.start, s.length, s.byte_order, s.is_signed, s.scale, s.offset,
                 s.is_float, s.multiplexer_ids, s.multiplexer_signal) for s in m.signals]

    return a.name == b.name and a.length == b.length and sig(a) == sig(b)


def load_dbc(path: PathArg | Sequence[PathArg], *, strict: bool = False) -> Database:
    """Load one DBC, or several merged into one database.

    Parameters
    ----------
    path
        A DBC path or a list of them (e.g. the rig DBC and the vehicle DBC).
    strict
        cantools' strict mode: reject overlapping signals and signals outside the message.
        Off by default, as real vehicle DBCs often overlap.

    Returns
    -------
    cantools.database.can.Database
        The merged database; ``db.dctval_sources`` lists ``(path, sha256)`` of every file.

    Raises
    ------
    InputError
        File missing, unsupported suffix, syntax error (with its line and column), or the
        same frame id defined differently in two files.
    """
    import cantools

    paths = [Path(path)] if isinstance(path, (str, PathLike)) else [Path(p) for p in path]
    if not paths:
        raise InputError(None, "no DBC file given")
    merged = cantools.database.can.Database(strict=strict)
    owners: dict[tuple[int, bool], tuple[Path, object]] = {}
    sources = []
    for p in paths:
        db = _load_one(p, strict)
        for message in db.messages:
            key = _message_key(message)
            if key in owners:
                first_path, first = owners[key]
                if _same_layout(first, message):
                    continue
                raise InputError(
                    p, f"message {message.name} (id 0x{key[0]:X}) is also defined as "
                    f"{first.name} in {first_path}; the DBCs disagree about this frame id")
            owners[key] = (p, message)
            merged.messages.append(message)
        for node in db.nodes:
            if all(n.name != node.name for n in merged.nodes):
                merged.nodes.append(node)
        sources.append((str(p), file_sha256(p)))
    merged.refresh()
    merged.dctval_sources = sources
    return merged


def dbc_sources(dbc: Database) -> list[tuple[str, str]]:
    """``(path, sha256)`` of the files a database came from (empty when built in code)."""
    return list(getattr(dbc, "dctval_sources", []) or [])


def dbc_label(dbc: Database) -> str:
    """The DBC file name(s) for messages: ``"rig.dbc + vehicle.dbc"`` or ``"<DBC>"``."""
    sources = dbc_sources(dbc)
    return " + ".join(s[0] for s in sources) if sources else "<DBC>"
