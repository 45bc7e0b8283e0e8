"""The 10 % ramp's entry jerks (docs/ramp_hit.md): the front hit at ~0.9 s is invisible, the
rear hit at 2.2–2.3 s is a clear event."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.launch.jerk import lowpass_zero_phase
from dctval.model.layout import A_AZ, A_ROAD
from dctval.model.simulate import simulate_states


def _jerk_z(t, aux):
    return np.gradient(lowpass_zero_phase(aux[:, A_AZ], 1000.0, 30.0), t)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("flat", "slope-10"):
        t, y, aux, data, _ = simulate_states(name, duration=2.6)
        out[name] = (t, aux, _jerk_z(t, aux))
    return out


def test_front_ramp_entry_adds_no_vertical_jerk(runs):
    t, aux, jz = runs["slope-10"]
    t_front = t[np.argmax(aux[:, A_ROAD] > 1e-4)]
    assert 0.85 < t_front < 1.0                     # the paper's 0.9 s
    _, _, jz_flat = runs["flat"]
    w = (t > 0.85) & (t < 1.3)
    assert np.abs(jz[w]).max() < 1.1 * np.abs(jz_flat[w]).max()
    # the launch's own breakaway jerk is the larger event of that phase
    assert np.abs(jz[(t > 0.3) & (t < 0.85)]).max() > 2.0 * np.abs(jz[w]).max()


def test_rear_ramp_entry_is_a_clear_event_before_2_4_s(runs):
    t, aux, jz = runs["slope-10"]
    t_rear = t[np.argmax(aux[:, A_ROAD + 2] > 1e-4)]
    assert 2.1 < t_rear < 2.4                       # our launch is livelier than the paper's
    _, _, jz_flat = runs["flat"]
    w = (t > t_rear - 0.05) & (t < 2.6)
    assert np.abs(jz[w]).max() > 5.0 * np.abs(jz_flat[w]).max()
