"""The one resolver of dctval's bundled files: DBCs, channel maps, presets, scenario examples,
report templates and default tolerances.

Every module that needs a bundled file asks here, so a checkout (``dbc/`` beside the package)
and an installed wheel (``dctval/dbc``) resolve the same way everywhere.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent.parent

#: File name of the bundled test-rig DBC and of its channel map.
RIG_DBC = "dctval_rig.dbc"
RIG_MAP = "dctval_rig.map.toml"


def bundled_dbc_dir() -> Path:
    """The folder of the bundled DBCs: ``dctval/dbc`` when installed, ``dbc/`` in a checkout."""
    for candidate in (_PACKAGE / "dbc", _PACKAGE.parent / "dbc"):
        if (candidate / RIG_DBC).is_file():
            return candidate
    return _PACKAGE.parent / "dbc"


def default_dbc() -> Path:
    """The bundled test-rig DBC."""
    return bundled_dbc_dir() / RIG_DBC


def default_channel_map() -> Path:
    """The channel map bundled with the test-rig DBC."""
    return bundled_dbc_dir() / RIG_MAP


def preset_dir() -> Path:
    """The folder of the model's parameter presets (``*.toml``)."""
    return _PACKAGE / "model" / "presets"


def scenario_examples_dir() -> Path:
    """The folder of the example scenario files."""
    return _PACKAGE / "model" / "scenarios"


def template_dir() -> Path:
    """The folder of the report templates (Jinja2)."""
    return _PACKAGE / "report" / "templates"


def default_tolerances_file() -> Path:
    """The bundled default tolerance file of ``compare``."""
    return _PACKAGE / "validate" / "default_tolerances.toml"
