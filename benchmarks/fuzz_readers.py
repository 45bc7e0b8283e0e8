"""Fuzz every log reader with seeded mutants; print crashes and silent losses per format.

Run: ``python benchmarks/fuzz_readers.py [--mutants 1000] [--seeds 3] [--formats blf asc]
[--no-memory] [--attacks]``

For each format and seed an original log is written with python-can's writer and
``--mutants`` damaged copies are read with :func:`dctval.io.readers.read_frames`; each
outcome is sorted by the oracle of ``tests/io/fuzz_mutants.py`` (error / warned / clean /
hidden are fine; silent / crash / memory are failures). The table gives the counts per format
and mutation operator, then the first failures with their seed and index so that one can be
replayed. ``--attacks`` also measures, each in a fresh process, the peak RSS (``VmHWM``) and
wall time of the BLF attacks of issue 11 (containers declaring 0xFFFFFFFF bytes, 3 × 1 GiB
of deflated zeros, a 5 M-frame log with one corrupt object size) against a clean log of the
same size read in the same run. The numbers of a run are in ``docs/fuzzing.md``.
"""

from __future__ import annotations

import argparse
import collections
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "io"))

import fuzz_mutants as fm  # noqa: E402


def fuzz(formats: list[str], n: int, seeds: int, memory: bool, folder: Path) -> int:
    from dctval.io.readers import read_frames

    failures = []
    print(f"{'format':7} {'mutants':>8} {'error':>6} {'warned':>7} {'clean':>6} {'hidden':>7}"
          f" {'silent':>7} {'crash':>6} {'memory':>7} {'s':>6}")
    for fmt in formats:
        totals: collections.Counter[str] = collections.Counter()
        by_op: dict[str, collections.Counter[str]] = collections.defaultdict(
            collections.Counter)
        t0 = time.perf_counter()
        for seed in range(seeds):
            original_path = fm.write_original(fmt, folder, seed)
            original = original_path.read_bytes()
            frames = len(read_frames(original_path, progress=False))
            mutant_path = folder / f"mutant.{fmt}"
            for i, op, data in fm.mutants(original, fmt, n, seed):
                mutant_path.write_bytes(data)
                verdict = fm.judge(mutant_path, fmt, op, original, frames, memory=memory)
                totals[verdict.outcome] += 1
                by_op[op][verdict.outcome] += 1
                if verdict.outcome in fm.FAILURES:
                    failures.append((fmt, seed, i, op, verdict.outcome, verdict.detail))
        dt = time.perf_counter() - t0
        print(f"{fmt:7} {sum(totals.values()):8} " + " ".join(
            f"{totals[k]:{w}}" for k, w in (("error", 6), ("warned", 7), ("clean", 6),
                                           ("hidden", 7), ("silent", 7), ("crash", 6),
                                           ("memory", 7))) + f" {dt:6.1f}")
        for op in sorted(by_op):
            bad = {k: v for k, v in by_op[op].items() if k in fm.FAILURES}
            if bad:
                print(f"    {op}: {dict(by_op[op])}")
    for fmt, seed, i, op, outcome, detail in failures[:30]:
        print(f"  {outcome}: {fmt} seed {seed} mutant {i} ({op}): {detail}")
    return len(failures)


ATTACK_CHILD = r"""
import sys, time
sys.path.insert(0, {tests!r})
from pathlib import Path
from dctval.core.errors import InputError
from dctval.io.blf import read_blf
t0 = time.perf_counter()
try:
    t = read_blf(sys.argv[1])
    counts = sorted(t.report.counts.items())
    out = f"{{len(t)}} frames; " + ", ".join(f"{{k}} {{v}}" for k, v in counts
                                         if k not in ("frames", "error_frames"))
except InputError as exc:
    out = f"InputError: {{exc}}"
except Exception as exc:
    out = f"CRASH {{type(exc).__name__}}: {{exc}}"
dt = time.perf_counter() - t0
# VmHWM: this process's peak RSS (ru_maxrss would keep the parent's peak across exec)
hwm = next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmHWM"))
print(f"{{dt:.2f}}|{{hwm / 1024:.0f}}|{{out[:160]}}")
"""


def attacks(folder: Path) -> None:
    import blf_damage as bd

    files = {
        "tiny clean (baseline)": bd.stream_file(folder / "tiny.blf", bd.can_objects(20), 20),
        "4 containers declaring 0xFFFFFFFF": bd.declared_huge(folder / "huge4.blf", 4),
        "6 containers declaring 0xFFFFFFFF": bd.declared_huge(folder / "huge6.blf", 6),
        "3 x 1 GiB of zeros deflated": bd.zeros_bomb(folder / "zeros.blf"),
        "5 M frames, clean": bd.stream_file(folder / "clean5m.blf",
                                            bd.can_objects(5_000_000, seed=5), 5_000_000),
        "5 M frames, one corrupt object size": bd.corrupt_size_log(folder / "corrupt5m.blf",
                                                                   5_000_000),
    }
    child = ATTACK_CHILD.format(tests=str(HERE.parent / "tests" / "io"))
    subprocess.run([sys.executable, "-c", child, str(files["tiny clean (baseline)"])],
                   check=True, capture_output=True)  # numba cache warm-up
    print(f"\n{'BLF attack':38} {'size':>9} {'time s':>7} {'peak RSS MB':>12}  result")
    for name, path in files.items():
        proc = subprocess.run([sys.executable, "-c", child, str(path)], capture_output=True,
                              text=True, timeout=1200)
        line = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else \
            f"0|0|exit {proc.returncode}: {proc.stderr.strip()[-160:]}"
        dt, rss, out = line.split("|", 2)
        print(f"{name:38} {path.stat().st_size:9} {float(dt):7.2f} {rss:>12}  {out}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=int, default=1000, help="mutants per format and seed")
    parser.add_argument("--seeds", type=int, default=1, help="original logs per format")
    parser.add_argument("--formats", nargs="+", default=list(fm.FORMATS), choices=fm.FORMATS)
    parser.add_argument("--no-memory", action="store_true",
                        help="do not trace allocations (faster)")
    parser.add_argument("--attacks", action="store_true",
                        help="also measure the BLF memory / resync attacks (needs ~4 GB free "
                             "before the fix)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        failures = fuzz(args.formats, args.mutants, args.seeds, not args.no_memory, Path(tmp))
        if args.attacks:
            attacks(Path(tmp))
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
