"""A structure-exploiting interior-point solver written for the shape MPC (11)-(13).

It works on the OCP in the form of :class:`~snaketutor.solvers.banded.BandedOCP`: the inputs
eliminated through the exact linear dynamics (11b), the configurations ``x = (q_1..q_M)`` the
only variables, the limits (11c)-(11d) linear, ``G x + h >= 0``, and the Hessian a band matrix.
Every Newton system of the interior-point method is solved by a banded Cholesky factorisation
(LAPACK ``dpbtrf``: O(M (N+2)^3) instead of the O((M (N+2))^3) of a dense solve or the
general sparse LDL^T of ipopt's MUMPS), and a failed factorisation (an indefinite Hessian away
from the optimum) is repaired by adding a multiple of the identity, as ipopt does.

The method is the primal-dual interior-point method with Mehrotra's predictor-corrector for
the barrier parameter (Nocedal and Wright 2006, Section 14.2 and Chapter 19), with separate
primal and dual step lengths and the fraction-to-the-boundary rule. It has no line search: it
is meant for warm starts from the shifted previous plan, where Newton's method converges in a
few steps. :class:`IpmBackend` (``"ipm"``, the default back-end) hands a solve it does not
finish within ``SolverOptions.ipm_max_iter`` iterations to ipopt.

With obstacles (beyond the paper) the slacks of the nonlinear rows ``c(x) >= 0`` join those of
the limits: the residuals and steps use their Jacobian ``J(x)`` in place of ``G``, and the
Newton matrix is ``H - sum z_k Hess c_k + G^T Sigma G + J^T Sigma J``, still banded (each row
couples two consecutive configurations, as a stage cost does).

The same machinery solves the Gauss-Newton QPs of the real-time iteration
(:mod:`snaketutor.solvers.rti`): the QP's Hessian is fixed and its gradient is affine, so an
iteration costs one banded factorisation and no function evaluation.

References
----------
(3), (11), (12) in the paper; Nocedal and Wright (2006), Numerical Optimization, Ch. 14 and 19;
Mehrotra (1992); Waechter and Biegler (2006) for the inertia correction.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from .banded import BandedOCP
from .base import (
    EVALUATION,
    PYTHON,
    SOLVER,
    Backend,
    LimitMultipliers,
    NLPMultipliers,
    Solution,
    SolveRequest,
    SolveStatus,
    TimingPart,
)
from .nlpsol import ColdIpopt

__all__ = ["IPMResult", "solve_ipm", "IpmBackend", "BANDED_PARTS"]


@dataclass
class IPMResult:
    """What :func:`solve_ipm` returns: the last iterate, its multipliers and how it ended."""

    x: np.ndarray
    z: np.ndarray            # multipliers of the lower limits, then of the upper limits
    iterations: int
    converged: bool
    status: str
    kkt_error: float
    cost: float = float("nan")   # the cost (11a) at x (NLP iterations only; nan for a QP)


def solve_ipm(ocp: BandedOCP, x, q0, vc, z=None, *, tol: float = 1e-8, max_iter: int = 30,
              model=None, slack_min: float = 1e-6, mu_floor: float = 1e-9,
              tau_max: float = 0.995, trace: list | None = None,
              timings: dict | None = None, tightening: float = 0.0) -> IPMResult:
    """Primal-dual interior-point iterations with Mehrotra's predictor-corrector.

    Floating-point overflow in a diverging iterate ends the iterations with the status
    ``"nan or inf in the iterates"`` (no numpy warning). The limits are written as
    ``G x + h >= 0`` with ``G = [C; -C]`` and ``h = [d - lo; hi - d]`` (lower limits first,
    then upper), slacks ``s = G x + h`` and
    multipliers ``z >= 0``. Each iteration solves the condensed Newton system
    ``(H + G^T Z S^-1 G) dx = -r_d + G^T (t/s - z - Z S^-1 r_p)`` by banded Cholesky, first for
    the affine direction (``t = 0``), then for Mehrotra's corrector.

    Parameters
    ----------
    ocp : BandedOCP
    x : ndarray
        Start (e.g. the shifted previous plan); it may violate the constraints.
    q0, vc : ndarray
        The measured configuration (11e) and the current estimate.
    z : ndarray, optional
        Multipliers of the lower then the upper limits (e.g. shifted); default ``1e-4 / s``.
    tol : float
        Stop when the dual residual (relative to the largest gradient entry, if above 1), the
        primal residual and the mean complementarity are all below it.
    max_iter : int
    model : tuple (g0, band, x0), optional
        Solve the QP with the fixed Hessian ``band`` and the gradient ``g0 + H (x - x0)``
        instead of the NLP (the real-time iteration's Gauss-Newton QP).
    slack_min : float
        Slacks of violated (or nearly violated) limits at the start are raised to this.
    mu_floor : float
        At the start every multiplier is raised to at least ``mu_floor / s`` (a warm start with
        a nearly vanishing complementarity jams when a limit becomes active).
    tau_max : float
        The fraction-to-the-boundary parameter is ``min(max(0.99, 1 - mu), tau_max)``.
    trace : list, optional
        If given, one dict per iteration is appended (the residuals, mu, the step lengths and
        the regularisation): the iteration history the book shows.
    timings : dict, optional
        If given, the seconds of each part are added to its keys (:data:`BANDED_PARTS`):
        ``"casadi"``, ``"assembly"``, ``"dpbtrf"``, ``"dpbtrs"``.
    tightening : float
        [m] added to the obstacle margin in this solve (the estimate's uncertainty; beyond
        the paper, with obstacles only).

    Returns
    -------
    IPMResult
    """
    with np.errstate(all="ignore"):
        return _iterate(ocp, x, q0, vc, z, tol, max_iter, model, slack_min, mu_floor, tau_max,
                        trace, timings, tightening)


def _add(timings, key: str, since: float) -> float:
    """Add the seconds since ``since`` to ``timings[key]``; return the time now."""
    now = time.perf_counter()
    timings[key] = timings.get(key, 0.0) + now - since
    return now


def _iterate(ocp, x, q0, vc, z, tol, max_iter, model, slack_min, mu_floor, tau_max, trace,
             timings, tightening) -> IPMResult:
    timed = timings is not None
    clock = time.perf_counter
    G, Gt = ocp.G, ocp.Gt
    m_lin = ocp.n_limits
    n_obs = ocp.m_obstacle * ocp.M                 # beyond the paper: obstacle rows c(x) >= 0
    m2 = m_lin + n_obs
    kd, nx = ocp.kd, ocp.nx
    h = ocp.limit_offsets(q0, vc)
    x = np.array(x, dtype=float)
    if n_obs:
        c_obs = ocp.obstacle_terms(x, np.zeros(n_obs), q0, tightening, timings)[0]
        s = np.maximum(np.r_[G @ x + h, c_obs], slack_min)
    else:
        s = np.maximum(G @ x + h, slack_min)
    z = np.maximum(z, 1e-10) if z is not None else 1e-4 / s
    if mu_floor:
        z = np.maximum(z, mu_floor / s)
    status, err, reg, f = "iteration limit", np.inf, 0.0, float("nan")
    for it in range(max_iter + 1):
        if model is None:
            if timed:
                t0, before = clock(), timings.get("casadi", 0.0)
            f, grad, band_h = ocp.evaluate(x, q0, vc, timings=timings)
            if timed:     # the scatter into the band: evaluate's time less its CasADi call
                _add(timings, "assembly", t0 + timings["casadi"] - before)
        else:
            g0, band_h, x_lin = model
            grad = g0 + ocp.band_matvec(band_h, x - x_lin)
        if n_obs:     # the obstacle rows' values, Jacobian blocks and Hessian of z^T c
            c_obs, J_obs, Hz_obs = ocp.obstacle_terms(x, z[m_lin:], q0, tightening, timings)

            def Jv(v, J=J_obs):
                return np.r_[G @ v, ocp.obstacle_matvec(J, v)]

            def JTw(w, J=J_obs):
                return Gt @ w[:m_lin] + ocp.obstacle_rmatvec(J, w[m_lin:])

            r_p = np.r_[G @ x + h, c_obs] - s                     # primal residual
        else:
            Jv, JTw = G.__matmul__, Gt.__matmul__
            r_p = G @ x + h - s                                   # primal residual
        r_d = grad - JTw(z)                                       # dual residual
        sz = s * z
        mu = sz.sum() / m2
        # the dual residual relative to the gradient's size (its rounding floor scales so)
        err = max(np.abs(r_d).max() / max(1.0, np.abs(grad).max()), np.abs(r_p).max(), mu)
        if trace is not None:
            trace.append({"iteration": it, "dual": float(np.abs(r_d).max()),
                          "primal": float(np.abs(r_p).max()), "mu": float(mu),
                          "min_slack": float(s.min()), "max_sigma": float((z / s).max()),
                          "reg": reg})
        if not np.isfinite(err):
            status = "nan or inf in the iterates"
            break
        if err <= tol:
            return IPMResult(x, z, it, True, "converged", err, f)
        if it == max_iter:
            break
        sig = z / s
        t0 = clock() if timed else 0.0
        K = band_h + ocp.barrier_band(sig[:m_lin // 2] + sig[m_lin // 2:m_lin])
        if n_obs:     # J^T Sigma J - sum z Hess c: blocks of two stages, inside the band
            K += ocp.obstacle_band(J_obs, sig[m_lin:], Hz_obs)
        K = K.reshape(kd + 1, nx, order="F")
        if timed:
            _add(timings, "assembly", t0)
        # inertia correction: a failed Cholesky means K is not positive definite
        # (sized to the matrix: with nearly active limits its diagonal spans many decades)
        if n_obs:     # sized to the Lagrangian's Hessian, not to the barrier's huge terms
            reg_min = 1e-8 * max(1.0, float(np.abs(band_h[::kd + 1]).max()))
        else:
            reg_min = 1e-8 * max(1.0, float(K[0].max()))
        reg = 0.0 if reg == 0.0 else max(reg / 3.0, reg_min)
        K0 = K
        for _ in range(12):
            if reg:
                K = K0.copy()
                K[0] += reg
            t0 = clock() if timed else 0.0
            chol, info = dpbtrf(K, lower=1)
            if timed:
                _add(timings, "dpbtrf", t0)
            if info == 0:
                break
            reg = 100.0 * reg_min if reg == 0.0 else 10.0 * reg
        else:
            status = "the Newton matrix could not be made positive definite"
            break
        base = -z - sig * r_p
        # predictor (affine direction, target complementarity 0)
        t0 = clock() if timed else 0.0
        dx, _ = dpbtrs(chol, JTw(base) - r_d, lower=1)
        if timed:
            _add(timings, "dpbtrs", t0)
        ds = Jv(dx) + r_p
        dz = -(sz + z * ds) / s
        ap = _step(s, ds, 1.0)
        ad = _step(z, dz, 1.0)
        mu_aff = ((s + ap * ds) @ (z + ad * dz)) / m2
        smu = max((mu_aff / mu) ** 3 * mu, 0.1 * tol)     # never aim below the tolerance
        # corrector: Mehrotra's target sigma mu - ds_aff dz_aff
        t = smu - ds * dz
        t0 = clock() if timed else 0.0
        dx, _ = dpbtrs(chol, JTw(t / s + base) - r_d, lower=1)
        if timed:
            _add(timings, "dpbtrs", t0)
        ds = Jv(dx) + r_p
        dz = (t - sz - z * ds) / s
        tau = min(max(0.99, 1.0 - mu), tau_max)
        ap = _step(s, ds, tau)
        x = x + ap * dx
        s = s + ap * ds
        z = z + _step(z, dz, tau) * dz
        # ipopt's safeguard: keep each z within [mu / (k s), k mu / s] (k = 1e10), so that
        # z / s cannot run away from the barrier's own scale
        mu_new = (s @ z) / m2
        z = np.clip(z, mu_new / (1e10 * s), 1e10 * mu_new / s)
    return IPMResult(x, z, it, False, status, err, f)


def _step(v, dv, tau: float) -> float:
    """The largest step in (0, 1] that keeps ``v + step dv >= (1 - tau) v`` (v > 0)."""
    worst = float(np.max(-dv / v))          # the largest relative decrease
    return 1.0 if worst <= tau else tau / worst


BANDED_PARTS = {
    "casadi": TimingPart("CasADi evaluations (cost, gradient and Hessian blocks)", EVALUATION),
    "assembly": TimingPart("band assembly (numpy scatter, barrier terms)", PYTHON),
    "dpbtrf": TimingPart("banded Cholesky factorisation (LAPACK dpbtrf)", SOLVER),
    "dpbtrs": TimingPart("banded triangular solves (LAPACK dpbtrs)", SOLVER),
}
"""What :func:`solve_ipm` times (its ``timings`` keys)."""


class IpmBackend(Backend):
    """The structure-exploiting interior-point method of this module, warm-started.

    The first solve of a run is cold and done by ipopt (:class:`~.nlpsol.ColdIpopt`); its
    multipliers, in this problem's rows, warm-start the next solve. Afterwards each solve
    starts from the shifted plan and multipliers. A solve that does not converge within
    ``SolverOptions.ipm_max_iter`` iterations is handed to ipopt (cold, from the same guess):
    ``fallbacks`` counts them and the status's ``fallback_from`` holds the interior
    point's attempt.
    """

    timing_parts = BANDED_PARTS
    timing_rest = TimingPart("rest of the iterations (numpy: residuals, step lengths, updates)",
                             PYTHON)

    def __init__(self, functions, settings, *, name: str = "ipm", jit: bool = False):
        super().__init__(functions, settings, name=name, jit=jit)
        self.ocp = BandedOCP(functions, settings, jit=jit)
        self.ocp.prepare("exact")                     # compiled now, not at the first solve
        self.ocp.prepare_obstacles()                  # (beyond the paper; none: nothing)
        self._ipopt = ColdIpopt(functions, settings)

    @property
    def jit(self) -> bool:
        return self.ocp.compiled

    def solve(self, request: SolveRequest) -> Solution:
        if not request.warm:
            return cold_start(self._ipopt, self.ocp, request)
        ocp, o = self.ocp, self.options
        timings = {} if self.profiling_on else None
        start = time.perf_counter()
        z0 = ocp.shift_duals(limit_multipliers(ocp, self._ipopt, request.multipliers).z)
        res = solve_ipm(ocp, ocp.to_x(request.q_guess), request.q, request.current, z0,
                        tol=o.tol, max_iter=o.ipm_max_iter, timings=timings,
                        tightening=request.obstacle_tightening)
        if res.converged:
            qs, us = ocp.to_plan(res.x, request.q, request.current)
            elapsed = time.perf_counter() - start
            status = SolveStatus(True, "ipm", res.status,
                                 "the structured interior point converged", res.iterations,
                                 elapsed, timings=timings or {})
            return Solution(qs, us, res.cost, status, LimitMultipliers(res.z))
        self.fallbacks += 1
        attempt = SolveStatus(False, "ipm", res.status,
                              f"the structured interior point stopped ({res.status} after "
                              f"{res.iterations} iterations)", res.iterations,
                              time.perf_counter() - start)
        sol = cold_start(self._ipopt, ocp, request)
        sol.status = SolveStatus(sol.status.success, sol.status.solver, sol.status.code,
                                 sol.status.message, sol.status.iterations,
                                 time.perf_counter() - start, fallback_from=attempt,
                                 timings=sol.status.timings)
        return sol


def limit_multipliers(ocp: BandedOCP, ipopt: ColdIpopt, multipliers) -> LimitMultipliers:
    """``multipliers`` in the structured interior point's rows (converted from an nlpsol
    solve's where they come from one)."""
    if isinstance(multipliers, LimitMultipliers):
        return multipliers
    if isinstance(multipliers, NLPMultipliers):
        return ocp.multipliers_from_nlp(ipopt.nlp, multipliers)
    raise TypeError(f"multipliers must be LimitMultipliers or NLPMultipliers, got "
                    f"{type(multipliers).__name__}")


def cold_start(ipopt: ColdIpopt, ocp: BandedOCP, request: SolveRequest) -> Solution:
    """A cold ipopt solve (the first of a run, or a fallback) whose multipliers are handed on
    in the structured interior point's rows, to warm-start it."""
    sol = ipopt.solve(request)
    sol.multipliers = (ocp.multipliers_from_nlp(ipopt.nlp, sol.multipliers) if sol.status.success
                       else None)
    return sol
