"""``report.json``: every number of a comparison, exactly as the library returns it (SI).

The encoding (NaN → ``null``, numpy → Python, atomic write) is the one of
:mod:`dctval.report.encoding`, shared by every JSON output of dctval.
"""

from __future__ import annotations

from dctval.report.encoding import jsonable, write_json

__all__ = ["jsonable", "write_json"]
