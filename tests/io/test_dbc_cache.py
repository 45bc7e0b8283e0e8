"""The cached decoding view of a DBC: it decodes exactly as the cantools database, and the
cache is keyed, robust and never holds a DBC with an error."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cantools.database import Database
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_decode_properties import _frames, messages

from dctval.core.errors import InputError
from dctval.io import dbc as dbc_module
from dctval.io import dbc_cache
from dctval.io.dbc import load_dbc
from dctval.io.dbc_cache import DbcView, _from_json, _to_json, load_decoding_dbc, snapshot
from dctval.io.decode import decode
from dctval.io.readers import read_frames

REPO = Path(__file__).resolve().parents[2]
RIG_DBC = REPO / "dbc" / "dctval_rig.dbc"
PRODUCTION_DBC = REPO / "dbc" / "production_dct.dbc"


@pytest.fixture
def cache_dir(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache" / "dbc"
    monkeypatch.setattr(dbc_cache, "cache_folder", lambda: folder)
    return folder


def _same_recordings(a, b) -> None:
    assert a.names == b.names
    for name in a.names:
        x, y = a[name], b[name]
        assert np.array_equal(x.t, y.t)
        assert np.asarray(x.values).dtype == np.asarray(y.values).dtype, name
        assert np.array_equal(np.asarray(x.values), np.asarray(y.values), equal_nan=True), name
        assert x.unit == y.unit and x.choices == y.choices and x.source == y.source
        if x.out_of_range is None:
            assert y.out_of_range is None
        else:
            assert np.array_equal(x.out_of_range, y.out_of_range)
    assert a.metadata.counts == b.metadata.counts
    assert a.metadata.extra["dlc_mismatch"] == b.metadata.extra["dlc_mismatch"]


@pytest.mark.slow
@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(message=messages(), data=st.data())
def test_view_decodes_as_the_cantools_database(message, data):
    """Random layouts (both byte orders, signed, IEEE floats, integer and float scaling,
    ranges, multiplexers nested and extended, FD): the view after its JSON round trip gives
    the same values, dtypes, range flags and counts as the database it was taken from."""
    n = data.draw(st.integers(1, 10))
    payloads = []
    for _ in range(n):
        size = data.draw(st.integers(0, message.length)) if data.draw(st.booleans()) \
            else message.length
        payloads.append(data.draw(st.binary(min_size=size, max_size=size)))
    db = Database(messages=[message], strict=False)
    view = _from_json(_to_json(snapshot(db)), [])
    frames = _frames(message, payloads)
    _same_recordings(decode(frames, db), decode(_frames(message, payloads), view))


@pytest.mark.parametrize("log, dbc", [
    ("launch_road_b.blf", RIG_DBC),
    ("production_dct_launch.blf", PRODUCTION_DBC),
])
def test_bundled_logs_decode_alike(log, dbc, cache_dir):
    """The bundled rig log and the production-shaped one (value tables, free-text units,
    frames shorter than the DBC's) decode identically through the cached view."""
    frames = read_frames(REPO / "logs_sample" / log)
    reference = decode(frames, load_dbc(dbc))
    load_decoding_dbc(dbc)                       # the miss writes the entry
    view = load_decoding_dbc(dbc)                # the hit reads it
    assert isinstance(view, DbcView)
    _same_recordings(reference, decode(read_frames(REPO / "logs_sample" / log), view))


def test_foreign_car_decodes_alike_with_its_map(tmp_path, cache_dir):
    """The community-DBC car (free-text units, a sign-flipped ESP acceleration, wheel speeds
    in rpm, a message one byte short), decoded with its channel map: the cache hit gives
    the recording of the cantools database, mapped quantities and their fixes included."""
    from foreign_car import write_foreign_car

    from dctval.core.channels import load_channel_map

    log, dbc, map_path = write_foreign_car(tmp_path)
    cmap = load_channel_map(map_path)
    reference = decode(read_frames(log), load_dbc(dbc), channel_map=cmap)
    load_decoding_dbc(dbc)
    view = load_decoding_dbc(dbc)
    assert isinstance(view, DbcView) and list(cache_dir.glob("*.json"))
    got = decode(read_frames(log), view, channel_map=cmap)
    _same_recordings(reference, got)
    assert reference.metadata.counts["frames_decoded"] > 0
    for quantity in ("engine_speed", "accel_x"):
        np.testing.assert_array_equal(got.quantity(quantity).values,
                                      reference.quantity(quantity).values)


def test_json_round_trip_keeps_ints_floats_and_tables():
    db = load_dbc(PRODUCTION_DBC)
    view = snapshot(db)
    back = _from_json(_to_json(view), view.dctval_sources)
    assert back == view
    tabled = [s for m in back.messages for s in m.signals if s.choices]
    assert tabled and all(isinstance(k, int) for s in tabled for k in s.choices)
    for m, ref in zip(back.messages, db.messages):
        for s, r in zip(m.signals, ref.signals):
            assert type(s.conversion.scale) is type(r.conversion.scale)
            assert type(s.conversion.offset) is type(r.conversion.offset)
            assert s.conversion.is_float == r.conversion.is_float


def test_hit_needs_no_parse_and_names_current_paths(tmp_path, cache_dir, monkeypatch):
    first = tmp_path / "a" / "car.dbc"
    first.parent.mkdir()
    first.write_bytes(PRODUCTION_DBC.read_bytes())
    view = load_decoding_dbc(first)
    assert len(list(cache_dir.glob("*.json"))) == 1
    copy = tmp_path / "b" / "car.dbc"       # the same bytes elsewhere: the same entry
    copy.parent.mkdir()
    copy.write_bytes(first.read_bytes())

    def no_parse(*args, **kwargs):
        raise AssertionError("parsed although cached")

    monkeypatch.setattr(dbc_module, "load_dbc", no_parse)
    again = load_decoding_dbc(copy)
    assert again.messages == view.messages
    assert again.dctval_sources == [(str(copy), dbc_module.file_sha256(copy))]


def test_changed_bytes_are_parsed_again(tmp_path, cache_dir):
    path = tmp_path / "rig.dbc"
    text = RIG_DBC.read_text()
    path.write_text(text)
    before = load_decoding_dbc(path)
    signal = before.messages[0].signals[0]
    old = f"({signal.scale:g},"
    assert old in text
    path.write_text(text.replace(old, "(0.25,", 1))
    after = load_decoding_dbc(path)
    assert after.messages[0].signals[0].scale == 0.25
    assert len(list(cache_dir.glob("*.json"))) == 2


@pytest.mark.parametrize("damage", [b"", b"{", b"[1, 2]", b'{"schema": 999}',
                                    b'{"schema": 1, "messages": [{"name": 3}]}',
                                    b'{"schema": 1, "messages": 5}', b"\xff\xfe\x00"])
def test_damaged_entry_is_parsed_and_rewritten(tmp_path, cache_dir, damage):
    path = tmp_path / "rig.dbc"
    path.write_bytes(RIG_DBC.read_bytes())
    good = load_decoding_dbc(path)
    (entry,) = cache_dir.glob("*.json")
    entry.write_bytes(damage)
    assert load_decoding_dbc(path) == good
    assert json.loads(entry.read_text())["schema"] == dbc_cache.SCHEMA


def test_a_dbc_with_an_error_is_never_cached(tmp_path, cache_dir):
    bad = tmp_path / "bad.dbc"
    bad.write_text(RIG_DBC.read_text().replace("BO_ ", "BO_ x", 1))
    for _ in range(2):
        with pytest.raises(InputError) as err:
            load_decoding_dbc(bad)
        assert "bad.dbc" in str(err.value)
    assert not list(cache_dir.glob("*.json")) if cache_dir.exists() else True
    with pytest.raises(InputError, match="not found"):
        load_decoding_dbc(tmp_path / "missing.dbc")


def test_disagreeing_dbcs_fail_through_the_cache_too(tmp_path, cache_dir):
    a = tmp_path / "a.dbc"
    b = tmp_path / "b.dbc"
    a.write_text(RIG_DBC.read_text())
    first = RIG_DBC.read_text().split("BO_ ", 2)[1].split(":", 1)[0]  # "<id> <name>"
    frame_id, name = first.split()
    b.write_text(RIG_DBC.read_text().replace(f"BO_ {frame_id} {name}:",
                                             f"BO_ {frame_id} Other{name}:", 1))
    for _ in range(2):
        with pytest.raises(InputError, match="disagree"):
            load_decoding_dbc([a, b])


def test_unwritable_cache_is_no_error(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setattr(dbc_cache, "cache_folder", lambda: blocker / "dbc")
    view = load_decoding_dbc(RIG_DBC)
    assert view.messages and view.dctval_sources[0][0] == str(RIG_DBC)


def test_warm_blf_decode_imports_no_cantools_python_can_or_pandas(tmp_path):
    """The start-up this cache exists for: a warm `dctval decode LOG.blf -o x.parquet`
    imports none of cantools, python-can (and its asammdf), pandas."""
    log = REPO / "logs_sample" / "launch_road_b.blf"
    code = ("import sys\nfrom dctval.cli import main\n"
            f"code = main(['decode', {str(log)!r}, '-o', sys.argv[1]])\n"
            "print(code, *sorted(m for m in ('cantools', 'can', 'asammdf', 'pandas', 'sympy')"
            " if m in sys.modules))\n")
    runs = []
    for k in range(2):
        out = subprocess.run([sys.executable, "-c", code, str(tmp_path / f"o{k}.parquet")],
                             capture_output=True, text=True, timeout=300, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        runs.append(out.stdout.strip().splitlines()[-1])
    assert runs[1] == "0", runs
