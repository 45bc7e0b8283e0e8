"""``dctval simulate``: run the coupled DCT launch model in a driving scenario.

Examples::

    dctval simulate --scenario road-B -o sim.csv
    dctval simulate --scenario road-B --scenario wet --duration 4 --seed 3 -o sim.blf
    dctval simulate --scenario road-B+wet -o sim.mf4
    dctval simulate --scenario slope-10 --params my_car.toml -o sim.parquet

The CSV/Parquet output has a ``time [s]`` column and one ``name [unit]`` column per signal in SI
(``engine_speed [rad/s]``). A CAN log suffix (``.blf .asc .mf4 .trc .log``) encodes the run with
the test-rig DBC of ``dbc/`` (or ``--dbc``/``--map``), so a simulated launch can be fed to every
other command.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import add_dbc_arguments, add_scenario_argument

#: Suffixes written by the Recording itself; every other suffix is a CAN log.
TABLE_WRITERS = {".csv": "to_csv", ".parquet": "to_parquet"}


def add_parser(subparsers) -> None:
    """Register ``simulate`` (argparse only)."""
    parser = subparsers.add_parser(
        "simulate", help="simulate a DCT launch in a driving scenario",
        description="Simulate a launch with the coupled longitudinal–vertical DCT model "
        "(engine harmonics, DMF, stick–slip clutches, time-varying gear mesh, 6-DOF "
        "powertrain mounts, body and suspension, radial-spring tyres, ISO 8608 road).")
    add_scenario_argument(parser)
    parser.add_argument("--params", type=Path, metavar="FILE",
                        help="TOML overriding any subset of the bundled vehicle preset")
    parser.add_argument("--duration", type=float, default=5.0, metavar="S",
                        help="simulated time [s] (default 5)")
    parser.add_argument("--seed", type=int, metavar="N",
                        help="seed of the road roughness (default: the scenario's, 0)")
    parser.add_argument("--rate", type=float, default=1000.0, metavar="HZ",
                        help="output sample rate [Hz] (default 1000)")
    parser.add_argument("-o", "--output", type=Path, metavar="OUT",
                        help="write the run: .csv, .parquet, or a CAN log .blf .asc .mf4 "
                        ".trc .log encoded with the rig DBC")
    add_dbc_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate and write the output; prints a one-paragraph summary."""
    import math

    from dctval.core.errors import InputError
    from dctval.model.params_toml import load_params
    from dctval.model.simulate import simulate

    for flag, value, unit in (("--duration", args.duration, "s"), ("--rate", args.rate, "Hz")):
        if not (value > 0 and math.isfinite(value)):
            raise InputError(None, f"must be a positive number of {unit}, got {value:g}", flag)
    suffix = args.output.suffix.lower() if args.output is not None else None
    if suffix is not None and suffix not in TABLE_WRITERS:
        from dctval.io.writers import WRITERS

        if suffix not in WRITERS:       # fail before a simulation of several seconds
            supported = dict.fromkeys([*TABLE_WRITERS, *WRITERS])
            raise InputError(args.output, f"cannot write {suffix or 'files without a suffix'!r}; "
                             f"supported: {', '.join(supported)}")
    from dctval.app.scenario_spec import parse_scenario_spec
    from dctval.cli._common import announce_compile

    names = list(parse_scenario_spec(args.scenario).names) or ["flat"]
    params = load_params(args.params)
    announce_compile()
    rec = simulate(names, params, duration=args.duration, seed=args.seed, rate=args.rate)
    extra = rec.metadata.extra
    sc = extra["scenario"]
    lock = extra["lockup_time"]
    v_end = float(rec["vehicle_speed"].values[-1])
    print(f"scenario: {sc['name']} (road class {sc['road_class']}, {sc['surface']}, "
          f"grade {100 * sc['grade']:g} %, seed {sc['seed']})")
    print(f"params:   {', '.join(extra['params_source'])}")
    lock_text = f"clutch 1 locked at {lock:.3f} s" if lock is not None else "clutch 1 not locked"
    work = rec["slip_work"].values[-1] + rec["clutch2_slip_work"].values[-1]
    print(f"launch:   pedal at {extra['launch_delay']:.2f} s, {lock_text}, "
          f"slip work {work / 1e3:.2f} kJ (both clutches), "
          f"{3.6 * v_end:.1f} km/h at {args.duration:g} s")
    shifts = extra.get("shift_events") or []
    if shifts:
        def _t(x):
            return "—" if x is None else f"{x:.3f} s"
        text = "; ".join(f"{e['from']}→{e['to']} torque phase {_t(e['torque_phase_start'])}, "
                         f"inertia phase end {_t(e['inertia_phase_end'])}" for e in shifts)
        print(f"shifts:   {text}")
    else:
        print("shifts:   none (gear 1 throughout)")
    print(f"run:      {len(rec['engine_speed'])} samples at {args.rate:g} Hz, "
          f"{extra['wall_time']:.2f} s wall")
    if args.output is not None:
        out = Path(args.output)
        if suffix in TABLE_WRITERS:
            getattr(rec, TABLE_WRITERS[suffix])(out)
        else:
            from dctval.io.encode import write_recording_log

            dbc = channel_map = None
            if args.dbc:
                from dctval.core.channels import load_channel_map
                from dctval.io.dbc import load_dbc

                dbc = load_dbc(args.dbc)
                channel_map = load_channel_map(args.map) if args.map else None
            frames = write_recording_log(rec, out, dbc, channel_map, seed=args.seed or 0)
            print(f"frames:   {len(frames)} written")
        print(f"output:   {out}")
    return 0
