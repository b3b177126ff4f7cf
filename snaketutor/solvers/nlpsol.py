"""A stage-wise OCP as one NLP for CasADi's ``nlpsol``: ipopt, fatrop and SQP back-ends.

They solve the :class:`~snaketutor.ocp.transcription.Transcription` of the problem (the horizon
written once,
on SX, the variables interleaved stage by stage, ``w = (q_0, u_0, q_1, u_1, ..., q_M)``: the
layout structure-exploiting solvers need), shared by every back-end built on the same problem.

- :class:`IpoptBackend` (``"ipopt"``): ipopt, the input limits (11d) as simple bounds; the first
  solve cold, later ones warm-started primal and dual (the shifted solution and multipliers,
  a small initial barrier parameter).
- :class:`FatropBackend` (``"fatrop"``): fatrop, which factorises the KKT system stage by stage
  (a Riccati recursion), the input limits as constraints of their stage; warm-started alike.
- :class:`SQPBackend` (``"sqp"``): CasADi's ``sqpmethod`` with the exact Hessian and the
  active-set QP solver qrqp, warm-started from the shifted primal solution.
- :class:`ColdIpopt`: one cold ipopt solve, the registry's helper ``"ipopt-cold"`` that the
  structured back-ends and SQP start a run with and (the structured interior point) fall
  back to.

References
----------
(11)-(13) in the paper; Waechter and Biegler (2006) for ipopt; Vanroye et al. (2023) for
fatrop; Andersson et al. (2019) for CasADi.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .._jit import generated_code_here, jit_options
from .._validation import check_text
from ..ocp import Transcription, transcribe
from .base import (
    EVALUATION,
    SOLVER,
    Backend,
    NLPMultipliers,
    Solution,
    SolveRequest,
    SolveStatus,
    TimingPart,
    check_problem,
)
from .options import Option, positive_real

__all__ = ["ColdIpopt", "IpoptBackend", "FatropBackend", "SQPBackend", "ipopt_message",
           "ipopt_options", "warm_ipopt_options", "call_nlpsol", "nlpsol_timings",
           "ipopt_succeeded", "NLPSOL_PARTS", "SUCCESS_STATUSES", "IPOPT_OPTIONS",
           "FATROP_OPTIONS"]

IPOPT_OPTIONS = (Option("ipopt_warm_mu", 1e-6, positive_real,
                        "initial barrier parameter of ipopt's warm-started solves (mu_init)"),)
"""The options of the ``"ipopt"`` back-end."""

FATROP_OPTIONS = (Option("fatrop_warm_mu", 1e-5, positive_real,
                         "initial barrier parameter of fatrop's warm-started solves (mu_init)"),)
"""The options of the ``"fatrop"`` back-end."""

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""ipopt's return codes of a converged solve."""

_IPOPT_WORDS = {
    "Solve_Succeeded": "ipopt converged",
    "Solved_To_Acceptable_Level": "ipopt converged to its acceptable level",
    "Infeasible_Problem_Detected": "ipopt found the constraints locally infeasible: no plan "
                                   "satisfies (11b)-(11e) from this state",
    "Maximum_Iterations_Exceeded": "ipopt reached its iteration limit (max_iter = {max_iter}) "
                                   "before converging",
    "Restoration_Failed": "ipopt's feasibility restoration failed: it could not find a point "
                          "that satisfies the constraints",
    "Maximum_CpuTime_Exceeded": "ipopt ran out of its CPU-time budget",
    "Maximum_WallTime_Exceeded": "ipopt ran out of its wall-time budget",
    "Invalid_Number_Detected": "a cost or constraint evaluated to nan or inf (check the path's "
                               "potential at the robot's position)",
    "Diverging_Iterates": "ipopt's iterates diverged",
    "Search_Direction_Becomes_Too_Small": "ipopt's search direction became too small to make "
                                          "progress",
    "Error_In_Step_Computation": "ipopt could not compute a step (a singular KKT system)",
    "User_Requested_Stop": "the solve was interrupted",
}


def ipopt_succeeded(code: str) -> bool:
    """Whether ipopt's return code ``code`` is a converged solve."""
    return check_text("code", code) in SUCCESS_STATUSES


def ipopt_message(code: str, max_iter: int) -> str:
    """ipopt's return code in words."""
    return _IPOPT_WORDS.get(code, f"ipopt stopped with status {code!r}").format(max_iter=max_iter)


#: nlpsol's timing statistics (``t_wall_<key>``): what each part is
NLPSOL_PARTS = {
    "nlp_f": TimingPart("cost f", EVALUATION),
    "nlp_grad_f": TimingPart("cost gradient", EVALUATION),
    "nlp_g": TimingPart("constraints g", EVALUATION),
    "nlp_jac_g": TimingPart("constraint Jacobian", EVALUATION),
    "nlp_hess_l": TimingPart("Hessian of the Lagrangian", EVALUATION),
    "nlp_fg": TimingPart("cost and constraints", EVALUATION),
    "nlp_jac_fg": TimingPart("cost gradient and constraint Jacobian", EVALUATION),
    "nlp_grad": TimingPart("gradient of the Lagrangian", EVALUATION),
    "QP": TimingPart("QP solves (qrqp)", SOLVER),
}


def nlpsol_timings(stats: dict) -> dict:
    """The parts of :data:`NLPSOL_PARTS` that a solver's statistics report, in seconds."""
    return {key: float(stats[f"t_wall_{key}"]) for key in NLPSOL_PARTS
            if stats.get(f"t_wall_{key}", 0.0) > 0}


def ipopt_options(options) -> dict:
    return {"print_level": 0, "sb": "yes", "tol": options.tol, "max_iter": options.max_iter}


def warm_ipopt_options(options) -> dict:
    return dict(ipopt_options(options), warm_start_init_point="yes",
                mu_init=options.ipopt_warm_mu, warm_start_bound_push=1e-9,
                warm_start_bound_frac=1e-9, warm_start_slack_bound_push=1e-9,
                warm_start_slack_bound_frac=1e-9, warm_start_mult_bound_push=1e-9)


def call_nlpsol(solver, nlp: Transcription, args: dict, *, plugin: str,
                max_iter: int) -> Solution:
    """Call an nlpsol solver and turn its result and statistics into a
    :class:`~snaketutor.solvers.base.Solution` (multipliers readable by group)."""
    start = time.perf_counter()
    sol = solver(**args)
    elapsed = time.perf_counter() - start
    stats = solver.stats()
    code = str(stats.get("return_status", "unknown"))
    qs, us = nlp.unpack(sol["x"])
    multipliers = NLPMultipliers(np.asarray(sol["lam_g"], dtype=float).ravel(),
                                 np.asarray(sol["lam_x"], dtype=float).ravel(), layout=nlp)
    success = bool(stats.get("success", False))
    if plugin == "ipopt":
        success = success and ipopt_succeeded(code)
        message = ipopt_message(code, max_iter)
    else:
        message = f"{plugin} converged" if success else f"{plugin} stopped with status {code!r}"
    status = SolveStatus(success, plugin, code, message, int(stats.get("iter_count", -1)),
                         elapsed, timings=nlpsol_timings(stats))
    return Solution(qs, us, float(sol["f"]), status, multipliers)


class ColdIpopt(Backend):
    """One cold ipopt solve of the problem (ipopt's defaults, from the request's guess, no
    multipliers): the registry's helper ``"ipopt-cold"``, the first solve of a run for the
    back-ends that warm-start from a converged plan, and their fallback."""

    timing_parts = NLPSOL_PARTS

    def __init__(self, problem, options, *, name: str = "ipopt-cold", jit: bool = False):
        super().__init__(problem, options, name=name, jit=False)
        self.nlp = transcribe(problem)
        self.timing_rest = TimingPart("ipopt's own work (KKT factorisations and solves, line "
                                      "search, bookkeeping)", SOLVER)
        self.solver = ca.nlpsol("shape_mpc", "ipopt", self.nlp.nlp,
                                {"print_time": False, "ipopt": ipopt_options(self.options)})

    @property
    def view(self) -> Transcription:
        return self.nlp

    def solve(self, request: SolveRequest) -> Solution:
        """ipopt's cold solve (its default barrier, no multipliers) from ``request``'s guess."""
        args = self.nlp.arguments(request.x0, request.p, request.x_guess, request.u_guess)
        return call_nlpsol(self.solver, self.nlp, args, plugin="ipopt",
                           max_iter=self.options.max_iter)


class _WarmNlpsolBackend(Backend):
    """A back-end of two nlpsol solvers on one transcription: a cold one for the first solve
    of a run, a warm-started one (shifted primal-dual solution) afterwards."""

    timing_parts = NLPSOL_PARTS
    plugin = ""

    def __init__(self, problem, options, *, name, jit, nlp, cold_opts, warm_opts):
        super().__init__(problem, options, name=name, jit=jit)
        self.nlp = nlp
        self.timing_rest = TimingPart(f"{self.plugin}'s own work (KKT factorisations and "
                                      f"solves, line search, bookkeeping)", SOLVER)
        warm_opts.update(jit_options(f"shape_mpc_{self.plugin}", jit, self.options.jit_cache))
        # only the warm solver is compiled: the cold one runs once per closed loop
        self.cold = ca.nlpsol("shape_mpc", self.plugin, nlp.nlp, cold_opts)
        with generated_code_here(warm_opts):
            self.warm = ca.nlpsol("shape_mpc", self.plugin, nlp.nlp, warm_opts)

    @property
    def view(self) -> Transcription:
        return self.nlp

    def solve(self, request: SolveRequest) -> Solution:
        args = self.nlp.arguments(request.x0, request.p, request.x_guess, request.u_guess)
        solver = self.cold
        if request.warm:
            solver = self.warm
            m = request.multipliers
            args["lam_g0"], args["lam_x0"] = self.nlp.shift_dual(m.lam_g, m.lam_x)
        return call_nlpsol(solver, self.nlp, args, plugin=self.plugin,
                           max_iter=self.options.max_iter)


class IpoptBackend(_WarmNlpsolBackend):
    """ipopt through ``nlpsol`` on an SX graph, built once, warm-started primal and dual.

    The first solve is cold (ipopt's defaults); later ones start from the shifted solution and
    multipliers with a small initial barrier parameter (``warm_start_init_point``,
    ``SolverOptions.ipopt_warm_mu``). With ``jit=True`` the functions ipopt evaluates are
    compiled with gcc (``snaketutor._jit``).
    """

    plugin = "ipopt"

    def __init__(self, problem, options, *, name: str = "ipopt", jit: bool = False):
        check_problem(problem, options)
        opts = {"print_time": False, "ipopt": ipopt_options(options)}
        super().__init__(problem, options, name=name, jit=jit, nlp=transcribe(problem),
                         cold_opts=opts, warm_opts=dict(opts, ipopt=warm_ipopt_options(options)))


class FatropBackend(_WarmNlpsolBackend):
    """fatrop, the structure-exploiting interior-point solver shipped with CasADi.

    fatrop factorises the KKT system stage by stage (a Riccati recursion) instead of as one
    sparse matrix; it finds the stages itself (``structure_detection: auto``) from the
    stage-interleaved layout of the transcription, with the input limits declared as
    constraints of their stage (``bounds_in_g``). The first solve is cold; later ones start from
    the shifted primal-dual solution with a small barrier parameter
    (``SolverOptions.fatrop_warm_mu``) and bound push.
    """

    plugin = "fatrop"

    def __init__(self, problem, options, *, name: str = "fatrop", jit: bool = False):
        check_problem(problem, options)
        o = options
        nlp = transcribe(problem, bounds_in_g=True)
        base = {"print_level": 0, "tol": o.tol, "max_iter": o.max_iter}
        opts = {"print_time": False, "structure_detection": "auto",
                "equality": nlp.equality, "fatrop": base}
        warm = dict(opts, fatrop=dict(base, mu_init=o.fatrop_warm_mu, bound_push=1e-7,
                                      bound_frac=1e-7))
        super().__init__(problem, options, name=name, jit=jit, nlp=nlp, cold_opts=opts,
                         warm_opts=warm)


class SQPBackend(Backend):
    """Sequential quadratic programming (CasADi's ``sqpmethod``) with the exact Hessian and the
    active-set QP solver qrqp, warm-started from the shifted primal solution.

    The first solve of a run is cold and done by ipopt (the registry's cold start: an SQP from
    the cold guess needs many iterations with a line search); every later solve is SQP.
    Primal warm start only: from the shifted multipliers the first QPs (the exact Hessian is
    indefinite away from the optimum) fail and the line search stalls.
    """

    timing_parts = NLPSOL_PARTS
    timing_rest = TimingPart("sqpmethod's own work (QP set-up, line search, bookkeeping)",
                             SOLVER)

    def __init__(self, problem, options, *, name: str = "sqp", jit: bool = False):
        super().__init__(problem, options, name=name, jit=jit)
        o = self.options
        self.nlp = transcribe(problem)
        opts = {"print_time": False, "print_header": False, "print_iteration": False,
                "print_status": False, "hessian_approximation": "exact",
                "tol_pr": o.tol, "tol_du": o.tol, "max_iter": o.max_iter,
                "qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False,
                                                   "error_on_fail": False}}
        opts.update(jit_options("shape_mpc_sqp", jit, o.jit_cache))
        with generated_code_here(opts):
            self.sqp = ca.nlpsol("shape_mpc", "sqpmethod", self.nlp.nlp, opts)

    @property
    def view(self) -> Transcription:
        return self.nlp

    def solve(self, request: SolveRequest) -> Solution:
        args = self.nlp.arguments(request.x0, request.p, request.x_guess, request.u_guess)
        return call_nlpsol(self.sqp, self.nlp, args, plugin="sqpmethod",
                           max_iter=self.options.max_iter)
