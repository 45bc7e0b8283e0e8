"""``summary.md``: a short Markdown summary for CI job summaries (GitHub
``$GITHUB_STEP_SUMMARY``, GitLab merge-request notes)."""

from __future__ import annotations

from typing import Any

from dctval.core.numbers import format_number
from dctval.report.index import href
from dctval.report.junit import FailedLog, log_label
from dctval.validate.score import format_value

_ICON = {"pass": "✅ pass", "pass_incomplete": "⚠️ pass, data incomplete", "warn": "⚠️ warn",
         "fail": "❌ fail", "skip": "➖ skip"}


def _verdict(result: Any) -> str:
    """The log's verdict with its icon, saying when the data was incomplete."""
    if result.verdict == "pass_incomplete" or result.data_complete:
        return _ICON[result.verdict]
    return f"{_ICON[result.verdict]}, data incomplete"


#: Characters with a meaning in (GitHub / GitLab) Markdown inline text, backslash-escaped.
#: (``(`` ``)`` ``!`` make links and images only after ``]`` / before ``[``, both escaped.)
_MD_SPECIAL = set("\\`*[]|~")
#: HTML characters, written as entities (Markdown passes raw HTML through).
_HTML = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;"}


def md_text(text: str) -> str:
    """``text`` (a file name, an error message) as literal Markdown text on one line.

    Raw HTML (``<svg onload=…>``) becomes entities, Markdown syntax is backslash-escaped
    (``_`` only where it could start or end emphasis: ``launch_road_b`` stays as it is) and
    line breaks become spaces, so a hostile file name shows as itself and does nothing.
    """
    text = str(text)
    out = []
    for k, ch in enumerate(text):
        if ch in _HTML:
            out.append(_HTML[ch])
        elif ch in _MD_SPECIAL:
            out.append("\\" + ch)
        elif ch == "_" and not (0 < k < len(text) - 1 and text[k - 1].isalnum()
                                and text[k + 1].isalnum()):
            out.append("\\_")
        elif ch in "\r\n":
            out.append(" ")
        else:
            out.append(ch)
    return "".join(out)


def _title(name: str, link: str | None) -> str:
    """The log's name, linked (percent-encoded relative link) when it has a report."""
    return f"[{md_text(name)}]({href(link)})" if link else md_text(name)


def _f(x: Any, digits: int = 3) -> str:
    return format_number(x, digits)


def result_markdown(result: Any, link: str | None = None, level: int = 2,
                    images: dict[int, str] | None = None) -> str:
    """Markdown for one comparison: verdict, ISO 18571 ratings, non-passing criteria.

    ``images`` maps launch index → a static PNG of that launch to show (relative link).
    """
    h = "#" * level
    title = _title(log_label(result), link)
    if isinstance(result, FailedLog):
        return f"{h} {title}: ❌ error\n\n{md_text(result.error)}\n"
    lines = [f"{h} {title}: {_verdict(result)}", "",
             f"Scenario **{md_text(result.scenario.get('name', '?'))}** "
             f"({md_text(result.scenario_source)}); {len(result.launches)} launch(es).", ""]
    for note in result.scenario_notes:
        lines.append(f"- {md_text(note)}")
    if result.scenario_notes:
        lines.append("")
    for launch in result.launches:
        lines.append(f"**Launch {launch.index + 1}** ({_ICON[launch.verdict]})")
        lines.append("")
        if images and launch.index in images:
            lines += [f"![launch {launch.index + 1}]({images[launch.index]})", ""]
        if launch.error:
            lines.append(f"error: {md_text(launch.error)}")
            lines.append("")
            continue
        lines.append("| signal | R | grade | Z | E_P | E_M | E_S |")
        lines.append("| --- | ---: | --- | ---: | ---: | ---: | ---: |")
        limits = {c.key.partition(".")[2]: c.pass_limit for c in launch.scores.criteria
                  if c.key.startswith("iso18571.")}
        for q, r in launch.scores.iso.items():
            rating = format_value(r.overall, "", limits.get(q)) if q in limits else (
                f"{r.overall:.3f}")
            lines.append(f"| {q} | {rating} | {r.grade} | {r.corridor:.3f} | "
                         f"{r.phase:.3f} | {r.magnitude:.3f} | {r.slope:.3f} |")
        lines.append("")
        bad = [c for c in launch.scores.criteria if c.verdict in ("fail", "warn")]
        for c in bad:
            lines.append(f"- {_ICON[c.verdict]} `{c.key}`: {c.message}")
        if bad:
            lines.append("")
    for note in result.notes:
        lines.append(f"> {md_text(note)}")
    return "\n".join(lines).rstrip() + "\n"


def campaign_markdown(entries: list[tuple[Any, str | None]]) -> str:
    """Markdown table over a campaign: one row per log, then the details of each."""
    lines = ["# dctval validation campaign", "",
             "| log | verdict | scenario | launches | pass | warn | fail | skip |",
             "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for result, link in entries:
        cell = _title(log_label(result), link)
        if isinstance(result, FailedLog):
            lines.append(f"| {cell} | ❌ error | – | – | – | – | – | – |")
            continue
        n = result.verdict_counts()
        lines.append(f"| {cell} | {_verdict(result)} | {md_text(result.scenario.get('name', '?'))}"
                     f" | {len(result.launches)} | {n['pass']} | {n['warn']} | {n['fail']} | "
                     f"{n['skip']} |")
    lines.append("")
    for result, link in entries:
        lines.append(result_markdown(result, link, level=2))
    return "\n".join(lines).rstrip() + "\n"
