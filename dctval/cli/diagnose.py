"""``dctval diagnose LOG``: launch KPIs and attributed spectral peaks of a test log."""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import add_dbc_arguments

#: KPIs shown in the text table with their SI unit (shown in the display units of
#: :mod:`dctval.report.units`: kJ, kW, km/h, rpm).
_TABLE = [("start", "s"), ("end", "s"), ("starting_time", "s"),
          ("time_to_10kmh", "s"), ("time_to_20kmh", "s"),
          ("slip_work", "J"), ("max_slip_power", "W"),
          ("max_jerk_x", "m/s³"), ("max_jerk_z", "m/s³"),
          ("rms_jerk_x", "m/s³"), ("rms_jerk_z", "m/s³"),
          ("max_jerk_x_end", "m/s³"), ("max_jerk_z_end", "m/s³"),
          ("speed_at_lockup", "m/s"), ("response_delay", "s"),
          ("initial_kick", "m/s²"), ("engine_flare", "rad/s"),
          ("shuffle_amplitude", "m/s²"), ("shuffle_frequency", "Hz"),
          ("awx_rms", "m/s²"), ("awz_rms", "m/s²"),
          ("vdv_z", "m/s^1.75"), ("mtvv_z", "m/s²")]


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
                        help="write diagnosis.html (interactive spectra and spectrograms, "
                        "opens offline) and static PNGs per launch to DIR")
    parser.set_defaults(func=run)


def _clean(value):
    import math

    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _clean(value.item())
    return value


def _one_based(peak: dict) -> dict:
    """A peak's dict with its ``launch`` numbered from 1, as everywhere else."""
    if peak.get("launch") is not None:
        peak["launch"] = int(peak["launch"]) + 1
    return peak


def run(args: argparse.Namespace) -> int:
    """Decode, detect, compute, print."""
    import warnings

    from dctval.app.diagnosis import diagnose
    from dctval.cli._common import check_output_folder
    from dctval.core.errors import InputError
    from dctval.io.data_warnings import data_warnings
    from dctval.io.decode import load_recording
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis
    from dctval.report.encoding import dumps
    from dctval.report.units import display_unit, fmt_display

    if not args.log.is_file():
        raise InputError(args.log, "log file not found")
    check_output_folder(args.plot)
    rec = load_recording(args.log, args.dbc, args.map)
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

        written = plot_diagnosis(diag, args.plot, log_name=args.log.name)
    else:
        written = []
    if args.json:
        d = diag.to_dict()
        launches_json = [{**{k: _clean(v) for k, v in row.items()},
                          "index": int(row["index"]) + 1} for row in table]
        for w in d["windows"]:
            if w["launch"] is not None:
                w["launch"] += 1
        out = {"log": str(args.log),
               "launches": launches_json,
               "time_origin": min((sig.t[0] for sig in rec if len(sig)), default=0.0),
               "peaks": [_one_based({k: _clean(v) for k, v in p.items()})
                         for p in d["peaks"]],
               "minor_peaks": [_one_based(p.to_dict()) for p in diag.minor_peaks],
               "minor_peak_count": len(diag.minor_peaks),
               "road": [w["road"] for w in d["windows"]],
               "flags": d["flags"], "orders": [w["orders"] for w in d["windows"]],
               "data_warnings": lost,
               "notes": d["notes"] + ([message] if message else []),
               "plots": [str(p) for p in written]}
        print(dumps(out, indent=2))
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
        print(f"\nlaunch {row['index'] + 1}  ({row['onset']} onset, "
              f"{'lock-up' if row['lockup'] else 'NO lock-up'}; jerk from "
              f"{row['jerk_source']}, clutch torque {row['clutch_torque_source']})")
        for key, si in _TABLE:
            value = row.get(key)
            unit = display_unit(si)[0]
            text = fmt_display(value, si, digits=3).removesuffix(f" {unit}")
            print(f"  {key:<18} {text.replace('–', '—'):>10} {unit}")
        if row["warnings"]:
            for note in str(row["warnings"]).split("; "):
                print(f"  ! {note}")
    for win in diag.windows:
        tag = f"launch {win.launch + 1}" if win.launch is not None else "whole recording"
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
