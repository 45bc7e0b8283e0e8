"""``dctval report LOG… | DIR``: the campaign mode for CI.

Compares every log in its own process (``--jobs``, default all cores) or on a Dask cluster
(``--scheduler``), writes one report folder per log plus ``index.html``, one merged
``junit.xml`` and ``summary.md``. A log that cannot be read fails only its own entry. The exit
code follows ``--fail-on``: 1 when a log errored or a criterion failed (``fail``), also on
warnings (``warn``), or always 0 (``never``).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers) -> None:
    """Register ``report``."""
    from dctval.cli.compare import add_validation_arguments

    parser = subparsers.add_parser(
        "report", help="compare a whole test campaign (many logs) for CI",
        description="Run dctval compare on every LOG (or every log in DIR), each in its own "
        "process; write index.html, a merged junit.xml and summary.md.")
    parser.add_argument("inputs", nargs="+", type=Path, metavar="LOG|DIR",
                        help="log files and/or folders of logs")
    add_validation_arguments(parser)
    parser.add_argument("-o", "--output", type=Path, default=Path("reports"), metavar="DIR",
                        help="output folder (default: reports/)")
    parser.add_argument("-j", "--jobs", type=int, metavar="N",
                        help="worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on a Dask distributed scheduler (tcp://host:8786)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``dctval report``."""
    from dctval.app.campaign import run_campaign
    from dctval.cli.compare import compare_options
    from dctval.core.errors import InputError
    from dctval.report.junit import FailedLog

    if args.jobs is not None and args.jobs < 1:
        raise InputError(None, f"--jobs must be at least 1, not {args.jobs}")
    campaign = run_campaign(args.inputs, args.output, jobs=args.jobs,
                            scheduler=args.scheduler, options=compare_options(args),
                            force=args.force)
    for entry in campaign.entries:
        if isinstance(entry, FailedLog):
            # reader errors already begin with the file name
            where = "" if entry.error.startswith(entry.log) else f"{entry.log}: "
            print(f"{where}error: {entry.error}")
        else:
            n = entry.verdict_counts()
            print(f"{entry.log}: {entry.verdict_label} ({len(entry.launches)} launch(es); "
                  f"{n['pass']} pass, {n['warn']} warn, {n['fail']} fail)")
    print(f"{len(campaign.entries)} log(s) in {campaign.wall_time:.1f} s; index: "
          f"{args.output / 'index.html'}")
    return campaign.exit_code(args.fail_on)
