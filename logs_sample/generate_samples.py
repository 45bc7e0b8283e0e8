#!/usr/bin/env python3
"""Regenerate the synthetic sample recordings of logs_sample/, bit for bit, from a seed.

The four test conditions of the paper's validation, each driven by the *virtual test
vehicle* (dctval/model/virtual_vehicle.py; tolerances in virtual_vehicle.toml): the coupled
launch model with parameters scattered within their tolerances, a standstill before the
launch, accelerometer noise/bias/quantisation, then CAN encoding with the bundled rig DBC
(each message at its own cycle time with timing jitter, DBC quantisation).

    python logs_sample/generate_samples.py                 # all samples into logs_sample/
    python logs_sample/generate_samples.py --only wet -o /tmp/x

The same seed, duration and dctval version give byte-identical files (the ASC header date is
written in UTC: the script sets TZ=UTC for itself).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

#: Seed of the whole set; each sample adds its index.
SEED = 2024
#: Simulated time after the idle stretch [s].
DURATION = 4.0
#: Absolute start of the first test (2024-06-12 09:30:00 UTC); tests are 10 min apart.
START_TIME = 1718184600.0


@dataclass(frozen=True)
class Sample:
    """One sample recording: file stem, scenario names, extra formats, one-line description."""

    stem: str
    names: tuple[str, ...]
    formats: tuple[str, ...]
    description: str


SAMPLES = (
    Sample("launch_dry_asphalt", ("flat",), (".blf", ".asc", ".mf4"),
           "dry asphalt, straight smooth road"),
    Sample("launch_road_b", ("road-B",), (".blf",), "class-B random road (ISO 8608), dry"),
    Sample("launch_wet", ("wet",), (".blf",), "wet asphalt, smooth road"),
    Sample("launch_slope_10", ("slope-10",), (".blf",), "10 % uphill ramp, dry asphalt"),
)


def rig_signals(rec, test_number: int):
    """Raw rig signals that are not canonical quantities, as ``Message.Signal`` in SI.

    What the real ECUs put on the bus besides the mapped quantities: the ESP's own
    longitudinal acceleration, the seat-rail accelerometer, status bits and rig conditions.
    """
    from dctval.core.recording import Signal

    t = rec["accel_x"].t
    ax = rec["accel_x"].values
    ay = rec["accel_y"].values if "accel_y" in rec.names else np.zeros_like(ax)
    az = rec["accel_z"].values if "accel_z" in rec.names else np.zeros_like(ax)
    out = [
        Signal("ESP_2.ESP_LongAccel", t, ax, "m/s²"),
        Signal("ACC_Seat.ACC_Seat_X", t, ax, "m/s²"),
        Signal("ACC_Seat.ACC_Seat_Y", t, ay, "m/s²"),
        Signal("ACC_Seat.ACC_Seat_Z", t, az, "m/s²"),
        Signal("ACC_Body.ACC_Temperature", t[[0, -1]], np.array([24.0, 24.0]) + 273.15, "K"),
        Signal("RIG_Env.RIG_AmbientTemp", t[[0, -1]], np.array([18.0, 18.0]) + 273.15, "K"),
        Signal("RIG_Env.RIG_SupplyVoltage", t[[0, -1]], np.array([13.9, 13.9]), "V"),
        Signal("RIG_Env.RIG_TestNumber", t[[0, -1]], np.array([test_number] * 2, float), "1"),
    ]
    if "gear" in rec.names:
        g = rec["gear"]
        out.append(Signal("TCU_1.TCU_GearTarget", g.t, g.values, "1"))
    if "accelerator_pedal" in rec.names:
        p = rec["accelerator_pedal"]
        out.append(Signal("ENG_1.ENG_IdleActive", p.t, (p.values < 0.01).astype(float), "1"))
        out.append(Signal("RIG_Env.RIG_Trigger", p.t, (p.values >= 0.01).astype(float), "1"))
    if "slip_speed" in rec.names:
        s = rec["slip_speed"]
        active = (np.abs(s.values) > 1.0) & (s.t > 0.5)
        out.append(Signal("TCU_1.TCU_LaunchActive", s.t, active.astype(float), "1"))
    for name in ("crank_speed", "engine_crank_speed", "dmf_primary_speed"):
        if name in rec.names:
            c = rec[name]
            out.append(Signal("ENG_1.ENG_Speed", c.t, c.values, "rad/s"))
            break
    return out


def scenario_toml(sample: Sample, scenario) -> str:
    """The sidecar ``*.scenario.toml`` (format of dctval.model.scenarios.load_scenario)."""
    names = ", ".join(f'"{n}"' for n in sample.names)
    return (
        f"# The scenario the sample {sample.stem} was driven in (synthetic; see README.md).\n"
        "[scenario]\n"
        f"names = [{names}]\n"
        f"seed = {scenario.seed}\n"
        f'description = "{sample.description}"\n'
    )


def generate(sample: Sample, index: int, out_dir: Path, *, seed: int = SEED,
             duration: float = DURATION, formats: tuple[str, ...] | None = None,
             progress: bool | None = None) -> dict:
    """Simulate, encode and write one sample; returns a summary for the README."""
    from dctval.core.channels import load_channel_map
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log
    from dctval.model.scenarios import resolve_scenario
    from dctval.model.virtual_vehicle import load_virtual_vehicle, virtual_test_drive

    vehicle = load_virtual_vehicle(HERE / "virtual_vehicle.toml")
    scenario = resolve_scenario(list(sample.names))
    rec = virtual_test_drive(scenario, vehicle, seed=seed + index, duration=duration,
                             progress=progress)
    for sig in rig_signals(rec, index + 1):
        rec.add(sig)
    dbc = load_dbc(default_dbc())
    cmap = load_channel_map(default_channel_map())
    frames = encode_recording(rec, dbc, cmap, seed=seed + index, jitter=vehicle.jitter,
                              start_time=START_TIME + 600.0 * index, sampling="hold")
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for suffix in formats or sample.formats:
        path = out_dir / f"{sample.stem}{suffix}"
        write_log(frames, path)
        written.append(path)
    (out_dir / f"{sample.stem}.scenario.toml").write_text(scenario_toml(sample, scenario))
    messages = {k.split(".", 1)[1]: v for k, v in frames.report.counts.items()
                if k.startswith("frames.")}
    return {
        "stem": sample.stem, "files": [p.name for p in written], "frames": len(frames),
        "span": float(frames.timestamp[-1] - frames.timestamp[0]), "messages": messages,
        "factors": rec.metadata.extra["virtual_vehicle"]["factors"],
        "bias": rec.metadata.extra.get("sensor_bias", {}),
        "defaults": frames.report.counts.get("signals_default", 0),
    }


#: Sources whose change changes the samples (relative to the repository root).
SOURCE_GLOBS = ("dctval/model/**/*.py", "dctval/model/presets/*.toml", "dctval/io/encode.py",
                "dctval/io/writers.py", "dctval/core/channels.py", "dctval/core/recording.py",
                "dbc/dctval_rig.dbc", "dbc/dctval_rig.map.toml",
                "logs_sample/generate_samples.py", "logs_sample/virtual_vehicle.toml")


#: Libraries whose version changes the bytes written (float formatting, writers, numerics).
LIBRARIES = ("numpy", "numba", "python-can", "cantools", "asammdf")


def source_fingerprint(root: Path = HERE.parent) -> str:
    """SHA-256 over every source file of the samples (:data:`SOURCE_GLOBS`).

    A mismatch with ``MANIFEST.json`` means the committed samples are stale: the model,
    preset, DBC, encoder or this script changed since they were made.
    """
    import hashlib

    digest = hashlib.sha256()
    files = sorted({p for pattern in SOURCE_GLOBS for p in root.glob(pattern) if p.is_file()})
    for path in files:
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def library_versions() -> dict[str, str]:
    """Versions of :data:`LIBRARIES` installed now (bit-identical output needs the same)."""
    from importlib.metadata import version

    return {package: version(package) for package in LIBRARIES}


def write_manifest(out_dir: Path, seed: int, duration: float,
                   factors: dict[str, dict[str, float]] | None = None) -> None:
    """``MANIFEST.json``: source fingerprint, library versions, SHA-256 of every sample, and
    the parameter factors the virtual vehicle drew for each sample (stem → parameter path →
    factor; the known answers of ``dctval calibrate``)."""
    import hashlib
    import json

    files = sorted(p for p in out_dir.iterdir() if p.name.startswith("launch_"))
    manifest = {
        "seed": seed, "duration": duration, "sources": source_fingerprint(),
        "libraries": library_versions(),
        "files": {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in files},
        "factors": factors or {},
    }
    (out_dir / "MANIFEST.json").write_text(json.dumps(manifest, indent=2) + "\n")


_TABLE_START = "<!-- samples-table: written by generate_samples.py -->"
_TABLE_END = "<!-- /samples-table -->"


def readme_table(out_dir: Path) -> str:
    """The README's table of what each sample holds, from the decoded BLF files."""
    import warnings

    from dctval.io.decode import load_recording
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis

    lines = [
        "| file | scenario (sidecar `*.scenario.toml`) | frames | launch at [s] "
        "| starting time [s] | slip work [kJ] | speed at lock-up [km/h] "
        "| max vertical jerk after lock-up [m/s³] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for sample in SAMPLES:
        rec = load_recording(out_dir / f"{sample.stem}.blf")
        launches = detect_launches(rec)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            k = launch_kpis(rec, launches[0], warn=False) if launches else {}
        t0 = rec.metadata.start_time

        def cell(key: str, scale: float = 1.0, offset: float = 0.0, k=k) -> str:
            value = k.get(key)
            if not isinstance(value, float) or value != value:
                return "–"
            return f"{(value - offset) * scale:.2f}"

        extra = [f for f in sample.formats if f != ".blf"]
        name = f"`{sample.stem}.blf`" + (f" (+ {', '.join(f'`{f}`' for f in extra)})"
                                         if extra else "")
        lines.append(
            f"| {name} | `{'+'.join(sample.names)}`: {sample.description} "
            f"| {rec.metadata.counts['frames_read']} | {cell('start', offset=t0)} "
            f"| {cell('starting_time')} | {cell('slip_work', 1e-3)} "
            f"| {cell('speed_at_lockup', 3.6)} | {cell('max_jerk_z_end')} |")
    return "\n".join(lines)


def update_readme(out_dir: Path) -> None:
    """Rewrite the table between the markers of ``README.md`` in ``out_dir``."""
    readme = out_dir / "README.md"
    text = readme.read_text(encoding="utf-8")
    head, rest = text.split(_TABLE_START, 1)
    _, tail = rest.split(_TABLE_END, 1)
    readme.write_text(f"{head}{_TABLE_START}\n{readme_table(out_dir)}\n{_TABLE_END}{tail}",
                      encoding="utf-8")


def check(out_dir: Path = HERE) -> list[str]:
    """Problems of the committed samples in ``out_dir``: files that differ from
    ``MANIFEST.json``, or a source fingerprint that no longer matches today's sources.
    An empty list means the samples are current."""
    import hashlib
    import json

    manifest = json.loads((out_dir / "MANIFEST.json").read_text(encoding="utf-8"))
    problems = []
    for name, sha in manifest["files"].items():
        path = out_dir / name
        if not path.is_file():
            problems.append(f"{name}: listed in MANIFEST.json but missing")
        elif hashlib.sha256(path.read_bytes()).hexdigest() != sha:
            problems.append(f"{name}: differs from MANIFEST.json")
    if manifest["sources"] != source_fingerprint():
        problems.append("the model, preset, DBC, encoder or generator changed since the samples "
                        "were made (MANIFEST.json source fingerprint mismatch)")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("--check", action="store_true",
                        help="only check that the committed samples match today's sources "
                             "(exit 1 when stale)")
    parser.add_argument("-o", "--out", type=Path, default=HERE, help="output folder")
    parser.add_argument("--only", action="append", metavar="STEM",
                        help="only these samples (stem or its end, e.g. 'wet'); repeatable")
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--duration", type=float, default=DURATION,
                        help="simulated time after the idle stretch [s]")
    args = parser.parse_args(argv)
    if args.check:
        problems = check(args.out)
        for problem in problems:
            print(f"stale sample: {problem}", file=sys.stderr)
        if problems:
            print("run `python logs_sample/generate_samples.py` and commit logs_sample/ in one "
                  "commit", file=sys.stderr)
            return 1
        print("the samples match MANIFEST.json and today's sources")
        return 0
    os.environ["TZ"] = "UTC"
    time.tzset()
    chosen = [(i, s) for i, s in enumerate(SAMPLES)
              if not args.only or any(s.stem.endswith(o) for o in args.only)]
    if not chosen:
        parser.error(f"no sample matches {args.only}; samples: "
                     + ", ".join(s.stem for s in SAMPLES))
    factors = {}
    for index, sample in chosen:
        t0 = time.monotonic()
        summary = generate(sample, index, args.out, seed=args.seed, duration=args.duration)
        factors[sample.stem] = summary["factors"]
        print(f"{summary['stem']}: {summary['frames']} frames over {summary['span']:.2f} s, "
              f"{', '.join(summary['files'])} ({time.monotonic() - t0:.1f} s)")
        print("  messages: " + ", ".join(f"{k} {v}" for k, v in summary["messages"].items()))
        print("  factors: " + ", ".join(f"{k} ×{v:.3f}" for k, v in summary["factors"].items()))
        print("  accelerometer bias [m/s²]: "
              + ", ".join(f"{k} {v:+.4f}" for k, v in summary["bias"].items()))
    if len(chosen) == len(SAMPLES) and (args.out / "README.md").is_file():
        update_readme(args.out)
        write_manifest(args.out, args.seed, args.duration, factors)
        print(f"updated the table of {args.out / 'README.md'} and MANIFEST.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
