"""The coupled longitudinal–vertical DCT launch model (the paper's eqs. 1–32).

Public entry points (imported lazily, so ``import dctval.model`` does not compile anything):

* :func:`simulate` — a launch in a driving scenario → :class:`~dctval.core.recording.Recording`;
* :func:`load_params`, :class:`VehicleParams` — parameters (bundled preset + user TOML);
* :class:`ReplayInputs`, :func:`replay_inputs_from_recording` — re-simulate a test with its inputs;
* :func:`modal_analysis` — modes of the linearised model.

Subsystems: :mod:`~dctval.model.engine`, :mod:`~dctval.model.dmf`, :mod:`~dctval.model.clutch`,
:mod:`~dctval.model.gears`, :mod:`~dctval.model.mounts`, :mod:`~dctval.model.body`,
:mod:`~dctval.model.tire`, :mod:`~dctval.model.wheel`, :mod:`~dctval.model.road`,
:mod:`~dctval.model.surfaces`, each declaring its states, parameter slots, outputs, energy
terms and stick–slip elements (:mod:`~dctval.model.declare`; the layout generated from them in
:mod:`~dctval.model.layout`); coupling in :mod:`~dctval.model.assembly`, integration in
:mod:`~dctval.model.integrate`, energy bookkeeping in :mod:`~dctval.model.energy`.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from dctval.model._cache import install as _install_cache

# the kernels are cached in the user's cache, in a folder named after one digest of every model
# source (numba's own cache does not see changes in called modules); before any kernel exists
_install_cache()

_EXPORTS = {
    "simulate": "dctval.model.simulate",
    "load_params": "dctval.model.params_toml",
    "VehicleParams": "dctval.model.params",
    "ReplayInputs": "dctval.model.control",
    "replay_inputs_from_recording": "dctval.model.control",
    "modal_analysis": "dctval.model.modal",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'dctval.model' has no attribute {name!r}")
