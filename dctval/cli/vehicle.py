"""``dctval vehicle DATASHEET.toml -o car.toml``: a params file from data-sheet values.

What the sheet gives (mass, wheelbase, tyre size, ratios, engine curve …) is converted to SI;
the rest is the bundled preset scaled by documented rules (:mod:`dctval.app.vehicle_sheet`),
each key commented with where it came from. The mount mode frequencies of the new car are
checked against the preset's with the modal analysis. Exit 0, 2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers) -> None:
    """Register ``vehicle``."""
    parser = subparsers.add_parser(
        "vehicle", help="write a vehicle params file from data-sheet values",
        description="Read a data sheet (TOML: [vehicle], [engine], [transmission], optional "
        "[dmf]; see dctval.app.vehicle_sheet) and write a complete params file usable with "
        "--params, every key commented with its source or scaling rule.")
    parser.add_argument("sheet", type=Path, metavar="DATASHEET", help="the data sheet TOML")
    parser.add_argument("-o", "--output", type=Path, default=Path("car.toml"), metavar="FILE",
                        help="params file to write (default: car.toml)")
    parser.add_argument("--no-modal-check", action="store_true",
                        help="skip the modal analysis of the mount modes (faster)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``dctval vehicle``."""
    import math
    import shlex

    from dctval.app.vehicle_sheet import write_vehicle

    command = " ".join(shlex.quote(w) for w in ["dctval", "vehicle", str(args.sheet), "-o",
                                                 str(args.output)])
    out = write_vehicle(args.sheet, args.output, command=command,
                        check_modes=not args.no_modal_check)
    p = out["params"]
    print(f"wrote {out['path']}: {p.total_mass:.0f} kg, tyre radius {p.tyre.radius:.4f} m, "
          f"1st gear {p.gears.first.ratio:.3f} × final {p.gears.final1.ratio:.3f}, peak "
          f"torque {max(p.engine.full_load_torque):.0f} N·m")
    for note in out["notes"]:
        print(f"note: {note}")
    if out["mount_modes"]:
        worst = out["max_mode_change"]
        print("mount modes preset → car: " + ", ".join(
            f"{d} {fa:.2f} → {fb:.2f} Hz" for fa, fb, d in out["mount_modes"]))
        if math.isfinite(worst) and worst > 0.05:
            print(f"WARNING: a mount mode moved by {100 * worst:.1f} % (the body and wheels "
                  "the powertrain sits on changed more than the scaling rules keep)")
    return 0
