"""Fuzz every reader with seeded mutants: no crash, no silent loss, bounded memory.

Each format's original log (python-can's writer) is damaged a few hundred times by the seeded
operators of ``fuzz_mutants.py`` and read back; :func:`fuzz_mutants.judge` sorts each read.
A crash (any exception but ``InputError``), a silent loss (fewer frames than the original, or
NaN/inf times, without a data warning) or a traced allocation peak above
``fuzz_mutants.MEMORY_BOUND`` fails the test with the mutants to replay. The longer run is
``benchmarks/fuzz_readers.py``.
"""

from __future__ import annotations

import collections

import fuzz_mutants as fm
import pytest

from dctval.io.readers import read_frames

#: Mutants per format (MF4 fewer: asammdf takes ~0.1-0.3 s per file).
MUTANTS = {"blf": 300, "asc": 200, "trc": 200, "log": 200, "mf4": 40}


@pytest.mark.parametrize("fmt", fm.FORMATS)
def test_no_mutant_crashes_loses_frames_silently_or_exhausts_memory(tmp_path, fmt):
    if fmt == "mf4":
        pytest.importorskip("asammdf")
    original_path = fm.write_original(fmt, tmp_path, seed=0)
    original = original_path.read_bytes()
    frames = len(read_frames(original_path))
    assert frames == fm.N_FRAMES
    outcomes: collections.Counter[str] = collections.Counter()
    failures = []
    path = tmp_path / f"mutant.{fmt}"
    for i, op, data in fm.mutants(original, fmt, MUTANTS[fmt], seed=0):
        path.write_bytes(data)
        verdict = fm.judge(path, fmt, op, original, frames)
        outcomes[verdict.outcome] += 1
        if verdict.outcome in fm.FAILURES:
            failures.append(f"mutant {i} ({op}): {verdict.outcome}: {verdict.detail}")
    assert not failures, "\n".join(failures[:20])
    # the mutants did damage: most reads warn or fail, and the oracle saw every kind
    assert outcomes["error"] + outcomes["warned"] > MUTANTS[fmt] // 2, outcomes
    assert sum(outcomes.values()) == MUTANTS[fmt]


@pytest.mark.parametrize("fmt", ["asc", "trc"])
def test_oracle_catches_a_silent_loss(tmp_path, fmt):
    """The oracle itself: a reader that dropped a frame line without counting would be
    caught (a frame line replaced by a line the reader skips as an event/comment)."""
    original_path = fm.write_original(fmt, tmp_path, seed=0)
    original = original_path.read_bytes()
    lines = original.splitlines(keepends=True)
    k = fm._frame_lines(lines)[5]
    # a comment line instead of a frame: legitimately skipped, same line count
    lines[k] = {"asc": b"// a comment\n", "trc": b";comment\n"}[fmt]
    path = tmp_path / f"commented.{fmt}"
    path.write_bytes(b"".join(lines))
    verdict = fm.judge(path, fmt, "test", original, fm.N_FRAMES)
    assert verdict.outcome == "silent" and verdict.frames == fm.N_FRAMES - 1
