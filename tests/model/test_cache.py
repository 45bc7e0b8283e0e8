"""The kernel cache: one digest of every model source names its folder in the user cache."""

from __future__ import annotations

import shutil
from pathlib import Path

import dctval.model
from dctval.model import _cache
from dctval.model._cache import (
    ModelCacheLocator,
    cache_folder,
    cache_root,
    chosen_folder,
    sources_digest,
)

MODEL = Path(dctval.model.__file__).resolve().parent


def test_editing_any_model_source_changes_the_digest(tmp_path):
    copy = tmp_path / "model"
    shutil.copytree(MODEL, copy, ignore=shutil.ignore_patterns("__pycache__"))
    base = sources_digest(copy)
    assert base == sources_digest(MODEL)
    sources = sorted(copy.glob("*.py"))
    # tire, road and surfaces are there too (tire's kernels call road and surfaces)
    assert {"tire.py", "road.py", "surfaces.py", "assembly.py"} <= {p.name for p in sources}
    seen = {base}
    for path in sources:
        original = path.read_bytes()
        path.write_bytes(original + b"\n# edited\n")
        digest = sources_digest(copy)
        assert digest not in seen, path.name
        seen.add(digest)
        path.write_bytes(original)
        assert sources_digest(copy) == base
    # a new module counts too, and the folder name follows the digest
    (copy / "backlash_extra.py").write_text("X = 1\n")
    assert sources_digest(copy) not in seen
    assert cache_folder(tmp_path, copy).name != cache_folder(tmp_path, MODEL).name


def test_cache_root_prefers_numba_then_xdg_then_home(tmp_path):
    assert cache_root({"NUMBA_CACHE_DIR": "/n", "XDG_CACHE_HOME": "/x"}) == Path("/n/dctval")
    assert cache_root({"XDG_CACHE_HOME": "/x"}) == Path("/x/dctval")
    assert cache_root({}) == Path.home() / ".cache" / "dctval"


def test_model_kernels_are_cached_outside_the_package():
    from dctval.model.assembly import rhs
    from dctval.model.tire import radial_spring_tire

    folder = chosen_folder()
    assert sources_digest()[:20] in folder.name
    for kernel in (rhs, radial_spring_tire):
        path = Path(kernel._cache._cache_path).resolve()
        assert path == folder.resolve()
        assert MODEL not in path.parents and path != MODEL


def test_locator_answers_only_for_model_functions(tmp_path):
    def elsewhere():
        return 1

    assert ModelCacheLocator.from_function(elsewhere, __file__) is None
    from dctval.model.assembly import rhs

    loc = ModelCacheLocator.from_function(rhs.py_func, str(MODEL / "assembly.py"))
    assert loc is not None and Path(loc.get_cache_path()) == chosen_folder()


def test_older_digest_folders_of_the_same_checkout_are_pruned(tmp_path):
    current = tmp_path / "model-aaaa-0123456789"
    old = tmp_path / "model-bbbb-0123456789"
    other_checkout = tmp_path / "model-bbbb-9876543210"
    for d in (current, old, other_checkout):
        d.mkdir()
    _cache._prune(current)
    assert current.is_dir() and not old.exists() and other_checkout.is_dir()
