"""``dctval report``: a batch with one corrupt log still reports the others; exit codes per
--fail-on; merged junit.xml validates; index.html links every report; Dask gives the same."""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "report"))
from cli_logs import write_corrupt_log, write_standstill_log  # noqa: E402
from junit_schema import validate_junit  # noqa: E402
from model_log import write_model_launch_log, write_tolerances  # noqa: E402

from dctval.app.campaign import CampaignResult, find_logs, run_campaign  # noqa: E402
from dctval.cli import main  # noqa: E402
from dctval.core.errors import InputError  # noqa: E402
from dctval.report.junit import FailedLog  # noqa: E402


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    write_standstill_log(d / "idle_a.blf", seed=1)
    write_corrupt_log(d / "broken.blf")
    return d


@pytest.mark.slow
def test_batch_with_a_corrupt_log_reports_the_others(campaign_dir, tmp_path):
    out = tmp_path / "reports"
    code = main(["report", str(campaign_dir), "-o", str(out), "--jobs", "2",
                 "--fail-on", "never", "--no-figures"])
    assert code == 0
    for name in ("index.html", "junit.xml", "summary.md"):
        assert (out / name).is_file()
    # the readable log has its own complete report folder
    sub = out / "idle_a_blf"
    for name in ("report.html", "report.json", "junit.xml", "summary.md"):
        assert (sub / name).is_file()
    root = ET.parse(out / "junit.xml").getroot()
    validate_junit(root)
    suites = {s.get("name"): s for s in root.findall("testsuite")}
    assert set(suites) == {"idle_a.blf", "broken.blf"}
    err = suites["broken.blf"].find("testcase/error")
    assert err is not None and "broken.blf" in err.get("message")
    # no launch in the idle log: a failure, not an error, and not a crash
    assert suites["idle_a.blf"].find("testcase/failure").get("message") == (
        "no launch detected in the log")
    index = (out / "index.html").read_text(encoding="utf-8")
    assert 'href="idle_a_blf/report.html"' in index
    assert "broken.blf" in index and not re.search(r"https?://", index)
    # exit codes of the same batch: a failed log fails the job unless --fail-on never
    for fail_on, expected in (("fail", 1), ("warn", 1), ("never", 0)):
        assert main(["report", str(campaign_dir / "broken.blf"), "-o", str(tmp_path / fail_on),
                     "--jobs", "1", "--fail-on", fail_on, "--no-figures"]) == expected


@pytest.fixture(scope="module")
def launch_campaign(tmp_path_factory):
    """A folder with one real launch log and one corrupt log, and two tolerance files."""
    d = tmp_path_factory.mktemp("launches")
    logs = d / "logs"
    logs.mkdir()
    write_model_launch_log(logs / "launch.blf")
    write_corrupt_log(logs / "zz_broken.blf")
    return {"logs": logs, "good": logs / "launch.blf",
            "pass": write_tolerances(d / "all_pass.toml", "pass"),
            "warn": write_tolerances(d / "iso_warn.toml", "warn")}


@pytest.mark.slow
@pytest.mark.parametrize("tolerances, inputs, expected", [
    # every criterion passes: nothing fails the job
    ("pass", "good", {"fail": 0, "warn": 0, "never": 0}),
    # the ratings warn: only --fail-on warn fails the job
    ("warn", "good", {"fail": 0, "warn": 1, "never": 0}),
    # all pass, but a log of the batch cannot be read: it fails the job, not the batch
    ("pass", "logs", {"fail": 1, "warn": 1, "never": 0}),
])
def test_exit_code_of_a_real_batch_per_fail_on(launch_campaign, tmp_path, tolerances, inputs,
                                               expected):
    for fail_on, code in expected.items():
        out = tmp_path / fail_on
        assert main(["report", str(launch_campaign[inputs]), "-o", str(out), "--jobs", "1",
                     "--no-figures", "--scenario", "flat", "--tolerances",
                     str(launch_campaign[tolerances]), "--fail-on", fail_on]) == code
    data = (out / "launch_blf" / "report.json").read_text(encoding="utf-8")
    verdicts = set(re.findall(r'"verdict": "(\w+)"', data))
    assert verdicts <= ({"pass", "skip"} if tolerances == "pass" else {"pass", "warn", "skip"})
    assert "pass" in verdicts
    index = (out / "index.html").read_text(encoding="utf-8")
    assert 'href="launch_blf/report.html"' in index
    if inputs == "logs":
        # the unreadable log is an error row with its message; the other log is reported
        row = re.search(r"<tr>\s*<td>zz_broken.blf</td>(.*?)</tr>", index, re.S).group(1)
        assert 'class="error">error' in row and "zz_broken.blf" in row


class _Fake:
    def __init__(self, verdict: str) -> None:
        self.verdict = verdict


@pytest.mark.parametrize("verdicts, fail_on, expected", [
    (["pass", "pass"], "fail", 0),
    (["pass", "warn"], "fail", 0),
    (["pass", "warn"], "warn", 1),
    (["pass", "fail"], "fail", 1),
    (["fail"], "never", 0),
    (["pass", "error"], "fail", 1),
    (["pass", "error"], "never", 0),
])
def test_exit_code_per_fail_on(verdicts, fail_on, expected):
    entries = [FailedLog("x.blf", "bad") if v == "error" else _Fake(v) for v in verdicts]
    assert CampaignResult(entries).exit_code(fail_on) == expected


def test_find_logs_expands_folders_and_rejects_empty(tmp_path, campaign_dir):
    assert [p.name for p in find_logs([campaign_dir])] == ["broken.blf", "idle_a.blf"]
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no log files"):
        find_logs([tmp_path / "empty"])


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_outputs(campaign_dir, tmp_path):
    distributed = pytest.importorskip("distributed")
    local = run_campaign([campaign_dir], tmp_path / "local", jobs=1,
                         options={"figures": False, "command": "x"})
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        remote = run_campaign([campaign_dir], tmp_path / "dask",
                              scheduler=cluster.scheduler_address,
                              options={"figures": False, "command": "x"})
    assert [type(e).__name__ for e in local.entries] == [type(e).__name__ for e in remote.entries]
    assert local.exit_code() == remote.exit_code() == 1

    def normalised(path: Path) -> str:
        text = path.read_text(encoding="utf-8")
        text = re.sub(r'(time|timestamp)="[^"]*"', "", text)
        return text.replace(str(tmp_path / "local"), "").replace(str(tmp_path / "dask"), "")

    assert normalised(tmp_path / "local" / "junit.xml") == normalised(
        tmp_path / "dask" / "junit.xml")
    assert normalised(tmp_path / "local" / "summary.md") == normalised(
        tmp_path / "dask" / "summary.md")


def test_a_lost_worker_fails_only_its_log():
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    from dctval.app.campaign import _outcome

    lost, done = Future(), Future()
    lost.set_exception(BrokenProcessPool("A process in the process pool was terminated"))
    done.set_result("a CompareResult")
    entry = _outcome(lost, "/d/run3.blf")
    assert isinstance(entry, FailedLog) and entry.log == "/d/run3.blf"
    assert entry.error.startswith("worker failed: BrokenProcessPool")
    assert _outcome(done, "/d/run4.blf") == "a CompareResult"


def test_same_file_name_in_two_folders_told_apart(tmp_path, capsys):
    logs = tmp_path / "campaign"
    for day, seed in (("dayA", 1), ("dayB", 2)):
        (logs / day).mkdir(parents=True)
        write_standstill_log(logs / day / "run1.blf", seed=seed)
    out = tmp_path / "out"
    assert main(["report", str(logs), "-o", str(out), "--jobs", "1", "--no-figures"]) == 1
    stdout = capsys.readouterr().out.splitlines()
    # one line per log as it finishes, then the campaign's verdict
    assert [line.split(":")[0] for line in stdout[:2]] == ["[1/2] dayA/run1.blf",
                                                          "[2/2] dayB/run1.blf"]
    assert stdout[-1] == "campaign verdict: fail (2 log(s): 2 fail)"
    # output folders mirror the relative paths
    for day in ("dayA", "dayB"):
        assert (out / day / "run1_blf" / "report.json").is_file()
    root = ET.parse(out / "junit.xml").getroot()
    validate_junit(root)
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == ["dayA/run1.blf", "dayB/run1.blf"]
    assert [s.find("testcase").get("classname") for s in suites] == ["dctval.dayA.run1",
                                                                      "dctval.dayB.run1"]
    index = (out / "index.html").read_text(encoding="utf-8")
    assert ('href="dayA/run1_blf/report.html">dayA/run1.blf</a>' in index
            and 'href="dayB/run1_blf/report.html">dayB/run1.blf</a>' in index)
    assert "dayA/run1.blf" in (out / "summary.md").read_text(encoding="utf-8")


def test_log_labels_of_files_given_one_by_one(tmp_path):
    from dctval.app.campaign import log_labels

    a, b = tmp_path / "x" / "dayA" / "run1.blf", tmp_path / "x" / "dayB" / "run1.blf"
    c = tmp_path / "other.blf"
    # given as files, not found in a folder: the shortest tail that tells them apart
    assert log_labels([a, b, c], [a, b, c]) == ["dayA/run1.blf", "dayB/run1.blf",
                                                "other.blf"]
