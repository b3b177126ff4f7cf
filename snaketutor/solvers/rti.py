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

import time

import casadi as ca
import numpy as np

from .._jit import generated_code_here, jit_options
from ..ocp import transcribe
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
)
from .ipm import BANDED_PARTS, limit_multipliers, solve_ipm
from .options import Option, iterations

__all__ = ["RTIBackend", "QP_SOLVERS", "RTI_OPTIONS"]

QP_SOLVERS = ("ipm", "hpipm", "qrqp")
"""The QP solvers of the real-time iteration: the banded interior point of
:mod:`snaketutor.solvers.ipm`, HPIPM, and qrqp (an active-set method: the QP's exact solution,
slow; for checks)."""

RTI_OPTIONS = (Option("qp_max_iter", 50, iterations(1),
                      "iteration limit of the real-time iteration's QP solver (rti, rti-hpipm)",
                      int),)
"""The options of the real-time iteration's back-ends."""


class RTIBackend(Backend):
    """Real-time iteration: one Gauss-Newton QP per sample, solved by the banded interior-point
    method (``qp="ipm"``, the back-end ``"rti"``), by HPIPM (``"rti-hpipm"``) or by qrqp
    (``"rti-qrqp"``).

    The QP's interior-point iterations are reported as the status's ``iterations``; its
    accuracy is ``SolverOptions.tol`` and its iteration limit ``SolverOptions.qp_max_iter``.
    """

    def __init__(self, problem, options, *, name: str = "rti", jit: bool = False,
                 qp: str = "ipm"):
        super().__init__(problem, options, name=name, jit=jit)
        if qp not in QP_SOLVERS:
            raise ValueError(f"qp must be one of {QP_SOLVERS}, got {qp!r}")
        o = options
        self.qp_solver = qp
        if qp == "ipm":
            self.ocp = BandedOCP(problem, jit=jit, jit_cache=o.jit_cache)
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
        nlp = self.nlp = transcribe(problem)
        nx, nu, M = problem.nx, problem.nu, problem.M
        w, p = nlp.nlp["x"], nlp.nlp["p"]
        r = nlp.residual()
        Jr = ca.jacobian(r, w)
        H = 2 * ca.mtimes(Jr.T, Jr)
        grad = 2 * ca.mtimes(Jr.T, r)
        g = nlp.nlp["g"]
        A = ca.jacobian(g, w)
        jit_opts = jit_options("shape_mpc_rti", jit, o.jit_cache)
        with generated_code_here(jit_opts):
            self.qp_data = ca.Function("rti_qp_data", [w, p], [H, grad, A, g, ca.sumsqr(r)],
                                       jit_opts)
        ng = nlp.stage_rows()                    # stage 0: (11e); stages 1..M: (11c)
        if qp == "hpipm":
            self.qp = ca.conic("rti_qp", "hpipm", {"h": H.sparsity(), "a": A.sparsity()},
                               {"N": M, "nx": [nx] * (M + 1), "nu": [nu] * M + [0], "ng": ng,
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

    @property
    def view(self):
        return self.ocp if self.qp_solver == "ipm" else self.nlp

    def solve(self, request: SolveRequest) -> Solution:
        if self.qp_solver == "ipm":
            return self._solve_banded(request)
        nlp = self.nlp
        x0 = request.x0
        w0 = nlp.pack(request.x_guess, request.u_guess)
        p = np.r_[x0, request.p]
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
        q = request.x0
        p = ocp.model_parameter(request.p)
        timer = self.timer
        kernels = ocp.kernels(timer)
        start = time.perf_counter()
        x_lin = ocp.to_x(request.x_guess)
        _, g0, band = kernels.evaluate(x_lin, q, p, True)
        z0 = ocp.shift_duals(limit_multipliers(ocp, request.multipliers))
        res = solve_ipm(ocp, x_lin, q, p, z0, tol=self.options.tol,
                        max_iter=self.options.qp_max_iter, model=(g0, band, x_lin),
                        timer=timer)
        qs, us = ocp.to_plan(res.x, q, p)
        elapsed = time.perf_counter() - start
        cost = ocp.cost(res.x, q, p)
        status = SolveStatus(res.converged, "qp-ipm", res.status,
                             self._message(res.converged, res.status), res.iterations, elapsed,
                             timings=self.take_timings())
        return Solution(qs, us, cost, status, LimitMultipliers(res.z, layout=ocp))

    def _message(self, success: bool, code: str) -> str:
        if success:
            return "the real-time iteration's quadratic program was solved"
        return f"the real-time iteration's quadratic program was not solved ({code})"
