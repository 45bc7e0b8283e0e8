"""Typed results of a parameter study (:func:`dctval.app.study.run_study`), shared by the
application layer and the study report."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from dctval.core.recording import Recording
from dctval.launch.results import kpi_label, kpi_unit

__all__ = ["TABLE_KPIS", "StudyResult", "StudyRun"]


#: The KPIs of the study table: key → (label, unit), from dctval.launch.results.
TABLE_KPIS: dict[str, tuple[str, str]] = {
    k: (kpi_label(k), kpi_unit(k)) for k in (
        "starting_time", "slip_work", "max_slip_power", "max_jerk_x", "max_jerk_z",
        "max_jerk_z_end", "speed_at_lockup")}


@dataclass
class StudyRun:
    """One scenario of a study.

    Attributes
    ----------
    name
        The scenario name as given (``"road-B"``).
    scenario
        The resolved scenario's fields.
    kpis
        :func:`~dctval.launch.kpis.launch_kpis` of its first launch (SI), empty when no
        launch was detected.
    recording
        The simulated recording.
    note
        Why ``kpis`` is empty, if it is.
    """

    name: str
    scenario: dict[str, Any]
    kpis: dict[str, Any]
    recording: Recording
    note: str = ""


@dataclass
class StudyResult:
    """A finished study.

    Attributes
    ----------
    study
        Name of the study, or ``"custom"`` for a given scenario list.
    title
        One line for the report.
    duration
        Simulated time of each run [s].
    runs
        One per scenario, in study order.
    params_source
        Where the vehicle parameters came from.
    """

    study: str
    title: str
    duration: float
    runs: list[StudyRun] = field(default_factory=list)
    params_source: str = "bundled preset"

    def to_dict(self) -> dict[str, Any]:
        """``study.json``: ``scenarios`` in study order, each ``name`` plus its KPIs."""
        return {
            "study": self.study,
            "title": self.title,
            "duration": self.duration,
            "params": self.params_source,
            "scenarios": [
                {"name": run.name, "scenario": run.scenario, "note": run.note,
                 **{k: _json_value(v) for k, v in run.kpis.items()}}
                for run in self.runs
            ],
        }


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _json_value(value.item())
    return value
