"""The OCP (11)-(13) as one NLP for CasADi's ``nlpsol``: ipopt, fatrop and SQP back-ends.

:class:`StagedNLP` writes the problem once on SX with the variables interleaved stage by stage,
``w = (q_0, u_0, q_1, u_1, ..., q_M)``, the layout structure-exploiting solvers need.

- :class:`IpoptBackend` (``"ipopt"``): ipopt, the input limits (11d) as simple bounds; the first
  solve cold, later ones warm-started primal and dual (the shifted solution and multipliers,
  a small initial barrier parameter).
- :class:`FatropBackend` (``"fatrop"``): fatrop, which factorises the KKT system stage by stage
  (a Riccati recursion), the input limits as constraints of their stage; warm-started alike.
- :class:`SQPBackend` (``"sqp"``): CasADi's ``sqpmethod`` with the exact Hessian and the
  active-set QP solver qrqp, warm-started from the shifted primal solution.
- :class:`ColdIpopt`: one cold ipopt solve, what the structured back-ends start a run with and
  fall back to.

References
----------
(11)-(13) in the paper; Waechter and Biegler (2006) for ipopt; Vanroye et al. (2023) for
fatrop; Andersson et al. (2019) for CasADi.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._jit import generated_code_here, jit_options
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

__all__ = ["StagedNLP", "ColdIpopt", "IpoptBackend", "FatropBackend", "SQPBackend",
           "ipopt_message", "ipopt_options", "warm_ipopt_options", "call_nlpsol",
           "nlpsol_timings", "NLPSOL_PARTS", "SUCCESS_STATUSES"]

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


@dataclass
class StagedNLP:
    """The OCP (11) as one NLP with stage-interleaved variables, built once on SX.

    ``w = (q_0, u_0, q_1, u_1, ..., q_{M-1}, u_{M-1}, q_M)``; the constraints are declared stage
    by stage: the dynamics gap (11b) of stage j, then (stage 0) the initial state (11e) or
    (stage j >= 1) the joint limits (11c) on q_j, then, with obstacles, the obstacle
    constraints of the interval, ``c(q_j, q_{j+1}) >= 0`` (beyond the paper; with
    ``bounds_in_g``, for fatrop, written ``c(q_j, q_j + delta (u_j + V_c,gen))``, a function
    of the stage's own q_j and u_j as fatrop requires: the same rows where (11b) holds), then
    -- when
    ``bounds_in_g`` -- the input limits (11d) on u_j; last the joint limits on q_M. Without
    ``bounds_in_g`` the input limits are simple bounds on w. This is the layout
    structure-exploiting solvers need (fatrop requires each stage's gap first). The
    parameters are ``(q(t), V_c_hat)``, with obstacles also the margin's tightening [m].
    """

    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    equality: list
    gap_idx: list
    joint_idx: list
    init_idx: np.ndarray
    input_idx: list
    n: int
    M: int
    obstacle_idx: list = None
    """Rows of the obstacle constraints of the intervals j = 0..M-1 (beyond the paper; empty
    without obstacles)."""

    @classmethod
    def build(cls, functions, settings, *, bounds_in_g: bool = False) -> StagedNLP:
        check_problem(functions, settings)
        f, s = functions, settings
        n, M = s.n_links, s.steps
        nq = n + 2
        q_meas = ca.SX.sym("q_meas", nq)
        vc = ca.SX.sym("vc", 2)
        tightening = ca.SX.sym("tightening")
        Q = [ca.SX.sym(f"q_{j}", nq) for j in range(M + 1)]
        U = [ca.SX.sym(f"u_{j}", nq) for j in range(M)]
        w, g, lbg, ubg, equality = [], [], [], [], []
        gap_idx, joint_idx, input_idx, obstacle_idx = [], [], [], []
        obstacles = f.get("obstacle_constraints")
        pos, J = 0, 0
        phi_max = s.joint_limit
        u_max = s.input_limits

        def add(expr, lo, hi, eq=False):
            nonlocal pos
            size = expr.shape[0]
            g.append(expr)
            lbg.extend(np.broadcast_to(lo, size))
            ubg.extend(np.broadcast_to(hi, size))
            equality.extend([eq] * size)
            pos += size
            return np.arange(pos - size, pos)

        init_idx = None
        for j in range(M):
            w += [Q[j], U[j]]
            q_next = f["dynamics"](Q[j], U[j], vc)
            gap_idx.append(add(Q[j + 1] - q_next, 0.0, 0.0, True))                         # (11b)
            if j == 0:
                init_idx = add(Q[0] - q_meas, 0.0, 0.0, True)                              # (11e)
            else:
                joint_idx.append(add(f["joint_angles"](Q[j]), -phi_max, phi_max))         # (11c)
            if obstacles is not None:                    # the interval from q_j to q_{j+1}
                end = q_next if bounds_in_g else Q[j + 1]    # stage-wise for fatrop
                obstacle_idx.append(add(obstacles(Q[j], end, tightening), 0.0, np.inf))
            if bounds_in_g:
                input_idx.append(add(U[j], -u_max, u_max))                                # (11d)
            J += s.dt * f["stage_cost"](Q[j], U[j], vc)                                   # (11a)
        w.append(Q[M])
        joint_idx.append(add(f["joint_angles"](Q[M]), -phi_max, phi_max))                # (11c)
        J += f["terminal_cost"](Q[M])                                                     # (11a), E
        free = np.full(nq, np.inf)
        if bounds_in_g:
            ubx = np.full((2 * M + 1) * nq, np.inf)
        else:
            ubx = np.concatenate([np.r_[free, u_max] for _ in range(M)] + [free])         # (11d)
        p = ca.vertcat(q_meas, vc) if obstacles is None else ca.vertcat(q_meas, vc, tightening)
        # common subexpressions merged: an interval's obstacle rows and the next one's share
        # the distances at the sample between them
        nlp = {"x": ca.vertcat(*w), "p": p, "f": J, "g": ca.cse(ca.vertcat(*g))}
        return cls(nlp, -ubx, ubx, np.array(lbg), np.array(ubg), equality, gap_idx, joint_idx,
                   init_idx, input_idx, n, M, obstacle_idx)

    # interleaved <-> (q, u)
    def pack(self, qs, us) -> np.ndarray:
        nq, M = self.n + 2, self.M
        w = np.empty((2 * M + 1) * nq)
        blocks = w[: 2 * M * nq].reshape(M, 2, nq)
        blocks[:, 0] = qs[:M]
        blocks[:, 1] = us
        w[2 * M * nq:] = qs[M]
        return w

    def unpack(self, w):
        nq, M = self.n + 2, self.M
        blocks = np.asarray(w, dtype=float).ravel()[: 2 * M * nq].reshape(M, 2, nq)
        qs = np.vstack([blocks[:, 0], np.asarray(w, dtype=float).ravel()[2 * M * nq:][None, :]])
        return qs, blocks[:, 1].copy()

    def arguments(self, q, current, q_guess, u_guess, tightening: float = 0.0) -> dict:
        """The arguments of an nlpsol call from the measured state, the current estimate, a
        guess and (with obstacles) the margin's tightening [m]."""
        p = np.r_[q, current] if not self.obstacle_idx else np.r_[q, current, tightening]
        return dict(x0=self.pack(q_guess, u_guess), p=p, lbg=self.lbg,
                    ubg=self.ubg, lbx=self.lbx, ubx=self.ubx)

    def shift_dual(self, multipliers: NLPMultipliers) -> tuple[np.ndarray, np.ndarray]:
        """Shift the multipliers by one stage, like the primal plan (the last stage repeated)."""
        lam_g = np.array(multipliers.lam_g, dtype=float).ravel()
        lam_x = np.array(multipliers.lam_x, dtype=float).ravel()
        new_g = lam_g.copy()
        for idx in (self.gap_idx, self.joint_idx, self.input_idx, self.obstacle_idx or []):
            for j in range(len(idx) - 1):
                new_g[idx[j]] = lam_g[idx[j + 1]]
        nq, M = self.n + 2, self.M
        new_x = lam_x.copy()
        new_x[: 2 * M * nq].reshape(M, 2, nq)[:-1] = lam_x[: 2 * M * nq].reshape(M, 2, nq)[1:]
        return new_g, new_x


def call_nlpsol(solver, nlp: StagedNLP, args: dict, *, plugin: str, max_iter: int) -> Solution:
    """Call an nlpsol solver and turn its result and statistics into a
    :class:`~snaketutor.solvers.base.Solution`."""
    start = time.perf_counter()
    sol = solver(**args)
    elapsed = time.perf_counter() - start
    stats = solver.stats()
    code = str(stats.get("return_status", "unknown"))
    qs, us = nlp.unpack(sol["x"])
    multipliers = NLPMultipliers(np.asarray(sol["lam_g"], dtype=float).ravel(),
                                 np.asarray(sol["lam_x"], dtype=float).ravel())
    success = bool(stats.get("success", False))
    if plugin == "ipopt":
        success = success and code in SUCCESS_STATUSES
        message = ipopt_message(code, max_iter)
    else:
        message = f"{plugin} converged" if success else f"{plugin} stopped with status {code!r}"
    status = SolveStatus(success, plugin, code, message, int(stats.get("iter_count", -1)),
                         elapsed, timings=nlpsol_timings(stats))
    return Solution(qs, us, float(sol["f"]), status, multipliers)


class ColdIpopt:
    """One cold ipopt solve of the OCP (ipopt's defaults, from the cold guess): the first solve
    of a run for the back-ends that warm-start from a converged plan, and their fallback."""

    def __init__(self, functions, settings, nlp: StagedNLP | None = None):
        check_problem(functions, settings)
        self.nlp = StagedNLP.build(functions, settings) if nlp is None else nlp
        self.options = settings.solver_options
        self.solver = ca.nlpsol("shape_mpc", "ipopt", self.nlp.nlp,
                                {"print_time": False, "ipopt": ipopt_options(self.options)})

    def solve(self, request: SolveRequest) -> Solution:
        """ipopt's cold solve (its default barrier, no multipliers) from ``request``'s guess."""
        args = self.nlp.arguments(request.q, request.current, request.q_guess, request.u_guess,
                                  request.obstacle_tightening)
        return call_nlpsol(self.solver, self.nlp, args, plugin="ipopt",
                           max_iter=self.options.max_iter)


class _WarmNlpsolBackend(Backend):
    """A back-end of two nlpsol solvers on one :class:`StagedNLP`: a cold one for the first
    solve of a run, a warm-started one (shifted primal-dual solution) afterwards."""

    timing_parts = NLPSOL_PARTS
    plugin = ""

    def __init__(self, functions, settings, *, name, jit, nlp, cold_opts, warm_opts):
        super().__init__(functions, settings, name=name, jit=jit)
        self.nlp = nlp
        self.timing_rest = TimingPart(f"{self.plugin}'s own work (KKT factorisations and "
                                      f"solves, line search, bookkeeping)", SOLVER)
        warm_opts.update(jit_options(f"shape_mpc_{self.plugin}", jit, self.options.jit_cache))
        # only the warm solver is compiled: the cold one runs once per closed loop
        self.cold = ca.nlpsol("shape_mpc", self.plugin, nlp.nlp, cold_opts)
        with generated_code_here(warm_opts):
            self.warm = ca.nlpsol("shape_mpc", self.plugin, nlp.nlp, warm_opts)

    def solve(self, request: SolveRequest) -> Solution:
        args = self.nlp.arguments(request.q, request.current, request.q_guess, request.u_guess,
                                  request.obstacle_tightening)
        solver = self.cold
        if request.warm:
            solver = self.warm
            args["lam_g0"], args["lam_x0"] = self.nlp.shift_dual(request.multipliers)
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

    def __init__(self, functions, settings, *, name: str = "ipopt", jit: bool = False):
        check_problem(functions, settings)
        o = settings.solver_options
        opts = {"print_time": False, "ipopt": ipopt_options(o)}
        super().__init__(functions, settings, name=name, jit=jit,
                         nlp=StagedNLP.build(functions, settings), cold_opts=opts,
                         warm_opts=dict(opts, ipopt=warm_ipopt_options(o)))


class FatropBackend(_WarmNlpsolBackend):
    """fatrop, the structure-exploiting interior-point solver shipped with CasADi.

    fatrop factorises the KKT system stage by stage (a Riccati recursion) instead of as one
    sparse matrix; it finds the stages itself (``structure_detection: auto``) from the
    stage-interleaved layout of :class:`StagedNLP`, with the input limits declared as
    constraints of their stage (``bounds_in_g``). The first solve is cold; later ones start from
    the shifted primal-dual solution with a small barrier parameter
    (``SolverOptions.fatrop_warm_mu``) and bound push.
    """

    plugin = "fatrop"

    def __init__(self, functions, settings, *, name: str = "fatrop", jit: bool = False):
        check_problem(functions, settings)
        o = settings.solver_options
        nlp = StagedNLP.build(functions, settings, bounds_in_g=True)
        base = {"print_level": 0, "tol": o.tol, "max_iter": o.max_iter}
        opts = {"print_time": False, "structure_detection": "auto",
                "equality": nlp.equality, "fatrop": base}
        warm = dict(opts, fatrop=dict(base, mu_init=o.fatrop_warm_mu, bound_push=1e-7,
                                      bound_frac=1e-7))
        super().__init__(functions, settings, name=name, jit=jit, nlp=nlp, cold_opts=opts,
                         warm_opts=warm)


class SQPBackend(Backend):
    """Sequential quadratic programming (CasADi's ``sqpmethod``) with the exact Hessian and the
    active-set QP solver qrqp, warm-started from the shifted primal solution.

    The first solve of a run is cold and done by ipopt (an SQP from the cold guess needs many
    iterations with a line search); every later solve is SQP. Primal warm start only: from the
    shifted multipliers the first QPs (the exact Hessian is indefinite away from the optimum)
    fail and the line search stalls.
    """

    timing_parts = NLPSOL_PARTS
    timing_rest = TimingPart("sqpmethod's own work (QP set-up, line search, bookkeeping)",
                             SOLVER)

    def __init__(self, functions, settings, *, name: str = "sqp", jit: bool = False):
        super().__init__(functions, settings, name=name, jit=jit)
        o = self.options
        self._cold = ColdIpopt(functions, settings)
        self.nlp = self._cold.nlp
        opts = {"print_time": False, "print_header": False, "print_iteration": False,
                "print_status": False, "hessian_approximation": "exact",
                "tol_pr": o.tol, "tol_du": o.tol, "max_iter": o.max_iter,
                "qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False,
                                                   "error_on_fail": False}}
        opts.update(jit_options("shape_mpc_sqp", jit, o.jit_cache))
        with generated_code_here(opts):
            self.sqp = ca.nlpsol("shape_mpc", "sqpmethod", self.nlp.nlp, opts)

    def solve(self, request: SolveRequest) -> Solution:
        if not request.warm:
            return self._cold.solve(request)
        args = self.nlp.arguments(request.q, request.current, request.q_guess, request.u_guess,
                                  request.obstacle_tightening)
        return call_nlpsol(self.sqp, self.nlp, args, plugin="sqpmethod",
                           max_iter=self.options.max_iter)
