"""Physical constants used across dctval, defined once."""

from __future__ import annotations

#: Standard acceleration of gravity g₀ [m/s²] (CGPM 1901; ISO 80000-3).
STANDARD_GRAVITY = 9.80665
