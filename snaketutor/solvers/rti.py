"""The real-time iteration: ONE Gauss-Newton QP per sample instead of a converged solve.

The cost (11a) is a sum of squares, ``sum_j ||r_j||^2`` with the stage residuals
``r_j = sqrt(delta) (sqrt(Q) e_p, sqrt(R) u, sqrt(w_N) (pdot_N - v_g,N))`` and the terminal
residual ``sqrt(F) e_p``; the dynamics (11b) and the limits (11c)-(11e) are linear in the
variables. So the Gauss-Newton model ``||r + J dw||^2`` at the shifted previous plan is a
convex QP with the problem's exact constraints, and its solution is a feasible plan. The first
solve of a run is converged (ipopt); afterwards each sample takes one QP. The plan is NOT the
optimum of (11): it is one Newton-type step towards it from the shifted plan (Diehl et al.,
2005).

References
----------
(11), (12) in the paper; Diehl, Bock and Schloeder (2005) for the real-time iteration; Frison
and Diehl (2020) for HPIPM.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from .._jit import generated_code_here, jit_options
from .banded import BandedOCP
from .base import (
    EVALUATION,
    PYTHON,
    SOLVER,
    Backend,
    LimitMultipliers,
    Solution,
    SolveRequest,
    SolveStatus,
    TimingPart,
    check_problem,
)
from .ipm import BANDED_PARTS, cold_start, limit_multipliers, solve_ipm
from .nlpsol import ColdIpopt

__all__ = ["RTIBackend", "QP_SOLVERS"]

QP_SOLVERS = ("ipm", "hpipm", "qrqp")
"""The QP solvers of the real-time iteration: the banded interior point of
:mod:`snaketutor.solvers.ipm`, HPIPM, and qrqp (an active-set method: the QP's exact solution,
slow; for checks)."""


class RTIBackend(Backend):
    """Real-time iteration: one Gauss-Newton QP per sample, solved by the banded interior-point
    method (``qp="ipm"``, the back-end ``"rti"``), by HPIPM (``"rti-hpipm"``) or by qrqp
    (``"rti-qrqp"``).

    The QP's interior-point iterations are reported as the status's ``iterations``; its
    accuracy is ``SolverOptions.tol`` and its iteration limit ``SolverOptions.qp_max_iter``.
    """

    def __init__(self, functions, settings, *, name: str = "rti", jit: bool = False,
                 qp: str = "ipm"):
        check_problem(functions, settings)
        super().__init__(functions, settings, name=name, jit=jit)
        if qp not in QP_SOLVERS:
            raise ValueError(f"qp must be one of {QP_SOLVERS}, got {qp!r}")
        s, o = settings, self.options
        self.qp_solver = qp
        self._ipopt = ColdIpopt(functions, settings)
        if qp == "ipm":
            self.ocp = BandedOCP(functions, settings, jit=jit)
            self.ocp.prepare("gn", "cost")
            self.timing_parts = dict(BANDED_PARTS, casadi=TimingPart(
                "CasADi evaluations (the Gauss-Newton model)", EVALUATION))
            self.timing_rest = TimingPart(
                "rest of the iterations (numpy: residuals, step lengths, updates)", PYTHON)
            return
        self.timing_parts = {
            "model": TimingPart("Gauss-Newton model (CasADi: residual Jacobian, H = 2 J^T J)",
                                EVALUATION),
            "qp": TimingPart(f"QP solve ({qp.upper()})", SOLVER)}
        self.timing_rest = TimingPart("rest (numpy: shifting, packing, cost)", PYTHON)
        nlp = self.nlp = self._ipopt.nlp
        n, M = s.n_links, s.steps
        nq = n + 2
        w, p = nlp.nlp["x"], nlp.nlp["p"]
        vc = p[nq:]
        res = [functions["stage_residual"](w[2 * j * nq:2 * j * nq + nq],
                                           w[2 * j * nq + nq:2 * (j + 1) * nq], vc)
               for j in range(M)]
        r = ca.vertcat(*[math.sqrt(s.dt) * rj for rj in res],
                       functions["terminal_residual"](w[2 * M * nq:]))
        Jr = ca.jacobian(r, w)
        H = 2 * ca.mtimes(Jr.T, Jr)
        grad = 2 * ca.mtimes(Jr.T, r)
        g = nlp.nlp["g"]
        A = ca.jacobian(g, w)
        jit_opts = jit_options("shape_mpc_rti", jit, o.jit_cache)
        with generated_code_here(jit_opts):
            self.qp_data = ca.Function("rti_qp_data", [w, p], [H, grad, A, g, ca.sumsqr(r)],
                                       jit_opts)
        ng = [nq] + [n - 1] * (M - 1) + [n - 1]      # stage 0: (11e); stages 1..M: (11c)
        if qp == "hpipm":
            self.qp = ca.conic("rti_qp", "hpipm", {"h": H.sparsity(), "a": A.sparsity()},
                               {"N": M, "nx": [nq] * (M + 1), "nu": [nq] * M + [0], "ng": ng,
                                "error_on_fail": False,
                                "hpipm": {"mode": "speed", "iter_max": o.qp_max_iter,
                                          "res_g_max": o.tol, "res_b_max": o.tol,
                                          "res_d_max": o.tol, "res_m_max": o.tol}})
        else:
            self.qp = ca.conic("rti_qp", "qrqp", {"h": H.sparsity(), "a": A.sparsity()},
                               {"error_on_fail": False, "print_iter": False,
                                "print_header": False})
        self.cost = ca.Function("rti_cost", [w, p], [nlp.nlp["f"]])

    @property
    def jit(self) -> bool:
        return self.ocp.compiled if self.qp_solver == "ipm" else self._jit

    def solve(self, request: SolveRequest) -> Solution:
        if self.qp_solver == "ipm":
            return self._solve_banded(request)
        if not request.warm:
            return self._ipopt.solve(request)
        nlp = self.nlp
        q, current = request.q, request.current
        w0 = nlp.pack(request.q_guess, request.u_guess)
        p = np.r_[q, current]
        start = time.perf_counter()
        H, grad, A, g, _ = self.qp_data(w0, p)
        t_model = time.perf_counter()
        g = np.asarray(g).ravel()
        sol = self.qp(h=H, g=grad, a=A, lba=nlp.lbg - g, uba=nlp.ubg - g,
                      lbx=nlp.lbx - w0, ubx=nlp.ubx - w0)
        t_qp = time.perf_counter()
        w = w0 + np.asarray(sol["x"]).ravel()
        stats = self.qp.stats()
        qs, us = nlp.unpack(w)
        elapsed = time.perf_counter() - start
        cost = float(self.cost(w, p))
        code = str(stats.get("return_status", ""))
        success = bool(stats.get("success", False))
        timings = ({"model": t_model - start, "qp": t_qp - t_model} if self.profiling_on
                   else {})
        status = SolveStatus(success, self.qp_solver, code, self._message(success, code),
                             int(stats.get("iter_count", -1)), elapsed, timings=timings)
        return Solution(qs, us, cost, status, request.multipliers)

    def _solve_banded(self, request: SolveRequest) -> Solution:
        ocp = self.ocp
        if not request.warm:
            return cold_start(self._ipopt, ocp, request)
        q, current = request.q, request.current
        timings = {} if self.profiling_on else None
        start = time.perf_counter()
        x_lin = ocp.to_x(request.q_guess)
        _, g0, band = ocp.evaluate(x_lin, q, current, gauss_newton=True, timings=timings)
        if timings is not None:     # the scatter: evaluate's time less its CasADi call
            timings["assembly"] = time.perf_counter() - start - timings["casadi"]
        z0 = ocp.shift_duals(limit_multipliers(ocp, self._ipopt, request.multipliers).z)
        res = solve_ipm(ocp, x_lin, q, current, z0, tol=self.options.tol,
                        max_iter=self.options.qp_max_iter, model=(g0, band, x_lin),
                        timings=timings)
        qs, us = ocp.to_plan(res.x, q, current)
        elapsed = time.perf_counter() - start
        cost = ocp.cost(res.x, q, current)
        status = SolveStatus(res.converged, "qp-ipm", res.status,
                             self._message(res.converged, res.status), res.iterations, elapsed,
                             timings=timings or {})
        return Solution(qs, us, cost, status, LimitMultipliers(res.z))

    def _message(self, success: bool, code: str) -> str:
        if success:
            return "the real-time iteration's quadratic program was solved"
        return f"the real-time iteration's quadratic program was not solved ({code})"
