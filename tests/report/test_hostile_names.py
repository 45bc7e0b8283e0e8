"""Hostile log names (issue 11 item 10): links in index.html and summary.md are relative,
percent-encoded paths (a log named ``javascript:alert(1);x.blf`` cannot make a
``javascript:`` link); file names in summary.md are escaped (``<svg onload=…>`` stays text)."""

from __future__ import annotations

import re
import sys
from pathlib import Path
from urllib.parse import unquote

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "cli"))
from cli_logs import write_corrupt_log, write_standstill_log  # noqa: E402

from dctval.app.campaign import run_campaign  # noqa: E402
from dctval.report.index import href  # noqa: E402
from dctval.report.markdown import md_text  # noqa: E402

JS = "javascript:alert(1);x.blf"
SVG = "<svg onload=alert(1)>.blf"
MD = "[click](javascript:alert(2)) *x* `y`.blf"
BROKEN = "<img src=x onerror=alert(3)>.blf"


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    logs = d / "logs"
    logs.mkdir()
    for i, name in enumerate((JS, SVG, MD)):
        write_standstill_log(logs / name, seed=i)
    write_corrupt_log(logs / BROKEN)
    out = d / "reports"
    result = run_campaign([logs], out, jobs=1, options={"figures": False, "command": "t"})
    return result, out


def test_index_links_are_relative_percent_encoded_and_resolve(campaign):
    result, out = campaign
    index = (out / "index.html").read_text(encoding="utf-8")
    links = re.findall(r'href="([^"]*)"', index)
    report_links = [link for link in links if link.endswith("/report.html")]
    assert len(report_links) == 3                       # the corrupt log has no report
    for link in links:
        # no scheme, no absolute path, nothing but unreserved characters and %XX escapes
        assert re.fullmatch(r"[A-Za-z0-9._~%-]+(/[A-Za-z0-9._~%-]+)*", link), link
        assert ":" not in link and not link.startswith("/")
        assert (out / unquote(link)).is_file(), link   # and it points at the real file
    assert not re.search(r"href=\"[^\"]*:", index)   # no scheme in any link
    # names are shown as text, never as markup
    assert "<svg" not in index and "<img" not in index
    assert "&lt;svg onload=alert(1)&gt;.blf" in index


def test_summary_escapes_file_names_and_encodes_links(campaign):
    _, out = campaign
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "<svg" not in summary and "<img" not in summary
    assert "&lt;svg onload=alert(1)&gt;.blf" in summary
    assert "&lt;img src=x onerror=alert(3)&gt;.blf" in summary      # in the error line too
    # every Markdown link target is a relative percent-encoded path
    targets = re.findall(r"(?<!\\)\]\(([^)]*)\)", summary)
    assert targets and all(re.fullmatch(r"[A-Za-z0-9._~%/-]+", t) for t in targets), targets
    # the crafted name does not become a link of its own
    assert not re.search(r"(?<!\\)\]\([a-z]+:", summary)   # no link with a scheme
    assert r"\[click\](javascript:alert(2)) \*x\* \`y\`.blf" in summary


def test_each_report_shows_its_hostile_name_as_text(campaign):
    result, out = campaign
    for entry, link in zip(result.entries, result.links):
        if link is None:
            continue
        html = (out / link).read_text(encoding="utf-8")
        assert "<svg" not in html and "<img" not in html
        assert not re.search(r"(href|src)=\"javascript", html)
        name = Path(entry.log).name
        assert name.replace("<", "&lt;").replace(">", "&gt;") in html


def test_href_encodes_every_special_character_and_refuses_escapes():
    assert href("javascript:alert(1);x_blf/report.html") == (
        "javascript%3Aalert%281%29%3Bx_blf/report.html")
    assert href('a "b" <c>/report.html') == "a%20%22b%22%20%3Cc%3E/report.html"
    for bad in ("/etc/passwd", "../up/report.html", "a//b", "", "a/./b", "a\\b"):
        with pytest.raises(ValueError):
            href(bad)


def test_md_text_leaves_plain_names_alone():
    assert md_text("launch_road_b.blf") == "launch_road_b.blf"
    assert md_text("_draft_.blf") == r"\_draft\_.blf"
    assert md_text("a|b\nc") == r"a\|b c"
    assert md_text("R&D <b>") == "R&amp;D &lt;b&gt;"
