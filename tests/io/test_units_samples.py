"""The bundled samples decode as before pint: values and units of the mapped quantities are
bit-identical to the conversion table dctval used until issue 10 (written out here)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dctval.io.decode import load_recording

SAMPLES = Path(__file__).resolve().parents[2] / "logs_sample"

#: The previous hand table for every unit the rig DBC uses: unit → (SI unit, factor, offset).
OLD_TABLE = {
    "rpm": ("rad/s", 2.0 * math.pi / 60.0, 0.0),
    "Nm": ("N·m", 1.0, 0.0),
    "bar": ("Pa", 1e5, 0.0),
    "g": ("m/s²", 9.80665, 0.0),
    "km/h": ("m/s", 1.0 / 3.6, 0.0),
    "m/s^2": ("m/s²", 1.0, 0.0),
    "%": ("1", 0.01, 0.0),
    "": ("1", 1.0, 0.0),
    "degC": ("K", 1.0, 273.15),
    "V": ("V", 1.0, 0.0),
}


def _old_to_si(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    si_unit, factor, offset = OLD_TABLE[unit]
    if factor == 1.0 and offset == 0.0:
        return np.asarray(values, dtype=np.float64), si_unit
    return np.asarray(values, dtype=np.float64) * factor + offset, si_unit


@pytest.mark.parametrize("name", ["launch_dry_asphalt.blf", "launch_road_b.blf"])
def test_sample_quantities_bit_identical_to_the_old_table(name: str) -> None:
    path = SAMPLES / name
    if not path.is_file():
        pytest.skip(f"{path} not present")
    rec = load_recording(path)
    assert len(rec.channel_map.channels) == 19
    for quantity, signal in rec.channel_map.channels.items():
        raw = rec[signal]
        got = rec.quantity(quantity)
        values, unit = _old_to_si(raw.values, raw.unit)
        assert got.unit == unit, quantity
        assert got.values.dtype == np.float64
        assert got.values.tobytes() == values.tobytes(), quantity
        np.testing.assert_array_equal(got.t, raw.t)
    for sig in rec:                                  # every signal's SI form, mapped or not
        values, unit = _old_to_si(sig.values, sig.unit)
        si = sig.to_si()
        assert (si.unit, si.values.tobytes()) == (unit, values.tobytes()), sig.name
