"""The decoding view of a DBC, kept in the user cache so that a warm run needs no cantools.

Decoding uses a small part of a cantools ``Database``: per message its name, frame id, kind
of id and length, and per signal its bit layout, conversion, range, unit, value table and
multiplexing. :func:`snapshot` copies exactly that into plain frozen dataclasses
(:class:`DbcView`, :class:`MessageView`, :class:`SignalView`, :class:`ConversionView`) with the
attribute names cantools uses, so every decoder (:func:`dctval.io.decode.decode`, the streamed
export, the long-log scan) takes either object and decodes bit for bit alike.

:func:`load_decoding_dbc` is :func:`dctval.io.dbc.load_dbc` through a cache: the view of a
set of DBC files is stored as JSON in the user cache folder
(:func:`dctval.core.kernel_cache.cache_root`, ``dbc/<key>.json``), keyed by the SHA-256 of
every file's bytes, their order and suffix, ``strict``, the cantools version and the digest
of the modules that parse and check a DBC (this one and :mod:`dctval.io.dbc`). A hit costs
one hash of each file and a JSON read; a miss, or a cache entry that does not read back,
loads through cantools as before (with every check and error of ``load_dbc``) and writes the
entry atomically. Importing cantools imports python-can and, through it, asammdf, pandas and
sympy (~0.5–1.7 s); a warm ``dctval decode`` of a BLF imports none of them.

Only successful loads are cached: a DBC with an error is parsed (and reported) every time.
The files' current paths, not the cached ones, are the view's ``dctval_sources``.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.encoding import dumps_cache

__all__ = ["ConversionView", "DbcView", "MessageView", "SignalView", "cache_file",
           "cache_folder", "load_decoding_dbc", "snapshot"]

#: Bumped when the stored layout changes.
SCHEMA = 1

PathArg = str | PathLike[str]


@dataclass(frozen=True)
class ConversionView:
    """A signal's raw → physical conversion, as cantools' conversion object has it.

    Attributes
    ----------
    scale, offset
        ``physical = raw * scale + offset`` in the signal's unit; ``int`` where the DBC wrote
        an integer (cantools then computes exactly in integers).
    is_float
        Whether the physical value is a float.
    choices
        The value table: raw value → its text, or ``None``.
    """

    scale: int | float
    offset: int | float
    is_float: bool
    choices: dict[int, str] | None = None


@dataclass(frozen=True)
class SignalView:
    """One signal of a message: what decoding needs of a cantools ``Signal``.

    Attributes
    ----------
    name, unit
        Its name and the DBC's unit text.
    start, length
        Start bit in the DBC's numbering and length [bit].
    byte_order
        ``"little_endian"`` or ``"big_endian"``.
    is_signed, is_float
        Raw two's complement; raw IEEE 754 float.
    conversion
        :class:`ConversionView`.
    minimum, maximum
        The DBC's physical range, or ``None``.
    is_multiplexer, multiplexer_ids, multiplexer_signal
        Whether it selects pages; the pages it is on and the signal that selects them.
    """

    name: str
    start: int
    length: int
    byte_order: str
    is_signed: bool
    is_float: bool
    conversion: ConversionView
    minimum: int | float | None = None
    maximum: int | float | None = None
    unit: str | None = None
    is_multiplexer: bool = False
    multiplexer_ids: tuple[int, ...] | None = None
    multiplexer_signal: str | None = None

    @property
    def scale(self) -> int | float:
        return self.conversion.scale

    @property
    def offset(self) -> int | float:
        return self.conversion.offset

    @property
    def choices(self) -> dict[int, str] | None:
        return self.conversion.choices


@dataclass(frozen=True)
class MessageView:
    """One message: what decoding needs of a cantools ``Message``.

    Attributes
    ----------
    name
        Its name.
    frame_id, is_extended_frame
        The arbitration id and whether it is a 29-bit one.
    length
        Its length [bytes].
    is_fd
        Whether it is a CAN FD frame.
    signals
        :class:`SignalView` in the DBC's order.
    cycle_time
        ``GenMsgCycleTime`` [ms], or ``None``.
    """

    name: str
    frame_id: int
    is_extended_frame: bool
    length: int
    signals: tuple[SignalView, ...]
    is_fd: bool = False
    cycle_time: int | None = None

    def get_signal_by_name(self, name: str) -> SignalView:
        for s in self.signals:
            if s.name == name:
                return s
        raise KeyError(name)


@dataclass
class DbcView:
    """The decoding view of one or several merged DBC files.

    Attributes
    ----------
    messages
        :class:`MessageView` in the merged database's order.
    dctval_sources
        ``(path, sha256)`` of every file, as ``load_dbc`` keeps them.
    """

    messages: list[MessageView]
    dctval_sources: list[tuple[str, str]] = field(default_factory=list)

    def get_message_by_name(self, name: str) -> MessageView:
        for m in self.messages:
            if m.name == name:
                return m
        raise KeyError(name)

    def get_message_by_frame_id(self, frame_id: int) -> MessageView:
        for m in self.messages:
            if m.frame_id == frame_id:
                return m
        raise KeyError(frame_id)


def _number(value: Any) -> int | float | None:
    if value is None or isinstance(value, (bool, int, float)):
        return value if not isinstance(value, bool) else int(value)
    return float(value)  # a Decimal or numpy number


def snapshot(db: Any) -> DbcView:
    """The :class:`DbcView` of a cantools ``Database`` (or of another view)."""
    messages = []
    for m in db.messages:
        signals = []
        for s in m.signals:
            c = s.conversion
            choices = ({int(k): str(v) for k, v in c.choices.items()} if c.choices else None)
            ids = None if s.multiplexer_ids is None else tuple(int(i) for i in s.multiplexer_ids)
            signals.append(SignalView(
                name=str(s.name), start=int(s.start), length=int(s.length),
                byte_order=str(s.byte_order), is_signed=bool(s.is_signed),
                is_float=bool(s.is_float),
                conversion=ConversionView(_number(c.scale), _number(c.offset),
                                          bool(c.is_float), choices),
                minimum=_number(s.minimum), maximum=_number(s.maximum),
                unit=None if s.unit is None else str(s.unit),
                is_multiplexer=bool(s.is_multiplexer), multiplexer_ids=ids,
                multiplexer_signal=None if s.multiplexer_signal is None
                else str(s.multiplexer_signal)))
        cycle = getattr(m, "cycle_time", None)
        messages.append(MessageView(str(m.name), int(m.frame_id), bool(m.is_extended_frame),
                                    int(m.length), tuple(signals), bool(m.is_fd),
                                    None if cycle is None else int(cycle)))
    sources = [(str(p), str(h)) for p, h in getattr(db, "dctval_sources", []) or []]
    return DbcView(messages, sources)


def _to_json(view: DbcView) -> str:
    data = asdict(view)
    data.pop("dctval_sources")
    for m in data["messages"]:
        for s in m["signals"]:
            choices = s["conversion"]["choices"]
            if choices is not None:  # JSON keys are text: keep the raw values as pairs
                s["conversion"]["choices"] = [[k, v] for k, v in choices.items()]
    return dumps_cache({"schema": SCHEMA, "messages": data["messages"]})


def _from_json(text: str, sources: list[tuple[str, str]]) -> DbcView:
    data = json.loads(text)
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ValueError("not a DBC view of this schema")
    messages = []
    for m in data["messages"]:
        signals = []
        for s in m["signals"]:
            c = s["conversion"]
            choices = None if c["choices"] is None else {int(k): str(v)
                                                         for k, v in c["choices"]}
            ids = s["multiplexer_ids"]
            signals.append(SignalView(**{**s, "conversion": ConversionView(
                c["scale"], c["offset"], bool(c["is_float"]), choices),
                "multiplexer_ids": None if ids is None else tuple(int(i) for i in ids)}))
        messages.append(MessageView(**{**m, "signals": tuple(signals)}))
    return DbcView(messages, sources)


def _code_digest() -> str:
    from dctval.core.kernel_cache import sources_digest

    here = Path(__file__).resolve()
    return sources_digest([here, here.with_name("dbc.py")])[:16]


def cache_folder() -> Path:
    """Where the entries live: ``dbc/`` in :func:`dctval.core.kernel_cache.cache_root`."""
    from dctval.core.kernel_cache import cache_root

    return cache_root() / "dbc"


def cache_file(hashes: Sequence[tuple[str, str]], strict: bool) -> Path:
    """The cache entry of DBC files with these ``(suffix, sha256)`` in this order."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        cantools_version = version("cantools")
    except PackageNotFoundError:
        cantools_version = "?"
    key = hashlib.sha256(dumps_cache([SCHEMA, list(hashes), bool(strict), cantools_version,
                                     _code_digest()]).encode()).hexdigest()[:32]
    return cache_folder() / f"{key}.json"


def load_decoding_dbc(path: PathArg | Sequence[PathArg], *, strict: bool = False,
                      cache: bool = True) -> DbcView:
    """:func:`dctval.io.dbc.load_dbc` as a :class:`DbcView`, through the user cache.

    Parameters
    ----------
    path
        A DBC path or a list of them, merged in this order.
    strict
        cantools' strict mode (see ``load_dbc``).
    cache
        Read and write the cache; ``False`` always parses (and writes nothing).

    Raises
    ------
    InputError
        As ``load_dbc``: a missing file, an unsupported suffix, a syntax error, DBCs that
        disagree.
    """
    from dctval.io.dbc import file_sha256, load_dbc

    paths = [Path(path)] if isinstance(path, (str, PathLike)) else [Path(p) for p in path]
    entry = None
    if cache and paths and all(p.is_file() for p in paths):
        try:
            sources = [(str(p), file_sha256(p)) for p in paths]
        except OSError:
            sources = None  # unreadable: load_dbc names the file and the problem
        if sources is not None:
            entry = cache_file([(p.suffix.lower(), h) for p, (_, h) in zip(paths, sources)],
                               strict)
            try:
                return _from_json(entry.read_text(encoding="utf-8"), sources)
            except (OSError, ValueError, KeyError, TypeError, AttributeError):
                pass  # no entry yet, or one that does not read back: parse
    view = snapshot(load_dbc(paths, strict=strict))
    if entry is not None:
        _store(entry, view)
    return view


def _store(entry: Path, view: DbcView) -> None:
    """Write the cache entry atomically; a cache that cannot be written is no error."""
    from dctval.core.atomic import write_text

    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        write_text(entry, _to_json(view), durable=False)
    except OSError:
        pass
    else:
        _prune(entry.parent, keep=entry)


#: Cache entries kept (the newest); older ones are deleted when a new one is written.
MAX_ENTRIES = 64


def _prune(folder: Path, keep: Path) -> None:
    try:
        entries = sorted(folder.glob("*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in entries[MAX_ENTRIES:]:
        if old != keep:
            try:
                os.remove(old)
            except OSError:
                pass
