"""The layout, the packing and the Recording's names are generated from the declarations."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.model import layout
from dctval.model.declare import (
    EL_CAPACITY,
    EL_KIND,
    EL_LOCK,
    EL_SELECTED,
    EL_TORQUE,
    KIND_DOG,
    KIND_FRICTION,
    Energy,
    Output,
    Param,
    State,
    StickSlip,
    Subsystem,
    generate,
    pack_parameters,
    read_source,
)
from dctval.model.params_toml import load_params
from dctval.model.scenarios import resolve_scenario


def _slots(lay, prefix):
    """(name, first index, size) of every declared slot whose name starts with ``prefix``."""
    out = []
    for sub in lay.subsystems:
        items = {"P_": sub.params, "A_": sub.outputs, "AR_": sub.arrays}.get(prefix)
        if prefix == "Y":
            items = list(sub.states) + [State(e.name, "J", e.description) for e in sub.energy]
        for item in items:
            out.append((item.name, lay[item.name], getattr(item, "size", 1)))
    return out


@pytest.mark.parametrize("prefix,count", [("P_", "NP"), ("A_", "NAUX"), ("AR_", "NARRAYS"),
                                          ("Y", "NY")])
def test_no_two_slots_collide_and_the_counts_derive_from_them(prefix, count):
    lay = layout.LAYOUT
    used = np.zeros(lay[count], dtype=int)
    for _, first, size in _slots(lay, prefix):
        used[first:first + size] += 1
    assert (used == 1).all(), f"{prefix}: slots used {used.tolist()}"


def test_the_generated_constants_are_the_layout_module_globals():
    for name, index in layout.LAYOUT.constants.items():
        assert getattr(layout, name) == index
    assert (layout.NP, layout.NAUX, layout.NY) == (layout.LAYOUT["NP"], layout.LAYOUT["NAUX"],
                                                   layout.LAYOUT["NY"])
    # the energy integrals and the discrete states are contiguous blocks
    assert layout.E0 + len(layout.ENERGY_NAMES) == layout.D0
    assert layout.NY - layout.D0 == 18


def test_every_slot_is_packed_and_every_source_exists():
    params = load_params()
    sc = resolve_scenario("flat")
    ctx = pack_parameters(layout.LAYOUT, layout.FIXED, params, sc.surface_params,
                          sc.road(length=100.0))
    declared = {q.name for s in layout.SUBSYSTEMS for q in s.params}
    assert set(ctx.written) == declared
    assert len(declared) == layout.NP
    assert set(ctx.arrays) == {a.name for s in layout.SUBSYSTEMS for a in s.arrays}
    for sub in layout.SUBSYSTEMS:
        for q in sub.params:
            assert q.unit, f"{q.name} has no unit"
            if q.source is not None:
                read_source(params, q.source)       # raises for a path that does not exist


def test_every_output_has_a_unit_and_a_description_and_the_signals_are_named():
    from dctval.model.simulate import simulate

    for _, out in layout.LAYOUT.outputs():
        assert out.unit and out.description, out.name
    rec = simulate("flat", duration=0.05)
    made = [s for s in layout.SUBSYSTEMS if s.signals is not None]
    assert made
    for name in rec.names:
        assert rec[name].unit, name
    # the canonical quantities of the ingestion layer are among the declared signals
    for name in ("engine_speed", "clutch1_speed", "engine_torque", "clutch1_torque",
                 "vehicle_speed", "accel_x", "accel_z", "gear", "wheel_speed_fl"):
        assert name in rec.names


def test_stick_slip_table_names_its_flags_outputs_and_inertias():
    rows = layout.ELEMENTS
    # two clutches and four brakes (friction, with mode flags), two synchronisers (dogs)
    assert len(rows) == 8 and layout.NMODE == 12
    assert [r[EL_KIND] for r in rows] == [KIND_FRICTION] * 6 + [KIND_DOG] * 2
    for j, row in zip((1, 2), rows[6:]):
        assert row[EL_LOCK] == -1 and row[EL_SELECTED] == getattr(layout, f"D_SEL{j}")
        assert row[EL_TORQUE] == layout.A_SYNC1 + j - 1
    assert rows[0][EL_LOCK] == layout.M_LOCK_C1 and rows[1][EL_LOCK] == layout.M_LOCK_C2
    assert rows[0][EL_TORQUE] == layout.A_TC1 and rows[0][EL_CAPACITY] == layout.A_CAP1
    for i in range(4):
        assert rows[2 + i][EL_LOCK] == layout.M_LOCK_B + i
        assert rows[2 + i][EL_TORQUE] == layout.A_TOTHER + i
        assert rows[2 + i][EL_CAPACITY] == layout.A_BCAP


def _toy():
    return Subsystem(
        "toy", "a toy subsystem that is not part of the model",
        states=(State("TOY_X", "m", "a toy displacement", size=2),
                State("D_TOY", "1", "a toy discrete state", discrete=True)),
        params=(Param("P_TOY_K", "N/m", "driveline.halfshaft_stiffness"),
                Param("P_TOY_2K", "N/m", None, "twice the toy stiffness")),
        outputs=(Output("A_TOY", "N", "a toy force"),),
        energy=(Energy("E_TOY", "toy", "dissipated", "a toy loss"),),
        elements=(StickSlip("TOY", "DF", None, "A_TOY", "A_TOY", "E_TOY", "P_TOY_K", None,
                            in_step=False),),
        derive=lambda ctx: {"P_TOY_2K": 2.0 * ctx["P_TOY_K"]})


def test_a_toy_declaration_gets_new_slots_without_editing_layout():
    base = layout.LAYOUT
    lay = generate(layout.SUBSYSTEMS + (_toy(),), layout.FIXED)
    assert lay["NP"] == base["NP"] + 2 and lay["NAUX"] == base["NAUX"] + 1
    assert lay["NY"] == base["NY"] + 4
    assert lay["P_TOY_K"] == base["NP"] and lay["A_TOY"] == base["NAUX"]
    # continuous states before the energy block, the energy integral at its end, the discrete
    # state after the others
    assert lay["TOY_X"] == base["E0"] and lay["E0"] == base["E0"] + 2
    assert lay["E_TOY"] == lay["D0"] - 1 and lay["D_TOY"] == lay["NY"] - 1
    # everything declared before keeps its place relative to its block
    for name in ("P_CL_MUK", "A_TC1", "AR_MESH", "OM", "U", "M_LOCK_C1"):
        assert lay[name] == base[name]
    assert lay["M_LOCK_TOY"] == 6 and lay["M_DIR_TOY"] == 13 and lay["NMODE"] == 14
    params = load_params()
    sc = resolve_scenario("flat")
    ctx = pack_parameters(lay, layout.FIXED, params, sc.surface_params, sc.road(length=100.0))
    assert ctx.p[lay["P_TOY_2K"]] == 2.0 * params.driveline.halfshaft_stiffness


@pytest.mark.parametrize("bad,message", [
    (Subsystem("dup", "", params=(Param("P_CL_MUK", "1", "clutch.mu_kinetic"),)),
     "already declared by clutch"),
    (Subsystem("low", "", outputs=(Output("a_low", "N", "lower case"),)), "UPPER_CASE"),
    (Subsystem("kind", "", energy=(Energy("E_X", "x", "stored", "wrong kind"),)), "kind"),
    (Subsystem("el", "", elements=(StickSlip("X", "NOPE", None, "A_TC1", "A_CAP1",
                                             "E_CLUTCH1", "P_I_F2", None, in_step=False),)),
     "inertia"),
    (Subsystem("kind2", "", elements=(StickSlip("Y", "F2", "C1", "A_TC1", "A_CAP1", "E_CLUTCH1",
                                                "P_I_F2", "P_I_C1", in_step=False,
                                                kind="viscous"),)), "kind"),
])
def test_generation_refuses_collisions_and_bad_declarations(bad, message):
    with pytest.raises(ValueError, match=message):
        generate(layout.SUBSYSTEMS + (bad,), layout.FIXED)


def test_packing_refuses_an_unwritten_or_undeclared_slot():
    params = load_params()
    sc = resolve_scenario("flat")
    road = sc.road(length=100.0)
    silent = Subsystem("silent", "", params=(Param("P_SILENT", "1", None, "never written"),))
    with pytest.raises(ValueError, match="P_SILENT unwritten"):
        pack_parameters(generate(layout.SUBSYSTEMS + (silent,), layout.FIXED), layout.FIXED,
                        params, sc.surface_params, road)
    rogue = Subsystem("rogue", "", derive=lambda ctx: {"P_CL_MUK": 1.0})
    with pytest.raises(ValueError, match="does not declare"):
        pack_parameters(generate(layout.SUBSYSTEMS + (rogue,), layout.FIXED), layout.FIXED,
                        params, sc.surface_params, road)


def test_every_energy_integral_is_an_input_or_dissipated_and_stored_energy_is_declared():
    from dctval.model import energy

    assert sorted(energy.DISSIPATED + energy.INPUTS) == list(range(layout.E0, layout.D0))
    assert len(layout.ENERGY_NAMES) == layout.D0 - layout.E0
    storing = {s.name for s in layout.SUBSYSTEMS if s.potential is not None}
    assert {"dmf", "gears", "driveline", "body", "suspension", "mounts"} <= storing


def test_every_output_reaches_the_recording_or_a_stick_slip_element():
    from dctval.model.declare import EL_ENERGY, RecordingView, recording_signals
    from dctval.model.simulate import simulate_states

    read = set()

    class Tracking(RecordingView):
        def aux(self, name, k=0):
            read.add(name)
            return super().aux(name, k)

    t, y, aux, data, _ = simulate_states("flat", duration=0.05)
    view = Tracking(t, y, aux, data, load_params(), layout.LAYOUT, layout.FIXED)
    signals = recording_signals(layout.LAYOUT, view)
    assert len({name for name, _, _ in signals}) == len(signals)
    by_index = {layout.LAYOUT[o.name]: o.name for _, o in layout.LAYOUT.outputs()}
    starts = sorted(by_index)
    for row in layout.ELEMENTS:
        for col in (EL_TORQUE, EL_CAPACITY):
            first = max(i for i in starts if i <= row[col])
            read.add(by_index[first])
        assert layout.E0 <= row[EL_ENERGY] < layout.D0
    declared = {o.name for _, o in layout.LAYOUT.outputs()}
    assert declared - read == set()
