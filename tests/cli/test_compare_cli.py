"""``dctval compare`` end to end on a log made here: simulate a short launch with the model,
encode it to BLF with the rig DBC, then compare it with the model again.

Checks the four outputs (HTML without external URLs, JUnit valid, JSON equal to the
library's numbers, summary.md) and that replaying the model's own log reproduces it.
"""

from __future__ import annotations

import json
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "report"))
from junit_schema import validate_junit  # noqa: E402
from model_log import write_model_launch_log  # noqa: E402

pytest.importorskip("dctval.model.simulate", reason="the model's simulate() is not there yet")

from dctval.cli import main  # noqa: E402
from dctval.report.json_report import jsonable  # noqa: E402


@pytest.fixture(scope="module")
def model_log(tmp_path_factory):
    """A 2.5 s flat-road launch of the bundled preset, as the rig would log it."""
    return write_model_launch_log(tmp_path_factory.mktemp("logs") / "flat_launch.blf")


@pytest.fixture(scope="module")
def compared(model_log, tmp_path_factory):
    from dctval.app.compare import compare_log

    out = tmp_path_factory.mktemp("out")
    result = compare_log(model_log, scenario="flat", output=out, command="test")
    return result, out


@pytest.mark.slow
def test_compare_writes_all_four_outputs(compared):
    result, out = compared
    for name in ("report.html", "report.json", "junit.xml", "summary.md"):
        assert (out / name).is_file()
    html = (out / "report.html").read_text(encoding="utf-8")
    # self-contained: plotly.js inline, nothing fetched (no <link>, no script src, no URL
    # outside the inline library)
    markup = re.sub(r"<script[^>]*>.*?</script>", "", html, flags=re.S)
    assert "<link" not in html and not re.findall(r"<script[^>]*\ssrc=", html)
    assert not re.search(r"https?://", markup)
    assert re.findall(r'<div id="launch1-traces"', html)
    validate_junit(ET.parse(out / "junit.xml").getroot())
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert data == jsonable(result.to_dict())
    assert result.launches, "the simulated launch must be detected in its own log"
    assert result.scenario["name"] == "flat" and result.scenario_source == "command line"


@pytest.mark.slow
def test_replaying_the_models_own_log_reproduces_it(compared):
    result, _ = compared
    launch = result.launches[0]
    assert launch.error is None
    iso = launch.scores.iso
    # the same model driven by its own (CAN-quantised, jittered) inputs: speeds agree well
    assert iso["engine_speed"].overall > 0.8
    assert iso["clutch1_speed"].overall > 0.8
    assert abs(iso["engine_speed"].shift) < 0.05
    by_key = {c.key: c for c in launch.scores.criteria}
    # the same vertical mount mode on both sides, found through decode, alignment, jerk and
    # spectrum (the longitudinal jerk after lock-up depends on how the replay holds lock-up)
    assert by_key["spectra.jerk_z_mount_peak_frequency_abs"].value < 1.5
    assert by_key["spectra.jerk_z_mount_peak_frequency_abs"].verdict == "pass"
    assert {c.verdict for c in launch.scores.criteria} <= {"pass", "warn", "fail", "skip"}


@pytest.mark.slow
def test_cli_compare_exit_code_and_bad_tolerances(model_log, tmp_path):
    bad = tmp_path / "tol.toml"
    bad.write_text("[kpi]\nnot_a_kpi_abs = { pass = 1.0 }\n", encoding="utf-8")
    assert main(["compare", str(model_log), "--scenario", "flat", "--tolerances", str(bad),
                 "-o", str(tmp_path / "x")]) == 2
    code = main(["compare", str(model_log), "--scenario", "flat", "--no-figures",
                 "--fail-on", "never", "-o", str(tmp_path / "y")])
    assert code == 0
    assert (tmp_path / "y" / "junit.xml").is_file()


@pytest.mark.slow
def test_sidecar_scenario_is_used_and_named(model_log, tmp_path):
    import shutil

    from dctval.app.compare import compare_log

    log = tmp_path / "run7.blf"
    shutil.copy(model_log, log)
    (tmp_path / "run7.scenario.toml").write_text(
        '[scenario]\nroad_class = "B"\nsurface = "wet"\n', encoding="utf-8")
    result = compare_log(log, out_dir=None)
    assert result.scenario_source == "sidecar run7.scenario.toml"
    assert result.scenario["road_class"] == "B" and result.scenario["surface"] == "wet"
    assert result.scenario_notes == []
    # without the sidecar: inferred, and the report says from what
    (tmp_path / "run7.scenario.toml").unlink()
    auto = compare_log(log, out_dir=None)
    assert auto.scenario_source == "inferred"
    assert any("inferred from the vertical acceleration" in n for n in auto.scenario_notes)
    assert any("adhesion" in n for n in auto.scenario_notes)
    # the numbers behind the notes are in report.json: the standstill accel_x the grade came
    # from, the accel_z RMS the road class came from
    ev = auto.to_dict()["scenario_evidence"]
    assert abs(ev["standstill_accel_x"]) < 0.5 and ev["accel_z_rms"] > 0
    assert result.to_dict()["scenario_evidence"] == {}


SAMPLE = Path(__file__).resolve().parents[2] / "logs_sample" / "launch_road_b.blf"


@pytest.mark.slow
@pytest.mark.skipif(not SAMPLE.is_file(), reason="logs_sample/ not in this checkout")
def test_compare_on_the_bundled_sample_log(tmp_path):
    import hashlib

    from dctval.core.resources import default_dbc

    out = tmp_path / "road_b"
    code = main(["compare", str(SAMPLE), "-o", str(out), "--fail-on", "never"])
    assert code == 0
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    # the sidecar names the scenario; provenance hashes the very bytes read
    assert data["scenario_source"] == "sidecar launch_road_b.scenario.toml"
    assert data["scenario"]["name"] == "road-B" and data["scenario"]["road_class"] == "B"
    assert data["log_sha256"] == hashlib.sha256(SAMPLE.read_bytes()).hexdigest()
    assert data["dbc"][0]["sha256"] == hashlib.sha256(default_dbc().read_bytes()).hexdigest()
    # the command that ran (also when called as a function, not from sys.argv)
    assert data["provenance"]["command"] == (f"dctval compare {SAMPLE} --fail-on never "
                                             f"-o {out}")
    html = (out / "report.html").read_text(encoding="utf-8")
    markup = re.sub(r"<script[^>]*>.*?</script>", "", html, flags=re.S)
    assert not re.search(r"https?://", markup)
    # the linked time histories, both spectra, the Campbell map and the spectrograms
    assert re.findall(r'<div id="(launch1-[a-z_]+)"', html) == [
        "launch1-traces", "launch1-spectrum_jerk_x", "launch1-spectrum_jerk_z",
        "launch1-campbell", "launch1-spectrogram"]
    assert data["log_sha256"] in html
    validate_junit(ET.parse(out / "junit.xml").getroot())
    # one testcase per criterion of the launch, each named after it
    cases = ET.parse(out / "junit.xml").getroot().findall("./testsuite/testcase")
    keys = [c["key"] for c in data["launches"][0]["criteria"]]
    assert [c.get("name") for c in cases] == (["data: completeness"]
                                              + [f"launch 1: {k}" for k in keys])
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "launch_road_b.blf" in summary and "road-B" in summary


@pytest.mark.slow
def test_compare_log_writes_nowhere_unless_asked(model_log, tmp_path, monkeypatch):
    import shutil

    from dctval.app.compare import compare_log

    work = tmp_path / "cwd"
    work.mkdir()
    log = work / "run8.blf"
    shutil.copy(model_log, log)
    (work / "run8.scenario.toml").write_text(
        '[scenario]\nnames = ["flat"]\n\n[test]\nvehicle = "prototype P3"\n'
        'vin = "WVWZZZ1KZAW000001"\ndriver = "A. Tester"\n', encoding="utf-8")
    monkeypatch.chdir(work)
    result = compare_log(log)
    assert sorted(p.name for p in work.iterdir()) == ["run8.blf", "run8.scenario.toml"]
    # launches are numbered from 1 in every output, the JSON included
    assert [launch["index"] for launch in result.to_dict()["launches"]] == [1]
    # the sidecar's [test] table identifies the test at the top of the report
    assert result.provenance["test"] == {"vehicle": "prototype P3",
                                         "vin": "WVWZZZ1KZAW000001", "driver": "A. Tester"}
    out = tmp_path / "out"
    compare_log(log, output=out, figures=False)
    html = (out / "report.html").read_text(encoding="utf-8")
    head = html[:html.index("Scenario and parameters")]
    assert "WVWZZZ1KZAW000001" in head and "prototype P3" in head
    assert "2024-06-12 09:3" in head                        # the log's own start, UTC
    assert result.log_sha256 in head
    assert json.loads((out / "report.json").read_text(encoding="utf-8"))[
        "launches"][0]["index"] == 1
