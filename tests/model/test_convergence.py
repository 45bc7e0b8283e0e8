"""Step-size convergence: the default RK4 step against a 10× finer one."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.model.layout import C1, C2, F2, OM
from dctval.model.params_toml import load_params
from dctval.model.simulate import simulate_states


@pytest.mark.slow
def test_default_step_within_1e3_of_ten_times_finer():
    step = load_params().numerics.step
    coarse = simulate_states("road-B", duration=2.5, step=step)
    fine = simulate_states("road-B", duration=2.5, step=step / 10)
    assert coarse[4] is not None and fine[4] is not None
    assert abs(coarse[4] - fine[4]) < step               # lock-up located within a step
    for k in (F2, C1, C2):                               # clutch master and slave speeds
        a = coarse[1][:, OM + k]
        b = fine[1][:, OM + k]
        assert np.max(np.abs(a - b)) <= 1e-3 * np.max(np.abs(b)), k
