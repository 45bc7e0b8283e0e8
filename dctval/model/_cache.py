"""Where numba caches the model's compiled kernels, and when that cache is stale.

numba's ``cache=True`` checks only the source file of the cached function itself; a kernel
that calls a kernel of another module (the right-hand side calls the tyre, road, surface,
engine … kernels, and the integrator inlines the right-hand side) would keep stale machine
code when that other module changes. So the model's kernels are cached in a folder named
after **one digest of every model source** (:func:`sources_digest`: every ``*.py`` under
``dctval/model``, names and bytes): any edit of any model file moves the cache to a fresh
folder, with no hand-kept list of which module calls which.

The folder lives in the user's cache, never inside the installed package (read-only in many
installs)::

    $NUMBA_CACHE_DIR/dctval/model-<digest>-<source folder hash>/   if NUMBA_CACHE_DIR is set
    $XDG_CACHE_HOME/dctval/model-<digest>-<source folder hash>/    else, if XDG_CACHE_HOME is set
    ~/.cache/dctval/model-<digest>-<source folder hash>/           else

falling back to the system temporary folder when that is not writable. The source-folder hash
keeps two checkouts with the same sources from overwriting each other's index (numba keys its
index by the file's modification time). Folders of older digests of the same checkout are
deleted when a new one is made.

:func:`install` registers :class:`ModelCacheLocator` in front of numba's own locators; it
answers only for functions defined in ``dctval/model`` and leaves every other numba user alone.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

from numba.core import caching

_HERE = Path(__file__).resolve().parent


def sources_digest(folder: Path | str = _HERE) -> str:
    """SHA-256 over every Python source under ``folder`` (relative name and bytes), in order."""
    folder = Path(folder)
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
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


def cache_folder(root: Path | None = None, folder: Path = _HERE) -> Path:
    """The cache folder of the model sources in ``folder`` under ``root`` (:func:`cache_root`)."""
    root = cache_root() if root is None else Path(root)
    return root / f"model-{sources_digest(folder)[:20]}-{_folder_key(folder)}"


_CHOSEN: dict[str, Path] = {}


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _prune(current: Path) -> None:
    """Delete the folders of older digests of the same checkout next to ``current``."""
    suffix = "-" + current.name.rsplit("-", 1)[1]
    for other in current.parent.glob("model-*" + suffix):
        if other != current and other.is_dir():
            shutil.rmtree(other, ignore_errors=True)


def chosen_folder() -> Path:
    """The model's cache folder for this process (chosen once: user cache, else temp)."""
    if "path" not in _CHOSEN:
        path = cache_folder()
        if not _writable(path):
            path = cache_folder(Path(tempfile.gettempdir()) / f"dctval-{os.getuid()}")
            _writable(path)
        _prune(path)
        _CHOSEN["path"] = path
    return _CHOSEN["path"]


class ModelCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """numba cache locator of the functions defined in ``dctval/model`` (see module doc)."""

    def __init__(self, py_func, py_file) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(chosen_folder())

    def get_cache_path(self) -> str:
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            inside = Path(py_file).resolve().parent == _HERE
        except OSError:
            return None
        if not inside:
            return None
        return super().from_function(py_func, py_file)


def install() -> None:
    """Put :class:`ModelCacheLocator` first in numba's locator chain (idempotent)."""
    classes = caching.CacheImpl._locator_classes
    if ModelCacheLocator not in classes:
        classes.insert(0, ModelCacheLocator)
