"""What a decoded log lost or makes doubtful, one line per kind, for every command to print.

Each line reads ``<file>:<first position>: <count> <problem>``: a truncated file, skipped
containers, unparsable lines, timestamps going backwards, a DBC that knows few of the log's
ids, frames shorter or longer than their DBC message. ``dctval decode`` prints them as
``WARNING`` lines, ``dctval diagnose`` as ``warning:`` lines, ``dctval compare`` and
``dctval report`` keep them in the report's notes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:                       # the CLI imports this module before numpy
    from dctval.core.recording import Recording

#: How many DLC-mismatched messages are listed one by one.
TOP_DLC = 5

#: Reader counts that mean data was lost or is doubtful → their warning text.
READER_WARNINGS = {
    "bytes_lost": "file truncated: {n} bytes missing; the {frames} frames before the cut are "
                  "kept",
    "corrupt_containers": "{n} corrupt zlib container(s) skipped",
    "unsupported_compression": "{n} container(s) with an unsupported compression method "
                               "skipped",
    "truncated_objects": "{n} incomplete object(s) lost",
    "objects_missing": "{n} objects lost in all (the file header's object count minus those "
                       "read)",
    "skipped_regions": "{n} stretch(es) without an object header skipped",
    "resyncs": "object stream out of step {n} time(s)",
    "unknown_header_version": "{n} object(s) with an unknown header version skipped",
    "bad_object_size": "{n} object(s) with an impossible size skipped",
    "parse_errors": "reading stopped early: {message}",
    "gzip_errors": "{message}; the {frames} frames before the break are kept",
    "garbage_lines": "{n} unparsable line(s) skipped{lines}",
    "bytes_past_len": "{n} line(s) with more data bytes than their LEN (LEN bytes kept)",
    "bad_timestamps": "{n} frame(s) with a NaN or infinite time dropped",
    "bad_fields": "{n} frame(s) with an out-of-range id, channel or DLC dropped",
    "unterminated_line": "the last line has no line break: the file was probably cut off in "
                         "it",
    "unterminated_block": "the file ends inside a trigger block (no 'End TriggerBlock'): "
                          "probably cut off after this line",
    "library_warnings": "{n} warning(s) from the format library while reading: {message}",
    "bogus_object_types": "{n} object(s) of a type no BLF version defines skipped",
    "logger_data_lost": "the logger marked lost data or an overrun {n} time(s)",
    "other_bus_objects": "{n} object(s) that are not CAN frames nor logger metadata skipped "
                         "(other buses, or a corrupt type field)",
    "oversized_objects": "{n} object(s) declaring an impossible size skipped (resynced on the "
                         "next object)",
    "oversized_containers": "{n} container(s) skipped, the first: {message}",
    "container_size_mismatch": "{n} container(s) whose data differs from their declared size "
                               "(the first: {message})",
    "negative_timestamps": "{n} line(s) with a negative time (kept)",
    "timestamps_backwards": "{n} timestamp(s) go backwards (kept in file order)",
    "no_start_date": "no date line: timestamps are relative, not absolute",
    "bad_dates": "{n} unreadable date line(s)",
    "classic_dlc_over_8": "{n} classic frame(s) with a DLC above 8 (8 bytes kept)",
    "fd_payload_over_64": "{n} CAN FD frame(s) claiming more than 64 bytes (64 kept)",
    "payload_over_64": "{n} frame(s) with more than 64 data bytes (64 kept)",
}

#: Above this share of unknown-id data frames the DBC is probably not the bus's DBC.
UNKNOWN_SHARE_WARNING = 0.5

#: Above this share of a signal's samples outside the DBC's [minimum, maximum] the DBC is
#: probably not the one of this bus (ids that collide by chance decode to nonsense).
OUT_OF_RANGE_WARNING = 0.05

#: How many signals or quantities one warning line names.
TOP_NAMES = 6


def _line_numbers(problems: list, limit: int = 8) -> str:
    lines = [pos.split()[1] for pos, message in problems
             if pos.startswith("line ") and message.startswith("unparsable")]
    if not lines:
        return ""
    more = ", …" if len(lines) > limit else ""
    return " (lines " + ", ".join(lines[:limit]) + more + ")"


def reader_warnings(path: str, read_counts: dict[str, int],
                    first: dict[str, tuple[str, str]], problems: list,
                    frames: int | None = None) -> list[str]:
    """One line per kind of loss a reader counted (:data:`READER_WARNINGS`).

    Parameters
    ----------
    path
        The file, for the start of each line.
    read_counts, first, problems
        A :class:`~dctval.io.frames.ReadReport`'s ``counts``, ``first`` and ``problems``.
    frames
        Frames read, for the messages that say what was kept.
    """
    out = []
    for name, text in READER_WARNINGS.items():
        n = read_counts.get(name, 0)
        if not n:
            continue
        position, message = first.get(name, (None, ""))
        where = f"{path}:{position}" if position else path
        out.append(f"{where}: " + text.format(n=n, message=message, frames=frames,
                                              lines=_line_numbers(problems)))
    return out


def data_warnings(rec: Recording) -> list[str]:
    """One line per kind of data loss or doubt in a decoded Recording.

    Each line reads ``<file>:<first position>: <count> <problem>``. Sources: the reader's
    counts (:data:`READER_WARNINGS`), the DBC files' own warnings (signals beyond their
    message, :func:`dctval.io.dbc.dbc_file_warnings`), unknown ids making up more than
    :data:`UNKNOWN_SHARE_WARNING` of the data frames, and messages whose frames are shorter or
    longer than the DBC says.
    """
    md = rec.metadata
    c = md.counts
    extra = md.extra
    path = md.source_file or "<frames>"
    out = reader_warnings(path, extra.get("read_counts", {}), extra.get("read_first", {}),
                          extra.get("read_problems", []), c.get("frames_read"))
    from dctval.io.dbc import dbc_file_warnings

    for entry in extra.get("dbc", []):
        out.extend(dbc_file_warnings(entry.get("path", ""), entry.get("sha256", "")))
    data_frames = (c.get("frames_read", 0) - c.get("error_frames", 0)
                   - c.get("remote_frames", 0) - c.get("other_channel", 0))
    unknown = c.get("unknown_id", 0)
    if data_frames and unknown / data_frames > UNKNOWN_SHARE_WARNING:
        out.append(f"{path}: {unknown} of {data_frames} data frames ({unknown / data_frames:.0%})"
                   " have ids the DBC does not know: is it the DBC of this bus?")
    # a short frame whose signals all fit (a reverse-engineered DBC's 8 bytes for a message
    # sent with 7) loses nothing: counted in decode's summary, not a warning; a short frame
    # that cuts signal values, or a long one, is
    mismatched = sorted(((name, m) for name, m in extra.get("dlc_mismatch", {}).items()
                         if m["long"] or m.get("truncated_signals", 1)),
                        key=lambda kv: -(kv[1]["short"] + kv[1]["long"]))
    for name, m in mismatched[:TOP_DLC]:
        lengths = ", ".join(f"{k} bytes: {v}" for k, v in sorted(m["lengths"].items()))
        kinds = [(m[k], f"{k}er") for k in ("short", "long") if m[k]]
        text = f"{kinds[0][0]} of {m['frames']} frames {kinds[0][1]}"
        if len(kinds) > 1:
            text += f" and {kinds[1][0]} {kinds[1][1]}"
        cut = (f"; {m['truncated_signals']} signal values did not fit"
               if m.get("truncated_signals") else "")
        out.append(f"{path}: message {name}: {text} than the DBC's {m['dbc_length']} bytes "
                   f"({lengths}){cut}")
    if len(mismatched) > TOP_DLC:
        out.append(f"{path}: … {len(mismatched) - TOP_DLC} more messages with DLC mismatches")
    out.extend(out_of_range_warnings(rec))
    out.extend(quantity_warnings(rec))
    return out


def _names(items: list[str]) -> str:
    more = f", … {len(items) - TOP_NAMES} more" if len(items) > TOP_NAMES else ""
    return ", ".join(items[:TOP_NAMES]) + more


def out_of_range_warnings(rec: Recording) -> list[str]:
    """One line naming the signals with more than :data:`OUT_OF_RANGE_WARNING` of their samples
    outside the DBC's [minimum, maximum] (worst first)."""
    import numpy as np

    bad = []
    for sig in rec:
        mask = sig.out_of_range
        if mask is None or not len(sig):
            continue
        share = float(np.count_nonzero(mask)) / len(sig)
        if share > OUT_OF_RANGE_WARNING:
            bad.append((share, sig.name))
    if not bad:
        return []
    bad.sort(key=lambda x: (-x[0], x[1]))
    path = rec.metadata.source_file or "<frames>"
    return [f"{path}: {len(bad)} signal(s) with more than {OUT_OF_RANGE_WARNING:.0%} of their "
            "samples outside the DBC's [min, max]: "
            + _names([f"{name} ({share:.0%})" for share, name in bad])
            + ": is it the DBC of this bus?"]


def quantity_warnings(rec: Recording) -> list[str]:
    """Lines for the channel map's quantities that the log cannot give.

    One line names every mapped quantity with no samples (its signal was not decoded: the
    message is not in the log, or not in the DBC); one line per quantity whose unit cannot
    give the quantity's dimension (the map's file, line and key first). No map, no lines.
    """
    from dctval.core.errors import DctvalError

    cmap = rec.channel_map
    if not cmap.entries:
        return []
    path = rec.metadata.source_file or "<frames>"
    missing, out = [], []
    for quantity, entry in cmap.entries.items():
        try:
            source = rec.quantity_source(quantity)
            if source is None or not len(rec[source]):
                where = f" on channel {entry.channel}" if entry.channel is not None else ""
                missing.append(f"{quantity} ({entry.signal}{where})")
                continue
            rec.quantity(quantity)
        except DctvalError as exc:
            out.append(f"{exc}")
    if missing:
        out.insert(0, f"{path}: {len(missing)} of {len(cmap.entries)} mapped quantities have no "
                   "samples: " + ", ".join(missing) + " (is it the DBC and map of this log?)")
    return out


def missing_quantities(rec: Recording) -> list[str]:
    """The mapped quantities of ``rec`` that have no samples (in map order)."""
    from dctval.core.errors import DctvalError

    missing = []
    for quantity in rec.channel_map.entries:
        try:
            source = rec.quantity_source(quantity)
        except DctvalError:
            source = None
        if source is None or not len(rec[source]):
            missing.append(quantity)
    return missing
