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

from ..ocp import walk_horizon
from .base import Backend, Solution, SolveRequest, SolveStatus
from .nlpsol import (
    NLPSOL_PARTS,
    ipopt_message,
    ipopt_options,
    ipopt_succeeded,
    nlpsol_timings,
)

__all__ = ["OptiBackend"]


class OptiBackend(Backend):
    """CasADi Opti + ipopt, declared stage by stage through the problem's one walk over the
    horizon (:func:`snaketutor.ocp.transcription.walk_horizon`).

    Parameters
    ----------
    problem : snaketutor.ocp.problem.StageOCP
        Linear groups only (Opti here takes no obstacle rows).
    options : SolverOptions
    expand : bool
        Expand the MX graph to SX before ipopt sees it (faster function evaluations).
    warm_start : bool
        Start from the guess handed in (the shifted plan); otherwise from the cold guess.
    name : str
    jit : bool
        Ignored: Opti's functions are never compiled here.
    """

    timing_parts = NLPSOL_PARTS

    def __init__(self, problem, options, *, expand: bool, warm_start: bool, name: str,
                 jit: bool = False):
        super().__init__(problem, options, name=name, jit=False)
        self.expand, self.warm_start = expand, warm_start
        opti = ca.Opti()
        x0 = opti.parameter(problem.nx)
        blocks = {prm.name: opti.parameter(prm.size) for prm in problem.parameters}
        Xv = [opti.variable(problem.nx) for _ in range(problem.M + 1)]
        Uv = [opti.variable(problem.nu) for _ in range(problem.M)]
        terms = []

        def rows(name, j, expr, lo, hi, eq, sides):
            if eq:
                opti.subject_to(sides[0] == sides[1])                     # (11b), (11e)
            else:                                                          # (11c), (11d)
                opti.subject_to(opti.bounded(_bound(lo), expr, _bound(hi)))

        walk_horizon(problem, Xv, Uv, x0, blocks, rows=rows, cost=terms.append)
        cost = 0
        for term in terms:
            cost += term
        opti.minimize(cost)
        opti.solver("ipopt", {"expand": expand, "print_time": False, "error_on_fail": False},
                    ipopt_options(self.options))
        self.opti, self._x0, self._Xv, self._Uv = opti, x0, Xv, Uv
        self._blocks = [blocks[prm.name] for prm in problem.parameters]
        self._slices = [problem.parameter_slice(prm.name) for prm in problem.parameters]

    @property
    def view(self):
        return self.opti

    def solve(self, request: SolveRequest) -> Solution:
        opti = self.opti
        opti.set_value(self._x0, request.x0)
        for block, where in zip(self._blocks, self._slices, strict=True):
            opti.set_value(block, request.p[where])
        x_guess, u_guess = request.x_guess, request.u_guess
        if not self.warm_start:
            x_guess, u_guess = request.cold_guess
        for var, value in zip(self._Xv, x_guess, strict=True):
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
        qs = np.array([np.asarray(sol.value(v), dtype=float).ravel() for v in self._Xv])
        us = np.array([np.asarray(sol.value(v), dtype=float).ravel() for v in self._Uv])
        success = bool(stats.get("success", False)) and ipopt_succeeded(code)
        status = SolveStatus(success, "ipopt", code, ipopt_message(code, self.options.max_iter),
                             int(stats.get("iter_count", -1)), elapsed,
                             timings=nlpsol_timings(stats))
        return Solution(qs, us, float(sol.value(opti.f)), status)


def _bound(value):
    """A bound as Opti takes it: a float as it is, an array as a CasADi DM."""
    return value if np.ndim(value) == 0 else ca.DM(np.asarray(value, dtype=float))
