"""Tests of snaketutor.model: the kinematic model (3) and the RK4 step.

RK4 is exact (to rounding) for (3) under piecewise-constant inputs, works on CasADi symbols
(the MPC's (11b)) with a constant Jacobian, and is fourth order on a nonlinear example.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from snaketutor.model import current_vector, kinematic_model, rk4_step, simulate_open_loop

FAST = settings(max_examples=40, deadline=None)
speed = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


def test_current_vector_enters_p_only():
    v = current_vector(4, (-0.2, 0.1))
    assert v.shape == (6,)
    assert np.array_equal(v, [-0.2, 0.1, 0, 0, 0, 0])
    c = ca.SX.sym("c", 2)
    vs = current_vector(3, c)
    assert vs.shape == (5, 1)
    assert np.allclose(np.asarray(ca.Function("f", [c], [vs])([0.3, -0.4])).ravel(),
                       [0.3, -0.4, 0, 0, 0])


@FAST
@given(n=st.integers(2, 12), data=st.data())
def test_model_is_input_plus_current(n, data):
    q = np.array(data.draw(st.lists(speed, min_size=n + 2, max_size=n + 2)))
    u = np.array(data.draw(st.lists(speed, min_size=n + 2, max_size=n + 2)))
    c = (data.draw(speed), data.draw(speed))
    qdot = kinematic_model(q, u, c)
    assert np.array_equal(qdot[2:], u[2:])                 # angles: driven by u only
    assert np.allclose(qdot[:2], u[:2] + np.array(c))      # p: u plus the current
    # independent of q
    assert np.array_equal(qdot, kinematic_model(q + 1.0, u, c))
    # numpy vs CasADi
    qs, us, cs = ca.SX.sym("q", n + 2), ca.SX.sym("u", n + 2), ca.SX.sym("c", 2)
    f = ca.Function("f", [qs, us, cs], [kinematic_model(qs, us, cs)])
    assert np.allclose(np.asarray(f(q, u, c)).ravel(), qdot, atol=1e-15)


def test_model_batches_and_does_not_alias():
    q = np.zeros((5, 6))
    u = np.ones(6)
    qdot = kinematic_model(q, u, (0.5, 0.0))
    assert qdot.shape == (5, 6) and np.all(qdot[:, 0] == 1.5)
    assert np.all(u == 1.0)                                # the input was not modified


@FAST
@given(n=st.integers(2, 8), steps=st.integers(1, 30), dt=st.floats(1e-3, 0.5),
       seed=st.integers(0, 10**6))
def test_rk4_exact_for_piecewise_constant_inputs(n, steps, dt, seed):
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-2, 2, n + 2)
    inputs = rng.uniform(-1, 1, (steps, n + 2))
    current = rng.uniform(-0.5, 0.5, 2)
    q = simulate_open_loop(q0, inputs, dt, current)
    exact = q0 + dt * np.cumsum(inputs + current_vector(n, current), axis=0)   # q0 + sum dt qdot
    assert np.allclose(q[1:], exact, rtol=0, atol=1e-12)
    assert np.array_equal(q[0], q0)


def test_rk4_symbolic_is_the_exact_linear_map():
    n = 6
    q, u, c = ca.SX.sym("q", n + 2), ca.SX.sym("u", n + 2), ca.SX.sym("c", 2)
    q_next = rk4_step(kinematic_model, q, u, 0.1, c)
    assert isinstance(q_next, ca.SX) and q_next.shape == (n + 2, 1)
    z = ca.vertcat(q, u, c)
    J = ca.jacobian(q_next, z)
    assert not ca.depends_on(J, z)                        # linear: constant Jacobian
    Jn = np.asarray(ca.evalf(J))
    want = np.hstack([np.eye(n + 2), 0.1 * np.eye(n + 2), 0.1 * np.eye(n + 2, 2)])
    assert np.allclose(Jn, want, atol=1e-15)
    # MX works too
    qm, um = ca.MX.sym("q", n + 2), ca.MX.sym("u", n + 2)
    fm = ca.Function("fm", [qm, um], [rk4_step(kinematic_model, qm, um, 0.1, (0.1, 0.2))])
    out = np.asarray(fm(np.zeros(n + 2), np.ones(n + 2))).ravel()
    assert np.allclose(out, 0.1 * (np.ones(n + 2) + current_vector(n, (0.1, 0.2))))


def test_rk4_matches_the_textbook_tableau():
    """One step against a hand-written RK4 on a nonlinear, input-dependent right-hand side."""
    def f(q, u, a):
        return np.array([q[1], -a * np.sin(q[0]) + u])

    q, u, dt, a = np.array([0.4, -0.3]), 0.2, 0.05, 9.81
    k1 = f(q, u, a)
    k2 = f(q + dt / 2 * k1, u, a)
    k3 = f(q + dt / 2 * k2, u, a)
    k4 = f(q + dt * k3, u, a)
    want = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.array_equal(rk4_step(f, q, u, dt, a), want)


def test_rk4_order_on_a_nonlinear_example():
    """Global error of the pendulum at t = 2 s for halving steps: slope 4 +- 0.2."""
    def f(q, u):
        return np.array([q[1], -np.sin(q[0])])

    def solve(n):
        q = np.array([1.0, 0.0])
        for _ in range(n):
            q = rk4_step(f, q, None, 2.0 / n)
        return q

    ref = solve(4096)
    ns = np.array([10, 20, 40, 80, 160])
    errors = np.array([np.linalg.norm(solve(n) - ref) for n in ns])
    slope = np.polyfit(np.log(2.0 / ns), np.log(errors), 1)[0]
    assert abs(slope - 4) < 0.2, slope


@pytest.mark.parametrize("dt", [0.0, -0.1, np.nan, np.inf])
def test_bad_dt_refused(dt):
    with pytest.raises(ValueError, match="dt"):
        rk4_step(kinematic_model, np.zeros(4), np.zeros(4), dt)
    with pytest.raises(ValueError, match="dt"):
        simulate_open_loop(np.zeros(4), np.zeros((2, 4)), dt)


def test_bad_model_input_refused():
    with pytest.raises(ValueError, match="u must have length 5"):
        kinematic_model(np.zeros(5), np.zeros(4))
    with pytest.raises(ValueError, match="N >= 2"):
        kinematic_model(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="current"):
        kinematic_model(np.zeros(4), np.zeros(4), current=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="current"):
        kinematic_model(np.zeros(4), np.zeros(4), current=(np.nan, 0.0))
    with pytest.raises(ValueError, match="q must"):
        kinematic_model(np.array([0, 0, np.inf, 0]), np.zeros(4))
    with pytest.raises(ValueError, match="u must have the length of q"):
        kinematic_model(ca.SX.sym("q", 5), ca.SX.sym("u", 4))
    with pytest.raises(ValueError, match="current"):
        kinematic_model(ca.SX.sym("q", 5), ca.SX.sym("u", 5), ca.SX.sym("c", 3))
    with pytest.raises(ValueError, match="n_links"):
        current_vector(1, (0.0, 0.0))
    with pytest.raises(TypeError, match="f must be callable"):
        rk4_step("f", np.zeros(4), np.zeros(4), 0.1)
    with pytest.raises(ValueError, match="inputs must have shape"):
        simulate_open_loop(np.zeros(4), np.zeros((3, 5)), 0.1)
    with pytest.raises(ValueError, match="q0"):
        simulate_open_loop(np.zeros(2), np.zeros((3, 2)), 0.1)


def _column(expr, *symbols_and_values):
    """A CasADi expression evaluated at the given values, as a flat numpy array."""
    symbols = [s for s, _ in symbols_and_values]
    f = ca.Function("f", symbols, [expr])
    return np.asarray(f(*[v for _, v in symbols_and_values])).ravel()


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_model_with_only_one_symbolic_argument(kind):
    """Any one of q, u and the current symbolic makes the result a CasADi column u + V_c,gen
    (a constant DM for a symbolic q alone: (3) does not depend on q); a numeric u (a list, a DM
    or a vector) with a symbolic q is a column, a row u is transposed."""
    u = np.array([1.0, 2.0, 3.0, 4.0])
    c = (0.5, -0.25)
    want = u + np.array([0.5, -0.25, 0.0, 0.0])
    q = kind.sym("q", 4)
    for u_numeric in (u, list(u), ca.DM(u)):
        out = kinematic_model(q, u_numeric, c)
        assert isinstance(out, ca.DM) and out.shape == (4, 1)
        np.testing.assert_array_equal(np.asarray(out).ravel(), want)
    us = kind.sym("u", 4)
    out = kinematic_model(np.zeros(4), us, c)
    assert isinstance(out, kind) and out.shape == (4, 1)
    np.testing.assert_array_equal(_column(out, (us, u)), want)
    ur = kind.sym("u", 1, 4)                                   # a row vector
    out = kinematic_model(q, ur, c)
    assert out.shape == (4, 1)
    np.testing.assert_array_equal(_column(out, (q, np.zeros(4)), (ur, u.reshape(1, 4))), want)
    cs = kind.sym("c", 2)
    out = kinematic_model(np.zeros(4), u, cs)
    assert isinstance(out, kind) and out.shape == (4, 1)
    np.testing.assert_array_equal(_column(out, (cs, np.array(c))), want)
    vc = current_vector(3, cs)
    assert isinstance(vc, kind) and vc.shape == (5, 1)


def test_model_broadcasts_a_batch_of_inputs_against_one_configuration():
    qdot = kinematic_model(np.zeros(4), np.ones((3, 4)), (0.5, 0.25))
    assert qdot.shape == (3, 4)
    np.testing.assert_array_equal(qdot, np.tile([1.5, 1.25, 1.0, 1.0], (3, 1)))
    # both components of the current add to what u already has
    np.testing.assert_array_equal(kinematic_model([0, 0, 0, 0], [0.1, 0.2, 0.3, 0.4],
                                                  (-0.5, 0.25)), [-0.4, 0.45, 0.3, 0.4])


def test_rk4_hands_f_an_array_for_a_list():
    """q given as a list reaches f as a float array (f may use array arithmetic)."""
    q = rk4_step(lambda q, u: -q, [1.0, 2.0], None, 0.1)
    decay = 1 - 0.1 + 0.1**2 / 2 - 0.1**3 / 6 + 0.1**4 / 24        # RK4 on q' = -q
    np.testing.assert_allclose(q, [decay, 2 * decay], rtol=1e-15)


def test_open_loop_starts_at_q0_and_refuses_a_bad_dt_even_with_no_steps():
    q0 = np.array([0.1, -0.2, 0.3, 0.4])
    q = simulate_open_loop(q0, np.zeros((1, 4)), 0.1)
    np.testing.assert_array_equal(q, [q0, q0])
    assert simulate_open_loop(q0, np.zeros((0, 4)), 0.1).tolist() == [q0.tolist()]
    for dt in (0.0, -0.1):
        with pytest.raises(ValueError, match=r"^dt must be > 0"):
            simulate_open_loop(q0, np.zeros((0, 4)), dt)


@pytest.mark.parametrize("call, error, message", [
    (lambda: current_vector(1, (0.0, 0.0)), ValueError, r"^n_links must be an integer >= 2"),
    (lambda: current_vector(3, (np.nan, 0.0)), ValueError, r"^current must contain only finite"),
    (lambda: current_vector(3, ca.SX.sym("c", 3)), ValueError, r"^current must have length 2"),
    (lambda: kinematic_model(np.zeros(4), [0, 0, np.inf, 0]), ValueError, r"^u must contain"),
    (lambda: kinematic_model(ca.SX.sym("q", 1, 4).T @ ca.SX.sym("q", 1, 4), ca.SX.sym("u", 4)),
     ValueError, r"^q must be a CasADi vector"),
    (lambda: kinematic_model(ca.SX.sym("q", 4), ca.SX.sym("u", 4, 4)),
     ValueError, r"^u must be a CasADi vector"),
    (lambda: kinematic_model(ca.SX.sym("q", 4), np.zeros((2, 4))),
     ValueError, r"^u must be a vector when combined with CasADi symbols, got shape \(2, 4\)"),
    (lambda: kinematic_model(ca.SX.sym("q", 4), [0, np.nan, 0, 0]), ValueError, r"^u must"),
    (lambda: kinematic_model(ca.SX.sym("q", 3), ca.SX.sym("u", 3)),
     ValueError, r"^q must have length N \+ 2 with N >= 2 links, got length 3"),
    (lambda: rk4_step("f", np.zeros(4), np.zeros(4), 0.1), TypeError, r"^f must be callable.*"
     r"got str$"),
    (lambda: rk4_step(kinematic_model, np.zeros(4), np.zeros(4), 0.0), ValueError, r"^dt must"),
    (lambda: simulate_open_loop([0, 0, np.nan, 0], np.zeros((1, 4)), 0.1), ValueError,
     r"^q0 must contain"),
    (lambda: simulate_open_loop(np.zeros(4), [[0, 0, np.nan, 0]], 0.1), ValueError,
     r"^inputs must contain"),
    (lambda: simulate_open_loop(np.zeros(4), np.zeros((1, 4)), np.inf), ValueError,
     r"^dt must be finite"),
])
def test_refusals_name_the_argument(call, error, message):
    with pytest.raises(error, match=message):
        call()
