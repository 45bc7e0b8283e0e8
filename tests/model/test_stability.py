"""Loud failure: RK4's stability limit is checked before a run; a diverging run stops.

Analytic references: RK4's amplification R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 has
|R(iy)|² = 1 − y⁶/72 + y⁸/576, so the imaginary-axis limit is y = 2√2; on the negative real
axis R(−x) = −1 at x = 2.7853 (Hairer & Wanner, Solving ODEs II, Fig. IV.2.1).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from dctval.core.errors import DctvalError, InputError
from dctval.model.params_toml import load_params
from dctval.model.simulate import _integrate, resolve, simulate
from dctval.model.stability import rk4_amplification, stability_radius, step_limit

COARSE = "[numerics]\nstep = 5e-4\n"


def test_stability_radius_on_the_axes():
    assert stability_radius(math.pi / 2) == pytest.approx(2.0 * math.sqrt(2.0), rel=1e-6)
    x = stability_radius(math.pi)
    assert x == pytest.approx(2.7853, abs=1e-4)
    assert abs(rk4_amplification(-x)) == pytest.approx(1.0, abs=1e-6)
    # right half plane: unstable at any step
    assert stability_radius(0.3) == 0.0


def test_step_limit_of_an_oscillator_ignores_rigid_body_noise():
    omega = 2.0 * math.pi * 1000.0
    zeta = 0.05
    lam = omega * (-zeta + 1j * math.sqrt(1.0 - zeta**2))
    # near-zero eigenvalues of free rigid-body motions, one with a rounding-noise positive part
    noise = [1e-9 + 0j, -3e-7 + 0j, 2e-6 + 1e-5j]
    h, k = step_limit(np.array(noise + [lam, lam.conjugate()]))
    assert k in (3, 4)
    expected = stability_radius(math.atan2(lam.imag, lam.real)) / omega
    assert h == pytest.approx(expected, rel=1e-9)
    # lightly damped: a little beyond the undamped 2√2/ω
    assert 2.0 * math.sqrt(2.0) / omega < h < 3.0 / omega
    assert step_limit(np.array(noise))[0] == math.inf


def test_coarse_step_from_the_preset_is_refused_before_the_run(tmp_path):
    toml = tmp_path / "coarse.toml"
    toml.write_text(COARSE)
    params = load_params(toml)
    with pytest.raises(InputError) as exc:
        simulate("flat", params, duration=1.0)
    msg = str(exc.value)
    assert str(toml) in msg and "numerics.step" in msg
    assert "0.0005 s is beyond RK4's stability limit" in msg
    assert " Hz (" in msg             # names the stiffest mode and its frequency


def test_default_step_is_inside_the_limit_and_twice_it_is_not():
    from dctval.model.assembly import pack
    from dctval.model.simulate import initial_mode, static_equilibrium
    from dctval.model.stability import stability_limit

    params = load_params()
    sc = resolve("flat", None)
    road = sc.road(length=100.0)
    data = pack(params, sc.surface_params, road, None)
    mode, ms = initial_mode(data)
    y0 = static_equilibrium(data, road, 83.78, mode, ms)
    limit = stability_limit(data, y0, mode, ms)
    # the stiffest modes are the gear meshes at 1–2 kHz (modal analysis, FIELD_NOTES ~3 kHz)
    assert 800.0 < limit.frequency < 4000.0
    assert params.numerics.step < limit.step_limit < 4 * params.numerics.step


def test_diverging_run_stops_with_time_step_and_mode():
    params = load_params()
    with pytest.raises(DctvalError) as exc:
        _integrate(params, resolve("flat", None), duration=2.0, inputs=None, rate=1000.0,
                   step=5e-4, road=None, progress=False, check_stability=False)
    msg = str(exc.value)
    assert "diverged at t = " in msg and "step 0.0005 s" in msg and "stiffest mode" in msg
    t_fail = float(msg.split("t = ")[1].split(" s")[0])
    assert 0.0 < t_fail < 2.0


def test_cli_coarse_step_exits_2_without_nan(tmp_path):
    toml = tmp_path / "coarse.toml"
    toml.write_text(COARSE)
    proc = subprocess.run([sys.executable, "-m", "dctval", "simulate", "--params", str(toml),
                           "--duration", "1"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2
    assert "nan" not in proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "stability limit" in lines[0]
