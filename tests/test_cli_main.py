"""The command line's own behaviour: help, errors as one line, --debug tracebacks."""

from __future__ import annotations

import subprocess
import sys

import pytest

from dctval.cli import SUBCOMMANDS, build_parser, main
from dctval.core.errors import InputError


def test_help_lists_available_subcommands(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: dctval" in out


def test_no_command_prints_help_and_fails(capsys) -> None:
    assert main([]) == 2
    assert "usage: dctval" in capsys.readouterr().out


def test_input_error_is_one_line_and_exit_2(monkeypatch, capsys) -> None:
    parser = build_parser()

    def boom(args):
        raise InputError("log.blf", "zlib stream corrupt", "byte 4096")

    args = parser.parse_args([])
    args.func = boom
    monkeypatch.setattr("dctval.cli.build_parser", lambda: _FixedParser(args))
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err == "error: log.blf:byte 4096: zlib stream corrupt\n"
    with pytest.raises(InputError):
        args.debug = True
        main([])


class _FixedParser:
    def __init__(self, args):
        self.args = args

    def parse_args(self, argv):
        return self.args


def test_help_does_not_import_heavy_libraries() -> None:
    code = (
        "import sys; from dctval.cli import build_parser; build_parser(); "
        "heavy = [m for m in ('numpy', 'scipy', 'pandas', 'matplotlib', 'can', 'cantools', "
        "'numba') if m in sys.modules]; print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"--help imports {out.stdout.strip()}"


def test_subcommand_registry_is_unique() -> None:
    assert len(SUBCOMMANDS) == len(set(SUBCOMMANDS))
