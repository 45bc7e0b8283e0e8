"""Calibrating on a bundled virtual-vehicle sample moves the factors toward the drawn ones.

The generator (``logs_sample/generate_samples.py``) writes the parameter factors it drew for
each sample into ``MANIFEST.json``; until the samples are regenerated with that generator the
manifest lacks them and this test skips.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

SAMPLES = Path(__file__).resolve().parents[2] / "logs_sample"
MANIFEST = SAMPLES / "MANIFEST.json"
STEM = "launch_dry_asphalt"
#: Factors the dry-asphalt launch identifies (a sizeable drawn change, seen by the speeds and
#: the accelerometer); the DMF springs are drawn too, but their fit is confounded with the
#: other scattered parameters (±0.1 standard error), so they are not asserted.
FREE = ("mounts.stiffness", "driveline.halfshaft_stiffness")


def _drawn() -> dict[str, float] | None:
    if not MANIFEST.is_file():
        return None
    factors = json.loads(MANIFEST.read_text(encoding="utf-8")).get("factors", {})
    return factors.get(STEM)


@pytest.mark.slow
@pytest.mark.skipif(not _drawn(), reason="MANIFEST.json has no drawn factors yet (regenerate "
                    "the samples with logs_sample/generate_samples.py)")
def test_sample_calibration_moves_factors_toward_the_drawn_ones(tmp_path):
    from dctval.app.calibrate import calibrate

    drawn = _drawn()
    result = calibrate([SAMPLES / f"{STEM}.blf"], list(FREE), output=tmp_path / "fitted.toml",
                       max_iterations=6, jobs=2, html=False, progress=False)
    assert result.fit.cost < result.fit.cost_initial
    for j, name in enumerate(FREE):
        truth = drawn[name]
        fitted = float(result.fit.factors[j])
        assert abs(fitted - truth) < abs(1.0 - truth), (name, fitted, truth)
    assert result.mean_rating("fit", "after") > result.mean_rating("fit", "before")
