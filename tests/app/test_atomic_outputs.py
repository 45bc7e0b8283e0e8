"""Atomic outputs (issue 11 item 9): each file via a same-folder temporary and a rename; the
report set staged next to its folder and switched in whole, with ``dctval-run.json`` last; an
earlier run is never overwritten silently, a folder that is not dctval's never at all."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dctval.core import atomic
from dctval.core.atomic import MARKER, atomic_path, plan_output_dir, write_text
from dctval.core.errors import InputError
from dctval.report import OUTPUTS, write_outputs
from dctval.validate.results import CompareResult, LaunchComparison


def make_result(log: str = "/data/run1.blf", error: str = "replay inputs: no pedal signal"
                ) -> CompareResult:
    """A small result: one launch that could not be simulated (no figures needed)."""
    return CompareResult(log=log, log_sha256="ab" * 32,
                         scenario={"name": "flat", "road_class": "I", "surface": "dry-asphalt",
                                   "grade": 0.0, "seed": 0, "description": ""},
                         launches=[LaunchComparison(0, 10.0, 11.5, True, error=error)],
                         provenance={"dctval_version": "0", "command": "dctval compare x",
                                     "created": "2026-01-01T00:00:00+00:00", "python": "3.11"})


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_atomic_path_keeps_the_old_file_when_the_writer_fails(tmp_path):
    target = tmp_path / "report.json"
    target.write_text("old, complete", encoding="utf-8")
    with pytest.raises(RuntimeError, match="disk full"):
        with atomic_path(target) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".json" and tmp != target
            tmp.write_text("new, half writ", encoding="utf-8")
            raise RuntimeError("disk full")
    assert target.read_text(encoding="utf-8") == "old, complete"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]   # no temporary left
    write_text(target, "new")
    assert target.read_text(encoding="utf-8") == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_a_set_is_complete_with_its_marker_written_last(tmp_path):
    out = tmp_path / "run1"
    write_outputs(make_result(), out, figures=False)
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([*OUTPUTS, MARKER])
    marker = json.loads((out / MARKER).read_text(encoding="utf-8"))
    assert marker["complete"] is True and marker["kind"] == "compare"
    assert marker["log"] == "/data/run1.blf" and marker["verdict"] == "fail"
    # the marker holds every file of the set with its hash: a reader can check the set
    assert sorted(marker["files"]) == sorted(OUTPUTS)
    for name, info in marker["files"].items():
        data = (out / name).read_bytes()
        assert info == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    # nothing but the folder itself is left next to it (no staging folder)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run1"]


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_a_kill_mid_write_leaves_the_previous_set_untouched(tmp_path, monkeypatch, exchange):
    import dctval.report.html as html

    out = tmp_path / "run1"
    write_outputs(make_result(error="first run"), out, figures=False)
    before = snapshot(out)
    assert b"first run" in before["report.json"]

    def killed(*args, **kwargs):
        raise KeyboardInterrupt("killed while writing report.html")

    monkeypatch.setattr(html, "write_html", killed)
    with pytest.raises(KeyboardInterrupt):
        write_outputs(make_result(error="second run"), out, figures=False, force=True)
    assert snapshot(out) == before            # the old set, byte for byte, and nothing new
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run1"]   # staging removed
    monkeypatch.undo()
    if not exchange:
        monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    write_outputs(make_result(error="second run"), out, figures=False, force=True)
    after = snapshot(out)
    assert b"second run" in after["report.json"] and b"second run" in after["summary.md"]
    assert b"first run" not in b"".join(after.values())   # no file of the first run left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run1"]


def test_an_earlier_run_is_replaced_only_with_force(tmp_path):
    out = tmp_path / "run1"
    write_outputs(make_result(), out, figures=False)
    with pytest.raises(InputError, match="earlier dctval run.*--force") as err:
        write_outputs(make_result(), out, figures=False)
    assert str(out) in str(err.value) and "dctval compare x" in str(err.value)
    plan = plan_output_dir(out, force=True)
    assert plan.note is None and plan.keep == []


def test_a_folder_that_is_not_dctvals_is_refused_even_with_force(tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "chapter1.tex").write_text("years of work", encoding="utf-8")
    for force in (False, True):
        with pytest.raises(InputError, match="not a dctval output folder.*chapter1.tex"):
            write_outputs(make_result(), out, figures=False, force=force)
    assert (out / "chapter1.tex").read_text(encoding="utf-8") == "years of work"
    assert sorted(p.name for p in out.iterdir()) == ["chapter1.tex"]
    (tmp_path / "afile").write_text("x", encoding="utf-8")
    with pytest.raises(InputError, match="is a file"):
        plan_output_dir(tmp_path / "afile")
    # an empty folder is fine
    (tmp_path / "empty").mkdir()
    write_outputs(make_result(), tmp_path / "empty", figures=False)
    assert (tmp_path / "empty" / MARKER).is_file()


def test_outputs_of_versions_before_the_marker_count_as_dctvals(tmp_path):
    out = tmp_path / "old"
    (out / "launch_blf").mkdir(parents=True)
    for name in OUTPUTS:
        (out / "launch_blf" / name).write_text("old", encoding="utf-8")
    for name in ("index.html", "junit.xml", "summary.md"):
        (out / name).write_text("old", encoding="utf-8")
    assert atomic.is_dctval_dir(out)
    with pytest.raises(InputError, match="earlier dctval run"):
        plan_output_dir(out)
    (out / "launch_blf" / "notes.txt").write_text("mine", encoding="utf-8")
    assert not atomic.is_dctval_dir(out)


def test_the_default_folder_is_replaced_with_a_note_and_keeps_other_files(tmp_path,
                                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    reports = Path("reports")
    reports.mkdir()
    (reports / "README.md").write_text("kept in git", encoding="utf-8")
    assert plan_output_dir(reports).note is None        # nothing of dctval's to replace yet
    write_outputs(make_result(error="first"), reports, figures=False)
    plan = plan_output_dir(reports)
    assert plan.note.startswith("replacing the earlier run in reports") and plan.keep == [
        "README.md"]
    write_outputs(make_result(error="second"), reports, figures=False)
    assert (reports / "README.md").read_text(encoding="utf-8") == "kept in git"
    assert b"second" in (reports / "report.json").read_bytes()
    # a folder directly in the default one is dctval's default too; one elsewhere is not
    assert atomic.is_default_output_dir("reports/run7")
    assert not atomic.is_default_output_dir(tmp_path / "elsewhere" / "reports")


def test_stale_staging_folders_of_dead_runs_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".run1.dctval-staging-{pid}-0a1b2c3d"
    stale.mkdir()
    (stale / "report.html").write_text("half", encoding="utf-8")
    alive = tmp_path / f".run1.dctval-staging-{os.getppid()}-0a1b2c3d"   # a live process
    alive.mkdir()
    other = tmp_path / f".run10.dctval-staging-{pid}-0a1b2c3d"           # another folder's
    other.mkdir()
    write_outputs(make_result(), tmp_path / "run1", figures=False)
    assert not stale.exists() and alive.exists() and other.exists()


def test_compare_refuses_the_folder_before_decoding(tmp_path, monkeypatch):
    import dctval.io.decode as decode
    from dctval.app.compare import compare_log

    log = tmp_path / "run1.blf"
    log.write_bytes(b"not read")
    out = tmp_path / "out"
    out.mkdir()
    (out / "data.csv").write_text("1,2", encoding="utf-8")

    def must_not_run(*args, **kwargs):
        raise AssertionError("decoded although the output folder is refused")

    monkeypatch.setattr(decode, "load_recording", must_not_run)
    with pytest.raises(InputError, match="not a dctval output folder"):
        compare_log(log, out_dir=out)


def test_a_failed_log_export_keeps_the_previous_log(tmp_path, monkeypatch):
    import dctval.io.writers as writers
    from dctval.io.frames import FrameTable

    target = tmp_path / "sim.blf"
    target.write_bytes(b"previous complete log")

    def broken(frames, path, bar):
        Path(path).write_bytes(b"half a log")
        raise OSError("no space left on device")

    monkeypatch.setitem(writers.WRITERS, ".blf", broken)
    frames = FrameTable.empty()
    with pytest.raises(OSError, match="no space"):
        writers.write_log(frames, target)
    assert target.read_bytes() == b"previous complete log"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.blf"]


def test_a_trc_log_names_its_real_path_not_the_temporary(tmp_path):
    import numpy as np

    from dctval.io.frames import FrameTable
    from dctval.io.writers import write_log

    frames = FrameTable.empty(2)
    frames.timestamp[:] = [1718184600.0, 1718184600.01]
    frames.arbitration_id[:] = 0x100
    frames.dlc[:] = 8
    frames.data[:, :8] = np.arange(8, dtype=np.uint8)
    target = tmp_path / "sim.trc"
    write_log(frames, target)
    header = target.read_text(encoding="latin-1").splitlines()[:6]
    assert any(line.strip(";").strip() == str(target) for line in header), header
    assert ".partial" not in target.read_text(encoding="latin-1")


def failing_worker(log: str, out_dir: str, options: dict, label: str | None = None) -> object:
    """A campaign worker that reports every log as unreadable, and is "killed" (raises
    KeyboardInterrupt) at a log named ``*kill*``."""
    from dctval.report.junit import FailedLog

    if "kill" in Path(log).name:
        raise KeyboardInterrupt("killed mid-campaign")
    return FailedLog(log, f"{log}: {options['tag']}")


def test_a_campaign_killed_midway_leaves_the_previous_campaign_untouched(tmp_path):
    from dctval.app.campaign import run_campaign

    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("a.blf", "b.blf"):
        (logs / name).write_bytes(b"x")
    out = tmp_path / "reports_ci"
    run_campaign([logs], out, jobs=1, worker=failing_worker, options={"tag": "first run"})
    before = snapshot(out)
    assert {"index.html", "junit.xml", "summary.md", MARKER} <= set(before)
    assert json.loads(before[MARKER])["kind"] == "campaign"
    (logs / "c_kill.blf").write_bytes(b"x")
    with pytest.raises(KeyboardInterrupt):
        run_campaign([logs], out, jobs=1, worker=failing_worker, force=True,
                     options={"tag": "second run"})
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["logs", "reports_ci"]
    # without --force the earlier campaign is not replaced; with it, it is, whole
    (logs / "c_kill.blf").unlink()
    with pytest.raises(InputError, match="earlier dctval run"):
        run_campaign([logs], out, jobs=1, worker=failing_worker, options={"tag": "third"})
    run_campaign([logs], out, jobs=1, worker=failing_worker, force=True,
                 options={"tag": "third run"})
    assert b"third run" in (out / "junit.xml").read_bytes()
    assert b"first run" not in b"".join(snapshot(out).values())


def test_cli_report_refuses_to_overwrite_without_force(tmp_path, capsys):
    from dctval.cli import main

    log = tmp_path / "broken.blf"
    log.write_bytes(b"this is not a BLF file\x00" * 40)
    out = tmp_path / "out"
    args = ["report", str(log), "--jobs", "1", "--fail-on", "never", "-o", str(out)]
    assert main(args) == 0
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {out}: holds the outputs of an earlier dctval run")
    assert "--force" in err
    assert main([*args, "--force"]) == 0


def test_a_failed_signal_export_keeps_the_previous_file(tmp_path, monkeypatch):
    import numpy as np
    import pandas as pd

    from dctval.core.recording import Recording, Signal

    rec = Recording([Signal("engine_speed", np.arange(3.0), np.ones(3), "rad/s")])
    target = tmp_path / "signals.csv"
    rec.to_csv(target)
    before = target.read_bytes()
    assert before.startswith(b"time [s],engine_speed [rad/s]")

    def torn(self, path, **kwargs):
        Path(path).write_text("time [s],eng", encoding="utf-8")
        raise OSError("killed")

    monkeypatch.setattr(pd.DataFrame, "to_csv", torn)
    with pytest.raises(OSError, match="killed"):
        rec.to_csv(target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["signals.csv"]
