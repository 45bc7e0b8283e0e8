"""Streamed ``dctval decode LOG -o OUT``: frames/s and peak RSS for 2 M and 10 M frames.

Run::

    python benchmarks/bench_stream.py [--frames 2000000 10000000] [--suffix .parquet]
                                      [--in-memory] [--keep]

The logs (the traffic of ``bench_read_decode.py``: 10 ids × 8 signals, one frame per 100 µs)
are written into the system temp folder by a vectorised BLF writer (python-can's layout:
CAN_MESSAGE objects in zlib containers of 128 KiB; python-can's own writer would need minutes
for 10 M frames) and deleted afterwards unless ``--keep``. Each measurement is a fresh
``python -m dctval decode`` subprocess; its wall time and peak RSS come from ``os.wait4``
(the child's own ``ru_maxrss``). ``--in-memory`` also times the in-memory path
(``read_frames`` + ``decode`` + ``write_recording``) on the smallest log, for the ratio.

Printed per log: frames/s end to end (the subprocess's wall time) and after startup (minus the
wall time of a 5000-frame decode: interpreter, imports, DBC, ~1-1.6 s), peak RSS, and, for the
smallest log, in one process after a warm-up (best of 3): read, read + decode, the streamed
export, and for Parquet the same export in the earlier wide layout with its settings (one row
per frame, 81 mostly null columns, no dictionary, chunks of 65536 frames), with the ratios
against it and against the 2 M frames/s target.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np
from can.io.blf import FILE_HEADER_SIZE, FILE_HEADER_STRUCT, timestamp_to_systemtime

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_read_decode import N_IDS, bench_dbc  # noqa: E402

START = 1_700_000_000.0  # [s] POSIX
CONTAINER_BYTES = 128 * 1024  # python-can's max_container_size
OBJECT = np.dtype([("sig", "S4"), ("header_size", "<u2"), ("header_version", "<u2"),
                   ("obj_size", "<u4"), ("obj_type", "<u4"), ("flags", "<u4"),
                   ("client", "<u2"), ("version", "<u2"), ("timestamp", "<u8"),
                   ("channel", "<u2"), ("msg_flags", "u1"), ("dlc", "u1"), ("id", "<u4"),
                   ("data", "u1", (8,))])
assert OBJECT.itemsize == 48


def write_blf(path: Path, n: int, seed: int = 0, block: int = 1 << 20) -> None:
    """``n`` CAN_MESSAGE frames cycling over the bench ids, seeded payloads, 100 µs apart."""
    rng = np.random.default_rng(seed)
    per_container = CONTAINER_BYTES // OBJECT.itemsize
    count = 0
    with open(path, "wb") as f:
        f.write(b"\0" * FILE_HEADER_SIZE)
        for lo in range(0, n, block):
            k = min(block, n - lo)
            rec = np.zeros(k, OBJECT)
            rec["sig"] = b"LOBJ"
            rec["header_size"] = 32
            rec["header_version"] = 1
            rec["obj_size"] = 48
            rec["obj_type"] = 1
            rec["flags"] = 2  # timestamps in ns
            i = np.arange(lo, lo + k, dtype=np.uint64)
            rec["timestamp"] = i * np.uint64(100_000)
            rec["channel"] = 1
            rec["dlc"] = 8
            rec["id"] = 0x100 + (i % N_IDS).astype(np.uint32)
            rec["data"] = rng.integers(0, 256, (k, 8), dtype=np.uint8)
            raw = rec.tobytes()
            step = per_container * OBJECT.itemsize
            for c in range(0, len(raw), step):
                part = raw[c:c + step]
                payload = zlib.compress(part, 6)
                size = 32 + len(payload)
                f.write(b"LOBJ" + (16).to_bytes(2, "little") + (1).to_bytes(2, "little")
                        + size.to_bytes(4, "little") + (10).to_bytes(4, "little")
                        + (2).to_bytes(2, "little") + b"\0" * 6
                        + len(part).to_bytes(4, "little") + b"\0" * 4 + payload
                        + b"\0" * (size % 4))
            count += k
        size = f.tell()
        f.seek(0)
        header = FILE_HEADER_STRUCT.pack(b"LOGG", FILE_HEADER_SIZE, 5, 0, 0, 0, 2, 6, 8, 1,
                                         size, count * OBJECT.itemsize, count, 0,
                                         *timestamp_to_systemtime(START),
                                         *timestamp_to_systemtime(START + count * 1e-4))
        f.write(header)


def run_child(argv: list[str]) -> tuple[float, float, int]:
    """Run ``argv``; (wall time [s], peak RSS [MB], exit code) from ``os.wait4``.

    The child's CPU time (user + system) [s] is kept in :data:`LAST_CPU`."""
    env = dict(os.environ)
    start = time.perf_counter()
    child = subprocess.Popen(argv, stdout=subprocess.DEVNULL, env=env)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    LAST_CPU[0] = usage.ru_utime + usage.ru_stime
    return wall, usage.ru_maxrss / 1024.0, child.returncode


LAST_CPU = [0.0]

#: In one process, after a warm-up: where the time goes (read; read + decode; the whole
#: streamed export), wall and CPU time [s].
BREAKDOWN = """
import sys, time
from dctval.io.decode import _decode, load_dbc
from dctval.io.stream import frame_chunks
from dctval.io.stream_decode import decode_to_file
log, warm, dbc, out = sys.argv[1:5]
db = load_dbc(dbc)
decode_to_file(warm, db, out)
def clock(label, work, repeat=3):
    # best of `repeat` runs (the machine is shared): M frames/s
    best = None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        n = work()
        w, c = time.perf_counter() - w, time.process_time() - c
        if best is None or w < best[0]:
            best = (w, c)
    w, c = best
    print(f"  in process, {label:26s}: {n / w / 1e6:5.2f} M frames/s ({w:.2f} s wall, "
          f"{c:.2f} s CPU, best of {repeat})", flush=True)
    return n / w / 1e6
clock("read (chunks)", lambda: sum(len(c) for c in frame_chunks(log)))
clock("read + decode (chunks)", lambda: sum(len(c) for c in frame_chunks(log) if _decode(
    c, db, channel_map=None, channel=None, progress=False, hasher=(None, {}),
    require_match=False) is not None))
exported = clock("streamed export", lambda: decode_to_file(log, db, out).metadata.counts[
    "frames_read"])
if out.endswith(".parquet"):  # the earlier wide layout and its settings, for the ratio
    import dctval.io.stream_decode as sd
    import dctval.io.stream_sinks as sinks
    spool, options = sd.ParquetSpool, sinks.parquet_options
    sd.ParquetSpool = lambda tmp, grouped=True: spool(tmp, grouped=False)
    sinks.parquet_options = lambda schema: {"use_dictionary": False}
    wide = clock("... wide layout (before)", lambda: decode_to_file(
        log, db, out, chunk_frames=1 << 16).metadata.counts["frames_read"], repeat=1)
    sd.ParquetSpool, sinks.parquet_options = spool, options
    print(f"  grouped layout: {exported / wide:.1f}x the frames/s of the wide one", flush=True)
print(f"  in process: {exported:.2f} M frames/s = {exported / 2.0:.2f}x the target of "
      "2 M frames/s", flush=True)
"""

IN_MEMORY = """
import sys
from dctval.io.decode import decode, load_dbc
from dctval.io.readers import read_frames
from dctval.io.writers import write_recording
write_recording(decode(read_frames(sys.argv[1]), load_dbc(sys.argv[2])), sys.argv[3])
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[2_000_000, 10_000_000])
    parser.add_argument("--suffix", default=".parquet", choices=[".parquet", ".csv", ".mf4"])
    parser.add_argument("--in-memory", action="store_true",
                        help="also time the in-memory path on the smallest log")
    parser.add_argument("--keep", action="store_true", help="keep the generated logs")
    args = parser.parse_args(argv)

    folder = Path(tempfile.mkdtemp(prefix="dctval_bench_stream_"))
    dbc = folder / "bench.dbc"
    dbc.write_text(bench_dbc())
    warm = folder / "warm.blf"
    write_blf(warm, 5000)
    decode = [sys.executable, "-m", "dctval", "decode"]
    # the warm log's wall time is what a decode costs before its first frame (imports, DBC)
    startup = min(run_child(decode + [str(warm), "--dbc", str(dbc), "-o",
                                      str(folder / f"w{args.suffix}")])[0] for _ in range(3))
    print(f"startup (python, imports, DBC; a 5000-frame decode): {startup:.2f} s", flush=True)
    results = []
    try:
        for n in sorted(args.frames):
            log = folder / f"bench_{n}.blf"
            t0 = time.perf_counter()
            write_blf(log, n)
            print(f"wrote {log} ({log.stat().st_size / 1e6:.0f} MB) in "
                  f"{time.perf_counter() - t0:.1f} s", flush=True)
            out = folder / f"out_{n}{args.suffix}"
            wall, rss, code = run_child(decode + [str(log), "--dbc", str(dbc), "-o", str(out)])
            if code != 0:
                print(f"decode exited with {code}")
                return 1
            results.append((n, wall, rss, out.stat().st_size))
            print(f"streamed {n:>10} frames -> {args.suffix}: {n / wall / 1e6:5.2f} M frames/s "
                  f"end to end ({wall:.2f} s wall, {LAST_CPU[0]:.2f} s CPU), "
                  f"{n / max(wall - startup, 1e-9) / 1e6:5.2f} M frames/s after startup "
                  f"({n / max(wall - startup, 1e-9) / 2e6:.2f}x the 2 M frames/s target), "
                  f"peak RSS {rss:6.0f} MB, output {out.stat().st_size / 1e6:.0f} MB",
                  flush=True)
            out.unlink()
            if n == min(args.frames):
                subprocess.run([sys.executable, "-c", BREAKDOWN, str(log), str(warm), str(dbc),
                                str(out)], check=True)
                out.unlink()
            if args.in_memory and n == min(args.frames):
                wall_m, rss_m, _ = run_child([sys.executable, "-c", IN_MEMORY, str(log),
                                              str(dbc), str(out)])
                print(f"in memory {n:>9} frames -> {args.suffix}: "
                      f"{n / wall_m / 1e6:5.2f} M frames/s ({wall_m:.2f} s), peak RSS "
                      f"{rss_m:6.0f} MB; streamed is {wall_m / wall:.1f}x faster, "
                      f"{rss_m / rss:.1f}x less memory", flush=True)
                out.unlink()
            if not args.keep:
                log.unlink()
        if len(results) > 1:
            (n0, _, r0, _), (n1, _, r1, _) = results[0], results[-1]
            print(f"peak RSS {n1} / {n0} frames: {r1 / r0:.2f}x (target <= 1.5x; "
                  f"10 M frames <= 600 MB)")
    finally:
        if not args.keep:
            for p in folder.iterdir():
                p.unlink()
            folder.rmdir()
    return 0


if __name__ == "__main__":
    sys.exit(main())
