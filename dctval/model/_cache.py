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
The mechanism is :mod:`dctval.core.kernel_cache` (the BLF reader's and the ISO 18571 metric's
kernels use it too); this module is the model's family of it, ``"model"``.
"""

from __future__ import annotations

from pathlib import Path

from dctval.core import kernel_cache
from dctval.core.kernel_cache import cache_root

__all__ = ["ModelCacheLocator", "cache_folder", "cache_root", "chosen_folder", "install",
           "sources_digest"]

_HERE = Path(__file__).resolve().parent
_NAME = "model"


def sources_digest(folder: Path | str = _HERE) -> str:
    """SHA-256 over every Python source under ``folder`` (relative name and bytes), in order."""
    return kernel_cache.sources_digest(Path(folder))


def cache_folder(root: Path | None = None, folder: Path = _HERE) -> Path:
    """The cache folder of the model sources in ``folder`` under ``root`` (:func:`cache_root`)."""
    return kernel_cache.cache_folder(_NAME, Path(folder), root)


def chosen_folder() -> Path:
    """The model's cache folder for this process (chosen once: user cache, else temp)."""
    return kernel_cache.chosen_folder(_NAME, _HERE)


_prune = kernel_cache.prune

#: numba cache locator of the functions defined in ``dctval/model`` (see module doc).
ModelCacheLocator = kernel_cache.locator_class(_NAME, _HERE)


def install() -> None:
    """Put :class:`ModelCacheLocator` first in numba's locator chain (idempotent)."""
    kernel_cache.install(_NAME, _HERE)
