"""Encode a :class:`~dctval.core.recording.Recording` back into CAN frames with a DBC.

This is the inverse of :mod:`dctval.io.decode`: every DBC message that has a
``GenMsgCycleTime`` is sent at its own cycle time, with a seeded timing jitter, and every
signal of it is filled from the recording:

1. a signal of the recording named ``"Message.Signal"`` (a decoded recording round-trips), or
2. the canonical quantity the channel map assigns to that DBC signal, read in SI with
   :meth:`Recording.quantity` and converted back to the DBC's unit (:mod:`dctval.core.channels`),
3. otherwise a *counter* (name contains ``counter``, ``cnt``, ``alive`` or ``rolling``)
   counts up by one per frame, modulo its bit range, and every other signal is sent at its
   DBC initial value (``GenSigStartValue``), or 0, clipped into [minimum, maximum].

A multiplexed message sends its pages in turn (page ``k mod n_pages`` in frame *k*), each
frame carrying the multiplexer value and the signals of that page.

Values are interpolated linearly at the frame time (a zero-order hold for signals with a
value table and for ``gear``), clipped to the signal's [minimum, maximum] and quantised to
the DBC resolution (``raw = round((x − offset) / scale)``). The bit packing is vectorised
over all frames of a message; it follows the DBC bit numbering (Intel and Motorola) and is
cross-checked against :meth:`cantools.database.can.Message.encode` in the tests.

Nothing is dropped silently: the returned table's ``report`` counts the frames per message,
the signals sent at their default, the clipped and non-finite samples and the messages that
were not sent because they have no cycle time.
"""

from __future__ import annotations

import re
import zlib
from dataclasses import dataclass
from os import PathLike
from typing import Any

import numpy as np

from dctval.core.channels import QUANTITIES, ChannelMap, si_conversion
from dctval.core.errors import InputError
from dctval.core.recording import Recording, Signal
from dctval.io.frames import MAX_DATA, FrameTable, ReadReport
from dctval.io.writers import WRITERS, write_log

__all__ = ["WRITERS", "DEFAULT_JITTER", "SignalLayout", "encode_recording", "frame_times",
           "pack_signal", "signal_layout", "to_raw", "write_log", "write_recording_log"]

#: Default standard deviation of the frame timing jitter [s] (0.1 ms).
DEFAULT_JITTER = 1e-4

#: Jitter is clipped to this fraction of the cycle time so a message never overtakes itself.
MAX_JITTER_FRACTION = 0.45

_COUNTER = re.compile(r"(counter|cnt|alive|rolling)", re.IGNORECASE)
_HOLD_QUANTITIES = {"gear"}


@dataclass(frozen=True)
class SignalLayout:
    """Where the bits of one DBC signal sit in the payload.

    Attributes
    ----------
    name
        DBC signal name.
    bits
        Payload bit index (``8·byte + bit``) of each raw bit, least significant raw bit first.
    is_signed
        Two's complement raw value.
    is_float
        IEEE float raw value (32 or 64 bit).
    """

    name: str
    bits: np.ndarray
    is_signed: bool
    is_float: bool

    @property
    def length(self) -> int:
        """Number of raw bits."""
        return int(self.bits.shape[0])


def signal_layout(signal: Any) -> SignalLayout:
    """The payload bit of each raw bit of a cantools signal.

    Intel (``little_endian``): raw bit *k* sits at payload bit ``start + k``. Motorola
    (``big_endian``): ``start`` is the most significant bit in the DBC's sawtooth numbering;
    the following bits run down within a byte and continue at bit 7 of the next byte.

    Parameters
    ----------
    signal
        A :class:`cantools.database.can.Signal`.
    """
    length = int(signal.length)
    if signal.byte_order == "little_endian":
        bits = int(signal.start) + np.arange(length)
    else:
        msb_first = np.empty(length, dtype=np.int64)
        pos = int(signal.start)
        for j in range(length):
            msb_first[j] = pos
            pos = pos + 15 if pos % 8 == 0 else pos - 1
        bits = msb_first[::-1].copy()
    return SignalLayout(signal.name, bits.astype(np.int64), bool(signal.is_signed),
                        bool(signal.is_float))


def to_raw(values: np.ndarray, signal: Any) -> tuple[np.ndarray, int]:
    """Physical values in the DBC unit → raw integers, clipped and rounded.

    Parameters
    ----------
    values
        Physical values in the signal's DBC unit (not SI).
    signal
        A :class:`cantools.database.can.Signal`.

    Returns
    -------
    raw, clipped
        The raw values as int64 (float bit patterns for float signals, as uint64 viewed as
        int64) and the number of values that were clipped into the signal's range.
    """
    x = np.asarray(values, dtype=np.float64)
    lo = signal.minimum
    hi = signal.maximum
    clipped = 0
    if lo is not None or hi is not None:
        lo_v = -np.inf if lo is None else float(lo)
        hi_v = np.inf if hi is None else float(hi)
        if lo_v <= hi_v and not (lo_v == 0.0 and hi_v == 0.0):
            outside = (x < lo_v) | (x > hi_v)
            clipped += int(np.count_nonzero(outside))
            x = np.clip(x, lo_v, hi_v)
    scale = float(signal.scale)
    offset = float(signal.offset)
    if signal.is_float:
        raw_f = (x - offset) / scale
        if signal.length == 32:
            return raw_f.astype(np.float32).view(np.uint32).astype(np.int64), clipped
        return raw_f.astype(np.float64).view(np.int64), clipped
    raw = np.rint((x - offset) / scale)
    length = int(signal.length)
    if signal.is_signed:
        rmin, rmax = -(2 ** (length - 1)), 2 ** (length - 1) - 1
    else:
        rmin, rmax = 0, 2**length - 1
    outside = (raw < rmin) | (raw > rmax)
    clipped += int(np.count_nonzero(outside))
    return np.clip(raw, rmin, rmax).astype(np.int64), clipped


def pack_signal(data: np.ndarray, raw: np.ndarray, layout: SignalLayout) -> None:
    """OR the raw values of one signal into the payload matrix ``data`` (``N × bytes``)."""
    value = raw.astype(np.int64).view(np.uint64)
    if layout.length < 64:
        value = value & np.uint64((1 << layout.length) - 1)
    for k, pos in enumerate(layout.bits):
        bit = ((value >> np.uint64(k)) & np.uint64(1)).astype(np.uint8)
        data[:, pos // 8] |= bit << np.uint8(pos % 8)


def frame_times(t_start: float, t_end: float, cycle: float, rng: np.random.Generator,
                jitter: float = DEFAULT_JITTER) -> np.ndarray:
    """Send times of one cyclic message [s].

    The first frame comes at a random phase in ``[0, cycle)`` after ``t_start``; each frame
    is shifted by a normal jitter of standard deviation ``jitter``, clipped to
    ±:data:`MAX_JITTER_FRACTION` of the cycle so the frames of one message keep their order;
    times stay inside ``[t_start, t_end]``.

    Parameters
    ----------
    t_start, t_end
        Span to fill [s].
    cycle
        Cycle time [s].
    rng
        Seeded generator.
    jitter
        Standard deviation of the timing jitter [s]; 0 for an exact schedule.
    """
    if cycle <= 0:
        raise ValueError("cycle time must be positive")
    phase = float(rng.uniform(0.0, cycle))
    n = int(np.floor((t_end - t_start - phase) / cycle + 1e-9)) + 1
    if n <= 0:
        return np.empty(0)
    nominal = t_start + phase + cycle * np.arange(n)
    if jitter > 0:
        limit = MAX_JITTER_FRACTION * cycle
        shift = np.clip(rng.normal(0.0, jitter, n), -limit, limit)
        times = nominal + shift
    else:
        times = nominal
    return np.clip(times, t_start, t_end)


def _mux_pages(message: Any, n: int) -> np.ndarray | None:
    """The multiplexer value of each of ``n`` frames: the pages in turn, or ``None``."""
    if not message.is_multiplexed():
        return None
    ids = sorted({i for sig in message.signals for i in (sig.multiplexer_ids or ())})
    if not ids:
        return None
    return np.asarray(ids, dtype=np.int64)[np.arange(n) % len(ids)]


def _zero_order_hold(signal: Signal, t: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(signal.t, t, side="right") - 1
    idx = np.clip(idx, 0, len(signal) - 1)
    return signal.values.astype(np.float64)[idx]


def _mapped_quantities(channel_map: ChannelMap, message: Any, sig: Any) -> str | None:
    full = f"{message.name}.{sig.name}"
    for quantity, target in channel_map.channels.items():
        if target == full or target == sig.name:
            return quantity
    return None


def _default_physical(sig: Any) -> float:
    value = sig.initial if sig.initial is not None else 0.0
    if isinstance(value, str):  # a choice label
        value = sig.choice_to_number(value)
    value = float(value)
    if sig.minimum is not None and value < sig.minimum:
        value = float(sig.minimum)
    if sig.maximum is not None and value > sig.maximum and sig.maximum != sig.minimum:
        value = float(sig.maximum)
    return value


def _source_signal(rec: Recording, message: Any, sig: Any,
                   channel_map: ChannelMap) -> tuple[Signal | None, str]:
    """The recording's signal for a DBC signal, in the DBC unit, and how it was found."""
    full = f"{message.name}.{sig.name}"
    if full in rec.names:
        src = rec[full]
        if (src.unit or "") == (sig.unit or ""):
            return src, "signal"
        si = src.to_si()
        target_unit, factor, offset = si_conversion(sig.unit, full)
        if si.unit != target_unit and si.unit == "1" and (src.unit or "1") == "1":
            # a dimensionless raw value (a gear, a flag) in a signal whose DBC unit is text
            # that is no unit ("gear", "flag", a value table): written as it is
            target_unit, factor, offset = si.unit, 1.0, 0.0
        if si.unit != target_unit:
            raise InputError(None, f"signal {full!r} is in {src.unit!r} but the DBC says "
                             f"{sig.unit!r}")
        return Signal(full, si.t, (si.values - offset) / factor, sig.unit or ""), "signal"
    quantity = _mapped_quantities(channel_map, message, sig)
    if quantity is None or not rec.has_quantity(quantity):
        return None, "default"
    si = rec.quantity(quantity)
    target_unit, factor, offset = si_conversion(sig.unit, full,
                                                quantity if quantity in QUANTITIES else None)
    expected = QUANTITIES.get(quantity, si.unit)
    if target_unit != expected:
        raise InputError(channel_map.source, f"quantity {quantity!r} ({expected}) is mapped to "
                         f"{full!r} whose DBC unit {sig.unit!r} is {target_unit}",
                         f"key channels.{quantity}")
    values = (si.values.astype(np.float64) - offset) / factor
    return Signal(quantity, si.t, values, sig.unit or "", choices=si.choices), "quantity"


def _span(rec: Recording, dbc: Any, channel_map: ChannelMap) -> tuple[float, float]:
    starts, ends = [], []
    for message in dbc.messages:
        for sig in message.signals:
            src, how = _source_signal(rec, message, sig, channel_map)
            if src is not None and len(src):
                starts.append(float(src.t[0]))
                ends.append(float(src.t[-1]))
    if not starts:
        raise InputError(None, "no signal of the recording matches a DBC signal or a mapped "
                         "quantity; nothing to encode")
    return max(starts), min(ends)


def encode_recording(rec: Recording, dbc: Any, channel_map: ChannelMap | None = None, *,
                     seed: int = 0, jitter: float = DEFAULT_JITTER, start_time: float = 0.0,
                     channel: int = 0, sampling: str = "interpolate") -> FrameTable:
    """CAN frames that carry the signals of ``rec``, one DBC message at its cycle time each.

    Parameters
    ----------
    rec
        The recording (simulated, with canonical quantity names in SI, or decoded).
    dbc
        A :class:`cantools.database.Database`; messages without ``GenMsgCycleTime`` are not
        sent (counted as ``messages_without_cycle_time``).
    channel_map
        Which DBC signal carries which quantity; the recording's own map by default.
    seed
        Seed of the timing jitter and phases; the same seed gives identical frames.
    jitter
        Standard deviation of each frame's timing jitter [s].
    start_time
        Added to the recording's times [s]: the absolute (POSIX) time of ``t = 0`` of a
        simulation, or 0 to keep a decoded recording's times.
    channel
        CAN channel of every frame (0-based, as python-can numbers them).
    sampling
        ``"interpolate"``: each value linearly interpolated at the frame time (signals with a
        value table and ``gear`` held); ``"hold"``: the latest sample at or before the frame
        time, as an ECU sends the last value it has (keeps a sensor's own samples and noise).

    Returns
    -------
    FrameTable
        Frames sorted by time; ``report.counts`` holds ``frames``, ``frames.<Message>``,
        ``signals_from_recording``, ``signals_default``, ``counters``, ``clipped_values``,
        ``nonfinite_values`` and ``messages_without_cycle_time``.
    """
    if sampling not in ("interpolate", "hold"):
        raise ValueError(f"sampling must be 'interpolate' or 'hold', not {sampling!r}")
    channel_map = channel_map if channel_map is not None else rec.channel_map
    report = ReadReport(path=rec.metadata.source_file or "", format="encode")
    t_lo, t_hi = _span(rec, dbc, channel_map)
    tables: list[FrameTable] = []
    for message in dbc.messages:
        cycle_ms = message.cycle_time
        if not cycle_ms:
            report.problem(f"message {message.name}", "no GenMsgCycleTime: not sent",
                           count_as="messages_without_cycle_time")
            continue
        rng = np.random.default_rng([seed, zlib.crc32(message.name.encode())])
        t = frame_times(t_lo, t_hi, cycle_ms * 1e-3, rng, jitter)
        n = t.shape[0]
        length = int(message.length)
        data = np.zeros((n, MAX_DATA), np.uint8)
        pages = _mux_pages(message, n)
        for sig in message.signals:
            src, how = _source_signal(rec, message, sig, channel_map)
            where = f"{message.name}.{sig.name}"
            rows = None if pages is None or not sig.multiplexer_ids else np.isin(
                pages, sig.multiplexer_ids)
            if pages is not None and sig.is_multiplexer:
                raw, clipped = pages.astype(np.int64), 0
            elif src is not None:
                hold = (sampling == "hold" or bool(sig.choices) or bool(src.choices)
                        or src.name in _HOLD_QUANTITIES)
                values = _zero_order_hold(src, t) if hold else src.interp(t)
                bad = ~np.isfinite(values)
                if bad.any():
                    report.count("nonfinite_values", int(bad.sum()))
                    values = np.where(bad, _default_physical(sig), values)
                report.count("signals_from_recording")
                raw, clipped = to_raw(values, sig)
            elif _COUNTER.search(sig.name) and not sig.is_float:
                raw = np.arange(n, dtype=np.int64) % (2 ** int(sig.length))
                clipped = 0
                report.count("counters")
            else:
                default = _default_physical(sig)
                raw, clipped = to_raw(np.full(n, default), sig)
                report.problem(where, f"not in the recording: sent at its default {default:g}",
                               count_as="signals_default")
            if clipped:
                report.count("clipped_values", clipped)
                report.problem(where, f"{clipped} values clipped into the DBC range")
            if rows is None:
                pack_signal(data, raw, signal_layout(sig))
            else:
                page_data = data[rows]
                pack_signal(page_data, raw[rows], signal_layout(sig))
                data[rows] = page_data
        report.count(f"frames.{message.name}", n)
        table = FrameTable.empty(n)
        table.timestamp[:] = t + start_time
        table.channel[:] = channel
        table.arbitration_id[:] = message.frame_id
        table.is_extended[:] = bool(message.is_extended_frame)
        table.is_fd[:] = bool(message.is_fd)
        table.dlc[:] = length
        table.data[:] = data
        tables.append(table)
    frames = FrameTable.concat(tables, report)
    order = np.argsort(frames.timestamp, kind="stable")
    frames = frames.select(order)
    frames.report = report
    report.count("frames", len(frames))
    return frames


def write_recording_log(rec: Any, path: str | PathLike[str], dbc: Any = None,
                        channel_map: Any = None, *, seed: int = 0, jitter: float | None = None,
                        start_time: float = 0.0, progress: bool | None = None) -> FrameTable:
    """Encode a recording with a DBC and write it as a CAN log (e.g. ``dctval simulate -o x.blf``).

    Parameters
    ----------
    rec
        The recording (a simulation with canonical quantities in SI, or a decoded log).
    path
        Output log; the suffix picks the format (:data:`WRITERS`).
    dbc
        A cantools database, or ``None`` for the bundled test-rig DBC.
    channel_map
        The channel map; ``None`` for the map bundled with the rig DBC (when ``dbc`` is
        ``None``) or the recording's own map.
    seed
        Seed of the frame timing jitter.
    jitter
        Timing jitter, 1 σ [s]; default :data:`dctval.io.encode.DEFAULT_JITTER`.
    start_time
        POSIX time of the recording's ``t = 0`` [s].
    progress
        Progress bar on a terminal.

    Returns
    -------
    FrameTable
        The frames written, with the encoder's report.
    """
    if dbc is None:
        from dctval.core.channels import load_channel_map
        from dctval.core.resources import default_channel_map, default_dbc
        from dctval.io.dbc import load_dbc

        dbc = load_dbc(default_dbc())
        if channel_map is None:
            channel_map = load_channel_map(default_channel_map())
    frames = encode_recording(rec, dbc, channel_map, seed=seed,
                              jitter=DEFAULT_JITTER if jitter is None else jitter,
                              start_time=start_time)
    write_log(frames, path, progress=progress)
    return frames
