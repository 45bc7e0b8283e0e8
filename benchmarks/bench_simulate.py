"""Benchmark: a 5 s road-B launch with the compiled RK4 vs scipy's solve_ivp on the same model.

Run: ``python benchmarks/bench_simulate.py [--duration 5] [--no-reference]``

Prints, all measured in this run on this machine:

* compile time of the numba kernels (cold, in a subprocess with an empty cache) and the time to
  load them from the cache (warm subprocess);
* wall time of :func:`dctval.model.simulate.simulate` (compilation excluded) and the real-time
  factor;
* wall time of :func:`dctval.model.integrate.solve_ivp_run` (RK45 at rtol 1e-6 and 1e-4, the
  same right-hand side, initial state and switching events) and the ratio to the RK4 path;
* the accuracy of both against RK4 at a 10× finer step (max error of the clutch master and
  slave speeds relative to their maximum), so the speed-up is at comparable accuracy;
* the whole ``dctval simulate`` process (start-up, cached kernels, integration, summary) for a
  5 s flat launch and an 8 s one with its 1→2 and 2→3 shifts, warm, against the targets of
  issue 13 (1.5 s and 2.5 s), and the same 5 s launch through ``solve_ivp`` in-process.

The RK4-vs-solve_ivp comparison runs first gear only (``[shift] max_gear = 1``):
:func:`~dctval.model.integrate.solve_ivp_run` has the clutch/brake events but not the shift
strategy's between-step updates.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

SNIPPET = ("import time; t0 = time.perf_counter(); from dctval.model.simulate import simulate; "
           "simulate('road-B', duration=0.01); print(time.perf_counter() - t0)")


def _subprocess_time(cache_dir: str | None) -> float:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", SNIPPET], env=env, check=True,
                         capture_output=True, text=True).stdout
    return float(out.strip().splitlines()[-1])


#: What every numba program pays before its first kernel runs: interpreter, numpy, numba (which
#: imports scipy.linalg for BLAS) and numba's registry set-up on the first dispatch.
FLOOR = ("import numpy, numba\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\nf(1.0)")


def _wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def _error(y: np.ndarray, ref: np.ndarray) -> float:
    from dctval.model.layout import C1, F2, OM

    n = min(len(y), len(ref))
    return max(float(np.max(np.abs(y[:n, OM + k] - ref[:n, OM + k]))
                     / np.max(np.abs(ref[:n, OM + k]))) for k in (F2, C1))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time [s]")
    parser.add_argument("--scenario", default="road-B")
    parser.add_argument("--repeat", type=int, default=3,
                        help="whole-process runs per figure; the best is printed (default 3)")
    parser.add_argument("--no-reference", action="store_true",
                        help="skip the 10× finer RK4 reference run (accuracy figures)")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        cold = _subprocess_time(tmp)
    warm = _subprocess_time(None)
    print(f"numba compile (cold cache, incl. imports): {cold:6.2f} s")
    print(f"load from cache (warm, incl. imports):     {warm:6.2f} s")

    from dataclasses import replace

    from dctval.model.assembly import pack
    from dctval.model.integrate import solve_ivp_run
    from dctval.model.layout import P_E_IDLE
    from dctval.model.params_toml import load_params
    from dctval.model.simulate import (
        initial_mode,
        resolve,
        simulate,
        simulate_states,
        static_equilibrium,
    )

    simulate(args.scenario, duration=0.05)          # make sure everything is compiled/loaded
    with tempfile.TemporaryDirectory() as tmp:      # a file, so the trivial kernel is cached
        script = os.path.join(tmp, "floor.py")
        with open(script, "w") as f:
            f.write(FLOOR)
        _wall([sys.executable, script])
        floor = min(_wall([sys.executable, script]) for _ in range(args.repeat))
    print(f"floor (python + numpy + numba import + numba's first-call set-up, a trivial "
          f"kernel): {floor:6.2f} s")
    for seconds, target in ((5.0, 1.5), (8.0, 2.5)):
        cmd = [sys.executable, "-m", "dctval", "simulate", "--scenario", "flat",
               "--duration", f"{seconds:g}"]
        wall = min(_wall(cmd) for _ in range(args.repeat))
        print(f"dctval simulate --duration {seconds:g} (whole process, warm, best of "
              f"{args.repeat}): {wall:6.2f} s (target {target:g} s: {wall / target:4.2f}× the "
              f"target; {wall - floor:5.2f} s above the floor)")
    params = replace(load_params(), shift=replace(load_params().shift, max_gear=1))
    t0 = time.perf_counter()
    rec = simulate(args.scenario, params, duration=args.duration)
    rk4 = time.perf_counter() - t0
    step = rec.metadata.extra["step"]
    print(f"RK4 (step {step:g} s), {args.duration:g} s {args.scenario} launch, first gear: "
          f"{rk4:6.2f} s wall,"
          f" real-time factor {args.duration / rk4:5.1f}")

    sc = resolve(args.scenario, None)
    road = sc.road(length=max(100.0, 30.0 * args.duration + 30.0))
    data = pack(params, sc.surface_params, road)
    mode, ms = initial_mode(data)
    y0 = static_equilibrium(data, road, data.p[P_E_IDLE], mode, ms)
    runs = {}
    for rtol in (1e-6, 1e-4):
        t0 = time.perf_counter()
        _, y_ivp, _ = solve_ivp_run(data, y0, mode, ms, args.duration, method="RK45", rtol=rtol,
                                    atol=rtol * 1e-3)
        ivp = time.perf_counter() - t0
        runs[rtol] = y_ivp
        print(f"solve_ivp RK45 (rtol {rtol:g}), same model: {ivp:6.2f} s wall, "
              f"{ivp / rk4:5.1f}× the RK4 time")

    if not args.no_reference:
        _, y_rk4, _, _, _ = simulate_states(args.scenario, params, duration=args.duration)
        t0 = time.perf_counter()
        _, y_ref, _, _, _ = simulate_states(args.scenario, params, duration=args.duration,
                                            step=step / 10)
        ref = time.perf_counter() - t0
        print(f"RK4 reference (step {step / 10:g} s): {ref:6.2f} s wall")
        errors = ", ".join(f"solve_ivp rtol {r:g} {_error(y, y_ref):.1e}" for r, y in runs.items())
        print(f"max clutch-speed error vs reference: RK4 {_error(y_rk4, y_ref):.1e}, {errors}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
