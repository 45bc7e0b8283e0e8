"""The campaign ``index.html``: one row per log linking its report."""

from __future__ import annotations

import datetime as _dt
from os import PathLike
from typing import Any

from dctval.report.junit import FailedLog, log_label
from dctval.validate.results import VERDICT_LABELS
from dctval.validate.score import RATED

_RANK = {"skip": 0, "pass": 1, "pass_incomplete": 2, "warn": 3, "fail": 4, "error": 5}


def href(path: str) -> str:
    """A relative link to ``path`` (POSIX, relative to the index), percent-encoded.

    Every segment is encoded with nothing left safe, so no ``:`` survives: a log named
    ``javascript:alert(1);x.blf`` links to ``javascript%3Aalert%281%29%3Bx_blf/…``, a
    relative path, never a URL with a scheme.

    Raises
    ------
    ValueError
        ``path`` is absolute or climbs out of the folder (``..``): a report link is always
        below the index.
    """
    from urllib.parse import quote

    parts = path.split("/")
    if not path or path.startswith("/") or "\\" in path or any(p in ("", ".", "..")
                                                                for p in parts):
        raise ValueError(f"report link must be a relative path below the index: {path!r}")
    return "/".join(quote(part, safe="") for part in parts)


def _row(result: Any, link: str | None) -> dict[str, Any]:
    if isinstance(result, FailedLog):
        return {"name": log_label(result), "link": None, "verdict": "error",
                "verdict_label": "error",
                "scenario": "–", "source": "–", "launches": "–",
                "counts": {"pass": "–", "warn": "–", "fail": "–", "skip": "–"},
                "ratings": [{"text": "–", "grade": ""} for _ in RATED], "error": result.error}
    return {"name": log_label(result), "link": href(link) if link else None,
            "verdict": result.verdict, "verdict_label": result.verdict_label,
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
    worst = max((_RANK[row["verdict"]] for row in rows), default=_RANK["fail"])
    verdict = next(k for k, v in _RANK.items() if v == worst)
    n_error = sum(1 for r, _ in entries if isinstance(r, FailedLog))
    return _environment().get_template("index.html.j2").render(
        rows=rows, verdict=verdict,
        verdict_label=VERDICT_LABELS.get(verdict, verdict),
        rated=[label for label, _ in RATED.values()],
        n_ok=len(rows) - n_error, n_error=n_error,
        version=__version__,
        created=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))


def write_index(entries: list[tuple[Any, str | None]], path: str | PathLike[str]) -> None:
    """Write ``index.html`` (atomically, :mod:`dctval.core.atomic`)."""
    from dctval.core.atomic import write_text

    write_text(path, render_index(entries))
