"""The kernel cache of dctval's numba kernels (core/kernel_cache): in the user cache, per family."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import dctval
from dctval.core import kernel_cache

PACKAGE = Path(dctval.__file__).resolve().parent


def _under_package(path: Path) -> bool:
    path = path.resolve()
    return path == PACKAGE or PACKAGE in path.parents


def test_io_kernel_index_lands_in_the_user_cache(tmp_path) -> None:
    import can

    from dctval.io import blf_objects
    from dctval.io.readers import read_frames

    log = tmp_path / "one.blf"
    with can.BLFWriter(log) as writer:
        writer.on_message_received(can.Message(timestamp=1.0, arbitration_id=1, data=b"\1"))
    assert len(read_frames(log)) == 1  # the kernel has run: compiled or loaded, indexed
    folder = kernel_cache.chosen_folder("io", [Path(blf_objects.__file__)])
    assert folder.name.startswith("io-") and not _under_package(folder)
    cache = blf_objects.parse_objects._cache
    index = Path(cache._cache_file._index_path)
    assert index.parent.resolve() == folder.resolve()
    assert index.is_file()
    assert not _under_package(index)


def test_validate_kernels_use_their_own_family_folder() -> None:
    from dctval.validate import iso18571

    njitted = [f for f in vars(iso18571).values() if hasattr(f, "_cache")
               and hasattr(f._cache, "_cache_path")]
    assert njitted
    for kernel in njitted:
        path = Path(kernel._cache._cache_path)
        assert path.name.startswith("validate-") and not _under_package(path)


def test_a_family_answers_only_for_its_sources(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    source = tmp_path / "kernels.py"
    source.write_text("def f():\n    return 1\n")
    locator = kernel_cache.locator_class("testfamily", [source])

    def elsewhere():
        return 1

    assert locator.from_function(elsewhere, __file__) is None
    namespace: dict = {}
    exec(compile(source.read_text(), str(source), "exec"), namespace)
    found = locator.from_function(namespace["f"], str(source))
    assert found is not None
    assert Path(found.get_cache_path()) == kernel_cache.chosen_folder("testfamily", [source])
    assert Path(found.get_cache_path()).parent == tmp_path / "cache" / "dctval"


def test_the_digest_follows_every_source_file(tmp_path) -> None:
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("A = 1\n")
    b.write_text("B = 1\n")
    base = kernel_cache.sources_digest([a, b])
    b.write_text("B = 2\n")
    assert kernel_cache.sources_digest([a, b]) != base
    assert kernel_cache.cache_folder("x", [a, b], tmp_path).parent == tmp_path


def test_importing_the_module_imports_no_numba() -> None:
    code = ("import sys; import dctval.core.kernel_cache; "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"
