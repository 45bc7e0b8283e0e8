"""The paper's parameter studies: one launch per scenario, KPIs side by side.

========== ======================================= ===============================
study      scenarios (study order)                 paper
========== ======================================= ===============================
roughness  ``flat``, ``road-B``, ``road-C``        Fig. 9 (road classes I, B, C)
adhesion   ``dry-asphalt``, ``gravel``, ``snow``   Fig. 11
slope      ``slope-0``, ``slope-3``, ``slope-8``,  Fig. 12
           ``slope-15``
========== ======================================= ===============================

Each scenario is simulated with :func:`dctval.model.simulate.simulate` (in parallel worker
processes with ``jobs > 1``), its launch found with
:func:`dctval.launch.detect.detect_launches` and rated with
:func:`dctval.launch.kpis.launch_kpis` — the same keys ``dctval diagnose --json`` shows.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from dctval.core.errors import InputError
from dctval.core.progress import Progress
from dctval.validate.study_results import StudyResult, StudyRun

#: Named studies: name → (title, scenario names in study order).
STUDIES: dict[str, tuple[str, tuple[str, ...]]] = {
    "roughness": ("Road roughness: classes I, B, C (paper Fig. 9)",
                  ("flat", "road-B", "road-C")),
    "adhesion": ("Road adhesion: dry asphalt, gravel, compacted snow (paper Fig. 11)",
                 ("dry-asphalt", "gravel", "snow")),
    "slope": ("Road slope: 0, 3, 8, 15 % (paper Fig. 12)",
              ("slope-0", "slope-3", "slope-8", "slope-15")),
}

def study_scenarios(study: str | None, scenarios: Sequence[str] | None = None
                    ) -> tuple[str, str, list[str]]:
    """``(study name, title, scenario names)`` of a named study or a given list.

    Raises
    ------
    InputError
        Unknown study, or neither a study nor scenarios.
    """
    if scenarios:
        return (study or "custom", f"Custom study: {', '.join(scenarios)}", list(scenarios))
    if study is None:
        raise InputError(None, "give a study (" + ", ".join(STUDIES) + ") or --scenario")
    if study not in STUDIES:
        raise InputError(None, f"unknown study {study!r}; known: {', '.join(STUDIES)}")
    title, names = STUDIES[study]
    return study, title, list(names)


def simulate_and_rate(name: str, duration: float, params: Any = None) -> StudyRun:
    """Simulate one scenario and rate its launch (runs in a worker process)."""
    import warnings

    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis
    from dctval.model.scenarios import resolve_scenario
    from dctval.model.simulate import simulate

    scenario = resolve_scenario(name.split("+") if "+" in name else name)
    rec = simulate(scenario, params, duration=duration, progress=False)
    launches = detect_launches(rec)
    if not launches:
        return StudyRun(name, scenario.to_dict(), {}, rec, note="no launch detected")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kpis = launch_kpis(rec, launches[0], warn=False)
    return StudyRun(name, scenario.to_dict(), dict(kpis), rec)


def run_study(study: str | None = None, *, scenarios: Sequence[str] | None = None,
              duration: float = 5.0, jobs: int | None = None, params: Any = None,
              params_source: str = "bundled preset", progress: bool | None = None
              ) -> StudyResult:
    """Run a named study or a list of scenarios.

    Parameters
    ----------
    study
        ``"roughness"``, ``"adhesion"`` or ``"slope"`` (see :data:`STUDIES`).
    scenarios
        Scenario names to run instead (each may combine names with ``+``: ``road-B+wet``).
    duration
        Simulated time of each launch [s].
    jobs
        Worker processes; default ``min(len(scenarios), os.cpu_count())``; 1 runs in-process.
    params
        :class:`~dctval.model.params.VehicleParams` (default: the bundled preset).
    params_source
        Shown in the report.
    progress
        Progress over scenarios on a terminal.
    """
    name, title, names = study_scenarios(study, scenarios)
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(None, f"must be positive, got {duration:g} s", "duration")
    jobs = jobs or min(len(names), os.cpu_count() or 1)
    result = StudyResult(name, title, duration, params_source=params_source)
    with Progress(len(names), label=f"study {name}", enabled=progress) as bar:
        if jobs <= 1 or len(names) == 1:
            for n in names:
                result.runs.append(simulate_and_rate(n, duration, params))
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futures = [pool.submit(simulate_and_rate, n, duration, params) for n in names]
                for future in futures:
                    result.runs.append(future.result())
                    bar.update()
    return result
