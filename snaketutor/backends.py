"""Solver back-ends for :class:`snaketutor.mpc.ShapeMPC`: the SAME problem (11)-(13), solved
in different ways.

- ``"opti-mx"``: the paper-faithful formulation, CasADi Opti on an MX graph with ipopt,
  cold-started at every solve (what the paper's Section 4 describes).
- ``"opti"``: Opti with ipopt on an expanded (SX) graph, primal warm start from the shifted plan.
- ``"ipopt"`` (the default): the NLP written directly for ``nlpsol`` on SX, variables
  interleaved stage by stage ``(q_0, u_0, q_1, u_1, ..., q_M)``, the input limits (11d) as simple
  bounds, and a primal-dual warm start (shifted solution and multipliers, a small initial
  barrier parameter) after the first, cold, solve.

All back-ends receive the guess from :class:`~snaketutor.mpc.ShapeMPC` and return a :class:`RawSolution`.

References
----------
Andersson et al. (2019) for CasADi; Waechter and Biegler (2006) for ipopt.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["RawSolution", "StagedNLP", "OptiBackend", "IpoptBackend", "BACKENDS", "make_backend"]

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass
class RawSolution:
    """What a back-end returns: the (last) iterate and the solver's statistics."""

    q: np.ndarray            # (M+1, N+2)
    u: np.ndarray            # (M, N+2)
    cost: float
    status: str
    success: bool
    iterations: int
    solve_time: float        # [s] wall time of the solver call
    dual: object = None      # back-end specific, handed back for the next warm start


def _ipopt_options(settings) -> dict:
    return {"print_level": 0, "sb": "yes", "tol": settings.tol, "max_iter": settings.max_iter}


class OptiBackend:
    """CasADi Opti + ipopt, declared stage by stage (the paper's own tool).

    Parameters
    ----------
    functions : dict of casadi.Function
        The OCP's pieces built by ShapeMPC (stage cost, terminal cost, dynamics, joint angles).
    settings : MPCSettings
    expand : bool
        Expand the MX graph to SX before ipopt sees it (faster function evaluations).
    warm_start : bool
        Start from the guess handed in (the shifted plan); otherwise from the cold guess.
    """

    def __init__(self, functions, settings, *, expand: bool, warm_start: bool, name: str):
        self.name, self.expand, self.warm_start = name, expand, warm_start
        f, s = functions, settings
        n, M = s.n_links, s.steps
        opti = ca.Opti()
        q0 = opti.parameter(n + 2)
        vc = opti.parameter(2)
        Qv = [opti.variable(n + 2) for _ in range(M + 1)]
        Uv = [opti.variable(n + 2) for _ in range(M)]
        u_max = ca.DM(s.input_limits)
        phi_max = s.joint_limit
        cost = 0
        for j in range(M):
            opti.subject_to(Qv[j + 1] == f["dynamics"](Qv[j], Uv[j], vc))     # (11b)
            if j == 0:
                opti.subject_to(Qv[0] == q0)                                  # (11e)
            else:
                opti.subject_to(opti.bounded(-phi_max, f["joint_angles"](Qv[j]), phi_max))  # (11c)
            opti.subject_to(opti.bounded(-u_max, Uv[j], u_max))              # (11d)
            cost += s.dt * f["stage_cost"](Qv[j], Uv[j], vc)                  # (11a), stage
        opti.subject_to(opti.bounded(-phi_max, f["joint_angles"](Qv[M]), phi_max))   # (11c), j = M
        cost += f["terminal_cost"](Qv[M])                                     # (11a), E
        opti.minimize(cost)
        opti.solver("ipopt", {"expand": expand, "print_time": False, "error_on_fail": False},
                    _ipopt_options(s))
        self.opti, self._q0, self._vc, self._Qv, self._Uv = opti, q0, vc, Qv, Uv

    def solve(self, q, current, q_guess, u_guess, dual=None, cold_guess=None) -> RawSolution:
        opti = self.opti
        opti.set_value(self._q0, q)
        opti.set_value(self._vc, current)
        if not self.warm_start and cold_guess is not None:
            q_guess, u_guess = cold_guess
        for var, value in zip(self._Qv, q_guess):
            opti.set_initial(var, value)
        for var, value in zip(self._Uv, u_guess):
            opti.set_initial(var, value)
        start = time.perf_counter()
        try:
            sol = opti.solve_limited()
        except RuntimeError:
            # Opti raises for some failures (e.g. infeasibility) even in solve_limited; the
            # last iterate and the statistics are still there, in opti.debug / opti.stats().
            sol = opti.debug
        elapsed = time.perf_counter() - start
        stats = opti.stats()
        status = stats.get("return_status", "unknown")
        qs = np.array([np.asarray(sol.value(v), dtype=float).ravel() for v in self._Qv])
        us = np.array([np.asarray(sol.value(v), dtype=float).ravel() for v in self._Uv])
        return RawSolution(qs, us, float(sol.value(opti.f)), status,
                           bool(stats.get("success", False)) and status in SUCCESS_STATUSES,
                           int(stats.get("iter_count", -1)), elapsed)


@dataclass
class StagedNLP:
    """The OCP (11) as one NLP with stage-interleaved variables, built once on SX.

    ``w = (q_0, u_0, q_1, u_1, ..., q_{M-1}, u_{M-1}, q_M)``; the constraints are declared stage
    by stage: the dynamics gap (11b) of stage j, then (stage 0) the initial state (11e) or
    (stage j >= 1) the joint limits (11c) on q_j, then -- when ``bounds_in_g`` -- the input
    limits (11d) on u_j; last the joint limits on q_M. Without ``bounds_in_g`` the input limits
    are simple bounds on w. This is the layout structure-exploiting solvers need (fatrop
    requires each stage's gap first).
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

    @classmethod
    def build(cls, functions, settings, *, bounds_in_g: bool = False) -> "StagedNLP":
        f, s = functions, settings
        n, M = s.n_links, s.steps
        nq = n + 2
        q_meas = ca.SX.sym("q_meas", nq)
        vc = ca.SX.sym("vc", 2)
        Q = [ca.SX.sym(f"q_{j}", nq) for j in range(M + 1)]
        U = [ca.SX.sym(f"u_{j}", nq) for j in range(M)]
        w, g, lbg, ubg, equality = [], [], [], [], []
        gap_idx, joint_idx, input_idx = [], [], []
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
            gap_idx.append(add(Q[j + 1] - f["dynamics"](Q[j], U[j], vc), 0.0, 0.0, True))  # (11b)
            if j == 0:
                init_idx = add(Q[0] - q_meas, 0.0, 0.0, True)                              # (11e)
            else:
                joint_idx.append(add(f["joint_angles"](Q[j]), -phi_max, phi_max))         # (11c)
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
        nlp = {"x": ca.vertcat(*w), "p": ca.vertcat(q_meas, vc), "f": J, "g": ca.vertcat(*g)}
        return cls(nlp, -ubx, ubx, np.array(lbg), np.array(ubg), equality, gap_idx, joint_idx,
                   init_idx, input_idx, n, M)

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

    def shift_dual(self, lam_g, lam_x):
        """Shift the multipliers by one stage, like the primal plan (the last stage repeated)."""
        lam_g = np.array(lam_g, dtype=float).ravel()
        lam_x = np.array(lam_x, dtype=float).ravel()
        new_g = lam_g.copy()
        for idx in (self.gap_idx, self.joint_idx, self.input_idx):
            for j in range(len(idx) - 1):
                new_g[idx[j]] = lam_g[idx[j + 1]]
        nq, M = self.n + 2, self.M
        new_x = lam_x.copy()
        new_x[: 2 * M * nq].reshape(M, 2, nq)[:-1] = lam_x[: 2 * M * nq].reshape(M, 2, nq)[1:]
        return new_g, new_x


class IpoptBackend:
    """ipopt through ``nlpsol`` on an SX graph, built once, warm-started primal and dual.

    The first solve is cold (ipopt's defaults); later ones start from the shifted solution and
    multipliers with a small initial barrier parameter (``warm_start_init_point``).
    """

    def __init__(self, functions, settings, *, name: str = "ipopt", mu_init: float = 1e-6):
        self.name = name
        s = settings
        self.nlp = StagedNLP.build(functions, s)
        opts = {"print_time": False, "ipopt": _ipopt_options(s)}
        warm = dict(opts, ipopt=dict(_ipopt_options(s), warm_start_init_point="yes",
                                     mu_init=mu_init, warm_start_bound_push=1e-9,
                                     warm_start_bound_frac=1e-9,
                                     warm_start_slack_bound_push=1e-9,
                                     warm_start_slack_bound_frac=1e-9,
                                     warm_start_mult_bound_push=1e-9))
        self.cold = ca.nlpsol("shape_mpc_cold", "ipopt", self.nlp.nlp, opts)
        self.warm = ca.nlpsol("shape_mpc_warm", "ipopt", self.nlp.nlp, warm)

    def solve(self, q, current, q_guess, u_guess, dual=None, cold_guess=None) -> RawSolution:
        nlp = self.nlp
        args = dict(x0=nlp.pack(q_guess, u_guess), p=np.r_[q, current], lbg=nlp.lbg,
                    ubg=nlp.ubg, lbx=nlp.lbx, ubx=nlp.ubx)
        solver = self.cold
        if dual is not None:
            solver = self.warm
            args["lam_g0"], args["lam_x0"] = nlp.shift_dual(*dual)
        start = time.perf_counter()
        sol = solver(**args)
        elapsed = time.perf_counter() - start
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        qs, us = nlp.unpack(sol["x"])
        dual = (np.asarray(sol["lam_g"], dtype=float).ravel(),
                np.asarray(sol["lam_x"], dtype=float).ravel())
        return RawSolution(qs, us, float(sol["f"]), status,
                           bool(stats.get("success", False)) and status in SUCCESS_STATUSES,
                           int(stats.get("iter_count", -1)), elapsed, dual)


#: The back-ends :func:`make_backend` builds: name -> what it does.
BACKENDS = {
    "ipopt": "nlpsol + ipopt on SX, stage-interleaved, primal-dual warm start (default)",
    "opti": "Opti + ipopt on an expanded SX graph, primal warm start",
    "opti-mx": "Opti + ipopt on MX, cold start every solve (the paper-faithful baseline)",
}


def make_backend(name: str, functions, settings):
    """Build the back-end ``name`` (one of :data:`BACKENDS`) once."""
    if name == "ipopt":
        return IpoptBackend(functions, settings)
    if name == "opti":
        return OptiBackend(functions, settings, expand=True, warm_start=True, name=name)
    if name == "opti-mx":
        return OptiBackend(functions, settings, expand=False, warm_start=False, name=name)
    raise ValueError(f"solver must be one of {sorted(BACKENDS)}, got {name!r}")
