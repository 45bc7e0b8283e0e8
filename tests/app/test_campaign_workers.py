"""``dctval report --jobs 2`` with a worker process that dies (issue 11 item 8): the lost
worker fails only its own log; the logs it took down with its pool are run again and
reported; the campaign outputs are written as usual."""

from __future__ import annotations

import json
import os
import signal
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "cli"))
from cli_logs import write_standstill_log  # noqa: E402

from dctval.app.campaign import run_campaign, run_one  # noqa: E402
from dctval.core.atomic import MARKER  # noqa: E402
from dctval.report.junit import FailedLog  # noqa: E402

#: Logs whose name holds this make :func:`dying_worker` kill its own process.
KILLER = "killer"


def dying_worker(log: str, out_dir: str, options: dict, label: str | None = None) -> object:
    """:func:`run_one`, but the process kills itself (``os._exit`` or SIGKILL) for a log
    named ``*killer*``; every call is recorded as a file in ``options["calls"]``."""
    options = dict(options)
    calls = Path(options.pop("calls"))
    how = options.pop("how")
    n = len(list(calls.glob(f"{Path(log).name}.*")))
    (calls / f"{Path(log).name}.{n}").write_text(str(os.getpid()), encoding="utf-8")
    if KILLER in Path(log).name:
        if how == "exit":
            os._exit(1)
        os.kill(os.getpid(), signal.SIGKILL)
    return run_one(log, out_dir, options, label)


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    for i, name in enumerate(["a_idle.blf", "b_idle.blf", "c_killer.blf", "d_idle.blf",
                              "e_idle.blf"]):
        write_standstill_log(d / name, seed=i)
    return d


@pytest.mark.slow
@pytest.mark.parametrize("how", ["exit", "sigkill"])
def test_a_dead_worker_fails_only_its_own_log(logs, tmp_path, how):
    calls = tmp_path / "calls"
    calls.mkdir()
    out = tmp_path / "reports"
    campaign = run_campaign([logs], out, jobs=2, worker=dying_worker,
                            options={"figures": False, "command": "test", "calls": str(calls),
                                     "how": how})
    by_name = {Path(e.log).name: e for e in campaign.entries}
    assert sorted(by_name) == ["a_idle.blf", "b_idle.blf", "c_killer.blf", "d_idle.blf",
                               "e_idle.blf"]
    killer = by_name["c_killer.blf"]
    assert isinstance(killer, FailedLog) and "worker process died" in killer.error
    for name, entry in by_name.items():
        if name != "c_killer.blf":
            # compared for real: no launch at standstill is a fail verdict, not a lost worker
            assert not isinstance(entry, FailedLog), (name, entry)
            assert entry.verdict == "fail" and entry.notes
            assert (out / name.replace(".", "_") / "report.json").is_file()
    # the killer ran twice: once among the others, once alone on its own pool; no log ran
    # more than twice, and only the logs in flight when the pool broke ran again
    runs = {name: len(list(calls.glob(f"{name}.*"))) for name in by_name}
    assert runs["c_killer.blf"] == 2
    assert all(n <= 2 for n in runs.values())
    assert sum(n == 2 for n in runs.values()) <= 2      # at most the killer + one partner
    # the merged outputs: the killer is an error testcase naming its log, the others are there
    root = ET.parse(out / "junit.xml").getroot()
    suites = {s.get("name"): s for s in root.findall("testsuite")}
    assert set(suites) == set(by_name)
    err = suites["c_killer.blf"].find("testcase/error")
    assert err is not None and "worker process died" in err.get("message")
    marker = json.loads((out / MARKER).read_text(encoding="utf-8"))
    assert marker["kind"] == "campaign" and marker["verdicts"].count("error") == 1
    assert campaign.exit_code("never") == 0 and campaign.exit_code("fail") == 1
