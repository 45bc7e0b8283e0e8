"""Figures, display units and the JSON encoder of the reports, checked against analytic
answers."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "validate"))
from validate_synthetic import synthetic_aligned  # noqa: E402

from dctval.report.encoding import dumps, write_json  # noqa: E402
from dctval.report.interactive import (  # noqa: E402
    campbell_figure,
    campbell_map,
    shift_events,
    spectrogram_levels,
    spectrum_figure,
    spread_labels,
)
from dctval.report.units import display_unit, fmt_display, to_display  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_display_units_are_the_documented_ones():
    assert display_unit("rad/s") == ("rpm", pytest.approx(60 / (2 * math.pi)))
    assert to_display(2 * math.pi * 50, "rad/s")[0] == pytest.approx(3000.0)   # 50 rev/s
    assert to_display(10.0, "m/s") == (pytest.approx(36.0), "km/h")
    assert to_display(12_000.0, "J") == (pytest.approx(12.0), "kJ")
    assert to_display(0.5, "1", "accelerator_pedal") == (pytest.approx(50.0), "%")
    assert to_display(3.0, "m/s³") == (3.0, "m/s³")
    assert fmt_display(float("nan"), "J") == "–" and fmt_display(2500.0, "J") == "2.5 kJ"


def test_json_encoder_nan_numpy_and_atomic_write(tmp_path):
    data = {"a": np.float32(1.5), "b": np.arange(3), "c": float("nan"), "d": [np.inf],
            "p": Path("x/y"), "n": {"k": np.int64(7)}}
    assert json.loads(dumps(data)) == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": [None],
                                       "p": "x/y", "n": {"k": 7}}
    path = write_json(data, tmp_path / "r.json")
    assert json.loads(path.read_text(encoding="utf-8"))["c"] is None
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]      # no temporary left
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask          # servable, not 0600


def test_spread_labels_never_overlap_in_a_row():
    rng = np.random.default_rng(1)
    xs = list(rng.uniform(0, 100, 12))
    rows = spread_labels(xs, min_gap=10.0, rows=12)
    for r in set(rows):
        mine = sorted(x for x, rr in zip(xs, rows) if rr == r)
        assert all(b - a >= 10.0 for a, b in zip(mine, mine[1:]))
    assert spread_labels([10.0, 10.5, 50.0], min_gap=5.0) == [0, 1, 0]


def test_shift_events_from_a_gear_trace():
    t = np.arange(10) * 0.1
    gear = np.array([1, 1, 1, 2, 2, np.nan, 2, 3, 3, 3], dtype=float)
    assert shift_events(t, gear) == [(pytest.approx(0.3), 1, 2), (pytest.approx(0.7), 2, 3)]


def test_campbell_map_puts_order_2_on_its_line():
    """A jerk that is pure engine order 2 over a speed ramp 1200 → 3000 rpm: at each speed
    bin the loudest frequency is 2·n/60 within one frequency bin."""
    fs, dur = 1000.0, 6.0
    t = np.arange(int(fs * dur)) / fs
    rpm = 1200 + 300 * t
    omega = rpm * 2 * math.pi / 60
    jerk = np.sin(2 * np.cumsum(omega) / fs)
    f, tf, level, _ = spectrogram_levels(jerk, fs)
    centres, z = campbell_map(level, np.interp(tf, t, rpm), 50.0, 1200.0, 3000.0)
    df = f[1] - f[0]
    filled = ~np.isnan(z[0])
    assert filled.sum() > 20
    peaks = f[np.nanargmax(z[:, filled], axis=0)]
    assert np.all(np.abs(peaks - 2 * centres[filled] / 60) <= 1.5 * df + 50 / 60)


def test_campbell_figure_has_order_lines_for_test_and_model():
    fig = campbell_figure(synthetic_aligned())
    heatmaps = [d for d in fig.data if d.type == "heatmap"]
    lines = [d for d in fig.data if d.type == "scatter"]
    assert len(heatmaps) == 2 and {d.name for d in heatmaps} == {"test", "model"}
    assert sorted({d.name for d in lines}) == ["order 1", "order 2", "order 4"]
    for d in lines:                                          # f = k·n/60 exactly
        k = int(d.name.split()[1])
        assert np.allclose(np.asarray(d.y), k * np.asarray(d.x) / 60)


def test_spectra_on_a_log_amplitude_axis_with_peaks_marked():
    aligned = synthetic_aligned()
    feats = {"mount_peak_frequency": 10.0, "mount_peak_amplitude": 0.8,
             "order2_band_peak_frequency": 55.0, "order2_band_peak_amplitude": 0.2}
    fig = spectrum_figure(aligned, "jerk_x", feats, feats)
    assert fig.layout.yaxis.type == "log"
    texts = [a.text for a in fig.layout.annotations]
    assert "mount 10.0 Hz" in texts and "order 2 55.0 Hz" in texts
    # the two sides' labels at the same frequency sit in different rows (no overlap)
    ays = [a.ay for a in fig.layout.annotations if a.text == "mount 10.0 Hz"]
    assert len(set(ays)) == 2


def test_rendering_leaves_the_users_matplotlib_alone(tmp_path):
    """A report drawn inside a session (Jupyter) must not switch its backend, import pyplot
    or change its rcParams."""
    code = f"""
import sys
sys.path.insert(0, {str(ROOT / 'tests' / 'report')!r})
sys.path.insert(0, {str(ROOT / 'tests' / 'validate')!r})
import matplotlib
matplotlib.use("svg")
matplotlib.rcParams["lines.linewidth"] = 7.0
before = dict(matplotlib.rcParams)
from test_report_writers import make_result
from dctval.report import write_outputs
write_outputs(make_result(), {str(tmp_path)!r})
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
assert dict(matplotlib.rcParams) == before
assert "matplotlib.pyplot" not in sys.modules
print("ok")
"""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=300, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "launch1.png").stat().st_size > 10_000


def test_no_pyplot_use_or_global_rcparams_in_the_package():
    """No module imports pyplot, calls matplotlib.use or touches rcParams (docstrings may
    name them)."""
    import ast

    hits = []
    for path in (ROOT / "dctval").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [f"{node.module}.{a.name}" for a in node.names]
            if any("pyplot" in n for n in names):
                hits.append(f"{path.name}:{node.lineno} imports pyplot")
            if isinstance(node, ast.Attribute) and node.attr == "rcParams":
                hits.append(f"{path.name}:{node.lineno} rcParams")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "use" and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "matplotlib"):
                hits.append(f"{path.name}:{node.lineno} matplotlib.use")
    assert hits == []


def test_failure_summary_lists_every_failed_and_warned_criterion():
    from test_report_writers import make_result

    from dctval.report.html import failure_summary

    result = make_result()
    rows = failure_summary(result)
    expected = [(c.launch, c.key) for launch in result.launches
                for c in launch.scores.criteria if c.verdict in ("fail", "warn")]
    listed = [(r["launch"] - 1, r["key"]) for r in rows if r["key"] != "error"]
    assert sorted(listed) == sorted(expected) and expected
    # the launch that could not be simulated is listed first, as a failure
    assert rows[0]["verdict"] == "fail" and rows[0]["launch"] == 2
    slip = next(r for r in rows if r["key"] == "kpi.slip_work_rel")
    assert slip["value"] == "0.3333" and slip["limit"] == "pass ≤ 0.2, warn ≤ 0.4"
    assert slip["anchor"] == "launch1-kpi.slip_work_rel"


def test_one_json_encoder_for_every_output():
    """Every JSON that dctval writes or prints goes through dctval.core.encoding."""
    import ast

    users = []
    for path in (ROOT / "dctval").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr in ("dump", "dumps")
                    and isinstance(node.value, ast.Name) and node.value.id == "json"):
                users.append(path.relative_to(ROOT).as_posix())
    assert sorted(set(users)) == ["dctval/core/encoding.py"]
