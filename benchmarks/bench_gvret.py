"""Read a SavvyCAN GVRET CSV: dctval's reader vs python-can's CSV reader on the same frames.

Run::

    python benchmarks/bench_gvret.py [--frames 200000]

The same seeded frames (three buses, standard and extended ids, 0–8 bytes) are written once as
GVRET CSV (by this script, as SavvyCAN writes it) and once with python-can's ``CSVWriter``, in a
temporary folder. Both are read in this process; the ratio of the two throughputs is printed
(the baseline is python-can's ``CSVReader`` building one ``can.Message`` per line, the same
amount of per-line Python work).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import can
import numpy as np

HEADER = "Time Stamp,ID,Extended,Dir,Bus,LEN,D1,D2,D3,D4,D5,D6,D7,D8"


def messages(n: int, seed: int = 1) -> list[can.Message]:
    rng = np.random.default_rng(seed)
    t = 166.064
    out = []
    for _ in range(n):
        t += int(rng.integers(1, 2000)) * 1e-6
        ext = bool(rng.random() < 0.3)
        length = int(rng.integers(0, 9))
        out.append(can.Message(timestamp=round(t, 6), is_extended_id=ext,
                               arbitration_id=int(rng.integers(0, 0x20000000 if ext else 0x800)),
                               data=rng.integers(0, 256, length).astype(np.uint8).tobytes(),
                               channel=int(rng.integers(0, 3))))
    return out


def write_gvret(path: Path, msgs: list[can.Message]) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(HEADER + "\n")
        for m in msgs:
            data = "".join(f"{b:02X}," for b in m.data)
            f.write(f"{round(m.timestamp * 1e6)},{m.arbitration_id:08X},"
                    f"{'true' if m.is_extended_id else 'false'},Rx,{m.channel},{len(m.data)},"
                    f"{data}\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200_000)
    args = parser.parse_args()
    from dctval.io.readers import read_frames

    msgs = messages(args.frames)
    with tempfile.TemporaryDirectory() as tmp:
        gvret, csv = Path(tmp) / "savvy.csv", Path(tmp) / "python_can.csv"
        write_gvret(gvret, msgs)
        with can.CSVWriter(csv) as writer:
            for m in msgs:
                writer.on_message_received(m)
        tic = time.perf_counter()
        table = read_frames(gvret)
        ours = time.perf_counter() - tic
        tic = time.perf_counter()
        with can.CSVReader(csv) as reader:
            baseline_n = sum(1 for _ in reader)
        base = time.perf_counter() - tic
    assert len(table) == baseline_n == args.frames
    print(f"GVRET (dctval):        {args.frames / ours / 1e3:7.0f} k frames/s")
    print(f"python-can CSVReader:  {args.frames / base / 1e3:7.0f} k frames/s (baseline)")
    print(f"ratio dctval/baseline: {base / ours:.2f}")


if __name__ == "__main__":
    main()
