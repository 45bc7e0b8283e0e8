"""Issue 11, the readers: one regression test per way a damaged log used to pass silently,
crash the whole file or exhaust memory. Every fixture is built here from python-can writers
or byte by byte (``blf_damage.py``)."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import blf_damage as bd
import can
import numpy as np
import pytest
from can_fixtures import blf_file, blf_object, can_message_body
from fuzz_mutants import original_messages

from dctval.cli import main
from dctval.core.errors import InputError
from dctval.io.blf import MAX_CONTAINER, read_blf
from dctval.io.data_warnings import reader_warnings
from dctval.io.readers import read_frames

REPO = Path(__file__).resolve().parents[2]
RIG_DBC = REPO / "dbc" / "dctval_rig.dbc"


def warnings(table) -> list[str]:
    r = table.report
    return reader_warnings(r.path, r.counts, r.first, r.problems, len(table))


def write(path: Path, messages: list[can.Message]) -> Path:
    with can.Logger(path) as writer:
        for msg in messages:
            writer.on_message_received(msg)
    return path


@pytest.fixture(scope="module", autouse=True)
def _compiled_blf_parser(tmp_path_factory):
    """Load the compiled BLF parser once, so that no traced peak includes numba's loading."""
    path = tmp_path_factory.mktemp("warm") / "warm.blf"
    read_blf(bd.stream_file(path, bd.can_objects(10), 10))


def traced_peak(fn):
    """``fn()`` and the peak of its traced allocations [bytes]."""
    tracemalloc.start()
    try:
        result = fn()
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


# --- item 1: every loss is a warning ---------------------------------------------------

def test_asc_cut_at_a_line_boundary_is_a_warning(tmp_path):
    messages = original_messages(1, n=50)
    good = write(tmp_path / "good.asc", messages)
    lines = good.read_bytes().splitlines(keepends=True)
    frame_lines = [i for i, line in enumerate(lines) if b" Rx " in line]
    cut = frame_lines[29]  # keep 30 frames, cut right after a full line
    path = tmp_path / "cut.asc"
    path.write_bytes(b"".join(lines[:cut + 1]))
    table = read_frames(path)
    assert len(table) == 30
    assert table.report.counts["unterminated_block"] == 1
    assert any(f"line {cut + 1}:" in w and "End TriggerBlock" in w for w in warnings(table))
    assert warnings(read_frames(good)) == []  # the whole file has no warning


def test_trc_unparsable_lines_are_counted_with_their_numbers(tmp_path):
    good = write(tmp_path / "good.trc", original_messages(2, n=40))
    lines = good.read_bytes().splitlines(keepends=True)
    first = next(i for i, line in enumerate(lines) if not line.startswith(b";"))
    lines.insert(first + 3, b"    garbage line here\n")
    lines.insert(first + 10, b"      7)     12.5 DQ  1  0123 Rx -  2  11 22\n")
    lines.insert(first + 12, b"      9       13.1 ST  1  Bus Heavy\n")  # a status record
    path = tmp_path / "garbage.trc"
    path.write_bytes(b"".join(lines))
    table = read_frames(path)
    counts = table.report.counts
    assert len(table) == 40
    assert counts["garbage_lines"] == 2 and counts["events_skipped"] == 1
    (warning,) = warnings(table)
    assert f"(lines {first + 4}, {first + 11})" in warning
    reference = list(can.LogReader(good))
    np.testing.assert_array_equal(table.arbitration_id, [m.arbitration_id for m in reference])


def test_candump_nan_and_inf_times_are_dropped_and_counted(tmp_path):
    path = tmp_path / "nan.log"
    path.write_text("(1700000000.000100) can0 123#11\n"
                    "(nan) can0 124#22\n"
                    "(1700000000.000300) can0 125#33\n"
                    "(inf) can1 126#44\n"
                    "(-inf) can1 127#55\n"
                    "(1700000000.000600) can1 128#66\n")
    table = read_frames(path)
    assert table.arbitration_id.tolist() == [0x123, 0x125, 0x128]
    assert np.isfinite(table.timestamp).all()
    assert table.report.counts["bad_timestamps"] == 3
    assert table.report.first["bad_timestamps"][0] == "line 2"
    assert any("3 frame(s) with a NaN or infinite time" in w for w in warnings(table))


def test_a_cut_off_last_line_is_a_warning_even_when_it_parses(tmp_path):
    path = tmp_path / "cut.log"
    path.write_text("(1700000000.000100) can0 123#1122\n(1700000000.000200) can0 124#3344")
    table = read_frames(path)
    assert len(table) == 2  # "124#3344" parses, but may have lost bytes
    assert table.report.counts["unterminated_line"] == 1
    assert table.report.first["unterminated_line"][0] == "line 2"


# --- item 2: one out-of-range field is a per-line loss ----------------------------------

def test_out_of_range_fields_are_per_line_losses_not_file_errors(tmp_path):
    asc = tmp_path / "range.asc"
    asc.write_text(
        "date Mon Nov 13 10:00:00.000 am 2023\nbase hex  timestamps absolute\n"
        "Begin Triggerblock Mon Nov 13 10:00:00.000 am 2023\n"
        "   0.001000 1  123             Rx   d 2 11 22\n"
        "   0.002000 1  1FFFFFFFFx      Rx   d 2 11 22\n"           # id beyond 29 bits
        "   0.003000 99999999999  124   Rx   d 2 11 22\n"           # channel beyond int32
        "   0.004000 1  125             Rx   d 300 11 22\n"         # DLC 300 (0x300)
        "   0.005000 1  126             Rx   d 1 33\n"
        "End TriggerBlock\n")
    table = read_frames(asc)
    # python-can reads DLC 0x300 as 64: 2 data bytes for it make the line a damaged one
    assert table.arbitration_id.tolist() == [0x123, 0x126]
    c = table.report.counts
    assert c.get("bad_fields", 0) + c.get("garbage_lines", 0) == 3
    assert warnings(table)

    log = tmp_path / "range.log"
    log.write_text("(1700000000.1) can0 123#11\n(1700000000.2) can99999999999 124#22\n"
                   "(1700000000.3) can0 125#33\n")
    table = read_frames(log)
    assert table.arbitration_id.tolist() == [0x123, 0x125]
    assert table.report.counts["bad_fields"] == 1
    assert table.report.first["bad_fields"][0] == "line 2"

    good = write(tmp_path / "good.trc", original_messages(3, n=5))
    lines = good.read_text().splitlines(keepends=True)
    frame = next(i for i, line in enumerate(lines) if " DT " in line)
    tokens = lines[frame].split()
    id_index = 4  # N O T B I d R L D: the id column of python-can's v2.1 writer
    lines[frame] = lines[frame].replace(f" {tokens[id_index]} ", " FFFFFFFFF ", 1)
    trc = tmp_path / "range.trc"
    trc.write_text("".join(lines))
    table = read_frames(trc)
    assert len(table) == 4 and table.report.counts["bad_fields"] == 1


# --- item 3: MF4 corruption is one line, no asammdf noise ---------------------------------

@pytest.fixture
def mf4_path(tmp_path) -> Path:
    pytest.importorskip("asammdf")
    return write(tmp_path / "good.mf4", original_messages(4, n=200))


def test_damaged_mf4_is_one_line_error_naming_the_file(mf4_path, tmp_path, capfd):
    data = mf4_path.read_bytes()
    dz = data.find(b"##DZ")
    assert dz > 0  # python-can's writer compresses the data blocks
    broken = bytearray(data)
    broken[dz + 60: dz + 90] = bytes(range(30))  # inside the deflated data
    damaged = {"truncated.mf4": data[: len(data) // 2], "deflate.mf4": bytes(broken),
               "header.mf4": data[:64] + b"\xff" * 64 + data[128:]}
    for name, content in damaged.items():
        path = tmp_path / name
        path.write_bytes(content)
        with pytest.raises(InputError) as info:
            read_frames(path)
        assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)
    captured = capfd.readouterr()
    assert "Traceback" not in captured.err and "Exception ignored" not in captured.err


def test_mf4_without_can_frames_is_an_error(tmp_path):
    asammdf = pytest.importorskip("asammdf")
    mdf = asammdf.MDF(version="4.10")
    t = np.arange(100) * 0.01
    mdf.append([asammdf.Signal(np.sin(t), t, name="speed", unit="m/s")])
    path = tmp_path / "signals.mf4"
    mdf.save(path, overwrite=True)
    with pytest.raises(InputError, match="no CAN frames in file"):
        read_frames(path)


def test_decode_fail_on_warning_exits_1_for_a_truncated_asc(tmp_path, capsys):
    cantools = pytest.importorskip("cantools")
    db = cantools.database.load_file(str(RIG_DBC))
    eng = db.get_message_by_name("ENG_1")
    messages = [can.Message(timestamp=1718184600.0 + 0.01 * k, arbitration_id=eng.frame_id,
                            is_extended_id=False, channel=0,
                            data=eng.encode({"ENG_Speed": 800 + k, "ENG_TorqueActual": 40.0,
                                             "ENG_AccelPedal": 20.0, "ENG_IdleActive": 0,
                                             "ENG_Counter": 0, "ENG_Checksum": 0},
                                            strict=False)) for k in range(100)]
    good = write(tmp_path / "good.asc", messages)
    # a map of what the log holds: the rig map's other quantities would warn "no samples"
    only_engine = tmp_path / "engine.map.toml"
    only_engine.write_text('[channels]\naccelerator_pedal = "ENG_1.ENG_AccelPedal"\n')
    opts = ["--dbc", str(RIG_DBC), "--map", str(only_engine), "--fail-on-warning"]
    assert main(["decode", str(good), *opts]) == 0
    lines = good.read_bytes().splitlines(keepends=True)
    cut = tmp_path / "cut.asc"
    cut.write_bytes(b"".join(lines[:-10]))  # whole lines, End TriggerBlock lost
    capsys.readouterr()
    assert main(["decode", str(cut), *opts]) == 1
    assert any(line.startswith("WARNING") and "End TriggerBlock" in line
               for line in capsys.readouterr().out.splitlines())


# --- item 4: BLF memory follows the bytes present ---------------------------------------

def test_containers_declaring_4_gib_cost_no_memory_and_lose_nothing(tmp_path):
    path = bd.declared_huge(tmp_path / "huge.blf", containers=6)
    assert path.stat().st_size < 1500
    table, peak = traced_peak(lambda: read_blf(path))
    assert len(table) == 30
    np.testing.assert_allclose(np.diff(table.timestamp), 1e-3, atol=1e-6)  # 1 ms apart
    assert table.report.counts["container_size_mismatch"] == 6
    assert peak < 16 << 20  # before: the columns for 6 x 4 GiB / 48 B rows (32 GiB)
    assert any("declares 4294967295" in w for w in warnings(table))


def test_a_zip_bomb_container_is_capped_and_named(tmp_path):
    path = bd.zeros_bomb(tmp_path / "zeros.blf", containers=3, gib=0.0625)  # 3 x 64 MiB
    table, peak = traced_peak(lambda: read_blf(path))
    assert len(table) == 10  # the good container before the bombs
    assert table.report.counts["oversized_containers"] == 3
    position, message = table.report.first["oversized_containers"]
    assert position.startswith("byte ") and "beyond 8 MiB" in message
    # before: 3 x 64 MiB inflated at once plus columns for 4 M rows (~530 MiB in all); now
    # at most a few capped containers in flight and (untouched) columns for their 8 MiB each
    assert peak < 12 * MAX_CONTAINER


# --- item 5: a corrupt object size resyncs, the rest is kept -----------------------------

@pytest.mark.parametrize("bogus", [0x7FFFFFF0, 0xFFFFFFFF, 5000])
def test_one_corrupt_frame_size_loses_no_later_frame(tmp_path, bogus):
    n = 20_000  # ~8 containers of 128 KiB: the bogus size would swallow them all
    path = bd.corrupt_size_log(tmp_path / "corrupt.blf", n, corrupt_at=10, bogus_size=bogus)
    clean = bd.stream_file(tmp_path / "clean.blf", bd.can_objects(n, seed=5), n)
    table, reference = read_blf(path), read_blf(clean)
    assert len(table) == n  # before: 10 frames, the rest lost (and quadratic re-joins)
    np.testing.assert_array_equal(table.timestamp, reference.timestamp)
    np.testing.assert_array_equal(table.data, reference.data)
    assert table.report.counts["oversized_objects"] == 1
    assert warnings(table)


def test_a_metadata_object_with_a_corrupt_size_does_not_swallow_frames(tmp_path):
    frames = [blf_object(1, can_message_body(1, k, bytes([k])), k * 1000) for k in range(40)]
    text = blf_object(65, b"\0" * 16 + b"note", 0)
    bogus = bytearray(text)
    bogus[8:12] = (50_000).to_bytes(4, "little")  # within MAX_OBJECT, but not its size
    path = tmp_path / "text.blf"
    path.write_bytes(blf_file(frames[:5] + [bytes(bogus)] + frames[5:], per_container=50))
    table = read_blf(path)
    assert table.arbitration_id.tolist() == list(range(40))
    assert table.report.counts["oversized_objects"] == 1
    assert "objects_skipped.APP_TEXT" not in table.report.counts


def test_a_container_with_a_corrupt_object_size_keeps_the_next_containers(tmp_path):
    stream = bd.can_objects(3000, seed=2)
    chunk = bd.CONTAINER // 4
    containers = [bd.container(stream[k:k + chunk]) for k in range(0, len(stream), chunk)]
    first = bytearray(containers[0])
    first[8:12] = (0xFFFFFF00).to_bytes(4, "little")
    path = tmp_path / "top.blf"
    path.write_bytes(bd.blf_bytes([bytes(first)] + containers[1:], 3000))
    table = read_blf(path)
    assert len(table) == 3000
    assert table.report.counts["oversized_objects"] == 1


# --- object types: metadata counted quietly, the rest warned ------------------------------

def test_logger_metadata_passes_but_bogus_and_foreign_types_warn(tmp_path):
    frames = [blf_object(1, can_message_body(1, k, b"\x01"), k * 1000) for k in range(6)]
    meta = [blf_object(t, b"\0" * 16, 0) for t in (4, 65, 96)]  # CAN_STATISTIC, APP_TEXT …
    path = tmp_path / "meta.blf"
    path.write_bytes(blf_file(frames[:3] + meta + frames[3:], per_container=4))
    table = read_blf(path)
    assert len(table) == 6 and warnings(table) == []
    assert table.report.counts["objects_skipped.APP_TEXT"] == 1
    for obj_type, name in ((9999, "bogus_object_types"), (11, "other_bus_objects"),
                           (125, "logger_data_lost")):
        odd = blf_object(obj_type, b"\0" * 16, 0)
        path.write_bytes(blf_file(frames[:3] + [odd] + frames[3:], per_container=4))
        table = read_blf(path)
        assert len(table) == 6 and table.report.counts[name] == 1
        assert warnings(table)


def test_asc_events_pass_but_damaged_frame_lines_are_counted(tmp_path):
    head = ("date Mon Nov 13 10:00:00.000 am 2023\nbase hex  timestamps absolute\n"
            "Begin Triggerblock Mon Nov 13 10:00:00.000 am 2023\n")
    events = ("   0.000000 Start of measurement\n"
              "   0.000500 CAN 1 Status:chip status error active\n"
              "   0.001000 1  123             Rx   d 2 11 22\n"
              "   0.002000 1  Statistic: D 471 R 0 XD 0 XR 0 E 0 O 0 B 14.59%\n"
              "   0.003000 Li 12 Rx 2 01 02 checksum = 3\n"
              "   0.004000 1  124             Rx   d 1 33\n")
    path = tmp_path / "events.asc"
    path.write_text(head + events + "End TriggerBlock\n")
    table = read_frames(path)
    assert len(table) == 2 and warnings(table) == []
    assert table.report.counts["events_skipped"] == 3
    damaged = events + ("   0.005000 1  125   $         Rx   d 1 44\n"   # a flipped byte
                        "   0.006000 E3 A5 41 DF\n"                      # id and flags lost
                        "   0.007000 Rx   d 1 55\n")                     # channel, id lost
    path.write_text(head + damaged + "End TriggerBlock\n")
    table = read_frames(path)
    assert len(table) == 2 and table.report.counts["garbage_lines"] == 3
    assert "(lines 10, 11, 12)" in warnings(table)[0]


SHARED = Path("/work/shared/testdata/python-can")


@pytest.mark.skipif(not SHARED.is_dir(), reason="python-can's test logs not present")
def test_genuine_logs_of_other_tools_raise_no_new_warning():
    """Vector-, PEAK- and python-can-made files (python-can's test data): the damage checks
    must not fire on them (type 115 restore points, TRC without a final line break …); the
    only warning they may give is the DLC above 8 some of them hold on purpose."""
    from dctval.io.readers import supported_suffixes

    checked = 0
    for path in sorted(SHARED.iterdir()):
        if not any(path.name.lower().endswith(s) for s in supported_suffixes()):
            continue
        try:
            table = read_frames(path)
        except InputError:
            continue  # files python-can itself cannot read either
        checked += 1
        unexpected = [w for w in warnings(table) if "DLC above 8" not in w]
        assert unexpected == [], path.name
    assert checked >= 10


def test_a_trc_line_cut_inside_its_data_is_counted(tmp_path):
    good = write(tmp_path / "good.trc", [m for m in original_messages(5, n=20)
                                         if len(m.data) >= 4])
    text = good.read_text().rstrip("\n")
    n = len(read_frames(good))
    path = tmp_path / "cut.trc"
    path.write_text(text[:-3])  # the last line loses a data byte (and its line break)
    table = read_frames(path)
    assert len(table) == n - 1
    assert table.report.counts["garbage_lines"] == 1
    assert "data bytes for DLC" in table.report.first["garbage_lines"][1]


def test_decode_of_a_damaged_mf4_exits_2_with_one_line(mf4_path, tmp_path, capfd):
    data = mf4_path.read_bytes()
    broken = bytearray(data)
    dz = data.find(b"##DZ")
    broken[dz + 60: dz + 90] = bytes(range(30))
    for name, content in (("half.mf4", data[: len(data) // 2]), ("dz.mf4", bytes(broken))):
        path = tmp_path / name
        path.write_bytes(content)
        capfd.readouterr()
        assert main(["decode", str(path), "--dbc", str(RIG_DBC)]) == 2
        err = capfd.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: {path}"), err
