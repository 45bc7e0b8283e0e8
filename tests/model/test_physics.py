"""Physics of the coupled model: energy balance, static equilibrium on a slope, modes, trends.

Starting time is computed here from the model's own signals: pedal onset → the first time
|engine_speed − clutch1_speed| < 1 rad/s holds for ≥ 0.1 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from dctval.model.energy import energy_balance
from dctval.model.layout import A_LOAD, A_TB, A_TRAC, WZ, Q
from dctval.model.modal import modal_analysis
from dctval.model.params_toml import load_params
from dctval.model.resistance import GRAVITY
from dctval.model.road import make_road
from dctval.model.simulate import simulate, simulate_states

DURATION = 2.6


def starting_time(rec) -> float:
    t = rec["engine_speed"].t
    slip = np.abs(rec["engine_speed"].values - rec["clutch1_speed"].values)
    onset = rec.metadata.extra["launch_delay"]
    ok = slip < 1.0
    hold = 100
    for i in np.nonzero((t >= onset) & ok)[0]:
        if i + hold <= len(t) and ok[i:i + hold].all():
            return float(t[i] - onset)
    return float("nan")


def jerk_after_lockup(rec, window: float = 0.5) -> float:
    """Max |jerk_z| [m/s³] within ``window`` after lock-up (the paper's "upon completion")."""
    t = rec["jerk_z"].t
    t_lock = rec.metadata.extra["launch_delay"] + starting_time(rec)
    sel = (t >= t_lock) & (t <= t_lock + window)
    return float(np.abs(rec["jerk_z"].values[sel]).max())


@pytest.fixture(scope="module")
def runs():
    names = ["flat", "road-B", "road-C", "slope-3", "slope-8", "slope-15", "gravel", "snow"]
    return {n: simulate(n, duration=DURATION) for n in names}


def test_energy_balance_closes_within_one_percent():
    t, y, aux, data, lock = simulate_states("road-B", duration=2.5)
    assert lock is not None
    eb = energy_balance(y, data)
    engine = eb["engine"][-1]
    assert engine > 1e4                         # a real launch: tens of kJ
    assert np.max(np.abs(eb["residual"])) < 0.01 * engine
    # the slip work and the kinetic energy are the big terms, as they should be
    assert eb["kinetic"][-1] > 0.4 * engine


def test_static_equilibrium_on_a_slope():
    p = load_params()
    grade = 0.12
    road = make_road("I", 60.0, grade=grade, ramp_start=-9.0, ramp_transition=0.0)
    t, y, aux, data, _ = simulate_states("flat", p, duration=0.1, road=road)
    alpha = np.arctan(grade)
    m = p.total_mass
    g = GRAVITY
    # nothing moves while the brakes hold
    assert np.abs(y[:, Q + WZ] - y[0, Q + WZ]).max() < 1e-4
    # wheel loads: the weight distribution with the grade's load transfer (composite CG)
    b, mo, s = p.body, p.mounts, p.suspension
    L, a = b.wheelbase, b.cg_to_front
    z_wheel = p.tyre.radius - 0.02
    parts = [(b.mass, a, b.cg_height), (mo.mass, a - mo.cg[0], b.cg_height + mo.cg[2]),
             (2 * s.unsprung_mass[0], 0.0, z_wheel), (2 * s.unsprung_mass[1], L, z_wheel)]
    x_cg = sum(mp * x for mp, x, _ in parts) / m        # behind the front axle
    h_cg = sum(mp * h for mp, _, h in parts) / m
    n_front = m * g * ((L - x_cg) * np.cos(alpha) - h_cg * np.sin(alpha)) / L
    n_rear = m * g * np.cos(alpha) - n_front
    front = aux[0, A_LOAD] + aux[0, A_LOAD + 1]
    rear = aux[0, A_LOAD + 2] + aux[0, A_LOAD + 3]
    assert front + rear == pytest.approx(m * g * np.cos(alpha), rel=2e-3)
    assert front == pytest.approx(n_front, rel=0.01)
    assert rear == pytest.approx(n_rear, rel=0.015)
    # holding torque: the brakes hold m g sin α at the loaded radius; each tyre carries the
    # grade force in proportion to its load, at its loaded radius
    loads = aux[0, A_LOAD:A_LOAD + 4]
    radii = (y[0, Q + WZ:Q + WZ + 4] + data.reference[:, 1]
             - road.height(data.reference[:, 0])) * np.cos(alpha)
    r_loaded = np.sum(loads * radii) / np.sum(loads)
    np.testing.assert_allclose(aux[0, A_TRAC:A_TRAC + 4] / loads,
                               np.sin(alpha) * m * g / loads.sum(), rtol=0.02)
    holding = -aux[0, A_TB:A_TB + 4].sum()
    assert holding == pytest.approx(m * g * np.sin(alpha) * r_loaded, rel=0.01)


def test_powertrain_mount_mode_between_8_and_14_hz():
    modes = modal_analysis()
    mount = [(f, z, dof) for f, z, dof in modes if 8.0 <= f <= 14.0 and
             dof.startswith("powertrain")]
    assert mount, modes
    assert all(0.0 < z < 0.3 for _, z, _ in mount)
    # the driveline's shuffle mode sits below, in the 2–8 Hz band
    assert any(2.0 <= f <= 8.0 and dof in ("crank", "clutch_master") for f, _, dof in modes)


def test_rougher_road_more_vertical_jerk(runs):
    jz = {n: jerk_after_lockup(runs[n]) for n in ("flat", "road-B", "road-C")}
    assert jz["road-C"] > jz["road-B"] > jz["flat"], jz
    # roughness barely changes the starting time (paper, conclusion 1)
    ts = [starting_time(runs[n]) for n in ("flat", "road-B", "road-C")]
    assert max(ts) - min(ts) < 0.05


def test_steeper_slope_longer_start_more_slip_work(runs):
    names = ["flat", "slope-3", "slope-8", "slope-15"]
    ts = [starting_time(runs[n]) for n in names]
    work = [runs[n]["slip_work"].values[-1] for n in names]
    assert np.all(np.diff(ts) > 0), ts
    assert np.all(np.diff(work) > 0), work


def test_lower_adhesion_shorter_start_less_slip_work(runs):
    names = ["flat", "gravel", "snow"]          # dry asphalt μ 0.85 > gravel > compacted snow
    ts = [starting_time(runs[n]) for n in names]
    work = [runs[n]["slip_work"].values[-1] for n in names]
    assert np.all(np.diff(ts) < 0), ts
    assert np.all(np.diff(work) < 0), work
    # and less vertical jerk upon completion of starting (paper: 2.16 / 0.35 / 0.21 m/s³)
    jz = [jerk_after_lockup(runs[n]) for n in names]
    assert np.all(np.diff(jz) < 0), jz


def test_front_wheels_reach_the_ramp_at_0_9_s(runs):
    """The paper's ramp is hit by the front wheels at 0.9 s, the rear wheels later."""
    rec = runs["slope-8"]
    ramp_start = rec.metadata.extra["scenario"]["ramp_start"]
    x = rec["vehicle_position"].values
    t = rec["vehicle_position"].t
    t_front = float(np.interp(ramp_start, x, t))
    assert t_front == pytest.approx(0.9, abs=0.03)
    # the road under the front wheels starts to rise there, under the rear ones a wheelbase on
    h_f = rec["road_height_f"].values
    h_r = rec["road_height_r"].values
    rise_f = t[np.argmax(h_f - h_f[0] > 1e-4)]
    rise_r = t[np.argmax(h_r - h_r[0] > 1e-4)]
    assert t_front < rise_f < t_front + 0.1
    wheelbase = load_params().body.wheelbase
    t_rear = float(np.interp(ramp_start + wheelbase, x, t))
    assert t_rear < rise_r < t_rear + 0.1 and t_rear > t_front + 1.0


@pytest.mark.slow
def test_rougher_road_slightly_more_slip_work():
    """Road → tyre load → traction → clutch: a weak, second-order increase of slip work.

    A road profile h and its mirror −h put opposite local slopes under the car (a first-order
    change of ±several % in slip work, random in sign with the seed); their mean isolates
    what roughness itself does: it dissipates energy in the tyres and suspension, so the car
    is slower and the clutch slips longer — a little, growing with the class.
    """
    from dataclasses import replace

    from dctval.model.layout import E_CLUTCH1
    from dctval.model.scenarios import resolve_scenario

    flat = simulate_states("flat", duration=2.2)[1][-1, E_CLUTCH1]
    excess = []
    for name in ("road-C", "road-D"):
        sc = resolve_scenario(name, seed=2)
        road = sc.road(length=100.0)
        pair = [simulate_states(sc, duration=2.2, road=r)[1][-1, E_CLUTCH1]
                for r in (road, replace(road, z=-road.z))]
        excess.append(0.5 * sum(pair) - flat)
    assert 0.0 < excess[0] < excess[1] < 0.02 * flat, excess
