"""Where numba caches dctval's compiled kernels, and when that cache is stale.

numba's own ``cache=True`` writes its index and machine code into ``__pycache__`` beside the
source, inside the installed package (read-only in many installs), and checks only the source
file of the cached function itself: a kernel that calls a kernel of another module would keep
stale machine code when that other module changes. So each family of dctval's kernels (the
model's, the BLF reader's, the ISO 18571 metric's) is cached in one folder of the user's cache
named after **one digest of its sources** (:func:`sources_digest`: names and bytes of the
given files, or of every ``*.py`` under a folder): any edit of any of them moves the cache to a
fresh folder, with no hand-kept list of which module calls which::

    $NUMBA_CACHE_DIR/dctval/<name>-<digest>-<source folder hash>/   if NUMBA_CACHE_DIR is set
    $XDG_CACHE_HOME/dctval/<name>-<digest>-<source folder hash>/    else, if XDG_CACHE_HOME is set
    ~/.cache/dctval/<name>-<digest>-<source folder hash>/           else

falling back to the system temporary folder when that is not writable. The source-folder hash
keeps two checkouts with the same sources from overwriting each other's index (numba keys its
index by the file's modification time). Folders of older digests of the same family and
checkout are deleted when a new one is made.

:func:`install` registers a locator (:func:`locator_class`) in front of numba's own; it answers
only for functions defined in its family's sources and leaves every other numba user alone. A
module with kernels calls it *before* its first ``@njit(cache=True)``::

    from numba import njit
    from dctval.core.kernel_cache import install
    install("io", [Path(__file__)])

numba is imported only by :func:`locator_class` and :func:`install`, so importing this module
costs nothing (``dctval --help`` imports no numba).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["cache_folder", "cache_root", "chosen_folder", "install", "locator_class",
           "sources_digest"]

#: A family's sources: a folder (every ``*.py`` under it) or a list of files.
Sources = Path | str | Sequence[Path | str]


def _files(sources: Sources) -> tuple[Path, list[Path]]:
    """(the folder that names the checkout, the source files in a fixed order)."""
    if isinstance(sources, (str, os.PathLike)):
        folder = Path(sources).resolve()
        files = [p for p in sorted(folder.rglob("*.py")) if "__pycache__" not in p.parts]
        return folder, files
    files = sorted(Path(p).resolve() for p in sources)
    if not files:
        raise ValueError("a kernel family needs at least one source file")
    return files[0].parent, files


def sources_digest(sources: Sources) -> str:
    """SHA-256 over the sources (each file's name relative to their folder, and its bytes)."""
    folder, files = _files(sources)
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.relative_to(folder).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def cache_root(environ: dict | None = None) -> Path:
    """The user cache folder of dctval: ``$NUMBA_CACHE_DIR/dctval``, ``$XDG_CACHE_HOME/dctval``
    or ``~/.cache/dctval``."""
    env = os.environ if environ is None else environ
    if env.get("NUMBA_CACHE_DIR"):
        return Path(env["NUMBA_CACHE_DIR"]) / "dctval"
    if env.get("XDG_CACHE_HOME"):
        return Path(env["XDG_CACHE_HOME"]) / "dctval"
    return Path.home() / ".cache" / "dctval"


def _folder_key(folder: Path) -> str:
    return hashlib.sha1(str(folder).encode()).hexdigest()[:10]


def cache_folder(name: str, sources: Sources, root: Path | str | None = None) -> Path:
    """The cache folder of the family ``name`` with these sources under ``root``
    (:func:`cache_root`)."""
    root = cache_root() if root is None else Path(root)
    folder, _ = _files(sources)
    return root / f"{name}-{sources_digest(sources)[:20]}-{_folder_key(folder)}"


_CHOSEN: dict[str, Path] = {}


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def prune(current: Path) -> None:
    """Delete the folders of older digests of the same family and checkout beside ``current``."""
    name, _, key = current.name.rpartition("-")
    family = name.rpartition("-")[0]
    for other in current.parent.glob(f"{family}-*-{key}"):
        if other != current and other.is_dir() and other.name.count("-") == \
                current.name.count("-"):
            shutil.rmtree(other, ignore_errors=True)


def chosen_folder(name: str, sources: Sources) -> Path:
    """The family's cache folder for this process (chosen once: user cache, else temp)."""
    if name not in _CHOSEN:
        path = cache_folder(name, sources)
        if not _writable(path):
            path = cache_folder(name, sources,
                                Path(tempfile.gettempdir()) / f"dctval-{os.getuid()}")
            _writable(path)
        prune(path)
        _CHOSEN[name] = path
    return _CHOSEN[name]


_LOCATORS: dict[str, type] = {}


def locator_class(name: str, sources: Sources) -> type:
    """The numba cache locator of the family ``name`` (one class per name, made once).

    It answers for the functions defined in ``sources`` (a folder: any file in it, not in its
    subfolders; a list: those files) with :func:`chosen_folder`, and for no other function.
    """
    if name in _LOCATORS:
        return _LOCATORS[name]
    from numba.core import caching

    folder, files = _files(sources)
    whole_folder = isinstance(sources, (str, os.PathLike))
    covered = set(files)

    def covers(py_file: str) -> bool:
        try:
            path = Path(py_file).resolve()
        except OSError:
            return False
        return path.parent == folder if whole_folder else path in covered

    class KernelCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        __doc__ = f"numba cache locator of dctval's {name!r} kernels (see kernel_cache)."

        def __init__(self, py_func: Any, py_file: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(chosen_folder(name, sources))

        def get_cache_path(self) -> str:
            return self._cache_path

        @classmethod
        def from_function(cls, py_func: Any, py_file: str):
            if not covers(py_file):
                return None
            return super().from_function(py_func, py_file)

    KernelCacheLocator.__name__ = KernelCacheLocator.__qualname__ = (
        f"{name.title()}KernelCacheLocator")
    _LOCATORS[name] = KernelCacheLocator
    return KernelCacheLocator


def install(name: str, sources: Sources) -> type:
    """Put the family's locator first in numba's locator chain (idempotent); returns it."""
    from numba.core import caching

    locator = locator_class(name, sources)
    classes = caching.CacheImpl._locator_classes
    if locator not in classes:
        classes.insert(0, locator)
    return locator
