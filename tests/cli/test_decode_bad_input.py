"""Golden tests of ``dctval decode`` on every kind of bad input the ingestion issue lists.

Each failing case must end with ONE line ``error: <file>:<position>: <problem>`` on stderr and
exit code 2 (no traceback); each case that only warns must exit 0 and put a ``WARNING`` line
naming file, first position and count at the top of the summary, with nothing lost silently.
The logs are written here with python-can's writers (rig traffic of test_decode_cli.py) and
then damaged on purpose.
"""

from __future__ import annotations

import gzip
import subprocess
import sys
from pathlib import Path

import can
import pytest
from test_decode_cli import REPO, rig_messages, write

from dctval.cli import main

N_FRAMES = 1263  # frames of rig_messages(): 1251 data + 10 unknown-id + 2 error frames


def run_cli(capsys, *argv) -> tuple[int, list[str], list[str]]:
    """Exit code, stdout lines and stderr lines of ``dctval decode ARGV``."""
    code = main(["decode", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out.splitlines(), captured.err.splitlines()


def warnings_of(out: list[str]) -> list[str]:
    """The WARNING lines, which must all come right after the log: and dbc: lines."""
    lines = [line for line in out if line.startswith("WARNING")]
    assert out[2:2 + len(lines)] == lines
    return [line.removeprefix("WARNING").strip() for line in lines]


def frames_read(out: list[str]) -> int:
    line = next(line for line in out if line.startswith("frames:"))
    return int(line.split(":", 1)[1].split("read")[0].replace(" ", ""))


def one_error_line(code: int, out: list[str], err: list[str]) -> str:
    assert code == 2
    assert out == []
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and "Traceback" not in err[0]
    return err[0]


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("bad_input")
    for suffix in (".blf", ".asc", ".log"):
        write(folder / f"good{suffix}")
    return folder


# --- errors: one line, exit 2 ------------------------------------------------------------

def test_missing_file(tmp_path, capsys):
    path = tmp_path / "nope.blf"
    line = one_error_line(*run_cli(capsys, path))
    assert line == f"error: {path}: file not found"


def test_unknown_suffix_lists_the_supported_ones(tmp_path, capsys):
    path = tmp_path / "launch.xyz"
    path.write_text("1")
    line = one_error_line(*run_cli(capsys, path))
    assert line.startswith(f"error: {path}: unknown log format .xyz; supported: .blf .asc ")
    assert all(s in line.split() for s in (".mf4", ".trc", ".log", ".csv", ".db", ".asc.gz"))


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log", ".mf4"])
def test_empty_log(tmp_path, capsys, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    line = one_error_line(*run_cli(capsys, path))
    assert line == f"error: {path}:byte 0: no CAN frames in file (the file is empty)"


def test_blf_with_a_header_only(tmp_path, capsys):
    path = tmp_path / "header_only.blf"
    with can.BLFWriter(path):
        pass
    line = one_error_line(*run_cli(capsys, path))
    assert line == f"error: {path}: no CAN frames in file"


def test_dbc_syntax_error_names_its_line(logs, tmp_path, capsys):
    dbc = tmp_path / "broken.dbc"
    dbc.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: A\nBO_ 1 X: 1 A\n'
                   ' SG_ S : 0|8@1+ (1,0) [0|0] "" A\n\nBO_ 2 Y 8 A\n')
    line = one_error_line(*run_cli(capsys, logs / "good.blf", "--dbc", dbc))
    assert line.startswith(f"error: {dbc}:line 8, column ")
    assert "DBC syntax error near" in line


def test_dbc_matching_no_frame_id_is_not_an_empty_log(logs, tmp_path, capsys):
    dbc = tmp_path / "vehicle.dbc"
    dbc.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: A\nBO_ 1 X: 1 A\n'
                   ' SG_ S : 0|8@1+ (1,0) [0|0] "" A\n')
    line = one_error_line(*run_cli(capsys, logs / "good.blf", "--dbc", dbc))
    assert line.startswith(f"error: {dbc}: matches none of the 6 frame ids in "
                           f"{logs / 'good.blf'} (is it the DBC of this bus?); the log's "
                           "busiest ids: 0x100 (1000 frames), ")


def test_every_zlib_container_corrupt(logs, tmp_path, capsys):
    path = tmp_path / "corrupt_all.blf"
    content = bytearray((logs / "good.blf").read_bytes())
    # python-can writes one container here: break its zlib header (2 bytes after 144 + 32)
    assert len(content) < 130_000
    content[144 + 32: 144 + 36] = b"\xff\xff\xff\xff"
    path.write_bytes(bytes(content))
    declared = int.from_bytes(content[144 + 24: 144 + 28], "little")  # uncompressed size
    line = one_error_line(*run_cli(capsys, path))
    assert line == (f"error: {path}:byte 144: no CAN frames in file: corrupt zlib container "
                    f"skipped ({declared} bytes of objects lost); {N_FRAMES} objects the header "
                    "declares are lost")


def test_unsupported_compression_method(logs, tmp_path, capsys):
    path = tmp_path / "method9.blf"
    content = bytearray((logs / "good.blf").read_bytes())
    content[144 + 16: 144 + 18] = (9).to_bytes(2, "little")  # the container's method field
    path.write_bytes(bytes(content))
    line = one_error_line(*run_cli(capsys, path))
    assert line.startswith(f"error: {path}:byte 144: no CAN frames in file: unsupported "
                           "compression method 9: container skipped")


def test_all_garbage_text_log(tmp_path, capsys):
    path = tmp_path / "garbage.log"
    path.write_text("hello\n(12.5) can0 XYZ#00\n")
    line = one_error_line(*run_cli(capsys, path))
    assert line.startswith(f"error: {path}:line 1: no CAN frames in file: 2 unparsable lines, "
                           "the first: unparsable line")


def test_corrupt_gzip_and_mf4_name_the_file(tmp_path, capsys):
    for name in ("a.asc.gz", "a.trc.gz", "a.blf.gz"):
        path = tmp_path / name
        path.write_bytes(b"this is not gzip data")
        line = one_error_line(*run_cli(capsys, path))
        assert line.startswith(f"error: {path}:") and "gzip" in line.lower()
    path = tmp_path / "a.mf4"
    path.write_bytes(b"not an MDF file at all" * 10)
    line = one_error_line(*run_cli(capsys, path))
    assert line.startswith(f"error: {path}: not a valid mf4 file: ")


# --- warnings: exit 0, WARNING at the top, nothing lost silently --------------------------

def test_truncated_blf_keeps_what_was_read_and_says_how_much_was_lost(tmp_path, capsys):
    full = tmp_path / "full.blf"
    with can.BLFWriter(full, max_container_size=2048) as writer:
        for m in rig_messages():
            writer.on_message_received(m)
    content = full.read_bytes()
    path = tmp_path / "cut.blf"
    cut = len(content) * 3 // 5
    path.write_bytes(content[:cut])
    reference = len(list(can.BLFReader(path)))  # python-can stops silently at the cut
    assert 0 < reference < N_FRAMES
    code, out, err = run_cli(capsys, path)
    assert code == 0 and err == []
    assert frames_read(out) == reference
    warnings = warnings_of(out)
    assert warnings[0] == (f"{path}:byte {cut}: file truncated: {len(content) - cut} bytes "
                           f"missing; the {reference} frames before the cut are kept")
    assert (f"{path}:header: {N_FRAMES - reference} objects lost in all (the file header's "
            "object count minus those read)") in warnings
    code, _, _ = run_cli(capsys, path, "--fail-on-warning")
    assert code == 1


def test_corrupt_zlib_container_is_skipped_and_the_rest_read(tmp_path, capsys):
    full = tmp_path / "full.blf"
    with can.BLFWriter(full, max_container_size=4096) as writer:
        for m in rig_messages():
            writer.on_message_received(m)
    content = bytearray(full.read_bytes())
    offsets = [i for i in range(144, len(content) - 16)
               if content[i:i + 4] == b"LOBJ" and content[i + 12] == 10]
    assert len(offsets) > 5
    second = offsets[1]
    content[second + 32: second + 36] = b"\xff\xff\xff\xff"
    path = tmp_path / "corrupt.blf"
    path.write_bytes(bytes(content))
    code, out, _ = run_cli(capsys, path)
    assert code == 0
    warnings = warnings_of(out)
    assert warnings[0] == f"{path}:byte {second}: 1 corrupt zlib container(s) skipped"
    lost = next(w for w in warnings if "objects lost in all" in w)
    n_lost = int(lost.split(": ")[1].split()[0])
    assert frames_read(out) + n_lost == N_FRAMES
    assert 0 < n_lost < N_FRAMES // 2  # one container of several, not the rest of the file


@pytest.mark.parametrize("suffix", [".asc", ".log"])
def test_garbage_lines_are_counted_with_line_numbers(logs, tmp_path, capsys, suffix):
    lines = (logs / f"good{suffix}").read_text().splitlines()
    bad = {20: "garbage in the middle", 300: "12.5 1 12G Rx d 1 00" if suffix == ".asc"
           else "(1718184600.5) can0 12G#00"}
    for lineno, text in sorted(bad.items()):
        lines.insert(lineno - 1, text)
    path = tmp_path / f"garbage{suffix}"
    path.write_text("\n".join(lines) + "\n")
    code, out, _ = run_cli(capsys, path)
    assert code == 0
    assert frames_read(out) == N_FRAMES  # reading went on after each bad line
    assert warnings_of(out)[0] == (f"{path}:line 20: 2 unparsable line(s) skipped "
                                   "(lines 20, 300)")
    assert "  problem at line 300: unparsable line (invalid literal for int() with base 16: " \
           "'12G'): " in "\n".join(out)


def test_timestamps_going_backwards_are_reported_and_kept(tmp_path, capsys):
    messages = rig_messages()
    messages[100], messages[101] = messages[101], messages[100]
    path = tmp_path / "back.log"
    with can.CanutilsLogWriter(path) as writer:
        for m in messages:
            writer.on_message_received(m)
    code, out, _ = run_cli(capsys, path)
    assert code == 0
    assert frames_read(out) == N_FRAMES
    assert warnings_of(out)[0] == f"{path}:frame 101: 1 timestamp(s) go backwards (kept in " \
                                  "file order)"
    assert "  problem at frame 101: timestamp goes back by 0.001000 s (kept)" in out


def test_truncated_gzip_keeps_the_lines_before_the_break(logs, tmp_path, capsys):
    packed = gzip.compress((logs / "good.asc").read_bytes())
    path = tmp_path / "cut.asc.gz"
    path.write_bytes(packed[: len(packed) // 2])
    code, out, _ = run_cli(capsys, path)
    assert code == 0
    n = frames_read(out)
    assert 0 < n < N_FRAMES
    assert warnings_of(out)[0].endswith(f"the {n} frames before the break are kept")


def test_mostly_unknown_ids_warn_that_the_dbc_may_be_wrong(tmp_path, capsys):
    path = tmp_path / "other_bus.blf"
    with can.BLFWriter(path) as writer:
        for k in range(30):
            writer.on_message_received(can.Message(timestamp=1e9 + k * 0.01, data=bytes(8),
                                                   arbitration_id=0x300 + k % 3,
                                                   is_extended_id=False))
        writer.on_message_received(can.Message(timestamp=1e9 + 0.5, data=bytes(8),
                                               arbitration_id=0x120,  # ENG_1 of the rig
                                               is_extended_id=False))
    code, out, _ = run_cli(capsys, path)
    assert code == 0
    found = warnings_of(out)
    assert found[0] == (f"{path}: 30 of 31 data frames (97%) have ids the DBC does not "
                        "know: is it the DBC of this bus?")
    assert found[1].startswith(f"{path}: 17 of 19 mapped quantities have no samples: "
                               "engine_speed (TCU_1.TCU_InputSpeed), clutch1_speed ")
    assert len(found) == 2


def test_a_clean_log_has_no_warning(tmp_path, capsys):
    path = tmp_path / "clean.blf"
    with can.BLFWriter(path) as writer:
        for m in rig_messages():
            if m.arbitration_id != 0x120 or len(m.data) == 8:  # no short frame
                writer.on_message_received(m)
    # a map of the quantities this log carries (the rig map's TCU_2 and ESP_2 are not in it)
    cmap = tmp_path / "present.map.toml"
    cmap.write_text('[channels]\nengine_speed = "TCU_1.TCU_InputSpeed"\n'
                    'accel_x = { signal = "ACC_Body.ACC_X" }\n'
                    'wheel_speed_fl = { signal = "ESP_1.ESP_WheelSpeed_FL", channel = "CAN1" }\n',
                    encoding="utf-8")
    code, out, _ = run_cli(capsys, path, "--map", cmap, "--fail-on-warning")
    assert code == 0
    assert warnings_of(out) == []
    # with the rig map, the missing quantities are a warning, and --fail-on-warning fails
    code, out, _ = run_cli(capsys, path, "--fail-on-warning")
    assert code == 1
    assert [w.split(": ", 1)[1][:40] for w in warnings_of(out)] == [
        "6 of 19 mapped quantities have no sample"]


def test_real_command_prints_one_line_and_no_traceback(logs, tmp_path):
    path = tmp_path / "cut.blf"
    content = (logs / "good.blf").read_bytes()
    path.write_bytes(content[:100])  # inside the file header: not a single container
    proc = subprocess.run([sys.executable, "-m", "dctval", "decode", str(path)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr == (f"error: {path}:byte 100: no CAN frames in file: file truncated: "
                           f"{len(content) - 100} bytes missing; {N_FRAMES} objects the header "
                           "declares are lost\n")
