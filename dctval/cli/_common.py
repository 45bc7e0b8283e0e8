"""Argument helpers shared by several subcommands."""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.core.resources import bundled_dbc_dir, default_channel_map, default_dbc

__all__ = ["add_dbc_arguments", "bundled_dbc_dir", "default_channel_map", "default_dbc"]


def add_dbc_arguments(parser: argparse.ArgumentParser) -> None:
    """``--dbc`` (repeatable) and ``--map``, defaulting to the bundled rig DBC and map."""
    parser.add_argument("--dbc", action="append", type=Path, metavar="DBC",
                        help="DBC file (repeatable; default: the bundled test-rig DBC)")
    parser.add_argument("--map", type=Path, metavar="MAP",
                        help="TOML channel map (default: the map bundled with the DBC)")


def add_scenario_argument(parser: argparse.ArgumentParser, *, allow_auto: bool = False,
                          default_help: str = "default: flat") -> None:
    """``--scenario`` (repeatable; ``a+b`` combines), the same in every command."""
    auto = (", or auto (infer from the log)" if allow_auto else "")
    parser.add_argument("--scenario", action="append", metavar="NAME|FILE",
                        help="scenario name or TOML file; repeat or join with '+' to combine "
                        f"(--scenario road-B --scenario wet = --scenario road-B+wet){auto}; "
                        f"{default_help}; see `dctval scenarios`")


def add_output_argument(parser: argparse.ArgumentParser, default: Path | None = None,
                        what: str = "output folder") -> None:
    """``-o/--output``, the one spelling of every command's output."""
    tail = f" (default: {default}/)" if default is not None else ""
    parser.add_argument("-o", "--output", type=Path, default=default, metavar="DIR",
                        help=what + tail)


def check_output_folder(path: Path | None) -> None:
    """An output folder that exists as a file (or under one) is one line, before any work."""
    from dctval.core.errors import InputError

    if path is None:
        return
    for candidate in (path, *path.parents):
        if candidate.exists() and not candidate.is_dir():
            raise InputError(candidate, "exists and is not a folder; -o/--output names a folder "
                             "for the reports", "-o/--output")
        if candidate.exists():
            break


def announce_compile(stream=None) -> bool:
    """Say "compiling the model (first run only)" on a terminal when numba has no cached
    machine code of the integrator yet (the first run compiles for ~15 s). Returns whether
    it said so; silent in pipes and CI logs."""
    import os
    import sys

    stream = stream if stream is not None else sys.stderr
    if not (getattr(stream, "isatty", None) and stream.isatty()):
        return False
    import dctval.model

    folder = os.environ.get("NUMBA_CACHE_DIR")
    model_dir = Path(dctval.model.__file__).resolve().parent
    caches = [model_dir / "__pycache__"]
    if folder:
        caches.append(Path(folder))
    if any(any(c.rglob("integrate.rk4_chunk*.nbi")) for c in caches if c.is_dir()):
        return False
    print("compiling the model (first run only, about 15 s) …", file=stream, flush=True)
    return True
