"""The paper's OCP (11)-(13) written with do-mpc, the library a user would pick instead.

    .venv/bin/python benchmarks/dompc_shape.py [--steps 150]

runs :func:`check_agreement`: the same 150-step closed loop with :class:`DoMPCShape` and with
:class:`snaketutor.mpc.ShapeMPC`, and prints the largest difference of the applied inputs, both
closed-loop link errors and do-mpc's solve times.

do-mpc is pinned in requirements.txt for this benchmark and its test
(tests/test_dompc_benchmark.py); neither the package nor the book imports it.

The problem is EXACTLY the one :class:`~snaketutor.mpc.ShapeMPC` solves (its stage-interleaved
``Transcription`` in :mod:`snaketutor.ocp`). The model and the costs are not written again
here: they are ShapeMPC's own CasADi functions (``ShapeMPC(...).functions``: the stage cost (12a),
the terminal cost (12b), the one-step RK4 dynamics (11b) and the joint angles ``D theta``), called
on do-mpc's symbols. How each part of (11) is put into do-mpc:

- **Model** (11b): a ``'discrete'`` do-mpc model (SX) with the state ``q`` (N + 2), the input
  ``u`` (N + 2) and the right-hand side ``q+ = RK4(q, u, V_c_hat)``, one RK4 step over delta
  (exact for (3)). Not do-mpc's default (orthogonal collocation), which would add collocation
  variables.
- **Current estimate** ``V_c_hat``: a time-varying parameter (``_tvp``) of length 2, set from
  the argument of :meth:`DoMPCShape.solve` at every call and held over the horizon (do-mpc's
  way to pass a signal that changes from sample to sample).
- **Cost** (11a): ``lterm = delta * L(q, u, V_c_hat)``: do-mpc sums ``lterm`` over k = 0..M-1
  WITHOUT delta, ShapeMPC multiplies each stage by delta. ``mterm = E(q_M)``. ``rterm`` set to
  zero (do-mpc's penalty on input changes is not part of (11a)).
- **Joint limits** (11c) at j = 1..M, the terminal stage included: do-mpc's nonlinear
  constraints (``set_nl_cons``) act on the state at the start of each interval, k = 0..M-1
  (so on the measured state, not on q_M), and its terminal bounds are box bounds on the state
  only, which ``D theta`` is not. The constraints are therefore written on the state the
  interval ends in, ``phi(RK4(q_k, u_k, V_c_hat))`` for k = 0..M-1, i.e. on
  ``q_1..q_M`` wherever the dynamics hold -- the same feasible set, with no constraint on the
  measured state q_0, exactly as ShapeMPC. do-mpc's ``set_nl_cons`` has upper bounds only, so
  ``|D theta| <= phi_max`` is two one-sided constraints (``phi <= phi_max``,
  ``-phi <= phi_max``) instead of one two-sided row.
- **Input limits** (11d): do-mpc's input bounds ``-u_max <= u <= u_max`` (simple bounds, as
  in ShapeMPC's default back-end).
- **Initial state** (11e): do-mpc's own ``x_0 = x0`` equality.
- **Solver**: ipopt with the settings' ``solver_options.tol`` and ``max_iter``, printing
  silenced (do-mpc's ``supress_ipopt_output()`` options) and ipopt's defaults otherwise (MUMPS).
- **Warm start**: what a do-mpc user gets: the first solve starts from do-mpc's
  ``set_initial_guess()`` (every q_k = the measured state, every u_k = 0); later solves start
  from the previous solution, NOT shifted by one stage, and do-mpc hands ipopt the previous
  multipliers, which ipopt ignores without ``warm_start_init_point`` (so the barrier starts
  cold). ShapeMPC's default back-end shifts the plan and warm-starts primal and dual.

At the optimum both formulations agree; their iterates differ (initial guess, warm start, the
joint-limit rows), so iteration counts and times differ, not the plan (see
:func:`check_agreement`).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
import time
import warnings

import casadi as ca
import numpy as np

try:
    with warnings.catch_warnings():
        # do-mpc announces, at import, each optional feature (ONNX, OPC UA, approximate MPC)
        # that its "full" extra would bring; none is used here.
        warnings.filterwarnings("ignore", message=".*full version of do-mpc.*",
                                category=UserWarning)
        import do_mpc
except ImportError as exc:  # pragma: no cover - only without the benchmark requirements
    raise ImportError(
        "benchmarks/dompc_shape.py needs do-mpc (pinned in requirements.txt; "
        "python3 tasks.py bench sets up the environment)"
    ) from exc

from snaketutor.estimators import KnownCurrent
from snaketutor.kinematics import relative_angles
from snaketutor.loop import ClosedLoop, run_lockstep
from snaketutor.mpc import ShapeMPC
from snaketutor.mpc_settings import MPCSettings
from snaketutor.paths import Path, Sinusoid, check_path
from snaketutor.plants import KinematicPlant
from snaketutor.recorders import TrajectoryRecorder
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state
from snaketutor.simulation import closed_loop_metrics
from snaketutor.solvers import ipopt_succeeded

__all__ = ["DoMPCShape", "DoMPCPlan", "check_agreement"]


@contextlib.contextmanager
def _quiet_dompc():
    """Silence casadi's FutureWarning about numpy functions on casadi values (issue #2959),
    which do-mpc's own code triggers (``np.any`` on a DM); nothing else."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"\s*casadi: a numpy function was called",
                                category=FutureWarning)
        yield


def _reference_mpc(path: Path, settings: MPCSettings, solver: str = "ipopt") -> ShapeMPC:
    """A ShapeMPC with exactly ``settings`` (its functions are the OCP's pieces)."""
    mpc = ShapeMPC(path, solver=solver, **dataclasses.asdict(settings))
    assert mpc.settings == settings
    return mpc


class _TimedSolver:
    """do-mpc's nlpsol, timed around the call (how ShapeMPC's back-ends time theirs)."""

    def __init__(self, solver):
        self.solver, self.last_time = solver, float("nan")

    def __call__(self, **kwargs):
        start = time.perf_counter()
        out = self.solver(**kwargs)
        self.last_time = time.perf_counter() - start
        return out

    def stats(self) -> dict:
        return self.solver.stats()


class DoMPCShape:
    """ShapeMPC's OCP (11)-(13) built and solved by do-mpc (see the module docstring).

    Parameters
    ----------
    path : snaketutor.paths.Path
        The path, as for :class:`~snaketutor.mpc.ShapeMPC`.
    settings : snaketutor.mpc_settings.MPCSettings
        Every setting of the problem (weights, limits, horizon, delta, ipopt's tol, max_iter).

    Attributes
    ----------
    build_time : float
        [s] the time do-mpc took to build the model and the MPC (``setup()``), once.
    mpc : do_mpc.controller.MPC
        The do-mpc controller itself.
    last_step_time : float
        [s] wall time of the last whole ``make_step`` (the solver call plus do-mpc's own
        bookkeeping: parameters in, results stored in ``mpc.data``).
    last_status : str
        ipopt's return status of the last solve.
    """

    def __init__(self, path: Path, settings: MPCSettings):
        check_path(path)
        if not isinstance(settings, MPCSettings):
            raise TypeError(f"settings must be a snaketutor.mpc_settings.MPCSettings, got "
                            f"{type(settings).__name__}")
        self.path, self.settings = path, settings
        f = _reference_mpc(path, settings).functions    # (11b), (12a), (12b), D theta
        s = settings
        nq, M = s.n_links + 2, s.steps

        start = time.perf_counter()
        model = do_mpc.model.Model("discrete", "SX")
        q = model.set_variable("_x", "q", shape=(nq, 1))
        u = model.set_variable("_u", "u", shape=(nq, 1))
        vc = model.set_variable("_tvp", "vc", shape=(2, 1))
        q_next = f["dynamics"](q, u, vc)                                   # (11b), one RK4 step
        model.set_rhs("q", q_next)
        model.setup()
        # the MPC's expressions on the set-up model's own symbols (setup() rebuilds them)
        q, u, vc = model.x["q"], model.u["u"], model.tvp["vc"]
        q_next = f["dynamics"](q, u, vc)

        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = M
        mpc.settings.t_step = s.dt
        mpc.settings.state_discretization = "discrete"
        o = s.solver_options
        mpc.settings.nlpsol_opts = {"ipopt.tol": o.tol, "ipopt.max_iter": o.max_iter}
        mpc.settings.supress_ipopt_output()           # ipopt.print_level 0, sb, print_time 0
        mpc.set_objective(lterm=s.dt * f["stage_cost"](q, u, vc),           # (11a): delta * L
                          mterm=f["terminal_cost"](q))                      # (11a): E(q_M)
        mpc.set_rterm(u=np.zeros((nq, 1)))                                  # no input-rate term
        phi_next = f["joint_angles"](q_next)                                # D theta of q_{k+1}
        mpc.set_nl_cons("joint_upper", phi_next, ub=s.joint_limit)          # (11c), k+1 = 1..M
        mpc.set_nl_cons("joint_lower", -phi_next, ub=s.joint_limit)
        u_max = s.input_limits.reshape(-1, 1)
        mpc.bounds["lower", "_u", "u"] = -u_max                              # (11d)
        mpc.bounds["upper", "_u", "u"] = u_max
        self._tvp = mpc.get_tvp_template()
        mpc.set_tvp_fun(lambda t_now: self._tvp)
        with _quiet_dompc():
            mpc.setup()
        self.build_time = time.perf_counter() - start
        self.mpc = mpc
        self._initialised = False
        self.last_step_time = float("nan")
        self.last_status = ""
        # time the solver call itself, as ShapeMPC's back-ends time theirs (plan.solve_time)
        self._solver = mpc.S
        mpc.S = _TimedSolver(mpc.S)

    def stats(self) -> dict:
        """ipopt's statistics of the last solve (``S.stats()``)."""
        return self._solver.stats()

    def solve(self, q, current) -> tuple[np.ndarray, float, int, bool]:
        """One do-mpc ``make_step`` from the measured configuration ``q``.

        Parameters
        ----------
        q : array_like, shape (N+2,)
            The measured configuration (11e).
        current : (float, float)
            The current estimate V_c_hat [m/s], held over the horizon.

        Returns
        -------
        u0 : ndarray, shape (N+2,)
            The first input of the plan.
        solve_time_s : float
            Wall time of the ipopt call inside ``make_step`` [s] (measured like ShapeMPC's
            ``plan.solve_time``); the whole ``make_step`` is in :attr:`last_step_time`.
        iterations : int
            ipopt's iteration count.
        success : bool
            ipopt converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
        """
        nq = self.settings.n_links + 2
        q = np.asarray(q, dtype=float).reshape(nq, 1)
        self._tvp["_tvp", :, "vc"] = ca.DM(np.asarray(current, dtype=float).reshape(2, 1))
        if not self._initialised:
            self.mpc.x0 = q
            self.mpc.u0 = np.zeros((nq, 1))
            self.mpc.set_initial_guess()
            self._initialised = True
        start = time.perf_counter()
        with _quiet_dompc():
            u0 = self.mpc.make_step(q)
        self.last_step_time = time.perf_counter() - start
        stats = self._solver.stats()
        self.last_status = stats.get("return_status", "unknown")
        success = bool(stats.get("success", False)) and ipopt_succeeded(self.last_status)
        return (np.asarray(u0, dtype=float).ravel(), self.mpc.S.last_time,
                int(stats.get("iter_count", -1)), success)


class DoMPCPlan:
    """One do-mpc step as a plan of the loop (:class:`snaketutor.loop.Plan`): its first input
    (held: do-mpc hands back no more), ipopt's time and iterations, whether ipopt converged.
    (A plain class: the tests load this file without registering it as a module, which a
    dataclass needs.)"""

    def __init__(self, u0: np.ndarray, solve_time: float, iterations: int, success: bool):
        self.u0, self.solve_time, self.iterations, self.success = \
            u0, solve_time, iterations, success

    def input_at(self, k: int) -> np.ndarray:
        return self.u0


class _DoMPCController:
    """:class:`DoMPCShape` as a controller of :class:`snaketutor.loop.ClosedLoop`; a solve
    that did not converge is recorded in its plan (``success``), its input applied, as
    :func:`check_agreement` has always counted it."""

    def __init__(self, dmpc: DoMPCShape):
        self.dmpc = dmpc

    def reset(self) -> None:
        pass                                   # do-mpc is initialised at its first step

    def solve(self, q, current) -> DoMPCPlan:
        return DoMPCPlan(*self.dmpc.solve(q, current))


def check_agreement(steps: int = 150, tol: float | None = None) -> dict:
    """The same closed loop with do-mpc and with ShapeMPC at the paper's setting.

    ``ShapeMPC(Sinusoid())`` (its default back-end) from ``paper_initial_state()`` with
    the known current ``PAPER_CURRENT``; each controller runs its own closed loop
    (:class:`snaketutor.loop.ClosedLoop` with the kinematic plant: one RK4 step of (3) over
    delta), the two in lock-step (:func:`snaketutor.loop.run_lockstep`).

    Parameters
    ----------
    steps : int
        Closed-loop samples.
    tol : float, optional
        ipopt's ``tol`` for both controllers; default ``SolverOptions().tol`` (1e-8). With a
        tight one (1e-12) what is left of the difference is the formulation's, not ipopt's
        stopping point.

    Returns
    -------
    dict
        ``max_du0_first`` / ``max_du0``: the largest |u0 (do-mpc) - u0 (ShapeMPC)|, first
        solve / whole loop; ``avg_link_error_*``: Table 1's average link error of each loop and
        ``rel_error_difference`` between them; ``max_du0_shapempc_backends``, the yardstick:
        the largest |u0| difference between two of ShapeMPC's own back-ends solving the SAME
        problem from the same states (``"opti-mx"``, cold-started, vs the default,
        warm-started), i.e. how far apart ipopt's stopping test lets two correct
        solvers land; do-mpc's failed solves and worst joint-limit
        violation; do-mpc's median and 99th percentile solve time (the ipopt call, as
        ``plan.solve_time``), median whole ``make_step``, median iterations and build time;
        ShapeMPC's median solve time and iterations.
    """
    path = Sinusoid()
    ref = ShapeMPC(path) if tol is None else ShapeMPC(path, tol=tol)
    dmpc = DoMPCShape(path, ref.settings)
    cold = _reference_mpc(path, ref.settings, solver="opti-mx")   # the yardstick, see below
    dt, current, n = ref.settings.dt, np.array(PAPER_CURRENT), ref.settings.n_links
    q0 = paper_initial_state()
    loops = [ClosedLoop(ref, KinematicPlant(n, dt, current), KnownCurrent(current), q0,
                        failures=()),                 # a failed ShapeMPC solve ends the check
             ClosedLoop(_DoMPCController(dmpc), KinematicPlant(n, dt, current),
                        KnownCurrent(current), q0)]
    records = [TrajectoryRecorder(q0, current) for _ in loops]
    du_backends, t_step = [0.0], []

    def observe(i, sample):
        """Record both loops; the yardstick solves from ShapeMPC's states, do-mpc's whole
        make_step is timed."""
        records[i](sample)
        if i == 0:
            du_backends[0] = max(du_backends[0], float(np.abs(
                cold.solve(sample.q_estimate, current=current).u[0] - sample.u).max()))
        else:
            t_step.append(dmpc.last_step_time)

    _, samples_do = run_lockstep(loops, steps, observers=[observe])
    failed = sum(not smp.plan.success for smp in samples_do)
    (q_ref, u_ref, t_ref, it_ref), (q_do, u_do, t_do, it_do) = (
        (r.q, r.u, r.solve_times, r.iterations) for r in records)
    du_backends = du_backends[0]
    du = np.abs(u_do - u_ref)

    def metrics(qs, us, ts):
        return closed_loop_metrics(ref.link_errors(qs), relative_angles(qs[:, 2:]), us, ts,
                                   joint_limit=ref.settings.joint_limit,
                                   input_limits=ref.settings.input_limits)

    m_ref, m_do = metrics(q_ref, u_ref, t_ref), metrics(q_do, u_do, t_do)
    return {
        "steps": steps,
        "tol": ref.settings.solver_options.tol,
        "shapempc_solver": ref.solver_name,
        "max_du0_first": float(du[0].max()),
        "max_du0": float(du.max()),
        "max_du0_shapempc_backends": du_backends,
        "avg_link_error_shapempc": m_ref["avg_link_error"],
        "avg_link_error_dompc": m_do["avg_link_error"],
        "rel_error_difference": abs(m_do["avg_link_error"] / m_ref["avg_link_error"] - 1.0),
        "max_joint_violation_dompc": m_do["max_joint_violation"],
        "failed_solves_dompc": int(failed),
        "dompc_median_solve_s": float(np.median(t_do)),
        "dompc_p99_solve_s": float(np.percentile(t_do, 99)),
        "dompc_median_make_step_s": float(np.median(t_step)),
        "dompc_median_iterations": float(np.median(it_do)),
        "dompc_build_s": dmpc.build_time,
        "shapempc_median_solve_s": float(np.median(t_ref)),
        "shapempc_median_iterations": float(np.median(it_ref)),
    }


def _print(r: dict) -> None:
    print(f"do-mpc {do_mpc.__version__} vs ShapeMPC ({r['shapempc_solver']!r} back-end), "
          f"paper setting, {r['steps']} closed-loop samples, ipopt tol {r['tol']:g}")
    print(f"  max |du0|, first solve       {r['max_du0_first']:.2e}")
    print(f"  max |du0|, whole loop        {r['max_du0']:.2e}  (yardstick: ShapeMPC opti-mx vs "
          f"{r['shapempc_solver']} back-end {r['max_du0_shapempc_backends']:.2e})")
    print(f"  avg link error  ShapeMPC     {r['avg_link_error_shapempc']:.8f}")
    print(f"  avg link error  do-mpc       {r['avg_link_error_dompc']:.8f}  "
          f"(relative difference {r['rel_error_difference']:.1e})")
    print(f"  do-mpc failed solves         {r['failed_solves_dompc']}, max joint violation "
          f"{r['max_joint_violation_dompc']:.1e} rad")
    print(f"  do-mpc solve  median / p99   {1e3 * r['dompc_median_solve_s']:.2f} / "
          f"{1e3 * r['dompc_p99_solve_s']:.2f} ms (whole make_step: median "
          f"{1e3 * r['dompc_median_make_step_s']:.2f} ms), {r['dompc_median_iterations']:.0f} "
          f"iterations, build {r['dompc_build_s']:.2f} s")
    print(f"  ShapeMPC solve median        {1e3 * r['shapempc_median_solve_s']:.2f} ms, "
          f"{r['shapempc_median_iterations']:.0f} iterations")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=150, help="closed-loop samples (default 150)")
    args = ap.parse_args(argv)
    # The benchmark's setting (tol 1e-8): the plans agree to what ipopt's stopping test
    # leaves (a warm- and a cold-started barrier stop at different points within it).
    r = check_agreement(args.steps)
    _print(r)
    # The same with a tight tol: what is left is the formulations' difference.
    tight = check_agreement(args.steps, tol=1e-12)
    _print(tight)
    ok = (tight["max_du0"] < 1e-6 and r["max_du0_first"] < 1e-6
          and max(r["rel_error_difference"], tight["rel_error_difference"]) < 0.01
          and r["failed_solves_dompc"] == tight["failed_solves_dompc"] == 0)
    print("agreement:", "OK" if ok else "FAILED", "(u0 within 1e-6 at the first solve and along "
          "the tight-tol loop, link errors within 1 %, no failed solve)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
