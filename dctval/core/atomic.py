"""Atomic outputs: one file, and a whole set of files, so that no reader sees a torn write.

One file
    :func:`atomic_path` yields a temporary path in the target's own folder; when the block
    ends normally the file is flushed to disk and renamed over the target with
    :func:`os.replace` (atomic on POSIX and Windows); on any exception it is deleted and the
    target is left as it was. :func:`write_text` and :func:`write_bytes` wrap it.

A set of files (a report folder)
    :func:`plan_output_dir` checks the output folder before any work is done and
    :meth:`OutputPlan.stage` yields a sibling staging folder to write the set into. When the
    block ends normally the completion marker :data:`MARKER` (``dctval-run.json``: what
    wrote the set, when, and the SHA-256 of every file) is written last, and the staging
    folder replaces the output folder in one step: Linux ``renameat2(RENAME_EXCHANGE)``
    swaps the two folders atomically; elsewhere the old folder is renamed aside and the new
    one renamed in (a reader then sees the old set, no folder, or the new set — never a mix).
    On an exception the staging folder is deleted and the previous set is untouched.

Overwriting
    An existing output folder is replaced only when it is dctval's: it holds the marker (or,
    from dctval versions before the marker, only dctval's own file names). Its earlier run is
    replaced with ``force``, or with a note when the folder is the default ``reports/`` (or a
    folder directly in it); otherwise that is an :class:`~dctval.core.errors.InputError`, as
    is any folder holding other files. The default ``reports/`` may hold other files (the
    repository's ``reports/README.md``): they are copied into the new set, never lost.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import re
import secrets
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.encoding import dumps
from dctval.core.errors import InputError

__all__ = ["MARKER", "DEFAULT_OUTPUT_DIR", "OutputPlan", "atomic_path", "is_dctval_dir",
           "plan_output_dir", "target_of", "write_bytes", "write_text"]

#: The completion marker of an output set, written last.
MARKER = "dctval-run.json"
#: The default output folder of ``dctval compare`` and ``dctval report`` (relative to the
#: working directory).
DEFAULT_OUTPUT_DIR = "reports"
#: File names dctval writes into an output folder (a folder holding only these, and
#: sub-folders of the same kind, is dctval's even without a marker).
KNOWN_OUTPUTS = frozenset({MARKER, "report.html", "report.json", "junit.xml", "summary.md",
                           "index.html", "plotly.min.js"})
#: The per-launch static figures of a report (``launch1.png`` …).
_LAUNCH_PNG = re.compile(r"^launch\d+\.png$")
_STAGING = re.compile(r"^\.(?P<name>.+)\.dctval-(?:staging|old)-(?P<pid>\d+)-[0-9a-f]+$")


def _token() -> str:
    return f"{os.getpid()}-{secrets.token_hex(4)}"


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | PathLike[str], *, durable: bool = True) -> Iterator[Path]:
    """A temporary path next to ``path``, renamed onto ``path`` when the block succeeds.

    The temporary name keeps the suffix (``.run1.blf.<pid>-<hex>.partial.blf``), so writers
    that choose a format by suffix still work. ``durable`` flushes the file to disk before
    the rename, so that after a crash the target is the old or the new file, whole.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{_token()}.partial{path.suffix}")
    try:
        yield tmp
        if durable:
            _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def target_of(tmp: str | PathLike[str]) -> Path:
    """The path an :func:`atomic_path` temporary will become (``tmp`` itself when it is none):
    for writers that record their own file name inside the file (PEAK TRC headers)."""
    tmp = Path(tmp)
    m = re.fullmatch(r"\.(?P<name>.+)\.\d+-[0-9a-f]+\.partial(?:\.[^.]*)?", tmp.name)
    if m and (not tmp.suffix or m.group("name").endswith(tmp.suffix)):
        return tmp.with_name(m.group("name"))
    return tmp


def write_bytes(path: str | PathLike[str], data: bytes, *, durable: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path, durable=durable) as tmp:
        tmp.write_bytes(data)


def write_text(path: str | PathLike[str], text: str, *, encoding: str = "utf-8",
               durable: bool = True) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_path`)."""
    write_bytes(path, text.encode(encoding), durable=durable)


def _known_output(name: str) -> bool:
    return name in KNOWN_OUTPUTS or bool(_LAUNCH_PNG.match(name))


def is_dctval_dir(path: str | PathLike[str]) -> bool:
    """Whether ``path`` is a folder of dctval outputs: it holds the marker, or only dctval's
    own file names and sub-folders of the same kind (outputs of versions before the marker).
    """
    path = Path(path)
    if not path.is_dir() or path.is_symlink():
        return False
    if (path / MARKER).is_file():
        return True
    entries = list(path.iterdir())
    return bool(entries) and all(
        (e.is_file() and _known_output(e.name)) or (e.is_dir() and is_dctval_dir(e))
        for e in entries)


def is_default_output_dir(path: str | PathLike[str]) -> bool:
    """Whether ``path`` is the default ``reports/`` or a folder directly in it."""
    target = Path(path).resolve()
    default = Path(DEFAULT_OUTPUT_DIR).resolve()
    return target == default or target.parent == default


def _earlier_run(path: Path) -> str:
    """`` (written <created> by <command>)`` from a folder's marker, if readable."""
    try:
        info = json.loads((path / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return ""
    parts = [f"written {info['created']}" if info.get("created") else "",
             f"by {info['command']!r}" if info.get("command") else ""]
    text = " ".join(p for p in parts if p)
    return f" ({text})" if text else ""


@dataclass
class OutputPlan:
    """Where an output set goes and what happens to what is there (:func:`plan_output_dir`).

    Attributes
    ----------
    final
        The output folder.
    note
        ``"replacing the earlier run in …"`` when an earlier dctval run is replaced without
        ``force`` (the default folder), else ``None``.
    keep
        Names of entries in ``final`` that are not dctval's and are copied into the new set
        (only in the default folder).
    """

    final: Path
    note: str | None = None
    keep: list[str] = field(default_factory=list)

    @contextlib.contextmanager
    def stage(self, marker: dict[str, Any] | None = None) -> Iterator[Path]:
        """A fresh staging folder next to :attr:`final`; on success it becomes ``final``.

        ``marker`` is written into :data:`MARKER` (with ``created`` and the ``files``'
        SHA-256 added) after the block's writes and before the switch.
        """
        final = self.final
        parent = final.parent
        parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(parent, final.name)
        staging = parent / f".{final.name}.dctval-staging-{_token()}"
        staging.mkdir()
        try:
            yield staging
            for name in self.keep:
                src = final / name
                if src.is_dir() and not src.is_symlink():
                    shutil.copytree(src, staging / name, symlinks=True)
                elif src.exists() or src.is_symlink():
                    shutil.copy2(src, staging / name, follow_symlinks=False)
            _write_marker(staging, marker or {})
            _switch(staging, final)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise


def plan_output_dir(final: str | PathLike[str], *, force: bool = False,
                    default: bool | None = None) -> OutputPlan:
    """Check the output folder ``final`` before any work; what writing there will replace.

    Parameters
    ----------
    final
        The output folder (it may not exist yet).
    force
        Replace an earlier dctval run there without a note.
    default
        Whether ``final`` is the default output folder (replaced with a note; foreign files
        kept). ``None``: :func:`is_default_output_dir`.

    Raises
    ------
    InputError
        ``final`` is a file, a folder holding files that are not dctval's (outside the
        default folder), or holds an earlier run and neither ``force`` nor ``default``.
    """
    final = Path(final)
    if default is None:
        default = is_default_output_dir(final)
    if final.exists() and not final.is_dir():
        raise InputError(final, "the output folder is a file; choose a folder with -o")
    if final.is_symlink():
        raise InputError(final, "the output folder is a symbolic link; give its target")
    entries = sorted(final.iterdir()) if final.is_dir() else []
    ours = [e for e in entries if (e.is_file() and _known_output(e.name))
            or (e.is_dir() and is_dctval_dir(e))]
    foreign = [e for e in entries if e not in ours]
    if foreign and not default:
        raise InputError(final, f"not a dctval output folder (it holds {foreign[0].name!r}"
                         f"{' and more' if len(foreign) > 1 else ''}); refusing to replace it: "
                         "choose a new or empty folder with -o")
    note = None
    if ours:
        earlier = _earlier_run(final)
        if not force and not default:
            raise InputError(final, f"holds the outputs of an earlier dctval run{earlier}; "
                             "pass --force to replace them, or choose another folder with -o")
        if not force:
            note = f"replacing the earlier run in {final}{earlier}"
    return OutputPlan(final, note, [e.name for e in foreign])


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _write_marker(staging: Path, marker: dict[str, Any]) -> None:
    """The completion marker: ``marker``'s fields, ``created`` and every file's SHA-256."""
    files = {p.relative_to(staging).as_posix(): {"bytes": p.stat().st_size,
                                                 "sha256": _sha256(p)}
             for p in sorted(staging.rglob("*")) if p.is_file() and p.name != MARKER}
    data = {"created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"), **marker,
            "complete": True, "files": files}
    write_text(staging / MARKER, dumps(data) + "\n")


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically with Linux ``renameat2(RENAME_EXCHANGE)``; ``False`` where
    that is not available (other systems, old C libraries, file systems without it)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def _switch(staging: Path, final: Path) -> None:
    """Make ``staging`` the folder ``final``; delete the set it replaces."""
    if not final.exists():
        os.rename(staging, final)
        return
    if _exchange(staging, final):
        shutil.rmtree(staging, ignore_errors=True)     # it now holds the replaced set
        return
    old = final.parent / f".{final.name}.dctval-old-{_token()}"
    os.rename(final, old)
    os.rename(staging, final)
    shutil.rmtree(old, ignore_errors=True)


def _remove_stale(parent: Path, name: str) -> None:
    """Delete staging / replaced folders of ``name`` left by dctval processes that died
    (POSIX only: there ``kill(pid, 0)`` asks whether a process lives)."""
    if os.name != "posix":
        return
    for entry in parent.glob(f".{glob_escape(name)}.dctval-*"):
        m = _STAGING.match(entry.name)
        if not m or m.group("name") != name or not entry.is_dir():
            continue
        pid = int(m.group("pid"))
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(entry, ignore_errors=True)
        except (PermissionError, OSError):
            continue


def glob_escape(text: str) -> str:
    """``text`` with glob's special characters escaped."""
    import glob

    return glob.escape(text)
