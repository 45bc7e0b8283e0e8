"""``dctval diagnose LOG``: launch KPIs and attributed spectral peaks of a test log."""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import add_dbc_arguments

#: KPIs shown in the text table (SI units from dctval.launch.results, shown in the display units of
#: dctval.report.units).
_TABLE = ("start", "end", "starting_time", "time_to_10kmh", "time_to_20kmh", "slip_work",
          "max_slip_power", "max_slip_speed", "max_jerk_x", "max_jerk_z", "rms_jerk_x",
          "rms_jerk_z", "max_jerk_x_end", "max_jerk_z_end", "jerk_band_x", "jerk_band_z",
          "speed_at_lockup", "response_delay", "initial_kick", "engine_flare",
          "shuffle_amplitude", "shuffle_frequency", "awx_rms", "awz_rms", "vdv_z", "mtvv_z")


def add_parser(subparsers) -> None:
    """Register ``diagnose``."""
    parser = subparsers.add_parser(
        "diagnose", help="launch KPIs and attributed spectral peaks of a log",
        description="Find each launch in LOG, report its KPIs (SI units in --json) and the "
        "spectral peaks of the accelerations with their likely source.")
    parser.add_argument("log", type=Path, metavar="LOG",
                        help="CAN log (.blf .asc .mf4 .trc .log .csv …)")
    add_dbc_arguments(parser)
    parser.add_argument("--params", type=Path, metavar="TOML",
                        help="parameter file or [vehicle] file (gear_ratios, final_drive, tyre "
                        "= \"225/45 R17\") of THIS car: its ratios derive a clutch slave speed "
                        "from output-shaft or wheel speeds (without it, lock-up comes from the "
                        "settling speed ratio; a preset is never assumed)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")
    parser.add_argument("--fail-on-warning", action="store_true",
                        help="exit with code 1 when a WARNING says data were lost or doubtful "
                        "(a damaged log, a wrong DBC)")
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
    from dctval.app.diagnosis import analyse_launches, diagnose, load_drive_ratios
    from dctval.app.long_log import load_log
    from dctval.cli._common import check_output_folder
    from dctval.core.errors import InputError
    from dctval.io.data_warnings import data_warnings
    from dctval.launch.results import kpi_unit
    from dctval.report.encoding import dumps
    from dctval.report.units import display_unit, fmt_display

    if not args.log.is_file():
        raise InputError(args.log, "log file not found")
    check_output_folder(args.plot)
    ratios = load_drive_ratios(args.params) if args.params is not None else None
    rec = load_log(args.log, args.dbc, args.map)  # launch windows only for a long log
    lost = data_warnings(rec)
    analysis = analyse_launches(rec, ratios)
    launches, table, shifts = analysis.launches, analysis.kpis, analysis.shifts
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
        launches_json = [{**{k: _clean(v) for k, v in row.to_dict().items()},
                          "index": int(row["index"]) + 1} for row in table]
        for w in d["windows"]:
            if w["launch"] is not None:
                w["launch"] += 1
        out = {"log": str(args.log),
               "launches": launches_json,
               "shifts": [sh.to_dict() for sh in shifts],
               "derived_signals": analysis.derived,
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
        return 1 if args.fail_on_warning and lost else 0
    for line in lost:
        print(f"WARNING   {line}")
    if message:
        print(message)
    origin = min((sig.t[0] for sig in rec if len(sig)), default=0.0)
    if table:
        print(f"times in s from the first sample of the log (t = {origin:.3f} s)")
    for row in table:
        warnings = list(row.warnings)
        row = {**row.to_dict(), "start": row["start"] - origin, "end": row["end"] - origin}
        print(f"\nlaunch {row['index'] + 1}  ({row['onset']} onset, "
              f"{'lock-up' if row['lockup'] else 'NO lock-up'} from {row['lockup_evidence']}; "
              f"jerk from {row['jerk_source']}, clutch torque {row['clutch_torque_source']})")
        if row["lockup_detail"]:
            print(f"  lock-up: {row['lockup_detail']}")
        for key in _TABLE:
            si = kpi_unit(key)
            unit = display_unit(si)[0]
            text = fmt_display(row.get(key), si, digits=3).removesuffix(f" {unit}")
            print(f"  {key:<18} {text.replace('–', '—'):>10} {unit}")
        for note in warnings:
            print(f"  ! {note}")
    if shifts:
        print("\nshifts (times in s from the first sample; duration: old ratio left → new "
              "ratio reached):")
    for sh in shifts:
        duration = fmt_display(sh.duration, "s", digits=3).removesuffix(" s")
        print(f"  {sh.time - origin:8.2f} s  {sh.from_gear} → {sh.to_gear}  {sh.kind:<9} "
              f"duration {duration:>6} s")
    for name, how in analysis.derived.items():
        print(f"derived signal {name}: {how}")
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
    return 1 if args.fail_on_warning and lost else 0
