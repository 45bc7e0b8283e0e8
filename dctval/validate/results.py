"""Results of ``compare_log``: one :class:`LaunchComparison` per launch inside a
:class:`CompareResult` per log, with their verdicts and ``to_dict`` for ``report.json``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from dctval.validate.align import AlignedLaunch
from dctval.validate.score import Criterion, LaunchScores

#: Verdict order of the criteria, worst last.
_RANK = {"skip": 0, "pass": 1, "warn": 2, "fail": 3}
#: Verdicts of a whole log, worst last: ``pass_incomplete`` is a log whose criteria all pass
#: but whose data a reader could not read completely (``CompareResult.data_warnings``).
LOG_VERDICTS = ("skip", "pass", "pass_incomplete", "warn", "fail")
#: How each log verdict reads in a summary.
VERDICT_LABELS = {"pass_incomplete": "pass, data incomplete"}


@dataclass
class LaunchComparison:
    """Test vs model for one launch.

    Attributes
    ----------
    index
        Launch number in the log (0-based here; 1-based in ``to_dict`` and every output).
    start, end
        Measured onset and lock-up / cut-off [s, log clock].
    lockup
        Whether the measured launch locked up.
    onset_simulated
        Onset in the simulation's clock [s].
    end_simulated, lockup_simulated
        The simulated launch's lock-up / cut-off [s, simulation clock] and whether it locked
        up (NaN / ``False`` when no launch was detected in the simulation).
    duration
        Span compared after the onset [s].
    aligned
        Both histories on one time base.
    scores
        ISO 18571, metrics, KPIs, spectra and criteria.
    error
        Why this launch could not be compared, else ``None``.
    """

    index: int
    start: float
    end: float
    lockup: bool
    onset_simulated: float = math.nan
    end_simulated: float = math.nan
    lockup_simulated: bool = False
    duration: float = math.nan
    aligned: AlignedLaunch | None = None
    scores: LaunchScores = field(default_factory=LaunchScores)
    error: str | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        """Worst verdict of this launch's criteria (``"fail"`` on an error)."""
        if self.error:
            return "fail"
        ranks = [_RANK[c.verdict] for c in self.scores.criteria]
        worst = max(ranks, default=0)
        return next(k for k, v in _RANK.items() if v == worst) if ranks else "skip"

    def to_dict(self) -> dict[str, Any]:
        """Every number of this launch."""
        s = self.scores
        return {
            "index": self.index + 1, "start": self.start, "end": self.end, "lockup": self.lockup,
            "onset_simulated": self.onset_simulated, "end_simulated": self.end_simulated,
            "lockup_simulated": self.lockup_simulated, "duration": self.duration,
            "verdict": self.verdict, "error": self.error, "timings": self.timings,
            "missing": dict(self.aligned.missing) if self.aligned else {},
            "iso18571": {q: r.to_dict() for q, r in s.iso.items()},
            "sprague_geers": s.sprague_geers, "russell": s.russell,
            "kpi_measured": s.kpi_measured, "kpi_simulated": s.kpi_simulated,
            "spectra_measured": s.spectra_measured, "spectra_simulated": s.spectra_simulated,
            "criteria": [c.to_dict() for c in s.criteria],
        }


@dataclass
class CompareResult:
    """Everything ``dctval compare`` found for one log.

    Attributes
    ----------
    log
        Path of the log.
    log_sha256
        SHA-256 of its bytes.
    dbc
        ``[{"path": …, "sha256": …}]`` of the DBCs used.
    channel_map
        The channel map file, if any.
    scenario
        The scenario's fields (:meth:`dctval.model.scenarios.Scenario.to_dict`).
    scenario_source
        How the scenario was chosen: ``"command line"``, ``"sidecar <file>"`` or
        ``"inferred"``.
    scenario_notes
        What was inferred from what (empty when given).
    scenario_evidence
        The numbers behind an inferred scenario (SI: standstill ``accel_x`` [m/s²],
        ``accel_z_rms`` [m/s²], mean speed [m/s], Gq(n0) [m³] …; empty when given).
    params_source
        The vehicle parameters used: the bundled preset or the user's file.
    params
        The parameters as a nested dict.
    launches
        One :class:`LaunchComparison` per detected launch.
    counts
        Frame counts of the decode.
    provenance
        dctval version, command line, time of the run, Python version, and ``log_start``,
        the time of the log's first sample [s, log clock].
    timings
        Wall time per stage [s]: decode, detect, scenario, simulate, score, figures, write.
    notes
        Anything the reader should know (launches that could not be compared …).
    data_warnings
        What the readers lost or found doubtful in the log
        (:func:`dctval.io.data_warnings.data_warnings`, one line each). Any of them turns a
        passing log into ``pass_incomplete``: the criteria passed on data that is not all
        of the test.
    """

    log: str
    log_sha256: str | None = None
    dbc: list[dict[str, str]] = field(default_factory=list)
    channel_map: str | None = None
    scenario: dict[str, Any] = field(default_factory=dict)
    scenario_source: str = ""
    scenario_notes: list[str] = field(default_factory=list)
    scenario_evidence: dict[str, Any] = field(default_factory=dict)
    params_source: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    launches: list[LaunchComparison] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    data_warnings: list[str] = field(default_factory=list)

    @property
    def criteria(self) -> list[Criterion]:
        """Every criterion of every launch."""
        return [c for launch in self.launches for c in launch.scores.criteria]

    @property
    def criteria_verdict(self) -> str:
        """Worst verdict over all launches; ``"fail"`` when no launch could be compared."""
        if not self.launches:
            return "fail"
        worst = max(_RANK[launch.verdict] for launch in self.launches)
        return next(k for k, v in _RANK.items() if v == worst)

    @property
    def data_complete(self) -> bool:
        """Whether the readers read the whole log without loss or doubt."""
        return not self.data_warnings

    @property
    def verdict(self) -> str:
        """The log's verdict (one of :data:`LOG_VERDICTS`): :attr:`criteria_verdict`, except
        that passing criteria on incomplete data give ``"pass_incomplete"``, never ``"pass"``.
        """
        worst = self.criteria_verdict
        if worst == "pass" and not self.data_complete:
            return "pass_incomplete"
        return worst

    @property
    def verdict_label(self) -> str:
        """The verdict as a summary prints it: ``"pass"``, ``"pass, data incomplete"``,
        ``"warn, data incomplete"`` …"""
        verdict = self.verdict
        if verdict in VERDICT_LABELS:
            return VERDICT_LABELS[verdict]
        return verdict if self.data_complete else f"{verdict}, data incomplete"

    def verdict_counts(self) -> dict[str, int]:
        """How many criteria pass, warn, fail or were skipped; errors count launches."""
        counts = {k: 0 for k in _RANK}
        for c in self.criteria:
            counts[c.verdict] += 1
        counts["error"] = sum(1 for launch in self.launches if launch.error)
        return counts

    def to_dict(self) -> dict[str, Any]:
        """Every number, as written to ``report.json``."""
        return {
            "log": self.log, "log_sha256": self.log_sha256, "dbc": self.dbc,
            "channel_map": self.channel_map, "scenario": self.scenario,
            "scenario_source": self.scenario_source, "scenario_notes": self.scenario_notes,
            "scenario_evidence": self.scenario_evidence,
            "params_source": self.params_source, "params": self.params,
            "verdict": self.verdict, "verdict_label": self.verdict_label,
            "criteria_verdict": self.criteria_verdict, "data_complete": self.data_complete,
            "data_warnings": self.data_warnings, "verdict_counts": self.verdict_counts(),
            "launches": [launch.to_dict() for launch in self.launches],
            "counts": self.counts, "provenance": self.provenance, "timings": self.timings,
            "notes": self.notes,
        }
