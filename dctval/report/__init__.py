"""Reports of a comparison: self-contained HTML with figures, ``report.json``,
``junit.xml`` and ``summary.md``; the campaign index of a batch.

``write_outputs(result, out_dir)`` writes the four files of one ``CompareResult``.
"""

from __future__ import annotations

import time
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dctval.validate.results import CompareResult


#: File names written by :func:`write_outputs` (plus the completion marker
#: :data:`dctval.core.atomic.MARKER`, written last).
OUTPUTS = ("report.html", "report.json", "junit.xml", "summary.md")


def write_outputs(result: CompareResult, out_dir: str | PathLike[str], *, figures: bool = True,
                  force: bool = False, default: bool | None = None,
                  plotly_src: str | None = None, title: str | None = None
                  ) -> dict[str, Path]:
    """Write report.html, report.json, junit.xml and summary.md of ``result`` into ``out_dir``.

    ``figures``: draw the interactive figures (and a static ``launch<N>.png`` per launch that
    summary.md shows); ``plotly_src``: link this plotly.js instead of inlining it (a campaign
    writes it once); ``title``: the log's name in the report (default its file name).

    The files are written into a staging folder next to ``out_dir``, then the marker
    ``dctval-run.json``, then the staging folder replaces ``out_dir`` in one step
    (:mod:`dctval.core.atomic`): a reader sees the previous complete set or the new one, and
    a failure while writing leaves the previous set untouched. An earlier run in ``out_dir``
    is replaced only with ``force`` or in the default folder (``default``, see
    :func:`~dctval.core.atomic.plan_output_dir`, which raises ``InputError`` otherwise).

    Adds ``figures`` and ``write`` wall times [s] to ``result.timings`` (``write``: HTML,
    JUnit and Markdown; the JSON is written last and holds every timing). Returns the paths.
    """
    from dctval.core.atomic import plan_output_dir, write_text
    from dctval.report.figures import write_launch_png
    from dctval.report.html import write_html
    from dctval.report.interactive import launch_figures
    from dctval.report.json_report import write_json
    from dctval.report.junit import write_junit
    from dctval.report.markdown import result_markdown

    out = Path(out_dir)
    plan = plan_output_dir(out, force=force, default=default)
    tic = time.perf_counter()
    figs = {c.index: launch_figures(c) for c in result.launches} if figures else {}
    result.timings["figures"] = time.perf_counter() - tic
    marker = {"kind": "compare", "dctval_version": result.provenance.get("dctval_version"),
              "command": result.provenance.get("command"), "log": result.log,
              "log_sha256": result.log_sha256, "verdict": result.verdict}
    with plan.stage(marker) as staging:
        tic = time.perf_counter()
        images = {}
        if figures:
            for c in result.launches:
                png = write_launch_png(c, staging / f"launch{c.index + 1}.png")
                if png is not None:
                    images[c.index] = png.name
        result.timings["figures"] += time.perf_counter() - tic
        tic = time.perf_counter()
        write_junit([result], staging / "junit.xml")
        write_text(staging / "summary.md", result_markdown(result, "report.html",
                                                           images=images))
        write_html(result, staging / "report.html", figs, plotly_src=plotly_src, title=title)
        result.timings["write"] = time.perf_counter() - tic
        # last, so that report.json holds exactly what result.to_dict() returns from now on
        write_json(result.to_dict(), staging / "report.json")
    return {name: out / name for name in OUTPUTS}
