"""``dctval study roughness|adhesion|slope``: the paper's parameter studies (Figs. 9, 11, 12)."""

from __future__ import annotations

import argparse
from pathlib import Path

_STUDIES = ("roughness", "adhesion", "slope")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``study`` subcommand (argparse only)."""
    parser = subparsers.add_parser(
        "study",
        help="run a parameter study (road roughness, adhesion, slope) and report it",
        description="Simulate one launch per scenario, in parallel processes, and write "
        "study.html (time histories, spectra, KPI table; self-contained) and study.json "
        "(scenarios in study order with the KPIs of 'dctval diagnose --json'). Studies: "
        "roughness = flat, road-B, road-C (paper Fig. 9); adhesion = dry-asphalt, gravel, "
        "snow (Fig. 11); slope = slope-0, slope-3, slope-8, slope-15 (Fig. 12).",
    )
    parser.add_argument("study", nargs="?", choices=_STUDIES,
                        help="named study (omit when giving --scenario)")
    parser.add_argument("--scenario", action="append", metavar="NAME|FILE",
                        help="run these scenarios instead: one run per --scenario (repeat "
                        "for more runs); join with '+' to combine within a run (road-B+wet); "
                        "or a scenario .toml")
    parser.add_argument("--params", type=Path, metavar="TOML",
                        help="vehicle parameters overriding the bundled preset")
    parser.add_argument("--duration", type=float, default=5.0, metavar="S",
                        help="simulated time per launch [s] (default 5)")
    parser.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                        help="worker processes (default: one per scenario, at most the cores)")
    parser.add_argument("-o", "--output", type=Path, default=Path("reports"), metavar="DIR",
                        help="output folder (default: reports/)")
    parser.add_argument("--out", type=Path, dest="output", help=argparse.SUPPRESS)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study and write the report; returns the exit code."""
    import math

    from dctval.app.study import run_study
    from dctval.core.errors import InputError
    from dctval.report.study import write_study
    from dctval.validate.study_results import TABLE_KPIS

    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise InputError(None, f"must be a positive number of s, got {args.duration:g}",
                         "--duration")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(None, f"--jobs must be at least 1, got {args.jobs}", "--jobs")
    from dctval.app.scenario_spec import parse_scenario_spec
    from dctval.cli._common import announce_compile, check_output_folder
    from dctval.report.units import fmt_display

    check_output_folder(args.output)
    runs = None
    if args.scenario:                    # one run per --scenario, '+' combines within it
        runs = [parse_scenario_spec(v).label() for v in args.scenario]
    params = None
    source = "bundled preset"
    if args.params is not None:
        from dctval.model.params_toml import load_params

        params = load_params(args.params)
        source = str(args.params)
    announce_compile()
    result = run_study(args.study, scenarios=runs, duration=args.duration,
                       jobs=args.jobs, params=params, params_source=source)
    html_path, json_path = write_study(result, args.output)
    width = max(len(r.name) for r in result.runs)
    keys = ("starting_time", "slip_work", "max_jerk_x", "max_jerk_z_end", "speed_at_lockup")
    print(f"{'scenario':<{width}}  " + "  ".join(f"{k:>15}" for k in keys))
    for r in result.runs:
        cells = [f"{fmt_display(r.kpis.get(k), TABLE_KPIS[k][1]):>15}" for k in keys]
        print(f"{r.name:<{width}}  " + "  ".join(cells) + (f"  ({r.note})" if r.note else ""))
    print(f"wrote {html_path} and {json_path}")
    return 0
