"""RK4's stability limit on the coupled model, checked before a run (loud failure, issue 13).

Classical RK4 multiplies a mode e^{λt} per step by the polynomial

.. math:: R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, \\qquad z = λh,

and is stable for the mode while |R(λh)| ≤ 1. Along the imaginary axis (an undamped
oscillation) that holds up to |z| = 2√2 ≈ 2.83, on the negative real axis up to 2.785. The
step limit of a mode is therefore h_max = r(arg λ) / |λ| with r the radius of the stability
boundary in the direction of λ (:func:`stability_radius`).

The eigenvalues λ come from the Jacobian of the right-hand side at the run's initial state
(:func:`~dctval.model.linear.jacobian`), in both clutch states (slipping, and clutch 1 locked
with the brakes released), because a locked clutch changes the stiff modes. Only modes faster
than :data:`MIN_RATE` count: the near-zero eigenvalues of the rigid-body motions (the car
rolling away, the crank's free rotation, the engine controller's integrator) carry rounding
noise with a tiny positive or negative real part that would otherwise collapse the limit to 0
(a mode with Re λ > 0 is unstable in the physics, not in the integrator).

The time-varying mesh stiffness is frozen at the initial gear angles; over a mesh cycle it
swings up to :data:`MESH_MARGIN` × the frozen value's effect on |λ|, which is why a step is
refused when h > h_max / :data:`MESH_MARGIN`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Modes slower than this [1/s] (|λ|) are rigid-body or controller modes, not stiffness limits.
MIN_RATE = 2.0 * math.pi * 20.0
#: Safety factor on the stiffest mode's |λ| for the mesh stiffness' swing over a tooth cycle
#: (single/double tooth contact: k between ≈ 0.6 and 1.25 of the mean, √1.25 ≈ 1.12) [1].
MESH_MARGIN = 1.15


def rk4_amplification(z: complex | np.ndarray) -> complex | np.ndarray:
    """RK4's amplification factor R(z) per step for the test equation y' = λy, z = λh [1]."""
    return 1.0 + z + z * z / 2.0 + z**3 / 6.0 + z**4 / 24.0


def stability_radius(angle: float) -> float:
    """Radius r of RK4's stability boundary in the direction ``angle`` [rad] of the z plane.

    The first r > 0 with |R(r e^{i angle})| > 1, found by a scan and bisection; angle = π/2
    gives 2√2, angle = π gives 2.785. Directions into the right half plane (|angle| < π/2)
    give 0 (unstable at any step).
    """
    if math.cos(angle) > 1e-12:
        return 0.0
    d = complex(math.cos(angle), math.sin(angle))
    grid = np.linspace(1e-3, 4.0, 4000)
    outside = np.abs(rk4_amplification(grid * d)) > 1.0 + 1e-12
    if not outside.any():
        return float(grid[-1])
    k = int(np.argmax(outside))
    lo, hi = (grid[k - 1] if k else 0.0), grid[k]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if abs(rk4_amplification(mid * d)) > 1.0 + 1e-12:
            hi = mid
        else:
            lo = mid
    return float(lo)


@dataclass(frozen=True)
class StabilityLimit:
    """RK4's step limit on the model and the mode that sets it.

    Attributes
    ----------
    step_limit
        Largest stable step [s] (with :data:`MESH_MARGIN`).
    frequency
        Natural frequency |λ|/2π of the stiffest mode [Hz].
    damping
        Its damping ratio −Re λ/|λ| [1].
    dof
        Its dominant degree of freedom (largest share of the kinetic energy).
    state
        Which linearisation it came from (``"clutch slipping"`` / ``"clutch 1 locked"``).
    """

    step_limit: float
    frequency: float
    damping: float
    dof: str
    state: str

    def describe(self) -> str:
        """One phrase naming the mode and the limit."""
        return (f"the stiffest mode, {self.frequency:.0f} Hz ({self.dof}, damping ratio "
                f"{self.damping:.3f}, {self.state}), limits RK4 to steps ≤ "
                f"{self.step_limit:.3g} s")


def step_limit(lam: np.ndarray) -> tuple[float, int]:
    """Largest stable RK4 step [s] over the eigenvalues ``lam`` [1/s] faster than MIN_RATE.

    Returns ``(h_max, index of the limiting eigenvalue)``; ``(inf, -1)`` when none counts.
    """
    lam = np.asarray(lam, dtype=complex)
    best, which = math.inf, -1
    # the boundary's radius lies within 2.5…2.83 for lightly damped and real modes alike, so
    # only the fastest modes can set the limit
    fastest = np.max(np.abs(lam), initial=0.0)
    for k, value in enumerate(lam):
        rate = abs(value)
        if rate < MIN_RATE or value.real > 0.0 or rate < 0.5 * fastest:
            continue
        h = stability_radius(math.atan2(value.imag, value.real)) / rate
        if h < best:
            best, which = h, k
    return best, which


def stability_limit(data, y0: np.ndarray, mode: np.ndarray, ms: np.ndarray) -> StabilityLimit:
    """RK4's step limit at the initial state ``y0`` of a run (both clutch states).

    ``data`` is the packed :class:`~dctval.model.packing.ModelData`; ``mode``/``ms`` the run's
    initial mode flags (not modified).
    """
    from dctval.model.layout import LINEARISED, M_LOCK_B, M_LOCK_C1, MS_TLOCK
    from dctval.model.linear import dominant_dof, jacobian

    best = None
    for state in ("clutch slipping", "clutch 1 locked"):
        m = mode.copy()
        s = ms.copy()
        if state == "clutch 1 locked":
            m[M_LOCK_C1] = 1
            m[M_LOCK_B:M_LOCK_B + 4] = 0
            s[MS_TLOCK] = 0.0
        # the declared linearisation values: the lash closed (the stiffer state) and the DMF
        # friction sliding
        pj = data.p.copy()
        for slot, value in LINEARISED:
            pj[slot] = value
        a, index = jacobian(data, y0, m, s, pj, 0.0)
        lam, vec = np.linalg.eig(a)
        h, k = step_limit(lam)
        if k >= 0 and (best is None or h < best[0]):
            best = (h, lam[k], dominant_dof(vec[:, k], data), state)
    if best is None:
        return StabilityLimit(math.inf, 0.0, 0.0, "none", "")
    h, value, dof, state = best
    rate = abs(value)
    return StabilityLimit(h / MESH_MARGIN, rate / (2.0 * math.pi), -value.real / rate, dof,
                          state)
