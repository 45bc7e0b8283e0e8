"""The one scenario-spec parser of every command (dctval.app.scenario_spec)."""

from __future__ import annotations

import pytest

from dctval.app.scenario_spec import parse_scenario_spec, split_names
from dctval.core.errors import InputError


@pytest.mark.parametrize("values, names", [
    (None, []), ("road-B", ["road-B"]), ("road-B+wet", ["road-B", "wet"]),
    (["road-B", "wet"], ["road-B", "wet"]), (["road-B+wet", "slope-3"],
                                              ["road-B", "wet", "slope-3"]),
    ("road-B,wet", ["road-B", "wet"]), (" road-B + wet ", ["road-B", "wet"]),
])
def test_split(values, names):
    assert split_names(values) == names


def test_a_file_with_plus_in_its_name_stays_whole(tmp_path):
    path = tmp_path / "b+wet.toml"
    path.write_text('[scenario]\nnames = ["road-B", "wet"]\n', encoding="utf-8")
    spec = parse_scenario_spec([str(path)])
    assert spec.names == (str(path),)
    assert spec.resolve().road_class == "B"


def test_combined_equals_repeated():
    a = parse_scenario_spec("road-B+wet").resolve()
    b = parse_scenario_spec(["road-B", "wet"]).resolve()
    assert a == b and a.road_class == "B" and a.surface == "wet"


def test_auto_only_where_a_log_is_compared_and_alone():
    assert parse_scenario_spec("auto", allow_auto=True).auto
    with pytest.raises(InputError, match="only for commands that compare a log"):
        parse_scenario_spec("auto")
    with pytest.raises(InputError, match="cannot be combined"):
        parse_scenario_spec(["auto", "wet"], allow_auto=True)


def test_errors_name_the_option_and_the_bad_name():
    with pytest.raises(InputError) as exc:
        parse_scenario_spec("road-B+bogus")
    assert exc.value.position == "--scenario" and "'bogus'" in exc.value.problem
    with pytest.raises(InputError, match="conflict"):
        parse_scenario_spec("road-B+road-C")
