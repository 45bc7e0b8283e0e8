"""Launch detection, launch KPIs (jerk, clutch slip, starting time) and ISO 2631-1 comfort.

Pure array functions live in :mod:`.jerk`, :mod:`.clutch`, :mod:`.comfort` and
:mod:`.drivability`; :func:`detect_launches` and :func:`launch_kpis` are thin wrappers that take
a :class:`~dctval.core.recording.Recording`.
"""

from dctval.launch.clutch import slip_power, slip_speed, slip_work
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig
from dctval.launch.detect import Launch, detect_launches
from dctval.launch.jerk import jerk
from dctval.launch.kpis import launch_kpis, launch_table

__all__ = ["DEFAULT_CONFIG", "Launch", "LaunchConfig", "detect_launches", "jerk", "launch_kpis",
           "launch_table", "slip_power", "slip_speed", "slip_work"]
