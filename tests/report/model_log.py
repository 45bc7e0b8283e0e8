"""A launch log made here: the model's launch encoded with the rig DBC, as the rig logs it."""

from __future__ import annotations

from pathlib import Path

#: Start of the log [s, POSIX]: 2024-06-12 09:30 UTC.
START = 1718184600.0


def write_model_launch_log(path: Path, duration: float = 2.5, scenario: str = "flat",
                           seed: int = 3) -> Path:
    """Simulate ``duration`` s of the bundled preset and write it as a log at ``path``."""
    from dctval.core.channels import load_channel_map
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log
    from dctval.model.simulate import simulate

    rec = simulate(scenario, duration=duration, seed=0, progress=False)
    frames = encode_recording(rec, load_dbc(default_dbc()),
                              load_channel_map(default_channel_map()), seed=seed,
                              start_time=START)
    write_log(frames, path)
    return path


def write_tolerances(path: Path, iso: str) -> Path:
    """A tolerance file overriding every criterion.

    ``iso="pass"``: every limit unreachable to miss (all pass); ``iso="warn"``: KPIs and
    spectra pass, the ISO 18571 ratings warn (pass limit 1, the perfect rating no real
    comparison reaches; warn limit 0).
    """
    from dctval.validate.tolerances import default_tolerances

    groups: dict[str, list[str]] = {}
    for key, tol in default_tolerances().items():
        group, _, name = key.partition(".")
        if tol.mode == "min":
            limits = "pass = 0.0, warn = 0.0" if iso == "pass" else "pass = 1.0, warn = 0.0"
        else:
            limits = "pass = 1e9, warn = 1e9"
        groups.setdefault(group, []).append(f"{name} = {{ {limits} }}")
    path.write_text("".join(f"[{g}]\n" + "\n".join(lines) + "\n" for g, lines in groups.items()),
                    encoding="utf-8")
    return path
