"""The BLF fast path against python-can's BLFReader, and its handling of damaged files."""

from __future__ import annotations

import zlib
from pathlib import Path

import can
import numpy as np
import pytest
from can.io.blf import CAN_ERROR_EXT_STRUCT, CAN_FD_MSG_STRUCT
from can_fixtures import (
    START,
    assert_matches_messages,
    blf_file,
    blf_object,
    can_fd64_body,
    can_message_body,
    make_messages,
    write_log,
)

from dctval.core.errors import InputError
from dctval.io.blf import parse_blf, read_blf


def python_can(path: Path) -> list[can.Message]:
    return list(can.BLFReader(path))


@pytest.mark.parametrize("container", [128 * 1024, 4096, 333])
def test_equals_blfreader_for_mixed_traffic(tmp_path, mixed_messages, container):
    path = write_log(tmp_path / "m.blf", mixed_messages, max_container_size=container)
    table = read_blf(path)
    reference = python_can(path)
    assert_matches_messages(table, reference)
    # python-can keeps CAN_ERROR_EXT rows too; everything else is a data frame
    assert table.report.counts["error_frames"] == sum(m.is_error_frame for m in mixed_messages)
    assert table.report.counts["frames"] == len(mixed_messages)


@pytest.mark.parametrize("chunk", [7, 37, 130])
def test_objects_spanning_several_containers(tmp_path, chunk):
    # python-can's BLFWriter loses data with containers smaller than an object, so cut the
    # object stream ourselves: with 7-byte containers every object spans 5 to 17 of them
    rng = np.random.default_rng(chunk)
    ids = rng.integers(0, 0x800, 80).tolist()
    objects = [blf_object(1, can_message_body(1 + i % 3, can_id, bytes([i % 256] * (i % 9))),
                          1000 * i) for i, can_id in enumerate(ids)]
    objects += [blf_object(101, can_fd64_body(2, 0x80000000 | 77, bytes(range(64)), dlc=15,
                                              fd_flags=0x1000), 10**8)]
    path = tmp_path / "span.blf"
    path.write_bytes(blf_file(objects, chunk_bytes=chunk))
    table = read_blf(path)
    assert table.arbitration_id.tolist() == ids + [77]
    assert_matches_messages(table, python_can(path))
    assert not table.report.counts.get("resyncs")


def test_uncompressed_containers_equal_blfreader(tmp_path, mixed_messages):
    path = write_log(tmp_path / "raw.blf", mixed_messages, compression_level=0,
                     max_container_size=2000)
    assert_matches_messages(read_blf(path), python_can(path))


def test_values_round_trip_from_the_written_messages(blf_path, mixed_messages):
    # BLFWriter stores channel + 1 and ns offsets from a start truncated to ms
    table = read_blf(blf_path)
    assert_matches_messages(table, mixed_messages, timestamp_atol=1.1e-9)


def test_raw_object_types_and_header_versions_equal_blfreader(tmp_path):
    rng = np.random.default_rng(3)
    objects = []
    for i in range(60):
        ts = int(rng.integers(0, 10**10))
        data = rng.integers(0, 256, 8, dtype=np.uint8).tobytes()
        kind = i % 5
        if kind == 0:  # CAN_MESSAGE2, 10 µs resolution, v1 header
            objects.append(blf_object(86, can_message_body(2, 0x80000000 | 0x1ABCDEF, data)
                                      + b"\x00" * 8, ts // 10**4, flags=1))
        elif kind == 1:  # CAN_MESSAGE with a version-2 header, remote
            objects.append(blf_object(1, can_message_body(1, 0x123, b"", flags=0x80, dlc=3),
                                      ts, version=2))
        elif kind == 2:  # CAN_FD_MESSAGE_64, 64 bytes, FD + BRS, extended
            payload = rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
            objects.append(blf_object(101, can_fd64_body(3, 0x80000000 | 0x18DAF110, payload,
                                                         dlc=15, fd_flags=0x3000), ts))
        elif kind == 3:  # CAN_FD_MESSAGE_64, classic frame on an FD channel, 5 bytes
            objects.append(blf_object(101, can_fd64_body(1, 0x7FF, data[:5], dlc=5,
                                                         fd_flags=0), ts))
        else:  # CAN_FD_MESSAGE, 20 valid bytes
            body = CAN_FD_MSG_STRUCT.pack(2, 0, 11, 0x555, 0, 0, 0x1, 20,
                                          rng.integers(0, 256, 64, dtype=np.uint8).tobytes())
            objects.append(blf_object(100, body, ts))
    path = tmp_path / "raw.blf"
    path.write_bytes(blf_file(objects, per_container=7))
    table = read_blf(path)
    reference = python_can(path)
    assert len(reference) == 60
    assert_matches_messages(table, reference)
    assert table.is_fd.sum() == 24  # 12 FD64 with FDF + 12 CAN_FD_MESSAGE with EDL
    assert set(table.channel.tolist()) == {0, 1, 2}


def test_error_overload_and_unknown_objects_are_counted_and_kept(tmp_path):
    good = can_message_body(1, 0x100, b"\x01\x02")
    objects = [
        blf_object(1, good, 1000_000),
        blf_object(2, b"\x02\x00\x04\x00\x00\x00\x00\x00", 2000_000),          # CAN_ERROR ch 2
        blf_object(73, CAN_ERROR_EXT_STRUCT.pack(1, 0, 0, 0, 0, 2, 0, 0x7E0, 0,
                                                 b"\xaa\xbb" + b"\x00" * 6), 3000_000),
        blf_object(104, bytes([1, 9, 12]) + b"\x00" * 9 + (0x123).to_bytes(4, "little")
                   + b"\x00" * 28 + bytes(range(12)) + b"\x00" * 52, 4000_000),  # CAN_FD_ERROR_64
        blf_object(3, b"\x01\x00\x00\x00\x00\x00\x00\x00", 5000_000),          # overload
        blf_object(96, b"\x00" * 40, 6000_000),                                # GLOBAL_MARKER
        blf_object(999, b"\x00" * 12, 7000_000),                               # unknown type
        blf_object(999, b"\x00" * 12, 7500_000),
        blf_object(1, good, 8000_000),
    ]
    path = tmp_path / "errors.blf"
    path.write_bytes(blf_file(objects, per_container=4))
    table = read_blf(path)
    counts = table.report.counts
    assert len(table) == 5
    assert table.is_error.tolist() == [False, True, True, True, False]
    assert counts["error_frames"] == 3
    assert counts["error_frames.CAN_ERROR"] == 1
    assert counts["error_frames.CAN_ERROR_EXT"] == 1
    assert counts["error_frames.CAN_FD_ERROR_64"] == 1
    assert counts["overload_frames"] == 1
    assert counts["objects_skipped.GLOBAL_MARKER"] == 1
    assert counts["objects_skipped.type_999"] == 2
    assert counts["unknown_objects"] == 3
    assert table.channel.tolist() == [0, 1, 0, 0, 0]
    np.testing.assert_allclose(table.timestamp - table.timestamp[0],
                               [0, 1e-3, 2e-3, 3e-3, 7e-3], atol=1e-6)
    fd_error = 3
    assert table.arbitration_id[fd_error] == 0x123 and table.dlc[fd_error] == 12
    assert bytes(table.data[fd_error, :12]) == bytes(range(12))
    # python-can yields only the data frames and CAN_ERROR_EXT: ours minus the two extra rows
    reference = python_can(path)
    keep = np.array([True, False, True, False, True])
    assert_matches_messages(table.select(keep), reference)


def test_timestamps_beyond_2_53_are_exact(tmp_path):
    raw = [2**53 + 12345, 2**60 + 987654321, 5]
    objects = [blf_object(1, can_message_body(1, 1, b"\x00"), ts) for ts in raw]
    path = tmp_path / "big.blf"
    path.write_bytes(blf_file(objects))
    table = read_blf(path)
    assert_matches_messages(table, python_can(path))


@pytest.mark.parametrize("seed", [0, 1])
def test_truncated_file_keeps_a_prefix_and_reports_bytes_lost(tmp_path, seed):
    messages = make_messages(1500, seed=seed)
    full_path = write_log(tmp_path / "full.blf", messages, max_container_size=8192)
    content = full_path.read_bytes()
    full = parse_blf(content)
    rng = np.random.default_rng(seed)
    cuts = sorted({200, len(content) - 1, *rng.integers(150, len(content), 25).tolist()})
    previous = 0
    for cut in cuts:
        try:
            table = parse_blf(content[:cut])
        except InputError as exc:  # only when nothing at all was readable
            assert previous == 0 and "no CAN frames" in str(exc)
            continue
        n = len(table)
        assert 0 < n <= len(full)
        assert n >= previous  # more bytes never give fewer frames
        previous = n
        for column in ("timestamp", "arbitration_id", "dlc", "channel", "is_error"):
            np.testing.assert_array_equal(getattr(table, column), getattr(full, column)[:n])
        np.testing.assert_array_equal(table.data, full.data[:n])
        counts = table.report.counts
        assert counts["bytes_lost"] == len(content) - cut
        # the header (written at close) still counts every message: the rest is lost
        assert counts.get("objects_missing", 0) == len(messages) - n
        assert table.report.first["bytes_lost"] == (f"byte {cut}", f"file truncated: "
                                                    f"{len(content) - cut} bytes missing")


def test_truncated_inside_the_first_container_header_is_an_error(tmp_path):
    content = write_log(tmp_path / "a.blf", make_messages(10)).read_bytes()
    with pytest.raises(InputError, match="no CAN frames"):
        parse_blf(content[:150], path="cut.blf")
    with pytest.raises(InputError, match="not a BLF file"):
        parse_blf(content[:40], path="cut.blf")


def test_corrupt_zlib_container_is_skipped_and_reading_goes_on(tmp_path):
    objects = [blf_object(1, can_message_body(1, i, bytes([i])), 1000 * i) for i in range(30)]
    path = tmp_path / "corrupt.blf"
    path.write_bytes(blf_file(objects, per_container=10, corrupt={1}))
    table = read_blf(path)
    assert table.arbitration_id.tolist() == list(range(10)) + list(range(20, 30))
    assert table.report.counts["corrupt_containers"] == 1
    positions = [pos for pos, msg in table.report.problems if "corrupt" in msg]
    assert len(positions) == 1 and positions[0].startswith("byte ")
    assert table.report.first["corrupt_containers"][0] == positions[0]
    assert table.report.counts["objects_missing"] == 10  # header: 30 objects, 20 read
    # the declared uncompressed size of the lost container: its ten objects
    assert table.report.counts["container_bytes_skipped"] == len(b"".join(objects[10:20]))
    with pytest.raises(zlib.error):  # python-can stops here
        python_can(path)


def test_unsupported_compression_is_counted(tmp_path):
    objects = [blf_object(1, can_message_body(1, 7, b"\x01"), 10)]
    path = tmp_path / "method5.blf"
    path.write_bytes(blf_file(objects, method=5))
    with pytest.raises(InputError, match="byte 144: no CAN frames in file: unsupported "
                       "compression method 5.*1 objects the header declares are lost"):
        read_blf(path)
    mixed = blf_file(objects, method=2)
    other = blf_file(objects, method=5)
    combined = mixed + other[144:]  # a zlib container followed by a method-5 container
    table = parse_blf(combined)
    assert len(table) == 1
    assert table.report.counts["unsupported_compression"] == 1


def test_header_only_file_has_no_frames(tmp_path):
    path = tmp_path / "empty.blf"
    with can.BLFWriter(path):
        pass
    with pytest.raises(InputError, match="no CAN frames in file"):
        read_blf(path)


def test_not_a_blf_file(tmp_path):
    path = tmp_path / "x.blf"
    path.write_bytes(b"hello world, this is not binary logging format at all" * 3)
    with pytest.raises(InputError, match="LOGG") as info:
        read_blf(path)
    assert str(path) in str(info.value) and "byte 0" in str(info.value)


def test_gzipped_blf(tmp_path, mixed_messages):
    import gzip

    path = write_log(tmp_path / "m.blf", mixed_messages[:200])
    gz = tmp_path / "m.blf.gz"
    gz.write_bytes(gzip.compress(path.read_bytes()))
    assert_matches_messages(read_blf(gz), python_can(path))


def test_capacity_growth_when_containers_understate_their_size(tmp_path):
    # declared uncompressed size 0 -> the preallocation is far too small and must grow
    objects = [blf_object(1, can_message_body(1, i % 2048, b"\x05" * 8), i) for i in range(500)]
    content = bytearray(blf_file(objects, per_container=500))
    content[144 + 16 + 8: 144 + 16 + 12] = (0).to_bytes(4, "little")
    table = parse_blf(bytes(content))
    assert len(table) == 500
    assert table.arbitration_id.tolist() == [i % 2048 for i in range(500)]
    assert START - 1 < table.timestamp[0] < START + 1


@pytest.mark.shared
def test_python_can_fixture_files(shared_dir):
    files = sorted((shared_dir / "testdata" / "python-can").glob("*.blf"))
    if not files:
        pytest.skip("no python-can BLF fixtures")
    for path in files:
        reference = python_can(path)
        table = read_blf(path)
        assert_matches_messages(table, reference)
        over_8 = sum(1 for m in reference if not m.is_fd and m.dlc > 8)
        assert table.report.counts.get("classic_dlc_over_8", 0) == over_8


def test_dlc_above_8_and_unknown_header_version_are_counted(tmp_path):
    objects = [
        blf_object(1, can_message_body(1, 0x10, b"\x01" * 8, dlc=15), 10),
        blf_object(1, can_message_body(1, 0x11, b"\x02" * 8), 20, version=3),
        blf_object(1, can_message_body(1, 0x12, b"\x03" * 8), 30),
    ]
    path = tmp_path / "odd.blf"
    path.write_bytes(blf_file(objects))
    table = read_blf(path)
    assert table.arbitration_id.tolist() == [0x10, 0x12]
    assert table.dlc.tolist() == [8, 8]
    assert table.report.counts["classic_dlc_over_8"] == 1
    assert table.report.counts["unknown_header_version"] == 1
    reference = python_can(path)
    assert [m.dlc for m in reference] == [15, 8]  # python-can keeps the raw DLC byte
    assert_matches_messages(table, reference)


def test_progress_bar_only_when_asked(blf_path, capsys):
    read_blf(blf_path)
    assert capsys.readouterr().err == ""  # stderr is not a terminal under pytest
    read_blf(blf_path, progress=True)
    err = capsys.readouterr().err
    assert "read BLF" in err and "100.0%" in err


def test_garbage_between_objects_is_skipped_and_located(tmp_path):
    objects = [blf_object(1, can_message_body(1, i, bytes([i])), 1000 * i) for i in range(6)]
    objects.insert(3, b"\x13\x37" * 20)  # 40 bytes that are no object
    path = tmp_path / "garbage.blf"
    path.write_bytes(blf_file(objects, per_container=10))
    table = read_blf(path)
    assert table.arbitration_id.tolist() == list(range(6))
    assert table.report.counts["resyncs"] == 1
    assert table.report.counts["bytes_skipped"] == 40
    assert any(pos == "byte 144" and "skipped 40 bytes" in msg
               for pos, msg in table.report.problems)


def _message_strategy():
    from hypothesis import strategies as st

    classic = st.builds(
        lambda t, i, ext, data, ch, rx: can.Message(
            timestamp=t, arbitration_id=i if ext else i & 0x7FF, is_extended_id=ext,
            data=data, channel=ch, is_rx=rx),
        st.floats(0, 1e5), st.integers(0, 0x1FFFFFFF), st.booleans(),
        st.binary(max_size=8), st.integers(0, 15), st.booleans())
    fd = st.builds(
        lambda t, i, n, ch, brs: can.Message(
            timestamp=t, arbitration_id=i, is_extended_id=True, is_fd=True,
            bitrate_switch=brs, data=bytes(range(n)), channel=ch),
        st.floats(0, 1e5), st.integers(0, 0x1FFFFFFF),
        st.sampled_from([0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64]), st.integers(0, 15),
        st.booleans())
    remote = st.builds(
        lambda t, i, dlc: can.Message(timestamp=t, arbitration_id=i, is_remote_frame=True,
                                      is_extended_id=False, dlc=dlc, channel=0),
        st.floats(0, 1e5), st.integers(0, 0x7FF), st.integers(0, 8))
    error = st.builds(lambda t, ch: can.Message(timestamp=t, is_error_frame=True, channel=ch),
                      st.floats(0, 1e5), st.integers(0, 15))
    return st.lists(st.one_of(classic, fd, remote, error), min_size=1, max_size=300)


@pytest.mark.slow
def test_property_any_traffic_equals_blfreader(tmp_path_factory):
    """Hypothesis: any mix of classic/FD/remote/error frames, container size, compression."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    folder = tmp_path_factory.mktemp("prop")

    @settings(max_examples=40, deadline=None)
    @given(messages=_message_strategy(), container=st.integers(120, 3000),
           start=st.floats(1e9, 2e9), level=st.sampled_from([0, 1, 6]))
    def check(messages, container, start, level):
        for m in messages:
            m.timestamp += start
        path = folder / "p.blf"
        write_log(path, messages, max_container_size=container, compression_level=level)
        assert_matches_messages(read_blf(path), python_can(path))

    check()


@pytest.mark.parametrize("systemtime", [
    (2024, 2, 4, 29, 23, 59, 58, 999), (1980, 1, 2, 1, 0, 0, 0, 0), (2038, 1, 2, 19, 3, 14, 8, 1),
    (0, 0, 0, 0, 0, 0, 0, 0), (2023, 2, 3, 29, 0, 0, 0, 0), (2023, 13, 0, 1, 0, 0, 0, 0),
    (2023, 1, 0, 1, 24, 0, 0, 0), (2023, 1, 0, 1, 0, 0, 0, 1000), (65535,) * 8,
    (9999, 12, 5, 31, 23, 59, 59, 999),
])
def test_start_time_as_python_can(systemtime):
    """The header's SYSTEMTIME → POSIX time, read without importing python-can, equals
    python-can's ``systemtime_to_timestamp`` (0 for a date that does not exist)."""
    from can.io.blf import systemtime_to_timestamp as reference

    from dctval.io.blf import systemtime_to_timestamp

    assert systemtime_to_timestamp(systemtime) == reference(systemtime)
