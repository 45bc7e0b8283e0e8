"""Adding a subsystem is one module plus its preset table (issue 13).

This module plays the new subsystem's module: its parameter dataclass (units in the docstring,
its cross-field ``validate``), its physical ranges and its declaration, and the preset table is
a TOML the test writes. It gets parameter slots, packing, a table in the TOML loader and range
checks without an edit to ``params.py``, ``param_ranges.py``, ``layout.py`` or ``packing.py``:
the only hook is the declaration's place in the ordered tuple of subsystems (for the model, the
one line in ``layout.SUBSYSTEMS``; here ``layout.SUBSYSTEMS + (TOY,)``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
import pytest

from dctval.core.errors import InputError
from dctval.model import clutch, control_decl, layout
from dctval.model.declare import (
    Energy,
    Output,
    Param,
    ParamTable,
    Range,
    Subsystem,
    generate,
    pack_parameters,
)
from dctval.model.param_ranges import collect, range_of, unranged_keys
from dctval.model.params import (
    DEFAULT_PRESET,
    MODEL_TABLES,
    TABLES,
    VehicleParams,
    tables_of,
    vehicle_params_class,
)
from dctval.model.params_toml import load_params, load_params_toml
from dctval.model.scenarios import resolve_scenario


@dataclass(frozen=True)
class ToyParams:
    """A toy torsional damper of the differential against the housing.

    Attributes
    ----------
    stiffness
        Torsional stiffness [N·m/rad].
    damping
        Viscous damping [N·m·s/rad].
    stops
        Twist of its two end stops (lower, upper) [rad].
    """

    stiffness: float
    damping: float
    stops: tuple[float, ...]

    _signed: ClassVar[tuple[str, ...]] = ("stops",)

    def validate(self, prefix: str, path: str | None) -> None:
        if not self.stops[0] < self.stops[1]:
            raise InputError(path, "stops must increase", f"key {prefix}stops")


RANGES = {
    "toy.stiffness": Range(1.0, 1e6, "N·m/rad", "a toy spring; 0 leaves it unsupported"),
    "toy.damping": Range(1e-3, 1e3, "N·m·s/rad", "a toy damper; 0 divides by zero"),
    "toy.stops": Range(-1.0, 1.0, "rad", "within a sixth of a turn"),
}

TOY = Subsystem(
    "toy", "a toy damper that is not part of the model",
    params=(Param("P_TOY_K", "N·m/rad", "toy.stiffness"),
            Param("P_TOY_C", "N·m·s/rad", "toy.damping"),
            Param("P_TOY_RATE", "1/s", None, "stiffness over damping"),
            Param("P_TOY_LO", "rad", "toy.stops[0]")),
    outputs=(Output("A_TOY", "N·m", "toy damper torque"),),
    energy=(Energy("E_TOY", "toy", "dissipated", "toy damper losses"),),
    derive=lambda ctx: {"P_TOY_RATE": ctx["P_TOY_K"] / ctx["P_TOY_C"]},
    tables=(ParamTable("toy", ToyParams, RANGES),))

#: what ``layout.SUBSYSTEMS`` would be with the toy's one line added
SUBSYSTEMS = layout.SUBSYSTEMS + (TOY,)
TOY_TABLE = """
[toy]
stiffness = 500.0    # [N·m/rad] a toy value
damping = 2.0        # [N·m·s/rad]
stops = [-0.1, 0.2]  # [rad]
"""


@pytest.fixture
def preset(tmp_path):
    f = tmp_path / "with_toy.toml"
    f.write_text(DEFAULT_PRESET.read_text(encoding="utf-8") + TOY_TABLE, encoding="utf-8")
    return f


def test_a_toy_subsystem_gets_a_table_slots_packing_and_ranges(preset):
    cls = vehicle_params_class(SUBSYSTEMS)
    assert [f.name for f in fields(cls)] == [f.name for f in fields(VehicleParams)][:-2] + [
        "toy", "source", "sha256"]
    params = load_params_toml(preset=preset, params_class=cls)
    assert params.toy == ToyParams(500.0, 2.0, (-0.1, 0.2))
    model = load_params()
    for f in fields(VehicleParams)[:-2]:          # every other table as the model reads it
        assert getattr(params, f.name) == getattr(model, f.name)
    assert params.total_mass == model.total_mass
    assert unranged_keys(params) == []
    assert range_of("toy.stops", collect(cls.TABLES)) is RANGES["toy.stops"]
    # slots and packing: the model's slots unchanged, the toy's after them
    lay = generate(SUBSYSTEMS, layout.FIXED)
    assert lay["P_TOY_K"] == layout.NP and lay["NP"] == layout.NP + 4
    assert lay["A_TOY"] == layout.NAUX and lay["E_TOY"] == layout.D0
    sc = resolve_scenario("flat")
    road = sc.road(length=100.0)
    ctx = pack_parameters(lay, layout.FIXED, params, sc.surface_params, road)
    base = pack_parameters(layout.LAYOUT, layout.FIXED, model, sc.surface_params, road)
    np.testing.assert_array_equal(ctx.p[:layout.NP], base.p)
    assert ctx.p[lay["P_TOY_K"]:lay["P_TOY_LO"] + 1].tolist() == [500.0, 2.0, 250.0, -0.1]
    # a user file overrides the toy's table like any other
    user = preset.parent / "car.toml"
    user.write_text("[toy]\ndamping = 4.0\n[clutch]\nmu_kinetic = 0.3\n", encoding="utf-8")
    p = load_params_toml(user, preset=preset, params_class=cls)
    assert (p.toy.damping, p.toy.stiffness, p.clutch.mu_kinetic) == (4.0, 500.0, 0.3)


@pytest.mark.parametrize("text,key,message", [
    ("[toy]\nstiffness = 0.0\n", "key toy.stiffness", "outside the physical range"),
    ("[toy]\nstops = [-0.1, 2.0]\n", "key toy.stops[1]", "outside the physical range"),
    ("[toy]\nstops = [0.2, -0.1]\n", "key toy.stops", "stops must increase"),
    ("[toy]\ndamping = -1.0\n", "key toy.damping", "must not be negative"),
    ("[toy]\nmass = 1.0\n", "key toy.mass", "unknown key"),
])
def test_the_toy_table_is_checked_naming_file_and_key(preset, text, key, message):
    cls = vehicle_params_class(SUBSYSTEMS)
    user = preset.parent / "car.toml"
    user.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_params_toml(user, preset=preset, params_class=cls)
    assert err.value.path == str(user) and err.value.position == key
    assert message in err.value.problem


def test_a_key_without_a_range_and_a_misplaced_range_are_found(preset):
    partial = {k: v for k, v in RANGES.items() if k != "toy.damping"}
    toy = Subsystem("toy", "", tables=(ParamTable("toy", ToyParams, partial),))
    cls = vehicle_params_class(layout.SUBSYSTEMS + (toy,))
    params = load_params_toml(preset=preset, params_class=cls)
    assert unranged_keys(params) == ["toy.damping"]    # what test_param_ranges asserts empty
    stray = Subsystem("toy", "", tables=(ParamTable("toy", ToyParams,
                                                    {**RANGES, "body.mass": RANGES["toy.stops"]}),))
    with pytest.raises(ValueError, match="body.mass"):
        collect(tables_of(layout.SUBSYSTEMS + (stray,)))
    with pytest.raises(ValueError, match=r"\[toy\] is declared twice"):
        vehicle_params_class(SUBSYSTEMS + (TOY,))


def test_the_model_itself_has_no_toy_table(preset):
    assert "toy" not in {f.name for f in fields(VehicleParams)}
    with pytest.raises(InputError, match=r"unknown table \[toy\]"):
        load_params(preset=preset)


def test_each_table_is_declared_next_to_its_subsystem_and_re_exported():
    from dctval.model import params

    assert {t.name for t in TABLES} == {f.name for f in fields(VehicleParams)} - {
        "source", "sha256"}
    for t in TABLES:
        if t in MODEL_TABLES:
            continue
        owner = [s for s in layout.SUBSYSTEMS if t in s.tables]
        assert len(owner) == 1, t.name
        assert t.cls.__module__ != params.__name__, f"{t.cls.__name__} is still in params.py"
        assert getattr(params, t.cls.__name__) is t.cls          # the old import path works
    assert params.ClutchParams is clutch.ClutchParams
    assert params.DriverParams is control_decl.DriverParams
