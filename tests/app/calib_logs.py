"""Launch logs with known parameters: the model's launch with scaled parameters, encoded with
the rig DBC as the rig logs it (the known answers of the calibration tests)."""

from __future__ import annotations

from pathlib import Path

#: Start of the logs [s, POSIX]: 2024-06-12 09:30 UTC.
START = 1718184600.0


def write_known_log(path: Path, factors: dict[str, float], *, duration: float = 2.5,
                    scenario: str = "flat", drop_messages: tuple[str, ...] = (),
                    seed: int = 3) -> Path:
    """Simulate ``duration`` s of the preset with ``factors`` (pattern → factor) applied and
    write it as a CAN log at ``path``; the DBC messages in ``drop_messages`` are not sent (a
    car without that ECU)."""
    import numpy as np

    from dctval.app.calibrate_problem import FreeParameter, apply_factors, resolve_free
    from dctval.core.channels import load_channel_map
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log
    from dctval.model.params_toml import load_params
    from dctval.model.simulate import simulate

    base = load_params()
    free = resolve_free(base, [FreeParameter(k) for k in factors])
    params = apply_factors(base, free, list(factors.values()))
    rec = simulate(scenario, params, duration=duration, seed=0, progress=False)
    dbc = load_dbc(default_dbc())
    frames = encode_recording(rec, dbc, load_channel_map(default_channel_map()), seed=seed,
                              start_time=START)
    if drop_messages:
        ids = [dbc.get_message_by_name(name).frame_id for name in drop_messages]
        frames = frames.select(~np.isin(frames.arbitration_id, ids))
    write_log(frames, path)
    return path
