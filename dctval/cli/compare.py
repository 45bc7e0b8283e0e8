"""``dctval compare LOG``: re-simulate each launch of a test log and score model vs test.

Writes a self-contained ``report.html``, ``report.json``, ``junit.xml`` and ``summary.md``
into ``-o DIR`` (default ``reports/``) and prints one line per launch. Exit code 0 when no
criterion fails, 1 when one does (per ``--fail-on``), 2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import (
    add_dbc_arguments,
    add_output_argument,
    add_scenario_argument,
    check_output_folder,
)


def add_validation_arguments(parser: argparse.ArgumentParser) -> None:
    """Scenario, parameters, tolerances and ``--fail-on`` (shared with ``dctval report``)."""
    add_dbc_arguments(parser)
    add_scenario_argument(parser, allow_auto=True,
                          default_help="default: a sidecar LOG.scenario.toml next to the log, "
                          "else auto")
    parser.add_argument("--params", type=Path, metavar="FILE",
                        help="vehicle parameter TOML overriding the bundled preset")
    parser.add_argument("--tolerances", type=Path, metavar="FILE",
                        help="tolerance TOML overriding the bundled defaults")
    parser.add_argument("--fail-on", choices=("fail", "warn", "never"), default="fail",
                        help="exit with 1 when a criterion fails (default), also when one "
                        "warns, or never")
    parser.add_argument("--fail-on-warning", action="store_const", dest="fail_on",
                        const="warn", help="same as --fail-on warn (as in dctval decode): "
                        "also fail on warnings and on data the readers could not read")
    parser.add_argument("--no-figures", action="store_true",
                        help="leave the figures out of the HTML (faster)")
    parser.add_argument("--force", action="store_true",
                        help="replace an earlier run's outputs in the output folder (without "
                        "it, only the default reports/ is replaced, with a note)")


def add_parser(subparsers) -> None:
    """Register ``compare``."""
    parser = subparsers.add_parser(
        "compare", help="re-simulate a test log's launches and score model vs test",
        description="Decode LOG, detect launches, simulate each in replay mode under the "
        "matching scenario, and rate model vs test (ISO/TS 18571, KPIs, spectra) against "
        "tolerances. Writes report.html, report.json, junit.xml and summary.md.")
    parser.add_argument("log", type=Path, metavar="LOG", help="the CAN log file")
    add_validation_arguments(parser)
    add_output_argument(parser, Path("reports"))
    parser.set_defaults(func=run)


def command_line(args: argparse.Namespace) -> str:
    """The command as parsed, for the provenance: ``dctval compare run1.blf -o reports …``.

    Rebuilt from the parsed arguments (not ``sys.argv``), so it is the command that ran also
    when the CLI is called as a function, and it names every option in effect.
    """
    import shlex

    words = ["dctval", args.command]
    words += [str(p) for p in (args.inputs if hasattr(args, "inputs") else [args.log])]
    for dbc in args.dbc or []:
        words += ["--dbc", str(dbc)]
    for name in args.scenario or []:
        words += ["--scenario", name]
    for flag, value in (("--map", args.map), ("--params", args.params),
                        ("--tolerances", args.tolerances),
                        ("--jobs", getattr(args, "jobs", None)),
                        ("--scheduler", getattr(args, "scheduler", None))):
        if value is not None:
            words += [flag, str(value)]
    if args.fail_on != "fail":
        words += ["--fail-on", args.fail_on]
    if args.no_figures:
        words.append("--no-figures")
    if getattr(args, "force", False):
        words.append("--force")
    words += ["-o", str(args.output)]
    return " ".join(shlex.quote(w) for w in words)


def compare_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of ``compare_log`` from the parsed arguments, checked first.

    Every option that can be wrong is checked here, before any log is read: the output
    folder, the scenario names, the parameter and tolerance files (one line, exit 2).
    """
    from dctval.app.scenario_spec import parse_scenario_spec
    from dctval.core.errors import InputError

    check_output_folder(args.output)
    spec = parse_scenario_spec(args.scenario, allow_auto=True)
    if spec.auto:
        scenario = "auto"
    elif len(spec.names) == 1:
        scenario = spec.names[0]          # a file keeps its name as the source
    else:
        scenario = list(spec.names) or None
    for flag, path in (*(("--dbc", d) for d in args.dbc or []), ("--map", args.map)):
        if path is not None and not path.is_file():
            raise InputError(None, f"file not found: {path}", flag)
    if args.params is not None:
        from dctval.model.params_toml import load_params

        load_params(args.params)
    if args.tolerances is not None:
        from dctval.validate.tolerances import load_tolerances

        load_tolerances(args.tolerances)
    return {
        "dbc": args.dbc, "channel_map": args.map, "scenario": scenario,
        "params": args.params, "tolerances": args.tolerances,
        "figures": not args.no_figures, "command": command_line(args),
        "force": args.force,
    }


def run(args: argparse.Namespace) -> int:
    """Run ``dctval compare``."""
    from dctval.app.campaign import CampaignResult
    from dctval.app.compare import compare_log
    from dctval.core.errors import InputError
    from dctval.validate.score import format_value

    options = compare_options(args)
    if not args.log.is_file():
        raise InputError(args.log, "log file not found")
    from dctval.cli._common import announce_compile

    announce_compile()
    result = compare_log(args.log, output=args.output, **options)
    for launch in result.launches:
        if launch.error:
            print(f"launch {launch.index + 1}: error: {launch.error}")
            continue
        limits = {c.key.partition(".")[2]: c.pass_limit for c in launch.scores.criteria
                  if c.key.startswith("iso18571.")}
        ratings = ", ".join(f"{q} R={format_value(r.overall, '', limits.get(q))} ({r.grade})"
                            for q, r in launch.scores.iso.items())
        counts = {v: sum(c.verdict == v for c in launch.scores.criteria)
                  for v in ("pass", "warn", "fail")}
        print(f"launch {launch.index + 1}: {launch.verdict}: {ratings}; criteria "
              f"{counts['pass']} pass, {counts['warn']} warn, {counts['fail']} fail")
    for note in result.notes:
        print(f"note: {note}")
    print(f"scenario: {result.scenario.get('name')} ({result.scenario_source})")
    t = result.timings
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in t.items()))
    print(f"verdict: {result.verdict_label}; report: {args.output / 'report.html'}")
    return CampaignResult([result]).exit_code(args.fail_on)
