"""``junit.xml`` for CI: one ``testcase`` per launch × criterion.

Layout (the common JUnit XML structure that GitLab, GitHub Actions reporters and Jenkins
read)::

    <testsuites name="dctval" tests= failures= errors= skipped= time=>
      <testsuite name="<log>" tests= failures= errors= skipped= time= timestamp=>
        <properties><property name="scenario" value="…"/>…</properties>
        <testcase name="launch 1: iso18571.engine_speed" classname="dctval.<dir>.<stem>" time=>
          <properties><property name="value" value="0.83"/>
            <property name="tolerance" value="≥ 0.8"/>…</properties>
          <failure message="measured R = 0.52 vs allowed ≥ 0.58" type="fail">…</failure>
        </testcase>
      </testsuite>
    </testsuites>

A ``warn`` verdict passes the testcase (JUnit has no warning) and is noted in its
``system-out`` and its ``verdict`` property; ``skip`` (value not available) is ``<skipped>``;
a launch that could not be simulated, or a log that could not be read, is an ``<error>``.

Every compared log also has the testcase ``data: completeness`` (property ``warnings``, the
number of data warnings). It passes when the readers read the whole log; when they lost or
doubted data (a truncated file, skipped containers, garbage lines, DLC mismatches: the log's
``data_warnings``) it holds a ``<failure type="data_incomplete">`` listing them, so every CI
viewer shows that the criteria were judged on incomplete data. The job's exit code still
follows ``--fail-on``: ``fail`` passes a ``pass_incomplete`` log, ``warn`` fails it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any


@dataclass
class FailedLog:
    """A log of a batch that could not be compared at all.

    Attributes
    ----------
    log
        Path of the log.
    error
        The one-line error.
    label
        The log's name in the campaign (``dayA/run1.blf``); default its file name.
    """

    log: str
    error: str
    label: str | None = None


def log_label(result: Any) -> str:
    """The name a report shows for a log: the campaign's label (its path relative to the
    inputs, ``dayA/run1.blf``), else the file name."""
    label = getattr(result, "label", None)
    if label is None:
        label = (getattr(result, "provenance", None) or {}).get("label")
    return label or Path(result.log).name


def _num(x: Any) -> str:
    if isinstance(x, float):
        return "nan" if math.isnan(x) else repr(x)
    return str(x)


def _suite_name(result: Any) -> str:
    return log_label(result)


def _classname(result: Any) -> str:
    """``dctval.dayA.run1``: the label's folders as packages, its file stem as the class."""
    parts = log_label(result).split("/")
    parts[-1] = parts[-1].split(".")[0]
    return "dctval." + ".".join(
        "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in part) for part in parts)


def _add_case(suite: ET.Element, name: str, classname: str, time: float = 0.0) -> ET.Element:
    return ET.SubElement(suite, "testcase", name=name, classname=classname,
                         time=f"{time:.3f}")


def _properties(parent: ET.Element, items: dict[str, Any]) -> None:
    props = ET.SubElement(parent, "properties")
    for k, v in items.items():
        ET.SubElement(props, "property", name=k, value=_num(v))


def _suite(result: Any) -> ET.Element:
    suite = ET.Element("testsuite", name=_suite_name(result))
    created = result.provenance.get("created", "") if hasattr(result, "provenance") else ""
    if created:
        suite.set("timestamp", created.replace("+00:00", ""))
    classname = _classname(result)
    if isinstance(result, FailedLog):
        case = _add_case(suite, "read log", classname)
        err = ET.SubElement(case, "error", message=result.error, type="error")
        err.text = result.error
        return suite
    _properties(suite, {"scenario": result.scenario.get("name", ""),
                        "scenario_source": result.scenario_source,
                        "log_sha256": result.log_sha256 or "",
                        "dctval_version": result.provenance.get("dctval_version", "")})
    _completeness_case(suite, classname, list(getattr(result, "data_warnings", [])))
    if not result.launches:
        case = _add_case(suite, "launches", classname)
        ET.SubElement(case, "failure", message="no launch detected in the log", type="fail")
    for launch in result.launches:
        prefix = f"launch {launch.index + 1}"
        if launch.error:
            case = _add_case(suite, f"{prefix}: simulate", classname,
                             sum(launch.timings.values()))
            err = ET.SubElement(case, "error", message=launch.error, type="error")
            err.text = launch.error
            continue
        for c in launch.scores.criteria:
            case = _add_case(suite, f"{prefix}: {c.key}", classname)
            sign = "≥" if c.mode == "min" else "≤"
            unit = "" if c.unit == "1" else f" {c.unit}"
            _properties(case, {"value": c.value, "unit": c.unit,
                               "tolerance": f"{sign} {c.pass_limit:g}{unit}",
                               "pass": c.pass_limit, "warn": c.warn_limit, "mode": c.mode,
                               "measured": c.measured, "simulated": c.simulated,
                               "quantity_unit": c.quantity_unit, "verdict": c.verdict})
            if c.verdict == "fail":
                fail = ET.SubElement(case, "failure", message=c.message, type="fail")
                fail.text = c.message
            elif c.verdict == "skip":
                ET.SubElement(case, "skipped", message=c.message)
            elif c.verdict == "warn":
                out = ET.SubElement(case, "system-out")
                out.text = "warning: " + c.message
    _count(suite, sum(result.timings.values()) if result.timings else 0.0)
    return suite


def _completeness_case(suite: ET.Element, classname: str, warnings: list[str]) -> None:
    """The ``data: completeness`` testcase: a failure listing the data warnings, if any."""
    case = _add_case(suite, "data: completeness", classname)
    _properties(case, {"warnings": len(warnings)})
    if warnings:
        message = (f"data incomplete: {len(warnings)} data warning(s); the criteria were "
                   f"judged on what could be read: {warnings[0]}")
        fail = ET.SubElement(case, "failure", message=message, type="data_incomplete")
        fail.text = "\n".join(warnings)


def _count(suite: ET.Element, time: float) -> None:
    cases = suite.findall("testcase")
    suite.set("tests", str(len(cases)))
    suite.set("failures", str(sum(1 for c in cases if c.find("failure") is not None)))
    suite.set("errors", str(sum(1 for c in cases if c.find("error") is not None)))
    suite.set("skipped", str(sum(1 for c in cases if c.find("skipped") is not None)))
    suite.set("time", f"{time:.3f}")


def junit_tree(results: list[Any]) -> ET.ElementTree:
    """A ``<testsuites>`` tree with one ``<testsuite>`` per CompareResult or FailedLog."""
    root = ET.Element("testsuites", name="dctval")
    for result in results:
        suite = _suite(result)
        if suite.get("tests") is None:
            _count(suite, 0.0)
        root.append(suite)
    for attr in ("tests", "failures", "errors", "skipped"):
        root.set(attr, str(sum(int(s.get(attr, "0")) for s in root)))
    root.set("time", f"{sum(float(s.get('time', '0')) for s in root):.3f}")
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(results: list[Any], path: str | PathLike[str]) -> None:
    """Write ``junit.xml`` for one or more results (atomically, :mod:`dctval.core.atomic`)."""
    from dctval.core.atomic import atomic_path

    with atomic_path(path) as tmp:
        junit_tree(results).write(tmp, encoding="utf-8", xml_declaration=True)
