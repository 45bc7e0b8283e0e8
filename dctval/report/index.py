"""The campaign ``index.html``: one row per log linking its report."""

from __future__ import annotations

import datetime as _dt
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.report.junit import FailedLog, log_label
from dctval.validate.score import RATED

_RANK = {"skip": 0, "pass": 1, "warn": 2, "fail": 3, "error": 4}


def _row(result: Any, link: str | None) -> dict[str, Any]:
    if isinstance(result, FailedLog):
        return {"name": log_label(result), "link": None, "verdict": "error",
                "scenario": "–", "source": "–", "launches": "–",
                "counts": {"pass": "–", "warn": "–", "fail": "–", "skip": "–"},
                "ratings": [{"text": "–", "grade": ""} for _ in RATED], "error": result.error}
    return {"name": log_label(result), "link": link, "verdict": result.verdict,
            "scenario": result.scenario.get("name", "?"), "source": result.scenario_source,
            "launches": len(result.launches), "counts": result.verdict_counts(),
            "ratings": [_worst_rating(result, q) for q in RATED],
            "error": "; ".join(result.notes)}


def _worst_rating(result: Any, quantity: str) -> dict[str, str]:
    """The lowest ISO 18571 rating of ``quantity`` over the launches, with its grade."""
    rated = [launch.scores.iso[quantity] for launch in result.launches
             if quantity in launch.scores.iso]
    if not rated:
        return {"text": "–", "grade": ""}
    worst = min(rated, key=lambda r: r.overall)
    return {"text": f"{worst.overall:.3f}", "grade": worst.grade}


def render_index(entries: list[tuple[Any, str | None]]) -> str:
    """HTML of the campaign index; ``entries`` are (CompareResult or FailedLog, link)."""
    from dctval import __version__
    from dctval.report.html import _environment

    rows = [_row(r, link) for r, link in entries]
    worst = max((_RANK[row["verdict"]] for row in rows), default=3)
    verdict = next(k for k, v in _RANK.items() if v == worst)
    n_error = sum(1 for r, _ in entries if isinstance(r, FailedLog))
    return _environment().get_template("index.html.j2").render(
        rows=rows, verdict=verdict, rated=[label for label, _ in RATED.values()],
        n_ok=len(rows) - n_error, n_error=n_error,
        version=__version__,
        created=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))


def write_index(entries: list[tuple[Any, str | None]], path: str | PathLike[str]) -> None:
    """Write ``index.html``."""
    Path(path).write_text(render_index(entries), encoding="utf-8")
