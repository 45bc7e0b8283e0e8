"""Vectorised DBC decoding of a :class:`~dctval.io.frames.FrameTable` into a Recording.

Frames are grouped by (arbitration id, extended flag, channel) with one hash pass
(``pandas.factorize``) and a stable sort; each group matching a DBC message is decoded by its
:class:`~dctval.io.message_decoder.MessagePlan` with numpy shifts and masks. Values equal
cantools' ``Message.decode(data, decode_choices=False, scaling=True)`` for every frame
(``allow_truncated=True`` for short frames).

Nothing is dropped silently: error and remote frames, frames of ids the DBC does not know
(per id), frames on other channels, short frames (DLC mismatch), signal samples that did not
fit, unknown multiplexer pages and out-of-range values are all counted in
``metadata.counts``. A DBC that matches none of the log's ids is an error, so that a wrong DBC
never looks like an empty log.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dctval.core.channels import ChannelMap, bus_label, load_channel_map, parse_bus
from dctval.core.errors import InputError
from dctval.core.recording import Recording, RecordingMetadata, Signal, SignalSource
from dctval.io.dbc import dbc_label, dbc_sources, file_sha256, load_dbc
from dctval.io.dbc_cache import load_decoding_dbc
from dctval.io.frames import FrameTable
from dctval.io.message_decoder import MessagePlan

if TYPE_CHECKING:
    from cantools.database import Database

__all__ = ["decode", "load_dbc", "load_decoding_dbc", "load_recording", "resolve_dbc_and_map",
           "id_label"]

#: Count names decode adds to ``metadata.counts``.
DECODE_COUNTS = ("frames_read", "frames_decoded", "unknown_id", "error_frames",
                 "remote_frames", "other_channel", "short_frames", "long_frames", "truncated",
                 "truncated_signals", "unknown_mux", "out_of_range")

#: CAN FD data lengths [bytes]: an FD frame carries the smallest of these that holds its data.
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def id_label(arbitration_id: int, is_extended: bool) -> str:
    """``"0x1A0"`` for an 11-bit id, ``"0x18FF5001"`` (8 digits) for a 29-bit id."""
    return f"0x{arbitration_id:08X}" if is_extended else f"0x{arbitration_id:03X}"


def _group_rows(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Unique keys, their counts and the row indices of each (in file order)."""
    if keys.size == 0:
        return keys, np.zeros(0, np.int64), []
    high = int(keys.min()) >> 16
    if int(keys.max()) >> 16 == high:  # 11-bit ids on one channel: counting sort, no hashing
        small = keys.astype(np.uint16)  # the low 16 bits; the high bits are the same in all
        counts_all = np.bincount(small)
        uniques = np.flatnonzero(counts_all).astype(np.uint64) | np.uint64(high << 16)
        counts = counts_all[np.flatnonzero(counts_all)]
        order = np.argsort(small, kind="stable")
    else:  # numpy's unique, not pandas' factorize: a decode imports no pandas (~0.25 s)
        uniques, codes = np.unique(keys, return_inverse=True)
        codes = codes.reshape(-1)
        dtype = np.uint16 if uniques.size < 65536 else np.int64
        order = np.argsort(codes.astype(dtype), kind="stable")
        counts = np.bincount(codes, minlength=uniques.size)
    splits = np.split(order, np.cumsum(counts)[:-1])
    return uniques, counts, splits


def _hash_in_background(path: Path | None) -> tuple[threading.Thread | None, dict[str, str]]:
    """Start hashing the log in a thread (hashlib releases the GIL) while decoding runs."""
    out: dict[str, str] = {}
    if path is None or not path.is_file():
        return None, out

    def work() -> None:
        try:
            out["sha256"] = file_sha256(path)
        except OSError as exc:
            out["error"] = str(exc)

    thread = threading.Thread(target=work, name="dctval-sha256", daemon=True)
    thread.start()
    return thread, out


def decode(frames: FrameTable,
           dbc: Database | str | PathLike[str] | Sequence[str | PathLike[str]]
           | Mapping[int, Database | str | PathLike[str]], *,
           channel_map: ChannelMap | None = None,
           channel: int | str | None = None, progress: bool | None = None) -> Recording:
    """Decode every frame of ``frames`` with ``dbc`` into a :class:`Recording`.

    Parameters
    ----------
    frames
        The frames of one log (from :func:`dctval.io.readers.read_frames`).
    dbc
        A cantools database, e.g. from :func:`load_dbc` (or a path / list of paths); or a
        mapping channel → database (or path) that binds each DBC to its own bus, e.g.
        ``{0: rig_db, 1: vehicle_db}`` or ``{"CAN1": rig_db, "CAN2": vehicle_db}`` (frames
        on other channels are counted as ``other_channel``; ``channel`` must then be
        ``None``).
    channel_map
        Attached to the recording, so ``rec.quantity("engine_speed")`` works.
    channel
        Decode only frames of this CAN channel (a DBC bound to one bus); frames of other
        channels are counted as ``other_channel``. An ``int`` is dctval's channel number
        (``FrameTable.channel``, python-can's); a string is the channel as the log's own tool
        names it (``"CAN1"`` or ``"1"`` for a Vector log's first channel, ``"can0"``,
        ``"bus 0"``; see :func:`dctval.core.channels.parse_bus`).
    progress
        Show a progress bar on a terminal (default: when stderr is a TTY).

    Returns
    -------
    Recording
        One signal ``"Message.Signal"`` per decoded DBC signal, in the DBC's unit, with
        ``t`` the frame timestamps [s]. When a message arrives on several channels (and no
        ``channel`` is given), the channel with the most frames gets the plain name and the
        others ``"Message.Signal@<channel>"``.

    Raises
    ------
    InputError
        The DBC matches none of the frame ids in the log.
    """
    fmt = frames.report.format
    if isinstance(dbc, Mapping):
        if channel is not None:
            raise InputError(None, "give either a DBC per channel or one channel, not both")
        buses: dict[int, object] = {}
        for key, db in dbc.items():
            number = _channel_number(key, frames)
            if number in buses:
                raise InputError(None, f"channel {key!r} is given twice (it is "
                                 f"{bus_label(number, fmt)} of this {fmt} log)")
            buses[number] = db
        return _decode_buses(frames, buses, channel_map=channel_map, progress=progress)
    if channel is not None:
        channel = _channel_number(channel, frames)
    report = frames.report
    hasher = _hash_in_background(Path(report.path) if report.path else None)
    return _decode(frames, dbc, channel_map=channel_map, channel=channel, progress=progress,
                   hasher=hasher)


def _channel_number(channel: int | str, frames: FrameTable) -> int:
    """dctval's number of a channel given as a number (dctval's) or a name (the log's)."""
    if isinstance(channel, (int, np.integer)) and not isinstance(channel, bool):
        return int(channel)
    return parse_bus(channel, frames.report.format, path=frames.report.path or None)


def channel_counts(frames: FrameTable) -> dict[int, int]:
    """Data frames per channel (dctval's numbers; -1 for frames without a channel)."""
    usable = ~(frames.is_error | frames.is_remote)
    values, counts = np.unique(frames.channel[usable], return_counts=True)
    return {int(v): int(c) for v, c in zip(values.tolist(), counts.tolist())}


def _decode(frames: FrameTable, dbc, *, channel_map: ChannelMap | None, channel: int | None,
            progress: bool | None, hasher, require_match: bool = True,
            plans: dict | None = None) -> Recording:
    """:func:`decode` with one database; ``hasher`` from :func:`_hash_in_background`.

    ``require_match=False`` decodes one chunk of a longer log
    (:mod:`dctval.io.stream_decode`): a chunk without any frame of the DBC or of the channel
    is no error there (the whole log's check is the caller's). ``plans``: the messages'
    decoding plans, kept by the caller from chunk to chunk of the same ``dbc``.
    """
    from dctval.core.progress import Progress

    if isinstance(dbc, (str, PathLike, list, tuple)):
        dbc = load_decoding_dbc(dbc)
    report = frames.report
    log_name = report.path or "<frames>"
    n = len(frames)
    counts = dict.fromkeys(DECODE_COUNTS, 0)
    counts["frames_read"] = n
    counts["error_frames"] = int(np.count_nonzero(frames.is_error))
    counts["remote_frames"] = int(np.count_nonzero(frames.is_remote & ~frames.is_error))
    usable = ~(frames.is_error | frames.is_remote)
    if channel is not None:
        on_channel = frames.channel == channel
        counts["other_channel"] = int(np.count_nonzero(usable & ~on_channel))
        if require_match and counts["other_channel"] and not np.any(usable & on_channel):
            present = np.unique(frames.channel[usable])
            fmt = report.format
            raise InputError(log_name, f"no data frames on channel {bus_label(channel, fmt)}; "
                             "the log has channel(s) "
                             + ", ".join(bus_label(int(c), fmt) for c in present))
        usable &= on_channel
    every = bool(usable.all())
    rows_usable = np.arange(n, dtype=np.int64) if every else np.flatnonzero(usable)

    def pick(a: np.ndarray) -> np.ndarray:
        return a if every else a[rows_usable]

    keys = pick(frames.arbitration_id).astype(np.uint64)
    keys |= pick(frames.is_extended).astype(np.uint64) << np.uint64(32)
    channels = pick(frames.channel)
    if channels.size and (channels.min() != channels.max() or channels[0] != -1):
        keys |= (channels.astype(np.int64) + 1).astype(np.uint64) << np.uint64(33)
    uniques, group_counts, splits = _group_rows(keys)

    messages = {(int(m.frame_id), bool(m.is_extended_frame)): m for m in dbc.messages}
    if plans is None:
        plans = {}
    unknown: dict[str, int] = {}
    matched: list[tuple[object, int, np.ndarray]] = []
    for key, count, rows in zip(uniques, group_counts, splits):
        key = int(key)
        frame_id, ext, ch = key & 0xFFFFFFFF, bool((key >> 32) & 1), (key >> 33) - 1
        message = messages.get((frame_id, ext))
        if message is None:
            label = id_label(frame_id, ext)
            unknown[label] = unknown.get(label, 0) + int(count)
            counts["unknown_id"] += int(count)
            continue
        matched.append((message, ch, rows if every else rows_usable[rows]))
    n_ids = len({(int(k) & 0x1FFFFFFFF) for k in uniques})
    if require_match and n_ids and not matched:
        top = sorted(unknown.items(), key=lambda kv: (-kv[1], kv[0]))[:5]
        raise InputError(dbc_label(dbc), f"matches none of the {n_ids} frame ids in {log_name} "
                         "(is it the DBC of this bus?); the log's busiest ids: "
                         + ", ".join(f"{k} ({v} frames)" for k, v in top))

    # the busiest channel of each message keeps the plain signal names
    per_channel: dict[str, dict[int, int]] = {}
    for message, ch, rows in matched:
        per_channel.setdefault(message.name, {})[ch] = rows.size
    busiest = {name: max(chs, key=lambda c: (chs[c], -c)) for name, chs in per_channel.items()}

    signals: list[Signal] = []
    dlc_mismatch: dict[str, dict] = {}
    bar = Progress(sum(r.size for _, _, r in matched), "decode", enabled=progress)
    with bar:
        for message, ch, rows in sorted(matched, key=lambda x: (x[0].frame_id, x[1])):
            key = (int(message.frame_id), bool(message.is_extended_frame))
            plan = plans.get(key) or plans.setdefault(key, MessagePlan(message))
            dlc = frames.dlc[rows]
            result = plan.decode(frames.data, dlc, rows)
            t = frames.timestamp[rows]
            counts["frames_decoded"] += int(rows.size)
            long_frames = _count_dlc_mismatch(dlc_mismatch, message, dlc, result.short_frames,
                                              result.truncated_signals)
            counts["long_frames"] += long_frames
            for name in ("short_frames", "truncated_signals", "unknown_mux", "out_of_range"):
                counts[name] += getattr(result, name)
            suffix = "" if busiest[message.name] == ch else f"@{ch}"
            channel_no = None if ch < 0 else int(ch)
            for s in message.signals:
                decoded = result.signals.get(s.name)
                if decoded is None:
                    continue
                st = t if decoded.rows.size == rows.size else t[decoded.rows]
                choices = ({int(k): str(v) for k, v in s.choices.items()}
                           if s.choices else None)
                signals.append(Signal(
                    name=f"{message.name}.{s.name}{suffix}", t=st, values=decoded.values,
                    unit=s.unit or "", choices=choices,
                    source=SignalSource(message.name, s.name, channel_no,
                                        int(message.frame_id)),
                    out_of_range=decoded.out_of_range))
            bar.update(rows.size)
    counts["truncated"] = counts["short_frames"]
    return _build_recording(frames, dbc, signals, counts, unknown, channel_map, channel,
                            hasher, dlc_mismatch)


#: Counts that :func:`_decode_buses` adds up over the buses (the others are per log).
PER_BUS_COUNTS = ("frames_decoded", "unknown_id", "short_frames", "long_frames", "truncated",
                  "truncated_signals", "unknown_mux", "out_of_range")


def _decode_buses(frames: FrameTable, dbcs: Mapping, *, channel_map: ChannelMap | None,
                  progress: bool | None) -> Recording:
    """Decode each channel with its own DBC and join the results into one Recording.

    A message name found on two buses keeps the plain name on the first channel (in the
    mapping's order) and gets ``"@<channel>"`` on the others; unknown ids are labelled
    ``"0x123@<channel>"``.
    """
    if not dbcs:
        raise InputError(None, "no DBC given for any channel")
    report = frames.report
    hasher = _hash_in_background(Path(report.path) if report.path else None)
    done = (None, {})  # the log is hashed once, by the first bus
    recs: list[tuple[int, Recording]] = []
    for ch, db in dbcs.items():
        recs.append((int(ch), _decode(frames, db, channel_map=None, channel=int(ch),
                                      progress=progress, hasher=hasher if not recs else done)))
    first = recs[0][1]
    counts = dict(first.metadata.counts)
    for name in PER_BUS_COUNTS:
        counts[name] = sum(r.metadata.counts.get(name, 0) for _, r in recs)
    usable = ~(frames.is_error | frames.is_remote)
    counts["other_channel"] = int(np.count_nonzero(
        usable & ~np.isin(frames.channel, [ch for ch, _ in recs])))
    extra = dict(first.metadata.extra)
    extra["channel"] = None
    extra["dbc"] = []
    extra["unknown_ids"] = {}
    extra["dlc_mismatch"] = {}
    signals: list[Signal] = []
    names: set[str] = set()
    for ch, rec in recs:
        extra["dbc"] += [dict(entry, channel=ch) for entry in rec.metadata.extra["dbc"]]
        for label, n in rec.metadata.extra["unknown_ids"].items():
            extra["unknown_ids"][f"{label}@{ch}"] = n
        for name, entry in rec.metadata.extra["dlc_mismatch"].items():
            extra["dlc_mismatch"][name if name not in extra["dlc_mismatch"] else
                                  f"{name}@{ch}"] = entry
        for sig in rec:
            if sig.name in names:
                sig = dataclasses.replace(sig, name=f"{sig.name}@{ch}")
            names.add(sig.name)
            signals.append(sig)
    extra["unknown_ids"] = dict(sorted(extra["unknown_ids"].items(),
                                       key=lambda kv: (-kv[1], kv[0])))
    metadata = dataclasses.replace(first.metadata, counts=counts, extra=extra)
    rec = Recording(signals, metadata=metadata, channel_map=channel_map)
    rec.log(first.provenance[0])
    for ch, r in recs:
        for step in r.provenance[1:]:
            rec.log(f"channel {ch}: {step}")
    rec.log(f"decoded channels {', '.join(bus_label(ch, report.format) for ch, _ in recs)} "
            "with their own DBCs; "
            f"{counts['other_channel']} data frames on other channels")
    return rec


def fd_frame_length(length: int) -> int:
    """The data length [bytes] a CAN FD frame needs for a ``length``-byte message."""
    return next((k for k in FD_LENGTHS if k >= length), FD_LENGTHS[-1])


def _count_dlc_mismatch(table: dict[str, dict], message, dlc: np.ndarray, short: int,
                        truncated: int = 0) -> int:
    """Record the data lengths of a message's frames that differ from its DBC length.

    A frame is *short* when it has fewer bytes than the DBC message and *long* when it has
    more than the message needs (for CAN FD: more than the FD length that holds it).
    Returns the number of long frames; ``table[message.name]`` gets ``dbc_length`` [bytes],
    ``frames``, ``short``, ``long``, ``truncated_signals`` (signal values the short frames
    could not hold) and ``lengths`` (data length → frames) of the mismatches.
    """
    length = int(message.length)
    longest = fd_frame_length(length) if length > 8 or message.is_fd else length
    long_frames = int(np.count_nonzero(dlc > longest))
    if not short and not long_frames:
        return 0
    values, n = np.unique(dlc[(dlc < length) | (dlc > longest)], return_counts=True)
    entry = table.setdefault(message.name, {"dbc_length": length, "frames": 0, "short": 0,
                                            "long": 0, "truncated_signals": 0, "lengths": {}})
    entry["frames"] += int(dlc.size)
    entry["short"] += int(short)
    entry["truncated_signals"] += int(truncated)
    entry["long"] += long_frames
    for v, k in zip(values.tolist(), n.tolist()):
        entry["lengths"][int(v)] = entry["lengths"].get(int(v), 0) + int(k)
    return long_frames


def _build_recording(frames: FrameTable, dbc, signals: list[Signal], counts: dict[str, int],
                     unknown: dict[str, int], channel_map: ChannelMap | None,
                     channel: int | None, hasher, dlc_mismatch: dict[str, dict]) -> Recording:
    report = frames.report
    for name, value in report.counts.items():
        counts[name if name not in counts else f"reader_{name}"] = int(value)
    path = Path(report.path) if report.path else None
    thread, digest = hasher
    if thread is not None:
        thread.join()
    sha = digest.get("sha256")
    start = float(frames.timestamp[0]) if len(frames) else 0.0
    unknown_sorted = dict(sorted(unknown.items(), key=lambda kv: (-kv[1], kv[0])))
    metadata = RecordingMetadata(
        source_file=str(path) if path else None, sha256=sha, start_time=start, counts=counts,
        extra={
            "unknown_ids": unknown_sorted,
            "format": report.format,
            "read_problems": list(report.problems),
            "read_counts": dict(report.counts),
            "read_first": dict(report.first),
            "dlc_mismatch": dlc_mismatch,
            "dbc": [{"path": p, "sha256": h} for p, h in dbc_sources(dbc)],
            "channel": channel,
            "channels": channel_counts(frames),
        })
    rec = Recording(signals, metadata=metadata, channel_map=channel_map)
    rec.log(f"read {path.name if path else '<frames>'} ({report.format or 'frames'}, "
            f"{len(frames)} frames)")
    for p, h in dbc_sources(dbc) or [("<DBC built in code>", "-")]:
        rec.log(f"decoded with {p} sha256 {h}")
    if channel is not None:
        rec.log(f"decoded channel {bus_label(channel, report.format)} only "
                f"({counts['other_channel']} frames on other channels)")
    rec.log(f"decoded {counts['frames_decoded']} of {counts['frames_read']} frames: "
            f"{counts['unknown_id']} of unknown id in {len(unknown)} ids, "
            f"{counts['error_frames']} error, {counts['remote_frames']} remote, "
            f"{counts['short_frames']} short, {counts['long_frames']} long, "
            f"{counts['out_of_range']} values out of range")
    return rec


def resolve_dbc_and_map(
        dbc_paths: str | PathLike[str] | Sequence[str | PathLike[str]] | None = None,
        map_path: str | PathLike[str] | ChannelMap | None = None,
) -> tuple[list[Path], ChannelMap | None]:
    """The DBC files and channel map to use, with the bundled defaults filled in.

    No DBC given: the bundled rig DBC. No map given: the bundled rig map when the rig DBC is
    among the DBCs — recognised by its bytes, so a copy (the checkout's ``dbc/`` beside an
    installed package) counts too — otherwise no map (quantities are then unavailable,
    signals are not).
    """
    from dctval.core.resources import default_channel_map, default_dbc

    if dbc_paths is None or (not isinstance(dbc_paths, (str, PathLike)) and not dbc_paths):
        paths = [default_dbc()]
    elif isinstance(dbc_paths, (str, PathLike)):
        paths = [Path(dbc_paths)]
    else:
        paths = [Path(p) for p in dbc_paths]
    if isinstance(map_path, ChannelMap):
        return paths, map_path
    if map_path is None:
        rig = default_dbc()
        rig_bytes = rig.read_bytes() if rig.is_file() else None
        if rig_bytes is not None and any(
            p.resolve() == rig.resolve() or p.read_bytes() == rig_bytes
            for p in paths if p.is_file()
        ):
            map_path = default_channel_map()
    return paths, load_channel_map(map_path) if map_path is not None else None


def load_recording(log_path: str | PathLike[str],
                   dbc_paths: str | PathLike[str] | Sequence[str | PathLike[str]] | None = None,
                   map_path: str | PathLike[str] | ChannelMap | None = None, *,
                   channel: int | str | None = None,
                   progress: bool | None = None) -> Recording:
    """Read a log and decode it: the one call most users need.

    Parameters
    ----------
    log_path
        Any log format :func:`dctval.io.readers.read_frames` reads.
    dbc_paths
        DBC file(s); default the bundled test-rig DBC ``dbc/dctval_rig.dbc``.
    map_path
        TOML channel map (or a :class:`ChannelMap`); default the bundled rig map when the rig
        DBC is used, none otherwise.
    channel
        Decode only this CAN channel (dctval's number, or the log's own name as a string).
    progress
        Progress bars on a terminal.
    """
    from dctval.io.readers import read_frames

    paths, channel_map = resolve_dbc_and_map(dbc_paths, map_path)
    dbc = load_decoding_dbc(paths)
    frames = read_frames(log_path, progress=progress)
    return decode(frames, dbc, channel_map=channel_map, channel=channel, progress=progress)
