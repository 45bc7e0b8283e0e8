"""Seeded mutants of valid CAN logs and the oracle that judges how a reader took each one.

Shared by ``tests/io/test_fuzz_readers.py`` (a few hundred mutants per format, in the suite)
and ``benchmarks/fuzz_readers.py`` (longer runs; it adds ``tests/io`` to ``sys.path``).

An original log of every format is written with python-can's own writer; each mutant is that
file damaged by one seeded operator (bit flips, truncations, insertions, deletions, bogus sizes
and counts, garbage lines, NaN/inf times, out-of-range fields; for BLF also inside a
container, re-deflated so that the damage reaches the object parser). The oracle
(:func:`judge`) reads the mutant with :func:`dctval.io.readers.read_frames` and sorts it:

``error``      an :class:`~dctval.core.errors.InputError` (a one-line exit 2): fine;
``warned``     frames read and at least one data warning: fine;
``clean``      frames read, no warning, and no frame lost (as many as the original): fine;
``hidden``     frames lost without a warning, but the mutant is itself a valid log of
               fewer frames (a text log cut at a line boundary, a whole frame line deleted,
               two lines merged into one valid line: no reader can tell): counted apart,
               not a failure;
``silent``     frames lost (fewer than the original) or impossible values kept (NaN/inf
               times) without any warning: a failure;
``crash``      any other exception (an exit 3): a failure;
``memory``     the read allocated more than the bound (tracemalloc peak): a failure.
"""

from __future__ import annotations

import collections
import re
import struct
import tracemalloc
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import can
import numpy as np

from dctval.core.errors import InputError

#: Formats fuzzed, by suffix.
FORMATS = ("blf", "asc", "trc", "log", "mf4")
#: Frames of each original log.
N_FRAMES = 120
#: Peak of traced allocations a read of a small mutant may reach [bytes].
MEMORY_BOUND = 96 << 20
#: Outcomes that fail the fuzz test.
FAILURES = ("silent", "crash", "memory")


def original_messages(seed: int = 0, n: int = N_FRAMES) -> list[can.Message]:
    """Classic data frames every writer can store: 11/29-bit ids, 0-8 bytes, 2 channels."""
    rng = np.random.default_rng(seed)
    t = 1_700_000_000.25
    out = []
    for _ in range(n):
        t += float(rng.uniform(0.0005, 0.002))
        extended = bool(rng.integers(0, 4) == 0)
        out.append(can.Message(
            timestamp=t, is_extended_id=extended, channel=int(rng.integers(0, 2)),
            arbitration_id=int(rng.integers(0, 1 << 29 if extended else 0x800)),
            data=rng.integers(0, 256, int(rng.integers(0, 9)), dtype=np.uint8).tobytes()))
    return out


def write_original(fmt: str, folder: Path, seed: int = 0) -> Path:
    """An original log of ``fmt`` written by python-can."""
    path = folder / f"original_{seed}.{fmt}"
    with can.Logger(path) as writer:
        for msg in original_messages(seed):
            writer.on_message_received(msg)
    return path


# --- mutation operators -------------------------------------------------------------------

Mutator = Callable[[bytes, np.random.Generator], bytes]

#: Values written over a size or count field.
BOGUS_U32 = (0, 1, 15, 16, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 0x00100000, 0x10000000)
BOGUS_U64 = (0, 1, 1 << 40, (1 << 63) - 1, (1 << 64) - 1, 1 << 32)


def _offset(data: bytes, rng: np.random.Generator) -> int:
    return int(rng.integers(0, max(1, len(data))))


def bit_flips(data: bytes, rng: np.random.Generator) -> bytes:
    out = bytearray(data)
    for _ in range(int(rng.integers(1, 9))):
        k = _offset(data, rng)
        out[k] ^= 1 << int(rng.integers(0, 8))
    return bytes(out)


def truncate(data: bytes, rng: np.random.Generator) -> bytes:
    return data[:_offset(data, rng)]


def insert_bytes(data: bytes, rng: np.random.Generator) -> bytes:
    k = _offset(data, rng)
    return data[:k] + rng.integers(0, 256, int(rng.integers(1, 65)), dtype=np.uint8).tobytes() \
        + data[k:]


def delete_bytes(data: bytes, rng: np.random.Generator) -> bytes:
    k = _offset(data, rng)
    return data[:k] + data[k + int(rng.integers(1, 257)):]


def bogus_u32(data: bytes, rng: np.random.Generator) -> bytes:
    out = bytearray(data)
    k = _offset(data, rng) & ~3
    if k + 4 <= len(out):
        out[k:k + 4] = struct.pack("<I", BOGUS_U32[int(rng.integers(0, len(BOGUS_U32)))])
    return bytes(out)


def bogus_u64(data: bytes, rng: np.random.Generator) -> bytes:
    out = bytearray(data)
    k = _offset(data, rng) & ~7
    if k + 8 <= len(out):
        out[k:k + 8] = struct.pack("<Q", BOGUS_U64[int(rng.integers(0, len(BOGUS_U64)))])
    return bytes(out)


# BLF: damage where the parser looks (object headers), also inside a container.

_LOBJ = re.compile(b"LOBJ")


def _blf_object_field(data: bytes, rng: np.random.Generator) -> bytes:
    """A bogus size, type or header field on one object of an object stream."""
    starts = [m.start() for m in _LOBJ.finditer(data)]
    if not starts:
        return bit_flips(data, rng)
    k = starts[int(rng.integers(0, len(starts)))]
    out = bytearray(data)
    field = int(rng.integers(0, 4))
    if field == 0 and k + 12 <= len(out):    # object size
        out[k + 8:k + 12] = struct.pack("<I", BOGUS_U32[int(rng.integers(0, len(BOGUS_U32)))])
    elif field == 1 and k + 16 <= len(out):  # object type: undefined, other bus, data lost
        # (not a metadata type such as APP_TEXT: a CAN logger's metadata is counted without
        # a warning by design, see dctval.io.blf)
        out[k + 12:k + 16] = struct.pack("<I", int(rng.choice([0, 11, 26, 33, 71, 125, 200,
                                                               9999, 0xFFFFFFFF])))
    elif field == 2 and k + 8 <= len(out):   # header size / version
        out[k + 4:k + 8] = struct.pack("<HH", int(rng.integers(0, 64)), int(rng.integers(0, 5)))
    else:                                    # the signature itself
        out[k + int(rng.integers(0, 4))] ^= 0x20
    return bytes(out)


def _containers(data: bytes) -> list[tuple[int, int]]:
    """(offset, size) of the top-level LOG_CONTAINER objects of a valid BLF file."""
    out = []
    pos = struct.unpack_from("<I", data, 4)[0]
    while pos + 32 <= len(data) and data[pos:pos + 4] == b"LOBJ":
        size, obj_type = struct.unpack_from("<II", data, pos + 8)
        if obj_type == 10:
            out.append((pos, size))
        pos += size + size % 4
    return out


def blf_inner(data: bytes, rng: np.random.Generator) -> bytes:
    """Damage one container's object stream, then deflate it again (valid zlib)."""
    containers = _containers(data)
    if not containers:
        return bit_flips(data, rng)
    pos, size = containers[int(rng.integers(0, len(containers)))]
    method, declared = struct.unpack_from("<H6xI", data, pos + 16)
    payload = data[pos + 32:pos + size]
    try:
        stream = zlib.decompress(payload) if method == 2 else payload
    except zlib.error:
        return bit_flips(data, rng)
    op = int(rng.integers(0, 4))
    if op == 0:
        stream = _blf_object_field(stream, rng)
    elif op == 1:
        stream = bit_flips(stream, rng)
    elif op == 2:
        stream = insert_bytes(stream, rng)
    else:
        stream = delete_bytes(stream, rng)
    new_payload = zlib.compress(stream) if method == 2 else stream
    new_size = 32 + len(new_payload)
    obj = (data[pos:pos + 8] + struct.pack("<II", new_size, 10)
           + struct.pack("<H6xI4x", method, len(stream)) + new_payload
           + b"\0" * (new_size % 4))
    return data[:pos] + obj + data[pos + size + size % 4:]


def blf_declared(data: bytes, rng: np.random.Generator) -> bytes:
    """A bogus declared size: a container's object size or uncompressed size, or a header
    count."""
    containers = _containers(data)
    out = bytearray(data)
    which = int(rng.integers(0, 3))
    value = struct.pack("<I", BOGUS_U32[int(rng.integers(0, len(BOGUS_U32)))])
    if which == 0 and containers:
        pos, _ = containers[int(rng.integers(0, len(containers)))]
        out[pos + 8:pos + 12] = value
    elif which == 1 and containers:
        pos, _ = containers[int(rng.integers(0, len(containers)))]
        out[pos + 24:pos + 28] = value
    else:  # file header: header size, file size, uncompressed size, object count
        at = int(rng.choice([4, 16, 24, 32]))
        out[at:at + 4] = value
    return bytes(out)


# Text formats: damage line by line.

def _lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)


def _frame_lines(lines: list[bytes]) -> list[int]:
    """Indices of the lines that look like frames (start with a digit or '(' after blanks)."""
    return [i for i, line in enumerate(lines)
            if re.match(rb"\s*(\(|\d)", line) and b"date" not in line.lower()]


def truncate_at_line(data: bytes, rng: np.random.Generator) -> bytes:
    lines = _lines(data)
    return b"".join(lines[:int(rng.integers(0, len(lines)))])


GARBAGE = (b"this is no frame\n", b"\x00\x01\x02garbage\n", b"1.5 junk junk junk\n",
           b"#\n", b"(1700000000.5) \n", b")()(\n", b"12345\n", b"Rx Rx Rx\n",
           b"ERROR\n", b"\xff\xfe\n")


def garbage_line(data: bytes, rng: np.random.Generator) -> bytes:
    lines = _lines(data)
    k = int(rng.integers(0, len(lines) + 1))
    return b"".join(lines[:k] + [GARBAGE[int(rng.integers(0, len(GARBAGE)))]] + lines[k:])


def nan_time(data: bytes, rng: np.random.Generator) -> bytes:
    """A frame line's time replaced with nan / inf / -inf / 1e400."""
    lines = _lines(data)
    frames = _frame_lines(lines)
    if not frames:
        return garbage_line(data, rng)
    i = frames[int(rng.integers(0, len(frames)))]
    word = [b"nan", b"inf", b"-inf", b"1e400", b"NaN", b"infinity"][int(rng.integers(0, 6))]
    lines[i] = re.sub(rb"-?\d+\.\d+", word, lines[i], count=1)
    return b"".join(lines)


def out_of_range(data: bytes, rng: np.random.Generator) -> bytes:
    """One token of a frame line replaced with an id, channel or DLC that does not fit."""
    lines = _lines(data)
    frames = _frame_lines(lines)
    if not frames:
        return garbage_line(data, rng)
    i = frames[int(rng.integers(0, len(frames)))]
    tokens = lines[i].split(b" ")
    spots = [j for j, tok in enumerate(tokens) if tok.strip()]
    j = spots[int(rng.integers(1, len(spots)))] if len(spots) > 1 else spots[0]
    value = [b"1FFFFFFFFx", b"FFFFFFFFFF", b"can99999999999", b"99999999999", b"300",
             b"-1", b"1FFFFFFFFF#00"][int(rng.integers(0, 7))]
    tokens[j] = value + (b"\n" if tokens[j].endswith(b"\n") else b"")
    lines[i] = b" ".join(tokens)
    return b"".join(lines)


def delete_line(data: bytes, rng: np.random.Generator) -> bytes:
    lines = _lines(data)
    if len(lines) < 2:
        return data
    k = int(rng.integers(0, len(lines)))
    return b"".join(lines[:k] + lines[k + 1:])


def duplicate_line(data: bytes, rng: np.random.Generator) -> bytes:
    lines = _lines(data)
    k = int(rng.integers(0, len(lines)))
    return b"".join(lines[:k + 1] + lines[k:])


#: Operators per format family.
BINARY_OPS: dict[str, Mutator] = {"bit_flips": bit_flips, "truncate": truncate,
                                  "insert_bytes": insert_bytes, "delete_bytes": delete_bytes,
                                  "bogus_u32": bogus_u32, "bogus_u64": bogus_u64}
BLF_OPS: dict[str, Mutator] = {**BINARY_OPS, "blf_inner": blf_inner,
                               "blf_declared": blf_declared,
                               "blf_object_field": _blf_object_field}
TEXT_OPS: dict[str, Mutator] = {"bit_flips": bit_flips, "truncate": truncate,
                                "truncate_at_line": truncate_at_line,
                                "insert_bytes": insert_bytes, "delete_bytes": delete_bytes,
                                "garbage_line": garbage_line, "nan_time": nan_time,
                                "out_of_range": out_of_range, "delete_line": delete_line,
                                "duplicate_line": duplicate_line}


def operators(fmt: str) -> dict[str, Mutator]:
    """The mutation operators of ``fmt``."""
    if fmt == "blf":
        return BLF_OPS
    if fmt == "mf4":
        return BINARY_OPS
    return TEXT_OPS


def mutants(original: bytes, fmt: str, n: int, seed: int):
    """``n`` seeded ``(index, operator name, mutant bytes)`` of ``original``."""
    ops = operators(fmt)
    names = sorted(ops)
    rng = np.random.default_rng([seed, FORMATS.index(fmt)])
    for i in range(n):
        name = names[int(rng.integers(0, len(names)))]
        yield i, name, ops[name](original, rng)


# --- the oracle ------------------------------------------------------------------------

@dataclass
class Verdict:
    """How a reader took one mutant."""

    outcome: str
    frames: int = 0
    detail: str = ""
    peak: int = 0  # traced allocation peak [bytes]


def _is_hidden(fmt: str, original: bytes, mutant: bytes, lost: int) -> bool:
    """Whether a text mutant is itself a valid log of fewer frames, so that no reader can
    tell the loss: whole lines removed (a cut at a line boundary, a deleted line, a deletion
    that merged two lines into one valid line), at least as many as the frames lost."""
    if fmt not in ("asc", "trc", "log"):
        return False
    before = collections.Counter(line.strip() for line in original.splitlines()
                                 if line.strip())
    after = collections.Counter(line.strip() for line in mutant.splitlines() if line.strip())
    removed = sum((before - after).values())
    added = sum((after - before).values())
    return 0 < lost <= removed - added


def judge(path: Path, fmt: str, op: str, original: bytes, original_frames: int, *,
          memory: bool = True) -> Verdict:
    """Read the mutant at ``path`` and classify the outcome (see the module docstring)."""
    from dctval.io.readers import read_frames

    try:
        from dctval.io.data_warnings import reader_warnings
    except ImportError:  # a dctval before issue 11 (the "before" run of docs/fuzzing.md)
        from dctval.io.data_warnings import READER_WARNINGS

        def reader_warnings(path, counts, first, problems, frames=None):  # type: ignore
            return [name for name in READER_WARNINGS if counts.get(name)]

    if memory:
        tracemalloc.start()
    try:
        table = read_frames(path, progress=False)
    except InputError as exc:
        return Verdict("error", detail=str(exc)[:200], peak=_peak(memory))
    except Exception as exc:  # noqa: BLE001 - the oracle sorts every other exception as a crash
        return Verdict("crash", detail=f"{type(exc).__name__}: {exc}"[:300], peak=_peak(memory))
    peak = _peak(memory)
    report = table.report
    warnings = reader_warnings(report.path, report.counts, report.first, report.problems,
                               len(table))
    n = len(table)
    if memory and peak > MEMORY_BOUND:
        return Verdict("memory", n, f"traced peak {peak / 2**20:.0f} MiB", peak)
    if warnings:
        return Verdict("warned", n, warnings[0][:200], peak)
    finite = bool(np.isfinite(table.timestamp).all()) if n else True
    if n < original_frames or not finite:
        mutant = path.read_bytes()
        if finite and _is_hidden(fmt, original, mutant, original_frames - n):
            return Verdict("hidden", n, f"{original_frames - n} frames fewer", peak)
        what = f"{original_frames - n} of {original_frames} frames lost" if finite else \
            "non-finite timestamps kept"
        return Verdict("silent", n, what, peak)
    return Verdict("clean", n, "", peak)


def _peak(memory: bool) -> int:
    if not memory:
        return 0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak

