"""CasADi Opti + ipopt, declared stage by stage: the paper's own tool (Section 4).

- ``"opti-mx"``: the paper-faithful formulation, Opti on an MX graph, cold-started at every
  solve (what the paper's Section 4 describes).
- ``"opti"``: Opti on an expanded (SX) graph, primal warm start from the shifted plan.

References
----------
(11)-(13) and Section 4 in the paper; Andersson et al. (2019) for CasADi and its Opti stack.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .base import Backend, Solution, SolveRequest, SolveStatus, check_problem
from .nlpsol import (
    NLPSOL_PARTS,
    SUCCESS_STATUSES,
    ipopt_message,
    ipopt_options,
    nlpsol_timings,
)

__all__ = ["OptiBackend"]


class OptiBackend(Backend):
    """CasADi Opti + ipopt, declared stage by stage.

    Parameters
    ----------
    functions : dict of casadi.Function
        The OCP's pieces built by ShapeMPC (stage cost, terminal cost, dynamics, joint angles).
    settings : MPCSettings
    expand : bool
        Expand the MX graph to SX before ipopt sees it (faster function evaluations).
    warm_start : bool
        Start from the guess handed in (the shifted plan); otherwise from the cold guess.
    name : str
    jit : bool
        Ignored: Opti's functions are never compiled here.
    """

    timing_parts = NLPSOL_PARTS

    def __init__(self, functions, settings, *, expand: bool, warm_start: bool, name: str,
                 jit: bool = False):
        check_problem(functions, settings)
        super().__init__(functions, settings, name=name, jit=False)
        self.expand, self.warm_start = expand, warm_start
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
                    ipopt_options(self.options))
        self.opti, self._q0, self._vc, self._Qv, self._Uv = opti, q0, vc, Qv, Uv

    def solve(self, request: SolveRequest) -> Solution:
        opti = self.opti
        opti.set_value(self._q0, request.q)
        opti.set_value(self._vc, request.current)
        q_guess, u_guess = request.q_guess, request.u_guess
        if not self.warm_start:
            q_guess, u_guess = request.cold_guess
        for var, value in zip(self._Qv, q_guess, strict=True):
            opti.set_initial(var, value)
        for var, value in zip(self._Uv, u_guess, strict=True):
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
        code = str(stats.get("return_status", "unknown"))
        qs = np.array([np.asarray(sol.value(v), dtype=float).ravel() for v in self._Qv])
        us = np.array([np.asarray(sol.value(v), dtype=float).ravel() for v in self._Uv])
        success = bool(stats.get("success", False)) and code in SUCCESS_STATUSES
        status = SolveStatus(success, "ipopt", code, ipopt_message(code, self.options.max_iter),
                             int(stats.get("iter_count", -1)), elapsed,
                             timings=nlpsol_timings(stats))
        return Solution(qs, us, float(sol.value(opti.f)), status)
