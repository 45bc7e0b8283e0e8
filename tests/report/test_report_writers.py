"""Report writers on a synthetic CompareResult: HTML self-contained, JUnit valid, JSON equal
to the library's numbers, Markdown summary."""

from __future__ import annotations

import json
import math
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "validate"))
from junit_schema import JUnitError, validate_junit  # noqa: E402
from validate_synthetic import KPI_MEASURED, KPI_SIMULATED, synthetic_aligned  # noqa: E402

from dctval.app.compare import CompareResult, LaunchComparison  # noqa: E402
from dctval.report import OUTPUTS, write_outputs  # noqa: E402
from dctval.report.json_report import jsonable  # noqa: E402
from dctval.report.junit import FailedLog, junit_tree  # noqa: E402
from dctval.validate.score import score_launch  # noqa: E402
from dctval.validate.tolerances import default_tolerances  # noqa: E402


def make_result(log: str = "/data/run1.blf") -> CompareResult:
    aligned = synthetic_aligned()
    scores = score_launch(0, aligned, KPI_MEASURED, KPI_SIMULATED, default_tolerances())
    ok = LaunchComparison(0, 100.0, 101.5, True, onset_simulated=0.3, duration=2.0,
                          aligned=aligned, scores=scores, timings={"simulate": 1.0})
    broken = LaunchComparison(1, 120.0, 121.0, False, error="replay inputs: no pedal signal")
    return CompareResult(
        log=log, log_sha256="ab" * 32, dbc=[{"path": "dbc/dctval_rig.dbc", "sha256": "cd" * 32}],
        channel_map="dbc/dctval_rig.map.toml",
        scenario={"name": "road-B+slope-3", "road_class": "B", "surface": "dry-asphalt",
                  "grade": 0.03, "ramp_start": 0.45, "seed": 0, "description": "inferred"},
        scenario_source="inferred", scenario_notes=["grade 3.0 % inferred from accel_x"],
        params_source="bundled preset compact_dct.toml",
        params={"vehicle": {"mass": 1600.0, "wheelbase": 2.6}},
        launches=[ok, broken], counts={"frames_read": 1000, "frames_decoded": 990},
        provenance={"dctval_version": "0.1.0", "command": "dctval compare run1.blf",
                    "created": "2026-01-01T00:00:00+00:00", "python": "3.11"},
        timings={"decode": 0.5, "simulate": 1.0, "score": 0.2},
    )


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    result = make_result()
    paths = write_outputs(result, out)
    return result, out, paths


def test_writes_all_four_outputs(written):
    _, out, paths = written
    for name in OUTPUTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0
        assert paths[name] == out / name


def test_html_is_self_contained(written):
    result, out, _ = written
    html = (out / "report.html").read_text(encoding="utf-8")
    # nothing loaded from anywhere: no src/href to another file or URL, no <link>, plotly.js
    # inline (its source mentions XML namespace URIs, which load nothing)
    assert "<link" not in html and "@import" not in html
    assert re.findall(r'<script[^>]*\ssrc=', html) == []
    markup = re.sub(r"<script[^>]*>.*?</script>", "", html, flags=re.S)
    assert [h for h in re.findall(r'(?:href|src)="([^"]*)"', markup)
            if not h.startswith("#")] == []
    assert not re.search(r"https?://", markup) and "url(" not in markup
    assert "plotly.js" in html[:300_000]   # the library itself, inline in <head>
    # one interactive figure per kind: traces, two spectra, Campbell map, spectrogram
    divs = re.findall(r'<div id="(launch1-[a-z_]+)"', html)
    assert divs == ["launch1-traces", "launch1-spectrum_jerk_x", "launch1-spectrum_jerk_z",
                    "launch1-campbell", "launch1-spectrogram"]
    assert html.count("Plotly.newPlot(") == len(divs)
    # the content a reviewer needs
    for text in ("ISO/TS 18571", "road-B+slope-3", "grade 3.0 % inferred from accel_x",
                 "ab" * 32, "cd" * 32, "dctval compare run1.blf", "replay inputs: no pedal",
                 "kpi.slip_work_rel", "starting_time"):
        assert text in html
    r = result.launches[0].scores.iso["engine_speed"].overall
    assert f"{r:.4g}" in html
    # the KPI table judges in place: slip work 16000 vs 12000 J → |Δ|/|test| 0.3333 → warn
    row = re.search(r"<tr[^>]*><td[^>]*>clutch slip work</td>(.*?)</tr>", html, re.S).group(1)
    assert "0.3333" in row and "≤ 0.2 / ≤ 0.4" in row and 'class="warn">warn' in row
    # the model's missing end-of-launch jerk is named, not shown as a number
    row = re.search(r"<tr[^>]*><td[^>]*>peak vertical jerk after lock-up</td>(.*?)</tr>", html,
                    re.S).group(1)
    assert "model value not available" in row and 'class="skip">skip' in row


def test_json_equals_library_numbers(written):
    result, out, _ = written
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert data == jsonable(result.to_dict())
    launch = data["launches"][0]
    iso = result.launches[0].scores.iso["jerk_x"]
    assert launch["iso18571"]["jerk_x"]["overall"] == iso.overall
    assert launch["iso18571"]["jerk_x"]["magnitude"] == iso.magnitude
    assert data["verdict"] == "fail"  # the broken launch fails the log
    skipped = [c for c in launch["criteria"] if c["verdict"] == "skip"]
    assert skipped and skipped[0]["value"] is None  # NaN → null


def test_junit_validates_and_has_one_case_per_launch_and_criterion(written):
    result, out, _ = written
    root = ET.parse(out / "junit.xml").getroot()
    validate_junit(root)
    cases = root.findall("./testsuite/testcase")
    n_criteria = len(result.launches[0].scores.criteria)
    # + the launch that could not be simulated + "data: completeness" (passing: no warnings)
    assert len(cases) == n_criteria + 2
    completeness = [c for c in cases if c.get("name") == "data: completeness"]
    assert len(completeness) == 1 and completeness[0].find("failure") is None
    by_name = {c.get("name"): c for c in cases}
    sw = by_name["launch 1: kpi.slip_work_rel"]
    props = {p.get("name"): p.get("value") for p in sw.iter("property")}
    assert float(props["value"]) == pytest.approx(1 / 3)
    assert float(props["pass"]) == 0.2 and props["verdict"] == "warn"
    assert props["tolerance"] == "≤ 0.2" and float(props["measured"]) == 12000.0
    st = {p.get("name"): p.get("value") for p in by_name["launch 1: kpi.starting_time_abs"]
          .iter("property")}
    assert st["tolerance"] == "≤ 0.25 s" and float(st["value"]) == pytest.approx(0.12)
    assert sw.find("failure") is None  # a warning passes in JUnit
    failures = [c for c in cases if c.find("failure") is not None]
    for c in failures:
        assert re.match(r"measured .* vs allowed [≥≤] ", c.find("failure").get("message"))
    assert by_name["launch 2: simulate"].find("error") is not None
    assert root.get("errors") == "1"


def test_validator_rejects_broken_junit():
    root = ET.fromstring('<testsuites><testsuite name="x" tests="2"><testcase name="a"/>'
                         '</testsuite></testsuites>')
    with pytest.raises(JUnitError, match="tests=2"):
        validate_junit(root)
    with pytest.raises(JUnitError, match="unknown attributes"):
        validate_junit(ET.fromstring('<testsuite name="x" tests="0" bogus="1"/>'))


def test_merged_junit_with_a_failed_log():
    tree = junit_tree([make_result("/d/a.blf"), FailedLog("/d/bad.blf", "bad.blf: not a BLF")])
    root = tree.getroot()
    validate_junit(root)
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == ["a.blf", "bad.blf"]
    err = suites[1].find("testcase/error")
    assert err.get("message") == "bad.blf: not a BLF"


def test_summary_markdown(written):
    _, out, _ = written
    md = (out / "summary.md").read_text(encoding="utf-8")
    assert md.startswith("## [run1.blf](report.html): ❌ fail")
    assert "| engine_speed |" in md and "`kpi.slip_work_rel`" in md
    assert "replay inputs: no pedal signal" in md
    assert not math.isnan(0.0)
