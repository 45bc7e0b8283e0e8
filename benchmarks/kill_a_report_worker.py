"""Benchmark: ``dctval report --jobs 2`` when one worker process dies (issue 11 item 8).

Run: ``python benchmarks/kill_a_report_worker.py [--logs 8] [--jobs 2] [--how sigkill|exit]``

Makes ``--logs`` standstill logs here (the rig DBC, encoded as in the tests), then runs the
same campaign twice, both measured in this run on this machine:

* the baseline: every worker lives;
* the kill: the worker that takes log 3 kills itself (SIGKILL, as the OOM killer does, or
  ``os._exit``) each time it gets that log.

Prints the wall time of each, their ratio (what the lost worker costs: a fresh pool, the
logs that were in flight with it compared again, the killer once more alone) and checks
that exactly the killed log failed and every other log has its report.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "cli"))

KILLER = "killer"


def dying_worker(log: str, out_dir: str, options: dict) -> object:
    """``run_one``, except that the process kills itself for a log named ``*killer*``."""
    from dctval.app.campaign import run_one

    options = dict(options)
    how = options.pop("how")
    if KILLER in Path(log).name:
        if how == "exit":
            os._exit(1)
        os.kill(os.getpid(), signal.SIGKILL)
    return run_one(log, out_dir, options)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=8)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--how", choices=("sigkill", "exit"), default="sigkill")
    args = parser.parse_args()

    from cli_logs import write_standstill_log

    from dctval.app.campaign import run_campaign
    from dctval.report.junit import FailedLog

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for variant in ("base", "kill"):
            (root / variant).mkdir()
            for i in range(args.logs):
                name = f"run{i:02d}_{KILLER if (variant == 'kill' and i == 2) else 'ok'}.blf"
                write_standstill_log(root / variant / name, seed=i)
        options = {"figures": False, "command": "bench", "how": args.how}
        times = {}
        for variant in ("base", "kill"):
            tic = time.perf_counter()
            campaign = run_campaign([root / variant], root / f"out_{variant}", jobs=args.jobs,
                                    worker=dying_worker, options=options)
            times[variant] = time.perf_counter() - tic
            failed = [Path(e.log).name for e in campaign.entries if isinstance(e, FailedLog)]
            expected = [] if variant == "base" else [f"run02_{KILLER}.blf"]
            print(f"{variant}: {len(campaign.entries)} logs, --jobs {args.jobs}, "
                  f"{times[variant]:.1f} s; failed: {failed or 'none'}")
            if failed != expected:
                print(f"FAIL: expected {expected or 'none'} to fail")
                return 1
            ok = [e for e in campaign.entries if not isinstance(e, FailedLog)]
            missing = [e.log for e, name in zip(campaign.entries, campaign.links)
                       if name and not (root / f"out_{variant}" / name).is_file()]
            if len(ok) != args.logs - len(expected) or missing:
                print(f"FAIL: reports missing for {missing}")
                return 1
        print(f"ratio kill / base: {times['kill'] / times['base']:.2f} "
              f"(one SIGKILLed worker among {args.logs} logs; 1.0 = free)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
