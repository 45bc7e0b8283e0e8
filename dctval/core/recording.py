"""The one central data object: a :class:`Recording` of named :class:`Signal` s.

A decoded test log and a simulated launch are both a ``Recording``; every later step
(launch metrics, spectra, validation, reports) treats them alike. Each signal carries its own
time base [s], values, unit and source. The recording carries metadata (source file and its
sha256, start time, frame counts) and a provenance list of the steps applied, in the spirit
of ObsPy's ``Trace.stats.processing``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dctval.core.atomic import atomic_path
from dctval.core.channels import QUANTITIES, ChannelMap, parse_bus, quantity_values, to_si
from dctval.core.errors import DctvalError

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True)
class SignalSource:
    """Where a decoded signal came from.

    Attributes
    ----------
    message
        DBC message name.
    signal
        DBC signal name.
    channel
        CAN channel the frames were read from, if known.
    frame_id
        Arbitration id of the message.
    """

    message: str
    signal: str
    channel: int | None = None
    frame_id: int | None = None


@dataclass
class Signal:
    """One named signal.

    Attributes
    ----------
    name
        ``"Message.Signal"`` for decoded signals, the quantity name for simulated ones.
    t
        Sample times [s], float64, non-decreasing for well-formed logs.
    values
        Sample values in ``unit``; integer codes for signals with choices.
    unit
        Unit string (``"rpm"`` as in the DBC, or an SI unit such as ``"rad/s"``).
    source
        Message, signal and channel of a decoded signal; ``None`` for computed signals.
    choices
        Value table of the DBC (code → label), when the signal has one.
    out_of_range
        Boolean mask of samples outside the DBC's [minimum, maximum], when checked.
    """

    name: str
    t: np.ndarray
    values: np.ndarray
    unit: str
    source: SignalSource | None = None
    choices: dict[int, str] | None = None
    out_of_range: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=np.float64)
        self.values = np.asarray(self.values)
        if self.t.shape != self.values.shape[:1]:
            raise ValueError(
                f"signal {self.name!r}: {self.t.shape[0]} times but {self.values.shape[0]} values"
            )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        """``<Signal EEC1.EngineSpeed [rpm]: 2500 samples, 100 Hz, 0.000–24.990 s>``."""
        n = len(self)
        unit = f" [{self.unit}]" if self.unit else ""
        if n == 0:
            return f"<Signal {self.name}{unit}: 0 samples>"
        rate = self.sample_rate
        rate_text = f", {rate:.4g} Hz" if np.isfinite(rate) else ""
        return (f"<Signal {self.name}{unit}: {n} samples{rate_text}, "
                f"{self.t[0]:.3f}–{self.t[-1]:.3f} s>")

    @property
    def sample_rate(self) -> float:
        """Median sample rate [Hz]; ``nan`` for fewer than two samples."""
        if len(self) < 2:
            return float("nan")
        dt = np.median(np.diff(self.t))
        return float(1.0 / dt) if dt > 0 else float("nan")

    @property
    def labels(self) -> np.ndarray | None:
        """The choice labels of each sample, or ``None`` when the signal has no choices."""
        if not self.choices:
            return None
        return np.array([self.choices.get(int(v), str(v)) for v in self.values], dtype=object)

    def to_si(self, quantity: str | None = None) -> Signal:
        """This signal converted to SI, renamed to ``quantity`` when given.

        A unit string that is no unit (``flag``, ``-``, a value table) keeps the values and the
        text; with ``quantity`` the unit must give the quantity's dimension
        (:class:`InputError` otherwise).
        """
        if quantity is not None:
            values, unit = quantity_values(self.values, self.unit, quantity, what=self.name)
        else:
            values, unit = to_si(self.values, self.unit, self.name)
        return replace(self, name=quantity or self.name, values=values, unit=unit)

    def interp(self, t: np.ndarray) -> np.ndarray:
        """Values linearly interpolated at times ``t`` [s]; ``nan`` outside the signal's span."""
        if len(self) == 0:
            return np.full(np.shape(t), np.nan)
        return np.interp(t, self.t, self.values.astype(np.float64), left=np.nan, right=np.nan)


@dataclass
class RecordingMetadata:
    """Facts about where a recording came from.

    Attributes
    ----------
    source_file
        Path of the log (or ``None`` for a simulation).
    sha256
        SHA-256 of the source file's bytes.
    start_time
        Absolute time of the first frame [s since the POSIX epoch]; 0 for simulations.
    counts
        Frame counts: ``frames_read``, ``frames_decoded``, ``unknown_id``, ``error_frames``,
        ``truncated`` and any reader-specific ones (every name is listed in
        ``docs/architecture.md``, section "Frames … and what a reader counts").
    extra
        Anything else a producer wants to keep (DBC path and sha256, scenario, seed …).
    """

    source_file: str | None = None
    sha256: str | None = None
    start_time: float = 0.0
    counts: dict[str, int] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)


class Recording:
    """Named signals with metadata and provenance.

    Parameters
    ----------
    signals
        The signals; names must be unique.
    metadata
        Source, start time and counts.
    provenance
        Steps already applied, oldest first.
    channel_map
        Which signal is which canonical quantity (see :mod:`dctval.core.channels`).
    """

    def __init__(
        self,
        signals: Iterable[Signal] = (),
        metadata: RecordingMetadata | None = None,
        provenance: list[str] | None = None,
        channel_map: ChannelMap | None = None,
    ) -> None:
        self._signals: dict[str, Signal] = {}
        self.metadata = metadata if metadata is not None else RecordingMetadata()
        self.provenance: list[str] = list(provenance or [])
        self.channel_map = channel_map if channel_map is not None else ChannelMap()
        for signal in signals:
            self.add(signal)

    # -- access ---------------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        """Names of all signals, in insertion order."""
        return list(self._signals)

    def __len__(self) -> int:
        return len(self._signals)

    def __iter__(self) -> Iterator[Signal]:
        return iter(self._signals.values())

    def __contains__(self, name: object) -> bool:
        try:
            self._resolve(str(name))
        except KeyError:
            return False
        return True

    def _resolve(self, name: str) -> str:
        if name in self._signals:
            return name
        matches = [full for full in self._signals if full.rsplit(".", 1)[-1] == name]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            raise KeyError(f"signal name {name!r} is ambiguous: {', '.join(matches)}")
        raise KeyError(f"no signal {name!r}")

    def __getitem__(self, name: str) -> Signal:
        """The signal ``"Message.Signal"``, or ``"Signal"`` when that name is unique."""
        return self._signals[self._resolve(name)]

    def add(self, signal: Signal) -> None:
        """Add a signal; its name must not exist yet."""
        if signal.name in self._signals:
            raise ValueError(f"signal {signal.name!r} already in the recording")
        self._signals[signal.name] = signal

    def log(self, step: str) -> None:
        """Append one step to the provenance list."""
        self.provenance.append(step)

    # -- quantities -----------------------------------------------------------------------
    def quantity_source(self, quantity: str) -> str | None:
        """Name of the signal that provides ``quantity``, or ``None``.

        A map entry with a ``channel`` picks the signal decoded from that channel (named as the
        log names it, see :func:`dctval.core.channels.parse_bus`).
        """
        if quantity not in QUANTITIES and quantity in self._signals:
            return quantity
        entry = self.channel_map.entries.get(quantity)
        if entry is not None:
            if entry.channel is not None:
                return self._on_channel(quantity, entry.signal, entry.channel)
            try:
                return self._resolve(entry.signal)
            except KeyError:
                return None
        return quantity if quantity in self._signals else None

    def _on_channel(self, quantity: str, signal: str, channel: str) -> str | None:
        fmt = self.metadata.extra.get("format")
        number = parse_bus(channel, fmt, what=f"channel of {quantity}",
                           path=self.channel_map.source,
                           position=self.channel_map.where(quantity)[1])
        for name, sig in self._signals.items():
            base = name.split("@", 1)[0]
            if (base == signal or base.rsplit(".", 1)[-1] == signal) and (
                    sig.source is not None and sig.source.channel == number):
                return name
        return None

    def has_quantity(self, quantity: str) -> bool:
        """Whether :meth:`quantity` can provide ``quantity``."""
        return self.quantity_source(quantity) is not None

    def quantity(self, quantity: str) -> Signal:
        """The canonical ``quantity`` as an SI signal named after the quantity.

        Looks the quantity up in the channel map first, then as a signal of that name (as in
        simulated recordings).
        """
        name = self.quantity_source(quantity)
        if name is None:
            mapped = self.channel_map.channels.get(quantity)
            entry = self.channel_map.entries.get(quantity)
            if mapped and entry is not None and entry.channel is not None:
                mapped = f"{mapped} on channel {entry.channel}"
            why = (f"mapped to {mapped!r}, which is not in the recording" if mapped
                   else "not in the channel map")
            raise DctvalError(f"quantity {quantity!r} is {why}")
        signal = self._signals[name]
        if quantity in QUANTITIES:
            values, unit = quantity_values(
                signal.values, signal.unit, quantity, self.channel_map.entries.get(quantity),
                what=name, where=self.channel_map.where(quantity))
            return replace(signal, name=quantity, values=values, unit=unit)
        return signal.to_si()

    # -- export ---------------------------------------------------------------------------
    def to_dataframe(self, rate: float | None = None, names: list[str] | None = None,
                     si: bool = False) -> pd.DataFrame:
        """Signals as a pandas DataFrame indexed by time [s].

        Parameters
        ----------
        rate
            Resample every signal onto one uniform time base of this rate [Hz] by linear
            interpolation over the span all signals share. ``None`` keeps each sample time
            (an outer join; ``NaN`` where a signal has no sample).
        names
            Signals to include; all by default.
        si
            Convert each signal to SI first.
        """
        import pandas as pd

        chosen = [self[n] for n in (names or self.names)]
        if si:
            chosen = [s.to_si() for s in chosen]
        if rate is not None:
            if rate <= 0:
                raise ValueError("rate must be positive")
            nonempty = [s for s in chosen if len(s)]
            if not nonempty:
                return pd.DataFrame(index=pd.Index([], name="time [s]"))
            t0 = max(s.t[0] for s in nonempty)
            t1 = min(s.t[-1] for s in nonempty)
            n = max(int(np.floor((t1 - t0) * rate + 1e-9)) + 1, 0)
            t = t0 + np.arange(n) / rate
            data = {s.name: s.interp(t) for s in chosen}
            return pd.DataFrame(data, index=pd.Index(t, name="time [s]"))
        series = []
        for s in chosen:
            t, idx = np.unique(s.t, return_index=True)
            series.append(pd.Series(s.values[idx], index=t, name=s.name))
        frame = pd.concat(series, axis=1).sort_index() if series else pd.DataFrame()
        frame.index.name = "time [s]"
        return frame

    def _columns(self, si: bool) -> dict[str, str]:
        return {s.name: f"{s.name} [{(s.to_si().unit if si else s.unit) or '1'}]" for s in self}

    def to_csv(self, path: str | PathLike[str], rate: float | None = None, si: bool = True) -> None:
        """Write a CSV with a ``time [s]`` column and one ``name [unit]`` column per signal.

        Floats are written so that they read back to the same float64 (absolute epoch times
        included); :func:`dctval.io.writers.write_recording` writes relative times instead.
        """
        frame = self.to_dataframe(rate=rate, si=si).rename(columns=self._columns(si))
        with atomic_path(path) as tmp:
            frame.to_csv(tmp)

    def to_parquet(self, path: str | PathLike[str], rate: float | None = None,
                   si: bool = True) -> None:
        """Write a Parquet file (needs the ``parquet`` extra: pyarrow)."""
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise DctvalError(
                "Parquet export needs pyarrow: pip install 'dctval[parquet]'"
            ) from None
        if rate is None and self._write_shared_time_base_parquet(path, si):
            return
        frame = self.to_dataframe(rate=rate, si=si).rename(columns=self._columns(si))
        with atomic_path(path) as tmp:
            frame.reset_index().to_parquet(tmp, index=False)

    def _write_shared_time_base_parquet(self, path: str | PathLike[str], si: bool) -> bool:
        """The Parquet export of a recording whose signals share one increasing time base (a
        simulation, a resampled log) straight through pyarrow: the same table as the pandas
        path (``time [s]`` then one ``name [unit]`` column per signal, no index), without
        importing pandas (0.5 s of a ``dctval simulate -o run.parquet``). Returns False, and
        writes nothing, when the time bases differ, a column is not float64 (SI values
        always are) or holds a NaN."""
        chosen = [s.to_si() if si else s for s in self]
        if not chosen:
            return False
        t = chosen[0].t
        if len(t) > 1 and not bool(np.all(np.diff(t) > 0)):
            return False
        if any(s.t is not t and not np.array_equal(s.t, t) for s in chosen[1:]):
            return False
        import pyarrow as pa
        import pyarrow.parquet as pq

        from dctval.core.arrow import float64_array

        names = ["time [s]", *(f"{s.name} [{s.unit or '1'}]" for s in chosen)]
        if len(set(names)) != len(names):
            return False
        columns = [np.asarray(t, dtype=np.float64), *(np.asarray(s.values) for s in chosen)]
        if any(c.dtype != np.float64 or bool(np.isnan(c).any()) for c in columns):
            return False            # NaN: the pandas path writes it as null
        # from the buffers: pa.array() would import pandas to check for pandas objects
        table = pa.Table.from_arrays([float64_array(c) for c in columns], names=names)
        with atomic_path(path) as tmp:
            pq.write_table(table, tmp)
        return True

    def to_mf4(self, path: str | PathLike[str], si: bool = True) -> None:
        """Write an MDF 4 file, one channel group per time base (needs asammdf)."""
        try:
            from asammdf import MDF
            from asammdf import Signal as MdfSignal
        except ImportError:
            raise DctvalError("MF4 export needs asammdf: pip install 'dctval[mf4]'") from None
        mdf = MDF(version="4.10")
        groups: dict[bytes, list[Any]] = {}
        for s in self:
            s2 = s.to_si() if si else s
            key = s2.t.tobytes()
            groups.setdefault(key, []).append(
                MdfSignal(samples=np.asarray(s2.values, dtype=np.float64), timestamps=s2.t,
                          name=s2.name, unit=s2.unit)
            )
        for sigs in groups.values():
            mdf.append(sigs)
        with atomic_path(path) as tmp:
            mdf.save(tmp, overwrite=True)
        mdf.close()

    def __repr__(self) -> str:
        """``<Recording run1.blf: 14 signals, 0.000–24.990 s, 120345 frames>``."""
        src = Path(self.metadata.source_file).name if self.metadata.source_file else (
            "simulation")
        spans = [(float(s.t[0]), float(s.t[-1])) for s in self if len(s)]
        span = (f", {min(a for a, _ in spans):.3f}–{max(b for _, b in spans):.3f} s"
                if spans else "")
        frames = self.metadata.counts.get("frames_read")
        tail = f", {frames} frames" if frames else ""
        return f"<Recording {src}: {len(self)} signals{span}{tail}>"
