"""The one set of display units of dctval's text output and figures.

Everything inside dctval and in every JSON file is SI (``rad/s``, ``m/s``, ``J``, ``W``,
``1``); what a person reads — command-line tables, HTML tables, figure axes, hover read-outs —
uses the units a drivability / NVH engineer is used to:

==================  ==========  ===================
SI unit             shown as    factor (shown / SI)
==================  ==========  ===================
``rad/s``           ``rpm``     60 / 2π
``m/s``             ``km/h``    3.6
``J``               ``kJ``      1e-3
``W``               ``kW``      1e-3
``1`` (pedal)       ``%``       100
``m/s²``            ``m/s²``    1
``m/s³``            ``m/s³``    1
``N·m``, ``s``,     unchanged   1
``Hz``
==================  ==========  ===================

Conversions happen only here, at the edge (issue 15: diagnose showed kJ and km/h, study and
report J and m/s, one command rpm and another rad/s).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dctval.core.display_units import DISPLAY, PERCENT_QUANTITIES, display_unit  # noqa: F401
from dctval.core.numbers import format_number

#: Quantity → SI unit of the quantities the reports show and are not in
#: :data:`dctval.core.channels.QUANTITIES` (jerk, slip power and work).
EXTRA_SI = {"jerk_x": "m/s³", "jerk_z": "m/s³", "slip_power": "W", "slip_work": "J"}


def to_display(value: Any, si_unit: str, quantity: str | None = None) -> tuple[Any, str]:
    """``(value in display units, display unit)`` of an SI value or array.

    ``None`` and non-numbers pass through unchanged.
    """
    unit, factor = display_unit(si_unit, quantity)
    if isinstance(value, np.ndarray):
        return value * factor, unit
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        return value, unit
    return float(value) * factor, unit


def quantity_unit(quantity: str) -> str:
    """SI unit of a canonical quantity or a derived one (jerk, slip power/work)."""
    from dctval.core.channels import QUANTITIES

    return QUANTITIES.get(quantity) or EXTRA_SI.get(quantity, "1")


def fmt_display(value: Any, si_unit: str, quantity: str | None = None,
                digits: int = 4) -> str:
    """An SI value as text in its display unit: ``"18.3 km/h"``; ``"–"`` when missing."""
    shown, unit = to_display(value, si_unit, quantity)
    if shown is None or (isinstance(shown, float) and not math.isfinite(shown)):
        return "–"
    text = format_number(shown, digits)
    return text if unit in ("1", "") else f"{text} {unit}"
