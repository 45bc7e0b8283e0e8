"""``calibrate``: fit the model's parameters to a car's test logs, with uncertainty.

Steps (issue 14): decode every log and detect its launches (as ``dctval compare``) → choose
each log's scenario (``--scenario``, sidecar, inferred: :func:`dctval.app.compare.choose_scenario`)
→ one replay case per launch (:mod:`dctval.app.calibrate_problem`) → bounded least squares on
one scale factor per ``--free`` pattern (:mod:`dctval.app.calibrate_fit`) → standard errors,
correlations and the factors the data cannot identify → ISO/TS 18571 ratings before and after
per signal, for the fitted launches and the held-out ones (``--holdout``: scored, not fitted)
→ ``fitted.toml`` (usable with ``--params``), ``calibration.json`` and ``calibration.html``
next to it, all written atomically.
"""

from __future__ import annotations

import datetime as _dt
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.app.calibrate_fit import Evaluator, FitOutcome, Uncertainty, fit, uncertainty
from dctval.app.calibrate_problem import (
    CalibrationProblem,
    FreeParameter,
    LaunchCase,
    get_path,
    make_case,
    parse_free,
    resolve_free,
)
from dctval.core.errors import InputError

__all__ = ["CalibrationResult", "calibrate", "load_cases", "parse_free"]


@dataclass
class CalibrationResult:
    """Everything a calibration found.

    Attributes
    ----------
    free
        The free parameters with the paths each scales.
    fit
        The optimiser's outcome (factors, cost, history …).
    uncertainty
        Standard errors, correlations, sensitivities, unidentifiable factors.
    values
        Parameter path → ``{"initial": …, "fitted": …}`` in SI (lists for tuples).
    logs
        Per log: ``path``, ``sha256``, ``role`` (``fit``/``holdout``), ``scenario``,
        ``scenario_source``, ``launches``.
    ratings
        Per launch: ``case``, ``role``, ``before`` / ``after`` = quantity → ISO/TS 18571
        rating R [1] and grade.
    overlays
        Per launch: ``case``, ``role``, ``t`` [s after onset], ``measured``, ``before``,
        ``after`` (quantity → SI values); for the HTML, not the JSON.
    warnings
        Unidentifiable factors, factors at a bound, failed launches.
    provenance
        dctval version, command, time, base parameters and their SHA-256.
    timings
        Wall time per stage [s] and simulation counts.
    outputs
        Paths written.
    """

    free: list[FreeParameter]
    fit: FitOutcome
    uncertainty: Uncertainty
    values: dict[str, dict[str, Any]] = field(default_factory=dict)
    logs: list[dict[str, Any]] = field(default_factory=list)
    ratings: list[dict[str, Any]] = field(default_factory=list)
    overlays: list[dict[str, Any]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    provenance: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    outputs: dict[str, str] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        """The free parameters' patterns."""
        return [fp.pattern for fp in self.free]

    def factors(self) -> dict[str, dict[str, float]]:
        """Pattern → ``factor``, ``std_error``, bounds and ``sensitivity`` [1]."""
        u = self.uncertainty
        return {fp.pattern: {"factor": float(self.fit.factors[j]),
                             "std_error": float(u.std_errors[j]),
                             "lower": fp.lower, "upper": fp.upper,
                             "sensitivity": float(u.sensitivity[j]),
                             "paths": list(fp.paths)}
                for j, fp in enumerate(self.free)}

    def mean_rating(self, role: str, when: str) -> float:
        """Mean ISO/TS 18571 rating over the launches of ``role`` and their signals [1]."""
        values = [v["R"] for r in self.ratings if r["role"] == role
                  for v in r[when].values() if v["R"] is not None]
        return float(np.mean(values)) if values else math.nan

    def to_dict(self) -> dict[str, Any]:
        """The content of ``calibration.json`` (SI, factors [1])."""
        u = self.uncertainty
        return {
            "factors": self.factors(),
            "correlation": {"names": self.names, "matrix": u.correlation.tolist()},
            "unidentifiable": dict(u.unidentifiable),
            "residual_variance": u.residual_variance,
            "correlation_time": u.correlation_time,
            "dof": u.dof,
            "objective": {"initial": self.fit.cost_initial, "final": self.fit.cost,
                          "history": self.fit.history},
            "iterations": self.fit.iterations, "evaluations": self.fit.evaluations,
            "status": self.fit.status, "message": self.fit.message,
            "values": self.values, "logs": self.logs, "ratings": self.ratings,
            "warnings": self.warnings, "provenance": self.provenance,
            "timings": self.timings, "outputs": self.outputs,
        }


def _load(log: str | PathLike[str], dbc: Any, channel_map: Any) -> Any:
    from dctval.io.decode import load_recording

    path = Path(log)
    if not path.is_file():
        raise InputError(path, "log file not found")
    dbc_paths = None if dbc is None else ([Path(dbc)] if isinstance(dbc, (str, PathLike))
                                          else [Path(p) for p in dbc])
    return load_recording(path, dbc_paths, channel_map, progress=False)


def load_cases(logs: Sequence[str | PathLike[str]], base: Any, *, scenario: Any = None,
               dbc: Any = None, channel_map: Any = None, role: str = "fit"
               ) -> tuple[list[LaunchCase], list[dict[str, Any]]]:
    """Decode ``logs``, detect their launches and choose their scenarios.

    Returns the replay cases and one summary per log (path, SHA-256, scenario, launches).

    Raises
    ------
    InputError
        A log is missing or unreadable, or has no launch.
    """
    from dctval.app.compare import choose_scenario, sha256_file
    from dctval.io.data_warnings import data_warnings
    from dctval.launch.detect import detect_launches

    cases, summaries = [], []
    for log in logs:
        path = Path(log)
        rec = _load(path, dbc, channel_map)
        launches = detect_launches(rec)
        if not launches:
            raise InputError(path, "no launch detected in the log: nothing to calibrate on")
        chosen, source, _ = choose_scenario(rec, launches, path, scenario, params=base)
        summaries.append({"path": str(path), "sha256": rec.metadata.sha256 or sha256_file(path),
                          "role": role, "scenario": chosen.name, "scenario_source": source,
                          "launches": len(launches), "data_warnings": list(data_warnings(rec)),
                          "counts": {k: int(v) for k, v in rec.metadata.counts.items()}})
        for launch in launches:
            cases.append(make_case(f"{path.name} #{launch.index + 1}", str(path), rec, launch,
                                   chosen))
    return cases, summaries


def _ratings(problem: CalibrationProblem, case: LaunchCase, before: Any, after: Any,
             role: str) -> tuple[dict[str, Any], dict[str, Any]]:
    from dctval.validate.iso18571 import iso18571
    from dctval.validate.score import RATED

    rating: dict[str, Any] = {"case": case.label, "role": role, "before": {}, "after": {}}
    overlay: dict[str, Any] = {"case": case.label, "role": role, "t": after.t,
                               "measured": {}, "before": {}, "after": {}}
    for when, aligned in (("before", before), ("after", after)):
        for q in RATED:
            if q in aligned.measured and q in aligned.simulated:
                r = iso18571(aligned.measured[q], aligned.simulated[q], aligned.dt)
                rating[when][q] = {"R": r.overall, "grade": r.grade}
        for q in problem.weights:
            if q in aligned.simulated:
                overlay[when][q] = aligned.simulated[q]
                overlay["measured"][q] = aligned.measured[q]
    return rating, overlay


def _values(base: Any, fitted: Any, free: list[FreeParameter]) -> dict[str, dict[str, Any]]:
    def plain(v: Any) -> Any:
        return [plain(x) for x in v] if isinstance(v, tuple) else float(v)

    return {p: {"initial": plain(get_path(base, p)), "fitted": plain(get_path(fitted, p)),
                "pattern": fp.pattern} for fp in free for p in fp.paths}


def calibrate(logs: Sequence[str | PathLike[str]], free: Sequence[str | FreeParameter], *,
              output: str | PathLike[str] = "fitted.toml", params: Any = None,
              scenario: Any = None, holdout: Sequence[str | PathLike[str]] = (),
              dbc: Any = None, channel_map: Any = None, jobs: int | None = 1,
              scheduler: str | None = None, max_iterations: int = 20,
              step: float | None = None, spectral: bool = False, weights: dict | None = None,
              html: bool = True, command: str | None = None,
              progress: bool | None = None) -> CalibrationResult:
    """Fit one scale factor per free parameter to the launches of ``logs``.

    Parameters
    ----------
    logs
        Test logs fitted together (every launch of each).
    free
        ``--free`` texts (``mounts.stiffness``, ``clutch.mu_*=0.8:1.2``) or
        :class:`FreeParameter`.
    output
        The fitted params file; ``calibration.json`` and ``calibration.html`` go next to it.
    params
        Starting parameters: ``None`` (bundled preset), a TOML file or ``VehicleParams``.
    scenario
        As ``dctval compare --scenario`` (``None``: sidecar, else inferred), for every log.
    holdout
        Logs scored before and after, not fitted.
    dbc, channel_map
        As ``dctval compare``.
    jobs, scheduler
        Parallel simulations of one Jacobian: worker processes, or a Dask scheduler address.
    max_iterations
        Budget of the fit (at most 2× this many trial evaluations).
    step
        Integrator step [s] (default: the parameters' ``numerics.step``).
    spectral
        Add the mount peak frequency of the longitudinal jerk to the residuals.
    weights
        Quantity → weight [1], overriding :data:`~dctval.app.calibrate_problem.WEIGHTS`.
    html
        Write ``calibration.html``.
    command
        The command line, for the provenance.
    progress
        Progress line on a terminal (iteration, objective, factors).

    Raises
    ------
    InputError
        Bad ``--free``, missing logs, logs without launches, bad parameter files.
    """
    from dctval import __version__
    from dctval.app.compare import _params, sha256_file
    from dctval.app.params_writer import write_text_atomic
    from dctval.core.progress import Progress
    from dctval.report.calibration import write_calibration_html
    from dctval.report.json_report import write_json

    timings: dict[str, float] = {}
    tic = time.perf_counter()
    base, base_source = _params(params)
    free_params = resolve_free(base, [f if isinstance(f, FreeParameter) else parse_free(f)
                                      for f in free])
    if not free_params:
        raise InputError(None, "nothing to fit: give at least one --free PARAM")
    output = Path(output)
    cases, log_summaries = load_cases(logs, base, scenario=scenario, dbc=dbc,
                                      channel_map=channel_map)
    hold_cases, hold_summaries = load_cases(holdout, base, scenario=scenario, dbc=dbc,
                                            channel_map=channel_map, role="holdout")
    timings["decode"] = time.perf_counter() - tic
    problem = CalibrationProblem(base, free_params, cases, step=step, spectral=spectral)
    if weights:
        problem.weights.update(weights)
    tic = time.perf_counter()
    problem.prepare()
    timings["prepare"] = time.perf_counter() - tic
    lower = np.array([fp.lower for fp in free_params])
    upper = np.array([fp.upper for fp in free_params])
    names = [fp.pattern for fp in free_params]
    total = max_iterations * (len(names) + 1) + 2
    with Progress(total, "calibrate", enabled=progress) as bar, \
            Evaluator(problem, jobs=jobs, scheduler=scheduler) as evaluator:
        def show(entry: dict[str, Any]) -> None:
            label = (f"calibrate it {entry['iteration']} objective {entry['cost']:.4g} "
                     + " ".join(f"{n}×{k:.3f}" for n, k in zip(names, entry["factors"])))
            bar.label = label.ljust(len(bar.label))     # a shorter line overwrites a longer
            bar.update()

        outcome = fit(evaluator, lower, upper, max_iterations=max_iterations,
                      on_evaluation=show)
        timings["fit"] = outcome.wall_time
        timings["simulations"] = float(evaluator.simulations)
        timings["simulation_time"] = evaluator.sim_time
    unc = uncertainty(outcome.jacobian, outcome.residuals, names, problem.segments())
    fitted = problem.params_at(outcome.factors)
    result = CalibrationResult(free_params, outcome, unc, values=_values(base, fitted, free_params),
                               logs=log_summaries + hold_summaries)
    for name, reason in unc.unidentifiable.items():
        result.warnings.append(f"WARNING: {name} is not identifiable from these logs: {reason}; "
                               "its fitted value means little (fix it, or add a test that "
                               "excites it)")
    for j, fp in enumerate(free_params):
        k = outcome.factors[j]
        if min(k - fp.lower, fp.upper - k) < 1e-3 * k:
            result.warnings.append(f"{fp.pattern}: the factor ×{k:.3f} stopped at its bound "
                                   f"{fp.lower:g}:{fp.upper:g}; widen it with "
                                   f"--free {fp.pattern}=LO:HI")
    tic = time.perf_counter()
    for role, group in (("fit", cases), ("holdout", hold_cases)):
        for case in group:
            before = problem.simulate_case(case, base)
            after = problem.simulate_case(case, fitted)
            rating, overlay = _ratings(problem, case, before, after, role)
            result.ratings.append(rating)
            result.overlays.append(overlay)
    timings["score"] = time.perf_counter() - tic
    result.timings = timings
    result.provenance = {
        "dctval_version": __version__,
        "command": command if command is not None else " ".join(sys.argv),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "base_params": base_source, "base_params_sha256": base.sha256,
        "base_params_files": list(base.source),
        "step": step if step is not None else base.numerics.step,
    }
    text = fitted_toml_text(result, fitted, base)
    result.outputs["params"] = str(write_text_atomic(output, text))
    result.provenance["fitted_sha256"] = sha256_file(output)
    json_path = output.with_name("calibration.json")
    result.outputs["json"] = str(json_path)
    if html:
        html_path = output.with_name("calibration.html")
        result.outputs["html"] = str(html_path)
        write_calibration_html(result, html_path)

    write_json(result.to_dict(), json_path)
    return result


def fitted_toml_text(result: CalibrationResult, fitted: Any, base: Any) -> str:
    """The fitted params file: every key that differs from the bundled preset (so the file
    alone, with ``--params``, reproduces the fitted vehicle), the fitted keys commented with
    ``factor ± standard error``."""
    from dctval.app.params_writer import params_toml_text
    from dctval.model.params_toml import load_params

    comments = {}
    for j, fp in enumerate(result.free):
        k, se = result.fit.factors[j], result.uncertainty.std_errors[j]
        flag = " NOT IDENTIFIABLE" if fp.pattern in result.uncertainty.unidentifiable else ""
        for path in fp.paths:
            comments[path] = (f"fitted: ×{k:.4f} ± {se:.2g} of {_short(get_path(base, path))} "
                              f"(--free {fp.pattern}){flag}")
    p = result.provenance
    header = [
        f"dctval calibrate: fitted vehicle parameters (dctval {p['dctval_version']}, "
        f"{p['created']})",
        f"command: {p['command']}",
        f"base parameters: {p['base_params']} (sha256 {p['base_params_sha256']})",
    ]
    for log in result.logs:
        header.append(f"{log['role']} log: {log['path']} (sha256 {log['sha256']}), scenario "
                      f"{log['scenario']} ({log['scenario_source']}), {log['launches']} "
                      "launch(es)")
    header.append(f"objective ½Σr²: {result.fit.cost_initial:.6g} → {result.fit.cost:.6g} in "
                  f"{result.fit.iterations} iterations ({result.fit.message})")
    for kind in ("fit", "holdout"):
        before, after = result.mean_rating(kind, "before"), result.mean_rating(kind, "after")
        if math.isfinite(before):
            header.append(f"mean ISO/TS 18571 rating, {kind} launches: {before:.3f} → "
                          f"{after:.3f}")
    header += [w for w in result.warnings]
    header.append("Only keys that differ from the bundled preset are listed; use with "
                  "--params.")
    return params_toml_text(fitted, header=header, comments=comments,
                            reference=load_params(None))


def _short(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_short(v) for v in value) + "]"
    return f"{float(value):.6g}"
