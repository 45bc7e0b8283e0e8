"""``dctval decode LOG``: read a CAN log, decode it with a DBC, print what happened.

The summary starts with one ``WARNING`` line per kind of data loss or doubt (a truncated file,
skipped containers, unparsable lines, timestamps going backwards, a DBC that knows few of the
log's ids, frames shorter than their DBC message, mapped quantities without samples, signals
mostly outside their DBC range, a map unit of the wrong dimension), each naming the file, the
first position and the count. Then the channels as the log names them (``CAN1``, ``can0``,
``bus 0``) with their frame counts, frames read and decoded, error and remote frames, unknown
ids (the top ones with counts), DLC mismatches, the reader's counts and first problems with
their positions, and one line per signal with its sample count, rate [Hz] and time span [s].
``-o`` writes the decoded signals as CSV, Parquet or MF4, decoded chunk by chunk in bounded
memory (:func:`dctval.io.stream_decode.decode_to_file`, the same file as
:func:`dctval.io.writers.write_recording` would write; ``--bus-dbc`` decodes in memory); a bad
``-o`` fails before the log is read.
``--fail-on-warning`` makes any warning exit with code 1 (for CI).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dctval.cli._common import add_dbc_arguments

#: Output suffixes (written by :func:`dctval.io.writers.write_recording`).
OUTPUT_SUFFIXES = (".csv", ".parquet", ".mf4")

#: How many unknown ids, reader problems and DLC-mismatched messages the summary lists.
TOP_UNKNOWN = 5
TOP_PROBLEMS = 5


def add_parser(subparsers) -> None:
    """Register ``decode``."""
    parser = subparsers.add_parser(
        "decode", help="decode a CAN log with a DBC and summarise it",
        description="Read a CAN log (.blf .asc .mf4 .trc .log .csv .db, optionally .gz; a "
        "SavvyCAN GVRET CSV under any name), decode it with DBC files and print frame counts "
        "per channel, unknown ids, DLC mismatches, reader problems, wrong-DBC warnings and "
        "each signal's rate and time span.")
    parser.add_argument("log", type=Path, metavar="LOG", help="the CAN log file")
    add_dbc_arguments(parser)
    parser.add_argument("-o", "--output", type=Path, metavar="OUT",
                        help="write the decoded signals in SI units: .csv, .parquet or .mf4")
    parser.add_argument("--parquet-layout", choices=("groups", "wide"), default="groups",
                        help="layout of a .parquet output: groups (default) = one row per "
                        "message and chunk with list columns, fast; wide = one flat row per "
                        "distinct time, null where a signal has no sample, what any tool "
                        "reads as a table, 2-4x slower")
    parser.add_argument("--channel", metavar="CH",
                        help="decode only CAN channel CH (a DBC bound to one bus), named as the "
                        "log names it: CAN1 or 1 for a Vector log's first channel, can0 for "
                        "candump, bus 0 for SavvyCAN")
    parser.add_argument("--bus-dbc", nargs=2, action="append", metavar=("CH", "DBC"),
                        help="decode CAN channel CH with DBC only (repeatable: one DBC per "
                        "bus, e.g. --bus-dbc CAN1 rig.dbc --bus-dbc CAN2 vehicle.dbc; instead of "
                        "--dbc/--channel)")
    parser.add_argument("--fail-on-warning", action="store_true",
                        help="exit with code 1 when the summary has a WARNING (data lost or "
                        "doubtful)")
    parser.set_defaults(func=run)


def _fmt_count(n: int) -> str:
    return f"{n:,}".replace(",", " ")


def summary_lines(rec, *, warnings: list[str] | None = None,
                  table: list[str] | None = None) -> list[str]:
    """The human-readable summary of a decoded Recording, one string per line.

    ``warnings`` and ``table`` replace the data warnings and the signal table (a streamed
    decode computes both from its whole-log statistics, see :func:`stream_lines`).
    """
    from dctval.core.channels import bus_label
    from dctval.io.data_warnings import data_warnings

    md = rec.metadata
    c = md.counts
    extra = md.extra
    lines = [f"log:      {md.source_file}  ({extra.get('format') or '?'})"]
    for entry in extra.get("dbc", []):
        bus = (f"  (channel {bus_label(entry['channel'], extra.get('format'))})"
               if entry.get("channel") is not None else "")
        lines.append(f"dbc:      {entry['path']}{bus}")
    lines.extend(f"WARNING   {w}" for w in (data_warnings(rec) if warnings is None
                                            else warnings))
    per_channel = extra.get("channels") or {}
    if any(ch >= 0 for ch in per_channel):
        fmt = extra.get("format")
        lines.append("channels: " + ", ".join(
            f"{bus_label(ch, fmt)} ({_fmt_count(n)} frames)"
            for ch, n in sorted(per_channel.items())))
    lines.append(f"frames:   {_fmt_count(c.get('frames_read', 0))} read, "
                 f"{_fmt_count(c.get('frames_decoded', 0))} decoded")
    lines.append(f"errors:   {c.get('error_frames', 0)} error frames, "
                 f"{c.get('remote_frames', 0)} remote frames")
    unknown = extra.get("unknown_ids", {})
    if unknown:
        top = ", ".join(f"{k} ({v})" for k, v in list(unknown.items())[:TOP_UNKNOWN])
        more = f", … {len(unknown) - TOP_UNKNOWN} more" if len(unknown) > TOP_UNKNOWN else ""
        lines.append(f"unknown:  {c.get('unknown_id', 0)} frames of {len(unknown)} ids "
                     f"not in the DBC: {top}{more}")
    else:
        lines.append("unknown:  0 frames of unknown id")
    lines.append(f"DLC:      {c.get('short_frames', 0)} frames shorter than their DBC message, "
                 f"{c.get('truncated_signals', 0)} signal values did not fit, "
                 f"{c.get('long_frames', 0)} frames longer")
    if c.get("other_channel"):
        decoded = extra.get("channel")
        what = ("decoding channel " + bus_label(decoded, extra.get("format"))
                if decoded is not None else "no DBC for them")
        lines.append(f"channel:  {c['other_channel']} frames on other channels skipped "
                     f"({what})")
    if c.get("unknown_mux"):
        lines.append(f"mux:      {c['unknown_mux']} frames with a multiplexer value the DBC "
                     "does not define")
    if c.get("out_of_range"):
        lines.append(f"range:    {c['out_of_range']} values outside their DBC [min, max]")
    shown = {"frames", "error_frames"}  # already on the frames: and errors: lines
    reader = {k: v for k, v in extra.get("read_counts", {}).items() if v and k not in shown}
    if reader:
        lines.append("reader:   " + ", ".join(f"{k} {v}" for k, v in sorted(reader.items())))
    problems = extra.get("read_problems", [])
    for position, message in problems[:TOP_PROBLEMS]:
        lines.append(f"  problem at {position}: {message}")
    if len(problems) > TOP_PROBLEMS:
        lines.append(f"  … {len(problems) - TOP_PROBLEMS} more problems")
    lines.append("")
    lines.extend(signal_table(rec) if table is None else table)
    return lines


def signal_table(rec) -> list[str]:
    """One line per signal: name, unit, samples, median rate [Hz], time span [s]."""
    stats = []
    for s in rec:
        n = len(s)
        bad = int(s.out_of_range.sum()) if s.out_of_range is not None else 0
        stats.append((s.name, s.unit, n, s.sample_rate, s.t[0] if n else 0.0,
                      s.t[-1] if n else 0.0, bad))
    return _table(stats, rec.metadata.start_time)


def _table(stats: list[tuple], t0: float) -> list[str]:
    """The signal table of (name, unit, samples, rate [Hz], first [s], last [s], out of range)."""
    rows = [("signal", "unit", "samples", "rate [Hz]", "from [s]", "to [s]", "")]
    for name, unit, n, rate, first, last, bad in stats:
        span = (f"{first - t0:.3f}", f"{last - t0:.3f}") if n else ("-", "-")
        flag = f"{bad} out of range" if bad else ""
        rows.append((name, unit or "-", str(n),
                     f"{rate:.1f}" if rate == rate else "-", *span, flag))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    right = {2, 3, 4, 5}
    out = []
    for r in rows:
        cells = [cell.rjust(w) if i in right else cell.ljust(w)
                 for i, (cell, w) in enumerate(zip(r, widths))]
        out.append("  ".join(cells).rstrip())
    out.append(f"{len(stats)} signals; times relative to the first frame at "
               f"{t0:.6f} s")
    return out


def stream_lines(result) -> list[str]:
    """The summary of a streamed decode (:class:`dctval.io.stream_decode.StreamResult`).

    The same lines as :func:`summary_lines`; the signal table and the out-of-range warning
    come from the whole log's statistics, the unit and quantity warnings from the first
    samples of each signal.
    """
    from dctval.io.data_warnings import OUT_OF_RANGE_WARNING, _names, data_warnings

    sketch = result.sketch  # its signals carry no out-of-range masks: judged below
    warnings = data_warnings(sketch)
    bad = sorted(((st.out_of_range / st.samples, name)
                  for name, st in result.signals.items()
                  if st.samples and st.out_of_range / st.samples > OUT_OF_RANGE_WARNING),
                 key=lambda x: (-x[0], x[1]))
    if bad:
        path = sketch.metadata.source_file or "<frames>"
        warnings.append(f"{path}: {len(bad)} signal(s) with more than "
                        f"{OUT_OF_RANGE_WARNING:.0%} of their samples outside the DBC's "
                        "[min, max]: " + _names([f"{name} ({share:.0%})" for share, name in bad])
                        + ": is it the DBC of this bus?")
    table = _table([(name, st.unit, st.samples, st.rate, st.first, st.last, st.out_of_range)
                    for name, st in result.signals.items()], sketch.metadata.start_time)
    return summary_lines(sketch, warnings=warnings, table=table)


def _bus_dbcs(args: argparse.Namespace):
    """``--bus-dbc`` pairs → (channel name → merged database, channel map)."""
    from dctval.core.channels import parse_bus
    from dctval.core.errors import InputError
    from dctval.io.decode import load_decoding_dbc, resolve_dbc_and_map

    if args.dbc or args.channel is not None:
        raise InputError(None, "--bus-dbc binds each DBC to its channel: do not combine it "
                         "with --dbc or --channel")
    buses: dict[str, list[Path]] = {}
    for channel, path in args.bus_dbc:
        parse_bus(channel, None, what=f"--bus-dbc {channel} {path}: channel")  # syntax only
        buses.setdefault(channel.strip(), []).append(Path(path))
    every = [p for paths in buses.values() for p in paths]
    _, channel_map = resolve_dbc_and_map(every, args.map)
    return {ch: load_decoding_dbc(paths) for ch, paths in buses.items()}, channel_map


def run(args: argparse.Namespace) -> int:
    """Decode ``args.log`` and print the summary; write ``args.output`` if given."""
    from dctval.core.channels import parse_bus
    from dctval.io.data_warnings import data_warnings
    from dctval.io.decode import decode, load_decoding_dbc, resolve_dbc_and_map
    from dctval.io.readers import read_frames
    from dctval.io.writers import check_export_path, write_recording

    out = args.output
    if out is not None:
        check_export_path(out)          # a bad -o fails before any work
    if args.channel is not None:
        parse_bus(args.channel, None, what="--channel")          # syntax, before any work
    if args.bus_dbc:
        dbc, channel_map = _bus_dbcs(args)
    else:
        dbc_paths, channel_map = resolve_dbc_and_map(args.dbc, args.map)
        dbc = load_decoding_dbc(dbc_paths)
    if out is not None and not args.bus_dbc:
        return _run_streamed(args, dbc, channel_map)
    frames = read_frames(args.log)
    rec = decode(frames, dbc, channel_map=channel_map, channel=args.channel)
    print("\n".join(summary_lines(rec)))
    if out is not None:
        write_recording(rec, out, parquet_layout=args.parquet_layout)
        print(f"wrote {out}")
    if args.fail_on_warning and data_warnings(rec):
        return 1
    return 0


def _run_streamed(args: argparse.Namespace, dbc, channel_map) -> int:
    """``decode LOG -o OUT``: decode chunk by chunk into OUT in bounded memory."""
    from dctval.io.stream_decode import decode_to_file

    result = decode_to_file(args.log, dbc, args.output, channel_map=channel_map,
                            channel=args.channel, parquet_layout=args.parquet_layout)
    lines = stream_lines(result)
    print("\n".join(lines))
    print(f"wrote {result.output}")
    if args.fail_on_warning and any(line.startswith("WARNING") for line in lines):
        return 1
    return 0
