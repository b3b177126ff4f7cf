"""Tests of snaketutor.symbolic: K, and (4) and (5) in the paper derived with sympy.

The derivations must reproduce the paper's formulas identically for n = 2..8, and their
lambdified solutions must agree with the numeric package (snaketutor.kinematics) at seeded
random points for larger n.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from snaketutor.kinematics import k_matrix, link_positions, link_velocities
from snaketutor.symbolic import (
    addition_matrix_sym,
    derive_forward_kinematics,
    derive_link_velocities,
    difference_matrix_sym,
    k_matrix_sym,
    kinematic_symbols,
)

# --- exact matrices ----------------------------------------------------------------------------


@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_exact_a_and_d_match_the_numeric_ones(n):
    from snaketutor.kinematics import addition_matrix, difference_matrix

    A, D = addition_matrix_sym(n), difference_matrix_sym(n)
    assert A.shape == D.shape == (n - 1, n)
    np.testing.assert_array_equal(np.array(A, dtype=float), addition_matrix(n))
    np.testing.assert_array_equal(np.array(D, dtype=float), difference_matrix(n))


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 50))
def test_exact_k_identities(n):
    A, D, K = addition_matrix_sym(n), difference_matrix_sym(n), k_matrix_sym(n)
    e = sp.ones(n, 1)
    assert K.shape == (n, n)
    assert all(entry.is_Rational for entry in K)
    assert (K * e).is_zero_matrix  # K e = 0, exactly
    assert D * K.T == A  # the joint constraints hold for the offsets -l K^T cos(theta)
    # K^T e is the straight robot's layout: centres at (n-1), (n-3), ..., -(n-1) times -l
    assert K.T * e == sp.Matrix([n - 1 - 2 * i for i in range(n)])


@pytest.mark.parametrize("n", range(2, 11))
def test_inverse_of_d_dt_is_the_discrete_green_function(n):
    D = difference_matrix_sym(n)
    M = D * D.T
    m = n - 1
    assert M == sp.Matrix(m, m, lambda i, j: 2 if i == j else (-1 if abs(i - j) == 1 else 0))
    assert M.det() == n
    green = sp.Matrix(m, m, lambda i, j: sp.Rational((min(i, j) + 1) * (n - max(i, j) - 1), n))
    assert M.inv() == green


@pytest.mark.parametrize("n", range(2, 11))
def test_k_has_the_closed_form_of_the_link_layout(n):
    # K_ji = (2n - 2j + 1)/n - 2[j < i] - [j = i], links j, i counted from 1
    def entry(j, i):
        j, i = int(j) + 1, int(i) + 1
        return sp.Rational(2 * n - 2 * j + 1, n) - 2 * int(j < i) - int(j == i)

    assert k_matrix_sym(n) == sp.Matrix(n, n, entry)


# --- (4) derived: symbolic identity for n = 2..8 ------------------------------------------------


@pytest.mark.parametrize("n", range(2, 9))
def test_forward_kinematics_derivation_matches_paper(n):
    d = derive_forward_kinematics(n)
    assert d.n_links == n
    assert len(d.equations_x) == len(d.equations_y) == n
    assert d.matches_paper()
    rx, ry = d.residual()
    assert rx.is_zero_matrix and ry.is_zero_matrix
    # the solution satisfies every equation it was solved from
    sub_x = dict(zip(d.unknowns_x, d.X, strict=True))
    sub_y = dict(zip(d.unknowns_y, d.Y, strict=True))
    for eq in d.equations_x:
        assert sp.simplify(eq.lhs.subs(sub_x) - eq.rhs.subs(sub_x)) == 0
    for eq in d.equations_y:
        assert sp.simplify(eq.lhs.subs(sub_y) - eq.rhs.subs(sub_y)) == 0


@pytest.mark.parametrize("n", range(2, 9))
def test_velocity_derivation_matches_paper(n):
    v = derive_link_velocities(n)
    assert v.n_links == n
    assert v.Xdot.shape == v.Ydot.shape == (n, 1)
    assert v.matches_paper()


def test_a_wrong_formula_is_detected():
    """matches_paper must be able to say False: compare against a sign-flipped (4)."""
    d = derive_forward_kinematics(3)
    px, py, l, theta = d.symbols
    K = k_matrix_sym(3)
    wrong = type(d)(**{**d.__dict__, "X_paper": (l * K.T * theta.applyfunc(sp.cos)
                                                   + sp.ones(3, 1) * px).applyfunc(sp.expand)})
    assert not wrong.matches_paper()


# --- numeric agreement at larger n --------------------------------------------------------------


def _lambdified_positions(n):
    d = derive_forward_kinematics(n)
    px, py, l, theta = d.symbols
    return sp.lambdify((px, py, l, list(theta)), [d.X, d.Y], "numpy")


def _lambdified_velocities(n):
    v = derive_link_velocities(n)
    t = v.t
    funcs = list(v.q_of_t)
    values = sp.symbols(f"q_1:{n + 3}", real=True)
    rates = sp.symbols(f"qd_1:{n + 3}", real=True)
    l = next(s for s in v.Xdot.free_symbols if s.name == "l")
    # replace d/dt q_k(t) by qd_k first, then q_k(t) by q_k
    subs = {f.diff(t): r for f, r in zip(funcs, rates, strict=True)}
    subs_q = dict(zip(funcs, values, strict=True))
    Xd = v.Xdot.xreplace(subs).xreplace(subs_q)
    Yd = v.Ydot.xreplace(subs).xreplace(subs_q)
    assert not (Xd.atoms(sp.Derivative) | Yd.atoms(sp.Derivative))
    return sp.lambdify((list(values), list(rates), l), [Xd, Yd], "numpy")


@pytest.mark.parametrize("n", [10, 20])
def test_derived_positions_agree_with_the_package(n):
    f = _lambdified_positions(n)
    rng = np.random.default_rng(n)
    for _ in range(5):
        q = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi, n)]
        l = rng.uniform(0.05, 1.0)
        X_sym, Y_sym = (np.asarray(a, dtype=float).ravel() for a in f(q[0], q[1], l, q[2:]))
        X, Y = link_positions(q, l)
        np.testing.assert_allclose(X_sym, X, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Y_sym, Y, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [10, 20])
def test_derived_velocities_agree_with_the_package(n):
    f = _lambdified_velocities(n)
    rng = np.random.default_rng(100 + n)
    for _ in range(5):
        q = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi, n)]
        qdot = rng.uniform(-1, 1, n + 2)
        l = rng.uniform(0.05, 1.0)
        Xd_sym, Yd_sym = (np.asarray(a, dtype=float).ravel() for a in f(q, qdot, l))
        Xd, Yd = link_velocities(q, qdot, l)
        np.testing.assert_allclose(Xd_sym, Xd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Yd_sym, Yd, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [10, 20])
def test_exact_k_agrees_with_numeric_k(n):
    np.testing.assert_allclose(np.array(k_matrix_sym(n), dtype=float), k_matrix(n), atol=1e-12)


# --- bad input -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "func",
    [addition_matrix_sym, difference_matrix_sym, k_matrix_sym, kinematic_symbols,
     derive_forward_kinematics, derive_link_velocities],
)
def test_bad_n_is_rejected_by_name(func):
    with pytest.raises(ValueError, match=r"^n_links must be an integer >= 2, got 1"):
        func(1)
    with pytest.raises(TypeError, match=r"^n_links must be an integer, got 2.0"):
        func(2.0)
    with pytest.raises(TypeError, match=r"^n_links must be an integer"):
        func("3")


def test_kinematic_symbols_are_real_and_l_positive():
    px, py, l, theta = kinematic_symbols(4)
    assert px.is_real and py.is_real and l.is_positive
    assert theta.shape == (4, 1) and all(t.is_real for t in theta)
    assert [t.name for t in theta] == ["theta_1", "theta_2", "theta_3", "theta_4"]


# --- the derivations' parts, exactly -------------------------------------------------------------
# sympy symbols are equal only with the same name AND assumptions: these comparisons check both.


def test_kinematic_symbols_are_the_papers_symbols():
    px, py, l, theta = kinematic_symbols(3)
    assert px == sp.Symbol("p_x", real=True) and py == sp.Symbol("p_y", real=True)
    assert l == sp.Symbol("l", positive=True)
    assert theta == sp.Matrix(sp.symbols("theta_1:4", real=True))


def test_forward_kinematics_derivation_parts():
    d = derive_forward_kinematics(2)
    px, py, l, theta = d.symbols
    assert d.symbols[:3] == kinematic_symbols(2)[:3] and theta == kinematic_symbols(2)[3]
    X1, X2, Y1, Y2 = sp.symbols("X_1 X_2 Y_1 Y_2", real=True)
    assert d.unknowns_x == sp.Matrix([X1, X2]) and d.unknowns_y == sp.Matrix([Y1, Y2])
    t1, t2 = theta
    assert d.equations_x == [sp.Eq(X1 - X2 + l * sp.cos(t1) + l * sp.cos(t2), 0),
                             sp.Eq(X1 / 2 + X2 / 2, px)]
    assert d.equations_y == [sp.Eq(Y1 - Y2 + l * sp.sin(t1) + l * sp.sin(t2), 0),
                             sp.Eq(Y1 / 2 + Y2 / 2, py)]
    # the two-link robot: the tail link's centre l (cos t1 + cos t2) / 2 behind p ... expanded
    assert d.X == sp.Matrix([px - l * sp.cos(t1) / 2 - l * sp.cos(t2) / 2,
                             px + l * sp.cos(t1) / 2 + l * sp.cos(t2) / 2])
    assert d.Y == sp.Matrix([py - l * sp.sin(t1) / 2 - l * sp.sin(t2) / 2,
                             py + l * sp.sin(t1) / 2 + l * sp.sin(t2) / 2])
    assert d.X_paper == d.X and d.Y_paper == d.Y


def test_each_matches_paper_can_say_false():
    """One wrong component (x or y, or the tangential part) is enough for False."""
    d = derive_forward_kinematics(3)
    assert not type(d)(**{**d.__dict__, "Y_paper": -d.Y_paper}).matches_paper()
    assert not type(d)(**{**d.__dict__, "X_paper": -d.X_paper}).matches_paper()
    rx, ry = type(d)(**{**d.__dict__, "Y_paper": d.Y_paper * 0}).residual()
    assert rx.is_zero_matrix and ry == d.Y
    v = derive_link_velocities(3)
    assert not type(v)(**{**v.__dict__, "Ydot_paper": -v.Ydot_paper}).matches_paper()
    assert not type(v)(**{**v.__dict__, "Xdot_paper": -v.Xdot_paper}).matches_paper()
    from snaketutor.symbolic import derive_lyapunov

    g = derive_lyapunov()
    assert not type(g)(**{**g.__dict__, "Vdot_paper": -g.Vdot_paper}).matches_paper()
    assert not type(g)(**{**g.__dict__, "tangential": g.h}).matches_paper()


def test_velocity_derivation_parts():
    v = derive_link_velocities(2)
    t = sp.Symbol("t", real=True)
    l = sp.Symbol("l", positive=True)
    assert v.t == t
    px, py = sp.Function("p_x", real=True)(t), sp.Function("p_y", real=True)(t)
    th1, th2 = (sp.Function(f"theta_{i}", real=True)(t) for i in (1, 2))
    assert v.q_of_t == sp.Matrix([px, py, th1, th2])
    assert all(f.is_real for f in v.q_of_t)
    # d/dt of the two-link (4): the tail link's centre px - l (cos th1 + cos th2) / 2
    want_x = px.diff(t) + l * (sp.sin(th1) * th1.diff(t) + sp.sin(th2) * th2.diff(t)) / 2
    want_y = py.diff(t) - l * (sp.cos(th1) * th1.diff(t) + sp.cos(th2) * th2.diff(t)) / 2
    assert sp.simplify(v.Xdot[0] - want_x) == 0 and sp.simplify(v.Ydot[0] - want_y) == 0
    assert sp.simplify(v.Xdot_paper[0] - want_x) == 0
    assert sp.simplify(v.Ydot_paper[0] - want_y) == 0


def test_lyapunov_derivation_parts():
    from snaketutor.symbolic import derive_lyapunov

    d = derive_lyapunov()
    t = sp.Symbol("t", real=True)
    k, h = sp.Symbol("k", positive=True), sp.Symbol("h", real=True)
    assert (d.t, d.k, d.h) == (t, k, h)
    xt, yt = sp.Function("x", real=True)(t), sp.Function("y", real=True)(t)
    assert d.xi == sp.Matrix([xt, yt]) and d.xi[0].is_real and d.xi[1].is_real
    Phi = sp.Function("Phi", real=True)
    assert d.Phi == Phi and d.e == Phi(xt, yt) and d.V == Phi(xt, yt) ** 2 / 2
    gx, gy = sp.diff(Phi(xt, yt), xt), sp.diff(Phi(xt, yt), yt)
    assert d.grad == sp.Matrix([gx, gy])
    e = Phi(xt, yt)
    assert d.chi == sp.Matrix([-h * gy - k * e * gx, h * gx - k * e * gy])
    assert d.tangential == 0
    assert sp.expand(d.Vdot_chain - e * (gx * xt.diff(t) + gy * yt.diff(t))) == 0
    assert sp.expand(d.Vdot_raw - e * (gx * d.chi[0] + gy * d.chi[1])) == 0
    assert d.Vdot == -k * (gx**2 + gy**2) * e**2 and d.Vdot_paper == d.Vdot
    x, y = sp.symbols("x y", real=True)
    assert d.in_xy(d.e) == Phi(x, y) and d.in_xy(d.V) == Phi(x, y) ** 2 / 2
