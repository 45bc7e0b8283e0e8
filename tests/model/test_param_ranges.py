"""Physical ranges of the vehicle parameters (issue 11 item 6): impossible values in a
parameter file are exit 2 naming the file and the key, before anything is simulated."""

from __future__ import annotations

from dataclasses import fields

import pytest

from dctval.cli import main
from dctval.core.errors import InputError
from dctval.model.param_ranges import RANGES, Range, range_of, unranged_keys
from dctval.model.params import DEFAULT_PRESET
from dctval.model.params_toml import load_params


def test_every_parameter_has_a_documented_range_holding_the_preset():
    params = load_params()
    assert unranged_keys(params) == []         # a new table or key needs its range here
    for key, rng in RANGES.items():
        for r in rng if isinstance(rng, tuple) else (rng,):
            assert isinstance(r, Range) and r.lo < r.hi and r.unit and r.why, key
    # the bundled preset lies inside every range (it would not load otherwise): spot checks
    assert params.body.mass in range_of("body.mass")
    assert params.gears.first.phase in range_of("gears.first.phase")
    assert range_of("gears.final2.teeth_wheel") is RANGES["gears.*.teeth_wheel"]
    assert range_of("body.no_such_key") is None
    # every table of the model is covered, key by key
    assert {f.name for f in fields(params)} - {"source", "sha256"} == {
        key.split(".")[0] for key in RANGES}


# (TOML text, key named in the error) — each crashed, hung or gave NaN before the ranges
HOSTILE = [
    ("[body]\nmass = 0\n", "key body.mass"),                        # ZeroDivisionError
    ("[body]\nmass = 1e30\n", "key body.mass"),                     # ran to "nan kJ"
    ("[clutch]\nmu_kinetic = 0\nmu_static = 0\n", "key clutch.mu_kinetic"),  # ZeroDivision
    ("[numerics]\nstep = 0\n", "key numerics.step"),                # ZeroDivisionError
    ("[numerics]\nstep = 1e-12\n", "key numerics.step"),            # hang
    ("[tyre]\nelements = 100000000\n", "key tyre.elements"),        # hang
    ("[engine]\ninertia = 0\n", "key engine.inertia"),
    ("[dmf]\nsecondary_inertia = 0\n", "key dmf.secondary_inertia"),
    ("[gears]\ninput_inertia = [0.0063, 0.0]\n", "key gears.input_inertia[1]"),
    ("[gears.first]\nsingle_tooth_stiffness = 0\n", "key gears.first.single_tooth_stiffness"),
    ("[driveline]\nhalfshaft_stiffness = 0\n", "key driveline.halfshaft_stiffness"),
    ("[mounts]\nstiffness = [[87000.0, 72000.0, 0.0], [87000.0, 72000.0, 203000.0], "
     "[360000.0, 58000.0, 58000.0]]\n", "key mounts.stiffness[0][2]"),
    ("[mounts]\ninertia = [0.0, 9.0, 8.0, 0.3, 0.2, 0.4]\n", "key mounts.inertia[0]"),
    ("[suspension]\nspring = [20600.0, 0.0]\n", "key suspension.spring[1]"),
    ("[tyre]\nrelaxation_length = 0\n", "key tyre.relaxation_length"),
    ("[driver]\npedal = 1.5\n", "key driver.pedal"),
]


@pytest.mark.parametrize("text, key", HOSTILE, ids=[k for _, k in HOSTILE])
def test_impossible_parameters_are_refused_naming_file_and_key(tmp_path, text, key):
    f = tmp_path / "car.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_params(f)
    assert err.value.path == str(f) and err.value.position == key
    assert "outside the physical range" in err.value.problem


def test_negative_products_of_inertia_and_range_limits_are_accepted(tmp_path):
    f = tmp_path / "car.toml"
    f.write_text("[mounts]\ninertia = [6.0, 9.0, 8.0, -0.3, -0.2, 0.4]\n"
                 "[clutch]\nmu_kinetic = 0.02\nmu_static = 0.02\n"
                 "[numerics]\nstep = 1e-7\n", encoding="utf-8")
    p = load_params(f)
    assert p.mounts.inertia[3] == -0.3 and p.clutch.mu_kinetic == 0.02
    assert p.numerics.step == 1e-7


def test_a_preset_out_of_range_is_refused_too(tmp_path):
    text = DEFAULT_PRESET.read_text(encoding="utf-8").replace(
        "mass = 1230.0", "mass = 0.0", 1)
    f = tmp_path / "preset.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match="key body.mass"):
        load_params(preset=f)


def test_cli_simulate_exits_2_before_simulating(tmp_path, monkeypatch, capsys):
    import dctval.model.simulate as simulate

    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated with impossible parameters")

    monkeypatch.setattr(simulate, "simulate", must_not_run)
    f = tmp_path / "car.toml"
    f.write_text("[numerics]\nstep = 0\n", encoding="utf-8")
    assert main(["simulate", "--scenario", "flat", "--params", str(f)]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith(f"error: {f}:key numerics.step: 0") and "\n" not in line
