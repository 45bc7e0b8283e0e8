"""The reports in a real browser: headless Chromium (Debian's ``chromium``; ``.ci/run``
installs it) loads ``report.html`` and a campaign's ``index.html`` from ``file://`` with no
network, and every figure must draw without a console error."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from chromium import chromium_path, load_page, png_is_blank  # noqa: E402
from model_log import write_model_launch_log  # noqa: E402
from test_report_writers import make_result  # noqa: E402

pytestmark = pytest.mark.skipif(chromium_path() is None,
                                reason="chromium is not installed (apt-get install chromium)")

#: DOM facts read in the page.
PROBES = {
    "summary_rows": "document.querySelectorAll('#failures tr').length - 1",
    "summary_links_ok": "Array.from(document.querySelectorAll('#failures a')).every("
                        "a => document.getElementById(a.getAttribute('href').slice(1)))",
    "links": "Array.from(document.querySelectorAll('table a')).map(a => a.getAttribute('href'))",
    "plotly": "typeof window.Plotly",
    # every x axis but one matches that one: zooming any panel zooms all
    "linked": "(() => { const el = document.querySelector('[id$=\"-traces\"]');"
              " if (!el) return null; const l = el.layout;"
              " const ks = Object.keys(l).filter(k => /^xaxis[0-9]*$/.test(k));"
              " const m = ks.map(k => l[k].matches).filter(Boolean);"
              " return ks.length > 1 && m.length === ks.length - 1"
              " && new Set(m).size === 1; })()",
}


def _assert_figures_drawn(result, expected: list[str]) -> None:
    assert result.errors == []
    assert [f["id"] for f in result.figures] == expected
    for fig in result.figures:
        assert fig["width"] > 600 and fig["height"] > 300, fig
        assert fig["data"] > 0, fig
        # lines drawn (a path with real geometry) or heat maps rendered as images
        assert fig["paths"] > 0 or fig["images"] > 0, fig
    assert not png_is_blank(result.png)


def test_failing_report_in_chromium(tmp_path):
    from dctval.report import write_outputs

    write_outputs(make_result(), tmp_path)
    page = load_page(tmp_path / "report.html", probes=PROBES)
    _assert_figures_drawn(page, ["launch1-traces", "launch1-spectrum_jerk_x",
                                 "launch1-spectrum_jerk_z", "launch1-campbell",
                                 "launch1-spectrogram"])
    assert page.values["plotly"] == "object"
    # the summary box leads: the launch that errored and the warned slip work, each linked
    # to an element that exists
    assert page.values["summary_rows"] == 2
    assert page.values["summary_links_ok"] is True
    # zooming one panel zooms all: every x axis of the time histories matches the first
    assert page.values["linked"] is True


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """Two logs with the same file name in two folders, compared as one campaign."""
    from dctval.app.campaign import run_campaign

    root = tmp_path_factory.mktemp("campaign")
    (root / "dayA").mkdir()
    (root / "dayB").mkdir()
    first = write_model_launch_log(root / "dayA" / "run1.blf")
    shutil.copy(first, root / "dayB" / "run1.blf")
    out = tmp_path_factory.mktemp("out")
    result = run_campaign([root], out, jobs=1, options={"scenario": "flat", "command": "t"})
    return out, result


def test_campaign_index_and_its_reports_in_chromium(campaign):
    out, result = campaign
    index = load_page(out / "index.html", probes=PROBES)
    assert index.errors == [] and not png_is_blank(index.png)
    reports = [h for h in index.values["links"] if h.endswith("report.html")]
    assert reports == ["dayA/run1_blf/report.html", "dayB/run1_blf/report.html"]
    # plotly.js once, next to index.html; each report links it relatively
    assert (out / "plotly.min.js").stat().st_size > 1_000_000
    assert not list(out.rglob("*/plotly.min.js"))
    page = load_page(out / reports[0], probes=PROBES)
    assert page.values["plotly"] == "object"
    assert len(page.figures) >= 4
    _assert_figures_drawn(page, [f["id"] for f in page.figures])
    assert (out / reports[0]).stat().st_size < 2_000_000   # the library is not inlined
