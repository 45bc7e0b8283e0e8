"""Campaign runner: compare many logs, each in its own process, and write the campaign
index, the merged ``junit.xml`` and ``summary.md``.

Each log runs in a worker process (:class:`concurrent.futures.ProcessPoolExecutor`, default
one per core) or, with ``scheduler=ADDRESS``, on a Dask distributed cluster (optional extra
``dask``). A log that cannot be read fails only its own entry, with its error; the batch
goes on. Outputs are identical on either executor: each worker writes its own report folder
and returns its ``report.json``-level data; the parent merges.
"""

from __future__ import annotations

import os
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.errors import InputError

#: Log suffixes a folder argument is searched for.
LOG_SUFFIXES = (".blf", ".asc", ".mf4", ".trc", ".log", ".csv", ".db", ".asc.gz", ".log.gz",
                ".csv.gz", ".trc.gz")
#: Exit codes of ``dctval report``: all good, criteria failed per ``--fail-on``.
EXIT_OK, EXIT_FAILED = 0, 1


@dataclass
class CampaignResult:
    """The outcome of a batch.

    Attributes
    ----------
    entries
        One per log, in input order: a ``CompareResult`` or a
        :class:`~dctval.report.junit.FailedLog`.
    links
        Report link per entry, relative to the output folder (``None`` for failed logs).
    out_dir
        Where index.html, junit.xml and summary.md were written.
    wall_time
        Wall time of the batch [s].
    """

    entries: list[Any] = field(default_factory=list)
    links: list[str | None] = field(default_factory=list)
    out_dir: Path | None = None
    wall_time: float = 0.0

    def exit_code(self, fail_on: str = "fail") -> int:
        """1 when a log failed to read or any criterion reached ``fail_on``, else 0.

        ``fail_on``: ``"fail"`` (failures and errors), ``"warn"`` (also warnings, and
        ``pass_incomplete``: criteria passed on a log the readers could not read
        completely) or ``"never"`` (always 0).
        """
        from dctval.report.junit import FailedLog

        if fail_on == "never":
            return EXIT_OK
        if fail_on not in ("fail", "warn"):
            raise ValueError(f"fail_on must be fail, warn or never, not {fail_on!r}")
        bad = {"fail"} if fail_on == "fail" else {"fail", "warn", "pass_incomplete"}
        for entry in self.entries:
            if isinstance(entry, FailedLog) or entry.verdict in bad:
                return EXIT_FAILED
        return EXIT_OK


def find_logs(inputs: Sequence[str | PathLike[str]]) -> list[Path]:
    """Expand folders to the logs in them (sorted); files are taken as given.

    Raises
    ------
    InputError
        An input that does not exist, a folder without logs, or no inputs at all.
    """
    logs: list[Path] = []
    for item in inputs:
        path = Path(item)
        if not path.exists():
            raise InputError(path, "no such file or folder")
        if path.is_dir():
            found = sorted(p for p in path.rglob("*") if p.is_file()
                           and any(p.name.lower().endswith(s) for s in LOG_SUFFIXES))
            if not found:
                raise InputError(path, "folder holds no log files ("
                                 + ", ".join(LOG_SUFFIXES) + ")")
            logs.extend(found)
        else:
            logs.append(path)
    if not logs:
        raise InputError(None, "no logs given")
    return logs


def log_labels(logs: list[Path], inputs: Sequence[str | PathLike[str]]) -> list[str]:
    """A unique, readable name per log: its path relative to the folder it was found in
    (``dayA/run1.blf``), or its file name when given as a file; when two names still
    coincide, the shortest distinguishing tail of their absolute paths."""
    folders = [Path(i).resolve() for i in inputs if Path(i).is_dir()]
    labels = []
    for log in logs:
        absolute = log.resolve()
        base = next((absolute.relative_to(f) for f in folders
                     if absolute.is_relative_to(f)), Path(absolute.name))
        labels.append(base.as_posix())
    for label in set(labels):
        clashes = [j for j, other in enumerate(labels) if other == label]
        if len(clashes) > 1:
            parts = [logs[j].resolve().parts for j in clashes]
            depth = 1
            while depth < max(len(p) for p in parts) and len(
                    {"/".join(p[-depth:]) for p in parts}) < len(parts):
                depth += 1
            for j, p in zip(clashes, parts):
                labels[j] = "/".join(p[-depth:])
    return labels


def _safe(part: str) -> str:
    """``part`` with every character but ASCII letters, digits, ``-`` and ``_`` as ``_``
    (nothing a shell, a URL or Windows reads specially)."""
    return "".join(ch if (ch.isascii() and ch.isalnum()) or ch in "-_" else "_" for ch in part)


def _report_dir_names(labels: list[str]) -> list[str]:
    """A unique report folder per log, mirroring its label with every segment made safe:
    ``dayA/run1.blf`` → ``dayA/run1_blf``; numbered when names repeat."""
    names: list[str] = []
    seen: dict[str, int] = {}
    for label in labels:
        parts = [p for p in label.split("/") if p not in ("", ".", "..")]
        base = "/".join(_safe(part) or "_" for part in parts)
        n = seen.get(base, 0)
        seen[base] = n + 1
        names.append(base if n == 0 else f"{base}-{n + 1}")
    return names


def run_one(log: str, out_dir: str, options: dict[str, Any], label: str | None = None) -> Any:
    """Compare one log into ``out_dir``; a failure becomes a ``FailedLog`` (never raises).

    Runs in a worker process; the aligned arrays are dropped from the returned result to keep
    the transfer small (everything the merged outputs need stays).
    """
    from dctval.app.compare import compare_log
    from dctval.report.junit import FailedLog

    options = dict(options)
    if options.get("figures", True) and "plotly_src" not in options:
        # out_dir mirrors the label's folders below the campaign folder (dayA/run1_blf)
        root = Path(out_dir).parents[len(Path(label or "x").parts) - 1]
        options["plotly_src"] = Path(os.path.relpath(root / "plotly.min.js", out_dir)
                                     ).as_posix()
    try:
        result = compare_log(log, output=out_dir, progress=False, label=label, **options)
    except Exception as exc:  # noqa: BLE001 - one bad log must not end the batch
        from dctval.core.errors import DctvalError

        text = str(exc) if isinstance(exc, (DctvalError, OSError)) else (
            f"internal error {type(exc).__name__}: {exc}")
        return FailedLog(str(log), text, label)
    for launch in result.launches:
        launch.aligned = None
    return result


def run_campaign(inputs: Sequence[str | PathLike[str]], out_dir: str | PathLike[str] = "reports",
                 *, jobs: int | None = None, scheduler: str | None = None,
                 options: dict[str, Any] | None = None, progress: bool | None = None,
                 force: bool = False, worker: Callable[..., Any] | None = None,
                 on_done: Callable[[int, int, Any], None] | None = None) -> CampaignResult:
    """Compare every log and write the campaign outputs.

    Parameters
    ----------
    inputs
        Log files and/or folders of logs.
    out_dir
        Output folder: ``index.html``, ``junit.xml``, ``summary.md``, ``plotly.min.js`` (once
        for every report) and one sub-folder per log with its report, mirroring the log's
        path relative to its input folder. The whole campaign is written into a staging folder
        next to it and switched in as one set, with the marker ``dctval-run.json`` written
        last (:mod:`dctval.core.atomic`).
    jobs
        Worker processes (default: all cores); 1 runs in this process.
    scheduler
        Address of a Dask distributed scheduler (``tcp://host:8786``) to run on instead.
    options
        Keyword arguments for :func:`~dctval.app.compare.compare_log` (dbc,
        channel_map, scenario, params, tolerances, command …).
    progress
        Progress bar on a terminal.
    force
        Replace an earlier run in ``out_dir`` (see :func:`dctval.core.atomic.plan_output_dir`;
        checked before any log is read).
    worker
        The function run per log, ``worker(log, out_dir, options, label)`` (default
        :func:`run_one`); module-level, so that it pickles to the worker processes.
    on_done
        Called as ``on_done(done, total, entry)`` when each log finishes (``entry`` a
        ``CompareResult`` or ``FailedLog``), e.g. to print a line per log.
    """
    from dctval import __version__
    from dctval.core.atomic import plan_output_dir, write_text
    from dctval.core.progress import Progress
    from dctval.report.index import write_index
    from dctval.report.junit import FailedLog, write_junit
    from dctval.report.markdown import campaign_markdown

    tic = time.perf_counter()
    logs = find_logs(inputs)
    out = Path(out_dir)
    plan = plan_output_dir(out, force=force)
    if plan.note:
        print(f"note: {plan.note}", file=sys.stderr)
    labels = log_labels(logs, inputs)
    names = _report_dir_names(labels)
    options = dict(options or {})
    options.pop("force", None)      # applies to the campaign folder, not to each log's
    worker = worker or run_one
    marker = {"kind": "campaign", "dctval_version": __version__,
              "command": options.get("command"), "logs": [str(log) for log in logs]}
    with plan.stage(marker) as staging:
        if options.get("figures", True):
            from dctval.report.interactive import write_plotly_js

            write_plotly_js(staging)            # once for every report of the campaign
        tasks = [(str(log), str(staging / name), label)
                 for log, name, label in zip(logs, names, labels)]
        results: list[Any] = [None] * len(tasks)
        with Progress(len(tasks), "report", enabled=progress) as bar:

            def finished(i: int, entry: Any) -> None:
                results[i] = entry
                bar.update()
                if on_done is not None:
                    on_done(sum(r is not None for r in results), len(tasks), entry)

            if scheduler:
                _run_dask(scheduler, tasks, options, finished, worker)
            elif (jobs or os.cpu_count() or 1) <= 1 or len(tasks) == 1:
                for i, (log, sub, label) in enumerate(tasks):
                    finished(i, worker(log, sub, options, label))
            else:
                workers = min(jobs or os.cpu_count() or 1, len(tasks))
                _run_pool(workers, tasks, options, finished, worker)
        links = [None if isinstance(r, FailedLog) else f"{name}/report.html"
                 for r, name in zip(results, names)]
        entries = list(zip(results, links))
        write_index(entries, staging / "index.html")
        write_junit(results, staging / "junit.xml")
        write_text(staging / "summary.md", campaign_markdown(entries))
        marker["verdicts"] = [getattr(r, "verdict", "error") for r in results]
    campaign = CampaignResult(results, links, out)
    campaign.wall_time = time.perf_counter() - tic
    return campaign


def _run_pool(workers: int, tasks: list[tuple[str, str, str]], options: dict[str, Any],
              finished: Callable[[int, Any], None], worker: Callable[..., Any]) -> None:
    """Run ``tasks`` on a process pool; a worker process that dies fails only its own log.

    At most ``workers`` logs are in flight, so a pool that breaks (a worker killed, out of
    memory, crashed in native code: ``BrokenProcessPool``) loses at most those. Each of them
    is then run again alone on a fresh pool: the logs that succeed alone were innocent, the
    one that breaks its pool alone fails with "worker process died". The other logs go on on
    a fresh pool as before.
    """
    from concurrent.futures.process import BrokenProcessPool

    from dctval.report.junit import FailedLog

    pending = deque(range(len(tasks)))
    suspects: deque[int] = deque()
    while pending or suspects:
        lost: list[int] = []
        alone = False
        with ProcessPoolExecutor(max_workers=workers) as pool:
            inflight: dict[Any, int] = {}
            while (pending or suspects or inflight) and not lost:
                if suspects:
                    if not inflight:
                        i = suspects.popleft()
                        inflight[pool.submit(worker, *tasks[i][:2], options, tasks[i][2])] = i
                        alone = True
                else:
                    alone = False
                    while pending and len(inflight) < workers:
                        i = pending.popleft()
                        inflight[pool.submit(worker, *tasks[i][:2], options, tasks[i][2])] = i
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = inflight.pop(fut)
                    try:
                        entry = fut.result()
                    except BrokenProcessPool:
                        lost.append(i)
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. a result that won't unpickle
                        entry = FailedLog(tasks[i][0], f"worker failed: "
                                          f"{type(exc).__name__}: {exc}", tasks[i][2])
                    finished(i, entry)
            if lost:
                # every future still in flight on a broken pool is lost with it
                lost.extend(inflight.values())
                for fut in inflight:
                    fut.cancel()
        if not lost:
            continue
        if alone:
            (i,) = lost
            finished(i, FailedLog(tasks[i][0], "worker process died while comparing this log "
                                  "(killed, out of memory or crashed; it died again when run "
                                  "alone); the other logs were compared", tasks[i][2]))
        else:
            suspects.extend(sorted(lost))


def _run_dask(address: str, tasks: list[tuple[str, str, str]], options: dict[str, Any],
              finished: Callable[[int, Any], None], worker: Callable[..., Any]) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InputError(None, "--scheduler needs dask distributed: pip install "
                         "'dctval[dask]'") from None
    with Client(address) as client:
        futures = [client.submit(worker, log, sub, options, label, pure=False)
                   for log, sub, label in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in dask_completed(futures):
            i = index[fut.key]
            finished(i, _outcome(fut, tasks[i][0], tasks[i][2]))


def _outcome(future: Any, log: str, label: str | None = None) -> Any:
    """A finished future's result; a worker that died (killed, out of memory) fails its log.

    :func:`run_one` never raises, so an exception here is the worker process itself lost.
    """
    from dctval.report.junit import FailedLog

    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - one lost worker must not end the batch
        return FailedLog(log, f"worker failed: {type(exc).__name__}: {exc}", label)
