"""A container inflates to the same payload and status with libdeflate as with zlib alone.

:func:`dctval.io.blf_containers.inflate` takes libdeflate's one-call path where the
``deflate`` package is present and falls back to zlib for whatever it refuses; the result
must not depend on which one ran, for genuine containers and for damaged ones alike.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from blf_damage import can_objects

from dctval.io import blf_containers
from dctval.io.blf_containers import MAX_CONTAINER, NO_COMPRESSION, ZLIB_DEFLATE, Container, inflate

pytestmark = pytest.mark.skipif(blf_containers._fast_inflate is None,
                                reason="the deflate package (libdeflate) is not installed")


def _container(stream: bytes, declared: int, method: int = ZLIB_DEFLATE) -> tuple[bytes,
                                                                                  Container]:
    """``stream`` behind 8 bytes of other content, as a container of the file."""
    content = b"\xaa" * 8 + stream
    return content, Container(offset=0, method=method, size=declared, start=8,
                              end=len(content), truncated=False)


def _both(content: bytes, c: Container, monkeypatch) -> tuple[tuple, tuple]:
    fast = inflate(content, c)
    with monkeypatch.context() as m:
        m.setattr(blf_containers, "_fast_inflate", None)
        slow = inflate(content, c)
    return fast, slow


def _mutants(seed: int, n: int):
    """(label, zlib stream, declared size): genuine containers, then damaged ones."""
    rng = np.random.default_rng(seed)
    raw = can_objects(2700, seed)  # a python-can sized container: 2700 objects of 48 bytes
    good = zlib.compress(raw, 6)
    yield "genuine", good, len(raw)
    yield "declared larger", good, len(raw) + 4096
    yield "declared smaller", good, len(raw) - 1
    yield "declared zero", good, 0
    yield "declared beyond the cap", good, MAX_CONTAINER + 1
    yield "trailing bytes", good + b"\0" * 7, len(raw)
    yield "empty", b"", len(raw)
    yield "level 1", zlib.compress(raw, 1), len(raw)
    bomb = zlib.compress(b"\0" * (MAX_CONTAINER + 1024), 9)
    yield "zip bomb, declared at the cap", bomb, MAX_CONTAINER
    for i in range(n):
        stream = bytearray(good)
        kind = i % 4
        if kind == 0:  # truncated
            stream = stream[:int(rng.integers(1, len(stream)))]
        elif kind == 1:  # bit flips
            for _ in range(int(rng.integers(1, 4))):
                stream[int(rng.integers(0, len(stream)))] ^= 1 << int(rng.integers(0, 8))
        elif kind == 2:  # a byte run overwritten
            at = int(rng.integers(0, len(stream) - 16))
            stream[at:at + 16] = rng.integers(0, 256, 16, dtype=np.uint8).tobytes()
        else:  # the checksum damaged only
            stream[-1] ^= 0x40
        yield f"mutant {i} (kind {kind})", bytes(stream), len(raw)


@pytest.mark.parametrize("seed", [0, 1])
def test_libdeflate_and_zlib_give_the_same_payload_and_status(seed, monkeypatch) -> None:
    statuses = set()
    for label, stream, declared in _mutants(seed, 120):
        content, c = _container(stream, declared)
        (fast_payload, fast_status), (slow_payload, slow_status) = _both(content, c,
                                                                          monkeypatch)
        assert fast_status == slow_status, label
        assert fast_payload == slow_payload, label
        statuses.add(fast_status)
    # the mutants reach every outcome of a zlib container
    assert statuses == {"ok", "short", "corrupt", "oversized"}


def test_the_fast_path_runs_for_genuine_containers(monkeypatch) -> None:
    """libdeflate, not the fallback, inflates a genuine container (else the speed-up is
    gone without a failing test)."""
    calls = []
    real = blf_containers._fast_inflate
    monkeypatch.setattr(blf_containers, "_fast_inflate",
                        lambda data, size: calls.append(size) or real(data, size))
    raw = can_objects(100)
    content, c = _container(zlib.compress(raw), len(raw))
    assert inflate(content, c) == (raw, "ok")
    assert calls == [len(raw)]


def test_uncompressed_and_unknown_methods_are_untouched(monkeypatch) -> None:
    raw = can_objects(10)
    content, c = _container(raw, len(raw), NO_COMPRESSION)
    assert _both(content, c, monkeypatch) == ((raw, "ok"), (raw, "ok"))
    content, c = _container(zlib.compress(raw), len(raw), method=5)
    assert _both(content, c, monkeypatch) == ((None, "unsupported"), (None, "unsupported"))
