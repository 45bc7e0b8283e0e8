"""The one table of display units (what a person reads: rpm, km/h, kJ, kW, %); SI everywhere
else. :mod:`dctval.report.units` formats with it; :mod:`dctval.launch.results` shows its KPIs
with it."""

from __future__ import annotations

import math

__all__ = ["DISPLAY", "PERCENT_QUANTITIES", "display_unit"]

#: SI unit → (display unit, factor display/SI).
DISPLAY: dict[str, tuple[str, float]] = {
    "rad/s": ("rpm", 60.0 / (2.0 * math.pi)),
    "m/s": ("km/h", 3.6),
    "J": ("kJ", 1e-3),
    "W": ("kW", 1e-3),
}

#: Ratio quantities shown in percent (their SI unit is ``1``).
PERCENT_QUANTITIES = frozenset({"accelerator_pedal", "brake", "clutch_slip_ratio"})


def display_unit(si_unit: str, quantity: str | None = None) -> tuple[str, float]:
    """``(display unit, factor)`` of a value in ``si_unit``; multiply the SI value by factor.

    ``quantity`` picks percent for ratios such as the accelerator pedal (``"1"`` → ``%``).
    """
    if si_unit == "1" and quantity in PERCENT_QUANTITIES:
        return "%", 100.0
    return DISPLAY.get(si_unit, (si_unit, 1.0))
