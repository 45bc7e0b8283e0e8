"""The ``dctval`` command line: one module per subcommand.

Each module in :data:`SUBCOMMANDS` defines ``add_parser(subparsers)`` (argparse only, so that
``--help`` is instant) and ``run(args) -> int`` (heavy imports inside). A
:class:`~dctval.core.errors.DctvalError` ends as one line ``error: …`` and exit code 2; ``--debug``
shows the traceback.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

#: Subcommand modules under ``dctval.cli``, in the order ``--help`` lists them.
SUBCOMMANDS = ["decode", "simulate", "scenarios", "diagnose", "compare", "report", "study",
               "calibrate", "vehicle"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    from dctval import __version__

    parser = argparse.ArgumentParser(
        prog="dctval",
        description="Decode DCT launch test logs, simulate the coupled launch model, "
        "and validate one against the other.",
    )
    parser.add_argument("--version", action="version", version=f"dctval {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback on errors")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        try:
            module = import_module(f"dctval.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"dctval.cli.{name}":
                continue
            raise
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - the one place that turns errors into lines
        from dctval.core.errors import DctvalError

        if args.debug:
            raise
        if isinstance(exc, DctvalError):
            print(f"error: {exc}", file=sys.stderr)
            return 2
        if isinstance(exc, (OSError, MemoryError)):
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(f"error: internal error {type(exc).__name__}: {exc} (run with --debug for the "
              "traceback and report it)", file=sys.stderr)
        return 3
