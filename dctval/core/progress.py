"""Progress bars on a terminal, silence everywhere else.

A progress bar is drawn on standard error only when it is a TTY, so CI logs and pipes stay
clean. No global state: each :class:`Progress` is its own object.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """A minimal progress bar for long work (big logs, batches, simulations).

    Parameters
    ----------
    total
        The amount of work when done (frames, bytes, logs, simulated seconds …).
    label
        A short word shown before the bar.
    stream
        Where to draw; defaults to ``sys.stderr``.
    enabled
        Force on or off; by default on only when ``stream`` is a TTY.
    """

    def __init__(
        self,
        total: float,
        label: str = "",
        stream: TextIO | None = None,
        enabled: bool | None = None,
    ) -> None:
        self.total = float(total) if total else 0.0
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.done = 0.0
        self._t0 = time.monotonic()
        self._last_draw = 0.0
        self._drawn: float | None = None  # work done at the last draw

    def update(self, amount: float = 1.0) -> None:
        """Add ``amount`` to the work done and redraw at most 10 times a second."""
        self.done += amount
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last_draw >= 0.1 or self.done >= self.total:
            self._last_draw = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        frac = min(self.done / self.total, 1.0) if self.total > 0 else 0.0
        width = 30
        filled = int(round(frac * width))
        elapsed = now - self._t0
        bar = "#" * filled + "-" * (width - filled)
        self._drawn = self.done
        self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}% {elapsed:6.1f}s")
        self.stream.flush()

    def close(self) -> None:
        """Finish the line on a terminal."""
        if self.enabled:
            if self._drawn != self.done:  # the last state is not on screen yet
                self._draw(time.monotonic())
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
