"""The verdict of a compare carries the data warnings (issue 11 item 1): a truncated BLF of a
launch whose criteria all pass is ``pass_incomplete`` — in report.json, the text summary,
summary.md, the HTML header, the campaign index, and a failing JUnit ``data: completeness``
testcase — and ``--fail-on warn`` / ``--fail-on-warning`` fail it. Also (issue 9): only a
``DctvalError`` becomes a per-launch note; any other exception is a bug and ends in exit 3."""

from __future__ import annotations

import json
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "report"))
from junit_schema import validate_junit  # noqa: E402
from model_log import write_model_launch_log, write_tolerances  # noqa: E402

from dctval.cli import main  # noqa: E402
from dctval.core.errors import DctvalError  # noqa: E402


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A 2.5 s launch as the rig logs it, the same file cut at 90 % (the launch is in the
    first 1.5 s), and a tolerance file every criterion passes."""
    d = tmp_path_factory.mktemp("logs")
    whole = write_model_launch_log(d / "launch.blf")
    data = whole.read_bytes()
    cut = d / "launch_cut.blf"
    cut.write_bytes(data[: int(0.9 * len(data))])
    return {"whole": whole, "cut": cut, "lost": len(data) - int(0.9 * len(data)),
            "pass": write_tolerances(d / "all_pass.toml", "pass")}


def run(args: list[str], capsys) -> tuple[int, str]:
    code = main(args)
    return code, capsys.readouterr().out


@pytest.mark.slow
def test_a_truncated_launch_log_is_never_a_plain_pass(logs, tmp_path, capsys):
    common = ["--scenario", "flat", "--tolerances", str(logs["pass"]), "--no-figures"]
    # the complete log: a plain pass, the completeness testcase passes
    code, out = run(["compare", str(logs["whole"]), *common, "-o", str(tmp_path / "w")], capsys)
    assert code == 0 and "verdict: pass;" in out
    whole = json.loads((tmp_path / "w" / "report.json").read_text(encoding="utf-8"))
    assert whole["verdict"] == "pass" and whole["data_complete"] and not whole["data_warnings"]
    case = _completeness(tmp_path / "w" / "junit.xml")
    assert case.find("failure") is None and _props(case)["warnings"] == "0"

    # the truncated log: the same criteria pass, the verdict says the data is incomplete
    code, out = run(["compare", str(logs["cut"]), *common, "-o", str(tmp_path / "c")], capsys)
    assert code == 0                                     # --fail-on fail: criteria passed
    assert "verdict: pass, data incomplete;" in out
    assert re.search(rf"note: data lost or doubtful: .*launch_cut.blf:byte \d+: file "
                     rf"truncated: {logs['lost']} bytes missing", out)
    data = json.loads((tmp_path / "c" / "report.json").read_text(encoding="utf-8"))
    assert data["verdict"] == "pass_incomplete" and data["criteria_verdict"] == "pass"
    assert data["verdict_label"] == "pass, data incomplete" and data["data_complete"] is False
    assert any("file truncated" in w for w in data["data_warnings"])
    assert all(launch["verdict"] in ("pass", "skip") for launch in data["launches"])
    summary = (tmp_path / "c" / "summary.md").read_text(encoding="utf-8")
    assert summary.splitlines()[0].endswith(": ⚠️ pass, data incomplete")
    assert "file truncated" in summary
    html = (tmp_path / "c" / "report.html").read_text(encoding="utf-8")
    h1 = re.search(r"<h1>(.*?)</h1>", html, re.S).group(1)
    assert 'class="badge pass_incomplete">pass, data incomplete</span>' in h1
    validate_junit(ET.parse(tmp_path / "c" / "junit.xml").getroot())
    case = _completeness(tmp_path / "c" / "junit.xml")
    failure = case.find("failure")
    assert failure is not None and failure.get("type") == "data_incomplete"
    assert "file truncated" in failure.get("message") and "file truncated" in failure.text
    assert int(_props(case)["warnings"]) == len(data["data_warnings"])

    # both spellings of "fail on warnings" fail it; the same on the complete log passes
    for flag in (["--fail-on", "warn"], ["--fail-on-warning"]):
        code, _ = run(["compare", str(logs["cut"]), *common, *flag, "-o",
                       str(tmp_path / f"c{flag[-1]}")], capsys)
        assert code == 1, flag
    code, _ = run(["compare", str(logs["whole"]), *common, "--fail-on-warning", "-o",
                   str(tmp_path / "w2")], capsys)
    assert code == 0


@pytest.mark.slow
def test_a_campaign_with_a_truncated_log(logs, tmp_path, capsys):
    common = ["--scenario", "flat", "--tolerances", str(logs["pass"]), "--no-figures",
              "--jobs", "1"]
    code, out = run(["report", str(logs["cut"]), *common, "-o", str(tmp_path / "r")], capsys)
    assert code == 0 and "launch_cut.blf: pass, data incomplete" in out
    assert "Validation campaign <span class=\"badge pass_incomplete\">pass, data incomplete" in (
        (tmp_path / "r" / "index.html").read_text(encoding="utf-8"))
    index = (tmp_path / "r" / "index.html").read_text(encoding="utf-8")
    assert 'class="pass_incomplete">pass, data incomplete</td>' in index
    code, _ = run(["report", str(logs["cut"]), *common, "--fail-on", "warn", "-o",
                   str(tmp_path / "r2")], capsys)
    assert code == 1


def _completeness(junit: Path) -> ET.Element:
    cases = [c for c in ET.parse(junit).getroot().iter("testcase")
             if c.get("name") == "data: completeness"]
    assert len(cases) == 1
    return cases[0]


def _props(case: ET.Element) -> dict[str, str]:
    return {p.get("name"): p.get("value") for p in case.iter("property")}


@pytest.mark.slow
def test_only_dctval_errors_become_per_launch_notes(logs, tmp_path, monkeypatch, capsys):
    import dctval.app.compare as compare

    def reported(*args, **kwargs):
        raise DctvalError("replay inputs: no pedal signal")

    monkeypatch.setattr(compare, "compare_launch", reported)
    result = compare.compare_log(logs["whole"], scenario="flat", out_dir=None)
    assert result.launches and result.launches[0].error == "replay inputs: no pedal signal"
    assert "launch 1: replay inputs: no pedal signal" in result.notes

    def bug(*args, **kwargs):
        raise ValueError("operands could not be broadcast together with shapes (3,) (4,)")

    monkeypatch.setattr(compare, "compare_launch", bug)
    with pytest.raises(ValueError, match="broadcast"):
        compare.compare_log(logs["whole"], scenario="flat", out_dir=None)
    # on the command line: an internal error (exit 3), not a report with a note
    out_dir = tmp_path / "bug"
    assert main(["compare", str(logs["whole"]), "--scenario", "flat", "--no-figures",
                 "-o", str(out_dir)]) == 3
    assert "internal error" in capsys.readouterr().err
    assert not out_dir.exists()
