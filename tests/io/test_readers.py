"""read_frames across formats: python-can written files read back, and bad input."""

from __future__ import annotations

import gzip
from datetime import datetime
from pathlib import Path

import can
import numpy as np
import pytest
from can_fixtures import START, assert_matches_messages, make_messages, write_log

from dctval.core.errors import InputError
from dctval.io.readers import FRAME_READERS, read_frames, supported_suffixes


def local_posix(*fields: int) -> float:
    return datetime(*fields).timestamp()


@pytest.fixture(scope="module")
def classic() -> list[can.Message]:
    return make_messages(400, seed=11, fd=False, errors=False)


@pytest.mark.parametrize("suffix", [".trc", ".csv", ".db", ".log"])
def test_generic_formats_equal_python_can_logreader(tmp_path, classic, suffix):
    if suffix == ".trc":  # python-can's TRCWriter cannot write remote, FD or error frames
        messages = [m for m in classic if not m.is_remote_frame]
    else:  # classic, extended, remote, FD up to 64 bytes, error frames
        messages = make_messages(400, seed=12)
    path = write_log(tmp_path / f"x{suffix}", messages)
    reference = list(can.LogReader(path))
    table = read_frames(path)
    assert len(reference) == len(messages)
    assert table.dlc.max() == (8 if suffix == ".trc" else 64)
    # channel is a name for candump ("can1"), numbered by its digits
    assert_matches_messages(table, reference, channel=suffix not in (".log", ".trc"))
    assert table.report.counts["frames"] == len(messages)


def test_candump_channels_and_fd(tmp_path):
    messages = make_messages(300, seed=5, errors=False, channels=2)
    path = write_log(tmp_path / "fd.log", messages)
    table = read_frames(path)
    assert_matches_messages(table, list(can.LogReader(path)), channel=False)
    np.testing.assert_array_equal(table.channel, [m.channel for m in messages])


def test_mf4_through_python_can(tmp_path, classic):
    pytest.importorskip("asammdf")
    path = write_log(tmp_path / "x.mf4", classic[:100])
    reference = list(can.LogReader(path))
    assert_matches_messages(read_frames(path), reference, channel=False)


def test_asc_timestamps_are_absolute_from_the_trigger_date(tmp_path, classic):
    path = write_log(tmp_path / "x.asc", classic)
    table = read_frames(path)
    # ASCWriter writes the start to the millisecond in local time; frames to the microsecond
    truth = np.array([m.timestamp for m in classic])
    np.testing.assert_allclose(table.timestamp, truth, rtol=0, atol=1.001e-3)
    np.testing.assert_allclose(np.diff(table.timestamp), np.diff(truth), rtol=0, atol=2e-6)
    reference = list(can.ASCReader(path, relative_timestamp=False))
    np.testing.assert_allclose(table.timestamp, [m.timestamp for m in reference], atol=1e-9)
    assert_matches_messages(table, reference, timestamp_atol=1e-6)
    assert "no_start_date" not in table.report.counts


def test_asc_date_line_formats_and_negative_time(tmp_path):
    text = "\n".join([
        "date Mon Mar 4 09:15:02.250 am 2024",
        "base hex  timestamps absolute",
        "internal events logged",
        "// version 9.0.0",
        "   0.100000 1  123             Rx   d 2 11 22",
        "  -0.050000 2  7FFx            Tx   d 1 33",
        "   0.200000 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%",
        "this line is garbage",
        "   0.300000 1  124             Rx   d 8 zz 00 00 00 00 00 00 00",
        "   0.400000 CANFD   1 Rx 18DAF110x  1 0 c 12 00 01 02 03 04 05 06 07 08 09 0a 0b"
        "    0    0  0    0 0 0 0 0 0 0",
        "   0.500000 1  ErrorFrame",
        "End TriggerBlock",
    ]) + "\n"
    path = tmp_path / "hand.asc"
    path.write_text(text)
    table = read_frames(path)
    start = local_posix(2024, 3, 4, 9, 15, 2, 250000)
    np.testing.assert_allclose(table.timestamp - start, [0.1, -0.05, 0.4, 0.5], atol=1e-6)
    assert table.arbitration_id.tolist() == [0x123, 0x7FF, 0x18DAF110, 0]
    # python-can marks error frames "extended"
    assert table.is_extended.tolist() == [False, True, True, True]
    assert table.is_fd.tolist() == [False, False, True, False]
    assert table.is_error.tolist() == [False, False, False, True]
    assert table.channel.tolist() == [0, 1, 0, 0]
    assert table.dlc.tolist()[:3] == [2, 1, 12]
    assert bytes(table.data[2, :12]) == bytes(range(12))
    counts = table.report.counts
    assert counts["negative_timestamps"] == 1
    assert counts["garbage_lines"] == 2
    assert counts["events_skipped"] == 1
    assert counts["timestamps_backwards"] == 1
    lines = [pos for pos, msg in table.report.problems if "unparsable" in msg]
    assert lines == ["line 8", "line 9"]


@pytest.mark.parametrize("date, fields", [
    ("date Fri Dec 13 11:59:59.999 pm 2024", (2024, 12, 13, 23, 59, 59, 999000)),
    ("date Mi Okt 2 14:03:07.5 2024", (2024, 10, 2, 14, 3, 7, 500000)),
    ("date Thu Jan 18 07:00:00 2024", (2024, 1, 18, 7, 0, 0)),
])
def test_asc_date_variants(tmp_path, date, fields):
    path = tmp_path / "d.asc"
    path.write_text(f"{date}\nbase dec timestamps relative\n1.000000 1 291 Rx d 1 7\n"
                    "0.500000 1 291 Rx d 1 8\n")
    table = read_frames(path)
    start = local_posix(*fields)
    # "timestamps relative": each line's time is the step from the previous event
    np.testing.assert_allclose(table.timestamp - start, [1.0, 1.5], atol=1e-6)
    assert table.arbitration_id.tolist() == [291, 291]  # base dec
    assert table.data[:, 0].tolist() == [7, 8]


def test_asc_without_date_stays_relative_and_says_so(tmp_path):
    path = tmp_path / "nodate.asc"
    path.write_text("base hex timestamps absolute\n0.5 1 10 Rx d 1 01\n")
    table = read_frames(path)
    assert table.timestamp.tolist() == [0.5]
    assert table.report.counts["no_start_date"] == 1


def test_gzipped_asc_and_candump(tmp_path, classic):
    for suffix in (".asc", ".log"):
        plain = write_log(tmp_path / f"p{suffix}", classic[:50])
        gz = tmp_path / f"p{suffix}.gz"
        gz.write_bytes(gzip.compress(plain.read_bytes()))
        a, b = read_frames(plain), read_frames(gz)
        np.testing.assert_array_equal(a.timestamp, b.timestamp)
        np.testing.assert_array_equal(a.data, b.data)


def test_candump_garbage_lines_are_counted_and_reading_goes_on(tmp_path):
    path = tmp_path / "g.log"
    path.write_text("(1700000000.000100) can0 123#DEADBEEF\n"
                    "garbage without structure\n"
                    "(1700000000.000200) can1 12345678#0102\n"
                    "(1700000000.0003) can0 1G3#00\n"
                    "\n"
                    "(1699999999.000000) can0 7FF#R\n")
    table = read_frames(path)
    assert table.arbitration_id.tolist() == [0x123, 0x12345678, 0x7FF]
    assert table.is_extended.tolist() == [False, True, False]
    assert table.is_remote.tolist() == [False, False, True]
    assert table.channel.tolist() == [0, 1, 0]
    assert bytes(table.data[0, :4]) == b"\xde\xad\xbe\xef"
    assert table.report.counts["garbage_lines"] == 2
    assert [p for p, _ in table.report.problems if p.startswith("line")] == ["line 2", "line 4"]
    assert table.report.counts["timestamps_backwards"] == 1
    assert table.timestamp[2] == 1699999999.0  # kept, in file order


def test_blf_through_read_frames(blf_path, mixed_messages):
    table = read_frames(blf_path)
    assert_matches_messages(table, list(can.BLFReader(blf_path)))
    assert START <= table.timestamp[0] < START + 1


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="file not found") as info:
        read_frames(tmp_path / "nope.blf")
    assert "nope.blf" in str(info.value)


def test_unknown_suffix_lists_supported(tmp_path):
    path = tmp_path / "x.xyz"
    path.write_bytes(b"1")
    with pytest.raises(InputError) as info:
        read_frames(path)
    message = str(info.value)
    for suffix in (".blf", ".asc", ".asc.gz", ".mf4", ".trc", ".log", ".csv", ".db"):
        assert suffix in message
    assert set(supported_suffixes()) >= {s for s in FRAME_READERS}


@pytest.mark.parametrize("suffix, hint", [(".vsb", "Vector's logger tools"),
                                          (".mdf", "MF4"), (".dbc", "--dbc")])
def test_known_but_unsupported_suffix_gives_a_hint(tmp_path, suffix, hint):
    path = tmp_path / f"x{suffix}"
    path.write_bytes(b"1")
    with pytest.raises(InputError, match=hint):
        read_frames(path)


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log", ".trc", ".csv"])
def test_empty_file_is_an_error(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    with pytest.raises(InputError, match="no CAN frames in file"):
        read_frames(path)


def test_asc_with_header_only_has_no_frames(tmp_path):
    path = tmp_path / "h.asc"
    path.write_text("date Mon Mar 4 09:15:02.250 am 2024\nbase hex timestamps absolute\n")
    with pytest.raises(InputError, match="no CAN frames in file"):
        read_frames(path)


def test_candump_all_garbage_names_the_count(tmp_path):
    path = tmp_path / "bad.log"
    path.write_text("not a candump line\nnor this\n")
    with pytest.raises(InputError, match="2 unparsable lines"):
        read_frames(path)


def test_not_an_sqlite_db(tmp_path):
    path = tmp_path / "x.db"
    path.write_bytes(b"definitely not sqlite" * 100)
    with pytest.raises(InputError, match="not a valid db file"):
        read_frames(path)


@pytest.mark.shared
def test_python_can_asc_fixtures(shared_dir: Path):
    folder = shared_dir / "testdata" / "python-can"
    for name in ("logfile.asc", "test_CanMessage.asc", "test_CanFdMessage.asc",
                 "test_CanErrorFrames.asc", "test_CanMessage.asc.gz"):
        path = folder / name
        if not path.exists():
            continue
        table = read_frames(path)
        source = gzip.open(path, "rt") if name.endswith(".gz") else path
        reference = list(can.ASCReader(source, relative_timestamp=False))
        negative = table.report.counts.get("negative_timestamps", 0)  # python-can drops them
        assert len(table) == len(reference) + negative, name
        if not negative:
            assert_matches_messages(table, reference, timestamp_atol=1e-9)


def test_chunks_are_joined_in_order(tmp_path):
    from dctval.io.frames import ReadReport
    from dctval.io.logreader import FrameBuilder

    messages = make_messages(1000, seed=21)
    builder = FrameBuilder(ReadReport(), chunk=64)  # 16 chunks, the last one partial
    builder.add_all(messages)
    assert len(builder) == 1000
    assert_matches_messages(builder.table(), messages)
