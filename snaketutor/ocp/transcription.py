"""The horizon written once: a :class:`~snaketutor.ocp.problem.StageOCP` as one NLP.

:func:`walk_horizon` is the only place where the stages of a problem are laid out: stage by
stage, the dynamics' rows of stage j first, then (stage 0) the initial state, then the stage's
groups in declaration order (a state group's rows of x_j, an interval group's rows of x_j and
``x_{j+1} = F(x_j, u_j, p)``, an input group's bound on u_j), then the stage's cost
``dt L(x_j, u_j, p)``; last the state groups of x_M and ``E(x_M)``. This is the layout that
structure-exploiting solvers need (fatrop requires each stage's dynamics first) and the one
that every transcription shares: :class:`Transcription` (CasADi's ``nlpsol``: ipopt, fatrop,
SQP, the real-time iteration's QPs) and the Opti back-end walk the same horizon.

:class:`Transcription` interleaves the variables, ``w = (x_0, u_0, ..., x_{M-1}, u_{M-1},
x_M)``, and knows where each group's rows are (:class:`GroupRows`), so that multipliers are
read by group and shifted stage by stage for a warm start.

References
----------
(11) in the paper; Vanroye et al. (2023) for fatrop's stage-wise layout.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .problem import DYNAMICS, INITIAL_STATE, StageOCP

__all__ = ["walk_horizon", "GroupRows", "Transcription", "transcribe"]


def walk_horizon(ocp: StageOCP, X, U, x0, blocks: dict, *, rows: Callable, cost: Callable,
                 bound: Callable | None = None, stage: Callable | None = None,
                 stagewise: bool = False) -> None:
    """Lay out the horizon of ``ocp`` once, in the one order every transcription uses.

    Parameters
    ----------
    ocp : StageOCP
    X, U : sequences of symbols
        The states x_0..x_M and the inputs u_0..u_{M-1} (SX, MX or Opti variables).
    x0 : symbol
        The measured state.
    blocks : dict of str to symbol
        The parameter blocks by name (the first one is the model's ``p``).
    rows : callable
        ``rows(group, j, expr, lower, upper, equality, sides)`` receives every row block;
        ``sides`` is ``(lhs, rhs)`` of an equality (``expr = lhs - rhs``), None otherwise.
    cost : callable
        ``cost(expr)`` receives ``dt L(x_j, u_j, p)`` for j = 0..M-1, then ``E(x_M)``.
    bound : callable, optional
        ``bound(group, j, lower, upper)`` receives the input groups' simple bounds on u_j;
        without it they go to ``rows`` as rows ``u_j`` (as fatrop and Opti need them).
    stage : callable, optional
        ``stage(j)`` is called before stage j's rows (j = 0..M; M for the last state).
    stagewise : bool
        An interval group's rows read ``x_{j+1}`` as ``F(x_j, u_j, p)``, a function of the
        stage's own variables (fatrop needs every row of a stage so); otherwise they read the
        state variable ``x_{j+1}`` (the same rows where the dynamics hold, and simpler
        derivatives).
    """
    p = blocks[ocp.parameters[0].name]
    F, L, E = ocp.dynamics, ocp.stage_cost, ocp.terminal_cost
    M = ocp.M
    at = [frozenset(g.stages) for g in ocp.groups]
    for j in range(M):
        if stage is not None:
            stage(j)
        x_next = F(X[j], U[j], p)
        rows(DYNAMICS, j, X[j + 1] - x_next, 0.0, 0.0, True, (X[j + 1], x_next))   # (11b)
        if j == 0:
            rows(INITIAL_STATE, 0, X[0] - x0, 0.0, 0.0, True, (X[0], x0))          # (11e)
        for g, stages in zip(ocp.groups, at, strict=True):
            if j not in stages:
                continue
            extra = [blocks[b] for b in g.parameters]
            if g.kind == "state":
                rows(g.name, j, g.function(X[j], *extra), g.lower, g.upper, False, None)
            elif g.kind == "interval":
                end = x_next if stagewise else X[j + 1]
                rows(g.name, j, g.function(X[j], end, *extra), g.lower, g.upper, False, None)
            elif bound is not None:
                bound(g.name, j, g.lower, g.upper)
            else:
                rows(g.name, j, U[j], g.lower, g.upper, False, None)
        cost(ocp.dt * L(X[j], U[j], p))                                               # (11a)
    if stage is not None:
        stage(M)
    for g, stages in zip(ocp.groups, at, strict=True):
        if g.kind == "state" and M in stages:
            extra = [blocks[b] for b in g.parameters]
            rows(g.name, M, g.function(X[M], *extra), g.lower, g.upper, False, None)
    cost(E(X[M]))                                                                    # E


@dataclass(frozen=True)
class GroupRows:
    """Where one group's rows are in a transcription.

    Attributes
    ----------
    name : str
    where : {"g", "x"}
        In the constraint vector g, or (simple bounds) in the variables w.
    stages : tuple of int
    index : tuple of ndarray
        ``index[i]``: the positions (in g or w) of the rows of stage ``stages[i]``.
    """

    name: str
    where: str
    stages: tuple
    index: tuple

    @property
    def all(self) -> np.ndarray:
        """Every position, stage after stage."""
        return np.concatenate(self.index) if self.index else np.zeros(0, dtype=int)


class Transcription:
    """A :class:`~snaketutor.ocp.problem.StageOCP` as one NLP on SX (CasADi ``nlpsol``).

    The variables are interleaved, ``w = (x_0, u_0, x_1, u_1, ..., x_{M-1}, u_{M-1}, x_M)``;
    the parameters are ``(x(t), p_1, p_2, ...)``, the measured state and the problem's
    parameter blocks in order; the rows are laid out by :func:`walk_horizon`. With
    ``bounds_in_g`` the input groups are rows of g (fatrop), otherwise simple bounds on w.

    You may read ``ocp``, ``nlp`` (the dict for ``casadi.nlpsol``), ``lbx``, ``ubx``,
    ``lbg``, ``ubg``, ``equality`` (per row of g), ``rows`` (group name ->
    :class:`GroupRows`, ``"dynamics"`` and ``"initial_state"`` included) and ``bounds_in_g``.
    """

    def __init__(self, ocp: StageOCP, *, bounds_in_g: bool = False):
        self.ocp, self.bounds_in_g = ocp, bounds_in_g
        nx, nu, M = ocp.nx, ocp.nu, ocp.M
        x0 = ca.SX.sym(f"{ocp.x_symbol}_meas", nx)
        blocks = {prm.name: ca.SX.sym(prm.symbol, prm.size) for prm in ocp.parameters}
        X = [ca.SX.sym(f"{ocp.x_symbol}_{j}", nx) for j in range(M + 1)]
        U = [ca.SX.sym(f"{ocp.u_symbol}_{j}", nu) for j in range(M)]
        w, g, lbg, ubg, equality = [], [], [], [], []
        where: dict[str, list] = {}
        self.stride = nx + nu
        lbx = np.full(M * self.stride + nx, -np.inf)
        ubx = np.full(M * self.stride + nx, np.inf)
        pos = 0
        J = 0

        def rows(name, j, expr, lo, hi, eq, sides):
            nonlocal pos
            size = expr.shape[0]
            g.append(expr)
            lbg.extend(np.broadcast_to(lo, size))
            ubg.extend(np.broadcast_to(hi, size))
            equality.extend([eq] * size)
            where.setdefault(name, ("g", [], []))
            where[name][1].append(j)
            where[name][2].append(np.arange(pos, pos + size))
            pos += size

        def bound(name, j, lo, hi):
            start = j * self.stride + nx
            idx = np.arange(start, start + nu)
            lbx[idx] = np.broadcast_to(lo, nu)
            ubx[idx] = np.broadcast_to(hi, nu)
            where.setdefault(name, ("x", [], []))
            where[name][1].append(j)
            where[name][2].append(idx)

        def add_cost(expr):
            nonlocal J
            J += expr

        def stage(j):
            w.append(X[j])
            if j < M:
                w.append(U[j])

        walk_horizon(ocp, X, U, x0, blocks, rows=rows, cost=add_cost, stage=stage,
                     bound=None if bounds_in_g else bound, stagewise=bounds_in_g)
        p = ca.vertcat(x0, *[blocks[prm.name] for prm in ocp.parameters])
        # common subexpressions merged: an interval's rows and the next one's may share terms
        # (the obstacle rows: the distances at the sample between them)
        self.nlp = {"x": ca.vertcat(*w), "p": p, "f": J, "g": ca.cse(ca.vertcat(*g))}
        self.lbx, self.ubx = lbx, ubx
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.equality = equality
        self.rows = {name: GroupRows(name, kind, tuple(stages), tuple(index))
                     for name, (kind, stages, index) in where.items()}

    # ------------------------------------------------------------------ w <-> (x, u)
    def pack(self, xs, us) -> np.ndarray:
        """``w`` from the states (M+1, nx) and the inputs (M, nu)."""
        nx, M, stride = self.ocp.nx, self.ocp.M, self.stride
        w = np.empty(M * stride + nx)
        blocks = w[: M * stride].reshape(M, stride)
        blocks[:, :nx] = xs[:M]
        blocks[:, nx:] = us
        w[M * stride:] = xs[M]
        return w

    def unpack(self, w) -> tuple[np.ndarray, np.ndarray]:
        """The states (M+1, nx) and the inputs (M, nu) of ``w``."""
        nx, M, stride = self.ocp.nx, self.ocp.M, self.stride
        w = np.asarray(w, dtype=float).ravel()
        blocks = w[: M * stride].reshape(M, stride)
        return np.vstack([blocks[:, :nx], w[M * stride:][None, :]]), blocks[:, nx:].copy()

    def arguments(self, x0, p, x_guess, u_guess) -> dict:
        """The arguments of an ``nlpsol`` call: the measured state, the parameter vector
        (:meth:`~snaketutor.ocp.problem.StageOCP.parameter_vector`) and a guess."""
        return dict(x0=self.pack(x_guess, u_guess), p=np.r_[x0, p], lbg=self.lbg,
                    ubg=self.ubg, lbx=self.lbx, ubx=self.ubx)

    # ------------------------------------------------------------------ multipliers
    def shift_dual(self, lam_g, lam_x) -> tuple[np.ndarray, np.ndarray]:
        """The multipliers shifted by one stage, like the primal plan (each group's last
        stage repeated; the initial state's kept)."""
        lam_g = np.array(lam_g, dtype=float).ravel()
        lam_x = np.array(lam_x, dtype=float).ravel()
        new_g = lam_g.copy()
        for name, r in self.rows.items():
            if r.where != "g" or name == INITIAL_STATE:
                continue
            for j in range(len(r.index) - 1):
                new_g[r.index[j]] = lam_g[r.index[j + 1]]
        M, stride = self.ocp.M, self.stride
        new_x = lam_x.copy()
        new_x[: M * stride].reshape(M, stride)[:-1] = lam_x[: M * stride].reshape(M, stride)[1:]
        return new_g, new_x

    def group_multipliers(self, lam_g, lam_x, name: str) -> np.ndarray:
        """The signed multipliers of group ``name`` (CasADi's convention: > 0 where the
        upper bound is active, < 0 the lower), shape (stages, rows)."""
        r = self.rows.get(name)
        if r is None:
            raise KeyError(f"no constraint group {name!r}; there are {sorted(self.rows)}")
        lam = np.asarray(lam_g if r.where == "g" else lam_x, dtype=float).ravel()
        return np.array([lam[idx] for idx in r.index])

    # ------------------------------------------------------------------ the QPs of RTI
    def residual(self) -> ca.SX:
        """The least-squares residual of the whole cost in ``w`` and the parameters:
        ``(sqrt(dt) r_L(x_j, u_j, p), ..., r_E(x_M))`` (the cost is its squared norm)."""
        ocp = self.ocp
        if ocp.stage_residual is None or ocp.terminal_residual is None:
            raise ValueError(f"{ocp.name} has no least-squares form of its cost")
        nx, M, stride = ocp.nx, ocp.M, self.stride
        w, p = self.nlp["x"], self.nlp["p"]
        block = ocp.parameter_slice(ocp.parameters[0].name)
        p0 = p[nx + block.start:nx + block.stop]
        res = [ocp.stage_residual(w[j * stride:j * stride + nx],
                                  w[j * stride + nx:(j + 1) * stride], p0) for j in range(M)]
        return ca.vertcat(*[math.sqrt(ocp.dt) * rj for rj in res],
                          ocp.terminal_residual(w[M * stride:]))

    def stage_rows(self) -> list[int]:
        """Rows of g per stage 0..M other than the dynamics (HPIPM's ``ng``)."""
        counts = [0] * (self.ocp.M + 1)
        for name, r in self.rows.items():
            if r.where != "g" or name == DYNAMICS:
                continue
            for j, idx in zip(r.stages, r.index, strict=True):
                counts[j] += len(idx)
        return counts


def transcribe(ocp: StageOCP, *, bounds_in_g: bool = False) -> Transcription:
    """``ocp`` as one NLP (:class:`Transcription`), built once per problem and layout and
    shared by every solver of the problem (kept in ``ocp.transcriptions``).

    Examples
    --------
    >>> from snaketutor.mpc import ShapeMPC
    >>> from snaketutor.paths import Line
    >>> ocp = ShapeMPC(Line(0.0), horizon=0.3, dt=0.1).ocp
    >>> transcribe(ocp) is transcribe(ocp), transcribe(ocp, bounds_in_g=True).bounds_in_g
    (True, True)
    """
    if bounds_in_g not in ocp.transcriptions:
        ocp.transcriptions[bounds_in_g] = Transcription(ocp, bounds_in_g=bounds_in_g)
    return ocp.transcriptions[bounds_in_g]
