"""Benchmark: ``dctval compare`` on a 10 s log, stage by stage, and ``dctval --help``.

Run: ``python benchmarks/bench_compare.py [--duration 10] [--scenario road-B]``

Makes the log here (the model's launch, encoded with the bundled rig DBC to BLF, as in the
tests), then prints, all measured in this run on this machine:

* the wall time of the ``dctval compare`` command in a fresh process (imports, numba cache
  load and report writing included) against the 15 s budget of issue 5;
* the in-process stage timings of :func:`dctval.app.compare.compare_log` (decode,
  detect, scenario, simulate, score, figures, write) with each stage's share of the total;
* a baseline measured in the same run: a plain ``load_recording`` plus one ``simulate`` of the
  same span, and the ratio of the whole compare to it (what scoring and reporting add);
* the wall time of ``dctval --help`` (lazy imports; budget 0.5 s), median of 5.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def make_log(path: Path, duration: float, scenario: str) -> None:
    """A ``duration`` s launch of the bundled preset, logged by the rig as BLF."""
    from dctval.core.channels import load_channel_map
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log
    from dctval.model.simulate import simulate

    rec = simulate(scenario, duration=duration, seed=1, progress=False)
    frames = encode_recording(rec, load_dbc(default_dbc()),
                              load_channel_map(default_channel_map()), seed=2,
                              start_time=1718184600.0)
    write_log(frames, path)


def wall(cmd: list[str]) -> float:
    """Wall time of a command in a fresh process [s]."""
    tic = time.perf_counter()
    subprocess.run(cmd, check=False, capture_output=True)
    return time.perf_counter() - tic


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="log length [s]")
    parser.add_argument("--scenario", default="road-B")
    args = parser.parse_args()
    dctval_cmd = [sys.executable, "-m", "dctval"]

    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "bench.blf"
        tic = time.perf_counter()
        make_log(log, args.duration, args.scenario)
        print(f"log: {args.duration:g} s {args.scenario} launch, {log.stat().st_size / 1e6:.2f} MB"
              f" BLF, made in {time.perf_counter() - tic:.1f} s")

        # the command as a user runs it (a warm numba cache, as after the first run)
        wall(dctval_cmd + ["compare", str(log), "--scenario", args.scenario, "-o",
                           str(Path(tmp) / "warmup")])
        t_cmd = wall(dctval_cmd + ["compare", str(log), "--scenario", args.scenario, "-o",
                                   str(Path(tmp) / "cli")])
        stages = json.loads((Path(tmp) / "cli" / "report.json").read_text())["timings"]
        print(f"dctval compare (fresh process): {t_cmd:6.2f} s   (budget 15 s: "
              f"{'ok' if t_cmd < 15 else 'OVER'})")
        total = sum(stages.values())
        print(f"  stages inside compare_log: {total:6.2f} s; the remaining "
              f"{t_cmd - total:.2f} s are interpreter start, imports and numba cache load")
        for name, sec in stages.items():
            print(f"  {name:<10} {sec:6.2f} s  {sec / t_cmd:6.1%} of the command")

        # baseline: decode + one simulate of the same span, in this process
        from dctval.app.compare import POST, PRE, SIM_EXTRA, compare_log
        from dctval.io.decode import load_recording
        from dctval.launch.detect import detect_launches
        from dctval.model.control import replay_inputs_from_recording
        from dctval.model.simulate import simulate

        tic = time.perf_counter()
        rec = load_recording(log)
        t_decode = time.perf_counter() - tic
        launch = detect_launches(rec)[0]
        t0 = launch.start - PRE
        t1 = min(launch.end + POST + SIM_EXTRA, max(float(s.t[-1]) for s in rec if len(s)))
        tic = time.perf_counter()
        simulate(args.scenario, duration=t1 - t0,
                 inputs=replay_inputs_from_recording(rec, t0, t1), progress=False)
        t_sim = time.perf_counter() - tic
        baseline = t_decode + t_sim
        tic = time.perf_counter()
        compare_log(log, scenario=args.scenario, out_dir=Path(tmp) / "lib", command="bench")
        t_lib = time.perf_counter() - tic
        print(f"baseline decode + simulate (in process): {baseline:6.2f} s "
              f"(decode {t_decode:.2f} s, simulate {t1 - t0:.2f} s span {t_sim:.2f} s)")
        print(f"compare_log in process:                  {t_lib:6.2f} s = "
              f"{t_lib / baseline:.2f}x the baseline")

    helps = [wall(dctval_cmd + ["--help"]) for _ in range(5)]
    print(f"dctval --help: median {statistics.median(helps):.3f} s of 5 (budget 0.5 s: "
          f"{'ok' if statistics.median(helps) < 0.5 else 'OVER'})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
