"""Tolerances and the pass / warn / fail verdict of each validation criterion.

A criterion key is ``"<group>.<name>"`` (``iso18571.engine_speed``, ``kpi.starting_time_abs``,
``spectra.jerk_x_band_energy_rel``). Its mode follows from the group and suffix:

* ``min`` (group ``iso18571``): the value is a rating [1]; pass when ≥ ``pass``, warn when
  ≥ ``warn``, fail below.
* ``abs`` (suffix ``_abs``): the value is |simulated − measured| in SI; pass when ≤ ``pass``,
  warn when ≤ ``warn``, fail above.
* ``rel`` (suffix ``_rel``): the value is |simulated − measured| / |measured| [1], same rule.

The bundled defaults live in ``default_tolerances.toml``; a user file overrides any subset.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from os import PathLike

from dctval.core.errors import InputError

VERDICTS = ("pass", "warn", "fail", "skip")

#: Criteria that are no longer judged, with the reason (a tolerance file naming one is told so).
RETIRED = {
    f"spectra.{jq}_order2_peak_frequency_abs": (
        "the order-2 peak frequency is reported as information only: order 2 lies at 2·n/60 "
        "by definition and where along its sweep the amplitude peaks is no model property "
        "(see default_tolerances.toml); remove the key")
    for jq in ("jerk_x", "jerk_z")
}


@dataclass(frozen=True)
class Tolerance:
    """Thresholds of one criterion.

    Attributes
    ----------
    key
        ``"group.name"``.
    mode
        ``"min"``, ``"abs"`` or ``"rel"`` (see the module docstring).
    pass_limit
        Limit to pass (unit of the criterion's value).
    warn_limit
        Looser limit; beyond it the criterion fails.
    """

    key: str
    mode: str
    pass_limit: float
    warn_limit: float

    def verdict(self, value: float) -> str:
        """``"pass"``, ``"warn"``, ``"fail"``, or ``"skip"`` for a NaN value."""
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return "skip"
        if self.mode == "min":
            if value >= self.pass_limit:
                return "pass"
            return "warn" if value >= self.warn_limit else "fail"
        if value <= self.pass_limit:
            return "pass"
        return "warn" if value <= self.warn_limit else "fail"

    def allowed(self) -> str:
        """The pass limit as text: ``"≥ 0.8"`` or ``"≤ 0.25"``."""
        sign = "≥" if self.mode == "min" else "≤"
        return f"{sign} {self.pass_limit:g}"


def mode_of(key: str) -> str:
    """The mode of a criterion key."""
    group, _, name = key.partition(".")
    if group == "iso18571":
        return "min"
    if name.endswith("_abs"):
        return "abs"
    if name.endswith("_rel"):
        return "rel"
    raise ValueError(f"criterion {key!r} has no mode")


def _parse(data: dict, source: str | None, known: dict[str, Tolerance] | None
           ) -> dict[str, Tolerance]:
    out: dict[str, Tolerance] = {}
    for group, table in data.items():
        if not isinstance(table, dict):
            raise InputError(source, "expected a table of criteria", f"key {group}")
        for name, entry in table.items():
            key = f"{group}.{name}"
            if key in RETIRED:
                raise InputError(source, f"criterion {key!r} is retired: {RETIRED[key]}",
                                 f"key {key}")
            if known is not None and key not in known:
                raise InputError(source, f"unknown criterion {key!r}; known: "
                                 + ", ".join(sorted(known)), f"key {key}")
            if not isinstance(entry, dict):
                raise InputError(source, "expected { pass = …, warn = … }", f"key {key}")
            extra = set(entry) - {"pass", "warn"}
            if extra:
                raise InputError(source, f"unknown field {sorted(extra)[0]!r}; allowed: pass, "
                                 "warn", f"key {key}.{sorted(extra)[0]}")
            base = known.get(key) if known else None
            try:
                mode = base.mode if base else mode_of(key)
            except ValueError:
                raise InputError(source, "criterion name must end in _abs or _rel",
                                 f"key {key}") from None
            values = {}
            for field in ("pass", "warn"):
                if field in entry:
                    v = entry[field]
                    # NaN passes a `v < 0` test and then fails every comparison: refuse it
                    if (isinstance(v, bool) or not isinstance(v, (int, float))
                            or not math.isfinite(v) or v < 0):
                        raise InputError(source, f"{field} must be a finite non-negative "
                                         f"number, got {v!r}", f"key {key}.{field}")
                    if mode == "min" and v > 1.0:
                        raise InputError(source, f"{field} = {v!r} is no ISO/TS 18571 rating: "
                                         "ratings lie within 0 … 1", f"key {key}.{field}")
                    values[field] = float(v)
                elif base is not None:
                    values[field] = base.pass_limit if field == "pass" else base.warn_limit
                else:
                    raise InputError(source, f"missing {field!r}", f"key {key}")
            p, w = values["pass"], values["warn"]
            if (mode == "min" and w > p) or (mode != "min" and w < p):
                rule = "warn ≤ pass" if mode == "min" else "warn ≥ pass"
                raise InputError(source, f"thresholds out of order: need {rule}", f"key {key}")
            out[key] = Tolerance(key, mode, p, w)
    return out


def default_tolerances() -> dict[str, Tolerance]:
    """The bundled default tolerances."""
    text = resources.files("dctval.validate").joinpath("default_tolerances.toml").read_text(
        encoding="utf-8")
    return _parse(tomllib.loads(text), "default_tolerances.toml", None)


def load_tolerances(path: str | PathLike[str] | None = None) -> dict[str, Tolerance]:
    """Default tolerances, overridden by the TOML file ``path`` when given.

    Raises
    ------
    InputError
        The file is missing, not TOML, sets no criterion, names an unknown criterion or
        field, or holds a limit that is not a finite non-negative number (an ISO/TS 18571
        rating limit outside 0 … 1, thresholds out of order).
    """
    tolerances = default_tolerances()
    if path is None:
        return tolerances
    from dctval.core.tomlfile import read_toml

    data = read_toml(path, "tolerance")
    if not any(isinstance(t, dict) and t for t in data.values()) and not any(
            not isinstance(t, dict) for t in data.values()):
        raise InputError(path, "the tolerance file sets no criterion (e.g. [kpi] "
                         "starting_time_abs = { pass = 0.25, warn = 0.5 }); leave out "
                         "--tolerances to use the defaults")
    tolerances.update(_parse(data, str(path), tolerances))
    return tolerances
