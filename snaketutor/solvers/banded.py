"""The OCP (11)-(13) in the form the structured solvers work on: the inputs eliminated, the
configurations the only variables, a banded Hessian and linear limits.

Three properties of the paper's OCP make a small dedicated solver much faster than a general
NLP solver:

1. **The dynamics are linear and exact.** The kinematic model (3) is ``qdot = u + V_c,gen``
   and one RK4 step of it is ``q_{j+1} = q_j + delta (u_j + V_c,gen)`` exactly. So the inputs can
   be eliminated, ``u_j = (q_{j+1} - q_j) / delta - V_c,gen``, and the planned configurations
   ``x = (q_1, ..., q_M)`` are the only variables: no equality constraints remain.
2. **All constraints are linear.** The joint limits (11c) bound ``D theta_j``, the input limits
   (11d) bound ``(q_{j+1} - q_j) / delta - V_c,gen``: ``lo <= C x + d <= hi`` with a constant
   ``C``, stacked as ``G x + h >= 0``.
3. **The cost is a sum of stage terms** ``delta L(q_j, u_j)`` (12a) that each couple only two
   consecutive configurations, plus ``E(q_M)`` (12b).

Hence the Hessian of the cost, and the barrier terms ``C^T Sigma C`` of the linear constraints,
are block-tridiagonal with (N+2) x (N+2) blocks: a band matrix of half-bandwidth 2(N+2) - 1,
which :mod:`snaketutor.solvers.ipm` factorises with LAPACK's banded Cholesky.

Beyond the paper, obstacle constraints ``c(q_j, q_{j+1}) >= 0`` (the OCP function
``"obstacle_constraints"`` of :class:`~snaketutor.mpc.ShapeMPC`: every link clears every disc
at the samples and along the motion between them) are nonlinear but each depends on TWO
consecutive configurations, like a stage cost: ``J^T Sigma J`` and the Hessian of ``z^T c``
stay inside the band (:meth:`BandedOCP.obstacle_terms`, :meth:`BandedOCP.obstacle_band`).

References
----------
(3), (11), (12) in the paper.
"""

from __future__ import annotations

import time
import warnings

import casadi as ca
import numpy as np
from scipy.linalg.blas import dsbmv
from scipy.sparse import csr_matrix

from .._jit import JITUnavailableWarning, generated_code_here, jit_options
from .base import LimitMultipliers, NLPMultipliers, check_problem

__all__ = ["BandedOCP", "check_linear_dynamics"]


def check_linear_dynamics(dynamics, nq: int, dt: float) -> None:
    """Assert that the model's RK4 step is ``q + dt (u + V_c,gen)`` (what elimination needs)."""
    rng = np.random.default_rng(0)
    q, u, vc = rng.standard_normal(nq), rng.standard_normal(nq), rng.standard_normal(2)
    expected = q + dt * (u + np.r_[vc, np.zeros(nq - 2)])
    got = np.asarray(dynamics(q, u, vc), dtype=float).ravel()
    if not np.allclose(got, expected, rtol=1e-12, atol=1e-12):
        raise ValueError("the structured solver needs the exact linear step "
                         "q_{j+1} = q_j + delta (u_j + V_c,gen) of the kinematic model (3); "
                         "this model's step differs")



def _run(trigger, timings) -> None:
    """Evaluate a compiled CasADi call; with ``timings`` (a dict), add its time to
    ``timings["casadi"]``."""
    if timings is None:
        trigger()
        return
    start = time.perf_counter()
    trigger()
    timings["casadi"] = timings.get("casadi", 0.0) + time.perf_counter() - start

class BandedOCP:
    """The OCP (11) in the configurations ``x = (q_1, ..., q_M)`` only, with its band structure.

    Parameters
    ----------
    functions : dict of casadi.Function
        The OCP's pieces built by :class:`snaketutor.mpc.ShapeMPC` (stage cost and residual,
        terminal cost and residual, dynamics).
    settings : snaketutor.mpc.MPCSettings
    jit : bool
        Compile the stage functions with gcc (small code: one stage, evaluated M times).
    """

    def __init__(self, functions, settings, *, jit: bool = False):
        check_problem(functions, settings)
        s = settings
        self.n, self.M, self.dt = s.n_links, s.steps, s.dt
        nq, M, dt = s.n_links + 2, s.steps, s.dt
        self.nq = nq
        check_linear_dynamics(functions["dynamics"], nq, dt)
        self.nx = nq * M
        self.kd = 2 * nq - 1                           # half-bandwidth of the Hessian
        qa, qb, vc = ca.SX.sym("qa", nq), ca.SX.sym("qb", nq), ca.SX.sym("vc", 2)
        cbar = ca.vertcat(vc, ca.SX.zeros(nq - 2))
        u = (qb - qa) / dt - cbar                      # u_j eliminated through (11b)
        z = ca.vertcat(qa, qb)
        L = dt * functions["stage_cost"](qa, u, vc)    # delta L(q_j, u_j), (12a)
        H, g = ca.hessian(L, z)
        r = np.sqrt(dt) * functions["stage_residual"](qa, u, vc)
        J = ca.jacobian(r, z)
        qN = ca.SX.sym("qN", nq)
        E_of = functions["terminal_cost"]
        E = E_of(qN)                                   # (12b)
        HE, gE = ca.hessian(E, qN)
        rE = functions["terminal_residual"](qN)
        JE = ca.jacobian(rE, qN)
        tri = np.tril_indices(2 * nq)
        triE = np.tril_indices(nq)
        low = lambda A, t: ca.vertcat(*[ca.densify(A)[i, j] for i, j in zip(*t, strict=True)])  # noqa: E731
        # one stage, packed into one column (value, gradient, lower triangle of the Hessian)
        stage_exact = ca.Function("ipm_stage", [z, vc], [ca.vertcat(L, g, low(H, tri))])
        stage_gn = ca.Function("ipm_stage_gn", [z, vc],
                               [ca.vertcat(L, 2 * ca.mtimes(J.T, r),
                                           low(2 * ca.mtimes(J.T, J), tri))])
        stage_cost = ca.Function("ipm_stage_cost", [z, vc], [L])
        term_exact = ca.Function("ipm_term", [qN], [ca.vertcat(E, gE, low(HE, triE))])
        term_gn = ca.Function("ipm_term_gn", [qN], [ca.vertcat(E, 2 * ca.mtimes(JE.T, rE),
                                                              low(2 * ca.mtimes(JE.T, JE), triE))])
        XP = ca.MX.sym("xp", self.nx + nq + 2)         # one input: (x, q_0, V_c) stacked
        X, q0, V = XP[:self.nx], XP[self.nx:self.nx + nq], XP[self.nx + nq:]
        Qs = ca.horzcat(q0, ca.reshape(X, nq, M))      # q_0 .. q_M as columns
        Z = ca.vertcat(Qs[:, :M], Qs[:, 1:])
        Vs = ca.repmat(V, 1, M)
        self._opts = jit_options("shape_mpc_ipm", jit, s.solver_options.jit_cache)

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
            out = ca.vertcat(ca.vec(stage.map(M)(Z, Vs)), term(Qs[:, M]))
            return ca.Function(name, [XP], [ca.densify(ca.mtimes(scatter, out))], self._opts)

        # built (and compiled) on first use: ipm needs "exact", the real-time iteration "gn"
        # and "cost"
        self._builders = {
            "exact": lambda: packed(stage_exact, term_exact, "ipm_eval"),
            "gn": lambda: packed(stage_gn, term_gn, "ipm_eval_gn"),
            "cost": lambda: ca.Function("ipm_cost", [XP], [ca.sum2(stage_cost.map(M)(Z, Vs))
                                                          + E_of(Qs[:, M])], self._opts),
        }
        self._xp = np.zeros(self.nx + nq + 2)
        self._calls = {}
        self._constraints(s)
        self._obstacle_rows(functions.get("obstacle_constraints"), tri)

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

    def _constraints(self, s):
        """(11c) and (11d) as ``lo <= C x + d(q_0, V_c) <= hi``, C constant."""
        nq, M, dt, n = self.nq, self.M, self.dt, self.n
        X = ca.SX.sym("x", self.nx)
        q0, vc = ca.SX.sym("q0", nq), ca.SX.sym("vc", 2)
        Qs = ca.horzcat(q0, ca.reshape(X, nq, M))
        cbar = ca.vertcat(vc, ca.SX.zeros(nq - 2))
        joint = [Qs[2:-1, j] - Qs[3:, j] for j in range(1, M + 1)]             # D theta_j, (11c)
        inputs = [(Qs[:, j + 1] - Qs[:, j]) / dt - cbar for j in range(M)]       # u_j, (11d)
        c = ca.vertcat(*joint, *inputs)
        C = ca.jacobian(c, X)
        if not C.is_constant():
            raise ValueError("the structured solver needs linear constraints")
        self.C = np.asarray(ca.evalf(C), dtype=float)
        d = ca.substitute(c, X, ca.SX.zeros(self.nx))      # linear in (q_0, V_c)
        self._D = np.asarray(ca.evalf(ca.jacobian(d, ca.vertcat(q0, vc))), dtype=float)
        self.n_joint = (n - 1) * M
        phi, umax = s.joint_limit, s.input_limits
        self.hi = np.r_[np.full(self.n_joint, phi), np.tile(umax, M)]
        self.lo = -self.hi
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
        # through multi-threaded BLAS), h = [d - lo; hi - d] = H_p (q_0, V_c) + h_0
        G = np.vstack([self.C, -self.C])
        self._G, self._Gt = csr_matrix(G), csr_matrix(G.T)
        self._Hp = np.vstack([self._D, -self._D])
        self._h0 = np.concatenate([-self.lo, self.hi])

    def _obstacle_rows(self, obstacles, tri):
        """Beyond the paper: the nonlinear constraints of the obstacles, ``c(q_j, q_{j+1}) >= 0``
        for the intervals j = 0..M-1 (the OCP function ``"obstacle_constraints"``: the sample
        q_{j+1} and the motion from q_j to it clear every disc by the margin).

        Each row depends on TWO consecutive configurations, as a stage cost does, so its
        Jacobian has one ``m_o x 2 (N+2)`` block per interval, and ``J^T Sigma J`` and the
        Hessian of ``z^T c`` add ``2 (N+2)``-square blocks that straddle two diagonal blocks:
        inside the band, whose half-bandwidth 2 (N+2) - 1 they keep. The rows of interval 0
        depend on the measured q_0, which is data.
        """
        self.m_obstacle = 0 if obstacles is None else int(obstacles.size1_out(0))
        """Obstacle rows per interval (0 without obstacles)."""
        if not self.m_obstacle:
            return
        nq, M, mo = self.nq, self.M, self.m_obstacle
        za, zc, beta = ca.SX.sym("za", 2 * nq), ca.SX.sym("z", mo), ca.SX.sym("beta")
        c = obstacles(za[:nq], za[nq:], beta)
        Hz = ca.densify(ca.hessian(ca.dot(zc, c), za)[0])
        low = ca.vertcat(*[Hz[i, j] for i, j in zip(*tri, strict=True)])
        stage = ca.Function("ipm_obstacle_stage", [za, zc, beta],
                            [ca.vertcat(c, ca.vec(ca.densify(ca.jacobian(c, za))), low)])
        XZ = ca.MX.sym("xz", self.nx + mo * M + nq + 1)   # (x, z, q_0, tightening)
        X, Z = XZ[:self.nx], XZ[self.nx:self.nx + mo * M]
        q0, b = XZ[self.nx + mo * M:-1], XZ[-1]
        Qs = ca.horzcat(q0, ca.reshape(X, nq, M))
        out = stage.map(M)(ca.vertcat(Qs[:, :M], Qs[:, 1:]), ca.reshape(Z, mo, M),
                           ca.repmat(b, 1, M))
        self._builders["obstacles"] = lambda: ca.Function(
            "ipm_obstacles", [XZ], [ca.vec(ca.densify(out))], self._opts)
        self._xz = np.zeros(XZ.numel())
        # stage j's local variable a (0..2nq-1) is x[(j-1) nq + a]; q_0 (j = 0) is data
        j = np.arange(M)[:, None]
        rows = (j - 1) * nq + tri[0][None, :]
        cols = (j - 1) * nq + tri[1][None, :]
        self._o_keep = ((rows >= 0) & (cols >= 0)).ravel()
        self._o_bidx = ((rows - cols) + (self.kd + 1) * cols).ravel()[self._o_keep]
        self._o_tri = tri

    def obstacle_terms(self, x, z, q0, tightening: float = 0.0, timings=None):
        """The obstacle rows at ``x`` (from the measured ``q0``, the margin tightened by
        ``tightening`` [m]) with their multipliers ``z`` (shape (M m_o,)): ``c`` (M m_o,), the
        Jacobian blocks (M, m_o, 2 (N+2)) with respect to ``(q_j, q_{j+1})`` and the lower
        triangles of ``sum_k z_k Hess c_k`` per interval (M, (2N+4)(2N+5)/2)."""
        if "obstacles" not in self._calls:
            self.prepare_obstacles()
        fun, buf, trigger, out = self._calls["obstacles"]
        nx, mo, nq, M = self.nx, self.m_obstacle, self.nq, self.M
        self._xz[:nx] = x
        self._xz[nx:nx + mo * M] = z
        self._xz[nx + mo * M:-1] = q0
        self._xz[-1] = tightening
        _run(trigger, timings)
        per = out.reshape(M, -1)
        c = per[:, :mo].ravel()
        J = per[:, mo:mo + 2 * mo * nq].reshape(M, 2 * nq, mo).transpose(0, 2, 1)
        return c, J, per[:, mo + 2 * mo * nq:]

    def prepare_obstacles(self) -> None:
        """Build (and compile, with ``jit``) the evaluation of the obstacle rows."""
        if "obstacles" in self._calls or not self.m_obstacle:
            return
        try:
            with generated_code_here(self._opts):
                fun = self._builders["obstacles"]()
        except RuntimeError as err:
            if not self._opts:
                raise
            warnings.warn(f"JIT compilation failed ({str(err).splitlines()[-1][:200]}); "
                          "the obstacle rows are interpreted instead (same results, slower)",
                          JITUnavailableWarning, stacklevel=3)
            self._opts = {}
            fun = self._builders["obstacles"]()
        out = np.zeros(fun.size1_out(0))
        buf, trigger = fun.buffer()
        buf.set_arg(0, memoryview(self._xz))
        buf.set_res(0, memoryview(out))
        self._calls["obstacles"] = (fun, buf, trigger, out)

    def obstacle_band(self, J, sigma, Hz) -> np.ndarray:
        """``J^T diag(sigma) J - sum_k z_k Hess c_k`` of the obstacle rows as a lower band (like
        the Hessian's): each interval's ``2 (N+2)``-square block added where it belongs."""
        JSJ = np.matmul(J.transpose(0, 2, 1), J * sigma.reshape(J.shape[:2] + (1,)))
        values = (JSJ[:, self._o_tri[0], self._o_tri[1]] - Hz).ravel()[self._o_keep]
        return np.bincount(self._o_bidx, values, minlength=self._band_size)

    def obstacle_matvec(self, J, v) -> np.ndarray:
        """``J v`` of the obstacle Jacobian (v of length nx; q_0 is data, its part is 0)."""
        nq = self.nq
        V = v.reshape(self.M, nq, 1)
        out = np.matmul(J[:, :, nq:], V)
        out[1:] += np.matmul(J[1:, :, :nq], V[:-1])
        return out.ravel()

    def obstacle_rmatvec(self, J, w) -> np.ndarray:
        """``J^T w`` of the obstacle Jacobian (w of length M m_o)."""
        nq = self.nq
        W = w.reshape(self.M, 1, -1)
        out = np.matmul(W, J[:, :, nq:])
        out[:-1] += np.matmul(W[1:], J[1:, :, :nq])
        return out.ravel()

    # -------------------------------------------------------------- evaluation
    def offsets(self, q0, vc) -> np.ndarray:
        """d(q_0, V_c) of the constraints ``lo <= C x + d <= hi``."""
        return self._D @ np.concatenate((q0, vc))

    def prepare(self, *keys) -> None:
        """Build (and compile, with ``jit``) the evaluations named: ``"exact"`` (cost, gradient,
        exact Hessian), ``"gn"`` (the same with the Gauss-Newton Hessian), ``"cost"``."""
        for key in keys:
            if key in self._calls:
                continue
            try:
                with generated_code_here(self._opts):  # refused cached objects reported
                    fun = self._builders[key]()
            except RuntimeError as err:
                if not self._opts:
                    raise
                # gcc exists but the compiled code cannot be built or loaded here
                warnings.warn(f"JIT compilation failed ({str(err).splitlines()[-1][:200]}); "
                              "the structured solver's functions are interpreted instead "
                              "(same results, slower)", JITUnavailableWarning, stacklevel=3)
                self._opts = {}
                fun = self._builders[key]()
            out = np.zeros(fun.size1_out(0))
            buf, trigger = fun.buffer()      # zero-copy: CasADi reads and writes these arrays
            buf.set_arg(0, memoryview(self._xp))
            buf.set_res(0, memoryview(out))
            self._calls[key] = (fun, buf, trigger, out)

    def _call(self, key, x, q0, vc, timings=None) -> np.ndarray:
        if key not in self._calls:
            self.prepare(key)
        xp, nx = self._xp, self.nx
        xp[:nx] = x
        xp[nx:nx + self.nq] = q0
        xp[nx + self.nq:] = vc
        _, _, trigger, out = self._calls[key]
        _run(trigger, timings)
        return out

    def evaluate(self, x, q0, vc, gauss_newton: bool = False, timings: dict | None = None):
        """Cost, gradient and lower band of the Hessian (exact, or Gauss-Newton) at ``x``.

        With a dict ``timings``, the seconds of the CasADi evaluation are added to its key
        ``"casadi"``.
        """
        out = self._call("gn" if gauss_newton else "exact", x, q0, vc, timings)
        nx = self.nx
        return float(out[0]), out[1:1 + nx].copy(), out[1 + nx:].copy()

    def cost(self, x, q0, vc) -> float:
        """The cost (11a) of the plan ``x`` from ``q0``."""
        return float(self._call("cost", x, q0, vc)[0])

    @property
    def compiled(self) -> bool:
        """Whether the evaluations run as compiled code (False after a failed compilation)."""
        return bool(self._opts)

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
        """Rows of ``G``: every limit of (11c)-(11d) twice, lower then upper."""
        return 2 * self.lo.size

    def limit_offsets(self, q0, vc) -> np.ndarray:
        """``h(q_0, V_c) = [d - lo; hi - d]`` of the stacked limits ``G x + h >= 0``."""
        return self._Hp @ np.concatenate((q0, vc)) + self._h0

    def barrier_band(self, sigma) -> np.ndarray:
        """``C^T diag(sigma) C`` (one weight per row of C) as a lower band, like the Hessian."""
        return np.bincount(self._c_bidx, self._c_coef * sigma[self._c_row],
                           minlength=self._band_size)

    def band_matvec(self, band, v) -> np.ndarray:
        """``H v`` for the symmetric band matrix ``H`` stored as its lower band."""
        return dsbmv(self.kd, 1.0, band.reshape(self.kd + 1, self.nx, order="F"), v, lower=1)

    # -------------------------------------------------------------- plan <-> x
    def to_x(self, qs) -> np.ndarray:
        """The variables ``x = (q_1, ..., q_M)`` of a plan ``qs`` (shape (M+1, N+2))."""
        return np.asarray(qs[1:], dtype=float).ravel()

    def to_plan(self, x, q0, vc):
        """The plan ``(q_0..q_M, u_0..u_{M-1})`` of ``x``, the inputs from (11b) solved for them:
        ``u_j = (q_{j+1} - q_j) / delta - V_c,gen``."""
        qs = np.vstack([q0, x.reshape(self.M, self.nq)])
        us = np.diff(qs, axis=0) / self.dt - np.r_[vc, np.zeros(self.n)][None, :]
        return qs, us

    def shift_duals(self, z):
        """Shift multipliers (lower limits, then upper, then the obstacle rows) one stage
        forward, like the plan."""
        m = self.lo.size
        z = np.array(z, dtype=float)
        nj, nq, n1 = self.n_joint, self.nq, self.n - 1
        for half in (z[:m], z[m:2 * m]):                 # views: shifted in place
            half[:nj - n1] = half[n1:nj].copy()
            half[nj:-nq] = half[nj + nq:].copy()
        if self.m_obstacle:
            obs = z[2 * m:]
            obs[:-self.m_obstacle] = obs[self.m_obstacle:].copy()
        return z

    def multipliers_from_nlp(self, nlp, multipliers: NLPMultipliers) -> LimitMultipliers:
        """The multipliers of an nlpsol solve of :class:`~snaketutor.solvers.nlpsol.StagedNLP`
        in this problem's rows (lower limits, then upper; joints, then inputs), to warm-start the
        structured interior point from a converged ipopt solve."""
        joint = np.concatenate([multipliers.lam_g[idx] for idx in nlp.joint_idx])
        nq, M = self.nq, self.M
        inputs = np.asarray(multipliers.lam_x)[: 2 * M * nq].reshape(M, 2, nq)[:, 1].ravel()
        lam = np.r_[joint, inputs]
        z = np.r_[np.maximum(-lam, 0.0), np.maximum(lam, 0.0)]
        if self.m_obstacle:        # c >= 0 active at its lower bound: lam_g <= 0
            obstacle = np.concatenate([multipliers.lam_g[idx] for idx in nlp.obstacle_idx])
            z = np.r_[z, np.maximum(-obstacle, 0.0)]
        return LimitMultipliers(z)
