"""Parameter loading: preset, user overrides, and errors that name the key."""

from __future__ import annotations

import pytest

from dctval.core.errors import InputError
from dctval.model.params import DEFAULT_PRESET
from dctval.model.params_toml import load_params


def test_preset_loads_with_sources_and_sha():
    p = load_params()
    assert p.gears.first.ratio == pytest.approx(3.5)
    assert p.gears.final1.ratio == pytest.approx(4.8)
    assert p.total_mass == pytest.approx(p.body.mass + p.mounts.mass + 2 * sum(
        p.suspension.unsprung_mass))
    assert p.source == (str(DEFAULT_PRESET),)
    assert len(p.sha256) == 64


def test_every_preset_value_has_a_comment():
    for line in DEFAULT_PRESET.read_text(encoding="utf-8").splitlines():
        text = line.strip()
        if "=" in text and not text.startswith(("#", "[")):
            assert "#" in text, f"preset value without a source or reason: {text}"


def test_user_toml_overrides_a_subset(tmp_path):
    f = tmp_path / "car.toml"
    f.write_text("[clutch]\nmu_kinetic = 0.28\nmu_static = 0.29\n"
                 "[gears.first]\nteeth_wheel = 42\n", encoding="utf-8")
    p = load_params(f)
    base = load_params()
    assert p.clutch.mu_kinetic == 0.28
    assert p.clutch.outer_radius == base.clutch.outer_radius
    assert p.gears.first.ratio == pytest.approx(3.0)
    assert p.gears.second == base.gears.second
    assert p.source[-1] == str(f) and p.sha256 != base.sha256


@pytest.mark.parametrize("text, key", [
    ("[dmf]\nstiffness = [172.0, -5.0, 20000.0]\n", "key dmf.stiffness[1]"),
    ("[clutch]\nmu_kinetick = 0.3\n", "key clutch.mu_kinetick"),
    ("[wheels]\nradius = 0.3\n", "key wheels"),
    ("[body]\nmass = \"heavy\"\n", "key body.mass"),
    ("[tyre]\nelements = 2.5\n", "key tyre.elements"),
    ("[gears.first]\ncontact_ratio = 2.4\n", "key gears.first.contact_ratio"),
    ("[mounts]\nstiffness = [[1.0, 2.0, 3.0]]\n", "key mounts.stiffness"),
])
def test_bad_values_name_the_key(tmp_path, text, key):
    f = tmp_path / "bad.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_params(f)
    assert key in str(err.value)
    assert str(f) in str(err.value)


def test_preset_with_missing_table_is_an_error(tmp_path):
    text = DEFAULT_PRESET.read_text(encoding="utf-8")
    start = text.index("[driveline]")
    end = text.index("[mounts]")
    f = tmp_path / "incomplete.toml"
    f.write_text(text[:start] + text[end:], encoding="utf-8")
    with pytest.raises(InputError, match="missing table \\[driveline\\]"):
        load_params(preset=f)


def test_syntax_error_and_missing_file(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[clutch\nmu = 1\n", encoding="utf-8")
    with pytest.raises(InputError, match="TOML syntax error"):
        load_params(f)
    with pytest.raises(InputError, match="not found"):
        load_params(tmp_path / "nope.toml")


def test_the_package_exports_the_loader_and_the_class():
    import dctval.model
    from dctval.model.params import VehicleParams

    assert dctval.model.load_params is load_params
    assert dctval.model.VehicleParams is VehicleParams
