"""A stage-wise OCP in the form the structured solvers work on: the inputs eliminated, the
states the only variables, a banded Hessian and linear limits.

Three properties of a :class:`~snaketutor.ocp.problem.StageOCP` make a small dedicated solver much
faster than a general NLP solver, and the paper's OCP (11)-(13) has all three:

1. **The inputs are eliminable** (the capability ``eliminable_inputs``). The kinematic model
   (3) is ``qdot = u + V_c,gen`` and one RK4 step of it is ``q_{j+1} = q_j + delta (u_j +
   V_c,gen)`` exactly, so ``u_j = (q_{j+1} - q_j) / delta - V_c,gen`` (the problem's
   ``eliminate``) and the planned states ``x = (q_1, ..., q_M)`` are the only variables: no
   equality constraints remain.
2. **The limits are linear.** The joint limits (11c) bound ``D theta_j``, the input limits
   (11d) bound the eliminated ``u_j``: every linear group becomes ``lo <= C x + d <= hi``
   with a constant ``C``, stacked as ``G x + h >= 0``.
3. **The cost is a sum of stage terms** ``delta L(q_j, u_j)`` (12a) that each couple only two
   consecutive states, plus ``E(q_M)`` (12b).

Hence the Hessian of the cost, and the barrier terms ``C^T Sigma C`` of the linear limits,
are block-tridiagonal with nx x nx blocks: a band matrix of half-bandwidth 2 nx - 1, which
:mod:`snaketutor.solvers.ipm` factorises with LAPACK's banded Cholesky.

Nonlinear groups (beyond the paper: the obstacles, whose rows keep every link clear of every
disc at the samples and along the motion between them) must read one interval, ``c(x_j,
x_{j+1}) >= 0``, or one state: each row then couples at most two consecutive states, like a
stage cost, and ``J^T Sigma J`` and the Hessian of ``z^T c`` stay inside the band
(:meth:`BandedOCP.nonlinear_terms`, :meth:`BandedOCP.nonlinear_band`).

References
----------
(3), (11), (12) in the paper.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg.blas import dsbmv
from scipy.linalg.lapack import dpbtrf, dpbtrs
from scipy.sparse import csr_matrix

from .._jit import JITUnavailableWarning, generated_code_here, jit_options
from .._validation import check_flag, check_instance
from ..ocp import StageOCP
from .options import folder_or_none
from .timing import NULL_TIMER

__all__ = ["BandedOCP", "Kernels", "BlockLayout"]


def _invoke(trigger) -> None:
    """Run one compiled CasADi evaluation (the callable a timer wraps as ``"casadi"``)."""
    trigger()


@dataclass(frozen=True)
class BlockLayout:
    """Where one group's rows sit among the structured solver's rows.

    Attributes
    ----------
    name : str
    start : int
        The first row of the group's block (in the linear limits, or in the nonlinear rows).
    rows : int
        Rows per stage.
    stages : tuple of int
    linear : bool
        A block of the linear limits (a lower and an upper row each) or of the nonlinear rows
        (``c >= 0``).
    """

    name: str
    start: int
    rows: int
    stages: tuple
    linear: bool

    @property
    def size(self) -> int:
        return self.rows * len(self.stages)


@dataclass(frozen=True)
class Kernels:
    """The callables an interior-point iteration spends its time in, wrapped by one timer
    (:mod:`snaketutor.solvers.timing`): what a profile reports and what a compiled Newton step
    would replace.

    ``evaluate(x, x0, p, gauss_newton=False) -> (f, grad, band)`` (``"assembly"``, its CasADi
    call ``"casadi"``), ``nonlinear_terms(x, z, x0, p_rows) -> (c, J, Hz)`` (its CasADi call
    ``"casadi"``), ``newton_matrix(band_h, sigma, J, sigma_rows, Hz) -> K`` (``"assembly"``),
    ``factor(K) -> (chol, info)`` (``"dpbtrf"``) and ``solve(chol, rhs) -> dx``
    (``"dpbtrs"``).
    """

    evaluate: object
    nonlinear_terms: object
    newton_matrix: object
    factor: object
    solve: object


def _dpbtrs(chol, rhs):
    return dpbtrs(chol, rhs, lower=1)[0]


def _dpbtrf(K):
    return dpbtrf(K, lower=1)


class BandedOCP:
    """A :class:`~snaketutor.ocp.problem.StageOCP` in its states ``x = (x_1, ..., x_M)`` only,
    with its
    band structure.

    Parameters
    ----------
    ocp : snaketutor.ocp.problem.StageOCP
        With the capability ``eliminable_inputs``; its linear groups become the limits
        ``G x + h >= 0``, its nonlinear groups (each reading one interval, or one state at
        the stages 1..M) the rows ``c(x) >= 0``.
    jit : bool
        Compile the stage functions with gcc (small code: one stage, evaluated M times).
    jit_cache : str, optional
        The compiled objects' cache (default ``snaketutor._jit.cache_dir()``).

    You may read ``ocp``, ``nq`` (the size of one state), ``M``, ``dt``, ``nx`` (variables,
    ``M nq``), ``kd`` (the half-bandwidth), ``C``, ``lo``, ``hi`` (the linear limits ``lo <= C x
    + d <= hi``), ``layout`` (group name -> :class:`BlockLayout`), ``m_nonlinear`` (nonlinear
    rows per interval) and :attr:`compiled`.
    """

    def __init__(self, ocp: StageOCP, *, jit: bool = False, jit_cache: str | None = None):
        check_instance("ocp", ocp, StageOCP, "a StageOCP (snaketutor.ocp; ShapeMPC(...).ocp)")
        jit, jit_cache = check_flag("jit", jit), folder_or_none("jit_cache", jit_cache)
        if not ocp.capabilities.eliminable_inputs:
            raise ValueError(f"the structured solver needs the inputs eliminable from the "
                             f"dynamics (an exact linear step such as the kinematic model "
                             f"(3)); {ocp.name} does not have them")
        self.ocp = ocp
        nq, M, dt = ocp.nx, ocp.M, ocp.dt
        self.nq, self.M, self.dt = nq, M, dt
        self.np = ocp.parameters[0].size                # the model's parameter block
        self.nx = nq * M
        self.kd = 2 * nq - 1                           # half-bandwidth of the Hessian
        qa, qb = ca.SX.sym("qa", nq), ca.SX.sym("qb", nq)
        vc = ca.SX.sym(ocp.parameters[0].symbol, self.np)
        u = ocp.eliminate(qa, qb, vc)                  # u_j eliminated through (11b)
        z = ca.vertcat(qa, qb)
        L = dt * ocp.stage_cost(qa, u, vc)             # delta L(q_j, u_j), (12a)
        H, g = ca.hessian(L, z)
        qN = ca.SX.sym("qN", nq)
        E_of = ocp.terminal_cost
        E = E_of(qN)                                   # (12b)
        HE, gE = ca.hessian(E, qN)
        tri = np.tril_indices(2 * nq)
        triE = np.tril_indices(nq)
        low = lambda A, t: ca.vertcat(*[ca.densify(A)[i, j] for i, j in zip(*t, strict=True)])  # noqa: E731
        # one stage, packed into one column (value, gradient, lower triangle of the Hessian)
        stage_exact = ca.Function("ipm_stage", [z, vc], [ca.vertcat(L, g, low(H, tri))])
        stage_cost = ca.Function("ipm_stage_cost", [z, vc], [L])
        term_exact = ca.Function("ipm_term", [qN], [ca.vertcat(E, gE, low(HE, triE))])
        stage_gn = term_gn = None
        if ocp.capabilities.least_squares:             # the Gauss-Newton model
            r = np.sqrt(dt) * ocp.stage_residual(qa, u, vc)
            J = ca.jacobian(r, z)
            rE = ocp.terminal_residual(qN)
            JE = ca.jacobian(rE, qN)
            stage_gn = ca.Function("ipm_stage_gn", [z, vc],
                                   [ca.vertcat(L, 2 * ca.mtimes(J.T, r),
                                               low(2 * ca.mtimes(J.T, J), tri))])
            term_gn = ca.Function("ipm_term_gn", [qN],
                                  [ca.vertcat(E, 2 * ca.mtimes(JE.T, rE),
                                              low(2 * ca.mtimes(JE.T, JE), triE))])
        XP = ca.MX.sym("xp", self.nx + nq + self.np)   # one input: (x, q_0, p) stacked
        X, q0, V = XP[:self.nx], XP[self.nx:self.nx + nq], XP[self.nx + nq:]
        Qs = ca.horzcat(q0, ca.reshape(X, nq, M))      # q_0 .. q_M as columns
        Zs = ca.vertcat(Qs[:, :M], Qs[:, 1:])
        Vs = ca.repmat(V, 1, M)
        self._opts = jit_options("shape_mpc_ipm", jit, jit_cache)

        self._index_maps(tri, triE)
        # the scatter of the stage pieces into (cost, gradient, lower band of the Hessian), as
        # one constant sparse matrix applied inside the (compiled) function
        n_out = 1 + self.nx + self._band_size
        rows = np.r_[np.zeros(len(self._f_src)), 1 + self._g_dst, 1 + self.nx + self._h_dst]
        cols = np.r_[self._f_src, self._g_src, self._h_src]
        n_in = M * (1 + 2 * nq + len(tri[0])) + 1 + nq + len(triE[0])
        scatter = ca.DM(ca.Sparsity.triplet(n_out, n_in, rows.astype(int).tolist(),
                                            cols.astype(int).tolist()), 1.0)

        def packed(stage, term, name):
            out = ca.vertcat(ca.vec(stage.map(M)(Zs, Vs)), term(Qs[:, M]))
            return ca.Function(name, [XP], [ca.densify(ca.mtimes(scatter, out))], self._opts)

        # built (and compiled) on first use: ipm needs "exact", the real-time iteration "gn"
        # and "cost"
        self._builders = {
            "exact": lambda: packed(stage_exact, term_exact, "ipm_eval"),
            "cost": lambda: ca.Function("ipm_cost", [XP], [ca.sum2(stage_cost.map(M)(Zs, Vs))
                                                          + E_of(Qs[:, M])], self._opts),
        }
        if stage_gn is not None:
            self._builders["gn"] = lambda: packed(stage_gn, term_gn, "ipm_eval_gn")
        self._xp = np.zeros(self.nx + nq + self.np)
        self._calls = {}
        self._elimination = ocp.eliminate.map(M)
        self.layout: dict[str, BlockLayout] = {}
        self._constraints(ocp)
        self._nonlinear_rows(ocp, tri)
        self._kernels = {}

    # -------------------------------------------------------------- scatter maps
    def _index_maps(self, tri, triE):
        """Where each entry of the packed evaluation goes: gradient entry or band position."""
        nq, M, kd = self.nq, self.M, self.kd
        ntri, ntriE = len(tri[0]), len(triE[0])
        per = 1 + 2 * nq + ntri                                      # one stage's column
        j = np.arange(M)[:, None]
        # stage j's local variable a (0..2nq-1) is x[(j-1) nq + a]; q_0 (j = 0, a < nq) is data
        gidx = (j - 1) * nq + np.arange(2 * nq)[None, :]
        gpos = j * per + 1 + np.arange(2 * nq)[None, :]
        keep = gidx >= 0
        off = (M - 1) * nq
        tail = M * per                                               # the terminal block
        self._g_src = np.r_[gpos[keep], tail + 1 + np.arange(nq)]
        self._g_dst = np.r_[gidx[keep], off + np.arange(nq)]
        rows = (j - 1) * nq + tri[0][None, :]                        # lower triangle
        cols = (j - 1) * nq + tri[1][None, :]
        hpos = j * per + 1 + 2 * nq + np.arange(ntri)[None, :]
        keep = (rows >= 0) & (cols >= 0)
        self._h_src = np.r_[hpos[keep], tail + 1 + nq + np.arange(ntriE)]
        self._h_dst = np.r_[((rows - cols) + (kd + 1) * cols)[keep],
                            (triE[0] - triE[1]) + (kd + 1) * (off + triE[1])]
        self._f_src = np.r_[j.ravel() * per, tail]
        self._band_size = (kd + 1) * self.nx

    def _constraints(self, ocp: StageOCP):
        """The linear groups as ``lo <= C x + d(q_0, p) <= hi``, C constant, group after group
        in declaration order (a state group's rows of x_j, an input group's bound on the
        eliminated u_j)."""
        nq, M = self.nq, self.M
        X = ca.SX.sym("x", self.nx)
        q0 = ca.SX.sym("q0", nq)
        vc = ca.SX.sym(ocp.parameters[0].symbol, self.np)
        Qs = ca.horzcat(q0, ca.reshape(X, nq, M))
        blocks, lo, hi, start = [], [], [], 0
        for g in ocp.groups:
            if not g.linear:
                continue
            if g.parameters:
                raise ValueError(f"the structured solver takes linear groups without "
                                 f"parameters; {g.name!r} reads {list(g.parameters)}")
            if g.kind == "state":
                if 0 in g.stages:
                    raise ValueError(f"group {g.name!r} constrains the measured state x_0")
                rows = [g.function(Qs[:, j]) for j in g.stages]
            elif g.kind == "input":                    # the eliminated u_j, (11b)
                rows = [ocp.eliminate(Qs[:, j], Qs[:, j + 1], vc) for j in g.stages]
            else:
                rows = [g.function(Qs[:, j], Qs[:, j + 1]) for j in g.stages]
            lower, upper = g.bounds(ocp.nu)
            blocks.extend(rows)
            lo.append(np.tile(lower, len(g.stages)))
            hi.append(np.tile(upper, len(g.stages)))
            self.layout[g.name] = BlockLayout(g.name, start, g.rows(ocp.nu), g.stages, True)
            start += g.rows(ocp.nu) * len(g.stages)
        c = ca.vertcat(*blocks)
        C = ca.jacobian(c, X)
        if not C.is_constant():
            raise ValueError("the structured solver needs linear constraints")
        self.C = np.asarray(ca.evalf(C), dtype=float)
        d = ca.substitute(c, X, ca.SX.zeros(self.nx))      # linear in (q_0, p)
        self._D = np.asarray(ca.evalf(ca.jacobian(d, ca.vertcat(q0, vc))), dtype=float)
        self.lo, self.hi = np.concatenate(lo), np.concatenate(hi)
        if not (np.all(np.isfinite(self.lo)) and np.all(np.isfinite(self.hi))):
            raise ValueError("the structured solver's linear limits must be finite on both "
                             "sides")
        # barrier contributions C^T diag(sigma) C, row by row, into the band
        bidx, coef, rowi = [], [], []
        for r in range(self.C.shape[0]):
            nz = np.nonzero(self.C[r])[0]
            for a in nz:
                for b in nz:
                    if a >= b:
                        bidx.append((a - b) + (self.kd + 1) * b)
                        coef.append(self.C[r, a] * self.C[r, b])
                        rowi.append(r)
        self._c_bidx, self._c_coef, self._c_row = np.array(bidx), np.array(coef), np.array(rowi)
        # the iterations work with the stacked limits G x + h >= 0, G = [C; -C] (sparse: two
        # nonzeros per row, so the products cost O(M); dense ones of this size also went
        # through multi-threaded BLAS), h = [d - lo; hi - d] = H_p (q_0, p) + h_0
        G = np.vstack([self.C, -self.C])
        self._G, self._Gt = csr_matrix(G), csr_matrix(G.T)
        self._Hp = np.vstack([self._D, -self._D])
        self._h0 = np.concatenate([-self.lo, self.hi])

    def _nonlinear_rows(self, ocp: StageOCP, tri):
        """The nonlinear groups, ``c(x_j, x_{j+1}) >= 0`` for the intervals j = 0..M-1 (a state
        group's rows of x_{j+1}), concatenated per interval in declaration order.

        Each row depends on at most TWO consecutive states, as a stage cost does, so its
        Jacobian has one ``m x 2 nq`` block per interval, and ``J^T Sigma J`` and the Hessian
        of ``z^T c`` add ``2 nq``-square blocks that straddle two diagonal blocks: inside the
        band, whose half-bandwidth 2 nq - 1 they keep. The rows of interval 0 depend on the
        measured q_0, which is data.
        """
        nq, M = self.nq, self.M
        groups = [g for g in ocp.groups if not g.linear]
        names = [b.name for b in ocp.parameters if any(b.name in g.parameters for g in groups)]
        self.row_parameters = tuple(names)
        """The parameter blocks the nonlinear rows read (in the problem's order)."""
        sizes = [ocp.parameter(b).size for b in names]
        self.m_nonlinear = 0
        """Nonlinear rows per interval (0 without nonlinear groups)."""
        za = ca.SX.sym("za", 2 * nq)
        n_pr = sum(sizes)
        beta = ca.SX.sym("beta", n_pr) if n_pr != 1 else ca.SX.sym("beta")
        offsets = np.cumsum([0] + sizes)
        value = {b: beta[int(offsets[i]):int(offsets[i + 1])] if n_pr != 1 else beta
                 for i, b in enumerate(names)}
        parts, start = [], 0
        for g in groups:
            wanted = set(range(M)) if g.kind == "interval" else set(range(1, M + 1))
            if g.kind == "input" or set(g.stages) != wanted:
                raise ValueError(f"the structured solver takes nonlinear groups that read "
                                 f"every interval or every state x_1..x_M; {g.name!r} is a "
                                 f"{g.kind} group at stages {list(g.stages)[:5]}...")
            extra = [value[b] for b in g.parameters]
            c = (g.function(za[:nq], za[nq:], *extra) if g.kind == "interval"
                 else g.function(za[nq:], *extra))
            parts.append(c)
            rows = int(c.shape[0])
            stages = tuple(range(M)) if g.kind == "interval" else tuple(range(1, M + 1))
            self.layout[g.name] = BlockLayout(g.name, start, rows, stages, False)
            start += rows
        self.m_nonlinear = start
        if not self.m_nonlinear:
            return
        mo = self.m_nonlinear
        zc = ca.SX.sym("z", mo)
        c = ca.vertcat(*parts)
        Hz = ca.densify(ca.hessian(ca.dot(zc, c), za)[0])
        low = ca.vertcat(*[Hz[i, j] for i, j in zip(*tri, strict=True)])
        stage = ca.Function("ipm_obstacle_stage", [za, zc, beta],
                            [ca.vertcat(c, ca.vec(ca.densify(ca.jacobian(c, za))), low)])
        XZ = ca.MX.sym("xz", self.nx + mo * M + nq + n_pr)   # (x, z, q_0, row parameters)
        X, Z = XZ[:self.nx], XZ[self.nx:self.nx + mo * M]
        q0 = XZ[self.nx + mo * M:self.nx + mo * M + nq]
        b = XZ[-1] if n_pr == 1 else XZ[self.nx + mo * M + nq:]
        Qs = ca.horzcat(q0, ca.reshape(X, nq, M))
        out = stage.map(M)(ca.vertcat(Qs[:, :M], Qs[:, 1:]), ca.reshape(Z, mo, M),
                           ca.repmat(b, 1, M))
        self._builders["nonlinear"] = lambda: ca.Function(
            "ipm_obstacles", [XZ], [ca.vec(ca.densify(out))], self._opts)
        self._xz = np.zeros(XZ.numel())
        self._n_pr = n_pr
        # stage j's local variable a (0..2nq-1) is x[(j-1) nq + a]; q_0 (j = 0) is data
        j = np.arange(M)[:, None]
        rows = (j - 1) * nq + tri[0][None, :]
        cols = (j - 1) * nq + tri[1][None, :]
        self._o_keep = ((rows >= 0) & (cols >= 0)).ravel()
        self._o_bidx = ((rows - cols) + (self.kd + 1) * cols).ravel()[self._o_keep]
        self._o_tri = tri

    # -------------------------------------------------------------- building
    def _build(self, key):
        try:
            with generated_code_here(self._opts):  # refused cached objects reported
                return self._builders[key]()
        except RuntimeError as err:
            if not self._opts:
                raise
            # gcc exists but the compiled code cannot be built or loaded here
            warnings.warn(f"JIT compilation failed ({str(err).splitlines()[-1][:200]}); "
                          "the structured solver's functions are interpreted instead "
                          "(same results, slower)", JITUnavailableWarning, stacklevel=4)
            self._opts = {}
            return self._builders[key]()

    def prepare(self, *keys) -> None:
        """Build (and compile, with ``jit``) the evaluations named: ``"exact"`` (cost,
        gradient, exact Hessian), ``"gn"`` (the same with the Gauss-Newton Hessian),
        ``"cost"``, ``"nonlinear"`` (the nonlinear rows; nothing without them)."""
        for key in keys:
            if key in self._calls or (key == "nonlinear" and not self.m_nonlinear):
                continue
            if key not in self._builders:
                raise ValueError(f"{self.ocp.name} has no {key!r} evaluation")
            fun = self._build(key)
            out = np.zeros(fun.size1_out(0))
            buf, trigger = fun.buffer()      # zero-copy: CasADi reads and writes these arrays
            buf.set_arg(0, memoryview(self._xz if key == "nonlinear" else self._xp))
            buf.set_res(0, memoryview(out))
            self._calls[key] = (fun, buf, trigger, out)

    @property
    def compiled(self) -> bool:
        """Whether the evaluations run as compiled code (False after a failed compilation)."""
        return bool(self._opts)

    # -------------------------------------------------------------- the kernels
    def kernels(self, timer=NULL_TIMER) -> Kernels:
        """The iteration's callables wrapped by ``timer`` (built once per timer)."""
        key = id(timer)
        if key in self._kernels and self._kernels[key][0] is timer:
            return self._kernels[key][1]
        run = timer.wrap("casadi", _invoke)

        def evaluate(x, q0, p, gauss_newton=False):
            out = self._call("gn" if gauss_newton else "exact", x, q0, p, run)
            nx = self.nx
            return float(out[0]), out[1:1 + nx].copy(), out[1 + nx:].copy()

        def nonlinear_terms(x, z, q0, p_rows):
            return self._nonlinear_terms(x, z, q0, p_rows, run)

        kernels = Kernels(timer.wrap("assembly", evaluate), nonlinear_terms,
                          timer.wrap("assembly", self._newton_matrix),
                          timer.wrap("dpbtrf", _dpbtrf), timer.wrap("dpbtrs", _dpbtrs))
        self._kernels[key] = (timer, kernels)
        return kernels

    def _call(self, key, x, q0, p, run=_invoke) -> np.ndarray:
        if key not in self._calls:
            self.prepare(key)
        xp, nx = self._xp, self.nx
        xp[:nx] = x
        xp[nx:nx + self.nq] = q0
        xp[nx + self.nq:] = p
        _, _, trigger, out = self._calls[key]
        run(trigger)
        return out

    def _nonlinear_terms(self, x, z, q0, p_rows, run=_invoke):
        if "nonlinear" not in self._calls:
            self.prepare("nonlinear")
        fun, buf, trigger, out = self._calls["nonlinear"]
        nx, mo, nq, M = self.nx, self.m_nonlinear, self.nq, self.M
        self._xz[:nx] = x
        self._xz[nx:nx + mo * M] = z
        self._xz[nx + mo * M:nx + mo * M + nq] = q0
        self._xz[nx + mo * M + nq:] = p_rows
        run(trigger)
        per = out.reshape(M, -1)
        c = per[:, :mo].ravel()
        J = per[:, mo:mo + 2 * mo * nq].reshape(M, 2 * nq, mo).transpose(0, 2, 1)
        return c, J, per[:, mo + 2 * mo * nq:]

    def _newton_matrix(self, band_h, sig_lin, J=None, sig_rows=None, Hz=None):
        """The Newton matrix ``H + C^T Sigma C (+ J^T Sigma J - sum z Hess c)`` as LAPACK's
        band storage (kd + 1, nx)."""
        K = band_h + self.barrier_band(sig_lin)
        if J is not None:     # J^T Sigma J - sum z Hess c: blocks of two stages, inside the band
            K += self.nonlinear_band(J, sig_rows, Hz)
        return K.reshape(self.kd + 1, self.nx, order="F")

    # -------------------------------------------------------------- evaluation
    def evaluate(self, x, q0, p, gauss_newton: bool = False):
        """Cost, gradient and lower band of the Hessian (exact, or Gauss-Newton) at ``x``."""
        return self.kernels().evaluate(x, q0, p, gauss_newton)

    def cost(self, x, q0, p) -> float:
        """The cost (11a) of the plan ``x`` from ``q0``."""
        return float(self._call("cost", x, q0, p)[0])

    def nonlinear_terms(self, x, z, q0, p_rows=None):
        """The nonlinear rows at ``x`` (from the measured ``q0``; ``p_rows`` the values of
        ``row_parameters``) with their multipliers ``z`` (shape (M m,)): ``c`` (M m,), the
        Jacobian blocks (M, m, 2 nq) with respect to ``(q_j, q_{j+1})`` and the lower
        triangles of ``sum_k z_k Hess c_k`` per interval (M, 2nq (2nq + 1) / 2)."""
        return self._nonlinear_terms(x, z, q0, self.row_defaults() if p_rows is None
                                     else np.atleast_1d(np.asarray(p_rows, dtype=float)))

    def nonlinear_band(self, J, sigma, Hz) -> np.ndarray:
        """``J^T diag(sigma) J - sum_k z_k Hess c_k`` of the nonlinear rows as a lower band
        (like the Hessian's): each interval's ``2 nq``-square block added where it belongs."""
        JSJ = np.matmul(J.transpose(0, 2, 1), J * sigma.reshape(J.shape[:2] + (1,)))
        values = (JSJ[:, self._o_tri[0], self._o_tri[1]] - Hz).ravel()[self._o_keep]
        return np.bincount(self._o_bidx, values, minlength=self._band_size)

    def nonlinear_matvec(self, J, v) -> np.ndarray:
        """``J v`` of the nonlinear rows' Jacobian (v of length nx; q_0 is data, its part 0)."""
        nq = self.nq
        V = v.reshape(self.M, nq, 1)
        out = np.matmul(J[:, :, nq:], V)
        out[1:] += np.matmul(J[1:, :, :nq], V[:-1])
        return out.ravel()

    def nonlinear_rmatvec(self, J, w) -> np.ndarray:
        """``J^T w`` of the nonlinear rows' Jacobian (w of length M m)."""
        nq = self.nq
        W = w.reshape(self.M, 1, -1)
        out = np.matmul(W, J[:, :, nq:])
        out[:-1] += np.matmul(W[1:], J[1:, :, :nq])
        return out.ravel()

    def row_values(self, p) -> np.ndarray:
        """The values of ``row_parameters`` in the parameter vector ``p`` (all blocks)."""
        if not self.row_parameters:
            return np.zeros(0)
        return np.concatenate([np.asarray(p, dtype=float)[self.ocp.parameter_slice(b)]
                               for b in self.row_parameters])

    def row_defaults(self) -> np.ndarray:
        """The defaults of ``row_parameters`` (e.g. no tightening)."""
        parts = [np.asarray(self.ocp.parameter(b).default, dtype=float)
                 for b in self.row_parameters]
        return np.concatenate(parts) if parts else np.zeros(0)

    def model_parameter(self, p) -> np.ndarray:
        """The model's block (the first) of the parameter vector ``p``."""
        return np.asarray(p, dtype=float)[self.ocp.parameter_slice(self.ocp.parameters[0].name)]

    # -------------------------------------------------------------- the linear limits
    def offsets(self, q0, p) -> np.ndarray:
        """d(q_0, p) of the constraints ``lo <= C x + d <= hi``."""
        return self._D @ np.concatenate((q0, p))

    @property
    def G(self):
        """The stacked limits' matrix ``G = [C; -C]`` of ``G x + h >= 0`` (sparse)."""
        return self._G

    @property
    def Gt(self):
        """``G`` transposed (sparse)."""
        return self._Gt

    @property
    def n_limits(self) -> int:
        """Rows of ``G``: every linear limit twice, lower then upper."""
        return 2 * self.lo.size

    def limit_offsets(self, q0, p) -> np.ndarray:
        """``h(q_0, p) = [d - lo; hi - d]`` of the stacked limits ``G x + h >= 0``."""
        return self._Hp @ np.concatenate((q0, p)) + self._h0

    def barrier_band(self, sigma) -> np.ndarray:
        """``C^T diag(sigma) C`` (one weight per row of C) as a lower band, like the Hessian."""
        return np.bincount(self._c_bidx, self._c_coef * sigma[self._c_row],
                           minlength=self._band_size)

    def band_matvec(self, band, v) -> np.ndarray:
        """``H v`` for the symmetric band matrix ``H`` stored as its lower band."""
        return dsbmv(self.kd, 1.0, band.reshape(self.kd + 1, self.nx, order="F"), v, lower=1)

    # -------------------------------------------------------------- plan <-> x
    def to_x(self, qs) -> np.ndarray:
        """The variables ``x = (q_1, ..., q_M)`` of a plan ``qs`` (shape (M+1, nq))."""
        return np.asarray(qs[1:], dtype=float).ravel()

    def to_plan(self, x, q0, p):
        """The plan ``(q_0..q_M, u_0..u_{M-1})`` of ``x``, the inputs from the dynamics solved
        for them (the problem's ``eliminate``, e.g. ``u_j = (q_{j+1} - q_j) / delta -
        V_c,gen``)."""
        qs = np.vstack([q0, x.reshape(self.M, self.nq)])
        p = np.asarray(p, dtype=float)
        us = np.asarray(self._elimination(qs[:-1].T, qs[1:].T,
                                          np.repeat(p[:, None], self.M, axis=1))).T
        return qs, us

    # -------------------------------------------------------------- multipliers
    @property
    def n_rows(self) -> int:
        """Rows of the multiplier vector ``z``: the limits (lower, then upper), then the
        nonlinear rows."""
        return self.n_limits + self.m_nonlinear * self.M

    def group_multipliers(self, z, name: str) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` multipliers (>= 0) of group ``name`` in ``z``, each of shape
        (stages, rows)."""
        block = self.layout.get(name)
        if block is None:
            raise KeyError(f"no constraint group {name!r} in the structured solver's rows; "
                           f"there are {sorted(self.layout)}")
        z = np.asarray(z, dtype=float)
        shape = (len(block.stages), block.rows)
        if block.linear:
            m = self.lo.size
            lower = z[block.start:block.start + block.size]
            upper = z[m + block.start:m + block.start + block.size]
            return lower.reshape(shape), upper.reshape(shape)
        mo = self.m_nonlinear
        rows = z[self.n_limits:].reshape(self.M, mo)[:, block.start:block.start + block.rows]
        return rows.copy(), np.zeros(shape)

    def shift_duals(self, z):
        """Shift multipliers (lower limits, then upper, then the nonlinear rows) one stage
        forward, like the plan (each group's last stage repeated)."""
        m = self.lo.size
        z = np.array(z, dtype=float)
        for half in (z[:m], z[m:2 * m]):                 # views: shifted in place
            for b in self.layout.values():
                if b.linear and len(b.stages) > 1:
                    s, r = b.start, b.rows
                    half[s:s + b.size - r] = half[s + r:s + b.size].copy()
        if self.m_nonlinear:
            rows = z[2 * m:]
            rows[:-self.m_nonlinear] = rows[self.m_nonlinear:].copy()
        return z

    def multipliers_from(self, multipliers) -> np.ndarray:
        """``z`` in this problem's rows from multipliers read by group (any object with
        ``lower(name)`` and ``upper(name)``, e.g. an nlpsol solve's), to warm-start the
        structured interior point from a converged general solve."""
        linear = [b for b in self.layout.values() if b.linear]
        lower = [np.asarray(multipliers.lower(b.name)).ravel() for b in linear]
        upper = [np.asarray(multipliers.upper(b.name)).ravel() for b in linear]
        rows = [np.asarray(multipliers.lower(b.name)) for b in self.layout.values()
                if not b.linear]
        out = [*lower, *upper]
        if rows:
            out.append(np.hstack(rows).ravel())
        return np.concatenate(out)
