"""Tests of the fast back-ends: the structured interior point, RTI, JIT and its cache.

The optimum itself is checked against an independent formulation in test_mpc.py
(``test_every_backend_finds_the_same_optimum``); here: the structure the ``ipm`` back-end relies
on, the closed-loop agreement of every back-end, the real-time iteration's QP, the fallback and
the JIT cache. No timings are asserted.
"""

from __future__ import annotations

import dataclasses
import os
import shlex
import shutil
import time
import warnings

import casadi as ca
import numpy as np
import pytest

import snaketutor._jit as jit_mod
from snaketutor import _jitcc
from snaketutor.kinematics import relative_angles
from snaketutor.model import kinematic_model, rk4_step
from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.obstacles import Disc, link_clearances
from snaketutor.ocp import Capabilities, StageOCP
from snaketutor.paths import Circle, Sinusoid
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state
from snaketutor.simulation import closed_loop_metrics
from snaketutor.solvers import BACKENDS
from snaketutor.solvers.banded import BandedOCP
from snaketutor.solvers.base import LimitMultipliers, NLPMultipliers
from snaketutor.solvers.ipm import (
    BANDED_PARTS,
    IpmBackend,
    IPMResult,
    limit_multipliers,
    solve_ipm,
)
from snaketutor.solvers.rti import RTIBackend

CURRENT = np.array(PAPER_CURRENT)


def closed_loop(mpc, steps):
    q = paper_initial_state(mpc.n_links)
    qs, us, ts = [q], [], []
    for _ in range(steps):
        plan = mpc.solve(q, current=CURRENT)
        q = rk4_step(kinematic_model, q, plan.u[0], mpc.settings.dt, CURRENT)
        qs.append(q)
        us.append(plan.u[0])
        ts.append(plan.solve_time)
    qs = np.array(qs)
    s = mpc.settings
    return closed_loop_metrics(mpc.link_errors(qs), relative_angles(qs[:, 2:]), np.array(us),
                               np.array(ts), joint_limit=s.joint_limit,
                               input_limits=s.input_limits)["avg_link_error"], qs


@pytest.fixture(scope="module")
def baseline_loop():
    """The paper-faithful baseline's 15 s closed loop at the paper's setting."""
    return closed_loop(ShapeMPC(Sinusoid(), solver="opti-mx"), 150)


# the converged back-ends beside the baseline's own family (Opti, never compiled)
@pytest.mark.parametrize("solver", BACKENDS.names(converged=True, compiles=True))
def test_converged_backends_agree_with_the_baseline_in_closed_loop(solver, baseline_loop):
    err, qs = closed_loop(ShapeMPC(Sinusoid(), solver=solver), 150)
    base_err, base_qs = baseline_loop
    assert err == pytest.approx(base_err, rel=1e-2)          # the 1 %
    assert err == pytest.approx(base_err, rel=1e-5)          # in fact: the same loop
    np.testing.assert_allclose(qs, base_qs, atol=1e-4)


@pytest.mark.parametrize("solver", ["rti", "rti-hpipm"])
def test_real_time_iteration_stays_within_two_percent(solver, baseline_loop):
    err, _ = closed_loop(ShapeMPC(Sinusoid(), solver=solver), 150)
    base_err, _ = baseline_loop
    assert err == pytest.approx(base_err, rel=2e-2)
    assert err != base_err                                    # it is NOT the converged loop


def _second_rti_plan(mpc):
    q = paper_initial_state()
    first = mpc.solve(q, current=CURRENT)
    q1 = rk4_step(kinematic_model, q, first.u[0], 0.1, CURRENT)
    return mpc.solve(q1, current=CURRENT), q1


def test_rti_qp_equals_an_active_set_solution_of_the_same_qp():
    """One Gauss-Newton QP from the same shifted plan: the banded IPM (tight tolerance) gives
    the solution of the active-set method qrqp (exact up to rounding) and HPIPM agrees to its
    tolerance."""
    mpc = ShapeMPC(Sinusoid(), solver="rti", tol=1e-11)
    plan, q1 = _second_rti_plan(mpc)
    assert mpc.constraint_report(plan, q1).max_violation < 1e-9   # linear limits: feasible
    exact = ShapeMPC(Sinusoid(), solver="rti-qrqp", tol=1e-11)
    ref, _ = _second_rti_plan(exact)
    np.testing.assert_allclose(plan.u, ref.u, atol=1e-7)
    assert plan.cost == pytest.approx(ref.cost, rel=1e-10)
    hp, _ = _second_rti_plan(ShapeMPC(Sinusoid(), solver="rti-hpipm"))
    np.testing.assert_allclose(hp.u, ref.u, atol=1e-4)
    with pytest.raises(ValueError, match="qp must be"):
        RTIBackend(exact.ocp, exact.settings.solver_options, name="rti", qp="osqp")


@pytest.fixture(scope="module")
def ocp_and_point():
    mpc = ShapeMPC(Sinusoid(), solver="ipm", horizon=1.0, tol=1e-11)
    q0 = np.r_[0.3, 0.2, np.deg2rad([10, 0, -15, -5, 10, 20])]
    plan = mpc.solve(q0, current=CURRENT)
    return mpc, mpc.backend.view, plan, q0


def _dense_eliminated_cost(mpc, q0):
    """The cost (11a) as a CasADi function of x = (q_1..q_M), written from the stage functions."""
    f, s = mpc.functions, mpc.settings
    nq, M = s.n_links + 2, s.steps
    x = ca.SX.sym("x", nq * M)
    Qs = [ca.DM(q0)] + [x[j * nq:(j + 1) * nq] for j in range(M)]
    cbar = ca.vertcat(ca.DM(CURRENT), ca.DM.zeros(nq - 2))
    J = 0
    for j in range(M):
        u = (Qs[j + 1] - Qs[j]) / s.dt - cbar
        J += s.dt * f["stage_cost"](Qs[j], u, ca.DM(CURRENT))
    J += f["terminal_cost"](Qs[M])
    H, g = ca.hessian(J, x)
    return ca.Function("J", [x], [J, g, H])


def _band_to_dense(band, kd, n):
    ab = band.reshape(kd + 1, n, order="F")
    A = np.zeros((n, n))
    for d in range(kd + 1):
        idx = np.arange(n - d)
        A[idx + d, idx] = ab[d, : n - d]
        A[idx, idx + d] = ab[d, : n - d]
    return A


def test_banded_evaluation_equals_the_dense_hessian(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    x = ocp.to_x(plan.q) + 0.01 * np.random.default_rng(3).standard_normal(ocp.nx)
    J, g, H = (np.asarray(v, dtype=float) for v in _dense_eliminated_cost(mpc, q0)(x))
    f, grad, band = ocp.evaluate(x, q0, CURRENT)
    assert f == pytest.approx(J.item(), rel=1e-12)
    np.testing.assert_allclose(grad, g.ravel(), atol=1e-10)
    np.testing.assert_allclose(_band_to_dense(band, ocp.kd, ocp.nx), H, atol=1e-9)
    # nothing outside the band: the Hessian really is block-tridiagonal
    i, j = np.nonzero(np.abs(H) > 0)
    assert np.abs(i - j).max() <= ocp.kd == 2 * (mpc.n_links + 2) - 1


def test_gauss_newton_band_is_the_residual_jacobian_product(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    f, s = mpc.functions, mpc.settings
    nq, M = s.n_links + 2, s.steps
    x = ca.SX.sym("x", nq * M)
    Qs = [ca.DM(q0)] + [x[j * nq:(j + 1) * nq] for j in range(M)]
    cbar = ca.vertcat(ca.DM(CURRENT), ca.DM.zeros(nq - 2))
    r = ca.vertcat(*[np.sqrt(s.dt) * f["stage_residual"](Qs[j], (Qs[j + 1] - Qs[j]) / s.dt - cbar,
                                                         ca.DM(CURRENT)) for j in range(M)],
                   f["terminal_residual"](Qs[M]))
    Jr = ca.jacobian(r, x)
    F = ca.Function("gn", [x], [ca.sumsqr(r), 2 * ca.mtimes(Jr.T, Jr), 2 * ca.mtimes(Jr.T, r)])
    xv = ocp.to_x(plan.q)
    cost, H, g = (np.asarray(v, dtype=float) for v in F(xv))
    fv, grad, band = ocp.evaluate(xv, q0, CURRENT, gauss_newton=True)
    assert fv == pytest.approx(cost.item(), rel=1e-12) == pytest.approx(plan.cost, rel=1e-12)
    np.testing.assert_allclose(grad, g.ravel(), atol=1e-10)
    np.testing.assert_allclose(_band_to_dense(band, ocp.kd, ocp.nx), H, atol=1e-9)


def test_residuals_square_to_the_costs(ocp_and_point):
    mpc = ocp_and_point[0]
    f = mpc.functions
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, u, vc = rng.standard_normal(8), rng.standard_normal(8), rng.standard_normal(2)
        assert float(ca.sumsqr(f["stage_residual"](q, u, vc))) == pytest.approx(
            float(f["stage_cost"](q, u, vc)), rel=1e-12)
        assert float(ca.sumsqr(f["terminal_residual"](q))) == pytest.approx(
            float(f["terminal_cost"](q)), rel=1e-12)


def test_linear_constraints_reproduce_joint_angles_and_inputs(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    c = ocp.C @ ocp.to_x(plan.q) + ocp.offsets(q0, CURRENT)
    nj = ocp.layout["joint_limits"].size
    assert ocp.layout["rate_limits"].start == nj          # the joints' rows, then the inputs
    np.testing.assert_allclose(c[:nj], plan.joint_angles[1:].ravel(), atol=1e-12)
    np.testing.assert_allclose(c[nj:], plan.u.ravel(), atol=1e-10)
    qs, us = ocp.to_plan(ocp.to_x(plan.q), q0, CURRENT)
    np.testing.assert_allclose(us, plan.u, atol=1e-10)
    # the eliminated inputs reproduce the dynamics (11b) exactly
    f = mpc.functions["dynamics"]
    for j in range(len(us)):
        np.testing.assert_allclose(np.asarray(f(qs[j], us[j], CURRENT)).ravel(), qs[j + 1],
                                   atol=1e-12)


def test_ipm_from_the_optimum_stays_and_from_a_perturbed_start_returns(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    z = limit_multipliers(ocp, plan.multipliers)     # the cold solve's (ipopt's), read by group
    res = solve_ipm(ocp, ocp.to_x(plan.q), q0, CURRENT, z, tol=1e-10)
    assert res.converged and res.iterations <= 3
    np.testing.assert_allclose(res.x, ocp.to_x(plan.q), atol=1e-6)
    x_bad = ocp.to_x(plan.q) + 0.05 * np.random.default_rng(1).standard_normal(ocp.nx)
    res2 = solve_ipm(ocp, x_bad, q0, CURRENT, tol=1e-10, max_iter=60)
    assert res2.converged
    np.testing.assert_allclose(res2.x, ocp.to_x(plan.q), atol=1e-6)
    # complementarity: multipliers only on active limits, all >= 0
    assert (res2.z >= 0).all()


def test_shift_duals_moves_one_stage(ocp_and_point):
    ocp = ocp_and_point[1]
    m = ocp.lo.size
    z = np.arange(2 * m, dtype=float)
    zs = ocp.shift_duals(z)
    n1, nq, nj = ocp.layout["joint_limits"].rows, ocp.nq, ocp.layout["joint_limits"].size
    for half in (0, m):
        np.testing.assert_array_equal(zs[half:half + nj - n1], z[half + n1:half + nj])
        np.testing.assert_array_equal(zs[half + nj - n1:half + nj], z[half + nj - n1:half + nj])
        np.testing.assert_array_equal(zs[half + nj:half + m - nq], z[half + nj + nq:half + m])
    assert z[0] == 0                                           # the input is not modified


def test_ipm_falls_back_to_ipopt_and_says_so():
    mpc = ShapeMPC(Sinusoid(), solver="ipm", horizon=1.0, ipm_max_iter=0)   # every warm solve
                                                                           # must fall back
    q = paper_initial_state()
    plan = mpc.solve(q, current=CURRENT)
    q1 = rk4_step(kinematic_model, q, plan.u[0], 0.1, CURRENT)
    plan1 = mpc.solve(q1, current=CURRENT)
    assert plan1.success and mpc.backend.fallbacks == 1
    status = plan1.status
    assert status.fallback and status.solver == "ipopt" and status.code == "Solve_Succeeded"
    assert status.fallback_from.solver == "ipm" and status.fallback_from.code == "iteration limit"
    assert not status.fallback_from.success and status.solve_time >= status.fallback_from.solve_time
    ref = ShapeMPC(Sinusoid(), solver="ipopt", horizon=1.0).solve(q1, current=CURRENT)
    np.testing.assert_allclose(plan1.u[0], ref.u[0], atol=1e-6)


def test_structured_solver_refuses_a_nonlinear_step():
    """A problem whose inputs cannot be eliminated is refused by the banded view, and a false
    claim that they can is caught by the problem's own check."""
    from snaketutor.ocp import Parameter
    x, u, v = ca.SX.sym("q", 4), ca.SX.sym("u", 4), ca.SX.sym("v", 2)
    nonlinear = ca.Function("f", [x, u, v], [x + 0.1 * ca.sin(u)])
    cost = ca.Function("L", [x, u, v], [ca.sumsqr(u)])
    end = ca.Function("E", [x], [ca.sumsqr(x)])
    plain = dict(name="a nonlinear OCP", nx=4, nu=4, M=3, dt=0.1,
                 parameters=(Parameter("current", 2, "[m/s]"),), dynamics=nonlinear,
                 stage_cost=cost, terminal_cost=end)
    with pytest.raises(ValueError, match="eliminable from the dynamics"):
        BandedOCP(StageOCP(**plain))
    x1 = ca.SX.sym("q_next", 4)
    wrong = ca.Function("u_of_q", [x, x1, v], [(x1 - x) / 0.1])    # not the inverse of f
    claim = StageOCP(**plain, eliminate=wrong,
                     capabilities=Capabilities(eliminable_inputs=True))
    with pytest.raises(ValueError, match="not eliminable as claimed"):
        claim.check()
    with pytest.raises(ValueError, match="needs eliminable_inputs"):
        BACKENDS.check("ipm", problem=StageOCP(**plain))


def test_ipm_on_another_path_and_robot_size():
    """Not tied to the paper's case: a circle, four links, a shorter horizon."""
    for solver in ("ipm", "ipopt"):
        mpc = ShapeMPC(Circle(radius=2.0), n_links=4, horizon=0.6, solver=solver)
        q = np.r_[2.3, 0.0, np.deg2rad([90, 95, 100, 90])]
        us = []
        for _ in range(15):
            plan = mpc.solve(q, current=(0.1, 0.0))
            q = rk4_step(kinematic_model, q, plan.u[0], 0.1, (0.1, 0.0))
            us.append(plan.u[0])
        if solver == "ipm":
            u_ipm = np.array(us)
            assert mpc.backend.fallbacks == 0
    np.testing.assert_allclose(u_ipm, np.array(us), atol=1e-5)


def test_jit_and_interpreter_give_the_same_numbers():
    if not jit_mod.compiler_available():
        pytest.skip("no C compiler")
    plans = [ShapeMPC(Sinusoid(), horizon=0.5, solver="ipm", jit=j).solve(
        paper_initial_state(), current=CURRENT) for j in (True, False)]
    np.testing.assert_allclose(plans[0].u, plans[1].u, atol=1e-12)


def test_jit_without_a_compiler_warns_and_interprets(monkeypatch):
    monkeypatch.setattr(jit_mod, "compiler_available", lambda: False)
    monkeypatch.setattr(jit_mod, "_warned", False)
    with pytest.warns(jit_mod.JITUnavailableWarning, match="no working C compiler"):
        opts = jit_mod.jit_options("x")
    assert opts == {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")                         # warned once per process only
        assert jit_mod.jit_options("y") == {}
    assert jit_mod.jit_options("z", enabled=False) == {}


def test_jit_compiler_cache_compiles_a_source_once(tmp_path, monkeypatch):
    """gcc, found on PATH as the wrapper finds it, is a script that logs its calls and runs
    the real one: the second compilation of a source comes from the cache."""
    if not jit_mod.compiler_available():
        pytest.skip("no C compiler")
    monkeypatch.setenv("SNAKETUTOR_JIT_CACHE", str(tmp_path / "cache"))
    log, folder = tmp_path / "calls.log", tmp_path / "bin"
    folder.mkdir()
    (folder / "gcc").write_text(f'#!/bin/sh\necho "$*" >> {shlex.quote(str(log))}\n'
                                f'exec {shlex.quote(shutil.which("gcc"))} "$@"\n')
    (folder / "gcc").chmod(0o755)
    monkeypatch.setenv("PATH", f"{folder}{os.pathsep}{os.environ['PATH']}")
    src = tmp_path / "f.c"
    src.write_text("double f(double x) { return 2.0 * x; }\n")

    def calls():
        return [c for c in log.read_text().splitlines() if " -c " in c] if log.exists() else []

    for k in range(2):
        assert _jitcc.main(["-O1", "-fPIC", "-c", str(src), "-o", str(tmp_path / f"o{k}.o")]) == 0
    assert len(calls()) == 1                                   # the second came from the cache
    assert (tmp_path / "o0.o").read_bytes() == (tmp_path / "o1.o").read_bytes()
    assert len(list((tmp_path / "cache").glob("*.o"))) == 1
    src.write_text("double f(double x) { return 3.0 * x; }\n")  # new source: compiled again
    assert _jitcc.main(["-O1", "-fPIC", "-c", str(src), "-o", str(tmp_path / "o2.o")]) == 0
    assert len(calls()) == 2


def test_bad_jit_argument_is_refused():
    with pytest.raises(TypeError, match="jit must be True, False or None"):
        ShapeMPC(Sinusoid(), jit="yes")


def test_backend_list_names_the_default_first():
    assert next(iter(BACKENDS)) == "ipm" and "(default)" in BACKENDS["ipm"].description
    assert ShapeMPC(Sinusoid(), horizon=0.2).solver_name == "ipm"


def test_a_failure_of_ipm_and_its_fallback_is_explained_in_words():
    """Infeasible from a warm start: ipm gives up, ipopt (the fallback) too; the message says
    both and names the violated limit."""
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, angular_rate_limit=np.deg2rad(5.0))
    q = paper_initial_state()
    mpc.solve(q, current=CURRENT)                              # cold: fine
    bad = np.r_[q[:2], np.deg2rad([40, 0, 0, 0, 0, 0])]        # joint 1 at 40 deg > 25 deg
    with pytest.raises(MPCSolveError) as info:
        mpc.solve(bad, current=CURRENT)
    msg = str(info.value)
    assert "the structured interior point stopped" in msg and "ipopt, its fallback" in msg
    assert "joint 1" in msg and "cannot be back within the joint limit" in msg
    assert mpc.backend.fallbacks == 1


def test_jit_leaves_the_working_folder_clean(tmp_path, monkeypatch):
    """CasADi's nlpsol writes its generated C file into the current folder; ours go to the
    cache's scratch folder, and the compiled solver gives the interpreted one's numbers."""
    if not jit_mod.compiler_available():
        pytest.skip("no C compiler")
    monkeypatch.chdir(tmp_path)
    plans = []
    for solver, jit in (("ipopt", True), ("ipm", True), ("ipopt", False)):
        mpc = ShapeMPC(Sinusoid(), horizon=0.2, solver=solver, jit=jit)
        q = paper_initial_state()
        mpc.solve(q, current=CURRENT)
        plans.append(mpc.solve(q, current=CURRENT))              # warm: the compiled solver
    assert list(tmp_path.iterdir()) == []
    np.testing.assert_allclose(plans[0].u, plans[2].u, atol=1e-9)
    np.testing.assert_allclose(plans[1].u, plans[2].u, atol=1e-6)


def test_ipm_matches_ipopt_on_random_scenarios():
    """Seeded random starts, currents, paths and horizons: the structured interior point and
    ipopt apply the same inputs (tol 1e-9), and ipopt rarely has to take over."""
    from snaketutor.paths import Line
    rng = np.random.default_rng(42)
    solves = fallbacks = 0
    for trial in range(6):
        path = [Sinusoid(), Line(0.5), Circle(2.5)][trial % 3]
        horizon = [0.5, 1.0, 2.0][(trial + trial // 3) % 3]
        current = rng.uniform(-0.3, 0.3, 2)
        q = np.r_[rng.uniform(-1.5, 1.5, 2),
                  rng.uniform(-0.3, 0.3) + np.cumsum(rng.uniform(-0.2, 0.2, 6))]
        if isinstance(path, Circle):
            q[:2] = [2.5 + rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)]
        ipm = ShapeMPC(path, horizon=horizon, tol=1e-9)
        ipopt = ShapeMPC(path, horizon=horizon, solver="ipopt", tol=1e-9)
        for _ in range(30):
            a, b = ipm.solve(q, current=current), ipopt.solve(q, current=current)
            np.testing.assert_allclose(a.u[0], b.u[0], atol=1e-5)
            q = rk4_step(kinematic_model, q, b.u[0], 0.1, current)
            solves += 1
        fallbacks += ipm.backend.fallbacks
    assert fallbacks <= 0.05 * solves


def test_a_failing_compilation_falls_back_to_the_interpreter(monkeypatch, tmp_path):
    """gcc found, but the compiled code cannot be built: a warning, then the same numbers."""
    import snaketutor.solvers.banded as banded_mod
    broken = {"jit": True, "compiler": "shell", "jit_temp_suffix": False, "jit_name": "broken",
              "jit_cleanup": False, "jit_options": {"compiler": "false", "verbose": False,
                                                    "directory": f"{tmp_path}/"}}
    monkeypatch.setattr(banded_mod, "jit_options",
                        lambda name, enabled=True, cache=None: dict(broken) if enabled else {})
    with pytest.warns(jit_mod.JITUnavailableWarning, match="JIT compilation failed"):
        mpc = ShapeMPC(Sinusoid(), horizon=0.5, solver="ipm", jit=True)
    ref = ShapeMPC(Sinusoid(), horizon=0.5, solver="ipm", jit=False)
    for m in (mpc, ref):
        m.solve(paper_initial_state(), current=CURRENT)
    q1 = paper_initial_state() + 0.01
    np.testing.assert_allclose(mpc.solve(q1, current=CURRENT).u, ref.solve(q1, current=CURRENT).u,
                               atol=1e-12)


def test_jit_works_where_the_cache_cannot_be_written(tmp_path, monkeypatch):
    """The cache folder cannot be created (here: a file is in its place, which stops root as
    well): compiled anyway, in the temporary folder, and nothing cached."""
    if not jit_mod.compiler_available():
        pytest.skip("no C compiler")
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("SNAKETUTOR_JIT_CACHE", str(blocker / "cache"))
    jit_mod.clear_caches()
    try:
        x = ca.SX.sym("x", 3)
        f = ca.Function("f", [x], [ca.sin(x) * x], jit_mod.jit_options("ro_test"))
        np.testing.assert_allclose(np.asarray(f([1.0, 2.0, 3.0])).ravel(),
                                   np.sin([1.0, 2.0, 3.0]) * [1.0, 2.0, 3.0])
        assert blocker.read_text() == "" and list(tmp_path.iterdir()) == [blocker]
    finally:
        jit_mod.clear_caches()


# ---- the structured interior point itself (fast: what mutation testing of ipm runs)

def _perturbed(ocp, plan, scale=0.05, seed=1):
    return ocp.to_x(plan.q) + scale * np.random.default_rng(seed).standard_normal(ocp.nx)


def test_ipm_reports_every_iteration_and_the_time_of_each_part(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    trace, timings = [], {}
    start = time.perf_counter()
    res = solve_ipm(ocp, _perturbed(ocp, plan), q0, CURRENT, tol=1e-10, max_iter=60,
                    trace=trace, timings=timings)
    elapsed = time.perf_counter() - start
    assert isinstance(res, IPMResult) and res.converged and res.status == "converged"
    assert [t["iteration"] for t in trace] == list(range(res.iterations + 1))
    assert set(trace[0]) == {"iteration", "dual", "primal", "mu", "min_slack", "max_sigma",
                             "reg"}
    assert trace[0]["reg"] == 0.0 and all(t["min_slack"] > 0 for t in trace)
    assert all(t["max_sigma"] > 0 and t["mu"] > 0 for t in trace)
    last = trace[-1]
    assert res.kkt_error <= 1e-10 and max(last["primal"], last["mu"]) <= res.kkt_error
    assert trace[0]["mu"] > 1e3 * last["mu"]                # the barrier was driven down
    assert res.cost == pytest.approx(ocp.cost(res.x, q0, CURRENT), rel=1e-12)
    assert res.cost == pytest.approx(plan.cost, rel=1e-7)   # ipopt's optimum, to its tol
    # every part timed, and together no longer than the call
    assert set(timings) == set(BANDED_PARTS) and all(v > 0 for v in timings.values())
    assert sum(timings.values()) <= elapsed
    assert res.z.shape == (ocp.n_limits,) and (res.z > 0).all()
    # the error it stops on is the largest of the scaled dual residual, primal residual, mu
    grad = ocp.evaluate(res.x, q0, CURRENT)[1]
    assert res.kkt_error == pytest.approx(max(last["dual"] / max(1.0, np.abs(grad).max()),
                                              last["primal"], last["mu"]), rel=1e-12)
    # the times are added to what the dict already holds
    held = dict.fromkeys(BANDED_PARTS, 100.0)
    start = time.perf_counter()
    solve_ipm(ocp, _perturbed(ocp, plan), q0, CURRENT, tol=1e-10, max_iter=60, timings=held)
    elapsed = time.perf_counter() - start
    assert all(v > 100.0 for v in held.values()) and sum(held.values()) - 400.0 <= elapsed


def _slacks(ocp, x, q0):
    """The limits' slacks ``G x + h`` at ``x``, raised to the solver's least slack 1e-6."""
    return np.maximum(ocp.G @ x + ocp.limit_offsets(q0, CURRENT), 1e-6)


def test_ipm_starts_its_multipliers_as_documented(ocp_and_point):
    """z = 1e-4 / s by default, a given z raised to 1e-10 and to mu_floor / s."""
    mpc, ocp, plan, q0 = ocp_and_point
    x = _perturbed(ocp, plan)
    s = _slacks(ocp, x, q0)
    for z, mu_floor, z_start in [
            (None, 1e-9, 1e-4 / s),
            (np.zeros(ocp.n_limits), 1e-9, np.maximum(1e-10, 1e-9 / s)),
            (np.zeros(ocp.n_limits), 0.0, np.full(ocp.n_limits, 1e-10)),
            (np.full(ocp.n_limits, 0.5), 1e-9, np.full(ocp.n_limits, 0.5))]:
        trace = []
        solve_ipm(ocp, x, q0, CURRENT, z, max_iter=0, mu_floor=mu_floor, trace=trace)
        first = trace[0]
        assert first["mu"] == pytest.approx(np.mean(s * z_start), rel=1e-12)
        assert first["max_sigma"] == pytest.approx(np.max(z_start / s), rel=1e-12)
        assert first["min_slack"] == pytest.approx(s.min(), rel=1e-12)


def test_ipm_from_a_start_outside_the_limits_ends_inside_them(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    zigzag = np.zeros((ocp.M, ocp.nq))
    zigzag[:, 2:] = 0.1 * (-1.0) ** np.arange(ocp.nq - 2)      # every joint bent 0.2 rad more
    x = ocp.to_x(plan.q) + zigzag.ravel()
    g = ocp.G @ x + ocp.limit_offsets(q0, CURRENT)
    assert g.min() < -0.1
    trace = []
    res = solve_ipm(ocp, x, q0, CURRENT, tol=1e-10, max_iter=80, trace=trace)
    assert trace[0]["primal"] == pytest.approx(np.abs(np.minimum(g - 1e-6, 0.0)).max(),
                                               rel=1e-12)
    assert res.converged
    assert (ocp.G @ res.x + ocp.limit_offsets(q0, CURRENT)).min() >= -1e-9
    np.testing.assert_allclose(res.x, ocp.to_x(plan.q), atol=1e-6)


def test_ipm_stops_at_its_iteration_limit_and_on_non_finite_iterates(ocp_and_point):
    mpc, ocp, plan, q0 = ocp_and_point
    x_bad = _perturbed(ocp, plan)
    for max_iter in (0, 2):
        res = solve_ipm(ocp, x_bad, q0, CURRENT, tol=1e-10, max_iter=max_iter)
        assert (res.converged, res.status, res.iterations) == (False, "iteration limit",
                                                               max_iter)
        assert res.kkt_error > 1e-10 and np.isfinite(res.cost)
        assert res.z.shape == (ocp.n_limits,) and (res.z > 0).all()
    np.testing.assert_array_equal(solve_ipm(ocp, x_bad, q0, CURRENT, max_iter=0).x, x_bad)
    # the defaults: tol 1e-8 and 30 iterations
    res = solve_ipm(ocp, x_bad, q0, CURRENT)
    assert res.converged and 1e-10 < res.kkt_error <= 1e-8
    res = solve_ipm(ocp, x_bad, q0, CURRENT, tol=0.0)    # never met
    assert (res.converged, res.status, res.iterations) == (False, "iteration limit", 30)
    for start, iterations in [(np.nan, 0), (1e300, 0), (1e150, 1)]:
        with warnings.catch_warnings():
            warnings.simplefilter("error")                # and without a numpy warning
            res = solve_ipm(ocp, np.full(ocp.nx, start), q0, CURRENT)
        assert not res.converged and res.status == "nan or inf in the iterates"
        assert res.iterations == iterations and not np.isfinite(res.kkt_error)


def test_ipm_as_a_qp_with_the_exact_hessian_at_the_optimum_returns_it(ocp_and_point):
    """The QP of the real-time iteration built at the optimum x* with the exact Hessian has
    x* as its solution (the NLP's KKT conditions at x* are the QP's)."""
    mpc, ocp, plan, q0 = ocp_and_point
    z = limit_multipliers(ocp, plan.multipliers)       # the cold solve's, read by group
    x_star = solve_ipm(ocp, ocp.to_x(plan.q), q0, CURRENT, z, tol=1e-12).x
    _, grad, band = ocp.evaluate(x_star, q0, CURRENT)
    res = solve_ipm(ocp, _perturbed(ocp, plan, seed=4), q0, CURRENT, tol=1e-12, max_iter=80,
                    model=(grad, band, x_star))
    assert res.converged and np.isnan(res.cost)           # a QP's cost is not the NLP's
    np.testing.assert_allclose(res.x, x_star, atol=1e-10)
    # a Newton matrix that no multiple of the identity repairs is reported, not factorised
    hopeless = np.zeros_like(band)
    hopeless[::ocp.kd + 1] = -1e30
    res = solve_ipm(ocp, x_star, q0, CURRENT, model=(grad, hopeless, x_star))
    assert not res.converged
    assert res.status == "the Newton matrix could not be made positive definite"


def _holding(ocp, q0):
    """x of the robot holding q0 over the horizon: every limit comfortably slack."""
    return ocp.to_x(np.tile(q0, (ocp.M + 1, 1)))


def test_ipm_repairs_an_indefinite_newton_matrix_by_the_first_multiple_that_works(
        ocp_and_point):
    """A QP with one direction of negative curvature -3000: the identity is added in steps of
    ten from 100 reg_min (reg_min = 1e-8 where the diagonal is below 1) until the factorisation
    works (1e4 here, the twelfth try), the next iteration starts from a third of it; beyond
    twelve tries the failure is reported."""
    mpc, ocp, plan, q0 = ocp_and_point
    x = _holding(ocp, q0)
    assert (ocp.G @ x + ocp.limit_offsets(q0, CURRENT)).min() > 0.1
    band = np.zeros((ocp.kd + 1) * ocp.nx)
    band[ocp.kd + 1] = -3e3                                # the diagonal entry of column 1
    trace = []
    solve_ipm(ocp, x, q0, CURRENT, max_iter=2, model=(np.zeros(ocp.nx), band, x), trace=trace)
    assert [t["reg"] for t in trace] == pytest.approx([0.0, 1e4, 1e4 / 3], rel=1e-12)
    band[ocp.kd + 1] = -3e4
    res = solve_ipm(ocp, x, q0, CURRENT, max_iter=2, model=(np.zeros(ocp.nx), band, x))
    assert res.status == "the Newton matrix could not be made positive definite"
    assert res.iterations == 0 and not res.converged


@pytest.fixture(scope="module")
def obstacle_problem():
    """A disc beside the robot's tail at the paper's start: the margin's rows are active in
    the first plan (solved cold, by ipopt)."""
    disc = Disc((0.0, -0.7), 0.15)
    mpc = ShapeMPC(Sinusoid(), obstacles=[disc], horizon=0.5, tol=1e-10)
    q0 = paper_initial_state()
    return mpc, disc, q0, mpc.solve(q0, current=CURRENT)


def test_ipm_keeps_the_obstacle_margin_from_a_perturbed_start(obstacle_problem):
    mpc, disc, q0, plan = obstacle_problem
    ocp = mpc.backend.view
    d_plan = link_clearances(plan.q[1:], [disc], 0.2)
    assert d_plan.min() >= 0.05 - 1e-6                     # the margin kept at the samples
    assert mpc.constraint_report(plan, q0).active_obstacles   # and active in ipopt's plan
    res = solve_ipm(ocp, _perturbed(ocp, plan, scale=0.02), q0, CURRENT, tol=1e-10,
                    max_iter=80)
    assert res.converged
    np.testing.assert_allclose(res.x, ocp.to_x(plan.q), atol=1e-6)
    qs, _ = ocp.to_plan(res.x, q0, CURRENT)
    d = link_clearances(qs[1:], [disc], 0.2)
    assert d.min() >= 0.05 - 1e-7
    z_obstacles = res.z[ocp.n_limits:]                     # the rows' multipliers
    assert z_obstacles.size > 0 and (z_obstacles > 0).all() and z_obstacles.max() > 1e-3
    assert res.cost == pytest.approx(plan.cost, rel=1e-7)
    # timed, and mu the mean over the limits and the obstacle rows alike (1e-4 at the start)
    trace, timings = [], {}
    again = solve_ipm(ocp, _perturbed(ocp, plan, scale=0.02), q0, CURRENT, tol=1e-10,
                      max_iter=80, trace=trace, timings=timings)
    np.testing.assert_array_equal(again.x, res.x)
    assert set(timings) == set(BANDED_PARTS) and all(v > 0 for v in timings.values())
    assert trace[0]["mu"] == pytest.approx(1e-4, rel=1e-12)


def test_ipm_sizes_its_repair_by_the_hessian_where_there_are_obstacle_rows(obstacle_problem):
    """With obstacle rows reg_min is 1e-8 times the largest diagonal entry of the Lagrangian's
    Hessian (here the one negative entry, -2500): the repair is 2500 or ten times that."""
    mpc, disc, q0, plan = obstacle_problem
    ocp = mpc.backend.view
    x = _holding(ocp, q0)
    band = np.zeros((ocp.kd + 1) * ocp.nx)
    band[ocp.kd + 1] = -2.5e3
    trace = []
    solve_ipm(ocp, x, q0, CURRENT, max_iter=1, model=(np.zeros(ocp.nx), band, x), trace=trace)
    ratio = trace[1]["reg"] / 2.5e3
    assert min(abs(ratio - 1.0), abs(ratio - 10.0)) < 1e-9


def test_ipopts_multipliers_are_converted_into_ipms_rows(ocp_and_point):
    """A cold ipopt solve's multipliers (NLPMultipliers) in the interior point's rows: warm-
    started with them at ipopt's optimum, it stays there within three iterations."""
    from snaketutor.solvers.base import NLPMultipliers, SolveRequest
    from snaketutor.solvers.nlpsol import ColdIpopt

    mpc, ocp, _, q0 = ocp_and_point
    ipopt = ColdIpopt(mpc.ocp, mpc.settings.solver_options)
    guess = mpc.initial_guess(q0, CURRENT)
    sol = ipopt.solve(SolveRequest(q0, CURRENT, *guess, None, guess))
    assert sol.status.success and isinstance(sol.multipliers, NLPMultipliers)
    z = limit_multipliers(ocp, sol.multipliers)
    assert z.shape == (ocp.n_limits,) and (z >= 0).all()
    res = solve_ipm(ocp, ocp.to_x(sol.x), q0, CURRENT, z, tol=1e-9)
    assert res.converged and res.iterations <= 3
    np.testing.assert_allclose(res.x, ocp.to_x(sol.x), atol=1e-6)
    in_rows = LimitMultipliers(z)                            # already in ipm's rows
    np.testing.assert_array_equal(limit_multipliers(ocp, in_rows), z)


def test_a_warm_ipm_solve_reports_its_status_and_timings_and_agrees_with_ipopt():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, tol=1e-10)
    q = paper_initial_state()
    first = mpc.solve(q, current=CURRENT)
    assert first.status.solver == "ipopt"                  # a run's first solve is cold
    q1 = rk4_step(kinematic_model, q, first.u[0], 0.1, CURRENT)
    with mpc.backend.profiling():
        start = time.perf_counter()
        plan = mpc.solve(q1, current=CURRENT)
        elapsed = time.perf_counter() - start
    st = plan.status
    assert 0 < st.solve_time <= elapsed
    assert (st.success, st.solver, st.code) == (True, "ipm", "converged")
    assert st.message == "the structured interior point converged"
    assert st.iterations >= 1 and st.fallback_from is None and mpc.backend.fallbacks == 0
    assert set(st.timings) == set(BANDED_PARTS)
    assert 0 < sum(st.timings.values()) <= st.solve_time
    q2 = rk4_step(kinematic_model, q1, plan.u[0], 0.1, CURRENT)
    assert mpc.solve(q2, current=CURRENT).status.timings == {}   # outside profiling()
    ref = ShapeMPC(Sinusoid(), horizon=0.5, solver="ipopt", tol=1e-10)
    ref.solve(q, current=CURRENT)
    want = ref.solve(q1, current=CURRENT)
    np.testing.assert_allclose(plan.q, want.q, atol=1e-6)
    np.testing.assert_allclose(plan.u, want.u, atol=1e-5)
    assert plan.cost == pytest.approx(want.cost, rel=1e-8)
    loose = ShapeMPC(Sinusoid(), horizon=0.5, tol=1e-2)    # the tolerance is the settings'
    loose.solve(q, current=CURRENT)
    assert loose.solve(q1, current=CURRENT).status.iterations < st.iterations


def test_ipms_fallback_names_the_attempt_and_jit_is_reported():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, ipm_max_iter=1, jit=False)
    assert mpc.backend.jit is False
    q = paper_initial_state()
    mpc.solve(q, current=CURRENT)
    start = time.perf_counter()
    plan = mpc.solve(q + 0.02, current=CURRENT)
    elapsed = time.perf_counter() - start
    st, attempt = plan.status, plan.status.fallback_from
    assert plan.success and st.solver == "ipopt" and mpc.backend.fallbacks == 1
    assert (st.code, st.message) == ("Solve_Succeeded", "ipopt converged")   # ipopt's own
    assert st.iterations > 1 and st.timings and all(v >= 0 for v in st.timings.values())
    assert attempt.success is False and attempt.solver == "ipm"
    assert attempt.message == ("the structured interior point stopped (iteration limit after "
                               "1 iterations)")
    assert attempt.iterations == 1 and attempt.code == "iteration limit"
    assert 0 < attempt.solve_time <= st.solve_time <= elapsed
    # ipopt's multipliers, read by group into ipm's rows for the next warm solve
    assert isinstance(plan.multipliers, NLPMultipliers)
    z = limit_multipliers(mpc.backend.view, plan.multipliers)
    assert z.shape == (mpc.backend.view.n_rows,) and (z >= 0).all()
    assert isinstance(mpc.solve(q + 0.03, current=CURRENT).multipliers, (LimitMultipliers,
                                                                         NLPMultipliers))
    assert mpc.backend.fallbacks == 2
    backend = IpmBackend(mpc.ocp, mpc.settings.solver_options)     # its defaults
    assert backend.name == "ipm" and backend.jit is False
    if jit_mod.compiler_available():
        assert ShapeMPC(Sinusoid(), horizon=0.5, jit=True).backend.jit is True
    with pytest.raises(TypeError, match="^multipliers must be Multipliers, got float$"):
        limit_multipliers(mpc.backend.view, 3.0)


def test_the_ipm_backend_starts_from_the_requests_shifted_multipliers_and_plan():
    """IpmBackend.solve is solve_ipm from the shifted guess and the shifted multipliers of
    the request; stopped at its iteration limit it still returns the whole plan (q and u)."""
    from snaketutor.solvers.base import SolveRequest

    mpc = ShapeMPC(Sinusoid(), solver="ipm", horizon=1.0, ipm_max_iter=0)
    q0 = paper_initial_state()
    plan = mpc.solve(q0, current=CURRENT)                     # cold (ipopt): its multipliers
    backend = IpmBackend(mpc.ocp, mpc.settings.solver_options)
    ocp = backend.view
    z = 0.3 + np.arange(ocp.n_limits) / ocp.n_limits            # well above every floor
    guess = mpc.initial_guess(q0, CURRENT)
    sol = backend.solve(SolveRequest(q0, CURRENT, plan.q, plan.u, LimitMultipliers(z), guess))
    st = sol.status
    assert (st.success, st.code, st.iterations) == (False, "iteration limit", 0)
    assert st.message == ("the structured interior point stopped (iteration limit after 0 "
                          "iterations)")
    want = solve_ipm(ocp, ocp.to_x(plan.q), q0, CURRENT, ocp.shift_duals(z), max_iter=0)
    np.testing.assert_array_equal(sol.multipliers.z, want.z)
    qs, us = ocp.to_plan(want.x, q0, CURRENT)
    np.testing.assert_array_equal(sol.x, qs)
    np.testing.assert_array_equal(sol.u, us)
    assert sol.u.shape == plan.u.shape
    with pytest.raises(TypeError, match=r"^ocp must be a BandedOCP \(the ipm back-end's "
                                        r"view\), got 3\.0 \(float\)$"):
        limit_multipliers(3.0, LimitMultipliers(z))


def test_ipm_holds_the_obstacle_margin_tightened_by_its_row_parameter(obstacle_problem):
    """p_rows, the margin's tightening [m]: 0 is the default; 0.03 keeps every link 0.08 m
    from the disc where the plain margin (0.05 m) is active."""
    mpc, disc, q0, plan = obstacle_problem
    ocp = mpc.backend.view
    start = _perturbed(ocp, plan, scale=0.02)
    plain = solve_ipm(ocp, start, q0, CURRENT, tol=1e-10, max_iter=80)
    zero = solve_ipm(ocp, start, q0, CURRENT, tol=1e-10, max_iter=80, p_rows=[0])
    np.testing.assert_array_equal(zero.x, plain.x)
    tight = solve_ipm(ocp, start, q0, CURRENT, tol=1e-10, max_iter=80, p_rows=0.03)
    assert tight.converged
    qs, _ = ocp.to_plan(tight.x, q0, CURRENT)
    d = link_clearances(qs[1:], [disc], 0.2)
    assert d.min() >= 0.08 - 1e-7 and d.min() <= 0.08 + 1e-6   # active at the new margin
    assert tight.cost > plain.cost


def test_an_ipm_solution_converged_or_stopped_is_whole_cost_multipliers_by_group_timings():
    """Whatever way the structured interior point ends, its Solution carries the cost of its
    plan, its multipliers readable by constraint group (the layout of its rows) and its
    timings when profiled: a stopped solve hands the same fields to a fallback's report."""
    from snaketutor.solvers.base import SolveRequest

    mpc = ShapeMPC(Sinusoid(), solver="ipm", horizon=1.0, tol=1e-10)
    q0 = paper_initial_state()
    plan = mpc.solve(q0, current=CURRENT)                     # cold (ipopt)
    guess = mpc.initial_guess(q0, CURRENT)
    request = SolveRequest(q0, CURRENT, plan.q, plan.u, plan.multipliers, guess)
    for max_iter, converged in [(40, True), (1, False)]:
        options = dataclasses.replace(mpc.settings.solver_options, ipm_max_iter=max_iter)
        backend = IpmBackend(mpc.ocp, options)
        with backend.profiling():
            sol = backend.solve(request)
        assert sol.status.success is converged
        assert set(sol.status.timings) == set(BANDED_PARTS)
        ocp = backend.view
        want = solve_ipm(ocp, ocp.to_x(plan.q), q0, CURRENT,
                         ocp.shift_duals(limit_multipliers(ocp, plan.multipliers)),
                         tol=1e-10, max_iter=max_iter)
        assert sol.cost == want.cost and np.isfinite(sol.cost)
        for group in ("joint_limits", "rate_limits"):
            low, up = sol.multipliers.lower(group), sol.multipliers.upper(group)
            assert low.shape == up.shape and low.shape[0] == 10
            assert (low >= 0).all() and (up >= 0).all()
        if converged:
            assert sol.cost == pytest.approx(plan.cost, rel=1e-8)


def test_the_ipm_backend_reads_the_margins_tightening_from_the_request(obstacle_problem):
    """A solve handed the estimate's covariance tightens the obstacle margin through the
    problem's row parameter: the ipm back-end reads it from the request as ipopt does."""
    mpc, disc, q0, plan = obstacle_problem
    covariance = np.diag([1e-4, 1e-4])                  # 1 cm: 3 sigma add 0.03 m
    tight = mpc.obstacle_tightening(covariance)
    assert tight == pytest.approx(0.03, rel=1e-12)
    ipm = ShapeMPC(Sinusoid(), obstacles=[disc], horizon=0.5, tol=1e-10, solver="ipm")
    ipopt = ShapeMPC(Sinusoid(), obstacles=[disc], horizon=0.5, tol=1e-10, solver="ipopt")
    plans = {}
    for name, m in (("ipm", ipm), ("ipopt", ipopt)):
        m.solve(q0, current=CURRENT)                    # a cold solve, then a warm one
        plans[name] = m.solve(q0 + 0.005, current=CURRENT, covariance=covariance)
    assert plans["ipm"].status.solver == "ipm" and plans["ipm"].success
    for p in plans.values():
        d = link_clearances(p.q[1:], [disc], 0.2)
        assert 0.05 + tight - 1e-6 <= d.min() <= 0.05 + tight + 1e-5   # active, tightened
    np.testing.assert_allclose(plans["ipm"].u, plans["ipopt"].u, atol=1e-5)
