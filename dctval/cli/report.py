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
    from dctval.cli._common import add_output_argument
    from dctval.cli.compare import add_validation_arguments

    parser = subparsers.add_parser(
        "report", help="compare a whole test campaign (many logs) for CI",
        description="Run dctval compare on every LOG (or every log in DIR), each in its own "
        "process; write index.html, a merged junit.xml and summary.md.")
    parser.add_argument("inputs", nargs="+", type=Path, metavar="LOG|DIR",
                        help="log files and/or folders of logs")
    add_validation_arguments(parser)
    add_output_argument(parser, Path("reports"))
    parser.add_argument("-j", "--jobs", type=int, metavar="N",
                        help="worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on a Dask distributed scheduler (tcp://host:8786)")
    parser.set_defaults(func=run)


def entry_line(entry) -> str:
    """One line per log: ``dayA/run1.blf: fail (2 launches; 17 pass, 1 warn, 1 fail)``."""
    from dctval.report.junit import FailedLog, log_label

    name = log_label(entry)
    if isinstance(entry, FailedLog):
        # reader errors already begin with the file name
        where = "" if entry.error.startswith(entry.log) else f"{name}: "
        return f"{where}error: {entry.error}"
    n = entry.verdict_counts()
    return (f"{name}: {entry.verdict_label} ({len(entry.launches)} launch(es); {n['pass']} pass, "
            f"{n['warn']} warn, {n['fail']} fail)")


def campaign_verdict(entries) -> str:
    """The campaign's verdict line: the worst verdict and the count of each."""
    from dctval.report.junit import FailedLog

    verdicts = ["error" if isinstance(e, FailedLog) else e.verdict for e in entries]
    rank = ["pass", "skip", "pass_incomplete", "warn", "fail", "error"]
    worst = max(verdicts, key=rank.index, default="error")
    counts = ", ".join(f"{verdicts.count(v)} {v}" for v in rank if verdicts.count(v))
    return f"campaign verdict: {worst} ({len(entries)} log(s): {counts})"


def run(args: argparse.Namespace) -> int:
    """Run ``dctval report``: check every option and input first, then one line per log as it
    finishes, then the campaign's verdict line."""
    from dctval.app.campaign import find_logs, run_campaign
    from dctval.cli.compare import compare_options
    from dctval.core.errors import InputError

    if args.jobs is not None and args.jobs < 1:
        raise InputError(None, f"must be at least 1, not {args.jobs}", "--jobs")
    options = compare_options(args)
    find_logs(args.inputs)                      # missing inputs and empty folders: exit 2

    def done(i: int, total: int, entry) -> None:
        print(f"[{i}/{total}] {entry_line(entry)}", flush=True)

    from dctval.cli._common import announce_compile

    announce_compile()
    campaign = run_campaign(args.inputs, args.output, jobs=args.jobs,
                            scheduler=args.scheduler, options=options, force=args.force,
                            on_done=done)
    print(f"{len(campaign.entries)} log(s) in {campaign.wall_time:.1f} s; index: "
          f"{args.output / 'index.html'}")
    print(campaign_verdict(campaign.entries))
    return campaign.exit_code(args.fail_on)
