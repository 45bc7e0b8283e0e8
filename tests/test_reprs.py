"""Short reprs of the central objects: name, unit, samples, rate and span, never arrays."""

from __future__ import annotations

import numpy as np

from dctval.core.recording import Recording, RecordingMetadata, Signal


def test_signal_repr_is_one_short_line():
    t = 100.0 + np.arange(250_000) / 1000.0
    sig = Signal("EEC1.EngineSpeed", t, np.full(t.size, 800.0), "rpm")
    text = repr(sig)
    assert text == "<Signal EEC1.EngineSpeed [rpm]: 250000 samples, 1000 Hz, 100.000–349.999 s>"
    assert repr(Signal("x", [], [], "")) == "<Signal x: 0 samples>"


def test_recording_repr_names_source_span_and_frames():
    a = Signal("a", [1.0, 2.0], [0, 0], "1")
    b = Signal("b", [0.5, 3.0], [0, 0], "1")
    rec = Recording([a, b], RecordingMetadata(source_file="/logs/dayA/run1.blf",
                                              counts={"frames_read": 1234}))
    assert repr(rec) == "<Recording run1.blf: 2 signals, 0.500–3.000 s, 1234 frames>"
    assert repr(Recording()) == "<Recording simulation: 0 signals>"
