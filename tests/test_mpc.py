"""Tests of the shape-fitting MPC (11)-(13).

The optimum is compared with an independently written plain Opti formulation of the same
problem: it shares no code with the package (its own K, potential, guidance field and RK4).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.mpc_settings import MPCSettings
from snaketutor.paths import Line, Sinusoid
from snaketutor.solvers import BACKENDS

N = 6
L_HALF = 0.2
CURRENT = (-0.2, 0.1)
Q0_PAPER = np.r_[-1.0, -1.0, np.zeros(N)]


def reference_solve(q0, current, horizon, dt, n=N, l=L_HALF, k=2.7, h=-1.0):
    """The OCP (11)-(13) written out by hand, with plain Opti, for Phi = y - sin x."""
    M = round(horizon / dt)
    A = np.eye(n - 1, n) + np.eye(n - 1, n, 1)
    D = np.eye(n - 1, n) - np.eye(n - 1, n, 1)
    K = A.T @ np.linalg.inv(D @ D.T) @ D
    Qw = np.array([1, 1, 1, 1, 1, 15.0])
    Rw = np.r_[0.01, 0.01, np.full(n, 30 * np.pi / 180)]
    umax = np.r_[1.0, 1.0, np.full(n, np.deg2rad(40))]
    phimax = np.deg2rad(25)
    vgen = ca.vertcat(current[0], current[1], ca.DM.zeros(n))

    def f(q, u):
        return u + vgen

    def step(q, u):
        k1 = f(q, u)
        k2 = f(q + dt / 2 * k1, u)
        k3 = f(q + dt / 2 * k2, u)
        k4 = f(q + dt * k3, u)
        return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def errors(q):
        th = q[2:]
        X = -l * ca.mtimes(K.T, ca.cos(th)) + q[0]
        Y = -l * ca.mtimes(K.T, ca.sin(th)) + q[1]
        return Y - ca.sin(X), X, Y

    def stage(q, u):
        e, X, Y = errors(q)
        qd = u + vgen
        th, thd = q[2:], qd[2:]
        Xd = l * ca.mtimes(K.T, ca.sin(th) * thd) + qd[0]
        Yd = -l * ca.mtimes(K.T, ca.cos(th) * thd) + qd[1]
        x, y = X[-1], Y[-1]
        gx, gy = -ca.cos(x), 1.0
        e_head = y - ca.sin(x)
        chi_x = h * (-gy) - k * e_head * gx
        chi_y = h * gx - k * e_head * gy
        return (ca.sumsqr(ca.sqrt(Qw) * e) + ca.sumsqr(ca.sqrt(Rw) * u)
                + (Xd[-1] - chi_x) ** 2 + (Yd[-1] - chi_y) ** 2)

    opti = ca.Opti()
    Qv = opti.variable(n + 2, M + 1)
    Uv = opti.variable(n + 2, M)
    J = 0
    opti.subject_to(Qv[:, 0] == q0)
    for j in range(M):
        opti.subject_to(Qv[:, j + 1] == step(Qv[:, j], Uv[:, j]))
        opti.subject_to(opti.bounded(-umax, Uv[:, j], umax))
        J += dt * stage(Qv[:, j], Uv[:, j])
        opti.subject_to(opti.bounded(-phimax, ca.mtimes(D, Qv[2:, j + 1]), phimax))
    e_T, _, _ = errors(Qv[:, M])
    J += ca.sumsqr(ca.sqrt(Qw) * e_T)
    opti.minimize(J)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10})
    sol = opti.solve()
    return np.asarray(sol.value(Uv)).T, float(sol.value(J))


@pytest.fixture(scope="module")
def mpc_short():
    return ShapeMPC(Sinusoid(), horizon=1.0, tol=1e-10)


@pytest.mark.parametrize(
    "q0",
    [Q0_PAPER, np.r_[0.3, 0.2, np.deg2rad([10, 0, -15, -5, 10, 20])]],
    ids=["paper-start", "second-state"],
)
def test_optimum_matches_independent_formulation(mpc_short, q0):
    mpc_short.reset()
    plan = mpc_short.solve(q0, current=CURRENT)
    u_ref, cost_ref = reference_solve(q0, CURRENT, horizon=1.0, dt=0.1)
    assert plan.success
    np.testing.assert_allclose(plan.u[0], u_ref[0], atol=1e-6)
    np.testing.assert_allclose(plan.u, u_ref, atol=1e-5)
    assert plan.cost == pytest.approx(cost_ref, rel=1e-7, abs=1e-9)


def test_plan_shapes_and_constraints_at_paper_setting():
    mpc = ShapeMPC(Sinusoid())
    plan = mpc.solve(Q0_PAPER, current=CURRENT)
    M = 20
    assert plan.q.shape == (M + 1, N + 2) and plan.u.shape == (M, N + 2)
    assert plan.link_errors.shape == (M + 1, N) and plan.joint_angles.shape == (M + 1, N - 1)
    report = mpc.constraint_report(plan, Q0_PAPER)
    assert report.max_violation < 1e-7
    np.testing.assert_allclose(plan.q[0], Q0_PAPER, atol=1e-12)
    assert np.all(np.abs(plan.joint_angles[1:]) <= np.deg2rad(25) + 1e-7)
    assert np.all(np.abs(plan.u[:, :2]) <= 1 + 1e-7)
    assert np.all(np.abs(plan.u[:, 2:]) <= np.deg2rad(40) + 1e-7)
    terms = mpc.cost_terms(plan)
    assert sum(terms.values()) == pytest.approx(plan.cost, rel=1e-9)
    assert plan.iterations > 0 and plan.solve_time > 0


def test_warm_start_reaches_the_same_optimum():
    mpc = ShapeMPC(Sinusoid(), horizon=1.0, tol=1e-10)
    first = mpc.solve(Q0_PAPER, current=CURRENT)
    q1 = first.q[1]
    warm = mpc.solve(q1, current=CURRENT)
    mpc.reset()
    cold = mpc.solve(q1, current=CURRENT)
    np.testing.assert_allclose(warm.u, cold.u, atol=1e-6)
    assert warm.iterations <= cold.iterations


def test_other_path_solves():
    mpc = ShapeMPC(Line(0.5), horizon=0.5)
    plan = mpc.solve(np.r_[0.0, -0.5, np.zeros(N)], current=(0.0, 0.0))
    assert plan.success
    assert np.abs(plan.link_errors[-1]).mean() < np.abs(plan.link_errors[0]).mean()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(horizon=0.0), "horizon"),
        (dict(horizon=-1.0), "horizon"),
        (dict(horizon=1.05), "multiple of dt"),
        (dict(dt=0.0), "dt"),
        (dict(Q=(1, 1, 1)), "Q must have 6 entries"),
        (dict(F=(1, 1, 1, 1, 1, -1)), "F must contain finite, non-negative"),
        (dict(R=(1,) * 6), "R must have 8 entries"),
        (dict(joint_limit=0.0), "joint_limit"),
        (dict(angular_rate_limit=-1.0), "angular_rate_limit"),
        (dict(linear_rate_limit=0.0), "linear_rate_limit"),
        (dict(n_links=1), "n_links"),
        (dict(h=0), "h must be"),
        (dict(k=0.0), "k must be"),
        (dict(joint_limt=0.1), "unknown setting"),
    ],
)
def test_bad_settings_are_refused_by_name(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        ShapeMPC(Sinusoid(), **kwargs)


def test_settings_defaults_are_the_papers():
    s = MPCSettings()
    assert s.Q == (1, 1, 1, 1, 1, 15) and s.F == s.Q
    assert s.R == pytest.approx((0.01, 0.01) + (30 * math.pi / 180,) * 6)
    assert (s.horizon, s.dt, s.steps, s.k, s.h, s.w_N) == (2.0, 0.1, 20, 2.7, -1, 1.0)
    assert math.degrees(s.joint_limit) == pytest.approx(25)
    assert math.degrees(s.angular_rate_limit) == pytest.approx(40)
    assert s.linear_rate_limit == 1.0


def test_settings_from_keywords_merge_the_solver_options_and_name_unknown_keys():
    s = MPCSettings.from_keywords(horizon=1.0, tol=1e-10, max_iter=7,
                                  solver_options={"max_iter": 50})
    assert (s.horizon, s.steps) == (1.0, 10)
    assert (s.solver_options.tol, s.solver_options.max_iter) == (1e-10, 7)   # keyword wins
    assert s == ShapeMPC.settings_for(horizon=1.0, tol=1e-10, max_iter=7,
                                      solver_options={"max_iter": 50})
    assert MPCSettings.from_keywords() == MPCSettings()
    with pytest.raises(TypeError, match=r"unknown setting\(s\) \['horizn'\]; accepted: "
                                        r"\['n_links', "):
        MPCSettings.from_keywords(horizn=1.0)
    with pytest.raises(TypeError, match=r"unknown solver_options \['tool'\]"):
        MPCSettings.from_keywords(tol=1e-9, solver_options={"tool": 1})
    with pytest.raises(TypeError, match="solver_options must be a SolverOptions .* got int"):
        MPCSettings.from_keywords(tol=1e-9, solver_options=3)


def test_bad_state_is_refused():
    mpc = ShapeMPC(Sinusoid(), horizon=0.2)
    with pytest.raises(ValueError, match="q must be a configuration"):
        mpc.solve(np.zeros(5))
    with pytest.raises(ValueError, match="q must contain only finite"):
        mpc.solve(np.r_[np.nan, np.zeros(7)])
    with pytest.raises(ValueError, match="current"):
        mpc.solve(Q0_PAPER, current=(1.0, 2.0, 3.0))
    with pytest.raises(TypeError, match="path must be"):
        ShapeMPC("y - sin(x)")


def test_infeasible_start_is_explained():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, angular_rate_limit=math.radians(1.0))
    q0 = np.r_[0.0, 0.0, np.deg2rad([60, 0, 0, 0, 0, 0])]
    with pytest.raises(MPCSolveError) as info:
        mpc.solve(q0, current=(0.0, 0.0))
    msg = str(info.value)
    assert "ShapeMPC.solve failed" in msg
    assert "joint 1" in msg and "(11c)" in msg
    assert "cannot be back within the joint limit" in msg
    assert not info.value.status.success and info.value.status.code != "Solve_Succeeded"
    # the controller recovers: the next feasible solve starts cold and succeeds
    assert mpc.solve(Q0_PAPER, current=CURRENT).success


def test_iteration_limit_is_explained():
    mpc = ShapeMPC(Sinusoid(), horizon=1.0, max_iter=2)
    with pytest.raises(MPCSolveError, match="iteration limit \\(max_iter = 2\\)"):
        mpc.solve(Q0_PAPER, current=CURRENT)


@pytest.mark.parametrize("solver", BACKENDS.names(converged=True))
def test_every_backend_finds_the_same_optimum(solver):
    """Back-ends solve the same problem: first input and cost agree with the reference."""
    q0 = np.r_[0.3, 0.2, np.deg2rad([10, 0, -15, -5, 10, 20])]
    u_ref, cost_ref = reference_solve(q0, CURRENT, horizon=1.0, dt=0.1)
    mpc = ShapeMPC(Sinusoid(), horizon=1.0, tol=1e-10, solver=solver)
    plan = mpc.solve(q0, current=CURRENT)
    np.testing.assert_allclose(plan.u[0], u_ref[0], atol=1e-6)
    assert plan.cost == pytest.approx(cost_ref, rel=1e-7)
    # and again warm-started from a nearby state
    plan2 = mpc.solve(plan.q[1], current=CURRENT)
    u_ref2, _ = reference_solve(plan.q[1], CURRENT, horizon=1.0, dt=0.1)
    np.testing.assert_allclose(plan2.u[0], u_ref2[0], atol=1e-6)


def test_unknown_solver_is_refused():
    with pytest.raises(ValueError, match="solver must be one of"):
        ShapeMPC(Sinusoid(), solver="snopt")
