"""Fitting the scale factors: bounded least squares, a parallel Jacobian, honest errors.

:func:`fit` minimises ½‖r(k)‖² over the factors ``k`` with
:func:`scipy.optimize.least_squares` (``method="trf"``, bounded). The Jacobian is a forward
difference with a step of :data:`DIFF_STEP` of the factor, away from a bound: the fixed-step
RK4 replay, the stick–slip switching of the clutch and the 1 ms input grid make the residuals
smooth only down to about 1e-4 relative, so the default step of scipy (√ε ≈ 1.5e-8) would
differentiate that noise; 2 % is far above it and small against the ×0.5…×2 range. The n + 1
simulations of one Jacobian run together on an :class:`Evaluator` (this process, worker
processes, or a Dask cluster).

:func:`uncertainty` turns the Jacobian at the optimum into standard errors and correlations:

.. math::  C = s^2 (J^T J)^{-1}, \\quad s^2 = \\frac{\\lVert r \\rVert^2}{m - n}\\,\\tau

where τ ≥ 1 accounts for the residuals not being independent samples (a 100 Hz CAN signal on
a 500 Hz grid, model errors that last for a whole oscillation): τ = m / Σ m_eff over the
residual stretches, m_eff = N / (1 + 2 Σ ρ_k) with the autocorrelation ρ_k summed up to its
first negative value (the initial-positive-sequence estimate). Without τ the errors would be
several times too small.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dctval.core.errors import InputError

#: Relative finite-difference step of the factors [1] (see the module docstring).
DIFF_STEP = 0.02
#: Characteristic size of a factor change [1] (``x_scale`` of least_squares).
X_SCALE = 0.1
#: A 10 % change of a factor must move the normalised residuals by at least this RMS [1]
#: (0.1 % of the signals' spread) to count as seen by the data.
MIN_SENSITIVITY = 1e-3
#: |correlation| above which two factors cannot be told apart [1].
MAX_CORRELATION = 0.95
#: Standard error above which a factor counts as not identified [1] (±30 %).
MAX_STD_ERROR = 0.3

_WORKER_PROBLEM: Any = None


def _init_worker(problem: Any) -> None:
    global _WORKER_PROBLEM  # noqa: PLW0603 - one problem per worker process, set once
    _WORKER_PROBLEM = problem


def _evaluate_in_worker(factors: np.ndarray) -> np.ndarray:
    return _WORKER_PROBLEM.residuals(factors)


def _evaluate_remote(problem: Any, factors: np.ndarray) -> np.ndarray:
    return problem.residuals(factors)


class Evaluator:
    """Evaluates the residuals at several factor vectors at once.

    Parameters
    ----------
    problem
        A prepared :class:`~dctval.app.calibrate_problem.CalibrationProblem`.
    jobs
        Worker processes (1: this process; ``None``: one per core).
    scheduler
        Address of a Dask distributed scheduler (``tcp://host:8786``) instead of processes.
    """

    def __init__(self, problem: Any, *, jobs: int | None = 1, scheduler: str | None = None):
        self.problem = problem
        self.jobs = jobs if jobs is not None else (os.cpu_count() or 1)
        self.scheduler = scheduler
        self.simulations = 0
        self.sim_time = 0.0
        self._pool: ProcessPoolExecutor | None = None
        self._client: Any = None
        self._remote: Any = None

    def __enter__(self) -> Evaluator:
        if self.scheduler:
            try:
                from distributed import Client
            except ImportError:
                raise InputError(None, "--scheduler needs dask distributed: pip install "
                                 "'dctval[dask]'") from None
            self._client = Client(self.scheduler)
            self._remote = self._client.scatter(self.problem, broadcast=True)
        elif self.jobs > 1:
            self._pool = ProcessPoolExecutor(self.jobs, initializer=_init_worker,
                                             initargs=(self.problem,))
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
        if self._client is not None:
            self._client.close()

    def map(self, points: list[np.ndarray]) -> list[np.ndarray]:
        """Residual vectors at ``points``, in order."""
        tic = time.perf_counter()
        if self._client is not None:
            futures = [self._client.submit(_evaluate_remote, self._remote, p, pure=False)
                       for p in points]
            out = self._client.gather(futures)
        elif self._pool is not None and len(points) > 1:
            out = list(self._pool.map(_evaluate_in_worker, points))
        else:
            out = [self.problem.residuals(p) for p in points]
        self.sim_time += time.perf_counter() - tic
        self.simulations += len(points) * len(self.problem.cases)
        return out


@dataclass
class FitOutcome:
    """What :func:`fit` found.

    Attributes
    ----------
    factors
        Fitted factors [1].
    residuals
        Residual vector at the optimum [1].
    jacobian
        d residual / d factor at the optimum (m × n) [1].
    cost_initial, cost
        ½‖r‖² at factors 1 and at the optimum [1].
    history
        One entry per residual evaluation: ``evaluation``, ``iteration``, ``cost``,
        ``factors``.
    iterations, evaluations
        Jacobian evaluations (one per accepted step) and residual evaluations.
    status, message
        ``least_squares``'s termination status and message.
    wall_time
        Time of the fit [s].
    """

    factors: np.ndarray
    residuals: np.ndarray
    jacobian: np.ndarray
    cost_initial: float
    cost: float
    history: list[dict[str, Any]] = field(default_factory=list)
    iterations: int = 0
    evaluations: int = 0
    status: int = 0
    message: str = ""
    wall_time: float = 0.0


def fit(evaluator: Evaluator, lower: np.ndarray, upper: np.ndarray, *,
        x0: np.ndarray | None = None, max_iterations: int = 20, diff_step: float = DIFF_STEP,
        x_scale: float = X_SCALE, ftol: float = 1e-4, xtol: float = 1e-3,
        on_evaluation: Callable[[dict[str, Any]], None] | None = None) -> FitOutcome:
    """Minimise ½‖r(k)‖² within ``lower ≤ k ≤ upper``.

    Parameters
    ----------
    evaluator
        Computes the residuals (and, in parallel, the Jacobian's simulations).
    lower, upper
        Bounds of the factors [1].
    x0
        Start (default all 1, clipped into the bounds).
    max_iterations
        Budget of the fit: least_squares' ``max_nfev`` (residual evaluations at trial
        points) is set to twice this; each accepted step costs one Jacobian (n simulations
        per launch, run in parallel).
    diff_step
        Relative finite-difference step [1].
    x_scale
        Characteristic factor change [1].
    ftol, xtol
        Stop when the cost improves by less than ``ftol`` (relative) or the step is below
        ``xtol`` (relative).
    on_evaluation
        Called with each history entry (the progress display).
    """
    from scipy.optimize import least_squares

    tic = time.perf_counter()
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    x0 = np.clip(np.ones_like(lower) if x0 is None else np.asarray(x0, float), lower, upper)
    cache: dict[bytes, np.ndarray] = {}
    history: list[dict[str, Any]] = []
    state = {"iteration": 0}

    def record(x: np.ndarray, r: np.ndarray) -> None:
        entry = {"evaluation": len(history) + 1, "iteration": state["iteration"],
                 "cost": 0.5 * float(r @ r), "factors": [float(v) for v in x]}
        history.append(entry)
        if on_evaluation is not None:
            on_evaluation(entry)

    def fun(x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, float).tobytes()
        if key not in cache:
            r = evaluator.map([np.asarray(x, float)])[0]
            cache[key] = r
            record(x, r)
        return cache[key]

    def jac(x: np.ndarray, *_: Any) -> np.ndarray:
        state["iteration"] += 1
        x = np.asarray(x, float)
        h = diff_step * np.maximum(np.abs(x), 0.1)
        h = np.where(x + h > upper, -h, h)          # step away from the upper bound
        points = [x.copy() for _ in range(x.size)]
        for j in range(x.size):
            points[j][j] += h[j]
        key = x.tobytes()
        need_f = key not in cache
        results = evaluator.map(points + ([x] if need_f else []))
        if need_f:
            cache[key] = results[-1]
            record(x, results[-1])
        f0 = cache[key]
        return np.column_stack([(results[j] - f0) / h[j] for j in range(x.size)])

    r0 = fun(x0)
    res = least_squares(fun, x0, jac=jac, bounds=(lower, upper), method="trf",
                        x_scale=x_scale, ftol=ftol, xtol=xtol, gtol=1e-8,
                        max_nfev=2 * max_iterations)
    r_opt = fun(res.x)
    jac_opt = res.jac if res.jac is not None else jac(res.x)
    return FitOutcome(
        factors=np.asarray(res.x, float), residuals=r_opt, jacobian=np.asarray(jac_opt, float),
        cost_initial=0.5 * float(r0 @ r0), cost=0.5 * float(r_opt @ r_opt), history=history,
        iterations=state["iteration"], evaluations=len(history), status=int(res.status),
        message=str(res.message), wall_time=time.perf_counter() - tic)


def effective_samples(r: np.ndarray) -> float:
    """Independent samples a stretch of residuals is worth: N / (1 + 2 Σ ρ_k), ρ summed up to
    its first negative value (≥ 1, ≤ N)."""
    n = r.size
    if n < 3:
        return float(n)
    x = r - r.mean()
    var = float(x @ x)
    if var <= 0.0:
        return float(n)
    spec = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[: n // 4] / var
    tau = 1.0
    for rho in acf[1:]:
        if rho <= 0.0:
            break
        tau += 2.0 * float(rho)
    return float(min(max(n / tau, 1.0), n))


@dataclass
class Uncertainty:
    """Errors of the fitted factors.

    Attributes
    ----------
    std_errors
        Standard error of each factor [1] (``inf`` when the data cannot fix it).
    correlation
        Correlation matrix of the factors [1].
    sensitivity
        RMS change of the normalised residuals for a 10 % change of each factor [1].
    residual_variance
        s², with τ applied [1].
    correlation_time
        τ = m / Σ m_eff [1].
    dof
        m − n.
    unidentifiable
        ``{pattern: reason}`` of the factors the data cannot identify.
    """

    std_errors: np.ndarray
    correlation: np.ndarray
    sensitivity: np.ndarray
    residual_variance: float
    correlation_time: float
    dof: int
    unidentifiable: dict[str, str] = field(default_factory=dict)


def uncertainty(jacobian: np.ndarray, residuals: np.ndarray, names: list[str],
                segments: list[tuple[str, int]] | None = None) -> Uncertainty:
    """Standard errors, correlations and identifiability from the Jacobian at the optimum.

    Parameters
    ----------
    jacobian
        m × n Jacobian [1].
    residuals
        The m residuals at the optimum [1].
    names
        The n factors' names (the ``--free`` patterns).
    segments
        Lengths of the residual stretches for the correlation time (default: one stretch).
    """
    m, n = jacobian.shape
    dof = max(m - n, 1)
    segments = segments or [("all", m)]
    pos, m_eff = 0, 0.0
    for _, length in segments:
        m_eff += effective_samples(residuals[pos: pos + length])
        pos += length
    if pos < m:
        m_eff += m - pos
    tau = max(m / m_eff, 1.0) if m_eff > 0 else 1.0
    s2 = float(residuals @ residuals) / dof * tau
    sensitivity = 0.1 * np.linalg.norm(jacobian, axis=0) / math.sqrt(max(m, 1))
    _, sv, vt = np.linalg.svd(jacobian, full_matrices=False)
    keep = sv > 1e-9 * (sv.max() if sv.size and sv.max() > 0 else 1.0)
    inv = np.zeros_like(sv)
    inv[keep] = 1.0 / sv[keep] ** 2
    cov = (vt.T * inv) @ vt * s2
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    # a direction the Jacobian does not see has infinite variance
    null = vt[~keep]
    for j in range(n):
        if null.size and np.any(np.abs(null[:, j]) > 1e-6):
            std[j] = math.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    flags: dict[str, str] = {}
    top = float(sensitivity.max()) if n else 0.0
    for j, name in enumerate(names):
        reasons = []
        if sensitivity[j] < MIN_SENSITIVITY or sensitivity[j] < 1e-3 * top:
            reasons.append(f"near-zero sensitivity ({sensitivity[j]:.2g} RMS per 10 %)")
        if not std[j] < MAX_STD_ERROR:
            reasons.append(f"standard error ±{std[j]:.2g} of the factor")
        for k, other in enumerate(names):
            if k != j and abs(corr[j, k]) > MAX_CORRELATION:
                reasons.append(f"correlation {corr[j, k]:+.3f} with {other}")
        if reasons:
            flags[name] = "; ".join(reasons)
    return Uncertainty(std, corr, sensitivity, s2, tau, dof, flags)
