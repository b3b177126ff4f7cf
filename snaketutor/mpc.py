"""The shape-fitting MPC: the paper's optimal control problem (11)-(13).

At every sample the controller solves

.. math::

    \\min_{q_0..q_M,\\,u_0..u_{M-1}} \\; \\sum_{j=0}^{M-1} \\delta\\, L(q_j, u_j) + E(q_M)

subject to ``q_{j+1} = RK4(q_j, u_j, V_c_hat)`` (11b), ``|D theta_j| <= phi_max`` for
``j = 1..M`` (11c), ``|u_j| <= u_max`` componentwise (11d) and ``q_0 = q(t)`` (11e), with the
stage cost (12a) ``L = e_p^T Q e_p + u^T R u + w_N ||pdot_N - v_g,N||^2`` and the terminal cost
(12b) ``E = e_p^T F e_p``. ``e_p`` is the path potential at the N link centres (4), ``pdot_N``
the head's velocity (5) for ``qdot = u + V_c_hat`` (3), and ``v_g,N`` the guidance vector (9) at
the head.

Beyond the paper, ``ShapeMPC(path, obstacles=[Disc(...), ...])`` adds for every interval
j = 0..M-1, link and disc the constraints that the link's segment clears the disc by
``obstacle_margin`` at the sample q_{j+1} and along the whole motion from q_j to q_{j+1}
(:func:`snaketutor.obstacle_motion.motion_constraints`); handed the covariance of the estimated
position, a solve tightens that margin by ``obstacle_sigmas`` standard deviations
(:meth:`ShapeMPC.obstacle_tightening`). ``link_weights="head"`` is the head-only baseline
(only the head's error and velocity in the cost).

The problem is built once, symbolically (CasADi SX functions of one stage, composed over the
horizon), handed to one of the back-ends of :mod:`snaketutor.solvers` (by default the
structure-exploiting interior-point method of :mod:`snaketutor.solvers.ipm`; ipopt, fatrop,
SQP, the real-time iteration, or CasADi Opti as in the paper on request), and re-solved with
new parameter values; consecutive solves are warm-started from the shifted previous plan.
Its settings (the paper's values as defaults) are :class:`snaketutor.mpc_settings.MPCSettings`;
a solve returns a :class:`snaketutor.mpc_plans.MPCPlan`, checked against every constraint by
:meth:`ShapeMPC.constraint_report` (a :class:`snaketutor.mpc_plans.ConstraintReport`), and a
failed one raises :class:`MPCSolveError`, which says why in words.

References
----------
(3), (4), (5), (9), (11), (12), (13) in the paper; Andersson et al. (2019) for CasADi,
Waechter and Biegler (2006) for ipopt.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ._files import interrupts_reraised
from ._validation import (
    as_finite_array,
    check_current,
    check_instance,
    check_int,
    check_limit,
    check_links,
    check_real,
)
from .kinematics import relative_angles
from .limits import using
from .loop import ControllerError
from .mpc_plans import ConstraintReport, MPCPlan, input_names
from .mpc_settings import LINK_WEIGHTS, MPCSettings
from .obstacle_motion import (
    MAX_SUBDIVISIONS,
    OBSTACLE_SUBDIVISIONS,
    motion_constraints,
)
from .obstacles import (
    OBSTACLE_MARGIN,
    OBSTACLE_SIGMAS,
    check_obstacles,
    link_clearances,
)
from .ocp.shape import shape_ocp
from .paper import PAPER
from .paths import Path, check_path
from .shape_metrics import link_errors
from .solvers import (
    BACKENDS,
    DEFAULT_SOLVER,
    Multipliers,
    SolveRequest,
    SolveStatus,
)

__all__ = ["ShapeMPC", "MPCSolveError"]


class MPCSolveError(ControllerError):
    """A solve of the OCP failed; the message says why in words (the closed loop's
    :class:`~snaketutor.loop.ControllerError`).

    Attributes
    ----------
    status : SolveStatus or None
        How the solve went.
    report : ConstraintReport or None
        The constraints at the solver's last iterate.
    plan : MPCPlan or None
        The solver's last iterate (not a valid plan).
    """

    def __init__(self, message, status=None, report=None, plan=None):
        super().__init__(message)
        self.status = status
        self.report = report
        self.plan = plan


class ShapeMPC:
    """The paper's shape-fitting MPC (11)-(13) for an N-link snake robot on a path.

    Parameters
    ----------
    path : snaketutor.paths.Path
        The path, the zero level set of Phi (6); Phi at the link centres is the error e_p.
    n_links, half_length, horizon, dt : see :class:`~snaketutor.mpc_settings.MPCSettings`
    solver : str
        The back-end, one of :data:`snaketutor.solvers.BACKENDS`: ``"ipm"`` (default, the
        interior-point method written for this OCP, :mod:`snaketutor.solvers.ipm`), ``"ipopt"``
        (nlpsol on SX with a primal-dual warm start), ``"opti"`` (Opti on an expanded SX graph,
        primal warm start), ``"opti-mx"`` (Opti on MX, cold start: the paper-faithful
        baseline), ``"fatrop"`` (structure-exploiting interior point), ``"sqp"`` (SQP with
        exact Hessian and qrqp) or ``"rti"`` (real-time iteration: one Gauss-Newton QP per
        sample, not converged; ``"rti-hpipm"`` and ``"rti-qrqp"`` with other QP solvers).
        All solve the same problem.
    jit : bool or None
        Compile the solver's functions with gcc (cached on disk, see ``snaketutor._jit``):
        ``True`` always (where no compiler works, a
        :class:`snaketutor.solvers.JITUnavailableWarning` is issued and the interpreter is
        used), ``False`` never, ``None`` (default) for the back-ends whose code compiles in
        about a second (``"ipm"``, ``"rti"``) where a compiler works.
    obstacles : sequence of snaketutor.obstacles.Disc
        Obstacles to avoid (beyond the paper): every link, as the segment between its joints,
        must clear every disc by ``obstacle_margin`` at every predicted step j = 1..M and
        along the straight motion of (3) between consecutive steps, the rows of
        :func:`snaketutor.obstacle_motion.motion_constraints` (one interval's rows depend on q_j and
        q_{j+1}). Default none: the paper's OCP.
    obstacle_margin : float
        [m] the clearance the plan keeps from every disc (>= 0; default
        :data:`snaketutor.obstacles.OBSTACLE_MARGIN`).
    obstacle_sigmas : float
        k >= 0: a solve handed the covariance of the estimated position
        (``solve(q, current, covariance=P)``) tightens the margin by k of its standard
        deviations (:meth:`obstacle_tightening`; default
        :data:`snaketutor.obstacles.OBSTACLE_SIGMAS`).
    obstacle_subdivisions : int
        s >= 1, the pieces into which each interval is cut for the rows along the motion
        (default :data:`snaketutor.obstacle_motion.OBSTACLE_SUBDIVISIONS`): more pieces, a bound
        closer to the true clearance and more rows. ``0`` keeps the rows at the samples
        only (:func:`snaketutor.obstacles.clearance_constraints` at q_1..q_M), WITHOUT the
        guarantee between them: the formulation that measures what the other rows buy. At
        most :data:`snaketutor.obstacle_motion.MAX_SUBDIVISIONS`.
    link_weights : {"paper", "head"}
        The diagonals of Q (12a) and F (12b) by name: ``"paper"`` (default, (13a)/(13b)) or
        ``"head"``, the classical head-only following the paper argues against (the head's
        weight 15, every body link 0: only the head's error and velocity in the cost). Not
        with ``Q`` or ``F`` given.
    limits : snaketutor.limits.Limits, optional
        The bounds on the problem's size (default the active ones,
        :func:`snaketutor.limits.active_limits`): ``max_links``, ``max_horizon_steps``,
        ``max_obstacles`` and ``max_obstacle_rows`` (discs x links x steps), checked before
        anything is built.
    **settings
        Any other field of :class:`~snaketutor.mpc_settings.MPCSettings` (``Q``, ``F``,
        ``R``, ``w_N``, ``k``, ``h``,
        ``joint_limit``, ``angular_rate_limit``, ``linear_rate_limit``, ``solver_options``),
        or any field of :class:`snaketutor.solvers.SolverOptions` on its own (``tol``,
        ``max_iter``, ``ipm_max_iter``, ``qp_max_iter``, ``ipopt_warm_mu``,
        ``fatrop_warm_mu``).

    Raises
    ------
    TypeError, ValueError
        For a setting that is not accepted; the message names the field.

    Examples
    --------
    >>> import numpy as np
    >>> from snaketutor.paths import Sinusoid
    >>> mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    >>> q0 = np.r_[-1.0, -1.0, np.zeros(6)]
    >>> plan = mpc.solve(q0, current=(-0.2, 0.1))
    >>> plan.success, plan.u.shape, plan.q.shape
    (True, (5, 8), (6, 8))
    """

    #: A :class:`snaketutor.loop.CovarianceController`: the closed loop hands ``solve`` the
    #: estimator's covariance, by which the obstacle margin is tightened.
    uses_covariance = True

    def __init__(self, path: Path, n_links: int = PAPER.n_links,
                 half_length: float = PAPER.half_length, horizon: float = PAPER.horizon,
                 dt: float = PAPER.dt, solver: str = DEFAULT_SOLVER,
                 jit: bool | None = None, obstacles=(), obstacle_margin: float = OBSTACLE_MARGIN,
                 link_weights: str = "paper", obstacle_sigmas: float = OBSTACLE_SIGMAS,
                 obstacle_subdivisions: int = OBSTACLE_SUBDIVISIONS, limits=None, **settings):
        with using(limits):
            self._init(path, n_links, half_length, horizon, dt, solver, jit, obstacles,
                       obstacle_margin, link_weights, obstacle_sigmas, obstacle_subdivisions,
                       settings)

    def _init(self, path, n_links, half_length, horizon, dt, solver, jit, obstacles,
              obstacle_margin, link_weights, obstacle_sigmas, obstacle_subdivisions, settings):
        check_path(path)
        self.path = path
        if not isinstance(link_weights, str) or link_weights not in LINK_WEIGHTS:
            raise ValueError(f"link_weights must be one of {sorted(LINK_WEIGHTS)}, got "
                             f"{link_weights!r}")
        if link_weights != "paper":
            given = [name for name in ("Q", "F") if settings.get(name) is not None]
            if given:
                raise ValueError(f"link_weights={link_weights!r} sets Q and F; do not give "
                                 f"{' and '.join(given)} as well")
            weights = LINK_WEIGHTS[link_weights](check_links("n_links", n_links))
            settings = dict(settings, Q=weights, F=weights)
        self.link_weights = link_weights
        """The name of the link weights (Q, F): ``"paper"`` or ``"head"``."""
        self.obstacles = check_obstacles("obstacles", obstacles)
        """The obstacles of the OCP's constraints (a tuple of Disc; empty: the paper's OCP)."""
        self.obstacle_margin = check_real("obstacle_margin", obstacle_margin, nonnegative=True)
        """[m] the clearance every planned link keeps from every obstacle, at the samples and
        between them (tightened in a solve handed the estimate's covariance)."""
        self.obstacle_sigmas = check_real("obstacle_sigmas", obstacle_sigmas, nonnegative=True)
        """k, the standard deviations of the position estimate added to the margin."""
        self.obstacle_subdivisions = check_int("obstacle_subdivisions", obstacle_subdivisions,
                                               minimum=0, maximum=MAX_SUBDIVISIONS)
        """s, the pieces of each interval in the rows along the motion (0: the samples
        only, no guarantee between them)."""
        self.settings = self.settings_for(n_links=n_links, half_length=half_length,
                                          horizon=horizon, dt=dt, **settings)
        if self.obstacles:
            check_limit("max_obstacle_rows", "obstacles",
                        len(self.obstacles) * self.settings.n_links * self.settings.steps,
                        what="the OCP's obstacle constraints (discs x links x horizon steps)")
        spec = BACKENDS.check(solver)
        if self.obstacles and not spec.obstacles:   # refused before anything is built
            raise ValueError(f"solver {solver!r} does not handle obstacle constraints; with "
                             f"obstacles use one of "
                             f"{sorted(k for k, v in BACKENDS.items() if v.obstacles)}")
        self.solver_name = solver
        spec.resolve_jit(jit)                  # a wrong jit is refused before anything is built
        self.jit = jit
        self.ocp = shape_ocp(path, self.settings, obstacles=self.obstacles,
                             obstacle_margin=self.obstacle_margin,
                             obstacle_subdivisions=self.obstacle_subdivisions)
        """The optimal control problem (11)-(13) that the back-end solves
        (:class:`snaketutor.ocp.problem.StageOCP`, built by
        :func:`snaketutor.ocp.shape.shape_ocp`)."""
        self._functions = dict(self.ocp.functions)
        self._plan_maps = self._plan_evaluators()
        start = time.perf_counter()
        self._backend = BACKENDS.build(solver, self.ocp, self.settings.solver_options, jit=jit)
        self.build_time = time.perf_counter() - start
        """[s] time taken to build the solver (once)."""
        self._previous: MPCPlan | None = None

    @staticmethod
    def settings_for(**settings) -> MPCSettings:
        """The :class:`~snaketutor.mpc_settings.MPCSettings` that ``ShapeMPC(path,
        **settings)`` would use (the fields of :class:`~snaketutor.solvers.SolverOptions`
        accepted on their own), validated, without building anything
        (:meth:`snaketutor.mpc_settings.MPCSettings.from_keywords`)."""
        return MPCSettings.from_keywords(**settings)

    # ------------------------------------------------------------------ the OCP's pieces
    @property
    def backend(self):
        """The back-end object that solves the problem (a :class:`snaketutor.solvers.Backend`:
        read its ``jit``, ``fallbacks``, ``timing_parts``; profile with its ``profiling()``)."""
        return self._backend

    @property
    def functions(self) -> dict:
        """The OCP's pieces as CasADi functions of one stage: ``stage_cost`` (12a),
        ``stage_terms``, ``stage_residual`` (the same cost as a sum of squares),
        ``terminal_cost`` (12b), ``terminal_residual``, ``dynamics`` (11b), ``link_errors``
        (8a) and ``joint_angles`` (11c); with obstacles also ``obstacle_constraints``, the
        column ``c(q_j, q_{j+1}, tightening) >= 0`` of one interval
        (:func:`snaketutor.obstacle_motion.motion_constraints` with the margin plus the tightening
        [m]: obstacle by obstacle, piece by piece, rows (end sample, motion), links tail to
        head)."""
        return dict(self._functions)

    @property
    def fallbacks(self) -> int:
        """How many solves the back-end handed to its fallback solver (the default back-end's
        is ipopt; 0 for the back-ends without one)."""
        return self._backend.fallbacks

    @property
    def n_links(self) -> int:
        return self.settings.n_links

    @property
    def steps(self) -> int:
        """M, the number of intervals of the horizon."""
        return self.settings.steps

    def _plan_evaluators(self):
        """e_p (8a) and phi (11c) along a plan: the mapped functions with zero-copy buffers."""
        f, n, M = self._functions, self.n_links, self.steps
        q_in = np.zeros((M + 1, n + 2))                     # row j = q_j: column-major (N+2, M+1)
        outs = (np.zeros((M + 1, n)), np.zeros((M + 1, n - 1)))
        maps = []
        for fun, out in zip((f["link_errors"].map(M + 1), f["joint_angles"].map(M + 1)), outs,
                            strict=True):
            buf, trigger = fun.buffer()
            buf.set_arg(0, memoryview(q_in))
            buf.set_res(0, memoryview(out))
            maps.append((fun, buf, trigger, out))
        return q_in, maps

    def link_errors(self, q) -> np.ndarray:
        """e_p (8a) at the link centres (4) of ``q`` (shape (..., N+2)) -> shape (..., N);
        :func:`snaketutor.shape_metrics.link_errors` for this MPC's path and robot."""
        return np.asarray(link_errors(self.path, q, self.settings.half_length, self.n_links),
                          dtype=float)

    def settings_dict(self) -> dict:
        """The settings as a plain (JSON-serialisable) dict."""
        return dataclasses.asdict(self.settings)

    def describe(self) -> dict:
        """What a run's record says of this controller beyond its ``settings`` (the
        :class:`snaketutor.simulation.PathController` protocol), JSON-serialisable:
        ``solver``; with obstacles ``obstacle_margin`` [m], ``obstacle_sigmas`` and
        ``obstacle_subdivisions``; ``link_weights`` when they are not the paper's."""
        out = {"solver": self.solver_name}
        if self.obstacles:
            out.update(obstacle_margin=self.obstacle_margin,
                       obstacle_sigmas=self.obstacle_sigmas,
                       obstacle_subdivisions=self.obstacle_subdivisions)
        if self.link_weights != "paper":
            out["link_weights"] = self.link_weights
        return out

    # ------------------------------------------------------------------ solving
    def reset(self) -> None:
        """Forget the previous plan: the next solve starts cold."""
        self._previous = None

    def _check_state(self, q, current, name: str = "q"):
        n = self.n_links
        q = as_finite_array(name, q)
        if q.shape != (n + 2,):
            raise ValueError(
                f"{name} must be a configuration (p_x, p_y, theta_1..theta_{n}) of length {n + 2}, "
                f"got shape {q.shape}"
            )
        return q, check_current("current", current)

    def initial_guess(self, q, current):
        """The guess of a cold solve: the robot keeps its shape and drifts with the current."""
        return self._initial_guess(*self._check_state(q, current))

    def _initial_guess(self, q, current):
        M, n, dt = self.steps, self.n_links, self.settings.dt
        drift = np.r_[current, np.zeros(n)]
        qs = q[None, :] + dt * np.arange(M + 1)[:, None] * drift[None, :]
        return qs, np.zeros((M, n + 2))

    def shifted_guess(self, q, current):
        """The warm start: the previous plan shifted by one sample, starting at ``q``."""
        q, current = self._check_state(q, current)
        if self._previous is None:
            raise ValueError("shifted_guess needs a previous plan: there is none (the last "
                             "solve failed, or none was made since reset())")
        return self._shifted_guess(q, current)

    def _shifted_guess(self, q, current):
        prev = self._previous
        drift = np.r_[current, np.zeros(self.n_links)]
        qs = np.vstack([q, prev.q[2:], prev.q[-1] + self.settings.dt * (prev.u[-1] + drift)])
        us = np.vstack([prev.u[1:], prev.u[-1:]])
        return qs, us

    def obstacle_tightening(self, covariance) -> float:
        """[m] what a solve adds to the obstacle margin for an estimate with this covariance.

        The estimated position's error moves the whole body rigidly (the joint angles are
        measured exactly), and over the interval that is applied it is ``e(tau) = e_p +
        tau e_v`` for the errors ``e_p`` of the position and ``e_v`` of the current,
        ``tau`` in [0, delta]. ``|e(tau)|`` is convex in tau, so the largest standard
        deviation over the interval is at an end:
        ``sigma^2 = max(lambda_max(P_pp), lambda_max(P_pp + delta (P_pv + P_vp) + delta^2
        P_vv))``. The tightening is ``k sigma`` with ``k = obstacle_sigmas``: from an
        estimate outside the widened margin the true robot keeps the margin over the interval
        unless ``|e|`` exceeds ``k sigma`` at one of the interval's ends (probability at most
        ``2 exp(-k^2 / 2)`` for a Gaussian error), and touches a disc only if ``|e|`` exceeds
        ``margin + k sigma``.

        Parameters
        ----------
        covariance : array_like, shape (4, 4) or (2, 2), or None
            The covariance of the estimate of ``(p_x, p_y, V_cx, V_cy)`` (a filter's,
            :attr:`snaketutor.kalman.KalmanCurrent.covariance`), or of ``(p_x, p_y)`` alone
            (a raw measurement with a known current); None: 0.

        Returns
        -------
        float, 0 without obstacles.

        Examples
        --------
        >>> from snaketutor.obstacles import Disc
        >>> from snaketutor.paths import Sinusoid
        >>> mpc = ShapeMPC(Sinusoid(), horizon=0.5, obstacles=[Disc((5, 5), 0.2)])
        >>> round(mpc.obstacle_tightening(np.diag([0.02 ** 2] * 2)), 6)    # 3 sigma
        0.06
        """
        if covariance is None:
            return 0.0
        P = as_finite_array("covariance", covariance)
        if P.shape not in ((2, 2), (4, 4)):
            raise ValueError(f"covariance must be the (4, 4) covariance of (p_x, p_y, V_cx, "
                             f"V_cy) or the (2, 2) one of (p_x, p_y), got shape {P.shape}")
        scale = max(1.0, float(np.abs(P).max()))
        if not np.allclose(P, P.T, rtol=0.0, atol=1e-9 * scale):
            raise ValueError("covariance must be symmetric")
        if np.linalg.eigvalsh(P).min() < -1e-9 * scale:
            raise ValueError("covariance must be positive semi-definite")
        if not self.obstacles:
            return 0.0
        if P.shape == (2, 2):
            var = float(np.linalg.eigvalsh(P).max())
        else:
            dt = self.settings.dt
            ends = (P[:2, :2], P[:2, :2] + dt * (P[:2, 2:] + P[2:, :2]) + dt * dt * P[2:, 2:])
            var = max(float(np.linalg.eigvalsh(S).max()) for S in ends)
        return self.obstacle_sigmas * math.sqrt(max(var, 0.0))

    def solve(self, q, current=(0.0, 0.0), *, covariance=None) -> MPCPlan:
        """Solve the OCP (11) from the measured configuration ``q``.

        Parameters
        ----------
        q : array_like, shape (N+2,)
            The measured configuration, (11e).
        current : (float, float)
            The current estimate V_c_hat [m/s] used in the prediction (11b), held constant
            over the horizon.
        covariance : array_like, shape (4, 4) or (2, 2), optional
            The covariance of the estimated position (and current): with obstacles the margin
            of this solve is tightened by :meth:`obstacle_tightening` (the closed loop hands
            it on from an estimator that has one, :class:`snaketutor.loop.ClosedLoop`).

        Returns
        -------
        MPCPlan

        Raises
        ------
        MPCSolveError
            If the solve fails; the message says what went wrong and which constraints
            are violated at its last iterate, by joint or input and by step.
        """
        q, current = self._check_state(q, current)
        tightening = self.obstacle_tightening(covariance)
        cold = self._initial_guess(q, current)
        previous = self._previous
        qs, us = self._shifted_guess(q, current) if previous is not None else cold
        values = {"current": current}
        if self.obstacles:
            values["tightening"] = tightening
        request = SolveRequest(q, self.ocp.parameter_vector(**values), qs, us,
                               previous.multipliers if previous is not None else None, cold)
        try:
            with interrupts_reraised():      # Ctrl-C stops the run, not only this solve
                solution = self._backend.solve(request)
        except Exception as exc:      # a solver's own error: a failed solve, explained
            self._previous = None
            raise MPCSolveError(
                f"ShapeMPC.solve failed: the back-end {self.solver_name!r} raised "
                f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else '(no message)'}"
                " (the original error is this one's __cause__)") from exc
        plan = self._make_plan(solution, current)
        plan.obstacle_tightening = tightening
        if not plan.success:
            self._previous = None
            report = self.constraint_report(plan, q)
            raise MPCSolveError(self._explain(plan.status, report, q, plan), plan.status,
                                report, plan)
        self._previous = plan
        return plan

    def _make_plan(self, solution, current) -> MPCPlan:
        s = self.settings
        qs, us = solution.x, solution.u
        q_in, maps = self._plan_maps
        q_in[:] = qs
        for _, _, trigger, _ in maps:
            trigger()
        errors, phis = (m[3].copy() for m in maps)
        return MPCPlan(t=s.dt * np.arange(len(qs)), q=qs, u=us, current=current.copy(),
                       cost=solution.cost, status=solution.status, link_errors=errors,
                       joint_angles=phis, multipliers=solution.multipliers)

    # ------------------------------------------------------------------ checking
    def _check_plan(self, plan) -> MPCPlan:
        """``plan`` when it is an :class:`~snaketutor.mpc_plans.MPCPlan` of this MPC's
        size."""
        check_instance("plan", plan, MPCPlan, "an MPCPlan (what ShapeMPC.solve returns)")
        shape = (self.steps + 1, self.n_links + 2)
        if np.shape(plan.q) != shape or np.shape(plan.u) != (self.steps, shape[1]):
            raise ValueError(f"plan must be a plan of this MPC (q of shape {shape}), got q of "
                             f"shape {np.shape(plan.q)}")
        return plan

    def constraint_report(self, plan: MPCPlan, q0=None,
                          active_tol: float = 1e-6) -> ConstraintReport:
        """Check a plan against every constraint of (11) and list the active ones.

        Parameters
        ----------
        plan : MPCPlan
        q0 : array_like, optional
            The measured state; default ``plan.q[0]``.
        active_tol : float
            A limit counts as active when the value is within this distance of it.
        """
        s, f = self.settings, self._functions
        plan = self._check_plan(plan)
        q0 = plan.q[0] if q0 is None else self._check_state(q0, plan.current, "q0")[0]
        active_tol = check_real("active_tol", active_tol, nonnegative=True)
        M = len(plan.u)
        nxt = np.asarray(f["dynamics"].map(M)(plan.q[:-1].T, plan.u.T,
                                              np.tile(plan.current, (M, 1)).T)).T
        dyn = float(np.abs(nxt - plan.q[1:]).max())
        joint_abs = np.abs(plan.joint_angles[1:])
        u_abs = np.abs(plan.u)
        u_max = s.input_limits
        names = input_names(s.n_links)
        active_joint = [(int(j) + 1, int(i) + 1)
                        for j, i in zip(*np.nonzero(joint_abs >= s.joint_limit - active_tol),
                                        strict=True)]
        active_inputs = [(int(j), names[i])
                         for j, i in zip(*np.nonzero(u_abs >= u_max[None, :] - active_tol),
                                         strict=True)]
        extra = {}
        if self.obstacles:                                # beyond the paper
            margin = self.obstacle_margin + plan.obstacle_tightening
            gap = margin - link_clearances(plan.q[1:], self.obstacles,
                                           s.half_length)                   # (M, n_obs, N)
            active = gap >= -active_tol
            motion = None
            if self.obstacle_subdivisions:               # the rows along the motion
                rows = motion_constraints(plan.q[:-1], plan.q[1:], self.obstacles,
                                          s.half_length, margin,
                                          subdivisions=self.obstacle_subdivisions)
                along = rows.copy()
                along[..., -1, 0, :] = np.inf      # the step's own sample: ``gap`` above
                motion = np.clip(-along.min(axis=(-3, -2)), 0.0, None)
                active = active | (rows.min(axis=(-3, -2)) <= active_tol)
            extra = dict(obstacles=np.clip(gap, 0.0, None), obstacle_motion=motion,
                         obstacle_labels=tuple(o.describe() for o in self.obstacles),
                         active_obstacles=[(int(j) + 1, int(k), int(i) + 1) for j, k, i in
                                           zip(*np.nonzero(active), strict=True)])
        return ConstraintReport(
            initial_state=float(np.abs(plan.q[0] - q0).max()), dynamics=dyn,
            joint=np.clip(joint_abs - s.joint_limit, 0.0, None),
            inputs=np.clip(u_abs - u_max[None, :], 0.0, None),
            active_joint=active_joint, active_inputs=active_inputs,
            dt=s.dt, n_links=s.n_links, **extra,
        )

    def obstacle_multipliers(self, plan: MPCPlan, *, by_row: bool = False) -> np.ndarray:
        """The multipliers of the obstacle constraints in a plan, >= 0 (beyond the paper).

        Entry ``[j - 1, k, i]`` (j = 1..M) is the sum of the multipliers of the rows that keep
        link i + 1 clear of obstacle k by the margin at step j and along the motion from step
        j - 1 to j (:func:`snaketutor.obstacle_motion.motion_constraints`): zero where they are
        inactive, positive where the body pushes against the disc (the cost's rate of
        decrease per unit of a row relaxed [1/m^2]). From the default back-end's multipliers
        or an nlpsol solve's.

        Parameters
        ----------
        plan : MPCPlan
        by_row : bool
            Return every row's multiplier instead: shape (M, n_obstacles, s, 2, N) in the
            order of :func:`~snaketutor.obstacle_motion.motion_constraints` (pieces, then the rows
            end sample, motion); (M, n_obstacles, 1, 1, N) with the rows at the samples only
            (``obstacle_subdivisions=0``).

        Returns
        -------
        ndarray, shape (M, n_obstacles, N)
        """
        plan = self._check_plan(plan)
        if not self.obstacles:
            raise ValueError("this ShapeMPC has no obstacles (obstacles=() )")
        M, n, k = self.steps, self.n_links, len(self.obstacles)
        sub, kinds = max(self.obstacle_subdivisions, 1), 2 if self.obstacle_subdivisions else 1
        mult = plan.multipliers
        if not isinstance(mult, Multipliers):
            raise ValueError("the plan carries no multipliers of its back-end")
        z = mult.lower("obstacles")                    # read by group: (M, rows)
        z = np.asarray(z, dtype=float).reshape(M, k, sub, kinds, n)
        return z if by_row else z.sum(axis=(2, 3))

    def cost_terms(self, plan: MPCPlan) -> dict[str, float]:
        """The value of each term of (11a) along a plan: the three parts of the summed stage
        cost (each multiplied by delta) and the terminal cost; they add up to ``plan.cost``."""
        f, s = self._functions, self.settings
        plan = self._check_plan(plan)
        M = len(plan.u)
        terms = f["stage_terms"].map(M)(plan.q[:-1].T, plan.u.T, np.tile(plan.current, (M, 1)).T)
        link, inp, head = (s.dt * float(np.sum(np.asarray(t))) for t in terms)
        return {"link_errors": link, "inputs": inp, "head_velocity": head,
                "terminal": float(f["terminal_cost"](plan.q[-1]))}

    def _explain(self, status: SolveStatus, report, q, plan=None) -> str:
        s = self.settings
        words = status.message
        if status.fallback:
            words = (f"{status.fallback_from.message} and {status.solver}, its fallback, failed "
                     f"as well: {words}")
        lines = [f"ShapeMPC.solve failed: {words} (after {status.iterations} iterations)."]
        violated = report.describe()
        if violated:
            lines.append("At the solver's last iterate:")
            lines.extend(f"  - {v}" for v in violated)
        # A quick sufficient test for infeasibility of the first step, in words.
        phi0 = np.abs(relative_angles(q[2:]))
        reach = phi0 - 2.0 * s.dt * s.angular_rate_limit
        bad = np.nonzero(reach > s.joint_limit)[0]
        for i in bad:
            lines.append(
                f"  The measured joint {i + 1} is at {math.degrees(phi0[i]):.1f} deg; with the "
                f"angular-rate limit {math.degrees(s.angular_rate_limit):.3g} deg/s it can move at "
                f"most {math.degrees(2 * s.dt * s.angular_rate_limit):.3g} deg in one step of "
                f"{s.dt} s, so it cannot be back within the joint limit "
                f"{math.degrees(s.joint_limit):.3g} deg at t = {s.dt} s as (11c) demands."
            )
        if self.obstacles:
            lines.extend(self._explain_obstacles(q, plan))
        lines.extend(self._explain_weights())
        return "\n".join(lines)

    def _explain_weights(self) -> list[str]:
        """The cost's largest weight, named, when it is large enough to matter numerically."""
        s = self.settings
        weights = [(f"{name}[{i}]", w) for name in ("Q", "F", "R")
                   for i, w in enumerate(getattr(s, name))] + [("w_N", s.w_N)]
        name, largest = max(weights, key=lambda item: item[1])
        if largest < 1e4:
            return []
        return [f"  The largest weight of the cost, {name} = {largest:g}, is far above the "
                f"others' scale: the round-off of its terms (about {largest * 2.2e-16:.1g}) "
                f"against the tolerance {s.solver_options.tol:g} makes the KKT system "
                f"ill-conditioned; scale the weights down together."]

    def _explain_obstacles(self, q, plan) -> list[str]:
        """The obstacles in a failed solve, in words: which obstacle, which link, which step.

        Besides the violations at the solver's last iterate (in ``report``), the iterate's
        inputs, clipped to (11d), are rolled out from the measured state through (11b): the
        first step at which that motion comes inside an obstacle's margin is named, as is a
        measured link already inside one.
        """
        s = self.settings
        lines = []
        margin = self.obstacle_margin + (0.0 if plan is None else plan.obstacle_tightening)
        d = link_clearances(q, self.obstacles, s.half_length)        # (n_obs, N)
        for k, i in zip(*np.nonzero(d < margin), strict=True):
            where = (f"overlaps it by {-d[k, i]:.3g} m" if d[k, i] < 0 else
                     f"is {d[k, i]:.3g} m from it, inside the margin {margin:.3g} m")
            lines.append(f"  The measured link {i + 1} {where}: obstacle {k} "
                         f"({self.obstacles[k].describe()}) must be cleared by the margin "
                         f"already at step 1 (t = {s.dt} s), which may be out of reach.")
        if plan is not None:
            u = np.clip(plan.u, -s.input_limits, s.input_limits)
            drift = np.r_[plan.current, np.zeros(s.n_links)]
            rolled = q + s.dt * np.cumsum(u + drift, axis=0)        # q_1..q_M by (11b)
            gap = margin - link_clearances(rolled, self.obstacles, s.half_length)
            hit = np.argwhere(gap > 1e-6)
            if hit.size:
                j, k, i = hit[0]
                lines.append(f"  Applying the last iterate's inputs (within (11d)) from the "
                             f"measured state, link {i + 1} would come {gap[j, k, i]:.3g} m "
                             f"inside the margin of obstacle {k} "
                             f"({self.obstacles[k].describe()}) at step {j + 1} "
                             f"(t = {(j + 1) * s.dt:.2f} s).")
        return lines
