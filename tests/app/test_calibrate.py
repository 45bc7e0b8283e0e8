"""``dctval calibrate`` against known answers: logs simulated with known parameter changes."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from calib_logs import write_known_log  # noqa: E402

#: The truth of the known-answer log.
TRUTH = {"mounts.stiffness": 1.2, "dmf.stiffness": 0.9}


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """The CLI run once on a log with mounts ×1.2 and DMF springs ×0.9, with a held-out log
    of the same car (another encoding seed, shorter)."""
    from dctval.cli import main

    tmp = tmp_path_factory.mktemp("calibrate")
    log = write_known_log(tmp / "known.blf", TRUTH, duration=2.5)
    held = write_known_log(tmp / "held.blf", TRUTH, duration=2.2, seed=11)
    out = tmp / "out" / "fitted.toml"
    code = main(["calibrate", str(log), "--free", "mounts.stiffness", "--free",
                 "dmf.stiffness=0.6:1.5", "--scenario", "flat", "--holdout", str(held),
                 "--jobs", "2", "--max-iterations", "8", "-o", str(out)])
    assert code == 0
    return tmp, out, json.loads((out.parent / "calibration.json").read_text())


@pytest.mark.slow
def test_factors_recovered_within_5_percent(calibrated):
    _, _, data = calibrated
    for name, truth in TRUTH.items():
        fitted = data["factors"][name]["factor"]
        assert abs(fitted / truth - 1.0) < 0.05, (name, fitted)
        # the standard error is finite and small against the ×0.5…×2 range
        assert 0.0 < data["factors"][name]["std_error"] < 0.1
    assert data["unidentifiable"] == {}
    assert data["objective"]["final"] < 0.5 * data["objective"]["initial"]


@pytest.mark.slow
def test_fitted_file_holds_full_values_usable_with_params(calibrated):
    from dctval.model.params_toml import load_params

    _, out, data = calibrated
    preset = load_params()
    fitted = load_params(out)
    k_m = data["factors"]["mounts.stiffness"]["factor"]
    k_d = data["factors"]["dmf.stiffness"]["factor"]
    np.testing.assert_allclose(np.array(fitted.mounts.stiffness),
                               k_m * np.array(preset.mounts.stiffness), rtol=1e-12)
    np.testing.assert_allclose(fitted.dmf.stiffness, k_d * np.array(preset.dmf.stiffness),
                               rtol=1e-12)
    assert fitted.mounts.damping == preset.mounts.damping   # not free: untouched
    text = out.read_text()
    assert f"×{k_m:.4f} ±" in text and "known.blf" in text
    # nothing but the fitted tables is written (the rest is the preset)
    assert sorted(line for line in text.splitlines() if line.startswith("[")) == [
        "[dmf]", "[mounts]"]


@pytest.mark.slow
def test_json_and_html_report_before_after(calibrated):
    _, out, data = calibrated
    corr = np.array(data["correlation"]["matrix"])
    assert corr.shape == (2, 2) and np.allclose(corr, corr.T) and np.allclose(np.diag(corr), 1)
    history = data["objective"]["history"]
    assert history[0]["factors"] == [1.0, 1.0]
    assert min(h["cost"] for h in history) == pytest.approx(data["objective"]["final"])
    roles = {r["role"]: r for r in data["ratings"]}
    assert set(roles) == {"fit", "holdout"}
    for role in roles.values():
        # the mount stiffness shows in the jerk: its rating must improve, speeds stay excellent
        assert role["after"]["jerk_x"]["R"] > role["before"]["jerk_x"]["R"] + 0.05
        assert role["after"]["engine_speed"]["R"] > 0.95
    assert [log["role"] for log in data["logs"]] == ["fit", "holdout"]
    html = (out.parent / "calibration.html").read_text()
    assert html.count("<svg") >= 4 and "mounts.stiffness" in html
    assert not list(out.parent.glob(".*.tmp"))     # atomic writes leave no temporary file


@pytest.mark.slow
def test_compare_shows_params_file_provenance(calibrated, capsys):
    from dctval.app.compare import sha256_file
    from dctval.cli import main

    tmp, out, _ = calibrated
    assert main(["compare", str(tmp / "held.blf"), "--scenario", "flat", "--params", str(out),
                 "--no-figures", "--fail-on", "never", "-o", str(tmp / "cmp")]) == 0
    report = json.loads((tmp / "cmp" / "report.json").read_text())
    info = report["provenance"]["params_file"]
    assert info["sha256"] == sha256_file(out)
    assert any("dctval calibrate" in line for line in info["comments"])


@pytest.mark.slow
def test_parameter_the_log_cannot_see_is_flagged(tmp_path, capsys):
    """Tyre vertical damping on a smooth road, no accelerometer: flagged unidentifiable."""
    from dctval.app.calibrate import calibrate

    log = write_known_log(tmp_path / "noacc.blf", {"dmf.stiffness": 0.9},
                          drop_messages=("ACC_Body", "ACC_Seat"))
    result = calibrate([log], ["dmf.stiffness", "tyre.vertical_damping"],
                       output=tmp_path / "f.toml", scenario="flat", max_iterations=2,
                       jobs=2, html=False, progress=True)
    # the progress line (forced on): iteration, objective, current factors
    err = capsys.readouterr().err
    assert "calibrate it 1 objective" in err and "tyre.vertical_damping×" in err
    assert list(result.uncertainty.unidentifiable) == ["tyre.vertical_damping"]
    assert "near-zero sensitivity" in result.uncertainty.unidentifiable["tyre.vertical_damping"]
    assert any(w.startswith("WARNING: tyre.vertical_damping") for w in result.warnings)
    assert "NOT IDENTIFIABLE" in (tmp_path / "f.toml").read_text()
    # the DMF, seen in the engine and clutch speeds, moves toward its truth
    assert result.fit.factors[0] < 0.99


def test_bad_free_parameter_is_one_line_error(tmp_path, capsys):
    from dctval.cli import main

    log = tmp_path / "x.blf"
    log.write_bytes(b"")
    assert main(["calibrate", str(log), "--free", "mounts.nothing_like_this"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --free mounts.nothing_like_this: matches no") \
        and err.count("\n") == 1
    assert main(["calibrate", str(log), "--free", "mounts.stiffness=2:1"]) == 2
    assert "0 < LO < HI" in capsys.readouterr().err


def test_truncated_log_losses_are_reported(calibrated):
    """What the reader lost is in each log's summary (printed as WARNING, in the JSON/HTML)."""
    from dctval.app.calibrate import load_cases
    from dctval.model.params_toml import load_params

    tmp, _, _ = calibrated
    data = (tmp / "known.blf").read_bytes()
    cut = tmp / "cut.blf"
    cut.write_bytes(data[: int(0.8 * len(data))])
    cases, logs = load_cases([cut], load_params(), scenario="flat")
    assert len(cases) == 1
    assert any("truncated" in line for line in logs[0]["data_warnings"])
    assert logs[0]["sha256"] and logs[0]["role"] == "fit"
