"""The one Jinja2 environment of every HTML output (compare report, campaign index, study,
diagnosis, calibration): templates from :func:`dctval.core.resources.template_dir`, HTML
autoescaped, undefined names an error."""

from __future__ import annotations

from functools import lru_cache
from typing import Any


@lru_cache(maxsize=1)
def environment() -> Any:
    """The shared ``jinja2.Environment`` (made once per process)."""
    import jinja2

    from dctval.core.resources import template_dir

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(template_dir()),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
    )
