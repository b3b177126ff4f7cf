"""Tests of snaketutor.guidance: the field (9), the Lyapunov rate (10), integral curves.

Property-based over random points, gains and directions for every kind of path: the field's
identities (grad Phi . chi = -k Phi ||grad Phi||^2; the tangential part is orthogonal to the
gradient and as long as it), numpy vs CasADi, the symbolic derivation of (10) for a generic
potential, the behaviour along integral curves, RK4's fourth order on an integral curve.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from snaketutor.guidance import (
    DivergedError,
    guidance_vector,
    integral_curve,
    lyapunov_function,
    lyapunov_rate,
    rotation_matrix,
)
from snaketutor.model import rk4_step
from snaketutor.paths import Circle, Line, Path, Sinusoid
from snaketutor.symbolic import derive_lyapunov

FAST = settings(max_examples=40, deadline=None)
coord = st.floats(-4.0, 4.0, allow_nan=False, allow_infinity=False)   # [m]
gain = st.floats(0.05, 10.0, allow_nan=False, allow_infinity=False)
direction = st.sampled_from([1, -1, 1.0, -1.0])

PATHS = {
    "line": Line(-0.4, intercept=0.5),
    "sinusoid": Sinusoid(),
    "sinusoid2": Sinusoid(amplitude=0.5, frequency=1.5),
    "circle": Circle(1.5, center=(0.5, -0.25)),
    "typed": Path.from_expression("y - 0.5*sin(1.5*x) + 0.1*x**2"),
}
path_names = st.sampled_from(sorted(PATHS))


@FAST
@given(name=path_names, px=coord, py=coord, k=gain, h=direction)
def test_field_identities(name, px, py, k, h):
    path = PATHS[name]
    phi = path.phi(px, py)
    gx, gy = path.grad(px, py)
    g2 = gx * gx + gy * gy
    cx, cy = guidance_vector(path, px, py, k, h)
    scale = (1 + abs(phi)) * (1 + g2) * (1 + k)
    # grad Phi^T chi = -k Phi ||grad Phi||^2  (the step from (10a) to (10b))
    assert abs(gx * cx + gy * cy - (-k * phi * g2)) <= 1e-12 * scale
    # the tangential part h R(pi/2) grad Phi: orthogonal to grad Phi, of the same length
    tx, ty = cx + k * phi * gx, cy + k * phi * gy
    assert abs(tx * gx + ty * gy) <= 1e-12 * scale
    assert np.isclose(tx * tx + ty * ty, g2, rtol=1e-9, atol=1e-12 * scale)
    # ... and it is h times the rotation by +90 degrees: the 2D cross product has the sign of h
    assert (gx * ty - gy * tx) * h >= -1e-12 * scale
    # (10b)
    assert np.isclose(lyapunov_rate(path, px, py, k), -k * g2 * phi**2, rtol=1e-12, atol=1e-300)
    assert lyapunov_rate(path, px, py, k) <= 0.0
    assert np.isclose(lyapunov_function(path, px, py), 0.5 * phi**2)


@FAST
@given(name=path_names, k=gain, h=direction,
       pts=st.lists(st.tuples(coord, coord), min_size=1, max_size=6))
def test_numpy_and_casadi_agree(name, k, h, pts):
    path = PATHS[name]
    xs = np.array([p[0] for p in pts])
    ys = np.array([p[1] for p in pts])
    want_x, want_y = guidance_vector(path, xs, ys, k, h)
    want_v = lyapunov_rate(path, xs, ys, k)
    for kind in (ca.SX, ca.MX):
        X, Y = kind.sym("X", len(pts)), kind.sym("Y", len(pts))
        cx, cy = guidance_vector(path, X, Y, k, h)
        assert isinstance(cx, kind) and cx.shape == (len(pts), 1)
        f = ca.Function("f", [X, Y], [cx, cy, lyapunov_rate(path, X, Y, k)])
        gx, gy, gv = (np.asarray(v).ravel() for v in f(xs, ys))
        assert np.allclose(gx, want_x, rtol=1e-12, atol=1e-12)
        assert np.allclose(gy, want_y, rtol=1e-12, atol=1e-12)
        assert np.allclose(gv, want_v, rtol=1e-12, atol=1e-12)


def test_field_by_hand_for_the_papers_path():
    xs = np.linspace(-3, 3, 7)
    ys = np.linspace(-2, 2, 7)
    k = 2.7
    for h in (1, -1):
        cx, cy = guidance_vector(Sinusoid(), xs, ys, k, h)
        e = ys - np.sin(xs)
        # chi = h R(pi/2) (-cos x, 1) - k e (-cos x, 1) = h (-1, -cos x) - k e (-cos x, 1)
        assert np.allclose(cx, -h + k * e * np.cos(xs))
        assert np.allclose(cy, -h * np.cos(xs) - k * e)


def test_direction_convention_on_the_papers_path():
    """h = -1 travels the sinusoid towards +x (the paper's case), h = +1 towards -x."""
    xs = np.linspace(-10, 10, 101)
    on_path = np.sin(xs)
    cx, _ = guidance_vector(Sinusoid(), xs, on_path, 2.7, -1)
    assert np.allclose(cx, 1.0)
    cx, _ = guidance_vector(Sinusoid(), xs, on_path, 2.7, 1)
    assert np.allclose(cx, -1.0)
    t, xi = integral_curve(Sinusoid(), (-1.0, -1.0), k=2.7, h=-1, duration=10.0, dt=0.02)
    assert xi[-1, 0] > 8.0 and abs(Sinusoid().phi(*xi[-1])) < 1e-6


def test_rotation_matrix():
    R = rotation_matrix(np.pi / 2)
    assert np.allclose(R, [[0, -1], [1, 0]], atol=1e-15)
    assert np.allclose(R @ [3.0, 4.0], [-4.0, 3.0])
    batch = rotation_matrix(np.linspace(0, 1, 5))
    assert batch.shape == (5, 2, 2)
    assert np.allclose(batch @ batch.transpose(0, 2, 1), np.eye(2))
    a = ca.SX.sym("a")
    Rs = ca.Function("R", [a], [rotation_matrix(a)])
    assert np.allclose(np.asarray(Rs(0.3)), rotation_matrix(0.3))
    with pytest.raises(ValueError, match="alpha"):
        rotation_matrix(np.nan)


def test_lyapunov_derivation_for_a_generic_potential():
    d = derive_lyapunov()
    assert d.matches_paper()
    assert d.tangential == 0
    assert sp.simplify(d.Vdot - d.Vdot_paper) == 0
    assert d.Vdot_raw != d.Vdot                     # the raw form still needs simplifying
    assert d.R == sp.Matrix([[0, -1], [1, 0]])
    # with a concrete potential substituted, (10b) agrees with the numeric lyapunov_rate
    xs, ys = sp.symbols("x y", real=True)
    concrete = d.in_xy(d.Vdot_paper).subs(d.Phi(xs, ys), d.Phi(xs, ys))  # display form
    phi_expr = ys - sp.sin(xs)
    value = concrete.replace(d.Phi, sp.Lambda((xs, ys), phi_expr)).doit()
    value = value.subs({d.k: 2.7, xs: 0.4, ys: -0.3})
    assert np.isclose(float(value), lyapunov_rate(Sinusoid(), 0.4, -0.3, 2.7))


@pytest.mark.parametrize("name", sorted(PATHS))
def test_along_integral_curves(name):
    """|Phi| non-increasing, Phi(t) = Phi(0) exp(-k int ||grad Phi||^2), dV/dt = (10b)."""
    path = PATHS[name]
    k, h = 1.5, -1
    starts = np.array([[-1.0, -1.0], [1.0, 2.0], [0.3, 0.2], [2.0, -1.5]])
    t, xi = integral_curve(path, starts, k=k, h=h, duration=3.0, dt=0.002)
    phi, gx, gy = path.phi_and_grad(xi[..., 0], xi[..., 1])
    assert np.all(np.diff(np.abs(phi), axis=0) <= 1e-10)
    g2 = gx**2 + gy**2
    integral = np.concatenate([np.zeros((1, len(starts))),
                               np.cumsum(0.5 * (g2[1:] + g2[:-1]) * np.diff(t)[:, None], axis=0)])
    predicted = phi[0] * np.exp(-k * integral)
    # tolerances: the trapezoidal rule on the exponent (~1e-4 relative), and RK4's own error,
    # which leaves |Phi| ~ 1e-9 on the path instead of 0
    assert np.allclose(phi, predicted, rtol=2e-3, atol=1e-8)
    V = lyapunov_function(path, xi[..., 0], xi[..., 1])
    step = t[1] - t[0]
    dV = (-V[4:] + 8 * V[3:-1] - 8 * V[1:-3] + V[:-4]) / (12 * step)   # fourth-order differences
    rate = lyapunov_rate(path, xi[..., 0], xi[..., 1], k)[2:-2]
    assert np.allclose(dV, rate, rtol=1e-4, atol=1e-7 * np.abs(rate).max())


def test_circle_centre_is_an_equilibrium():
    circle = Circle(1.0)
    cx, cy = guidance_vector(circle, 0.0, 0.0, 2.7, -1)
    assert cx == 0.0 and cy == 0.0 and lyapunov_rate(circle, 0.0, 0.0, 2.7) == 0.0
    t, xi = integral_curve(circle, (0.0, 0.0), 2.7, -1, duration=5.0, dt=0.05)
    assert np.all(xi == 0.0)                        # it never leaves: V stays at R^4 / 2
    # a start near the centre leaves it, slowly at first, and reaches the circle
    t, xi = integral_curve(circle, (1e-3, 0.0), 2.7, -1, duration=5.0, dt=0.01)
    r = np.hypot(xi[:, 0], xi[:, 1])
    assert r[10] < 2e-3 and abs(r[-1] - 1.0) < 1e-6


def test_rk4_is_fourth_order_on_an_integral_curve():
    """Error at t = 2 s vs a fine reference for halving steps: the log-log slope is 4 +- 0.2."""
    path = Sinusoid()
    xi0 = np.array([-1.0, -1.0])
    _, ref = integral_curve(path, xi0, 2.7, -1, duration=2.0, dt=2.0 / 8192)
    dts = 2.0 / np.array([20, 40, 80, 160, 320])
    errors = []
    for dt in dts:
        _, xi = integral_curve(path, xi0, 2.7, -1, duration=2.0, dt=dt)
        errors.append(np.linalg.norm(xi[-1] - ref[-1]))
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert abs(slope - 4.0) < 0.2, slope


def test_integral_curve_shapes_and_steps():
    t, xi = integral_curve(Line(0.0), (0.0, 1.0), 1.0, 1, duration=1.0, dt=0.3)
    assert len(t) == 5 and np.isclose(t[-1], 1.0) and xi.shape == (5, 2)   # 4 steps of 0.25
    t, xi = integral_curve(Line(0.0), [[0.0, 1.0], [0.0, -1.0]], 1.0, 1, duration=1.0, dt=0.1)
    assert xi.shape == (11, 2, 2)
    # on a horizontal line the error obeys e' = -k e exactly: compare with RK4's own factor
    z = 0.1
    factor = 1 - z + z**2 / 2 - z**3 / 6 + z**4 / 24
    assert np.allclose(xi[:, 0, 1], factor ** np.arange(11), rtol=1e-13)
    # one integral_curve step is one rk4_step of the field
    def field(p, _u):
        return np.array(guidance_vector(Sinusoid(), p[0], p[1], 2.0, -1))
    _, xi = integral_curve(Sinusoid(), (0.2, 0.5), 2.0, -1, duration=0.1, dt=0.1)
    assert np.allclose(xi[1], rk4_step(field, np.array([0.2, 0.5]), None, 0.1), atol=1e-15)


def test_integral_curve_reports_blow_up():
    with pytest.raises(FloatingPointError, match="reduce dt"):
        integral_curve(Circle(1.0), (30.0, 0.0), k=10.0, h=1, duration=1.0, dt=0.5)


@pytest.mark.parametrize("k", [0.0, -1.0, np.nan, np.inf])
def test_bad_gain_refused(k):
    with pytest.raises(ValueError, match="k must"):
        guidance_vector(Sinusoid(), 0.0, 0.0, k, -1)
    with pytest.raises(ValueError, match="k must"):
        lyapunov_rate(Sinusoid(), 0.0, 0.0, k)


@pytest.mark.parametrize("h", [0, 2, 0.5, -1.5, np.nan])
def test_bad_direction_refused(h):
    with pytest.raises(ValueError, match="h must be 1 or -1"):
        guidance_vector(Sinusoid(), 0.0, 0.0, 1.0, h)


@pytest.mark.parametrize("h", [True, "1", None])
def test_direction_of_wrong_type_refused(h):
    with pytest.raises(TypeError, match="h must be 1 or -1"):
        guidance_vector(Sinusoid(), 0.0, 0.0, 1.0, h)


def test_other_bad_input_refused():
    with pytest.raises(TypeError, match="path must be"):
        guidance_vector(lambda x, y: y, 0.0, 0.0, 1.0, 1)
    with pytest.raises(ValueError, match="x must"):
        guidance_vector(Sinusoid(), np.inf, 0.0, 1.0, 1)
    with pytest.raises(ValueError, match="y must"):
        guidance_vector(Sinusoid(), 0.0, [0.0, np.nan], 1.0, 1)
    with pytest.raises(TypeError, match="k must"):
        guidance_vector(Sinusoid(), 0.0, 0.0, ca.SX.sym("k"), 1)
    with pytest.raises(ValueError, match="duration"):
        integral_curve(Sinusoid(), (0, 0), 1.0, 1, duration=0.0, dt=0.1)
    with pytest.raises(ValueError, match="dt"):
        integral_curve(Sinusoid(), (0, 0), 1.0, 1, duration=1.0, dt=-0.1)
    with pytest.raises(ValueError, match="xi0"):
        integral_curve(Sinusoid(), (0, 0, 0), 1.0, 1, duration=1.0, dt=0.1)
    with pytest.raises(ValueError, match="xi0"):
        integral_curve(Sinusoid(), (0, np.nan), 1.0, 1, duration=1.0, dt=0.1)


def test_explorer_reports_refused_and_undefined_expressions(tmp_path, monkeypatch):
    """The explorer's typed potential is parsed safely; problems are shown in words."""
    import IPython.display
    import matplotlib

    matplotlib.use("Agg")
    from snaketutor.book.guidance import GUIDANCE_PATHS, guidance_explorer, guidance_figure

    shown = []
    monkeypatch.setattr(IPython.display, "display",
                        lambda obj, *a, **k: shown.append(getattr(obj, "data", repr(obj))))
    typed = [label for label, maker in GUIDANCE_PATHS.items() if maker is None][0]
    sentinel = tmp_path / "pwned"
    result = guidance_figure(typed, f"__import__('os').system('touch {sentinel}')",
                              2.7, -1, -1.0, -1.0, 6.0)
    assert result is None and not sentinel.exists()
    assert "Cannot use this expression" in shown[-1] and "__import__" in shown[-1]
    assert guidance_figure(typed, "log(x) + y", 2.7, -1, -1.0, -1.0, 6.0) is None
    assert "could not be computed" in shown[-1]
    path = guidance_figure(typed, "y - 0.5*sin(1.5*x)", 2.7, -1, -1.0, -1.0, 2.0)
    assert isinstance(path, Path) and path.name == "Φ = y - 0.5*sin(1.5*x)"
    ready = guidance_figure(list(GUIDANCE_PATHS)[0], "ignored", 2.7, -1, -1.0, -1.0, 2.0)
    assert isinstance(ready, Sinusoid)
    box = guidance_explorer()
    sliders = [w for w in box.children[0].children[1].children]
    assert len(sliders) == 4
    assert all(w.continuous_update is False for w in sliders)
    with pytest.raises(ValueError, match="h must be 1 or -1"):
        guidance_explorer(h=0)
    with pytest.raises(ValueError, match="k must be between"):
        guidance_explorer(k=50.0)


def test_refusals_in_full():
    """Every refusal of the guidance functions says what it got and what it wants."""
    with pytest.raises(ValueError) as err:
        rotation_matrix(ca.SX.sym("a", 2))
    assert str(err.value) == "alpha must be a CasADi scalar, got shape (2, 1)"
    with pytest.raises(TypeError) as err:
        guidance_vector(Sinusoid(), 0.0, 0.0, ca.SX.sym("k"), 1)
    assert str(err.value) == ("k must be a real number > 0 (the guidance gain of (9)), "
                              "not a CasADi symbol")
    with pytest.raises(TypeError) as err:
        guidance_vector(Sinusoid(), 0.0, 0.0, 1.0, True)
    assert str(err.value) == "h must be 1 or -1 (the direction of travel in (9)), got True (bool)"
    with pytest.raises(TypeError) as err:
        integral_curve(Sinusoid(), (0, 0), 1.0, "1", duration=1.0, dt=0.1)
    assert str(err.value) == "h must be 1 or -1 (the direction of travel in (9)), got '1' (str)"
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), (0, 0), 1.0, 0.5, duration=1.0, dt=0.1)
    assert str(err.value) == ("h must be 1 or -1 (the direction of travel in (9)), got 0.5; "
                              "for the paper's sinusoid h = -1 travels towards +x")
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), np.zeros((1, 1, 2)), 1.0, 1, duration=1.0, dt=0.1)
    assert str(err.value) == "xi0 must have shape (2,) or (m, 2), got (1, 1, 2)"
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), (0, 0), 0.0, 1, duration=1.0, dt=0.1)
    assert str(err.value) == "k must be > 0, got 0.0"
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), (0, 0), 1.0, 1, duration=1.0, dt=0.0)
    assert str(err.value) == "dt must be > 0, got 0.0"
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), (0, 0), 1.0, 1, duration=0.0, dt=0.1)
    assert str(err.value) == "duration must be > 0, got 0.0"
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), (0, np.nan), 1.0, 1, duration=1.0, dt=0.1)
    assert str(err.value) == "xi0 must contain only finite values (no nan or inf)"
    with pytest.raises(ValueError) as err:
        integral_curve(Sinusoid(), (0, 0, 0), 1.0, 1, duration=1.0, dt=0.1)
    assert str(err.value) == "xi0 must have length 2 along its last axis, got shape (3,)"
    with pytest.raises(ValueError) as err:
        rotation_matrix([0.0, np.inf])
    assert str(err.value) == "alpha must contain only finite values (no nan or inf)"
    # every function checks its path first
    not_a_path = "path must be a snaketutor.paths.Path"
    for call in (lambda: lyapunov_function(lambda x, y: y, 0.0, 0.0),
                 lambda: lyapunov_rate(lambda x, y: y, 0.0, 0.0, 1.0),
                 lambda: integral_curve(lambda x, y: y, (0, 0), 1.0, 1, 1.0, 0.1)):
        with pytest.raises(TypeError, match=not_a_path):
            call()
    # the gain and the direction are checked, not just passed on
    with pytest.raises(ValueError, match="k must be > 0"):
        lyapunov_rate(Sinusoid(), 0.0, 0.0, -1.0)


def test_divergence_is_reported_in_full():
    """A diverging curve is a DivergedError (a ValueError) with the time, the bound, the step
    and the gain; a stage point beyond the numbers guidance_vector accepts counts as diverged."""
    with pytest.raises(DivergedError) as err:
        integral_curve(Circle(1.0), [(1.0, 0.0), (-300.0, 0.0)], k=10.0, h=1,
                       duration=1.0, dt=0.25)
    assert isinstance(err.value, ValueError)
    assert str(err.value) == (
        "the integral curve diverged at t = 0.25 s (it left |xi| <= 3.01e+08 m): the step "
        "0.25 s is too long for k = 10 from this start (RK4 is stable for about "
        "k |grad Phi|^2 dt < 2.8); reduce dt")
    with pytest.raises(DivergedError) as err:          # a stage lands beyond 1e9: refused
        integral_curve(Circle(1.0), (1e8, 0.0), k=10.0, h=1, duration=1.0, dt=0.5)
    assert str(err.value).startswith("the integral curve diverged at t = 0.5 s (it left "
                                     "|xi| <= 1e+14 m): the step 0.5 s")
    # a curve that converges within the bound is returned whole, however far it starts
    t, xi = integral_curve(Line(0.0), (0.0, 1e5), 1.0, 1, duration=1.0, dt=0.1)
    assert np.allclose(xi[:, 1], 1e5 * (1 - 0.1 + 0.1**2 / 2 - 0.1**3 / 6 + 0.1**4 / 24)
                       ** np.arange(11), rtol=1e-13)


def test_integral_curve_steps_divide_the_duration():
    """n = ceil(duration / dt) up to rounding: 1.1 / 0.1 = 11.000000000000002 is 11 steps of
    exactly 0.1 s; a duration far below dt is one step."""
    t, xi = integral_curve(Line(0.0), (0.0, 1.0), 1.0, 1, duration=1.1, dt=0.1)
    assert t.shape == (12,) and xi.shape == (12, 2)
    assert np.allclose(np.diff(t), 0.1, rtol=1e-12) and t[0] == 0.0 and t[-1] == 1.1
    t, xi = integral_curve(Line(0.0), (0.0, 1.0), 1.0, 1, duration=1e-12, dt=1.0)
    assert list(t) == [0.0, 1e-12] and xi.shape == (2, 2)
    assert np.allclose(xi[1], [-1e-12, 1.0 - 1e-12], rtol=0, atol=1e-15)   # chi = (-1, -1)
