"""Reports of a comparison: self-contained HTML with figures, ``report.json``,
``junit.xml`` and ``summary.md``; the campaign index of a batch.

``write_outputs(result, out_dir)`` writes the four files of one ``CompareResult``.
"""

from __future__ import annotations

import time
from os import PathLike
from pathlib import Path
from typing import Any

#: File names written by :func:`write_outputs`.
OUTPUTS = ("report.html", "report.json", "junit.xml", "summary.md")


def write_outputs(result: Any, out_dir: str | PathLike[str], *, figures: bool = True,
                  plotly_src: str | None = None, title: str | None = None
                  ) -> dict[str, Path]:
    """Write report.html, report.json, junit.xml and summary.md of ``result`` into ``out_dir``.

    ``figures``: draw the interactive figures (and a static ``launch<N>.png`` per launch that
    summary.md shows); ``plotly_src``: link this plotly.js instead of inlining it (a campaign
    writes it once); ``title``: the log's name in the report (default its file name).
    Adds ``figures`` and ``write`` wall times [s] to ``result.timings`` (``write``: HTML,
    JUnit and Markdown; the JSON is written last and holds every timing). Returns the paths.
    """
    from dctval.report.encoding import write_text_atomic
    from dctval.report.figures import write_launch_png
    from dctval.report.html import write_html
    from dctval.report.interactive import launch_figures
    from dctval.report.json_report import write_json
    from dctval.report.junit import write_junit
    from dctval.report.markdown import result_markdown

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tic = time.perf_counter()
    figs = {c.index: launch_figures(c) for c in result.launches} if figures else {}
    images = {}
    if figures:
        for c in result.launches:
            png = write_launch_png(c, out / f"launch{c.index + 1}.png")
            if png is not None:
                images[c.index] = png.name
    result.timings["figures"] = time.perf_counter() - tic
    tic = time.perf_counter()
    paths = {name: out / name for name in OUTPUTS}
    write_junit([result], paths["junit.xml"])
    write_text_atomic(paths["summary.md"], result_markdown(result, "report.html",
                                                           images=images))
    write_html(result, paths["report.html"], figs, plotly_src=plotly_src, title=title)
    result.timings["write"] = time.perf_counter() - tic
    # last, so that report.json holds exactly what result.to_dict() returns from now on
    write_json(result.to_dict(), paths["report.json"])
    return paths
