"""Tests of snaketutor.kinematics: (1), (4) and (5) in the paper.

Property-based (hypothesis) over the number of links n (2 to 50), the link half-length l and
the configuration: the identities that define the forward kinematics must hold for every robot,
and the numpy and CasADi (SX and MX) paths through the same functions must agree.
"""

from __future__ import annotations

import inspect

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from snaketutor.kinematics import (
    addition_matrix,
    difference_matrix,
    head_position,
    head_velocity,
    k_matrix,
    link_ends,
    link_positions,
    link_velocities,
    n_links_of,
    relative_angles,
)
from snaketutor.symbolic import derive_forward_kinematics, k_matrix_sym

FAST = settings(max_examples=50, deadline=None)

# [rad] absolute link angles: several turns either way, so nothing depends on wrapping
angle = st.floats(-3 * np.pi, 3 * np.pi, allow_nan=False, allow_infinity=False)
position = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)  # [m]
half_length = st.floats(0.01, 2.0, allow_nan=False, allow_infinity=False)  # [m]
rate = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)  # [m/s] or [rad/s]


@st.composite
def robots(draw, n_min=2, n_max=50):
    """(q, l) for a random robot: q = (p_x, p_y, theta_1..theta_n), l its link half-length."""
    n = draw(st.integers(n_min, n_max))
    p = draw(st.lists(position, min_size=2, max_size=2))
    theta = draw(st.lists(angle, min_size=n, max_size=n))
    return np.array(p + theta), draw(half_length)


@st.composite
def robots_with_rates(draw, n_min=2, n_max=50):
    q, l = draw(robots(n_min, n_max))
    qdot = np.array(draw(st.lists(rate, min_size=q.size, max_size=q.size)))
    return q, qdot, l


def tol(q, l):
    """Absolute tolerance for positions: rounding of a sum of n terms of size l around p."""
    n = q.size - 2
    return 1e-12 * (np.abs(q[:2]).max() + n * l + 1.0)


# --- (1): the addition and difference matrices ------------------------------------------------


@pytest.mark.parametrize("n", [2, 3, 7, 50])
def test_addition_and_difference_matrices_act_on_adjacent_entries(n):
    v = np.random.default_rng(n).normal(size=n)
    A, D = addition_matrix(n), difference_matrix(n)
    assert A.shape == D.shape == (n - 1, n)
    np.testing.assert_allclose(A @ v, v[:-1] + v[1:], rtol=0, atol=1e-14)
    np.testing.assert_allclose(D @ v, v[:-1] - v[1:], rtol=0, atol=1e-14)
    np.testing.assert_allclose(relative_angles(v), D @ v, rtol=0, atol=1e-14)


# --- the matrix K below (4) -------------------------------------------------------------------


@FAST
@given(st.integers(2, 50))
def test_k_matrix_shape_and_null_vector(n):
    K = k_matrix(n)
    assert K.shape == (n, n)
    # K e = 0: the link-centre offsets -l K^T cos(theta) always sum to zero
    np.testing.assert_allclose(K @ np.ones(n), 0.0, atol=1e-12)
    # D K^T = A: the offsets satisfy the joint constraints D X + l A cos(theta) = 0
    np.testing.assert_allclose(difference_matrix(n) @ K.T, addition_matrix(n), atol=1e-12)
    # rank n - 1: e spans the null space
    assert np.linalg.matrix_rank(K) == n - 1


@pytest.mark.parametrize("n", [2, 3, 4, 6, 11, 25, 50])
def test_k_matrix_equals_exact_sympy_k(n):
    K_exact = np.array(k_matrix_sym(n).evalf(), dtype=float)
    np.testing.assert_allclose(k_matrix(n), K_exact, rtol=0, atol=1e-12)


def test_k_matrix_returns_a_fresh_array():
    K = k_matrix(4)
    K[0, 0] = 99.0
    assert k_matrix(4)[0, 0] == pytest.approx(0.75)


# --- (4): link positions ----------------------------------------------------------------------


@FAST
@given(robots())
def test_links_are_joined_end_to_end_via_link_ends(robot):
    q, l = robot
    (xt, yt), (xh, yh) = link_ends(q, l)
    # the head-side end of link i is the tail-side end of link i + 1
    np.testing.assert_allclose(xh[:-1], xt[1:], rtol=0, atol=tol(q, l))
    np.testing.assert_allclose(yh[:-1], yt[1:], rtol=0, atol=tol(q, l))
    # and every link is 2 l long
    np.testing.assert_allclose(np.hypot(xh - xt, yh - yt), 2 * l, rtol=1e-12)


@FAST
@given(robots())
def test_links_are_joined_end_to_end_directly(robot):
    q, l = robot
    X, Y = link_positions(q, l)
    theta = q[2:]
    # X_i + l cos(theta_i) = X_{i+1} - l cos(theta_{i+1}), and the same with sin for Y
    np.testing.assert_allclose(
        X[:-1] + l * np.cos(theta[:-1]), X[1:] - l * np.cos(theta[1:]), rtol=0, atol=tol(q, l)
    )
    np.testing.assert_allclose(
        Y[:-1] + l * np.sin(theta[:-1]), Y[1:] - l * np.sin(theta[1:]), rtol=0, atol=tol(q, l)
    )


@FAST
@given(robots())
def test_centre_of_mass_is_p(robot):
    q, l = robot
    X, Y = link_positions(q, l)
    assert X.shape == Y.shape == (q.size - 2,)
    assert X.mean() == pytest.approx(q[0], abs=tol(q, l))
    assert Y.mean() == pytest.approx(q[1], abs=tol(q, l))


def test_straight_robot_along_x_is_evenly_spaced():
    n, l = 5, 0.2
    X, Y = link_positions(np.r_[1.0, -2.0, np.zeros(n)], l)
    np.testing.assert_allclose(X, 1.0 + 2 * l * (np.arange(n) - (n - 1) / 2), atol=1e-14)
    np.testing.assert_allclose(Y, -2.0, atol=1e-14)
    hx, hy = head_position(np.r_[1.0, -2.0, np.zeros(n)], l)
    assert (hx, hy) == pytest.approx((1.0 + 4 * l, -2.0))


@FAST
@given(robots(), angle)
def test_rotating_every_link_rotates_the_body_about_p(robot, alpha):
    q, l = robot
    X, Y = link_positions(q, l)
    q_rot = q.copy()
    q_rot[2:] += alpha
    Xr, Yr = link_positions(q_rot, l)
    R = np.array([[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]])
    expected = R @ np.vstack([X - q[0], Y - q[1]])
    np.testing.assert_allclose(Xr - q[0], expected[0], rtol=0, atol=10 * tol(q, l))
    np.testing.assert_allclose(Yr - q[1], expected[1], rtol=0, atol=10 * tol(q, l))


# --- (5): link velocities ---------------------------------------------------------------------


@FAST
@given(robots(), st.integers(0, 2**32 - 1))
def test_velocities_equal_central_finite_differences(robot, seed):
    q, l = robot
    v = np.random.default_rng(seed).uniform(-1.0, 1.0, size=q.size)  # a random direction
    h = 1e-5
    Xp, Yp = link_positions(q + h * v, l)
    Xm, Ym = link_positions(q - h * v, l)
    Xd, Yd = link_velocities(q, v, l)
    # truncation ~ h^2 n l / 6, rounding ~ eps |X| / h: both far below 1e-7 here
    np.testing.assert_allclose(Xd, (Xp - Xm) / (2 * h), rtol=0, atol=1e-7)
    np.testing.assert_allclose(Yd, (Yp - Ym) / (2 * h), rtol=0, atol=1e-7)
    hxd, hyd = head_velocity(q, v, l)
    assert (hxd, hyd) == pytest.approx((Xd[-1], Yd[-1]), abs=1e-14)


@FAST
@given(robots_with_rates())
def test_velocities_keep_the_links_joined_and_the_centre_of_mass(robot):
    q, qdot, l = robot
    n = q.size - 2
    Xd, Yd = link_velocities(q, qdot, l)
    theta, thetadot = q[2:], qdot[2:]
    # the mean of the link velocities is the velocity of the centre of mass
    assert Xd.mean() == pytest.approx(qdot[0], abs=1e-12 * (n + 1))
    assert Yd.mean() == pytest.approx(qdot[1], abs=1e-12 * (n + 1))
    # d/dt of the joint constraint: D Xdot - l A S(theta) thetadot = 0
    A, D = addition_matrix(n), difference_matrix(n)
    np.testing.assert_allclose(
        D @ Xd, l * A @ (np.sin(theta) * thetadot), rtol=0, atol=1e-11 * (n * l + 1)
    )
    np.testing.assert_allclose(
        D @ Yd, -l * A @ (np.cos(theta) * thetadot), rtol=0, atol=1e-11 * (n * l + 1)
    )


# --- numpy and CasADi through the same functions ----------------------------------------------


def _casadi_outputs(kind, q, qdot, l):
    """All kinematic outputs evaluated through a ca.Function of `kind` (ca.SX or ca.MX)."""
    n = q.size - 2
    qs, qds = kind.sym("q", n + 2), kind.sym("qdot", n + 2)
    X, Y = link_positions(qs, l)
    Xd, Yd = link_velocities(qs, qds, l)
    (xt, yt), (xh, yh) = link_ends(qs, l)
    hx, hy = head_position(qs, l)
    hxd, hyd = head_velocity(qs, qds, l)
    phi = relative_angles(qs[2:])
    outputs = [X, Y, Xd, Yd, xt, yt, xh, yh, hx, hy, hxd, hyd, phi]
    for expr in outputs:
        assert isinstance(expr, kind)
    f = ca.Function("kinematics", [qs, qds], outputs)
    return [np.array(v).ravel() for v in f(q, qdot)]


def _numpy_outputs(q, qdot, l):
    X, Y = link_positions(q, l)
    Xd, Yd = link_velocities(q, qdot, l)
    (xt, yt), (xh, yh) = link_ends(q, l)
    hx, hy = head_position(q, l)
    hxd, hyd = head_velocity(q, qdot, l)
    phi = relative_angles(q[2:])
    return [np.atleast_1d(v) for v in (X, Y, Xd, Yd, xt, yt, xh, yh, hx, hy, hxd, hyd, phi)]


@FAST
@given(robots_with_rates(), st.sampled_from([ca.SX, ca.MX]))
def test_numpy_and_casadi_agree(robot, kind):
    q, qdot, l = robot
    for sym, num in zip(_casadi_outputs(kind, q, qdot, l), _numpy_outputs(q, qdot, l), strict=True):
        assert sym.shape == num.shape
        np.testing.assert_allclose(sym, num, rtol=1e-12, atol=1e-12 * (q.size * l + 10))


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_casadi_row_vector_and_mixed_inputs(kind):
    rng = np.random.default_rng(7)
    q, qdot, l = rng.normal(size=6), rng.normal(size=6), 0.3
    X, Y = link_positions(q, l)
    Xd, Yd = link_velocities(q, qdot, l)
    qs = kind.sym("q", 1, 6)  # a row vector is accepted too
    f = ca.Function("f", [qs], [*link_positions(qs, l), *link_velocities(qs, qdot, l)])
    out = [np.array(v).ravel() for v in f(q)]
    for got, want in zip(out, (X, Y, Xd, Yd), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # a numeric q with a symbolic qdot
    qds = kind.sym("qdot", 6)
    g = ca.Function("g", [qds], list(link_velocities(q, qds, l)))
    for got, want in zip(g(qdot), (Xd, Yd), strict=True):
        np.testing.assert_allclose(np.array(got).ravel(), want, rtol=1e-12, atol=1e-12)
    # a CasADi DM is a number, not a symbol: it gives numpy arrays
    Xdm, _ = link_positions(ca.DM(q), l)
    assert isinstance(Xdm, np.ndarray)
    np.testing.assert_allclose(Xdm, X, rtol=0, atol=1e-15)


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
@pytest.mark.parametrize("n", [2, 5])
@pytest.mark.parametrize("row", [False, True])
def test_symbolic_relative_angles_are_a_column_of_n_minus_1(kind, n, row):
    """phi = D theta for a CasADi column or row of N angles: an (N-1) x 1 column, entries
    theta_i - theta_{i+1} (the MPC's (11c) bounds them, entry by entry)."""
    theta = kind.sym("theta", 1, n) if row else kind.sym("theta", n)
    phi = relative_angles(theta)
    assert isinstance(phi, kind)
    assert phi.shape == (n - 1, 1)
    values = np.linspace(0.3, -0.5, n) ** 2
    out = ca.Function("f", [theta], [phi])(values.reshape(theta.shape))
    assert out.shape == (n - 1, 1)
    np.testing.assert_allclose(np.array(out)[:, 0], values[:-1] - values[1:], rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(relative_angles(values), values[:-1] - values[1:], rtol=0,
                               atol=1e-15)


# --- batches: leading axes --------------------------------------------------------------------


@FAST
@given(st.integers(2, 20), half_length, st.integers(0, 2**32 - 1))
def test_batch_evaluation_equals_per_sample_evaluation(n, l, seed):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-3, 3, size=(3, 4, n + 2))
    Qd = rng.uniform(-1, 1, size=(3, 4, n + 2))
    X, Y = link_positions(Q, l)
    Xd, Yd = link_velocities(Q, Qd, l)
    (xt, _), (xh, _) = link_ends(Q, l)
    hx, hy = head_position(Q, l)
    assert X.shape == Xd.shape == xt.shape == (3, 4, n)
    assert hx.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            Xs, Ys = link_positions(Q[i, j], l)
            Xds, Yds = link_velocities(Q[i, j], Qd[i, j], l)
            (xts, _), (xhs, _) = link_ends(Q[i, j], l)
            np.testing.assert_allclose(X[i, j], Xs, rtol=0, atol=1e-13)
            np.testing.assert_allclose(Y[i, j], Ys, rtol=0, atol=1e-13)
            np.testing.assert_allclose(Xd[i, j], Xds, rtol=0, atol=1e-13)
            np.testing.assert_allclose(Yd[i, j], Yds, rtol=0, atol=1e-13)
            np.testing.assert_allclose(xt[i, j], xts, rtol=0, atol=1e-13)
            np.testing.assert_allclose(xh[i, j], xhs, rtol=0, atol=1e-13)
            assert (hx[i, j], hy[i, j]) == pytest.approx((Xs[-1], Ys[-1]), abs=1e-13)
    # one qdot broadcast against a batch of q
    Xd1, _ = link_velocities(Q, Qd[0, 0], l)
    np.testing.assert_allclose(Xd1[2, 3], link_velocities(Q[2, 3], Qd[0, 0], l)[0], atol=1e-13)


# --- bad input: clear errors that name the argument --------------------------------------------


@pytest.mark.parametrize("func", [addition_matrix, difference_matrix, k_matrix, k_matrix_sym])
@pytest.mark.parametrize("n", [1, 0, -3])
def test_too_few_links_is_a_value_error_naming_n(func, n):
    with pytest.raises(ValueError, match=r"n_links must be an integer >= 2"):
        func(n)


@pytest.mark.parametrize("func", [addition_matrix, difference_matrix, k_matrix, k_matrix_sym])
@pytest.mark.parametrize("n", [2.0, 3.5, "4", True, None])
def test_non_integer_n_is_a_type_error_naming_n(func, n):
    with pytest.raises(TypeError, match=r"n_links must be an integer"):
        func(n)


def test_numpy_integer_n_is_accepted():
    np.testing.assert_array_equal(k_matrix(np.int64(3)), k_matrix(3))


@pytest.mark.parametrize("l", [0.0, -0.2, -np.inf])
def test_non_positive_l_is_a_value_error_naming_l(l):
    q = np.zeros(5)
    with pytest.raises(ValueError, match=r"^half_length must be"):
        link_positions(q, l)
    with pytest.raises(ValueError, match=r"^half_length must be"):
        link_velocities(q, q, l)
    with pytest.raises(ValueError, match=r"^half_length must be"):
        link_ends(q, l)


@pytest.mark.parametrize("l", [np.nan, np.inf])
def test_non_finite_l_is_a_value_error_naming_l(l):
    with pytest.raises(ValueError, match=r"^half_length must be finite"):
        link_positions(np.zeros(5), l)


@pytest.mark.parametrize("l", ["0.2", None, [0.2], ca.SX.sym("l")])
def test_non_real_l_is_a_type_error_naming_l(l):
    with pytest.raises(TypeError, match=r"^half_length must be a real number"):
        link_positions(np.zeros(5), l)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("index", [0, 1, 3])
def test_non_finite_q_is_a_value_error_naming_q(bad, index):
    q = np.zeros(5)
    q[index] = bad
    with pytest.raises(ValueError, match=r"^q must contain only finite values"):
        link_positions(q, 0.2)
    with pytest.raises(ValueError, match=r"^q must contain only finite values"):
        link_velocities(q, np.zeros(5), 0.2)
    with pytest.raises(ValueError, match=r"^qdot must contain only finite values"):
        link_velocities(np.zeros(5), q, 0.2)


def test_q_of_wrong_length_for_n_links_names_q_and_the_length():
    with pytest.raises(ValueError, match=r"^q must have length n_links \+ 2 = 8 .*got length 7"):
        link_positions(np.zeros(7), 0.2, n_links=6)
    with pytest.raises(ValueError, match=r"^q must have length n_links \+ 2 = 8"):
        link_velocities(np.zeros(7), np.zeros(7), 0.2, n_links=6)
    with pytest.raises(ValueError, match=r"^q must have length n_links \+ 2 = 8"):
        link_positions(ca.SX.sym("q", 7), 0.2, n_links=6)
    with pytest.raises(ValueError, match=r"^q must have length n_links \+ 2"):
        n_links_of(np.zeros(7), n_links=6)
    assert n_links_of(np.zeros(8), n_links=6) == 6


@pytest.mark.parametrize("length", [0, 1, 2, 3])
def test_q_too_short_names_q(length):
    with pytest.raises(ValueError, match=r"^q must have length N \+ 2 with N >= 2 links"):
        link_positions(np.zeros(length), 0.2)
    with pytest.raises(ValueError, match=r"^q must have length N \+ 2 with N >= 2 links"):
        link_positions(ca.SX.sym("q", length), 0.2) if length else link_positions([], 0.2)


def test_scalar_or_matrix_q_names_q():
    with pytest.raises(ValueError, match=r"^q must be a vector"):
        link_positions(3.0, 0.2)
    with pytest.raises(ValueError, match=r"^q must be a CasADi vector"):
        link_positions(ca.SX.sym("q", 5, 2), 0.2)
    with pytest.raises(TypeError, match=r"^q must be an array of real numbers"):
        link_positions(["a", "b", "c", "d"], 0.2)


def test_n_links_must_be_an_integer_of_at_least_two():
    with pytest.raises(TypeError, match=r"^n_links must be an integer"):
        link_positions(np.zeros(5), 0.2, n_links=3.0)
    with pytest.raises(ValueError, match=r"^n_links must be an integer >= 2"):
        link_positions(np.zeros(3), 0.2, n_links=1)


@pytest.mark.parametrize("length", [4, 6, 9])
def test_qdot_of_a_different_length_names_qdot(length):
    with pytest.raises(ValueError, match=r"^qdot must have the same length as q, N \+ 2 = 5"):
        link_velocities(np.zeros(5), np.zeros(length), 0.2)
    with pytest.raises(ValueError, match=r"^qdot must have the same length as q"):
        link_velocities(ca.SX.sym("q", 5), ca.SX.sym("qdot", length), 0.2)
    with pytest.raises(ValueError, match=r"^qdot must have the same length as q"):
        head_velocity(np.zeros(5), np.zeros(length), 0.2)


def test_qdot_too_short_names_qdot():
    with pytest.raises(ValueError, match=r"^qdot must have length N \+ 2"):
        link_velocities(np.zeros(5), np.zeros(3), 0.2)


def test_mismatched_batches_and_mixed_casadi_kinds_are_clear_errors():
    with pytest.raises(ValueError, match=r"batch shapes of q \(3,\) and qdot \(4,\)"):
        link_velocities(np.zeros((3, 5)), np.zeros((4, 5)), 0.2)
    with pytest.raises(TypeError, match=r"q and qdot must be CasADi expressions of the same kind"):
        link_velocities(ca.MX.sym("q", 5), ca.SX.sym("qdot", 5), 0.2)
    with pytest.raises(ValueError, match=r"not a batch"):
        link_velocities(np.zeros((3, 5)), ca.SX.sym("qdot", 5), 0.2)


def test_theta_too_short_names_theta():
    with pytest.raises(ValueError, match=r"^theta must have at least 2 link angles"):
        relative_angles([0.1])
    with pytest.raises(ValueError, match=r"^theta must have at least 2 link angles"):
        relative_angles(ca.SX.sym("theta", 1))
    with pytest.raises(ValueError, match=r"^theta must contain only finite values"):
        relative_angles([0.1, np.nan])


def test_refusals_quote_the_numbers_and_kinds_they_saw():
    with pytest.raises(ValueError, match=r"got length 7$"):
        link_velocities(np.zeros(5), np.zeros(7), 0.2)
    with pytest.raises(TypeError, match=r"^q and qdot must be CasADi expressions of the same "
                                        r"kind \(both SX or both MX\), got MX and SX$"):
        link_velocities(ca.MX.sym("q", 5), ca.SX.sym("qdot", 5), 0.2)
    with pytest.raises(ValueError, match=r"^with a CasADi q or qdot, the other one must be a "
                                         r"single configuration \(a vector of length N \+ 2\), "
                                         r"not a batch$"):
        link_velocities(np.zeros((3, 5)), ca.SX.sym("qdot", 5), 0.2)
    with pytest.raises(ValueError, match=r"^the batch shapes of q \(2, 3\) and qdot \(4, 3\) "
                                         r"do not broadcast$"):
        link_velocities(np.zeros((2, 3, 5)), np.zeros((4, 3, 5)), 0.2)
    with pytest.raises(ValueError, match=r"^theta must be a CasADi vector"):
        relative_angles(ca.SX.sym("theta", 3, 3))


def test_relative_angles_of_a_casadi_dm_are_numbers():
    phi = relative_angles(ca.DM([0.3, 0.1, 0.0]))
    assert isinstance(phi, np.ndarray)
    np.testing.assert_allclose(phi, [0.2, 0.1], rtol=0, atol=1e-16)


@pytest.mark.parametrize("func", [link_ends, head_position])
def test_n_links_is_checked_by_the_derived_functions(func):
    q = np.zeros(5)
    with pytest.raises(ValueError, match=r"^q must have length n_links \+ 2 = 6"):
        func(q, 0.2, 4)
    func(q, 0.2, 3)                                     # the right count is accepted


def test_n_links_is_checked_by_head_velocity():
    with pytest.raises(ValueError, match=r"^q must have length n_links \+ 2 = 6"):
        head_velocity(np.zeros(5), np.zeros(5), 0.2, 4)
    np.testing.assert_array_equal(head_velocity(np.zeros(5), [1, 1, 0, 0, 0], 0.2, 3), (1.0, 1.0))


def test_the_old_keywords_l_and_n_still_work_with_a_warning_naming_the_new_ones():
    """One name per concept: half_length and n_links; l= and n= keep working for one release
    (the same call underneath), both at once is refused, positional calls never warn."""
    q = np.r_[0.1, -0.2, 0.3, -0.1, 0.2]
    new = link_positions(q, half_length=0.3)
    with pytest.warns(DeprecationWarning, match=r"^link_positions: the keyword l= is now "
                                                r"half_length= \(the old name is kept"):
        old = link_positions(q, l=0.3)
    np.testing.assert_array_equal(old, new)                  # the same code path twice
    np.testing.assert_array_equal(link_positions(q, 0.3), new)
    with pytest.raises(TypeError, match=r"^link_positions\(\) got both l= and half_length="):
        link_positions(q, l=0.3, half_length=0.3)
    assert list(inspect.signature(link_positions).parameters) == ["q", "half_length", "n_links"]
    with pytest.warns(DeprecationWarning, match=r"^k_matrix: the keyword n= is now n_links="):
        np.testing.assert_array_equal(k_matrix(n=4), k_matrix(n_links=4))
    fk = derive_forward_kinematics(2)
    with pytest.warns(DeprecationWarning, match=r"^ForwardKinematicsDerivation.n is now "
                                                r"ForwardKinematicsDerivation.n_links"):
        assert fk.n == fk.n_links == 2
