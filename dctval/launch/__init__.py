"""Launch detection, launch KPIs (jerk, clutch slip, starting time), shifts and ISO 2631-1 comfort.

Pure array functions live in :mod:`.jerk`, :mod:`.clutch`, :mod:`.comfort` and
:mod:`.drivability`; :func:`detect_launches`, :func:`launch_kpis` and :func:`detect_shifts` are
thin wrappers that take a :class:`~dctval.core.recording.Recording`. :mod:`.lockup` finds
lock-up without clutch speeds and derives the signals a production car does not log;
:class:`LaunchKPIs` (:mod:`.results`) holds every KPI with its unit.
"""

from dctval.launch.clutch import slip_power, slip_speed, slip_work
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig
from dctval.launch.detect import Launch, detect_launches
from dctval.launch.jerk import jerk
from dctval.launch.kpis import launch_kpis, launch_table
from dctval.launch.lockup import DriveRatios, add_derived_signals
from dctval.launch.results import LaunchKPIs
from dctval.launch.shifts import Shift, detect_shifts

__all__ = ["DEFAULT_CONFIG", "DriveRatios", "Launch", "LaunchConfig", "LaunchKPIs", "Shift",
           "add_derived_signals", "detect_launches", "detect_shifts", "jerk", "launch_kpis",
           "launch_table", "slip_power", "slip_speed", "slip_work"]
