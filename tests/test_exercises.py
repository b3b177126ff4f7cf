"""The exercise self-checks: right answers pass, each typical mistake gets its own message."""

from __future__ import annotations

import re

import numpy as np
import pytest

from snaketutor.book.exercises import (
    CheckPassed,
    ExerciseError,
    check_guidance_vector,
    check_k_matrix,
    check_link_positions,
    check_lyapunov_rate,
    check_rk4_step,
)
from snaketutor.guidance import guidance_vector, lyapunov_rate
from snaketutor.kinematics import addition_matrix, difference_matrix, k_matrix, link_positions
from snaketutor.model import rk4_step
from snaketutor.paths import Circle, Line, Sinusoid


def fails_with(pattern: str):
    """pytest.raises for an ExerciseError whose message matches ``pattern`` (a regex)."""
    return pytest.raises(ExerciseError, match=pattern)


def student_K(n):
    A, D = addition_matrix(n), difference_matrix(n)
    return A.T @ np.linalg.inv(D @ D.T) @ D


# --------------------------------------------------------------------------------------------
# the messages are objects a student can read
# --------------------------------------------------------------------------------------------

def test_exercise_error_is_an_assertion_error_with_a_message():
    assert issubclass(ExerciseError, AssertionError)
    with pytest.raises(AssertionError) as info:
        check_k_matrix(np.zeros((6, 6)))
    assert str(info.value)  # never a bare AssertionError


def test_passed_message_shows_without_quotes():
    msg = check_k_matrix(student_K(6))
    assert isinstance(msg, CheckPassed) and isinstance(msg, str)
    assert repr(msg) == str(msg) and msg.startswith("Correct")


# --------------------------------------------------------------------------------------------
# K = A^T (D D^T)^{-1} D
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [2, 3, 6, 9])
def test_k_right_matrix_passes(n):
    assert f"N = {n}" in check_k_matrix(student_K(n), n_links=n)


def test_k_right_function_passes_for_every_n():
    msg = check_k_matrix(student_K, n_links=6)
    assert "N = 6, 2, 3, 5" in msg


def test_k_wrong_shape():
    D = difference_matrix(6)
    given = " for N = 6 (check_k_matrix's n_links)"
    with fails_with(re.escape(f"wrong shape: expected (6, 6){given}, got (5, 6)")
                    + ".*shape of A and D"):
        check_k_matrix(D)
    with fails_with(re.escape(f"wrong shape: expected (6, 6){given}, got (5, 5)")):
        check_k_matrix(D @ D.T)


def test_k_function_hard_coded_for_six_links():
    with fails_with(re.escape("wrong shape: expected (2, 2) for N = 2, got (6, 6)")):
        check_k_matrix(lambda n: student_K(6), n_links=6)


@pytest.mark.parametrize("rows", [[1], [0, 3], [5]])
def test_k_wrong_sign_in_some_rows(rows):
    K = student_K(6)
    K[rows] *= -1
    names = " and ".join(str(r + 1) for r in rows)
    plural = "s" if len(rows) > 1 else ""
    with fails_with(re.escape(f"your K has the wrong sign in row{plural} {names} for N = 6")):
        check_k_matrix(K)


def test_k_wrong_sign_everywhere_transpose_and_no_inverse():
    K = student_K(6)
    with fails_with("wrong sign everywhere: it equals -K"):
        check_k_matrix(-K)
    with fails_with(r"you computed K\^T"):
        check_k_matrix(K.T)
    A, D = addition_matrix(6), difference_matrix(6)
    with fails_with("instead of its inverse"):
        check_k_matrix(A.T @ (D @ D.T) @ D)
    with fails_with(r"you computed K\^T .*swapping A and D"):
        check_k_matrix(D.T @ np.linalg.inv(D @ D.T) @ A)


def test_k_one_wrong_entry_names_row_and_column():
    K = student_K(6)
    K[2, 1] += 0.25
    expected = k_matrix(6)[2, 1]
    with fails_with(re.escape(
            f"row 3 differs from K = A^T (DD^T)^{{-1}} D at column 2 for N = 6: "
            f"expected {expected:.4g}, got {expected + 0.25:.4g}")):
        check_k_matrix(K)


def test_k_not_numbers_nan_and_raising_function():
    with fails_with("is not an array of numbers"):
        check_k_matrix("K")
    K = student_K(6)
    K[0, 0] = np.nan
    with fails_with("contains nan or inf"):
        check_k_matrix(K)

    def broken(n):
        raise ZeroDivisionError("oops")

    with fails_with(r"your function raised ZeroDivisionError: oops -- when called as K\(6\)"):
        check_k_matrix(broken)


def test_k_bad_use_of_the_checker_is_a_plain_error():
    with pytest.raises(ValueError, match="^n_links must be an integer >= 2"):
        check_k_matrix(student_K(6), n_links=1)


# --------------------------------------------------------------------------------------------
# forward kinematics (4)
# --------------------------------------------------------------------------------------------

def fk(q, l):
    K = k_matrix(len(q) - 2)
    return -l * K.T @ np.cos(q[2:]) + q[0], -l * K.T @ np.sin(q[2:]) + q[1]


def test_fk_right_answers_pass():
    assert "10 random configurations (N = 6 and 3)" in check_link_positions(fk)
    assert check_link_positions(link_positions, n_links=4, half_length=0.35).startswith("Correct")
    # a column-vector (N x 1) result is accepted too
    assert check_link_positions(lambda q, l: tuple(np.reshape(v, (-1, 1)) for v in fk(q, l)))


def _K(q):
    return k_matrix(len(q) - 2)


MISTAKES = {
    "full link length 2 l": lambda q, l: fk(q, 2 * l),
    "you used l / 2": lambda q, l: fk(q, l / 2),
    r"you used K instead of K\^T": lambda q, l: (-l * _K(q) @ np.cos(q[2:]) + q[0],
                                               -l * _K(q) @ np.sin(q[2:]) + q[1]),
    r"you left out \+ 1 p": lambda q, l: (-l * _K(q).T @ np.cos(q[2:]),
                                         -l * _K(q).T @ np.sin(q[2:])),
    r"the sign of the l K\^T term is wrong": lambda q, l: (l * _K(q).T @ np.cos(q[2:]) + q[0],
                                                         l * _K(q).T @ np.sin(q[2:]) + q[1]),
    "cos and sin are swapped": lambda q, l: (-l * _K(q).T @ np.sin(q[2:]) + q[0],
                                             -l * _K(q).T @ np.cos(q[2:]) + q[1]),
    r"you returned \(Y, X\)": lambda q, l: fk(q, l)[::-1],
    "reverse order": lambda q, l: tuple(v[::-1] for v in fk(q, l)),
}


@pytest.mark.parametrize("pattern", list(MISTAKES))
def test_fk_each_typical_mistake_is_named(pattern):
    with fails_with(pattern):
        check_link_positions(MISTAKES[pattern])


def test_fk_one_coordinate_wrong():
    def y_without_p(q, l):
        X, Y = fk(q, l)
        return X, Y - q[1]

    with fails_with(r"your X is right, but your Y: you left out \+ 1 p"):
        check_link_positions(y_without_p)

    def y_off(q, l):
        X, Y = fk(q, l)
        return X, Y + np.arange(len(Y)) * 0.01

    with fails_with(r"your X is right, but your Y differs from \(4b\) at link 2"):
        check_link_positions(y_off)


def test_fk_wrong_return_shapes():
    with fails_with(r"must return the pair \(X, Y\)"):
        check_link_positions(lambda q, l: 3.0)
    with fails_with(r"your X has shape \(5,\), expected \(6,\)"):
        check_link_positions(lambda q, l: (fk(q, l)[0][:-1], fk(q, l)[1]))


def test_fk_hard_coded_number_of_links():
    def fk6(q, l):
        K = k_matrix(6)
        return -l * K.T @ np.cos(q[2:8]) + q[0], -l * K.T @ np.sin(q[2:8]) + q[1]

    with fails_with("raised ValueError"):
        check_link_positions(fk6)


# --------------------------------------------------------------------------------------------
# the guidance field (9)
# --------------------------------------------------------------------------------------------

PATHS = [Sinusoid(), Line(0.5, intercept=0.3), Circle(2.0)]


def chi_factory(path, k=2.7, h=-1, *, sign_h=1, sign_k=1, gain=None, scaled=True,
                tangent=True, normalised=False):
    """A student's field with the chosen mistakes."""
    def chi(x, y):
        e, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        tx, ty = (-gy, gx) if tangent else (gx, gy)
        if normalised:
            norm = np.hypot(gx, gy)
            tx, ty = tx / norm, ty / norm
        kk = k if gain is None else gain
        ee = e if scaled else 1.0
        hh = sign_h * h
        return hh * tx - sign_k * kk * ee * gx, hh * ty - sign_k * kk * ee * gy
    return chi


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.name)
def test_guidance_right_answers_pass(path):
    assert check_guidance_vector(chi_factory(path), path).startswith("Correct")
    # the package's own function, with the signature (path, x, y, k, h)
    assert "(and with -h and k/2)" in check_guidance_vector(guidance_vector, path, k=1.3, h=1)

    def chi4(x, y, k, h):
        return guidance_vector(path, x, y, k, h)

    assert check_guidance_vector(chi4, path).startswith("Correct")


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.name)
def test_guidance_mistakes_are_named(path):
    with fails_with(r"your field is not tangent to the path at \(x, y\) = \("):
        check_guidance_vector(chi_factory(path, tangent=False), path)
    with fails_with("wrong direction of travel h"):
        check_guidance_vector(chi_factory(path, sign_h=-1), path)
    with fails_with("the convergence term has the wrong sign"):
        check_guidance_vector(chi_factory(path, sign_k=-1), path)
    with fails_with("your field has no convergence term"):
        check_guidance_vector(chi_factory(path, gain=0.0), path)
    with fails_with(r"your convergence term has the gain 1 instead of k = 2\.7"):
        check_guidance_vector(chi_factory(path, gain=1.0), path)
    with fails_with("not scaled by the error"):
        check_guidance_vector(chi_factory(path, scaled=False), path)


def test_guidance_normalised_tangent_on_the_sinusoid():
    path = Sinusoid()  # ||grad Phi|| = sqrt(1 + cos^2 x) != 1 on most of the path
    with fails_with(r"does not normalise the gradient"):
        check_guidance_vector(chi_factory(path, normalised=True), path)


def test_guidance_ignoring_h_is_caught_when_fn_takes_h():
    path = Sinusoid()

    def chi_fixed_h(x, y, k, h):
        return guidance_vector(path, x, y, k, -1)   # ignores its h

    with fails_with(r"wrong direction of travel h.*\(k = 2\.7, h = 1\)"):
        check_guidance_vector(chi_fixed_h, path, h=-1)


def test_guidance_bad_return_and_bad_arguments():
    path = Sinusoid()
    with fails_with(r"must be the pair \(chi_x, chi_y\)"):
        check_guidance_vector(lambda x, y: (1.0, 2.0, 3.0), path)
    with pytest.raises(TypeError, match="path must be a snaketutor.paths.Path"):
        check_guidance_vector(chi_factory(path), "y - sin(x)")
    with pytest.raises(ValueError, match="h must be 1 or -1"):
        check_guidance_vector(chi_factory(path), path, h=0.5)
    with pytest.raises(TypeError, match="positional arguments"):
        check_guidance_vector(lambda x: x, path)


# --------------------------------------------------------------------------------------------
# the Lyapunov rate (10b)
# --------------------------------------------------------------------------------------------

def vdot_factory(path, k=2.7, *, factor=1.0, grad_power=2, e_power=2, with_k=True, offset=0.0):
    def vdot(x, y):
        e, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        g = np.hypot(gx, gy)
        return -factor * (k if with_k else 1.0) * g**grad_power * e**e_power + offset
    return vdot


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.name)
def test_lyapunov_right_answers_pass(path):
    assert check_lyapunov_rate(vdot_factory(path), path).startswith("Correct")
    msg = check_lyapunov_rate(lambda x, y, k: lyapunov_rate(path, x, y, k), path, k=1.5)
    assert "(and with 2 k)" in msg


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.name)
def test_lyapunov_mistakes_are_named(path):
    with fails_with("your Vdot has the wrong sign"):
        check_lyapunov_rate(vdot_factory(path, factor=-1.0), path)
    with fails_with(r"you used \|\|grad Phi\|\| where \(10b\) has \|\|grad Phi\|\|\^2"):
        check_lyapunov_rate(vdot_factory(path, grad_power=1), path)
    with fails_with(r"you used e where \(10b\) has e\^2"):
        check_lyapunov_rate(vdot_factory(path, e_power=1), path)
    with fails_with("the gain k is missing"):
        check_lyapunov_rate(vdot_factory(path, with_k=False), path)
    with fails_with(r"your Vdot is 2 times \(10b\).*not 2 e edot"):
        check_lyapunov_rate(vdot_factory(path, factor=2.0), path)
    with fails_with("your Vdot is not zero on the path"):
        check_lyapunov_rate(vdot_factory(path, offset=-0.1), path)


def test_lyapunov_positive_and_generic_messages():
    path = Sinusoid()

    def positive_somewhere(x, y):
        e = float(path.phi(x, y))
        return e**3  # zero on the path, positive where e > 0

    with fails_with(r"your Vdot is positive at \(x, y\) = "):
        check_lyapunov_rate(positive_somewhere, path)

    def slightly_off(x, y):
        return float(lyapunov_rate(path, x, y, 2.7)) * (1 + 0.01 * x)

    with fails_with(r"your Vdot differs from \(10b\) at \(x, y\) = "):
        check_lyapunov_rate(slightly_off, path)


def test_lyapunov_ignoring_k_is_caught_when_fn_takes_k():
    path = Line(1.0)
    with fails_with(r"\(k = 5\.4\)"):
        check_lyapunov_rate(lambda x, y, k: lyapunov_rate(path, x, y, 2.7), path, k=2.7)


# --------------------------------------------------------------------------------------------
# one RK4 step
# --------------------------------------------------------------------------------------------

def rk4(f, q, u, dt):
    k1 = f(q, u)
    k2 = f(q + dt / 2 * k1, u)
    k3 = f(q + dt / 2 * k2, u)
    k4 = f(q + dt * k3, u)
    return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_rk4_right_answers_pass():
    assert check_rk4_step(rk4) == ("Correct: your step agrees with RK4 on 3 problems "
                                   "with 2 step lengths each.")
    assert check_rk4_step(rk4_step).startswith("Correct")


def _full_stages(f, q, u, dt):
    k1 = f(q, u)
    k2 = f(q + dt * k1, u)
    k3 = f(q + dt * k2, u)
    k4 = f(q + dt * k3, u)
    return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _k3_from_k1(f, q, u, dt):
    k1 = f(q, u)
    k2 = f(q + dt / 2 * k1, u)
    k3 = f(q + dt / 2 * k1, u)
    k4 = f(q + dt * k3, u)
    return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _in_place(f, q, u, dt):
    q += dt * 0  # touches q: the new state is written into the caller's array
    q[...] = rk4(f, q.copy(), u, dt)
    return q


RK_MISTAKES = {
    "explicit Euler step": lambda f, q, u, dt: q + dt * f(q, u),
    r"midpoint \(RK2\) step": lambda f, q, u, dt: q + dt * f(q + dt / 2 * f(q, u), u),
    "your weights are wrong": lambda f, q, u, dt: q + dt / 4 * sum(
        _stages(f, q, u, dt)),
    "your stages k2 and k3 use a full step": _full_stages,
    "your k3 is evaluated with k1 instead of k2": _k3_from_k1,
    "you returned the increment": lambda f, q, u, dt: rk4(f, q, u, dt) - q,
    "you forgot the step length dt": lambda f, q, u, dt: q + (rk4(f, q, u, dt) - q) / dt,
    "your step changed q in place": _in_place,
}


def _stages(f, q, u, dt):
    k1 = f(q, u)
    k2 = f(q + dt / 2 * k1, u)
    k3 = f(q + dt / 2 * k2, u)
    k4 = f(q + dt * k3, u)
    return k1, k2, k3, k4


@pytest.mark.parametrize("pattern", list(RK_MISTAKES))
def test_rk4_each_typical_mistake_is_named(pattern):
    with fails_with(pattern):
        check_rk4_step(RK_MISTAKES[pattern])


def test_rk4_unknown_method_reports_its_order():
    def kutta3(f, q, u, dt):  # Kutta's third-order method
        k1 = f(q, u)
        k2 = f(q + dt / 2 * k1, u)
        k3 = f(q - dt * k1 + 2 * dt * k2, u)
        return q + dt / 6 * (k1 + 4 * k2 + k3)

    with pytest.raises(ExerciseError) as info:
        check_rk4_step(kutta3)
    message = str(info.value)
    assert "your step differs from RK4 on a pendulum" in message
    order = float(re.search(r"a method of order ([0-9.]+)", message).group(1))
    assert 2.5 < order < 3.5


def test_rk4_wrong_shape_and_raising():
    with fails_with(r"your step returned shape \(\), expected \(2,\)"):
        check_rk4_step(lambda f, q, u, dt: float(q[0]))
    with fails_with("your function raised KeyError"):
        check_rk4_step(lambda f, q, u, dt: {}["k1"])


# --------------------------------------------------------------------------------------------
# properties over the number of links
# --------------------------------------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=30, deadline=None)
@given(n=st.integers(min_value=2, max_value=12), data=st.data())
def test_k_sign_message_names_the_negated_row_for_any_n(n, data):
    assert check_k_matrix(student_K(n), n_links=n).startswith("Correct")
    row = data.draw(st.integers(min_value=0, max_value=n - 1))
    K = student_K(n)
    K[row] *= -1
    with fails_with(re.escape(f"wrong sign in row {row + 1} for N = {n}")):
        check_k_matrix(K, n_links=n)


@settings(max_examples=20, deadline=None)
@given(n=st.integers(min_value=2, max_value=10), l=st.floats(min_value=0.05, max_value=1.0))
def test_fk_package_passes_and_full_length_is_named_for_any_size(n, l):
    assert check_link_positions(link_positions, n_links=n, half_length=l,
                                samples=2).startswith("Correct")
    with fails_with("full link length 2 l"):
        check_link_positions(lambda q, ll: link_positions(q, 2 * ll), n_links=n,
                             half_length=l, samples=2)
