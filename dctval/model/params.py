"""Vehicle parameters of the coupled DCT launch model: one frozen dataclass per table.

Every value is SI ([kg], [kg·m²], [m], [N/m], [N·s/m], [N·m/rad], [rad/s] …). The bundled
preset ``presets/compact_dct.toml`` describes a 1.5 L turbo compact car with a 7-speed dry DCT
(the paper's test car; its Table 1 is not public, so each value's source is given in the TOML).
A user TOML overrides any subset of it::

    [clutch]
    mu_kinetic = 0.28

:func:`~dctval.model.params_toml.load_params` raises :class:`~dctval.core.errors.InputError`
naming the key for an unknown table or key, a wrong type, a negative stiffness/mass/damping, a
value outside its physical range, or a missing table in the preset.

Each table's dataclass (units in its docstring, its cross-field ``validate``) and its physical
ranges live with the subsystem that declares it (:class:`~dctval.model.declare.ParamTable` in
its :class:`~dctval.model.declare.Subsystem`; issue 13): ``EngineParams`` in
:mod:`~dctval.model.engine`, ``ClutchParams`` in :mod:`~dctval.model.clutch`, ``DriverParams``
in :mod:`~dctval.model.control_decl`, ``ShiftParams`` in :mod:`~dctval.model.shift_decl` … and
are re-exported here. :class:`VehicleParams` is **assembled** from the tables of
:data:`dctval.model.layout.SUBSYSTEMS` (plus ``[numerics]``, the integrator's, which is no
subsystem's): a new subsystem's table becomes a field of it without an edit here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, make_dataclass
from typing import ClassVar

from dctval.core.resources import preset_dir
from dctval.model.body import BodyParams, SuspensionParams
from dctval.model.clutch import ClutchParams
from dctval.model.control_decl import DriverParams
from dctval.model.declare import ParamTable, Range, Subsystem
from dctval.model.dmf import DMFParams
from dctval.model.engine import EngineParams
from dctval.model.gears import GearParams, MeshParams
from dctval.model.layout import SUBSYSTEMS
from dctval.model.mounts import MountParams
from dctval.model.shift_decl import ShiftParams
from dctval.model.tire import TyreParams
from dctval.model.wheel import DrivelineParams

__all__ = [
    "DEFAULT_PRESET", "MODEL_TABLES", "PRESET_DIR", "TABLES", "BodyParams", "ClutchParams",
    "DMFParams", "DriverParams", "DrivelineParams", "EngineParams", "GearParams", "MeshParams",
    "MountParams", "NumericsParams", "ShiftParams", "SuspensionParams", "TyreParams",
    "VehicleParams", "tables_of", "vehicle_params_class",
]

PRESET_DIR = preset_dir()
DEFAULT_PRESET = PRESET_DIR / "compact_dct.toml"


@dataclass(frozen=True)
class NumericsParams:
    """Integration settings.

    Attributes
    ----------
    step
        Fixed RK4 step [s] (chosen by the convergence test, see tests/model).
    """

    step: float

    _signed: ClassVar[tuple[str, ...]] = ()


#: The physical range of every key of ``[numerics]`` (:mod:`dctval.model.param_ranges`).
NUMERICS_RANGES: dict[str, Range | tuple[Range, ...]] = {
    "numerics.step": Range(1e-7, 1e-3, "s", "the paper's 1e-6 s is 20–50× finer than "
                           "accuracy needs (FIELD_NOTES); below 1e-7 s a launch takes hours, "
                           "0 divides by zero; above 1e-3 s RK4 is unstable on the gear "
                           "meshes (~2e4 1/s)"),
}
#: Tables of the model that no subsystem declares: the integrator's settings.
MODEL_TABLES = (ParamTable("numerics", NumericsParams, NUMERICS_RANGES),)

#: The order of ``VehicleParams``' fields before the tables were declared (issue 13), kept
#: because ``dataclasses.asdict`` of it (``report.json``), the parameter writer and the error
#: messages list the tables in that order; a table not named here follows in the order of
#: ``SUBSYSTEMS``.
_FIELD_ORDER = ("engine", "dmf", "clutch", "gears", "driveline", "mounts", "body",
                "suspension", "tyre", "driver", "shift", "numerics")


def tables_of(subsystems: Sequence[Subsystem]) -> tuple[ParamTable, ...]:
    """The parameter tables ``subsystems`` declare, plus :data:`MODEL_TABLES`, in field order.

    Raises :class:`ValueError` for a table declared twice.
    """
    tables = [t for sub in subsystems for t in sub.tables] + list(MODEL_TABLES)
    seen: set[str] = set()
    for t in tables:
        if t.name in seen:
            raise ValueError(f"parameter table [{t.name}] is declared twice")
        seen.add(t.name)
    rank = {name: k for k, name in enumerate(_FIELD_ORDER)}
    return tuple(sorted(tables, key=lambda t: rank.get(t.name, len(rank))))


def _total_mass(self) -> float:
    """Body + powertrain + four wheels [kg]."""
    s = self.suspension.unsprung_mass
    return self.body.mass + self.mounts.mass + 2.0 * (s[0] + s[1])


_DOC = """All parameters of the coupled model, one frozen dataclass per table.

    Assembled by :func:`vehicle_params_class` from the declared tables (``TABLES``: one field
    per :class:`~dctval.model.declare.ParamTable`, e.g. ``clutch: ClutchParams``).

    Attributes
    ----------
    source
        Files the parameters were read from (preset first).
    sha256
        SHA-256 over the bytes of those files.
    """


def vehicle_params_class(subsystems: Sequence[Subsystem],
                         name: str = "VehicleParams") -> type:
    """A frozen dataclass with one field per table of ``subsystems`` (:func:`tables_of`), then
    ``source`` and ``sha256``; its class attribute ``TABLES`` holds the tables (their
    dataclasses and ranges), which :mod:`dctval.model.params_toml` reads."""
    tables = tables_of(subsystems)
    namespace = {"__doc__": _DOC, "__module__": __name__, "TABLES": tables,
                 "total_mass": property(_total_mass)}
    return make_dataclass(
        name, [(t.name, t.cls) for t in tables]
        + [("source", tuple[str, ...], field(default=())), ("sha256", str, field(default=""))],
        frozen=True, namespace=namespace)


#: The tables of the model: every declared subsystem's and ``[numerics]``.
TABLES: tuple[ParamTable, ...] = tables_of(SUBSYSTEMS)
#: All parameters of the coupled model (the class :func:`vehicle_params_class` makes for
#: :data:`~dctval.model.layout.SUBSYSTEMS`): ``engine: EngineParams``, ``dmf: DMFParams``,
#: ``clutch``, ``gears``, ``driveline``, ``mounts``, ``body``, ``suspension``, ``tyre``,
#: ``driver``, ``shift``, ``numerics``, ``source``, ``sha256``; ``total_mass`` [kg].
VehicleParams = vehicle_params_class(SUBSYSTEMS)
