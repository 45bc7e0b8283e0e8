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
