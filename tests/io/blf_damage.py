"""Damaged BLF files built byte by byte: the attacks of issue 11 (items 4 and 5).

Shared by the reader tests and ``benchmarks/fuzz_readers.py`` (which adds ``tests/io`` to
``sys.path``). Every builder is deterministic: a seed or no randomness at all.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
from can.io.blf import (
    FILE_HEADER_SIZE,
    FILE_HEADER_STRUCT,
    LOG_CONTAINER_STRUCT,
    OBJ_HEADER_BASE_STRUCT,
    timestamp_to_systemtime,
)
from can_fixtures import START

#: One CAN_MESSAGE object with a v1 header: 16 + 16 header, 16 body [bytes].
CAN_OBJECT = 48
#: python-can's and Vector's container size (uncompressed) [bytes].
CONTAINER = 128 * 1024


def can_objects(n: int, seed: int = 0, *, ids: int = 10, start_ns: int = 0) -> bytes:
    """``n`` CAN_MESSAGE objects (v1 header, 1 ns timestamps 1 ms apart, 8 random bytes)."""
    rng = np.random.default_rng(seed)
    rec = np.zeros(n, dtype=[("sig", "S4"), ("hsize", "<u2"), ("hver", "<u2"),
                             ("size", "<u4"), ("type", "<u4"), ("flags", "<u4"),
                             ("client", "<u2"), ("over", "<u2"), ("ts", "<u8"),
                             ("channel", "<u2"), ("fl", "u1"), ("dlc", "u1"), ("id", "<u4"),
                             ("data", "u1", (8,))])
    assert rec.itemsize == CAN_OBJECT
    rec["sig"] = b"LOBJ"
    rec["hsize"] = 32
    rec["hver"] = 1
    rec["size"] = CAN_OBJECT
    rec["type"] = 1
    rec["flags"] = 2
    rec["ts"] = start_ns + np.arange(n, dtype=np.uint64) * 1_000_000
    rec["channel"] = 1
    rec["dlc"] = 8
    rec["id"] = 0x100 + rng.integers(0, ids, n)
    rec["data"] = rng.integers(0, 256, (n, 8), dtype=np.uint8)
    return rec.tobytes()


def container(raw: bytes, *, declared: int | None = None, level: int = 1) -> bytes:
    """One zlib ``LOG_CONTAINER`` object holding ``raw`` (its declared uncompressed size
    ``declared``, default the true one)."""
    payload = zlib.compress(raw, level)
    return container_of(payload, len(raw) if declared is None else declared)


def container_of(payload: bytes, declared: int, method: int = 2) -> bytes:
    """A ``LOG_CONTAINER`` object around an already compressed ``payload``."""
    size = OBJ_HEADER_BASE_STRUCT.size + LOG_CONTAINER_STRUCT.size + len(payload)
    return (OBJ_HEADER_BASE_STRUCT.pack(b"LOBJ", 16, 1, size, 10)
            + LOG_CONTAINER_STRUCT.pack(method, declared) + payload + b"\x00" * (size % 4))


def blf_bytes(containers: list[bytes], objects: int) -> bytes:
    """File header (declaring ``objects`` objects) followed by ``containers``."""
    body = b"".join(containers)
    header = FILE_HEADER_STRUCT.pack(b"LOGG", FILE_HEADER_SIZE, 5, 0, 0, 0, 2, 6, 8, 1,
                                     FILE_HEADER_SIZE + len(body), 0, objects, 0,
                                     *timestamp_to_systemtime(START),
                                     *timestamp_to_systemtime(START + 10))
    return header + b"\x00" * (FILE_HEADER_SIZE - FILE_HEADER_STRUCT.size) + body


def stream_file(path: Path, stream: bytes, objects: int, chunk: int = CONTAINER) -> Path:
    """Write an object stream cut into containers of ``chunk`` bytes as a BLF file."""
    path.write_bytes(blf_bytes([container(stream[k:k + chunk])
                                for k in range(0, len(stream), chunk)], objects))
    return path


def declared_huge(path: Path, containers: int = 4) -> Path:
    """Issue 11 item 4: a ~1 KB file whose containers each declare 0xFFFFFFFF bytes.

    Each container really holds 5 CAN frames, so the file is valid apart from the sizes.
    """
    parts = [container(can_objects(5, seed=k, start_ns=k * 5_000_000), declared=0xFFFFFFFF)
             for k in range(containers)]
    path.write_bytes(blf_bytes(parts, 5 * containers))
    return path


def zeros_bomb(path: Path, containers: int = 3, gib: float = 1.0) -> Path:
    """Issue 11 item 4: containers that inflate to ``gib`` GiB of zeros each (~1 MB apiece)."""
    block = bytes(16 << 20)
    total = int(gib * (1 << 30))
    deflater = zlib.compressobj(9)
    parts = []
    for _ in range(total // len(block)):
        parts.append(deflater.compress(block))
    parts.append(deflater.flush())
    payload = b"".join(parts)
    good = container(can_objects(10))
    path.write_bytes(blf_bytes([good] + [container_of(payload, total)] * containers, 10))
    return path


def corrupt_size_log(path: Path, n: int, *, corrupt_at: int = 10,
                     bogus_size: int = 0x7FFFFFF0) -> Path:
    """Issue 11 item 5: ``n`` frames in 128 KiB containers; object ``corrupt_at`` (in the
    first container) declares ``bogus_size`` bytes."""
    stream = bytearray(can_objects(n, seed=5))
    at = corrupt_at * CAN_OBJECT
    stream[at + 8: at + 12] = bogus_size.to_bytes(4, "little")
    return stream_file(path, bytes(stream), n)
