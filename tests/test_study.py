"""Parameter studies: the paper's trends in the KPI tables, the report files and the CLI."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from dctval.app.study import STUDIES, StudyResult, StudyRun, run_study, study_scenarios
from dctval.core.errors import InputError
from dctval.report.study import amplitude_spectrum, render_study_html, write_study


def _need_model() -> None:
    pytest.importorskip("dctval.model.simulate")

DURATION = 3.5  # [s]: long enough for lock-up on every surface and slope tested here


@pytest.fixture(scope="module")
def roughness() -> StudyResult:
    _need_model()
    return run_study("roughness", duration=DURATION, jobs=2, progress=False)


@pytest.fixture(scope="module")
def slope() -> StudyResult:
    _need_model()
    return run_study(scenarios=["slope-0", "slope-15"], duration=DURATION, jobs=1,
                     progress=False)


@pytest.fixture(scope="module")
def adhesion() -> StudyResult:
    _need_model()
    return run_study(scenarios=["dry-asphalt", "snow"], duration=DURATION, jobs=1,
                     progress=False)


def _kpi(result: StudyResult, name: str, key: str) -> float:
    run = next(r for r in result.runs if r.name == name)
    value = run.kpis[key]
    assert isinstance(value, float) and math.isfinite(value), (name, key, run.kpis.get("warnings"))
    return value


def test_named_studies_are_the_papers():
    assert study_scenarios("roughness")[2] == ["flat", "road-B", "road-C"]
    assert study_scenarios("adhesion")[2] == ["dry-asphalt", "gravel", "snow"]
    assert study_scenarios("slope")[2] == ["slope-0", "slope-3", "slope-8", "slope-15"]
    assert study_scenarios(None, ["wet", "road-B+wet"])[2] == ["wet", "road-B+wet"]
    with pytest.raises(InputError, match="unknown study"):
        study_scenarios("bumps")
    assert set(STUDIES) == {"roughness", "adhesion", "slope"}


@pytest.mark.slow
def test_vertical_jerk_grows_with_roughness(roughness):
    """Paper Fig. 9: max vertical jerk upon completion of starting C > B > I."""
    assert [r.name for r in roughness.runs] == ["flat", "road-B", "road-C"]
    i = _kpi(roughness, "flat", "max_jerk_z_end")
    b = _kpi(roughness, "road-B", "max_jerk_z_end")
    c = _kpi(roughness, "road-C", "max_jerk_z_end")
    assert c > b > i


@pytest.mark.slow
def test_steeper_slope_takes_longer_and_more_slip_work(slope):
    """Paper Fig. 12: longer starting time and more slip work on a steeper slope."""
    assert _kpi(slope, "slope-15", "starting_time") > _kpi(slope, "slope-0", "starting_time")
    assert _kpi(slope, "slope-15", "slip_work") > _kpi(slope, "slope-0", "slip_work")


@pytest.mark.slow
def test_low_adhesion_shortens_start_and_slip_work(adhesion):
    """Paper Fig. 11: on snow the start is shorter with less slip work than on dry asphalt."""
    assert _kpi(adhesion, "snow", "starting_time") < _kpi(adhesion, "dry-asphalt",
                                                          "starting_time")
    assert _kpi(adhesion, "snow", "slip_work") < _kpi(adhesion, "dry-asphalt", "slip_work")


@pytest.mark.slow
def test_study_json_and_self_contained_html(roughness, tmp_path):
    html_path, json_path = write_study(roughness, tmp_path)
    data = json.loads(json_path.read_text())
    assert [s["name"] for s in data["scenarios"]] == ["flat", "road-B", "road-C"]
    for entry, run in zip(data["scenarios"], roughness.runs):
        for key in ("starting_time", "slip_work", "max_jerk_x", "max_jerk_z_end",
                    "speed_at_lockup"):
            assert entry[key] == pytest.approx(run.kpis[key])
    html = html_path.read_text()
    assert html.count("<svg") == 9  # five time histories, two spectra in two windows each
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:|//)", html)
    assert "<script" not in html
    for run in roughness.runs:
        assert f"{run.kpis['starting_time']:.4g}" in html


def test_amplitude_spectrum_reads_a_tones_amplitude():
    fs = 1000.0
    t = np.arange(0, 2.0, 1 / fs)
    f, a = amplitude_spectrum(3.0 * np.sin(2 * np.pi * 10.0 * t), fs)
    k = int(np.argmax(a))
    assert f[k] == pytest.approx(10.0, abs=0.5)
    assert a[k] == pytest.approx(3.0, rel=0.02)


def test_report_marks_a_run_without_launch():
    from dctval.core.recording import Recording, Signal

    t = np.arange(0, 1.0, 1e-3)
    rec = Recording([Signal("vehicle_speed", t, 0 * t, "m/s")])
    result = StudyResult("custom", "nothing moves", 1.0,
                         [StudyRun("flat", {"road_class": "I", "surface": "dry-asphalt",
                                            "grade": 0.0, "description": ""}, {}, rec,
                                   note="no launch detected")])
    html = render_study_html(result)
    assert "no launch detected" in html
    assert json.loads(json.dumps(result.to_dict()))["scenarios"][0]["note"] == \
        "no launch detected"


@pytest.mark.slow
def test_cli_study_writes_report(tmp_path, capsys):
    from dctval.cli import main

    _need_model()
    code = main(["study", "--scenario", "flat", "--duration", "2.5", "-o", str(tmp_path)])
    assert code == 0
    out = capsys.readouterr().out
    assert "flat" in out and "study.html" in out
    data = json.loads((tmp_path / "study.json").read_text())
    assert data["study"] == "custom"
    assert data["scenarios"][0]["name"] == "flat"
    assert data["scenarios"][0]["starting_time"] > 0


def test_cli_rejects_bad_jobs(tmp_path, capsys):
    from dctval.cli import main

    assert main(["study", "slope", "--jobs", "0", "-o", str(tmp_path)]) == 2
    assert "--jobs" in capsys.readouterr().err


@pytest.mark.slow
def test_worker_processes_give_the_same_kpis_as_in_process():
    _need_model()
    names = ["flat", "road-B"]
    pooled = run_study(scenarios=names, duration=2.5, jobs=2, progress=False)
    local = run_study(scenarios=names, duration=2.5, jobs=1, progress=False)
    assert [r.name for r in pooled.runs] == names
    for a, b in zip(pooled.runs, local.runs):
        assert a.kpis.keys() == b.kpis.keys()
        for key, value in a.kpis.items():
            if isinstance(value, float) and math.isnan(value):
                assert math.isnan(b.kpis[key]), key
            else:
                assert value == b.kpis[key], key
