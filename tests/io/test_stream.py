"""Streamed decode: chunked frame sources and exports equal to the in-memory path."""

from __future__ import annotations

import json

import can
import cantools
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from dctval.core.channels import ChannelMap
from dctval.io.decode import decode
from dctval.io.export_layout import read_parquet_export, read_parquet_signals
from dctval.io.frames import FrameTable
from dctval.io.readers import read_frames
from dctval.io.stream import frame_chunks
from dctval.io.stream_decode import decode_to_file
from dctval.io.writers import write_recording

START = 1_718_000_000.5  # [s] POSIX

DBC = """VERSION ""
NS_ :
BS_:
BU_: ECU
BO_ 256 EMS: 8 ECU
 SG_ EngSpd : 0|16@1+ (0.25,0) [0|16383] "rpm" ECU
 SG_ Temp : 16|8@1- (1,40) [-40|200] "C" ECU
BO_ 512 ESP: 8 ECU
 SG_ VehSpd : 7|16@0+ (0.01,0) [0|300] "km/h" ECU
 SG_ Flag : 16|1@1+ (1,0) [0|1] "flag" ECU
BO_ 768 LATE: 4 ECU
 SG_ Code : 0|8@1+ (1,0) [0|10] "" ECU
"""


def _messages(n: int, seed: int = 3) -> list[can.Message]:
    """EMS (8 B, some 2 B: Temp cut off) and ESP on channels 0/1, unknown ids, LATE only at
    the end."""
    rng = np.random.default_rng(seed)
    out = []
    t = START
    for i in range(n):
        t += float(rng.uniform(1e-5, 4e-4))
        kind = i % 5
        if kind in (0, 1):
            length = 2 if rng.random() < 0.05 else 8
            out.append(can.Message(timestamp=t, arbitration_id=256, is_extended_id=False,
                                   channel=0, data=rng.integers(0, 256, length,
                                                                dtype=np.uint8).tobytes()))
        elif kind == 2:
            out.append(can.Message(timestamp=t, arbitration_id=512, is_extended_id=False,
                                   channel=int(rng.random() < 0.3),
                                   data=rng.integers(0, 256, 8, dtype=np.uint8).tobytes()))
        elif kind == 3:
            out.append(can.Message(timestamp=t, arbitration_id=0x7DF, is_extended_id=False,
                                   channel=0, data=bytes(8)))
        elif i > n * 0.9:
            out.append(can.Message(timestamp=t, arbitration_id=768, is_extended_id=False,
                                   channel=0, data=rng.integers(0, 11, 4,
                                                                dtype=np.uint8).tobytes()))
        else:
            out.append(can.Message(timestamp=t, is_error_frame=True, channel=0))
    return out


@pytest.fixture(scope="module")
def long_blf(tmp_path_factory):
    path = tmp_path_factory.mktemp("stream") / "long.blf"
    with can.BLFWriter(path) as writer:
        for msg in _messages(20_000):
            writer.on_message_received(msg)
    return path


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_string(DBC, "dbc")


def _table_equal(a: FrameTable, b: FrameTable) -> None:
    for name in ("timestamp", "channel", "arbitration_id", "is_extended", "is_fd",
                 "is_remote", "is_error", "dlc", "data"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("chunk", [1, 777, 5000, 10**6])
def test_blf_chunks_join_to_the_whole_read(long_blf, chunk) -> None:
    whole = read_frames(long_blf)
    chunks = list(frame_chunks(long_blf, chunk_frames=chunk))
    if chunk < len(whole):
        assert len(chunks) > 1
        # a chunk ends at the first container boundary past the target
        assert max(len(c) for c in chunks) < chunk + 3000
    _table_equal(FrameTable.concat(chunks), whole)
    assert chunks[0].report.counts == whole.report.counts


def test_backwards_timestamps_counted_across_chunk_boundaries(tmp_path) -> None:
    path = tmp_path / "back.blf"
    times = START + np.arange(4000) * 1e-3
    # python-can's containers hold 2730 such frames: frame 2730 starts the second chunk
    times[[100, 2730, 3500]] -= 0.5
    with can.BLFWriter(path) as writer:
        for t in times:
            writer.on_message_received(can.Message(timestamp=float(t), arbitration_id=1,
                                                   data=b"\x01"))
    whole = read_frames(path)
    chunks = list(frame_chunks(path, chunk_frames=300))
    assert [len(c) for c in chunks] == [2730, 1270]
    n = whole.report.counts["timestamps_backwards"]
    assert n == int(np.count_nonzero(np.diff(whole.timestamp) < 0)) > 0
    assert chunks[0].report.counts["timestamps_backwards"] == n
    assert chunks[0].report.first["timestamps_backwards"] == \
        whole.report.first["timestamps_backwards"]


def _read_parquet(path):
    return read_parquet_export(path), json.loads(pq.read_schema(path).metadata[b"dctval"])


@pytest.mark.parametrize("chunk", [900, 3333, 10**6])
def test_streamed_parquet_equals_the_in_memory_export(tmp_path, long_blf, db, chunk) -> None:
    cmap = ChannelMap({"engine_speed": "EMS.EngSpd", "vehicle_speed": "ESP.VehSpd"})
    rec = decode(read_frames(long_blf), db, channel_map=cmap)
    expected = write_recording(rec, tmp_path / "memory.parquet")
    result = decode_to_file(long_blf, db, tmp_path / "stream.parquet", channel_map=cmap,
                            chunk_frames=chunk)
    got, got_meta = _read_parquet(result.output)
    want, want_meta = _read_parquet(expected)
    assert list(got.columns) == list(want.columns)
    assert "ESP.VehSpd@1 [m/s]" in got.columns  # the quieter channel named as decode names it
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    assert got_meta == want_meta
    # every sample, repeated times too, at full precision
    got_signals, want_signals = (read_parquet_signals(result.output),
                                 read_parquet_signals(expected))
    assert list(got_signals) == list(want_signals)
    for name, series in want_signals.items():
        pd.testing.assert_series_equal(got_signals[name], series, check_exact=True)
    if chunk < 20_000:
        assert result.chunks > 1
        assert result.segments >= 2  # LATE appears only in the last tenth: columns changed
    # every count summed over the chunks equals the whole-log decode
    assert result.metadata.counts == rec.metadata.counts
    for key in ("unknown_ids", "dlc_mismatch", "channels", "read_counts"):
        assert result.metadata.extra[key] == rec.metadata.extra[key], key
    assert result.metadata.counts["short_frames"] > 0
    assert result.metadata.counts["unknown_id"] == 4000
    for sig in rec:
        stats = result.signals[sig.name]
        assert stats.samples == len(sig)
        assert (stats.first, stats.last) == (sig.t[0], sig.t[-1])


def test_streamed_csv_equals_the_in_memory_export(tmp_path, long_blf, db) -> None:
    rec = decode(read_frames(long_blf), db)
    expected = write_recording(rec, tmp_path / "memory.csv")
    result = decode_to_file(long_blf, db, tmp_path / "stream.csv", chunk_frames=2500)
    assert result.chunks > 1
    assert result.output.read_text() == expected.read_text()


def test_streamed_mf4_reads_back_the_same_signals(tmp_path, long_blf, db) -> None:
    from asammdf import MDF

    rec = decode(read_frames(long_blf), db)
    result = decode_to_file(long_blf, db, tmp_path / "stream.mf4", chunk_frames=2500)
    start = rec.metadata.start_time
    with MDF(result.output) as mdf:
        assert mdf.header.start_time.timestamp() == pytest.approx(start, abs=1e-6)
        for sig in rec:
            got = mdf.get(sig.name)
            t, idx = np.unique(sig.t - start, return_index=True)
            np.testing.assert_array_equal(got.timestamps, sig.t - start)
            si = sig.to_si()
            np.testing.assert_array_equal(got.samples, np.asarray(si.values, float))
            assert t.size == idx.size


def test_text_logs_stream_through_the_fallback(tmp_path, db) -> None:
    path = tmp_path / "short.asc"
    with can.ASCWriter(path) as writer:
        for msg in _messages(3000):
            writer.on_message_received(msg)
    rec = decode(read_frames(path), db)
    expected = write_recording(rec, tmp_path / "memory.parquet")
    result = decode_to_file(path, db, tmp_path / "stream.parquet", chunk_frames=500)
    assert result.chunks == 6
    pd.testing.assert_frame_equal(read_parquet_export(result.output), read_parquet_export(expected))
    assert result.metadata.counts == rec.metadata.counts


def test_no_segment_files_left_behind(tmp_path, long_blf, db) -> None:
    decode_to_file(long_blf, db, tmp_path / "out.parquet", chunk_frames=1000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.parquet"]


def test_decode_o_prints_the_in_memory_summary(tmp_path, long_blf, capsys) -> None:
    """``decode LOG -o OUT`` streams; its summary is the one ``decode LOG`` prints."""
    from dctval.cli import main

    dbc = tmp_path / "stream.dbc"
    dbc.write_text(DBC)
    assert main(["decode", str(long_blf), "--dbc", str(dbc)]) == 0
    in_memory = capsys.readouterr().out.splitlines()
    out = tmp_path / "out.parquet"
    assert main(["decode", str(long_blf), "--dbc", str(dbc), "-o", str(out)]) == 0
    streamed = capsys.readouterr().out.splitlines()
    assert streamed[-1] == f"wrote {out}"
    assert streamed[:-1] == in_memory
    assert any(line.startswith("WARNING") and "shorter" in line for line in streamed)
    assert main(["decode", str(long_blf), "--dbc", str(dbc), "-o", str(out),
                 "--fail-on-warning"]) == 1


@pytest.mark.parametrize("cut", [0.37, 0.81])
def test_a_truncated_blf_streams_with_the_whole_reads_counts(tmp_path, long_blf, cut) -> None:
    """Cut mid-container: the chunks keep the same frames and report the same losses."""
    path = tmp_path / "cut.blf"
    raw = long_blf.read_bytes()
    path.write_bytes(raw[: int(len(raw) * cut)])
    whole = read_frames(path)
    chunks = list(frame_chunks(path, chunk_frames=1000))
    _table_equal(FrameTable.concat(chunks), whole)
    report = chunks[0].report
    assert report.counts == whole.report.counts
    assert report.counts["bytes_lost"] > 0
    assert report.first == whole.report.first


def test_one_channel_streams_as_decode_of_that_channel(tmp_path, long_blf, db) -> None:
    rec = decode(read_frames(long_blf), db, channel=1)
    expected = write_recording(rec, tmp_path / "memory.parquet")
    result = decode_to_file(long_blf, db, tmp_path / "stream.parquet", channel=1,
                            chunk_frames=1500)
    pd.testing.assert_frame_equal(read_parquet_export(result.output), read_parquet_export(expected))
    assert result.metadata.counts["other_channel"] == rec.metadata.counts["other_channel"] > 0


def test_a_dbc_of_another_bus_fails_as_in_memory(tmp_path, long_blf) -> None:
    from dctval.core.errors import InputError

    other = cantools.database.load_string(
        'VERSION ""\nNS_ :\nBS_:\nBU_: X\nBO_ 1 OTHER: 8 X\n SG_ A : 0|8@1+ (1,0) [0|255] "" X\n',
        "dbc")
    with pytest.raises(InputError) as memory:
        decode(read_frames(long_blf), other)
    with pytest.raises(InputError) as streamed:
        decode_to_file(long_blf, other, tmp_path / "out.parquet", chunk_frames=1000)
    assert "matches none of the" in str(streamed.value)
    assert str(streamed.value).split("ids in")[0] == str(memory.value).split("ids in")[0]
    assert not list(tmp_path.iterdir())  # nothing written, no segment left


def test_wide_parquet_layout_is_a_flat_table_streamed_and_in_memory(tmp_path, long_blf,
                                                                    db) -> None:
    """``--parquet-layout wide``: plain ``pd.read_parquet`` gives the flat table, the same from
    the streamed and the in-memory export, and the same table as the grouped file read back
    with :func:`read_parquet_export`."""
    cmap = ChannelMap({"engine_speed": "EMS.EngSpd", "vehicle_speed": "ESP.VehSpd"})
    rec = decode(read_frames(long_blf), db, channel_map=cmap)
    memory = write_recording(rec, tmp_path / "memory.parquet", parquet_layout="wide")
    stream = decode_to_file(long_blf, db, tmp_path / "stream.parquet", channel_map=cmap,
                            chunk_frames=7_000, parquet_layout="wide").output
    grouped = write_recording(rec, tmp_path / "grouped.parquet")
    flat_memory = pd.read_parquet(memory)
    flat_stream = pd.read_parquet(stream)
    assert flat_stream.columns[0] == "time [s]"
    assert all(dtype == np.float64 for dtype in flat_stream.dtypes)     # no list columns
    pd.testing.assert_frame_equal(flat_stream, flat_memory, check_exact=True)
    pd.testing.assert_frame_equal(flat_stream, read_parquet_export(grouped), check_exact=True)
    for path in (memory, stream):
        meta = json.loads(pq.read_schema(path).metadata[b"dctval"])
        assert meta["start_time"] == pytest.approx(rec.metadata.start_time, abs=1e-9)


@pytest.mark.parametrize("layout", ["groups", "wide"])
def test_parquet_dictionary_encodes_the_values_not_the_times(tmp_path, long_blf, db,
                                                             layout) -> None:
    """Every signal column is dictionary-encoded and no time column is, in the streamed
    export (one segment, and several rewritten into one) and the in-memory one: a column
    path pyarrow does not know would silently turn the dictionary off (files twice as big)."""
    rec = decode(read_frames(long_blf), db)
    paths = [write_recording(rec, tmp_path / "memory.parquet", parquet_layout=layout)]
    for chunk in (10**6, 3333):
        paths.append(decode_to_file(long_blf, db, tmp_path / f"stream{chunk}.parquet",
                                    chunk_frames=chunk, parquet_layout=layout).output)
    for path in paths:
        meta = pq.ParquetFile(path).metadata
        assert meta.num_columns >= 8
        for g in range(meta.num_row_groups):
            for i in range(meta.num_columns):
                column = meta.row_group(g).column(i)
                dictionary = "RLE_DICTIONARY" in column.encodings
                is_time = column.path_in_schema.split(".")[0] == "time [s]"
                assert dictionary != is_time, (path.name, column.path_in_schema,
                                               column.encodings)


def test_unknown_parquet_layout_is_refused_before_reading(tmp_path, long_blf, db) -> None:
    from dctval.core.errors import InputError

    with pytest.raises(InputError, match="Parquet layout 'tall'"):
        decode_to_file(long_blf, db, tmp_path / "x.parquet", parquet_layout="tall")
    assert not (tmp_path / "x.parquet").exists()
