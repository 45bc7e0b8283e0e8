"""``dctval scenarios``: list the named driving scenarios, or show what a combination resolves to.

Examples::

    dctval scenarios                      # every scenario with a one-line description
    dctval scenarios road-B wet           # the combined scenario's settings
    dctval scenarios road-B+wet           # the same, spelled as --scenario takes it
    dctval scenarios my_track.toml --json
"""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``scenarios`` (argparse only)."""
    parser = subparsers.add_parser(
        "scenarios",
        help="list the driving scenarios (road class, surface, slope) for simulate",
        description="List the named driving scenarios with a one-line description each, or "
        "show the settings that a combination of names and/or TOML scenario files resolves to.",
    )
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help="scenario names or .toml files to combine and show "
                        "(e.g. road-B wet); none: list all")
    parser.add_argument("--seed", type=int, default=0,
                        help="road seed for the shown combination (default 0)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.set_defaults(func=run)


def _resolve_names(names: list[str], seed: int):
    """:func:`~dctval.model.scenarios.resolve_scenario` with errors labelled as given here.

    The model labels a bad name ``--scenario`` (how ``simulate`` and ``compare`` take it); here
    the names are positional, so a bad name is labelled ``scenario '<name>'`` and a conflict
    between names, whose message already names both, carries no option label.
    """
    from dctval.core.errors import InputError
    from dctval.model.scenarios import resolve_scenario

    try:
        return resolve_scenario(names, seed=seed)
    except InputError as exc:
        if exc.path is not None or exc.position != "--scenario":
            raise                        # a scenario file's own error: file, key and line
        for name in names:               # which name is bad on its own?
            if name.endswith(".toml"):
                continue
            try:
                resolve_scenario([name], seed=seed)
            except InputError as one:
                label = f"scenario {name!r}"
                problem = one.problem.removeprefix(f"{label}: ")
                raise InputError(None, problem, label) from None
        raise InputError(None, exc.problem) from None


def run(args: argparse.Namespace) -> int:
    """List or resolve scenarios; returns the exit code."""
    from dctval.app.scenario_spec import split_names
    from dctval.model.road import ROAD_CLASSES
    from dctval.model.scenarios import (
        describe_scenarios,
        example_scenario_files,
        load_scenario,
    )
    from dctval.model.surfaces import SURFACES
    from dctval.report.encoding import dumps

    names = split_names(args.names)
    if names:
        scenario = _resolve_names(names, args.seed)
        info = scenario.to_dict()
        info["gq_n0"] = ROAD_CLASSES[scenario.road_class]
        info["mu_peak"] = SURFACES[scenario.surface].mu_peak
        info["slip_at_peak"] = SURFACES[scenario.surface].slip_at_peak
        if args.json:
            print(dumps(info, indent=2))
            return 0
        units = {"grade": "[1]", "ramp_start": "[m]", "gq_n0": "[m^3]", "mu_peak": "[1]",
                 "slip_at_peak": "[1]"}
        for key, value in info.items():
            print(f"{key:<13} {value}{' ' + units[key] if key in units else ''}")
        return 0

    rows = describe_scenarios()
    if args.json:
        print(dumps([{"name": n, "description": d} for n, d in rows], indent=2))
        return 0
    width = max(len(n) for n, _ in rows)
    for name, description in rows:
        print(f"{name:<{width}}  {description}")
    examples = example_scenario_files()
    if examples:
        print("\nExample scenario files (pass the path like a name):")
        for path in examples:
            print(f"  {path}  {load_scenario(path).description}")
    print("\nCombine with '+' or a repeated --scenario in every command, or several names "
          "here, e.g. 'road-B+wet' or 'road-C slope-10'.")
    return 0
