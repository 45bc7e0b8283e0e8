"""Golden bad-input lines of every command: one line ``error: WHERE: problem``, exit code 2.

Decode has its own file (test_decode_bad_input.py); here are simulate, scenarios, diagnose,
compare, report and study. Every case runs through :func:`dctval.cli.main`, the function the
console script calls, and fails before any simulation starts.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from cli_logs import write_corrupt_log, write_standstill_log

from dctval.cli import main


def one_error_line(capsys) -> str:
    """The single stderr line of a failed command (no traceback, nothing on stdout)."""
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: "), lines[0]
    assert "Traceback" not in captured.err + captured.out
    return lines[0]


@pytest.fixture(scope="module")
def standstill_blf(tmp_path_factory) -> Path:
    return write_standstill_log(tmp_path_factory.mktemp("logs") / "standstill.blf")


def _params_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "params.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("argv, pattern", [
    (["--scenario", "bogus"], r"error: --scenario: unknown scenario 'bogus'; known: flat, "),
    (["--scenario", "road-Z"], r"error: --scenario: unknown scenario 'road-Z'; known: .*road-H"),
    (["--params", "/nonexistent.toml"], r"error: /nonexistent\.toml: parameter file not found$"),
    (["--duration", "-1"], r"error: --duration: must be a positive number of s, got -1$"),
    (["--duration", "0"], r"error: --duration: must be a positive number of s, got 0$"),
    (["--duration", "nan"], r"error: --duration: must be a positive number of s, got nan$"),
    (["--rate", "0"], r"error: --rate: must be a positive number of Hz, got 0$"),
])
def test_simulate_bad_arguments(capsys, argv, pattern) -> None:
    assert main(["simulate", *argv]) == 2
    assert re.match(pattern, one_error_line(capsys))


def test_simulate_unknown_output_suffix_fails_before_simulating(tmp_path, capsys) -> None:
    out = tmp_path / "out.xyz"
    assert main(["simulate", "--duration", "0.2", "-o", str(out)]) == 2
    captured = capsys.readouterr()
    assert "scenario:" not in captured.out          # no simulation summary: it never ran
    assert captured.err.strip() == (f"error: {out}: cannot write '.xyz'; supported: .csv, "
                                    ".parquet, .blf, .asc, .mf4, .trc, .log")
    assert not out.exists()


@pytest.mark.parametrize("text, pattern", [
    ("[clutch]\nbogus_key = 1\n",
     r"error: .*params\.toml:key clutch\.bogus_key: unknown key; known: .*mu_kinetic"),
    ("[dmf]\nstiffness = [-172.0, 573.0, 20000.0]\n",
     r"error: .*params\.toml:key dmf\.stiffness\[0\]: must not be negative, got -172\.0$"),
    ("[dmf\nstiffness = 1\n", r"error: .*params\.toml:line 1, column \d+: "),
])
def test_simulate_bad_params_file(tmp_path, capsys, text, pattern) -> None:
    path = _params_file(tmp_path, text)
    assert main(["simulate", "--duration", "0.2", "--params", str(path)]) == 2
    assert re.match(pattern, one_error_line(capsys))


def test_scenarios_unknown_name(capsys) -> None:
    assert main(["scenarios", "bogus"]) == 2
    assert "unknown scenario 'bogus'" in one_error_line(capsys)


def test_diagnose_text_file_named_blf(tmp_path, capsys) -> None:
    fake = tmp_path / "fake.blf"
    fake.write_text("hello world\n", encoding="utf-8")
    assert main(["diagnose", str(fake)]) == 2
    assert one_error_line(capsys) == (f"error: {fake}:byte 0: not a BLF file: only 12 bytes, "
                                      "shorter than the header")


def test_diagnose_empty_asc(tmp_path, capsys) -> None:
    empty = tmp_path / "empty.asc"
    empty.write_bytes(b"")
    assert main(["diagnose", str(empty)]) == 2
    assert one_error_line(capsys) == (f"error: {empty}:byte 0: no CAN frames in file "
                                      "(the file is empty)")


def test_diagnose_truncated_blf_says_what_was_lost(standstill_blf, tmp_path, capsys) -> None:
    cut = tmp_path / "cut.blf"
    data = standstill_blf.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    assert main(["diagnose", str(cut)]) == 0
    out = capsys.readouterr().out
    lost = len(data) - len(data) // 2
    assert f"WARNING   {cut}:byte {len(data) // 2}: file truncated: {lost} bytes missing" in out
    assert "no launch found" in out
    # --fail-on-warning turns the loss into exit 1, as in decode; the whole log passes
    assert main(["diagnose", str(cut), "--fail-on-warning"]) == 1
    assert main(["diagnose", str(cut), "--json", "--fail-on-warning"]) == 1
    assert main(["diagnose", str(standstill_blf), "--fail-on-warning"]) == 0


def test_compare_missing_log(tmp_path, capsys) -> None:
    missing = tmp_path / "nope.blf"
    assert main(["compare", str(missing), "-o", str(tmp_path / "out")]) == 2
    assert one_error_line(capsys) == f"error: {missing}: log file not found"


def test_compare_corrupt_blf(tmp_path, capsys) -> None:
    bad = write_corrupt_log(tmp_path / "broken.blf")
    assert main(["compare", str(bad), "-o", str(tmp_path / "out")]) == 2
    assert re.match(rf"error: {re.escape(str(bad))}:byte 0: not a BLF file", one_error_line(capsys))


def test_compare_unknown_scenario_fails_before_decoding(standstill_blf, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    assert main(["compare", str(standstill_blf), "--scenario", "bogus", "-o", str(out)]) == 2
    assert "error: --scenario: unknown scenario 'bogus'" in one_error_line(capsys)
    assert not (out / "report.json").exists()


def test_compare_unknown_tolerance_key(standstill_blf, tmp_path, capsys) -> None:
    tol = tmp_path / "tol.toml"
    tol.write_text("[bogus]\nx = 1\n", encoding="utf-8")
    assert main(["compare", str(standstill_blf), "--tolerances", str(tol),
                 "-o", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"error: {tol}:key bogus.x: unknown criterion 'bogus.x'; known: ")
    assert "kpi.slip_work_rel" in line


def test_compare_log_without_launch_and_truncated(standstill_blf, tmp_path, capsys) -> None:
    """No launch is a clear note (exit 1: nothing passed); a cut file's loss is a note too."""
    import json

    cut = tmp_path / "cut.blf"
    data = standstill_blf.read_bytes()
    cut.write_bytes(data[: 2 * len(data) // 3])
    out = tmp_path / "out"
    assert main(["compare", str(cut), "--no-figures", "-o", str(out)]) == 1
    stdout = capsys.readouterr().out
    assert "note: no launch detected in the log: nothing to compare" in stdout
    assert f"note: data lost or doubtful: {cut}:byte {2 * len(data) // 3}: file truncated" in stdout
    notes = json.loads((out / "report.json").read_text(encoding="utf-8"))["notes"]
    assert any("file truncated" in n for n in notes)


def test_report_empty_folder(tmp_path, capsys) -> None:
    empty = tmp_path / "campaign"
    empty.mkdir()
    assert main(["report", str(empty), "-o", str(tmp_path / "out")]) == 2
    assert one_error_line(capsys).startswith(f"error: {empty}: folder holds no log files (.blf, ")


def test_study_unknown_name_is_argparse_exit_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["study", "bogus"])
    assert exc.value.code == 2
    assert "invalid choice: 'bogus'" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["roughness", "--duration", "-2"],
                                  ["--scenario", "flat", "--duration", "0"]])
def test_study_bad_duration(tmp_path, capsys, argv) -> None:
    assert main(["study", *argv, "-o", str(tmp_path)]) == 2
    assert re.match(r"error: --duration: must be a positive number of s, got -?\d+$",
                    one_error_line(capsys))
    assert not list(tmp_path.iterdir())


def test_debug_shows_the_traceback(tmp_path) -> None:
    from dctval.core.errors import InputError

    with pytest.raises(InputError, match="parameter file not found"):
        main(["--debug", "simulate", "--params", str(tmp_path / "none.toml")])


# --- one command line (issue 15): bad options are one line and exit 2 before any work ---

def test_compare_output_that_is_a_file(standstill_blf, tmp_path, capsys) -> None:
    existing = tmp_path / "notes.txt"
    existing.write_text("keep me\n", encoding="utf-8")
    assert main(["compare", str(standstill_blf), "-o", str(existing)]) == 2
    line = one_error_line(capsys)
    assert line == (f"error: {existing}:-o/--output: exists and is not a folder; -o/--output "
                    "names a folder for the reports")
    assert existing.read_text(encoding="utf-8") == "keep me\n"
    # also a folder below a file
    assert main(["compare", str(standstill_blf), "-o", str(existing / "sub")]) == 2
    assert one_error_line(capsys).startswith(f"error: {existing}:-o/--output: ")


def test_report_unknown_scenario_is_one_line_before_any_work(tmp_path, capsys) -> None:
    samples = Path(__file__).resolve().parents[2] / "logs_sample"
    out = tmp_path / "out"
    assert main(["report", str(samples), "--scenario", "road-Z", "-o", str(out)]) == 2
    assert re.match(r"error: --scenario: unknown scenario 'road-Z'; known: ",
                    one_error_line(capsys))
    assert not out.exists()


def test_report_missing_input_is_exit_2(tmp_path, capsys) -> None:
    missing = tmp_path / "does_not_exist"
    assert main(["report", str(missing), "-o", str(tmp_path / "out")]) == 2
    assert one_error_line(capsys) == f"error: {missing}: no such file or folder"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv", [["--scenario", "road-B+bogus"],
                                  ["--scenario", "road-B", "--scenario", "bogus"]])
def test_compare_combined_scenarios_checked_name_by_name(standstill_blf, tmp_path, capsys,
                                                         argv) -> None:
    assert main(["compare", str(standstill_blf), *argv, "-o", str(tmp_path / "o")]) == 2
    assert "unknown scenario 'bogus'" in one_error_line(capsys)
    assert not (tmp_path / "o").exists()


def test_scenarios_plus_equals_separate_names(capsys) -> None:
    assert main(["scenarios", "road-B+wet", "--json"]) == 0
    joined = capsys.readouterr().out
    assert main(["scenarios", "road-B", "wet", "--json"]) == 0
    assert capsys.readouterr().out == joined
    assert '"road_class": "B"' in joined and '"surface": "wet' in joined


def test_study_takes_output_like_every_command() -> None:
    from dctval.cli import build_parser

    parser = build_parser()
    for argv in (["study", "slope", "-o", "X"], ["study", "slope", "--output", "X"],
                 ["study", "slope", "--out", "X"], ["compare", "l.blf", "--output", "X"],
                 ["report", "d", "-o", "X"]):
        assert str(parser.parse_args(argv).output) == "X", argv
    for command in ("compare", "report", "study", "simulate"):
        args = parser.parse_args([command] + (["x"] if command in ("compare", "report")
                                              else []) + ["--scenario", "a", "--scenario",
                                                          "b+c"])
        assert args.scenario == ["a", "b+c"], command


class _Terminal:
    def __init__(self, tty: bool) -> None:
        self.tty, self.text = tty, ""

    def isatty(self) -> bool:
        return self.tty

    def write(self, text: str) -> int:
        self.text += text
        return len(text)

    def flush(self) -> None:
        pass


def test_first_run_compile_notice_on_a_terminal_only(tmp_path, monkeypatch) -> None:
    import dctval.model
    from dctval.cli._common import announce_compile

    fake_model = tmp_path / "model"
    (fake_model / "__pycache__").mkdir(parents=True)
    monkeypatch.setattr(dctval.model, "__file__", str(fake_model / "__init__.py"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pipe, tty = _Terminal(False), _Terminal(True)
    assert not announce_compile(pipe) and pipe.text == ""          # CI logs stay clean
    assert announce_compile(tty)
    assert "compiling the model (first run only" in tty.text
    (fake_model / "__pycache__" / "integrate.rk4_chunk-189.py311.nbi").touch()
    again = _Terminal(True)
    assert not announce_compile(again) and again.text == ""        # cached: silent
