"""The one parser of scenario specifications, used by every command.

A specification is what a user types after ``--scenario`` (repeatable) or as the names of
``dctval scenarios``: named scenarios and/or scenario TOML files, several combined either by
repeating the option or by joining with ``+`` (``road-B+wet``; ``,`` is accepted too), and, for
the commands that compare a log, ``auto`` (infer from the log). Examples, all equal::

    --scenario road-B --scenario wet
    --scenario road-B+wet
    dctval scenarios road-B+wet
    dctval scenarios road-B wet

:func:`parse_scenario_spec` splits and checks the spec before any work is done: an unknown
name or a conflict is one :class:`~dctval.core.errors.InputError` naming the option.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dctval.core.errors import InputError

__all__ = ["ScenarioSpec", "parse_scenario_spec", "split_names"]


@dataclass(frozen=True)
class ScenarioSpec:
    """A checked scenario specification.

    Attributes
    ----------
    names
        Scenario names and TOML file paths in the order given (empty for ``auto``/none).
    auto
        The user asked for inference from the log (``auto``).
    """

    names: tuple[str, ...] = ()
    auto: bool = False

    @property
    def given(self) -> bool:
        """Whether scenarios were named (not inferred, not left to a sidecar)."""
        return bool(self.names)

    def label(self) -> str:
        """The combination as one word: ``road-B+wet`` (``auto`` when inferred)."""
        return "+".join(self.names) if self.names else ("auto" if self.auto else "")

    def resolve(self, seed: int = 0) -> Any:
        """The :class:`~dctval.model.scenarios.Scenario` these names combine to."""
        from dctval.model.scenarios import resolve_scenario

        return resolve_scenario(list(self.names), seed=seed)


def split_names(values: str | Sequence[str] | None) -> list[str]:
    """The names of a spec: each value split at ``+`` and ``,``, blanks dropped.

    A value naming an existing file (or ending in ``.toml``) is kept whole, so that a path
    with a ``+`` in it still works.
    """
    if values is None:
        return []
    if isinstance(values, (str, Path)):
        values = [str(values)]
    names: list[str] = []
    for value in values:
        text = str(value).strip()
        if text.endswith(".toml") or Path(text).is_file():
            names.append(text)
            continue
        names += [n.strip() for part in text.split(",") for n in part.split("+") if n.strip()]
    return names


def parse_scenario_spec(values: str | Sequence[str] | None, *, allow_auto: bool = False,
                        option: str = "--scenario", check: bool = True) -> ScenarioSpec:
    """Split and check a scenario specification.

    Parameters
    ----------
    values
        What the user gave: ``None``, one string or the list of a repeated option.
    allow_auto
        Whether ``auto`` (infer from the log) is allowed; it must then stand alone.
    option
        How the user gave it, for the error message (``--scenario``, ``scenario``).
    check
        Resolve the names now, so that an unknown name or a conflict fails before any work.

    Raises
    ------
    InputError
        ``auto`` where not allowed or combined with names; an unknown name (naming it); two
        names that conflict; a bad scenario file (naming the file and line).
    """
    names = split_names(values)
    if "auto" in names:
        if not allow_auto:
            raise InputError(None, "'auto' (infer from the log) is only for commands that "
                             "compare a log", option)
        if len(names) > 1:
            raise InputError(None, "'auto' cannot be combined with other scenarios", option)
        return ScenarioSpec((), auto=True)
    spec = ScenarioSpec(tuple(names))
    if check and names:
        _check(spec, option)
    return spec


def _check(spec: ScenarioSpec, option: str) -> None:
    """Resolve ``spec``; an error (which names the bad scenario) is labelled ``option``."""
    from dctval.model.scenarios import resolve_scenario

    try:
        resolve_scenario(list(spec.names))
    except InputError as exc:
        if exc.path is not None:
            raise                          # a scenario file's own error: file, key and line
        raise InputError(None, exc.problem, option) from None
