"""Long logs for ``compare`` and ``diagnose``: find the launches cheaply, decode only them.

A logger's day is hundreds of millions of frames, most of them idle or cruising. Above
:data:`LONG_LOG_FRAMES` frames :func:`load_log` reads the log twice, chunk by chunk
(:func:`dctval.io.stream.frame_chunks`), never holding all of it:

1. **Detection pass**: only the frames of the messages that carry the quantities launch
   detection looks at (vehicle and wheel speeds, accelerator pedal, engine speed, clutch
   speeds and torques, as the channel map names them) are kept and decoded;
   :func:`dctval.launch.detect.detect_launches` finds the launches in them.
2. **Window pass**: every frame within each launch window (start − :data:`MARGIN_BEFORE`
   to end + :data:`MARGIN_AFTER`, overlapping windows merged) is kept and the windows are
   decoded in full.

The Recording returned holds the launch windows only; its reader counts are the whole
file's (nothing lost is hidden), its decode counts those of the windows, and
``metadata.extra["long_log"]`` plus a provenance line say what was done. Logs at or below the
threshold, and logs whose channel map names none of the detection quantities, are decoded
whole exactly as :func:`dctval.io.decode.load_recording` does.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.channels import ChannelMap
from dctval.core.recording import Recording
from dctval.io.frames import FrameTable

__all__ = ["LONG_LOG_FRAMES", "MARGIN_AFTER", "MARGIN_BEFORE", "detection_messages",
           "estimate_frames", "launch_windows", "load_log", "long_log_note"]

#: Above this many frames a log is read in two passes [frames].
LONG_LOG_FRAMES = 2_000_000
#: Decoded before a launch's start [s]: compare's 0.6 s lead-in and diagnose's 2 s road
#: stretch, with room to spare.
MARGIN_BEFORE = 3.0
#: Decoded after a launch's end (lock-up) [s]: compare's 0.5 s + 1.5 s of extra simulation
#: and diagnose's tail and minimum window, with room to spare.
MARGIN_AFTER = 3.0

#: The quantities :func:`dctval.launch.detect.detect_launches` reads.
DETECTION_QUANTITIES = ("vehicle_speed", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl",
                        "wheel_speed_rr", "accelerator_pedal", "engine_speed", "clutch1_speed",
                        "clutch2_speed", "clutch1_torque", "clutch2_torque")

#: Bytes per frame of text logs, for the size estimate (an ASC line is 45–70 bytes).
TEXT_BYTES_PER_FRAME = 40


def estimate_frames(path: str | PathLike[str]) -> int:
    """About how many frames the log holds, without reading it.

    BLF: the object count of the file header (python-can and Vector write it); other formats
    and ``.gz``: the file size over :data:`TEXT_BYTES_PER_FRAME` (over-estimates, which only
    makes a log count as long a little earlier).
    """
    path = Path(path)
    size = path.stat().st_size
    if path.suffix.lower() == ".blf" and size >= 144:
        from dctval.io.blf import FILE_HEADER

        with open(path, "rb") as f:
            head = f.read(FILE_HEADER.size)
        if len(head) == FILE_HEADER.size and head[:4] == b"LOGG":
            declared = FILE_HEADER.unpack(head)[12]
            if declared > 0:
                return int(declared)
        return size // 15  # 14.8 MB per million frames (FIELD_NOTES)
    return size // TEXT_BYTES_PER_FRAME


def detection_messages(dbc: Any, channel_map: ChannelMap | None) -> set[tuple[int, bool]]:
    """(frame id, extended) of the DBC messages carrying the detection quantities."""
    if channel_map is None:
        return set()
    by_name = {m.name: m for m in dbc.messages}
    out: set[tuple[int, bool]] = set()
    for quantity in DETECTION_QUANTITIES:
        entry = channel_map.entries.get(quantity)
        if entry is None:
            continue
        message, _, signal = entry.signal.rpartition(".")
        candidates = ([by_name[message]] if message in by_name
                      else [m for m in dbc.messages if any(s.name == signal for s in m.signals)])
        out.update((int(m.frame_id), bool(m.is_extended_frame)) for m in candidates)
    return out


def _keys(frames: FrameTable) -> np.ndarray:
    return (frames.arbitration_id.astype(np.uint64)
            | (frames.is_extended.astype(np.uint64) << np.uint64(32)))


def launch_windows(launches: Sequence[Any], before: float = MARGIN_BEFORE,
                   after: float = MARGIN_AFTER) -> list[tuple[float, float]]:
    """Launch windows [start − before, end + after] [s], overlapping ones merged."""
    spans = sorted((float(launch.start) - before, float(launch.end) + after)
                   for launch in launches)
    merged: list[tuple[float, float]] = []
    for a, b in spans:
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def _in_windows(t: np.ndarray, windows: list[tuple[float, float]]) -> np.ndarray:
    """Whether each time [s] lies in one of the (sorted, disjoint, closed) windows."""
    edges = np.array([x for w in windows for x in w])
    inside = (np.searchsorted(edges, t, side="right") % 2) == 1
    return inside | np.isin(t, edges[1::2])


def long_log_note(rec: Recording) -> str | None:
    """The report note saying a long log was read as its launch windows (else ``None``)."""
    info = rec.metadata.extra.get("long_log")
    if not info:
        return None
    if not info["windows"]:
        return (f"long log ({info['frames']} frames): no launch in the detection pass; only "
                "the detection messages were decoded")
    return (f"long log ({info['frames']} frames): {info['launches']} launch(es) found in a "
            f"first pass; only their windows (± {MARGIN_BEFORE:g}/{MARGIN_AFTER:g} s, "
            f"{info['decoded_frames']} frames) were decoded")


def load_log(log_path: str | PathLike[str],
             dbc_paths: str | PathLike[str] | Sequence[str | PathLike[str]] | None = None,
             map_path: str | PathLike[str] | ChannelMap | None = None, *,
             threshold: int | None = None, chunk_frames: int | None = None,
             progress: bool | None = None) -> Recording:
    """Decode a log for launch analysis: whole when short, its launch windows when long.

    Parameters
    ----------
    log_path
        Any log :func:`dctval.io.readers.read_frames` reads.
    dbc_paths, map_path
        As :func:`dctval.io.decode.load_recording` (the bundled rig DBC and map by default).
    threshold
        Logs with more frames than this (:func:`estimate_frames`) are read in two passes;
        default :data:`LONG_LOG_FRAMES`.
    chunk_frames
        Frames per chunk of the two passes (default :data:`dctval.io.stream.DEFAULT_CHUNK_FRAMES`).
    progress
        Progress bars on a terminal.
    """
    from dctval.io.decode import decode, load_decoding_dbc, load_recording, resolve_dbc_and_map
    from dctval.io.stream import DEFAULT_CHUNK_FRAMES, frame_chunks

    log_path = Path(log_path)
    threshold = LONG_LOG_FRAMES if threshold is None else threshold
    if not log_path.is_file() or estimate_frames(log_path) <= threshold:
        return load_recording(log_path, dbc_paths, map_path, progress=progress)
    paths, channel_map = resolve_dbc_and_map(dbc_paths, map_path)
    dbc = load_decoding_dbc(paths)
    wanted = detection_messages(dbc, channel_map)
    if not wanted:  # nothing to detect launches with: decode it all
        return load_recording(log_path, paths, channel_map, progress=progress)
    chunk = chunk_frames or DEFAULT_CHUNK_FRAMES
    wanted_keys = np.array(sorted(fid | (int(ext) << 32) for fid, ext in wanted), np.uint64)

    # pass 1: the detection messages only
    from dctval.launch.detect import detect_launches

    kept: list[FrameTable] = []
    total = 0
    for frames in frame_chunks(log_path, chunk_frames=chunk, progress=progress):
        total += len(frames)
        kept.append(frames.select(np.isin(_keys(frames), wanted_keys)
                                  & ~(frames.is_error | frames.is_remote)))
    report = kept[0].report
    coarse = decode(FrameTable.concat(kept, report), dbc, channel_map=channel_map,
                    progress=False)
    del kept
    launches = detect_launches(coarse)
    windows = launch_windows(launches)
    if not launches:  # analysed as one window by diagnose: keep the detection messages
        coarse.metadata.extra["long_log"] = {"frames": total, "windows": [],
                                             "launches": 0, "decoded": "detection messages"}
        coarse.log(f"long log ({total} frames): no launch found in the detection pass; only "
                   "the detection messages were decoded")
        return coarse

    # pass 2: every frame inside a launch window
    kept = []
    for frames in frame_chunks(log_path, chunk_frames=chunk, progress=progress):
        mask = _in_windows(frames.timestamp, windows)
        if mask.any():
            kept.append(frames.select(mask))
    table = FrameTable.concat(kept, kept[0].report)
    rec = decode(table, dbc, channel_map=channel_map, progress=progress)
    rec.metadata.extra["long_log"] = {
        "frames": total, "launches": len(launches), "decoded_frames": len(table),
        "windows": [[a, b] for a, b in windows],
        "margins": [MARGIN_BEFORE, MARGIN_AFTER]}
    rec.log(f"long log ({total} frames, over {threshold}): launches found in a first pass "
            f"over the detection messages; {len(windows)} window(s) of launch ± "
            f"{MARGIN_BEFORE:g}/{MARGIN_AFTER:g} s decoded ({len(table)} frames)")
    return rec

