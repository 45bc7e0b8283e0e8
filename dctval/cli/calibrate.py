"""``dctval calibrate LOG… --free PARAM[=LO:HI] … -o fitted.toml``: fit the model to test logs.

Writes ``fitted.toml`` (a params file for ``--params``), ``calibration.json`` and
``calibration.html`` next to it, and prints the factors with their standard errors, the
unidentifiable factors as a WARNING, and the ISO/TS 18571 ratings before and after. Exit code 0,
2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import add_dbc_arguments


def add_parser(subparsers) -> None:
    """Register ``calibrate``."""
    parser = subparsers.add_parser(
        "calibrate", help="fit model parameters to test logs (with standard errors)",
        description="Replay every launch of the LOGs in the model and fit one scale factor per "
        "--free parameter (bounded least squares on the engine and clutch speeds, "
        "accelerations and band-limited jerk). Writes the fitted params file (-o), "
        "calibration.json and calibration.html next to it.")
    parser.add_argument("logs", type=Path, nargs="+", metavar="LOG", help="test logs, fitted "
                        "together")
    parser.add_argument("--free", action="append", required=True, metavar="PARAM[=LO:HI]",
                        help="parameter path with fnmatch patterns (mounts.stiffness, "
                        "dmf.stiffness, clutch.mu_*), fitted as one factor on all it matches; "
                        "bounds default 0.5:2 (repeatable)")
    add_dbc_arguments(parser)
    parser.add_argument("--params", type=Path, metavar="FILE",
                        help="starting parameters (default: the bundled preset)")
    parser.add_argument("--scenario", metavar="NAME|FILE|auto",
                        help="scenario of every log (default: sidecar LOG.scenario.toml, else "
                        "inferred)")
    parser.add_argument("--holdout", type=Path, action="append", default=[], metavar="LOG",
                        help="log scored before and after but not fitted (repeatable)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="parallel simulations of one Jacobian (default: one per core)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="Dask scheduler address (tcp://host:8786) to simulate on")
    parser.add_argument("--max-iterations", type=int, default=20, metavar="N",
                        help="budget of the fit: at most 2×N trial evaluations (default 20)")
    parser.add_argument("--spectral", action="store_true",
                        help="also fit the mount peak frequency of the longitudinal jerk")
    parser.add_argument("--no-html", action="store_true", help="skip calibration.html")
    parser.add_argument("-o", "--output", type=Path, default=Path("fitted.toml"),
                        metavar="FILE", help="fitted params file (default: fitted.toml)")
    parser.set_defaults(func=run)


def command_line(args: argparse.Namespace) -> str:
    """The command as parsed, for the provenance."""
    import shlex

    words = ["dctval", "calibrate", *map(str, args.logs)]
    words += [w for f in args.free for w in ("--free", f)]
    for dbc in args.dbc or []:
        words += ["--dbc", str(dbc)]
    for flag, value in (("--map", args.map), ("--params", args.params),
                        ("--scenario", args.scenario), ("--jobs", args.jobs),
                        ("--scheduler", args.scheduler)):
        if value is not None:
            words += [flag, str(value)]
    words += [w for h in args.holdout for w in ("--holdout", str(h))]
    if args.spectral:
        words.append("--spectral")
    words += ["--max-iterations", str(args.max_iterations), "-o", str(args.output)]
    return " ".join(shlex.quote(w) for w in words)


def run(args: argparse.Namespace) -> int:
    """Run ``dctval calibrate``."""
    import math

    from dctval.app.calibrate import calibrate
    from dctval.core.errors import InputError

    if args.max_iterations < 1:
        raise InputError(None, "--max-iterations must be at least 1")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(None, "--jobs must be at least 1")
    result = calibrate(args.logs, args.free, output=args.output, params=args.params,
                       scenario=args.scenario, holdout=args.holdout, dbc=args.dbc,
                       channel_map=args.map, jobs=args.jobs, scheduler=args.scheduler,
                       max_iterations=args.max_iterations, spectral=args.spectral,
                       html=not args.no_html, command=command_line(args))
    for name, f in result.factors().items():
        se = f["std_error"]
        print(f"{name}: ×{f['factor']:.4f} ± {se:.2g}" if math.isfinite(se)
              else f"{name}: ×{f['factor']:.4f} ± ∞")
    fit = result.fit
    print(f"objective: {fit.cost_initial:.6g} → {fit.cost:.6g} in {fit.iterations} iterations, "
          f"{fit.evaluations} evaluations, {result.timings.get('simulations', 0):.0f} "
          f"simulations, {fit.wall_time:.1f} s ({fit.message})")
    for role in ("fit", "holdout"):
        before, after = result.mean_rating(role, "before"), result.mean_rating(role, "after")
        if math.isfinite(before):
            print(f"mean ISO/TS 18571 rating, {role} launches: {before:.3f} → {after:.3f}")
    for log in result.logs:
        for line in log["data_warnings"]:
            print(f"WARNING: data lost or doubtful: {line}")
    for warning in result.warnings:
        print(warning)
    print("wrote " + ", ".join(result.outputs.values()))
    return 0
