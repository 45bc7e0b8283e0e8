"""Exports of decoded recordings: every format read back, times at full precision, units
never a reason to fail, a bad output path refused before any work."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from dctval.core.channels import ChannelMap
from dctval.core.errors import InputError
from dctval.core.recording import Recording, RecordingMetadata, Signal, SignalSource
from dctval.io.export_layout import read_parquet_export
from dctval.io.writers import check_export_path, write_recording

START = 1718185200.123457  # [s] POSIX: %.9g would print 1.71818520e+09 for every row


def _recording() -> Recording:
    rng = np.random.default_rng(5)
    t_fast = START + np.arange(500) * 0.01 + rng.integers(0, 50, 500) * 1e-6   # 100 Hz, µs jitter
    t_slow = START + 0.003 + np.arange(100) * 0.05                              # 20 Hz
    signals = [
        Signal("EMS.EngSpd", t_fast, 800 + rng.random(500) * 3000, "RPM",
               source=SignalSource("EMS", "EngSpd", 0)),
        Signal("ESP.LongAcc", t_slow, rng.normal(-1.0, 0.3, 100), "m/s/s",
               source=SignalSource("ESP", "LongAcc", 0)),
        Signal("TCU.Selector", t_slow, rng.integers(5, 9, 100).astype(float),
               "8 - parking,7 - rear,6 - N,5 - D", source=SignalSource("TCU", "Selector", 0)),
        Signal("EMS.Temp", t_slow, rng.integers(-40, 120, 100).astype(float), "C",
               source=SignalSource("EMS", "Temp", 0)),
    ]
    cmap = ChannelMap({"engine_speed": "EMS.EngSpd",
                       "accel_x": {"signal": "ESP.LongAcc", "scale": -1.0}})
    return Recording(signals, RecordingMetadata(source_file="car.blf", start_time=START),
                     channel_map=cmap)


EXPECTED_UNITS = {"EMS.EngSpd": "rad/s", "ESP.LongAcc": "m/s²",
                  "TCU.Selector": "8 - parking,7 - rear,6 - N,5 - D", "EMS.Temp": "K"}


def _expected(rec: Recording) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Absolute times and values each column must hold."""
    return {
        "EMS.EngSpd": (rec["EMS.EngSpd"].t, rec["EMS.EngSpd"].values * (2 * np.pi / 60)),
        "ESP.LongAcc": (rec["ESP.LongAcc"].t, -rec["ESP.LongAcc"].values),   # mapped, flipped
        "TCU.Selector": (rec["TCU.Selector"].t, rec["TCU.Selector"].values),  # raw codes
        "EMS.Temp": (rec["EMS.Temp"].t, rec["EMS.Temp"].values + 273.15),
    }


def _read_back(path) -> tuple[float, dict[str, tuple[np.ndarray, np.ndarray, str]]]:
    """(absolute start [s], name → (relative times, values, unit)) of an export."""
    if path.suffix == ".mf4":
        from asammdf import MDF

        out = {}
        with MDF(path) as mdf:
            start = mdf.header.start_time.timestamp()
            for name in EXPECTED_UNITS:
                s = mdf.get(name)
                out[name] = (s.timestamps, s.samples, s.unit)
        return start, out
    if path.suffix == ".csv":
        header = path.read_text(encoding="utf-8").splitlines()[0]
        start = float(header.split("start_time = ")[1].split(" s POSIX")[0])
        frame = pd.read_csv(path, comment="#")
    else:
        import pyarrow.parquet as pq

        start = json.loads(pq.read_schema(path).metadata[b"dctval"])["start_time"]
        frame = read_parquet_export(path)
    t = frame["time [s]"].to_numpy()
    out = {}
    for column in frame.columns[1:]:
        name, unit = column[:-1].split(" [", 1)
        values = frame[column].to_numpy()
        keep = ~np.isnan(values)
        out[name] = (t[keep], values[keep], unit)
    return start, out


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".mf4"])
def test_every_export_reads_back_times_and_values(tmp_path, suffix) -> None:
    rec = _recording()
    path = write_recording(rec, tmp_path / f"out{suffix}")
    assert [p.name for p in tmp_path.iterdir()] == [f"out{suffix}"]      # no temp file left
    start, columns = _read_back(path)
    assert abs(start - START) < 1e-6
    if suffix != ".mf4":                                   # one time column, in order
        t = (pd.read_csv(path, comment="#") if suffix == ".csv"
             else read_parquet_export(path))["time [s]"].to_numpy()
        assert np.all(np.diff(t) > 0)
    assert set(columns) == set(EXPECTED_UNITS)
    for name, (t_abs, values) in _expected(rec).items():
        t_rel, got, unit = columns[name]
        assert unit == EXPECTED_UNITS[name]
        assert len(np.unique(t_rel)) == len(t_abs)
        if suffix == ".mf4":          # the MDF header holds the start to the microsecond
            assert np.max(np.abs(start + t_rel - t_abs)) < 1e-6
            np.testing.assert_allclose(got, values, rtol=1e-15)
        else:                         # CSV and Parquet: the same float64, bit for bit
            np.testing.assert_array_equal(t_rel, t_abs - START)
            np.testing.assert_array_equal(got, values)
            assert np.max(np.abs(start + t_rel - t_abs)) < 1e-6


def test_recording_to_csv_keeps_epoch_times_apart(tmp_path) -> None:
    rec = _recording()
    path = tmp_path / "r.csv"
    rec.to_csv(path)
    t = pd.read_csv(path)["time [s]"].to_numpy()
    expected = np.unique(np.concatenate([s.t for s in rec]))
    np.testing.assert_array_equal(t, expected)


def test_export_path_checked_before_any_work(tmp_path, monkeypatch) -> None:
    with pytest.raises(InputError, match=r"output folder .*missing.* does not exist"):
        check_export_path(tmp_path / "missing" / "x.csv")
    with pytest.raises(InputError, match=r"unsupported output suffix '.xlsx'; supported: "
                                         r"\.csv, \.parquet, \.mf4"):
        check_export_path(tmp_path / "x.xlsx")
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(InputError, match="is a folder"):
        check_export_path(tmp_path / "d.csv")
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "pyarrow" else real(name, *a))
    with pytest.raises(InputError, match=r"\.parquet export needs pyarrow: pip install "
                                         r"'dctval\[parquet\]'"):
        check_export_path(tmp_path / "x.parquet")
    assert check_export_path(tmp_path / "x.csv") == tmp_path / "x.csv"


def test_a_failed_export_leaves_nothing_behind(tmp_path, monkeypatch) -> None:
    import dctval.io.writers as writers

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(writers, "_export_parquet_groups", boom)
    target = tmp_path / "out.parquet"
    target.write_bytes(b"old")
    with pytest.raises(OSError, match="disk full"):
        write_recording(_recording(), target)
    assert target.read_bytes() == b"old"                   # the old file is untouched
    assert [p.name for p in tmp_path.iterdir()] == ["out.parquet"]


@pytest.mark.parametrize(("out", "problem"), [
    ("missing/x.csv", "does not exist"),
    ("x.txt", "unsupported output suffix '.txt'"),
])
def test_decode_o_fails_before_the_summary(tmp_path, capsys, out, problem) -> None:
    from dctval.cli import main

    code = main(["decode", str(tmp_path / "not_read_yet.blf"), "-o", str(tmp_path / out)])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert captured.err.count("\n") == 1 and problem in captured.err
    assert "not_read_yet" not in captured.err            # refused before the log was looked at


def test_parquet_holds_one_channel_group_per_message(tmp_path) -> None:
    """The layout of :mod:`dctval.io.export_layout`: a row per group, lists, null elsewhere."""
    import pyarrow.parquet as pq

    from dctval.io.export_layout import read_parquet_signals

    rec = _recording()
    path = write_recording(rec, tmp_path / "out.parquet")
    table = pq.read_table(path)
    names = ["EMS.EngSpd [rad/s]", "ESP.LongAcc [m/s²]",
             "TCU.Selector [8 - parking,7 - rear,6 - N,5 - D]", "EMS.Temp [K]"]
    assert table.column_names == ["message", "channel", "time [s]", *names]
    rows = table.to_pylist()
    # EMS.Temp shares EMS's message but not its times: a group of its own
    assert [(r["message"], r["channel"], len(r["time [s]"])) for r in rows] == [
        ("EMS", 0, 500), ("ESP", 0, 100), ("TCU", 0, 100), ("EMS", 0, 100)]
    assert [[n for n in names if r[n] is not None] for r in rows] == [[n] for n in names]
    signals = read_parquet_signals(path)
    for (t_abs, values), column in zip(_expected(rec).values(), names):
        np.testing.assert_array_equal(signals[column].index.to_numpy(), t_abs - START)
        np.testing.assert_array_equal(signals[column].to_numpy(), values)


def test_csv_rows_are_the_text_pandas_writes() -> None:
    """The fast CSV formatter writes exactly pandas' ``to_csv`` text (repr, NaN empty)."""
    import io

    from dctval.io.writers import csv_header, csv_rows

    rng = np.random.default_rng(2)
    n = 3000
    times = np.sort(rng.random(n)) * 100
    steps = rng.integers(-3, 4, n) * 0.1  # few distinct values, -0.0 and 0.0 among them
    steps[::7] = -0.0
    columns = {"A.x [m/s]": np.where(np.arange(n) % 3 == 0, steps, np.nan),
               "A,y [1]": np.where(np.arange(n) % 3 == 0, rng.random(n) * 1e-6, np.nan),
               "B.z [K]": np.where(np.arange(n) % 3 != 0, rng.random(n) * 1e20, np.nan)}
    frame = pd.DataFrame(columns, index=pd.Index(times, name="time [s]"))
    want = io.StringIO()
    frame.to_csv(want)
    got = csv_header(list(columns)) + csv_rows(times, list(columns.values()))
    assert got == want.getvalue()
