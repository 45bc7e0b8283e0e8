"""Declared subsystems: what one model module puts into the flat vectors of the compiled model.

Each subsystem module declares a :class:`Subsystem`: its continuous and discrete states
(:class:`State`), its parameter slots (:class:`Param`, each read from a field of the parameter
dataclasses or written by the subsystem's ``derive`` function), its auxiliary outputs
(:class:`Output`), its energy integrals (:class:`Energy`), the 2-D arrays it hands the
right-hand side (:class:`Array`), the Recording signals it makes from them (``signals``) and the
stick–slip elements it owns (:class:`StickSlip`), and its parameter tables
(:class:`ParamTable`: a TOML table's frozen dataclass and each key's physical :class:`Range`;
:mod:`dctval.model.params` assembles ``VehicleParams`` from them). :func:`generate` numbers
all of them from the ordered tuple of declarations (:data:`dctval.model.layout.SUBSYSTEMS`);
:mod:`dctval.model.layout` puts the numbers into its module globals, where the numba kernels
read them as compile-time integer constants (``P_CL_MUK``, ``A_TC1`` …).
:func:`pack_parameters` fills the parameter vector and the arrays by looping over the same
declarations.

This module imports nothing from the model, so any subsystem module can declare itself without
an import cycle.

Numbering (deterministic, in declaration order):

* states: every subsystem's continuous states, then every energy integral, then every discrete
  state — so the energy integrals (``E0`` …) and the discrete states (``D0`` … ``NY``) are
  contiguous blocks;
* parameters ``P_*`` (``NP``), outputs ``A_*`` (``NAUX``), arrays ``AR_*``: declaration order;
* stick–slip elements: one row each of the integrator's table, in declaration order; friction
  element k has its lock flag at ``k`` and its slip-direction flag at ``n + k`` of the mode
  array (n friction elements, ``NMODE = 2 n``); dog elements (synchronisers) have no flags.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

ENERGY_KINDS = ("input", "dissipated")


@dataclass(frozen=True)
class State:
    """A state (block) of ``y``: constant ``name`` is its first index, ``size`` entries.

    ``discrete`` states have zero derivative and change between integrator steps only;
    ``initial`` is their value before the run.
    """

    name: str
    unit: str
    description: str
    size: int = 1
    discrete: bool = False
    #: value before the run (each entry of the block)
    initial: float = 0.0


@dataclass(frozen=True)
class Param:
    """A slot of the parameter vector ``p``.

    ``source`` is a path into :class:`~dctval.model.params.VehicleParams`
    (``"clutch.mu_kinetic"``, ``"driveline.input_shaft_stiffness[1]"``); ``None`` means the
    subsystem's ``derive`` function writes it (derived quantities, scenario inputs).
    ``linearised`` is the value the slot takes for the Jacobian (modal analysis, RK4's
    stability check) when the law has no linear part about the rest state (``None``: kept).
    """

    name: str
    unit: str
    source: str | None = None
    description: str = ""
    linearised: float | None = None


@dataclass(frozen=True)
class Output:
    """An auxiliary output (block) of the right-hand side, ``size`` entries from ``name``."""

    name: str
    unit: str
    description: str
    size: int = 1


@dataclass(frozen=True)
class Energy:
    """An energy integral [J] of ``y``: ``label`` names it in the balance, ``kind`` is
    ``"input"`` (work put in) or ``"dissipated"``."""

    name: str
    label: str
    kind: str
    description: str


@dataclass(frozen=True)
class Array:
    """A 2-D float64 array of the tuple ``ar`` handed to the right-hand side."""

    name: str
    description: str


@dataclass(frozen=True)
class StickSlip:
    """An element that slips and locks: the integrator's table row.

    Two kinds share the table. A ``"friction"`` element (clutch, brake) locks when its slip
    reverses and the torque to stay locked is within its static capacity, and unlocks when
    that torque exceeds it; its lock and slip-direction flags are mode flags. A ``"dog"``
    element (a synchroniser) slips on its cone friction while its shaft is in neutral bringing
    a gear in, and locks — the dog engages, the gear's mesh takes over — when the slip
    ω_master − i ω_slave (i: the ratio of the gear being synchronised) is within
    ``tolerance``; it never unlocks (the shift strategy opens the gear), and its states are
    the shift's discrete states, not mode flags.

    Attributes
    ----------
    name
        Element name; a friction element's mode flags become ``M_LOCK_<NAME>`` and
        ``M_DIR_<NAME>``.
    master, slave
        Rotational inertia names (``"F2"``, ``"C1"``, ``"W0"`` …); ``slave=None`` for an
        element against ground (a brake): slip = ω_master.
    torque, capacity
        Output names of the torque the element transmits (or, locked, must transmit) and of its
        static capacity; ``"A_X[k]"`` is entry k of the block ``A_X``.
    energy
        Energy integral that books the slip work (and the residual kinetic energy on lock-up).
    master_inertia, slave_inertia
        Parameter slots of the two inertias (``None`` against ground).
    in_step
        Locate the slip reversal inside the step (clutches) instead of at the step end
        (brakes).
    record_lockup
        Record the first lock-up time in ``ms[MS_TLOCK]`` (the launch clutch).
    kind
        ``"friction"`` or ``"dog"``.
    coupled, coupled_inertia
        Dog: the inertia that turns with the master (the clutch disc on its input shaft) and
        its parameter slot.
    tolerance, selected, syncing, offset
        Dog: the slip tolerance slot, and the discrete states of the engaged gear (0:
        neutral), the gear being synchronised (0: none) and the mesh deflection offset set at
        engagement.
    """

    name: str
    master: str
    slave: str | None
    torque: str
    capacity: str
    energy: str
    master_inertia: str
    slave_inertia: str | None
    in_step: bool
    record_lockup: bool = False
    kind: str = "friction"
    coupled: str | None = None
    coupled_inertia: str | None = None
    tolerance: str | None = None
    selected: str | None = None
    syncing: str | None = None
    offset: str | None = None


@dataclass(frozen=True)
class Range:
    """A closed interval ``lo ≤ value ≤ hi`` in the parameter's SI unit (a physical range of
    :mod:`dctval.model.param_ranges`).

    Attributes
    ----------
    lo, hi
        The limits [unit].
    unit
        The SI unit, as in the parameter's docstring.
    why
        Where the limits come from, in a few words.
    """

    lo: float
    hi: float
    unit: str
    why: str

    def __contains__(self, value: float) -> bool:
        return self.lo <= value <= self.hi

    def text(self) -> str:
        """``"0.02 … 1 [1]"``."""
        return f"{self.lo:g} … {self.hi:g} [{self.unit}]"


@dataclass(frozen=True)
class ParamTable:
    """A table of the parameter TOML (a field of :class:`~dctval.model.params.VehicleParams`)
    a subsystem declares.

    Attributes
    ----------
    name
        The table name (``[clutch]``) and the field of ``VehicleParams``.
    cls
        Its frozen dataclass: units in its docstring, ``_signed`` the fields that may be
        negative, an optional ``validate(prefix, path)`` with the cross-field checks one key's
        range cannot express (raising :class:`~dctval.core.errors.InputError`); a field typed
        as a dataclass is a sub-table (``[gears.first]``).
    ranges
        The physical range of every key, ``"name.key"`` → :class:`Range` (or a tuple of them,
        one per list element); a sub-table's keys as ``"name.*.key"``.
    """

    name: str
    cls: type
    ranges: Mapping[str, Range | tuple[Range, ...]]


@dataclass(frozen=True)
class Subsystem:
    """The declaration of one model subsystem (see the module docstring)."""

    name: str
    description: str
    states: tuple[State, ...] = ()
    params: tuple[Param, ...] = ()
    outputs: tuple[Output, ...] = ()
    energy: tuple[Energy, ...] = ()
    arrays: tuple[Array, ...] = ()
    elements: tuple[StickSlip, ...] = ()
    #: the parameter tables this subsystem owns (its dataclass and ranges): each becomes a
    #: field of ``VehicleParams`` and a table of the preset
    tables: tuple[ParamTable, ...] = ()
    #: ``derive(ctx) -> {slot name: value}``: the derived ``P_*`` slots and the ``AR_*`` arrays
    #: of this subsystem, and extras of the packed model (``"inertia"`` …)
    derive: Callable[[PackContext], Mapping[str, Any]] | None = None
    #: ``signals(view) -> [(name, values, unit), …]``: this subsystem's Recording signals
    signals: Callable[[RecordingView], list[tuple[str, np.ndarray, str]]] | None = None
    #: ``kinetic(view)``, ``potential(view)``: kinetic and potential energy [J] per state row
    #: that this subsystem's masses and springs store (:mod:`dctval.model.energy` sums them)
    kinetic: Callable[[RecordingView], np.ndarray] | None = None
    potential: Callable[[RecordingView], np.ndarray] | None = None


@dataclass(frozen=True)
class Layout:
    """The numbering generated from an ordered tuple of declarations."""

    subsystems: tuple[Subsystem, ...]
    #: every generated constant: slot names → index, and NP, NAUX, NY, E0, D0, NMODE, NARRAYS
    constants: Mapping[str, int]
    #: declared slot → declaring subsystem's name
    owner: Mapping[str, str]
    #: stick–slip table: one row of int indices per element (see :func:`element_table`)
    elements: tuple[tuple[int, ...], ...] = field(default=())

    def __getitem__(self, name: str) -> int:
        try:
            return self.constants[name]
        except KeyError:
            raise KeyError(f"no slot {name!r} is declared") from None

    def params(self) -> list[tuple[Subsystem, Param]]:
        return [(s, q) for s in self.subsystems for q in s.params]

    def outputs(self) -> list[tuple[Subsystem, Output]]:
        return [(s, o) for s in self.subsystems for o in s.outputs]

    def energies(self) -> list[Energy]:
        return [e for s in self.subsystems for e in s.energy]


_NAME = re.compile(r"^[A-Z][A-Z0-9_]*$")
#: columns of a row of the stick–slip table
(EL_MASTER, EL_SLAVE, EL_LOCK, EL_DIR, EL_TORQUE, EL_CAPACITY, EL_ENERGY, EL_I_MASTER,
 EL_I_SLAVE, EL_IN_STEP, EL_RECORD_LOCKUP, EL_KIND, EL_COUPLED, EL_I_COUPLED, EL_TOLERANCE,
 EL_SELECTED, EL_SYNCING, EL_OFFSET) = range(18)
#: values of the EL_KIND column
KIND_FRICTION, KIND_DOG = 0, 1
_KINDS = {"friction": KIND_FRICTION, "dog": KIND_DOG}
_REF = re.compile(r"^([A-Z][A-Z0-9_]*)(?:\[(\d+)\])?$")


def generate(subsystems: tuple[Subsystem, ...], fixed: Mapping[str, int] | None = None
             ) -> Layout:
    """Number the states, parameters, outputs, arrays and mode flags of ``subsystems``.

    ``fixed`` are constants of the model's topology (rotational inertia indices ``F1`` …)
    the stick–slip elements refer to. Raises :class:`ValueError` for a name declared twice
    or not in UPPER_CASE, an energy kind other than ``input``/``dissipated``, or an element
    that names an undeclared inertia, output or energy integral.
    """
    fixed = dict(fixed or {})
    constants: dict[str, int] = {}
    owner: dict[str, str] = {}

    def put(name: str, index: int, sub: Subsystem) -> None:
        if not _NAME.match(name):
            raise ValueError(f"{sub.name}: slot name {name!r} is not UPPER_CASE")
        if name in constants or name in fixed:
            raise ValueError(f"{sub.name}: {name} is already declared by "
                             f"{owner.get(name, 'the topology')}")
        constants[name] = index
        owner[name] = sub.name

    n = 0
    for sub in subsystems:
        for st in sub.states:
            if not st.discrete:
                put(st.name, n, sub)
                n += st.size
    constants_e0 = n
    for sub in subsystems:
        for en in sub.energy:
            if en.kind not in ENERGY_KINDS:
                raise ValueError(f"{sub.name}: energy {en.name} has kind {en.kind!r}, "
                                 f"not one of {ENERGY_KINDS}")
            put(en.name, n, sub)
            n += 1
    constants_d0 = n
    for sub in subsystems:
        for st in sub.states:
            if st.discrete:
                put(st.name, n, sub)
                n += st.size
    ny = n
    for counter, attr in (("NP", "params"), ("NAUX", "outputs"), ("NARRAYS", "arrays")):
        n = 0
        for sub in subsystems:
            for item in getattr(sub, attr):
                put(item.name, n, sub)
                n += getattr(item, "size", 1)
        constants[counter] = n
    elements = [(sub, el) for sub in subsystems for el in sub.elements]
    n_fr = sum(el.kind == "friction" for _, el in elements)
    table = []
    k = 0
    for sub, el in elements:
        if el.kind not in _KINDS:
            raise ValueError(f"{sub.name}: element {el.name} has kind {el.kind!r}, not one of "
                             f"{tuple(_KINDS)}")
        row = []
        for ref in (el.master, el.slave, el.coupled):
            if ref is None:
                row.append(-1)
            elif ref in fixed:
                row.append(fixed[ref])
            else:
                raise ValueError(f"{sub.name}: element {el.name} names inertia {ref!r}, "
                                 "not one of the topology's")
        if el.kind == "friction":
            put(f"M_LOCK_{el.name.upper()}", k, sub)
            put(f"M_DIR_{el.name.upper()}", n_fr + k, sub)
            row += [k, n_fr + k]
            k += 1
        else:
            row += [-1, -1]
        for ref in (el.torque, el.capacity, el.energy, el.master_inertia, el.slave_inertia,
                    el.coupled_inertia, el.tolerance, el.selected, el.syncing, el.offset):
            m = None if ref is None else _REF.match(ref)
            if ref is None:
                row.append(-1)
            elif m is None or m.group(1) not in constants:
                raise ValueError(f"{sub.name}: element {el.name} names {ref!r}, which no "
                                 "declaration declares")
            else:
                row.append(constants[m.group(1)] + int(m.group(2) or 0))
        row += [int(el.in_step), int(el.record_lockup), _KINDS[el.kind]]
        # columns in EL_* order
        master, slave, coupled, lock, dire, torque, cap, energy, i_m, i_s, i_c, tol, sel, syn, \
            off, in_step, rec, kind = row
        table.append((master, slave, lock, dire, torque, cap, energy, i_m, i_s, in_step, rec,
                      kind, coupled, i_c, tol, sel, syn, off))
    constants.update({"NY": ny, "E0": constants_e0, "D0": constants_d0, "NMODE": 2 * n_fr,
                      "N_ELEMENTS": len(table)})
    return Layout(tuple(subsystems), constants, owner, tuple(table))


# --- packing --------------------------------------------------------------------------------

_PATH = re.compile(r"^([a-z_]+)\.([a-z_0-9]+)(?:\[(\d+)\])?$")


def read_source(params, path: str) -> Any:
    """The value at ``path`` (``"table.field"`` or ``"table.field[i]"``) of ``params``."""
    m = _PATH.match(path)
    if m is None:
        raise ValueError(f"parameter source {path!r} is not 'table.field' or 'table.field[i]'")
    value = getattr(getattr(params, m.group(1)), m.group(2))
    return value if m.group(3) is None else value[int(m.group(3))]


class PackContext:
    """What a ``derive`` function sees: the inputs of the run and the slots packed so far.

    ``ctx["P_X"]`` reads a parameter slot already written (by a subsystem declared earlier, or
    a source slot of the subsystem itself); ``ctx.index("C1")`` any generated or topology
    constant; ``ctx.extra`` what earlier ``derive`` functions returned besides slots.
    """

    def __init__(self, params, surface, road, replay, static: bool, layout: Layout,
                 fixed: Mapping[str, int]) -> None:
        self.params = params
        self.surface = surface
        self.road = road
        self.replay = replay
        self.static = static
        self.layout = layout
        self.fixed = fixed
        self.p = np.zeros(layout.constants["NP"])
        self.written: dict[str, str] = {}
        self.arrays: dict[str, np.ndarray] = {}
        self.extra: dict[str, Any] = {}

    def __getitem__(self, name: str) -> float:
        if name not in self.written:
            raise KeyError(f"parameter slot {name} is read before it is packed (declare its "
                           "subsystem earlier)")
        return self.p[self.layout[name]]

    def index(self, name: str) -> int:
        return self.fixed[name] if name in self.fixed else self.layout[name]


def _as_array(a) -> np.ndarray:
    return np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=np.float64)))


def pack_parameters(layout: Layout, fixed: Mapping[str, int], params, surface, road,
                    replay=None, *, static: bool = False) -> PackContext:
    """Fill ``p`` and the arrays from the declarations: every subsystem in order, its source
    slots first, then what its ``derive`` returns. Raises :class:`ValueError` when a slot is
    written twice, a derive writes a slot it does not declare, or a slot or array is left
    unwritten."""
    ctx = PackContext(params, surface, road, replay, static, layout, fixed)
    for sub in layout.subsystems:
        derived = set()
        for q in sub.params:
            if q.source is None:
                derived.add(q.name)
                continue
            ctx.p[layout[q.name]] = read_source(params, q.source)
            ctx.written[q.name] = sub.name
        declared_arrays = {a.name for a in sub.arrays}
        values = sub.derive(ctx) if sub.derive is not None else {}
        for name, value in values.items():
            if name.startswith("P_"):
                if name not in derived:
                    raise ValueError(f"{sub.name}: derive writes {name}, which it does not "
                                     "declare as a derived parameter")
                if name in ctx.written:
                    raise ValueError(f"{sub.name}: {name} is written twice")
                ctx.p[layout[name]] = value
                ctx.written[name] = sub.name
            elif name.startswith("AR_"):
                if name not in declared_arrays:
                    raise ValueError(f"{sub.name}: derive returns array {name}, which it "
                                     "does not declare")
                ctx.arrays[name] = _as_array(value)
            else:
                ctx.extra[name] = value
        missing = sorted(derived - set(ctx.written)) + sorted(declared_arrays - set(ctx.arrays))
        if missing:
            raise ValueError(f"{sub.name}: derive leaves {', '.join(missing)} unwritten")
    return ctx


def array_tuple(layout: Layout, ctx: PackContext) -> tuple:
    """The arrays in ``AR_*`` order (the tuple ``ar`` of the right-hand side)."""
    names = sorted((layout[a.name], a.name) for s in layout.subsystems for a in s.arrays)
    return tuple(ctx.arrays[name] for _, name in names)


# --- recording ------------------------------------------------------------------------------

class RecordingView:
    """What a ``signals``, ``kinetic`` or ``potential`` function sees: the run's arrays (n rows),
    addressed by slot name.

    ``view.om("C1")`` speeds [rad/s], ``view.th("F1")`` angles, ``view.q("XB")`` /
    ``view.v("XB")`` planar positions/velocities, ``view.y("D_GEAR")`` any state,
    ``view.aux("A_TC1", k)`` outputs (entry ``k`` of a block), ``view.p("P_TBRAKE")``.
    """

    def __init__(self, t, y, aux, data, params, layout: Layout,
                 fixed: Mapping[str, int]) -> None:
        self.t = t
        self.states = y
        self.outputs = aux
        self.data = data
        self.params = params
        self.layout = layout
        self.fixed = fixed

    def index(self, name: str) -> int:
        """A generated or topology constant."""
        return self.fixed[name] if name in self.fixed else self.layout[name]

    def y(self, name: str, k: int = 0) -> np.ndarray:
        return self.states[:, self.index(name) + k]

    def om(self, name: str) -> np.ndarray:
        return self.states[:, self.index("OM") + self.index(name)]

    def th(self, name: str) -> np.ndarray:
        return self.states[:, self.index("TH") + self.index(name)]

    def q(self, name: str, k: int = 0) -> np.ndarray:
        return self.states[:, self.index("Q") + self.index(name) + k]

    def v(self, name: str, k: int = 0) -> np.ndarray:
        return self.states[:, self.index("V") + self.index(name) + k]

    def aux(self, name: str, k: int = 0) -> np.ndarray:
        return self.outputs[:, self.index(name) + k]

    def p(self, name: str) -> float:
        return self.data.p[self.index(name)]

    def block(self, name: str, offset: int | str, size: int) -> np.ndarray:
        """Columns ``name + offset`` … ``+ size`` of the states (``block("Q", PX, 3)``)."""
        first = self.index(name) + (self.index(offset) if isinstance(offset, str) else offset)
        return self.states[:, first:first + size]


def stored_energy(layout: Layout, view: RecordingView, which: str) -> np.ndarray:
    """Sum of every subsystem's ``kinetic`` or ``potential`` energy [J] per state row."""
    total = np.zeros(view.states.shape[0])
    for sub in layout.subsystems:
        fn = getattr(sub, which)
        if fn is not None:
            total = total + fn(view)
    return total


def recording_signals(layout: Layout, view: RecordingView, first: tuple[str, ...] = ()
                      ) -> list[tuple[str, np.ndarray, str]]:
    """Every subsystem's signals: those named in ``first`` in that order, then the others in
    declaration order. Raises :class:`ValueError` for a name made twice or a signal without a
    unit."""
    out: list[tuple[str, np.ndarray, str]] = []
    seen: dict[str, str] = {}
    for sub in layout.subsystems:
        if sub.signals is None:
            continue
        for name, values, unit in sub.signals(view):
            if name in seen:
                raise ValueError(f"{sub.name}: signal {name} is already made by {seen[name]}")
            if not unit:
                raise ValueError(f"{sub.name}: signal {name} has no unit")
            seen[name] = sub.name
            out.append((name, values, unit))
    rank = {name: k for k, name in enumerate(first)}
    return sorted(out, key=lambda s: (0, rank[s[0]]) if s[0] in rank else (1, 0))
