"""SavvyCAN GVRET CSV: written here from the format's description, cross-checked against the
same frames written by python-can, plus seeded mutants (no exception, no silent loss)."""

from __future__ import annotations

import gzip
from pathlib import Path

import can
import numpy as np
import pytest

from dctval.core.errors import InputError
from dctval.io.gvret import (
    HEADER_LINE,
    _fields,
    _parse,
    _parse_fast,
    is_gvret_header,
    read_gvret,
)
from dctval.io.readers import read_frames

ORIGIN = 166.064_000  # [s] SavvyCAN's arbitrary time origin (µs counter of the logger)


def gvret_messages(n: int = 600, seed: int = 3) -> list[can.Message]:
    """Seeded traffic on three buses: standard and extended ids, every length 0…8, some Tx."""
    rng = np.random.default_rng(seed)
    t = ORIGIN
    out = []
    for _ in range(n):
        t += int(rng.integers(1, 2000)) * 1e-6        # whole microseconds, as GVRET stores
        ext = bool(rng.random() < 0.3)
        ident = int(rng.integers(0, 0x20000000 if ext else 0x800))
        length = int(rng.integers(0, 9))
        out.append(can.Message(timestamp=round(t, 6), arbitration_id=ident, is_extended_id=ext,
                               data=rng.integers(0, 256, length).astype(np.uint8).tobytes(),
                               channel=int(rng.integers(0, 3)), is_rx=bool(rng.random() < 0.9)))
    return out


def gvret_line(m: can.Message) -> str:
    """One line as SavvyCAN writes it: µs, 8 hex digit id, true/false, Rx/Tx, bus, LEN, bytes,
    and the trailing comma."""
    data = "".join(f"{b:02X}," for b in m.data)
    return (f"{round(m.timestamp * 1e6)},{m.arbitration_id:08X},"
            f"{'true' if m.is_extended_id else 'false'},{'Rx' if m.is_rx else 'Tx'},"
            f"{m.channel},{len(m.data)},{data}")


def write_gvret(path: Path, messages: list[can.Message], extra: list[str] = ()) -> Path:
    text = "\n".join([HEADER_LINE, *map(gvret_line, messages), *extra]) + "\n"
    if path.suffix == ".gz":
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def messages() -> list[can.Message]:
    return gvret_messages()


def test_header_detection() -> None:
    assert is_gvret_header(HEADER_LINE)
    assert is_gvret_header(HEADER_LINE + ",")
    assert is_gvret_header("\ufefftime stamp, id, extended, dir, bus, len, d1, d2")
    assert not is_gvret_header("timestamp,arbitration_id,extended,remote,error,dlc,data")
    assert not is_gvret_header("Time Stamp,ID,Extended,Dir,Bus,LEN")         # no data column
    assert not is_gvret_header("Time Stamp,ID,Extended,Dir,Bus,LEN,Data")


@pytest.mark.parametrize("name", ["savvy.csv", "savvy.txt", "savvy.log", "savvy", "savvy.csv.gz"])
def test_same_frames_as_python_can_whatever_the_suffix(tmp_path, messages, name) -> None:
    reference_path = tmp_path / "reference.csv"
    with can.CSVWriter(reference_path) as writer:            # python-can's own CSV writer
        for m in messages:
            writer.on_message_received(m)
    reference = read_frames(reference_path)
    table = read_frames(write_gvret(tmp_path / name, messages))
    assert table.report.format == "gvret"
    assert len(table) == len(reference) == len(messages)
    np.testing.assert_array_equal(table.arbitration_id, reference.arbitration_id)
    np.testing.assert_array_equal(table.is_extended, reference.is_extended)
    np.testing.assert_array_equal(table.dlc, reference.dlc)
    np.testing.assert_array_equal(table.data, reference.data)
    assert np.max(np.abs(table.timestamp - reference.timestamp)) < 1e-6
    np.testing.assert_array_equal(table.channel, [m.channel for m in messages])
    assert set(np.unique(table.channel)) == {0, 1, 2}
    assert table.is_extended.any() and (~table.is_extended).any()
    assert table.report.counts["tx_frames"] == sum(not m.is_rx for m in messages)
    assert "garbage_lines" not in table.report.counts


def test_bad_lines_are_counted_with_line_numbers(tmp_path, messages) -> None:
    extra = ["", "12,ZZZ,false,Rx,0,1,00,", "13,00000123,maybe,Rx,0,1,00,",
             "14,00000123,false,Rx,0,4,01,02,", "15,00000800,false,Rx,0,0,",
             "garbage", "16,00000123,false,Rx,0,1,1FF,"]
    path = write_gvret(tmp_path / "bad.csv", messages[:20], extra)
    table = read_gvret(path)
    assert len(table) == 20
    counts = table.report.counts
    assert counts["garbage_lines"] == 6 and counts["blank_lines"] == 1
    lines = [pos for pos, _ in table.report.problems]
    assert lines == [f"line {k}" for k in (23, 24, 25, 26, 27, 28)]
    problems = dict(table.report.problems)
    assert "id 'ZZZ' is not hexadecimal" in problems["line 23"]
    assert "2 data bytes, LEN says 4" in problems["line 25"]
    assert "out of range for a standard id" in problems["line 26"]


def test_unreadable_csv_names_the_header_and_the_dialects(tmp_path) -> None:
    path = tmp_path / "other.csv"
    path.write_text("Time,Channel,ID,Data\n0.1,1,123,00 11\n", encoding="utf-8")
    with pytest.raises(InputError) as exc:
        read_frames(path)
    message = str(exc.value)
    assert message.startswith(f"{path}:line 1: unknown CSV dialect: header "
                              "'Time,Channel,ID,Data'; known dialects: python-can CSV "
                              "(timestamp,arbitration_id,")
    assert "SavvyCAN GVRET (Time Stamp,ID,Extended,Dir,Bus,LEN,D1," in message


def test_header_only_and_all_garbage_are_one_line_errors(tmp_path) -> None:
    path = tmp_path / "empty.csv"
    path.write_text(HEADER_LINE + "\n", encoding="utf-8")
    with pytest.raises(InputError, match="no CAN frames in file"):
        read_frames(path)
    path.write_text(HEADER_LINE + "\nnonsense,\nmore nonsense\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"line 2: no CAN frames in file: 2 unparsable line"):
        read_frames(path)


def _mutate(line: str, rng: np.random.Generator) -> str:
    kind = int(rng.integers(0, 8))
    pos = int(rng.integers(0, max(len(line), 1)))
    junk = "xZ,;-\t\u00e9 .9F"
    if kind == 0:
        return line[:pos]                                          # cut
    if kind == 1:
        return line[:pos] + line[pos + 1:]                         # drop a character
    if kind == 2:
        return line[:pos] + junk[int(rng.integers(0, len(junk)))] + line[pos:]
    if kind == 3:
        fields = line.split(",")
        fields[int(rng.integers(0, len(fields)))] = ""
        return ",".join(fields)
    if kind == 4:
        fields = line.split(",")
        k = int(rng.integers(0, len(fields)))
        fields[k] = "-" + fields[k]
        return ",".join(fields)
    if kind == 5:
        return line.replace(",", ";", 1)
    if kind == 6:
        return line + ",FF" * int(rng.integers(1, 70))
    return line.upper() if rng.random() < 0.5 else line + "\r"


def test_two_hundred_mutants_raise_nothing_and_lose_nothing(tmp_path) -> None:
    """Every line after the header becomes a frame, a counted bad line or a blank line."""
    rng = np.random.default_rng(2024)
    base = [gvret_line(m) for m in gvret_messages(40, seed=11)]
    for k in range(200):
        lines = [(_mutate(x, rng) if rng.random() < 0.3 else x) for x in base]
        for line in lines:                 # the one-regex fast path agrees with the full parser
            fast = _parse_fast(line + "\n")
            assert fast is None or fast == _parse(_fields(line)), line
        path = tmp_path / f"mutant_{k}.csv"
        path.write_text("\n".join([HEADER_LINE, *lines]) + "\n", encoding="utf-8")
        try:
            table = read_frames(path)
        except InputError as exc:               # allowed only when no line is a frame
            assert "no CAN frames" in str(exc), (k, str(exc))
            continue
        counts = table.report.counts
        accounted = len(table) + counts.get("garbage_lines", 0) + counts.get("blank_lines", 0)
        assert accounted == len(lines), k
        assert counts.get("garbage_lines", 0) == sum(
            1 for _, what in table.report.problems if what.startswith("unparsable"))
        assert counts.get("bytes_past_len", 0) == sum(
            1 for _, what in table.report.problems if what.startswith("data bytes past"))
        assert table.data.shape == (len(table), 64)
        assert np.all(table.dlc <= 64)


def test_decode_gvret_with_one_dbc_per_bus(tmp_path, capsys) -> None:
    """SavvyCAN counts buses from 0: '--bus-dbc 1 x.dbc' and 'bus 1' are its second bus."""
    from dctval.cli import main

    dbc = tmp_path / "body.dbc"
    dbc.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: X\nBO_ 299 BODY: 2 X\n'
                   ' SG_ Speed : 0|16@1+ (0.01,0) [0|655.35] "kph" X\n', encoding="utf-8")
    msgs = [can.Message(timestamp=ORIGIN + k * 0.02, arbitration_id=0x12B, channel=bus,
                        is_extended_id=False, data=(k * 100 + bus).to_bytes(2, "little"))
            for k in range(50) for bus in (0, 1)]
    log = write_gvret(tmp_path / "two_buses.csv", msgs)
    for name in ("1", "bus 1"):
        out = tmp_path / "speed.csv"
        assert main(["decode", str(log), "--bus-dbc", name, str(dbc), "-o", str(out)]) == 0
        lines = capsys.readouterr().out.splitlines()
        assert lines[0] == f"log:      {log}  (gvret)"
        assert f"dbc:      {dbc}  (channel bus 1)" in lines
        assert "channels: bus 0 (50 frames), bus 1 (50 frames)" in lines
        assert "channel:  50 frames on other channels skipped (no DBC for them)" in lines
        import pandas as pd

        header = out.read_text(encoding="utf-8").splitlines()[0]
        assert header.startswith(f"# dctval export: time [s] relative to start_time = {ORIGIN!r}"
                                 " s of the logger's clock")      # µs counter, not POSIX
        frame = pd.read_csv(out, comment="#")
        np.testing.assert_allclose(frame["time [s]"], np.arange(50) * 0.02, atol=1e-9)
        speed = frame["BODY.Speed [m/s]"].to_numpy()
        np.testing.assert_allclose(speed, (np.arange(50) * 100 + 1) * 0.01 / 3.6)
