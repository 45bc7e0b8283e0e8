"""The compiled RK4 integrator against an independent reference: scipy's DOP853 on the same
right-hand side, at a tolerance far below the RK4 error (issue 9: a test that compares the
code with something other than itself)."""

from __future__ import annotations

import dataclasses

import numpy as np

from dctval.model.assembly import pack
from dctval.model.integrate import solve_ivp_run
from dctval.model.layout import C1, F2, OM, P_E_IDLE
from dctval.model.params_toml import load_params
from dctval.model.simulate import initial_mode, resolve, simulate_states, static_equilibrium

#: Up to the tip-in: idle, the pedal onset at 0.3 s and the first 0.15 s of slipping launch.
SPAN = 0.45


def _smooth_params():
    """The preset without its non-smooth elements (driveline backlash, DMF friction, mount
    end stops): a kink in the right-hand side caps any integrator's order, so the order and
    accuracy of RK4 are measured on the smooth model; the kinks have their own tests."""
    p = load_params()
    return dataclasses.replace(
        p, driveline=dataclasses.replace(p.driveline, backlash=0.0),
        dmf=dataclasses.replace(p.dmf, hysteresis_torque=0.0),
        mounts=dataclasses.replace(p.mounts, end_stop_stiffness=0.0))


def _dop853(span: float) -> tuple[np.ndarray, np.ndarray]:
    params = _smooth_params()
    sc = resolve("flat", None)
    road = sc.road(length=100.0)
    data = pack(params, sc.surface_params, road)
    mode, ms = initial_mode(data)
    y0 = static_equilibrium(data, road, data.p[P_E_IDLE], mode, ms)
    t, y, _ = solve_ivp_run(data, y0, mode, ms, span, method="DOP853", rtol=1e-11,
                            atol=1e-12)
    return t, y


def _speeds(y: np.ndarray) -> np.ndarray:
    return y[:, [OM + F2, OM + C1]]


def _speed_error(y: np.ndarray, y_ref: np.ndarray) -> float:
    n = min(len(y), len(y_ref))
    return float(np.max(np.abs(_speeds(y[:n]) - _speeds(y_ref[:n]))))


def test_rk4_matches_dop853_through_the_tip_in():
    t_ref, y_ref = _dop853(SPAN)
    t, y, _, _, _ = simulate_states("flat", _smooth_params(), duration=SPAN)
    n = min(len(t), len(t_ref))
    np.testing.assert_allclose(t[:n], t_ref[:n], atol=1e-12)
    # measured 1.1e-6 rad/s on speeds of ~90 rad/s at the default step (1.25e-4 s); a wrong
    # RK4 stage (its 4th at t + h/2) gives ~1e-3
    assert _speed_error(y, y_ref) / np.max(np.abs(_speeds(y_ref[:n]))) < 1e-6


def test_rk4_error_falls_with_the_fourth_power_of_the_step():
    """At idle (smooth: no lock-up or brake-release events) halving the step divides the
    error by 2⁴ = 16 (measured 14.1 between 1e-4 and 2e-4 s, both inside RK4's stability
    limit); with the tip-in's mode switches in the span the order drops, as event location
    by step bisection allows."""
    span = 0.25
    _, y_ref = _dop853(span)
    params = _smooth_params()
    errors = [_speed_error(simulate_states("flat", params, duration=span, step=h)[1], y_ref)
              for h in (1e-4, 2e-4)]
    assert 10.0 < errors[1] / errors[0] < 24.0, errors
