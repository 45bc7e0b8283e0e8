"""``dctval diagnose LOG``: launch KPIs and attributed spectral peaks of a test log."""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import add_dbc_arguments

#: KPIs shown in the text table, with the unit conversion for display (SI → shown unit).
_TABLE = [("start", "s", 1.0), ("end", "s", 1.0), ("starting_time", "s", 1.0),
          ("time_to_10kmh", "s", 1.0), ("time_to_20kmh", "s", 1.0),
          ("slip_work", "kJ", 1e-3), ("max_slip_power", "kW", 1e-3),
          ("max_jerk_x", "m/s³", 1.0), ("max_jerk_z", "m/s³", 1.0),
          ("rms_jerk_x", "m/s³", 1.0), ("rms_jerk_z", "m/s³", 1.0),
          ("max_jerk_x_end", "m/s³", 1.0), ("max_jerk_z_end", "m/s³", 1.0),
          ("speed_at_lockup", "km/h", 3.6), ("response_delay", "s", 1.0),
          ("initial_kick", "m/s²", 1.0), ("engine_flare", "rpm", 60 / (2 * 3.141592653589793)),
          ("shuffle_amplitude", "m/s²", 1.0), ("shuffle_frequency", "Hz", 1.0),
          ("awx_rms", "m/s²", 1.0), ("awz_rms", "m/s²", 1.0),
          ("vdv_z", "m/s^1.75", 1.0), ("mtvv_z", "m/s²", 1.0)]


def add_parser(subparsers) -> None:
    """Register ``diagnose``."""
    parser = subparsers.add_parser(
        "diagnose", help="launch KPIs and attributed spectral peaks of a log",
        description="Find each launch in LOG, report its KPIs (SI units in --json) and the "
        "spectral peaks of the accelerations with their likely source.")
    parser.add_argument("log", type=Path, metavar="LOG",
                        help="CAN log (.blf .asc .mf4 .trc .log .csv …)")
    add_dbc_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")
    parser.add_argument("--plot", type=Path, metavar="DIR",
                        help="write spectrum and spectrogram PNGs per launch to DIR")
    parser.set_defaults(func=run)


def _clean(value):
    import math

    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _clean(value.item())
    return value


def _fmt(value, scale: float) -> str:
    import math

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return "—" if not math.isfinite(value) else f"{value * scale:.3g}"
    return str(value)


def run(args: argparse.Namespace) -> int:
    """Decode, detect, compute, print."""
    import json
    import warnings

    from dctval.app.diagnosis import diagnose
    from dctval.app.long_log import load_log
    from dctval.core.errors import InputError
    from dctval.io.data_warnings import data_warnings
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis

    if not args.log.is_file():
        raise InputError(args.log, "log file not found")
    rec = load_log(args.log, args.dbc, args.map)  # launch windows only for a long log
    lost = data_warnings(rec)
    launches = detect_launches(rec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the same text goes into each KPI's warnings
        table = [launch_kpis(rec, launch, warn=False) for launch in launches]
    diag = diagnose(rec, launches)
    message = None
    if not launches:
        message = (f"no launch found in {args.log}: no pedal / clutch-torque onset from "
                   "standstill followed by clutch lock-up")
    if args.plot:
        from dctval.report.diagnosis_plots import plot_diagnosis

        written = plot_diagnosis(diag, args.plot)
    else:
        written = []
    if args.json:
        d = diag.to_dict()
        out = {"log": str(args.log),
               "launches": [{k: _clean(v) for k, v in row.items()} for row in table],
               "time_origin": min((sig.t[0] for sig in rec if len(sig)), default=0.0),
               "peaks": [{k: _clean(v) for k, v in p.items()} for p in d["peaks"]],
               "minor_peaks": d["minor_peaks"],
               "road": [w["road"] for w in d["windows"]],
               "flags": d["flags"], "orders": [w["orders"] for w in d["windows"]],
               "data_warnings": lost,
               "notes": d["notes"] + ([message] if message else []),
               "plots": [str(p) for p in written]}
        print(json.dumps(out, indent=2, ensure_ascii=False, default=_clean))
        return 0
    for line in lost:
        print(f"warning: {line}")
    if message:
        print(message)
    origin = min((sig.t[0] for sig in rec if len(sig)), default=0.0)
    if table:
        print(f"times in s from the first sample of the log (t = {origin:.3f} s)")
    for row in table:
        row = {**row, "start": row["start"] - origin, "end": row["end"] - origin}
        print(f"\nlaunch {row['index']}  ({row['onset']} onset, "
              f"{'lock-up' if row['lockup'] else 'NO lock-up'}; jerk from "
              f"{row['jerk_source']}, clutch torque {row['clutch_torque_source']})")
        for key, unit, scale in _TABLE:
            print(f"  {key:<18} {_fmt(row.get(key), scale):>10} {unit}")
        if row["warnings"]:
            for note in str(row["warnings"]).split("; "):
                print(f"  ! {note}")
    for win in diag.windows:
        tag = f"launch {win.launch}" if win.launch is not None else "whole recording"
        print(f"\npeaks, {tag} ({win.t0 - origin:.2f}-{win.t1 - origin:.2f} s):")
        if not win.peaks:
            print("  none above the noise floor")
        for p in win.peaks:
            where = (f"{p.frequency_range[0]:5.1f}-{p.frequency_range[1]:<5.1f} Hz"
                     if p.frequency_range else f"{p.frequency:7.2f} Hz   ")
            print(f"  {where} {p.amplitude:9.3g} {p.unit:<5} {p.signal:<22} "
                  f"{p.source}: {p.reason}")
        if win.minor_count:
            print(f"  (+{win.minor_count} less prominent peaks not listed; see --json)")
        for quantity, road in win.road.items():
            unit = next((sp.unit for sp in win.spectra if sp.quantity == quantity), "")
            print(f"  {quantity}: {road.reason(unit)}")
    for flag in diag.flags:
        print(f"! {flag}")
    for path in written:
        print(f"wrote {path}")
    return 0
