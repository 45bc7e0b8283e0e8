"""Benchmark: ``dctval calibrate`` with two free parameters on one 4 s launch.

Run: ``python benchmarks/bench_calibrate.py [--duration 4] [--jobs 2]``

A launch of the preset with mounts ×1.2 and DMF springs ×0.9 is simulated and encoded with the
rig DBC (as ``tests/app/calib_logs.py`` does), then calibrated back from the preset with
``--free mounts.stiffness --free dmf.stiffness``. Prints, all measured in this run:

* the time of one replay simulation alone (the baseline of the figures below);
* the wall time of the fit, the iterations and residual evaluations, simulations per second
  and the time per iteration, with ``--jobs 1`` and with ``--jobs N``, and their ratio (the
  parallel speed-up of one Jacobian);
* the recovered factors against the truth;
* whether the fit converged within the 3-minute budget of issue 14 (exit code 1 if not).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

BUDGET = 180.0
TRUTH = {"mounts.stiffness": 1.2, "dmf.stiffness": 0.9}


def _write_log(path: Path, duration: float) -> Path:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "app"))
    from calib_logs import write_known_log

    return write_known_log(path, TRUTH, duration=duration)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="simulated launch [s]")
    parser.add_argument("--jobs", type=int, default=2, help="parallel processes")
    parser.add_argument("--max-iterations", type=int, default=20)
    args = parser.parse_args()

    from dctval.app.calibrate import calibrate, load_cases
    from dctval.app.calibrate_problem import CalibrationProblem
    from dctval.model.params_toml import load_params

    with tempfile.TemporaryDirectory() as tmp:
        log = _write_log(Path(tmp) / "launch.blf", args.duration)
        base = load_params()
        cases, _ = load_cases([log], base, scenario="flat")
        problem = CalibrationProblem(base, [], cases)
        problem.simulate_case(cases[0], base)            # compile / load the kernels
        tic = time.perf_counter()
        problem.simulate_case(cases[0], base)
        one = time.perf_counter() - tic
        print(f"one replay simulation of {cases[0].t1 - cases[0].t0:.2f} s: {one:.2f} s "
              f"({1 / one:.2f} simulations/s)")
        walls = {}
        ok = True
        for jobs in sorted({1, args.jobs}):
            tic = time.perf_counter()
            result = calibrate([log], list(TRUTH), output=Path(tmp) / f"fitted{jobs}.toml",
                               scenario="flat", jobs=jobs, max_iterations=args.max_iterations,
                               html=False, progress=False)
            wall = time.perf_counter() - tic
            fit = result.fit
            sims = result.timings["simulations"]
            walls[jobs] = fit.wall_time
            factors = ", ".join(f"{n} ×{k:.4f} (truth ×{TRUTH[n]})"
                                for n, k in zip(result.names, fit.factors))
            print(f"--jobs {jobs}: fit {fit.wall_time:.1f} s (whole command {wall:.1f} s), "
                  f"{fit.iterations} iterations, {fit.evaluations} evaluations, {sims:.0f} "
                  f"simulations, {sims / fit.wall_time:.2f} simulations/s, "
                  f"{fit.wall_time / max(fit.iterations, 1):.2f} s per iteration; "
                  f"{fit.message}")
            print(f"  {factors}")
            converged = fit.status > 0 and wall < BUDGET
            ok = ok and converged
            print(f"  converged within {BUDGET:.0f} s: {'yes' if converged else 'NO'}")
        if len(walls) == 2:
            print(f"parallel speed-up of the fit, --jobs {args.jobs} vs 1: "
                  f"{walls[1] / walls[args.jobs]:.2f}×")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
