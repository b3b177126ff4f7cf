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
finish within ``SolverOptions.ipm_max_iter`` iterations to ipopt (the registry's fallback).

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

from .._validation import check_instance
from .banded import BandedOCP
from .base import (
    EVALUATION,
    PYTHON,
    SOLVER,
    Backend,
    LimitMultipliers,
    Multipliers,
    Solution,
    SolveRequest,
    SolveStatus,
    TimingPart,
)
from .options import Option, iterations
from .timing import NULL_TIMER, PartTimer

__all__ = ["IPMResult", "solve_ipm", "IpmBackend", "BANDED_PARTS", "IPM_OPTIONS",
           "limit_multipliers"]

IPM_OPTIONS = (Option("ipm_max_iter", 30, iterations(0),
                      "iteration limit of the structured interior point (ipm); a solve that "
                      "needs more is handed to ipopt (counted in ShapeMPC.fallbacks)", int),)
"""The options of the ``"ipm"`` back-end."""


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


def solve_ipm(ocp: BandedOCP, x, q0, p, z=None, *, tol: float = 1e-8, max_iter: int = 30,
              model=None, slack_min: float = 1e-6, mu_floor: float = 1e-9,
              tau_max: float = 0.995, trace: list | None = None,
              timings: dict | None = None, p_rows=None, timer=NULL_TIMER) -> IPMResult:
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
    q0, p : ndarray
        The measured state (11e) and the model's parameter (the current estimate).
    z : ndarray, optional
        Multipliers of the lower then the upper limits, then of the nonlinear rows (e.g.
        shifted); default ``1e-4 / s``.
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
    p_rows : array_like, optional
        The values of the nonlinear rows' parameter blocks (``ocp.row_parameters``: with
        obstacles, the margin's tightening [m]); default the blocks' defaults.
    timer : snaketutor.solvers.timing.Timer
        Wraps the iteration's kernels (:meth:`~snaketutor.solvers.banded.BandedOCP.kernels`);
        ``timings`` uses its own.

    Returns
    -------
    IPMResult
    """
    part_timer = None
    if timings is not None:
        part_timer = PartTimer()
        timer = part_timer
    kernels = ocp.kernels(timer)
    p_rows = (ocp.row_defaults() if p_rows is None
              else np.atleast_1d(np.asarray(p_rows, dtype=float)))
    with np.errstate(all="ignore"):
        try:
            return _iterate(ocp, kernels, x, q0, p, z, tol, max_iter, model, slack_min,
                            mu_floor, tau_max, trace, p_rows)
        finally:
            if part_timer is not None:
                for key, seconds in part_timer.take().items():
                    timings[key] = timings.get(key, 0.0) + seconds


def _iterate(ocp, k, x, q0, p, z, tol, max_iter, model, slack_min, mu_floor, tau_max, trace,
             p_rows) -> IPMResult:
    G, Gt = ocp.G, ocp.Gt
    m_lin = ocp.n_limits
    n_obs = ocp.m_nonlinear * ocp.M                # nonlinear rows c(x) >= 0 (obstacles)
    m2 = m_lin + n_obs
    kd = ocp.kd
    h = ocp.limit_offsets(q0, p)
    x = np.array(x, dtype=float)
    if n_obs:
        c_obs = k.nonlinear_terms(x, np.zeros(n_obs), q0, p_rows)[0]
        s = np.maximum(np.r_[G @ x + h, c_obs], slack_min)
    else:
        s = np.maximum(G @ x + h, slack_min)
    z = np.maximum(z, 1e-10) if z is not None else 1e-4 / s
    if mu_floor:
        z = np.maximum(z, mu_floor / s)
    status, err, reg, f = "iteration limit", np.inf, 0.0, float("nan")
    J_obs = Hz_obs = None
    for it in range(max_iter + 1):
        if model is None:
            f, grad, band_h = k.evaluate(x, q0, p)
        else:
            g0, band_h, x_lin = model
            grad = g0 + ocp.band_matvec(band_h, x - x_lin)
        if n_obs:     # the nonlinear rows' values, Jacobian blocks and Hessian of z^T c
            c_obs, J_obs, Hz_obs = k.nonlinear_terms(x, z[m_lin:], q0, p_rows)

            def Jv(v, J=J_obs):
                return np.r_[G @ v, ocp.nonlinear_matvec(J, v)]

            def JTw(w, J=J_obs):
                return Gt @ w[:m_lin] + ocp.nonlinear_rmatvec(J, w[m_lin:])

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
        K = k.newton_matrix(band_h, sig[:m_lin // 2] + sig[m_lin // 2:m_lin], J_obs,
                            sig[m_lin:] if n_obs else None, Hz_obs)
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
            chol, info = k.factor(K)
            if info == 0:
                break
            reg = 100.0 * reg_min if reg == 0.0 else 10.0 * reg
        else:
            status = "the Newton matrix could not be made positive definite"
            break
        base = -z - sig * r_p
        # predictor (affine direction, target complementarity 0)
        dx = k.solve(chol, JTw(base) - r_d)
        ds = Jv(dx) + r_p
        dz = -(sz + z * ds) / s
        ap = _step(s, ds, 1.0)
        ad = _step(z, dz, 1.0)
        mu_aff = ((s + ap * ds) @ (z + ad * dz)) / m2
        smu = max((mu_aff / mu) ** 3 * mu, 0.1 * tol)     # never aim below the tolerance
        # corrector: Mehrotra's target sigma mu - ds_aff dz_aff
        t = smu - ds * dz
        dx = k.solve(chol, JTw(t / s + base) - r_d)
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

    The first solve of a run is cold and done by ipopt (the registry's cold start, the helper
    ``"ipopt-cold"``); its multipliers, read by group into this problem's rows, warm-start the
    next solve. Afterwards each solve starts from the shifted plan and multipliers. A solve
    that does not converge within ``SolverOptions.ipm_max_iter`` iterations is reported as
    not converged, and the registry's fallback (ipopt, cold, from the same guess) takes it
    over.
    """

    timing_parts = BANDED_PARTS
    timing_rest = TimingPart("rest of the iterations (numpy: residuals, step lengths, updates)",
                             PYTHON)

    def __init__(self, problem, options, *, name: str = "ipm", jit: bool = False):
        super().__init__(problem, options, name=name, jit=jit)
        self.ocp = BandedOCP(problem, jit=jit, jit_cache=options.jit_cache)
        self.ocp.prepare("exact", "nonlinear")        # compiled now, not at the first solve

    @property
    def jit(self) -> bool:
        return self.ocp.compiled

    @property
    def view(self) -> BandedOCP:
        return self.ocp

    def solve(self, request: SolveRequest) -> Solution:
        ocp, o = self.ocp, self.options
        start = time.perf_counter()
        z0 = ocp.shift_duals(limit_multipliers(ocp, request.multipliers))
        p = ocp.model_parameter(request.p)
        res = solve_ipm(ocp, ocp.to_x(request.x_guess), request.x0, p, z0,
                        tol=o.tol, max_iter=o.ipm_max_iter, timer=self.timer,
                        p_rows=ocp.row_values(request.p))
        elapsed = time.perf_counter() - start
        if res.converged:
            qs, us = ocp.to_plan(res.x, request.x0, p)
            status = SolveStatus(True, "ipm", res.status,
                                 "the structured interior point converged", res.iterations,
                                 elapsed, timings=self.take_timings())
            return Solution(qs, us, res.cost, status, LimitMultipliers(res.z, layout=ocp))
        status = SolveStatus(False, "ipm", res.status,
                             f"the structured interior point stopped ({res.status} after "
                             f"{res.iterations} iterations)", res.iterations, elapsed,
                             timings=self.take_timings())
        qs, us = ocp.to_plan(res.x, request.x0, p)
        return Solution(qs, us, res.cost, status, LimitMultipliers(res.z, layout=ocp))


def limit_multipliers(ocp: BandedOCP, multipliers) -> np.ndarray:
    """``multipliers`` as ``z`` in the structured interior point's rows: as they are when they
    come from it, read by group otherwise (an nlpsol solve's)."""
    check_instance("ocp", ocp, BandedOCP, "a BandedOCP (the ipm back-end's view)")
    if isinstance(multipliers, LimitMultipliers):
        return np.asarray(multipliers.z, dtype=float)
    if isinstance(multipliers, Multipliers):
        return ocp.multipliers_from(multipliers)
    raise TypeError(f"multipliers must be Multipliers, got {type(multipliers).__name__}")
