"""``dctval diagnose``: the JSON carries the minor peaks its text announces; launches numbered
from 1; ``--plot`` writes an interactive diagnosis.html."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from dctval.cli import main

SAMPLE = Path(__file__).resolve().parents[2] / "logs_sample" / "launch_road_b.blf"
pytestmark = pytest.mark.skipif(not SAMPLE.is_file(), reason="logs_sample/ not in checkout")


def test_json_lists_the_minor_peaks_the_text_announces(capsys):
    assert main(["diagnose", str(SAMPLE)]) == 0
    text = capsys.readouterr().out
    announced = sum(int(n) for n in re.findall(r"\(\+(\d+) less prominent peaks", text))
    assert re.search(r"^launch 1 ", text, re.M) and "peaks, launch 1 " in text
    assert main(["diagnose", str(SAMPLE), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data["minor_peaks"], list)
    assert len(data["minor_peaks"]) == data["minor_peak_count"] == announced
    for peak in data["minor_peaks"]:
        assert peak["frequency"] > 0 and peak["amplitude"] > 0 and peak["source"]
        assert peak["launch"] == 1
    assert [launch["index"] for launch in data["launches"]] == [1]
    # display units in the text, SI in the JSON
    slip = data["launches"][0]["slip_work"]
    line = next(li for li in text.splitlines() if li.strip().startswith("slip_work"))
    assert line.split()[-1] == "kJ" and float(line.split()[1]) == pytest.approx(
        slip / 1e3, rel=5e-3)


def test_plot_writes_an_interactive_page(tmp_path, capsys):
    out = tmp_path / "plots"
    assert main(["diagnose", str(SAMPLE), "--plot", str(out)]) == 0
    html = (out / "diagnosis.html").read_text(encoding="utf-8")
    divs = re.findall(r'<div id="(launch1-[^"]+)"', html)
    assert divs and all(d.startswith("launch1-") for d in divs)
    assert any(d.endswith("-spectrogram") for d in divs)
    assert html.count("Plotly.newPlot(") == len(divs)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs and all(p.startswith("launch1_") for p in pngs)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from chromium import chromium_path, load_page

    if chromium_path() is None:
        pytest.skip("chromium is not installed")
    page = load_page(out / "diagnosis.html")
    assert page.errors == [] and len(page.figures) == len(divs)
    assert all(f["paths"] > 0 or f["images"] > 0 for f in page.figures)
