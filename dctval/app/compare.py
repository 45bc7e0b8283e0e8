"""``compare_log``: decode a test log, re-simulate each launch under the matching scenario,
score model against test, and write the reports.

Steps (issue 5): decode → detect launches → scenario (``--scenario`` name or file, else a
sidecar ``LOG.scenario.toml``, else inferred, see :mod:`dctval.app.scenario_infer`) →
simulate each launch in replay mode driven by the log's own pedal / engine torque / clutch
torque → align on the onset and resample onto one base (:mod:`dctval.validate.align`) →
score (:mod:`dctval.validate.score`) → write HTML, ``report.json``, ``junit.xml`` and
``summary.md`` (:mod:`dctval.report`). The result classes live in :mod:`dctval.validate.results`.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import math
import sys
import time
from collections.abc import Sequence
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.errors import DctvalError, InputError
from dctval.core.recording import Recording
from dctval.validate.align import align_launch
from dctval.validate.results import CompareResult, LaunchComparison
from dctval.validate.score import score_launch

__all__ = ["CompareResult", "LaunchComparison", "compare_launch", "compare_log",
           "choose_scenario", "sidecar_path", "sha256_file", "params_file_provenance"]

#: Standstill simulated before the measured onset [s]. The replay starts from the static
#: equilibrium, without the idle's vibration on the mounts; this is long enough for that
#: start-up transient to die out (mount modes ≈ 10 Hz at ζ ≈ 0.12 decay with ≈ 0.13 s; after
#: 0.6 s ≈ 1 % is left). Clipped to the start of the log.
PRE = 0.6
#: Time compared after lock-up [s] (the paper's "upon completion of starting" window).
POST = 0.5
#: Time simulated beyond the compared span [s]: room for a model that locks up later.
SIM_EXTRA = 1.5
def sha256_file(path: str | PathLike[str]) -> str:
    """SHA-256 hex digest of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def params_file_provenance(path: Path) -> dict[str, Any]:
    """Path, SHA-256 and the leading comment lines of a ``--params`` file (``dctval calibrate``
    and ``dctval vehicle`` write where the values came from there)."""
    comments = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        if not line.startswith("#"):
            break
        comments.append(line[1:].strip())
    return {"path": str(path), "sha256": sha256_file(path), "comments": comments}


def sidecar_path(log_path: Path) -> Path | None:
    """``run1.scenario.toml`` (or ``run1.blf.scenario.toml``) next to ``run1.blf``, if any."""
    name = log_path.name
    stem = name[: -len(".gz")] if name.endswith(".gz") else name
    candidates = [log_path.with_name(Path(stem).stem + ".scenario.toml"),
                  log_path.with_name(name + ".scenario.toml")]
    return next((c for c in candidates if c.is_file()), None)


def choose_scenario(rec: Recording, launches: list, log_path: Path,
                    scenario: Any = None, seed: int = 0, params: Any = None,
                    evidence: dict[str, Any] | None = None) -> tuple[Any, str, list[str]]:
    """The scenario, how it was chosen, and what was inferred.

    ``scenario`` may be a :class:`~dctval.model.scenarios.Scenario`, a name (or names joined
    by ``,``/``+``), a TOML file, ``"auto"`` or ``None`` (sidecar, else auto). When the
    scenario is inferred, the numbers behind it (SI) are added to ``evidence`` if given.
    """
    from dctval.model.scenarios import Scenario, load_scenario, resolve_scenario

    if isinstance(scenario, Scenario):
        return scenario, "given", []
    if isinstance(scenario, (str, PathLike)) and str(scenario) != "auto":
        text = str(scenario)
        if text.endswith(".toml") or Path(text).is_file():
            return _named(load_scenario(text), Path(text)), f"file {text}", []
        names = [n for part in text.split(",") for n in part.split("+") if n.strip()]
        return resolve_scenario([n.strip() for n in names], seed=seed), "command line", []
    if isinstance(scenario, Sequence) and not isinstance(scenario, str):
        return resolve_scenario(list(scenario), seed=seed), "command line", []
    if scenario is None:
        side = sidecar_path(log_path)
        if side is not None:
            return _named(load_scenario(side), side), f"sidecar {side.name}", []
    from dctval.app.scenario_infer import infer_scenario

    inferred = infer_scenario(rec, launches, params=params)
    base = resolve_scenario(inferred.names, seed=seed)
    chosen = dataclasses.replace(base, grade=inferred.grade,
                                 name=base.name + (f"+slope-{100 * inferred.grade:g}"
                                                   if inferred.grade else ""),
                                 description="inferred from the log")
    if evidence is not None:
        evidence.update(_plain(inferred.evidence))
    return chosen, "inferred", inferred.notes


def _named(scenario: Any, path: Path) -> Any:
    """A scenario file's scenario, named after the scenarios it combines.

    ``load_scenario`` names a file without a ``name`` key after the file
    (``run1.scenario``); the report reads better with what it is (``road-B+wet``).
    """
    import tomllib

    if scenario.name != path.stem:
        return scenario
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return scenario
    names = data.get("scenario", data).get("names", [])
    names = [names] if isinstance(names, str) else names
    if names and all(isinstance(n, str) for n in names):
        return dataclasses.replace(scenario, name="+".join(names))
    return scenario


def _params(params: Any) -> tuple[Any, str]:
    from dctval.model.params_toml import load_params

    if params is None:
        return load_params(None), "bundled preset compact_dct.toml"
    if isinstance(params, (str, PathLike)):
        return load_params(params), str(params)
    return params, "given"


def _params_dict(params: Any) -> dict[str, Any]:
    if dataclasses.is_dataclass(params):
        return _plain(dataclasses.asdict(params))
    return {}


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if hasattr(x, "tolist"):
        return x.tolist()
    return x


def compare_launch(rec: Recording, launch: Any, scenario: Any, params: Any,
                   tolerances: dict, *, rate: float = 500.0, pre: float = PRE,
                   post: float = POST, config: Any = None) -> LaunchComparison:
    """Simulate one measured launch in replay mode and score it.

    Parameters
    ----------
    rec
        The decoded log.
    launch
        A :class:`~dctval.launch.detect.Launch` of ``rec``.
    scenario, params
        Model scenario and parameters.
    tolerances
        :func:`~dctval.validate.tolerances.load_tolerances`.
    rate
        Rate of the comparison grid [Hz].
    pre, post
        Standstill simulated before the onset and span kept after lock-up [s].
    """
    from dctval.launch.detect import Launch, detect_launches
    from dctval.launch.kpis import launch_kpis
    from dctval.model.control import replay_inputs_from_recording
    from dctval.model.simulate import simulate

    out = LaunchComparison(launch.index, float(launch.start), float(launch.end),
                           bool(launch.lockup))
    t_end_log = max(float(s.t[-1]) for s in rec if len(s))
    t_start_log = min(float(s.t[0]) for s in rec if len(s))
    t0 = max(launch.start - pre, t_start_log)
    pre = launch.start - t0
    t1 = min(launch.end + post, t_end_log)
    # simulated further than compared, so that a model locking up later than the car still
    # has a lock-up (and a starting time) to compare
    t1_sim = min(launch.end + post + SIM_EXTRA, t_end_log)
    tic = time.perf_counter()
    inputs = replay_inputs_from_recording(rec, t0, t1_sim,
                                          brake_release=params.driver.brake_release)
    sim = simulate(scenario, params, duration=t1_sim - t0, seed=scenario.seed, inputs=inputs,
                   progress=False)
    out.timings["simulate"] = time.perf_counter() - tic
    tic = time.perf_counter()
    sim_launches = detect_launches(sim, config)
    if sim_launches:
        sim_launch = sim_launches[0]
        onset_sim = sim_launch.start
        if not sim_launch.lockup:
            # no lock-up within the extra span: judge the model over the car's launch time,
            # not up to wherever detection gave up
            sim_launch = dataclasses.replace(
                sim_launch, end=min(onset_sim + launch.duration, sim_launch.end))
    else:
        onset_sim = pre
        sim_launch = Launch(start=onset_sim, end=min(onset_sim + launch.duration,
                                                     t1_sim - t0), lockup=False, index=0)
    duration = min(t1 - launch.start, (t1_sim - t0) - onset_sim)
    out.onset_simulated = float(onset_sim)
    out.end_simulated = float(sim_launch.end) if sim_launches else math.nan
    out.lockup_simulated = bool(sim_launch.lockup) if sim_launches else False
    out.duration = float(duration)
    out.aligned = align_launch(rec, sim, launch.start, onset_sim, duration, rate=rate)
    kpi_m = launch_kpis(rec, launch, config, warn=False)
    # the model's jerk over the band (and from the kind of signal) the log's jerk has
    kpi_s = launch_kpis(sim, sim_launch, config, warn=False,
                        jerk_bands={"x": kpi_m.jerk_band_x, "z": kpi_m.jerk_band_z},
                        jerk_source=kpi_m.jerk_source)
    out.scores = score_launch(launch.index, out.aligned, kpi_m, kpi_s, tolerances)
    out.timings["score"] = time.perf_counter() - tic
    return out


def compare_log(log_path: str | PathLike[str], *, dbc: Any = None, channel_map: Any = None,
                scenario: Any = None, params: Any = None, tolerances: Any = None,
                output: str | PathLike[str] | None = None, rate: float = 500.0,
                command: str | None = None, figures: bool = True,
                progress: bool | None = None, force: bool = False,
                label: str | None = None, plotly_src: str | None = None,
                out_dir: str | PathLike[str] | None = None) -> CompareResult:
    """Compare a test log with the model, launch by launch; write the reports if asked.

    Parameters
    ----------
    log_path
        The log (any format :func:`dctval.io.readers.read_frames` reads).
    dbc
        DBC path(s); default the bundled test-rig DBC.
    channel_map
        TOML channel map; default the map bundled with the rig DBC.
    scenario
        ``None`` (sidecar ``LOG.scenario.toml``, else inferred), ``"auto"``, a scenario
        name, a TOML file or a :class:`~dctval.model.scenarios.Scenario`.
    params
        ``None`` (bundled preset), a TOML file or a ``VehicleParams``.
    tolerances
        ``None`` (bundled defaults), a TOML file, or a dict from ``load_tolerances``.
    output
        Folder for ``report.html``, ``report.json``, ``junit.xml`` and ``summary.md``;
        ``None`` (default) writes nothing and only returns the result.
    rate
        Rate of the comparison grid [Hz].
    command
        The command line, for the provenance (default ``sys.argv``).
    figures
        Draw the figures of the HTML report.
    progress
        Progress bar on a terminal.
    force
        Replace an earlier run's outputs in ``output``. Without it an earlier run is an
        ``InputError`` (raised before any work), except in the default ``reports/`` where
        it is replaced with a note on stderr; a folder holding other files is always
        refused (:func:`dctval.core.atomic.plan_output_dir`). The outputs are switched in
        as one set (:func:`dctval.report.write_outputs`).
    label
        The log's name in the reports (a campaign passes its path relative to the inputs,
        so that ``dayA/run1.blf`` and ``dayB/run1.blf`` are told apart); default the file
        name.
    plotly_src
        Link this plotly.js from the HTML instead of inlining it (a campaign's
        ``../plotly.min.js``).
    out_dir
        Old name of ``output``.
    """
    from dctval import __version__
    from dctval.app.long_log import load_log, long_log_note
    from dctval.core.progress import Progress
    from dctval.io.data_warnings import data_warnings
    from dctval.launch.config import DEFAULT_CONFIG
    from dctval.launch.detect import detect_launches
    from dctval.validate.tolerances import load_tolerances

    log_path = Path(log_path)
    if not log_path.is_file():
        raise InputError(log_path, "log file not found")
    output = output if output is not None else out_dir
    if output is not None:
        from dctval.core.atomic import plan_output_dir

        # a folder that must not be replaced fails before any decoding
        plan = plan_output_dir(output, force=force)
        if plan.note:
            print(f"note: {plan.note}", file=sys.stderr)
    # bad tolerance files and unknown scenario names fail before any decoding
    tol = tolerances if isinstance(tolerances, dict) else load_tolerances(tolerances)
    if scenario is not None and str(scenario) != "auto":
        scenario, given_source, _ = choose_scenario(Recording(), [], log_path, scenario)
    else:
        given_source = None
    timings: dict[str, float] = {}
    tic = time.perf_counter()
    dbc_paths = _dbc_list(dbc)
    rec = load_log(log_path, dbc_paths, channel_map, progress=progress)  # whole when short
    timings["decode"] = time.perf_counter() - tic

    result = CompareResult(log=str(log_path), log_sha256=rec.metadata.sha256
                           or sha256_file(log_path))
    result.dbc = [{"path": str(p), "sha256": sha256_file(p)} for p in _used_dbcs(dbc_paths)]
    result.channel_map = str(channel_map) if channel_map else _default_map(dbc_paths)
    result.counts = {k: int(v) for k, v in rec.metadata.counts.items()}
    result.data_warnings = data_warnings(rec)
    result.notes.extend(f"data lost or doubtful: {line}" for line in result.data_warnings)
    if (note := long_log_note(rec)) is not None:
        result.notes.append(note)
    result.provenance = {
        "dctval_version": __version__,
        "command": command if command is not None else " ".join(sys.argv),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "python": sys.version.split()[0],
        "log_start": min((float(s.t[0]) for s in rec if len(s)), default=0.0),
        "label": label or log_path.name,
        "test": sidecar_test_table(log_path),
    }
    tic = time.perf_counter()
    launches = detect_launches(rec)
    timings["detect"] = time.perf_counter() - tic
    tic = time.perf_counter()
    vehicle, result.params_source = _params(params)
    if isinstance(params, (str, PathLike)):
        result.provenance["params_file"] = params_file_provenance(Path(params))
    chosen, source, notes = choose_scenario(rec, launches, log_path, scenario, params=vehicle,
                                            evidence=result.scenario_evidence)
    if given_source is not None:
        source = given_source
    result.params = _params_dict(vehicle)
    result.scenario = chosen.to_dict()
    result.scenario_source = source
    result.scenario_notes = list(notes)
    timings["scenario"] = time.perf_counter() - tic
    if not launches:
        from dctval.io.data_warnings import missing_quantities

        missing = missing_quantities(rec)
        why = (f" (mapped quantities with no samples: {', '.join(missing)})" if missing
               else "" if rec.channel_map.entries else " (no channel map: no quantities)")
        result.notes.append(f"no launch detected in the log{why}: nothing to compare")
    timings["simulate"] = 0.0
    timings["score"] = 0.0
    with Progress(len(launches), "compare", enabled=progress) as bar:
        for launch in launches:
            try:
                comparison = compare_launch(rec, launch, chosen, vehicle, tol, rate=rate)
            except DctvalError as exc:
                # only a problem dctval reports in words becomes a per-launch note; any other
                # exception (numpy, a logic error) is a bug and ends the command (exit 3)
                comparison = LaunchComparison(launch.index, float(launch.start),
                                              float(launch.end), bool(launch.lockup),
                                              error=str(exc))
                result.notes.append(f"launch {launch.index + 1}: {exc}")
            band = comparison.scores.kpi_measured.get("jerk_band_x", math.nan)
            if band < 0.9 * DEFAULT_CONFIG.jerk_cutoff:
                result.notes.append(
                    f"launch {launch.index + 1}: the log's longitudinal jerk holds only "
                    f"0-{band:.3g} Hz (its source's rate and resolution); the model's jerk KPIs "
                    "are computed over the same band")
            for stage in ("simulate", "score"):
                timings[stage] += comparison.timings.get(stage, 0.0)
            result.launches.append(comparison)
            bar.update()
    result.timings = timings
    output = output if output is not None else out_dir
    if output is not None:
        from dctval.report import write_outputs

        write_outputs(result, output, figures=figures, force=True, plotly_src=plotly_src,
                      title=result.provenance["label"])
    return result


def sidecar_test_table(log_path: Path) -> dict[str, Any]:
    """The ``[test]`` table of the log's sidecar (test and vehicle identifiers: driver,
    vehicle, VIN, test id …), shown at the top of the report; empty when there is none."""
    import tomllib

    side = sidecar_path(log_path)
    if side is None:
        return {}
    try:
        data = tomllib.loads(side.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return {}                      # load_scenario reports a broken sidecar with its line
    table = data.get("test", {})
    return {str(k): v for k, v in table.items()} if isinstance(table, dict) else {}


def _dbc_list(dbc: Any) -> list[Path] | None:
    if dbc is None:
        return None
    if isinstance(dbc, (str, PathLike)):
        return [Path(dbc)]
    return [Path(p) for p in dbc]


def _used_dbcs(dbc_paths: list[Path] | None) -> list[Path]:
    if dbc_paths:
        return dbc_paths
    from dctval.core.resources import default_dbc

    return [default_dbc()]


def _default_map(dbc_paths: list[Path] | None) -> str | None:
    if dbc_paths:
        return None
    from dctval.core.resources import default_channel_map

    return str(default_channel_map())
