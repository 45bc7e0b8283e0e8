"""The central Recording: lookup by name, quantities in SI, resampling, exports."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dctval.core.channels import ChannelMap
from dctval.core.errors import DctvalError
from dctval.core.recording import Recording, RecordingMetadata, Signal, SignalSource


def _rec() -> Recording:
    t_fast = np.arange(0.0, 1.0, 0.001)
    t_slow = np.arange(0.0, 1.0, 0.01)
    return Recording(
        [
            Signal("TCU_1.ClutchMasterSpeed", t_slow, 1000.0 + 0 * t_slow, "rpm",
                   SignalSource("TCU_1", "ClutchMasterSpeed", 1, 0x120)),
            Signal("ESP_1.VehicleSpeed", t_slow, 36.0 * t_slow, "km/h"),
            Signal("ESP_2.VehicleSpeed", t_slow, 0 * t_slow, "km/h"),
            Signal("ACC_Body.AccelX", t_fast, 0.1 * np.ones_like(t_fast), "g"),
        ],
        metadata=RecordingMetadata(source_file="x.blf"),
        channel_map=ChannelMap({"engine_speed": "ClutchMasterSpeed",
                                "vehicle_speed": "ESP_1.VehicleSpeed",
                                "accel_x": "AccelX"}),
    )


def test_lookup_full_and_unique_bare_names() -> None:
    rec = _rec()
    assert rec["TCU_1.ClutchMasterSpeed"] is rec["ClutchMasterSpeed"]
    with pytest.raises(KeyError, match="ambiguous"):
        rec["VehicleSpeed"]
    with pytest.raises(KeyError):
        rec["Nope"]
    assert "AccelX" in rec and "Nope" not in rec
    assert rec.names[0] == "TCU_1.ClutchMasterSpeed"


def test_quantity_converts_to_si_and_renames() -> None:
    rec = _rec()
    w = rec.quantity("engine_speed")
    assert w.name == "engine_speed" and w.unit == "rad/s"
    assert w.values[0] == pytest.approx(1000.0 * 2 * math.pi / 60)
    v = rec.quantity("vehicle_speed")
    assert v.values[-1] == pytest.approx(36.0 * 0.99 / 3.6)
    a = rec.quantity("accel_x")
    assert a.values[0] == pytest.approx(0.980665)
    assert rec.has_quantity("accel_x") and not rec.has_quantity("clutch1_speed")
    with pytest.raises(DctvalError, match="clutch1_speed"):
        rec.quantity("clutch1_speed")


def test_quantity_rejects_wrong_dimension() -> None:
    t = np.arange(3.0)
    rec = Recording([Signal("M.S", t, t, "km/h")], channel_map=ChannelMap({"engine_speed": "S"}))
    with pytest.raises(DctvalError, match="needs rad/s"):
        rec.quantity("engine_speed")


def test_resampled_dataframe_shares_span_and_interpolates() -> None:
    rec = _rec()
    frame = rec.to_dataframe(rate=100.0)
    assert frame.index[0] == 0.0
    assert frame.index[-1] == pytest.approx(0.99)
    assert len(frame) == 100
    np.testing.assert_allclose(frame["ESP_1.VehicleSpeed"], 36.0 * frame.index.values, atol=1e-9)


def test_outer_join_keeps_every_sample_time() -> None:
    rec = _rec()
    frame = rec.to_dataframe()
    assert len(frame) == 1000
    assert frame["ESP_1.VehicleSpeed"].notna().sum() == 100


def test_csv_columns_carry_si_units(tmp_path) -> None:
    rec = _rec()
    path = tmp_path / "out.csv"
    rec.to_csv(path, rate=100.0)
    header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[0] == "time [s]"
    assert "TCU_1.ClutchMasterSpeed [rad/s]" in header
    assert "ACC_Body.AccelX [m/s²]" in header


def test_signal_shape_mismatch_is_an_error() -> None:
    with pytest.raises(ValueError, match="2 times but 3 values"):
        Signal("x", np.arange(2.0), np.arange(3.0), "1")


def test_duplicate_signal_rejected_and_provenance_logged() -> None:
    rec = _rec()
    with pytest.raises(ValueError, match="already in the recording"):
        rec.add(Signal("ACC_Body.AccelX", np.arange(2.0), np.arange(2.0), "g"))
    rec.log("resampled")
    assert rec.provenance == ["resampled"]


def test_mf4_and_parquet_round_trip(tmp_path) -> None:
    pytest.importorskip("asammdf")
    pytest.importorskip("pyarrow")
    import pandas as pd
    from asammdf import MDF

    rec = _rec()
    rec.to_mf4(tmp_path / "out.mf4")
    with MDF(tmp_path / "out.mf4") as mdf:
        sig = mdf.get("ESP_1.VehicleSpeed")
        assert sig.unit == "m/s"
        np.testing.assert_allclose(sig.samples, 10.0 * rec["ESP_1.VehicleSpeed"].t)
    rec.to_parquet(tmp_path / "out.parquet", rate=100.0)
    frame = pd.read_parquet(tmp_path / "out.parquet")
    assert "time [s]" in frame.columns and len(frame) == 100


def test_parquet_of_a_shared_time_base_equals_the_pandas_export(tmp_path) -> None:
    """One time base (a simulation): written through pyarrow without pandas; the table read
    back equals the pandas path's (forced here by a second time base), column for column."""
    pytest.importorskip("pyarrow")
    import pandas as pd

    t = np.arange(0.0, 0.5, 0.001)
    shared = [Signal("engine_speed", t, 80.0 + t, "rad/s"),
              Signal("vehicle_speed", t, 36.0 * t, "km/h"),
              Signal("gear", t, np.where(t > 0.2, 2, 1).astype(np.int64), "1")]
    rec = Recording(shared)
    rec.to_parquet(tmp_path / "fast.parquet")
    fast = pd.read_parquet(tmp_path / "fast.parquet")
    # an extra signal on another time base sends the export down the pandas path
    other = Signal("lone", t[::10] + 1e-4, 0.0 * t[::10], "m")
    Recording([*shared, other]).to_parquet(tmp_path / "slow.parquet")
    slow = pd.read_parquet(tmp_path / "slow.parquet").dropna(subset=["engine_speed [rad/s]"])
    slow = slow.drop(columns=["lone [m]"]).reset_index(drop=True)
    assert list(fast.columns) == ["time [s]", "engine_speed [rad/s]", "vehicle_speed [m/s]",
                                  "gear [1]"]
    np.testing.assert_array_equal(fast["time [s]"].to_numpy(), t)
    np.testing.assert_allclose(fast["vehicle_speed [m/s]"].to_numpy(), 10.0 * t, rtol=1e-15)
    pd.testing.assert_frame_equal(fast, slow)       # values, dtypes (SI: float64), order
    # the export needs no pandas (its import is most of a short simulate's -o time)
    import subprocess
    import sys

    code = ("import sys, numpy as np; from dctval.core.recording import Recording, Signal; "
            "t = np.arange(3.0); Recording([Signal('a', t, t, 'm')]).to_parquet(sys.argv[1]); "
            "print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "np.parquet")],
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == "False"
