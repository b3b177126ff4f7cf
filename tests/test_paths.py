"""Tests of snaketutor.paths: potentials (6), gradients (7), the safe expression parser.

Property-based over random points for every kind of path: sympy, numpy and CasADi (SX and MX)
agree; gradients and Hessians agree with finite differences; constant derivatives are broadcast;
the exact distance agrees with closed forms. The parser refuses hostile text without running it.
"""

from __future__ import annotations

import ast
import builtins
import math
import os
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from snaketutor import expressions, path_registry, paths
from snaketutor.expressions import parse_expression
from snaketutor.paths import Circle, Line, Path, Sinusoid, check_path, distance_to_path, x, y

FAST = settings(max_examples=40, deadline=None)
coord = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)  # [m]

PATHS = {
    "line": Line(0.7, intercept=-0.3),
    "sinusoid": Sinusoid(),
    "sinusoid2": Sinusoid(amplitude=0.5, frequency=1.5),
    "circle": Circle(1.5, center=(0.5, -0.25)),
    "typed": Path.from_expression("y - 0.5*sin(1.5*x) + 0.1*x**2"),
    "typed_exp": Path.from_expression("exp(x/3) + y**3/3 + y - 2"),
}
path_names = st.sampled_from(sorted(PATHS))


# --- the ready-made potentials ------------------------------------------------------------

def test_ready_made_expressions_are_the_papers():
    assert sp.simplify(Line(2.0, 1.0).expr - (y - 2 * x - 1)) == 0
    assert Sinusoid().expr == y - sp.sin(x)                          # the paper's path, Section 4
    assert sp.simplify(Sinusoid(2.0, 3.0).expr - (y - 2 * sp.sin(3 * x))) == 0
    assert sp.expand(Circle(2.0).expr - (x**2 + y**2 - 4)) == 0       # text below (6)
    assert sp.expand(Circle(1.0, (1.0, 2.0)).expr - ((x - 1) ** 2 + (y - 2) ** 2 - 1)) == 0


def test_default_parameters_are_the_documented_ones():
    """Line(a) passes through the origin (the command line's 'line' is Line(0.5)); Sinusoid()
    is y = sin x; Circle(R) is centred on the origin."""
    line = Line(0.5)
    assert line.intercept == 0.0 and line.slope == 0.5
    assert sp.expand(line.expr - (y - x / 2)) == 0
    assert line.phi(0.0, 0.0) == 0.0 and line.phi(2.0, 1.0) == 0.0
    assert path_registry.path_from_spec("line").phi(0.0, 0.0) == 0.0
    assert path_registry.path_from_spec("line").intercept == 0.0
    s = Sinusoid()
    assert (s.amplitude, s.frequency) == (1.0, 1.0)
    assert s.phi(math.pi / 2, 1.0) == pytest.approx(0.0, abs=1e-15)
    c = Circle(2.0)
    assert c.center == (0.0, 0.0)
    assert c.phi(0.0, 0.0) == -4.0 and c.phi(0.0, 2.0) == 0.0


@FAST
@given(name=path_names, px=coord, py=coord)
def test_numpy_matches_sympy(name, px, py):
    path = PATHS[name]
    subs = {x: px, y: py}
    assert np.isclose(path.phi(px, py), float(path.expr.subs(subs)), rtol=1e-12, atol=1e-12)
    gx, gy = path.grad(px, py)
    assert np.isclose(gx, float(path.grad_expr[0].subs(subs)), rtol=1e-12, atol=1e-12)
    assert np.isclose(gy, float(path.grad_expr[1].subs(subs)), rtol=1e-12, atol=1e-12)


@FAST
@given(name=path_names, px=coord, py=coord)
def test_gradient_and_hessian_match_finite_differences(name, px, py):
    path = PATHS[name]
    eps = 1e-6
    gx, gy = path.grad(px, py)
    fd_x = (path.phi(px + eps, py) - path.phi(px - eps, py)) / (2 * eps)
    fd_y = (path.phi(px, py + eps) - path.phi(px, py - eps)) / (2 * eps)
    scale = 1 + abs(gx) + abs(gy)
    assert abs(gx - fd_x) < 1e-6 * scale and abs(gy - fd_y) < 1e-6 * scale
    (hxx, hxy), (hyx, hyy) = path.hessian(px, py)
    assert hxy == hyx
    gxp, gyp = path.grad(px + eps, py)
    gxm, gym = path.grad(px - eps, py)
    hscale = 1 + abs(hxx) + abs(hxy) + abs(hyy)
    assert abs(hxx - (gxp - gxm) / (2 * eps)) < 1e-5 * hscale
    assert abs(hxy - (gyp - gym) / (2 * eps)) < 1e-5 * hscale


@FAST
@given(name=path_names, pts=st.lists(st.tuples(coord, coord), min_size=1, max_size=7))
def test_numpy_and_casadi_agree(name, pts):
    path = PATHS[name]
    xs = np.array([p[0] for p in pts])
    ys = np.array([p[1] for p in pts])
    n = len(pts)
    for kind in (ca.SX, ca.MX):
        X, Y = kind.sym("X", n), kind.sym("Y", n)
        phi = path.phi(X, Y)
        gx, gy = path.grad(X, Y)
        (hxx, hxy), (_, hyy) = path.hessian(X, Y)
        assert isinstance(phi, kind) and phi.shape == (n, 1) and gx.shape == (n, 1)
        f = ca.Function("f", [X, Y], [phi, gx, gy, hxx, hxy, hyy])
        got = [np.asarray(v).ravel() for v in f(xs, ys)]
        want = [path.phi(xs, ys), *path.grad(xs, ys), *path.hessian(xs, ys)[0],
                path.hessian(xs, ys)[1][1]]
        for g, w in zip(got, want, strict=True):
            assert np.allclose(g, w, rtol=1e-12, atol=1e-12)


def test_casadi_scalar_mixed_with_number():
    s = ca.SX.sym("s")
    phi = Sinusoid().phi(s, 0.25)
    f = ca.Function("f", [s], [phi])
    assert np.isclose(float(f(0.3)), 0.25 - np.sin(0.3))
    gx, gy = Line(0.5).grad(s, 1.0)           # constant derivatives stay CasADi
    assert isinstance(gx, ca.SX) and float(ca.evalf(gx)) == -0.5 and float(ca.evalf(gy)) == 1.0
    with pytest.raises(TypeError, match="both be SX or both MX"):
        Sinusoid().phi(ca.SX.sym("a"), ca.MX.sym("b"))


def test_constant_derivatives_are_broadcast():
    line = Line(0.5, 1.0)
    pts = np.zeros((3, 4))
    gx, gy = line.grad(pts, 2.0)
    assert gx.shape == (3, 4) and gy.shape == (3, 4)
    assert np.all(gx == -0.5) and np.all(gy == 1.0)
    gx[0, 0] = 9.0                              # a fresh array, not a read-only view
    (hxx, hxy), (_, hyy) = Circle(1.0).hessian(np.zeros(5), np.zeros(5))
    assert hxx.shape == (5,) and np.all(hxx == 2) and np.all(hxy == 0) and np.all(hyy == 2)
    # broadcasting of x against y
    phi = Sinusoid().phi(np.zeros((2, 1)), np.arange(3.0))
    assert phi.shape == (2, 3) and np.allclose(phi, np.arange(3.0))
    # scalars in, floats out
    assert isinstance(Sinusoid().phi(0.5, 0.1), float)
    assert isinstance(Line(1.0).grad(0.5, 0.1)[0], float)


def test_accepts_lists_ints_and_casadi_dm():
    s = Sinusoid()
    assert np.allclose(s.phi([0, 1], [1, 1]), [1.0, 1 - np.sin(1)])
    assert np.allclose(s.phi(ca.DM([0.0, 1.0]), 1.0), [1.0, 1 - np.sin(1)])
    assert s.phi(0, 1) == 1.0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_points_refused(bad):
    s = Sinusoid()
    with pytest.raises(ValueError, match="x must"):
        s.phi(bad, 0.0)
    with pytest.raises(ValueError, match="y must"):
        s.grad(0.0, np.array([0.0, bad]))
    with pytest.raises(TypeError, match="x must be a real number"):
        s.phi("1.0", 0.0)


@pytest.mark.parametrize("radius", [0.0, -1.0, np.nan, np.inf])
def test_bad_radius_refused(radius):
    with pytest.raises(ValueError, match="radius"):
        Circle(radius)


def test_bad_parameters_refused():
    with pytest.raises(ValueError, match="center"):
        Circle(1.0, center=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="center"):
        Circle(1.0, center=(np.nan, 0.0))
    with pytest.raises(ValueError, match="frequency"):
        Sinusoid(frequency=0.0)
    with pytest.raises(ValueError, match="amplitude"):
        Sinusoid(amplitude=np.inf)
    with pytest.raises(ValueError, match="slope"):
        Line(np.nan)
    with pytest.raises(TypeError, match="intercept"):
        Line(1.0, intercept="0")
    with pytest.raises(TypeError, match="from_expression"):
        Path("y - x")
    with pytest.raises(ValueError, match="only"):
        Path(y - sp.Symbol("z"))
    with pytest.raises(ValueError, match="Abs"):
        Path(y - sp.Abs(x))


def test_display():
    s = Sinusoid()
    assert s.latex() == r"\Phi(x, y) = y - \sin{\left(x \right)}"
    assert s._repr_latex_().startswith("$") and s._repr_latex_().endswith("$")
    assert repr(Circle(2.0)) == "Circle(radius=2.0, center=(0.0, 0.0))"
    assert "sinusoid" in s.name
    assert Path.from_expression(" y - x ").name == "Φ = y - x"


# --- the safe expression parser ------------------------------------------------------------

def test_from_expression_builds_the_expected_potential():
    p = Path.from_expression("y - 0.5*sin(1.5*x)")
    assert sp.simplify(p.expr - (y - sp.Float(0.5) * sp.sin(sp.Float(1.5) * x))) == 0
    q = Path.from_expression("(x - 1)**2 + y**2/4 - pi + e - E + atan2(y, 2) + sqrt(x**2 + 1)")
    want = (x - 1) ** 2 + y**2 / 4 - sp.pi + sp.atan2(y, 2) + sp.sqrt(x**2 + 1)
    assert sp.simplify(q.expr - want) == 0
    assert np.isclose(q.phi(0.3, -0.2), float(want.subs({x: 0.3, y: -0.2})))
    assert Path.from_expression("(" * 150 + "y - x" + ")" * 150).expr == y - x   # deep, legal
    assert Path.from_expression("-" * 20 + "x + y").expr == x + y
    with pytest.raises(ValueError, match="at most 60 are allowed"):    # bounded tree size
        Path.from_expression("-" * 300 + "x + y")
    r = Path.from_expression("-x + +y - tanh(x)*cosh(y)/sinh(2 + x**2) + exp(-x) * log(2+y**2) "
                             "+ tan(x/9) + asin(x/99) + acos(y/99) + atan(x)")
    assert r.expr.free_symbols == {x, y}


HOSTILE = [
    "__import__('os').system('touch {sentinel}')",
    "().__class__.__bases__[0].__subclasses__()",
    "lambda: 1",
    "x.__class__",
    "[x for x in ()]",
    "open('{sentinel}', 'w')",
    "exec('open(\"{sentinel}\", \"w\")')",
    "eval('1')",
    '"a"',
    "x if y else 1",
    "9**9**9**9",
    "10**10**10",
    "__import__",
    "x.real",
    "getattr(x, 'y')",
    "sin.__globals__",
    "sin(x)[0]",
    "(x := 1)",
    "x and y",
    "x < y",
    "{1: 2}",
    "{x}",
    "(x, y)",
    "f'{x}'",
    "sin(*[x])",
    "sin(x=1)",
    "x @ y",
    "x // 2",
    "x % 2",
    "x ^ 2",
    "~x",
    "not x",
    "1j * x",
    "True + x",
    "None",
    "...",
    "b'x'",
    "breakpoint()",
    "globals()",
    "print(x)",
    "Integer(1) + x",
    "x; import os",
    "import os",
    "z + x",
    "X + y",
    "x" * 501,
    "(" * 240 + "x" + ")" * 240,
]


@pytest.mark.parametrize("template", HOSTILE)
def test_hostile_text_refused_and_nothing_runs(template, tmp_path):
    """Refused with a ValueError while eval, exec, compile, __import__, open, os.system,
    sympify and parse_expr are replaced by traps; no trap fires and no file appears."""
    sentinel = tmp_path / "pwned"
    text = template.replace("{sentinel}", str(sentinel))
    calls = []

    def trap_for(name):
        def trap(*args, **kwargs):
            calls.append(name)
            raise RuntimeError(f"{name} was called")
        return trap

    real_compile = builtins.compile

    def ast_only_compile(source, filename, mode, flags=0, *args, **kwargs):
        # ast.parse is compile(..., flags=PyCF_ONLY_AST): a parse, no code object, no run
        if not flags & ast.PyCF_ONLY_AST:
            calls.append("compile (to code)")
            raise RuntimeError("compile to code was called")
        return real_compile(source, filename, mode, flags, *args, **kwargs)

    targets = [(builtins, name) for name in ("eval", "exec", "__import__", "open")]
    targets += [(sp, "sympify"), (sp, "parse_expr"), (sp.parsing.sympy_parser, "parse_expr"),
                (os, "system")]
    saved = [(obj, name, getattr(obj, name)) for obj, name in targets]
    for obj, name in targets:            # traps set for the parse only (pytest needs imports)
        setattr(obj, name, trap_for(name))
    saved.append((builtins, "compile", real_compile))
    builtins.compile = ast_only_compile
    try:
        parse_expression(text)
        outcome = None
    except Exception as exc:  # noqa: BLE001 - inspected below
        outcome = exc
    finally:
        for obj, name, original in saved:
            setattr(obj, name, original)
    assert calls == [], f"{calls} called while parsing {text!r}"
    assert isinstance(outcome, ValueError), f"{text!r} gave {outcome!r}"
    assert "expression refused" in str(outcome)
    assert not sentinel.exists()


@pytest.mark.parametrize("text", HOSTILE[:12])
def test_hostile_text_refused_by_the_public_constructor(text, tmp_path):
    sentinel = tmp_path / "pwned"
    with pytest.raises(ValueError, match="expression refused"):
        Path.from_expression(text.replace("{sentinel}", str(sentinel)))
    assert not sentinel.exists()


def test_valid_text_never_reaches_sympify(monkeypatch):
    """The sympy expression is built node by node: sympify/parse_expr never see the text."""
    seen = []
    real_sympify = sp.sympify

    def watch(a, *args, **kwargs):
        if isinstance(a, str):
            seen.append(a)
            raise AssertionError("sympify got text")
        return real_sympify(a, *args, **kwargs)

    monkeypatch.setattr(sp, "sympify", watch)
    monkeypatch.setattr(sys.modules["sympy.core.sympify"], "sympify", watch)
    monkeypatch.setattr(sp, "parse_expr", lambda *a, **k: seen.append(a) or 1 / 0)
    monkeypatch.setattr(sp.parsing.sympy_parser, "parse_expr",
                        lambda *a, **k: seen.append(a) or 1 / 0)
    p = Path.from_expression("y - 0.5*sin(1.5*x)")
    assert seen == []
    assert np.isclose(p.phi(1.0, 0.0), -0.5 * np.sin(1.5))


@pytest.mark.parametrize("text, words", [
    ("abs(x) + y", "kink"),
    ("y - sign(x)", "jumps"),
    ("floor(x) - y", "jumps"),
    ("max(x, y)", "kink"),
    ("Min(x, y)", "kink"),
    ("Heaviside(x) - y", "jumps"),
    ("sqrt(x**2) - y", "not differentiable"),   # sympy makes this Abs(x) for a real x
    ("3", "does not depend on x or y"),
    ("pi - e", "does not depend on x or y"),
    ("1/0 + x", "not finite"),
    ("log(0) + y", "not finite"),
    ("y - (-1)**0.5*x", "not finite and real"),
    ("x +", "does not parse"),
    ("", "empty"),
    ("   ", "empty"),
    ("sin(x, y)", "takes 1 argument"),
    ("atan2(y)", "takes 2 arguments"),
    ("x**1e999", "non-finite"),
    ("x**101", "exponent"),
    ("1e200**2 + x", "exceeds"),
    ("10**400 + x", "exponent larger than 100"),
    ("x + 12345678901234567890", "integer literal"),
    ("sin + x", "without a call"),
])
def test_invalid_expressions_refused_in_words(text, words):
    with pytest.raises(ValueError, match=words):
        Path.from_expression(text)


def test_error_message_lists_what_is_allowed():
    with pytest.raises(ValueError) as info:
        Path.from_expression("x.__class__")
    msg = str(info.value)
    assert "attribute access" in msg and "Allowed:" in msg and "sin()" in msg


def test_non_string_refused():
    with pytest.raises(TypeError, match="text must be a string"):
        Path.from_expression(y - x)


def test_the_parser_is_its_own_module_and_paths_re_exports_its_names():
    """snaketutor.expressions owns x, y and the allow-list; paths imports them (no cycle)."""
    assert paths.x is expressions.x and paths.y is expressions.y
    assert paths.ALLOWED_FUNCTIONS is expressions.ALLOWED_FUNCTIONS
    assert parse_expression("y - sin(x)") == Path.from_expression("y - sin(x)").expr
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys, snaketutor.expressions; "
         "print(sorted(m for m in sys.modules if m.startswith('snaketutor')))"],
        capture_output=True, text=True, check=True).stdout
    assert "snaketutor.paths" not in loaded, loaded


# --- the distance to the path -------------------------------------------------------------

@settings(max_examples=15, deadline=None)
@given(pts=st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=1, max_size=20))
def test_distance_matches_closed_forms(pts):
    px = np.array([p[0] for p in pts])
    py = np.array([p[1] for p in pts])
    line = Line(0.7, -0.3)
    d = distance_to_path(line, px, py, window=(-8, 8, -8, 8), resolution=100)
    assert np.allclose(d, np.abs(py - 0.7 * px + 0.3) / np.sqrt(1 + 0.49), atol=1e-10)
    circle = Circle(1.5, center=(0.5, -0.25))
    r = np.hypot(px - 0.5, py + 0.25)
    d = distance_to_path(circle, px, py, window=(-3, 3, -3, 3), resolution=200)
    far_from_centre = r > 1e-3               # at the centre every point of the circle is nearest
    assert np.allclose(d[far_from_centre], np.abs(r - 1.5)[far_from_centre], atol=1e-10)
    assert np.allclose(d, np.abs(r - 1.5), atol=1e-3)


def test_distance_to_sinusoid_matches_brute_force():
    rng = np.random.default_rng(0)
    px, py = rng.uniform(-3, 3, 30), rng.uniform(-2, 2, 30)
    d = distance_to_path(Sinusoid(), px, py, window=(-7, 7, -4, 4))
    t = np.linspace(-7, 7, 1_400_001)            # the curve (t, sin t), spacing 1e-5
    brute = np.array([np.min(np.hypot(t - a, np.sin(t) - b)) for a, b in zip(px, py, strict=True)])
    assert np.all(d <= brute + 1e-12)            # never farther than a sampled curve point
    assert np.allclose(d, brute, atol=1e-9)


def test_distance_counts_only_the_path_inside_the_window():
    """The x-axis seen through the window x in [5, 6]: the segment from (5, 0) to (6, 0). The
    Newton polish must not move the foot point onto the part of the path outside the window."""
    px, py = np.array([0.0, 5.5, 7.0]), np.array([1.0, 1.0, 0.5])
    d = distance_to_path(Line(0.0), px, py, window=(5.0, 6.0, -1.0, 2.0))
    np.testing.assert_allclose(d, [math.hypot(5.0, 1.0), 1.0, math.hypot(1.0, 0.5)], rtol=1e-9)


def test_distance_bad_input():
    with pytest.raises(ValueError, match="no point inside window"):
        distance_to_path(Circle(1.0), 0.0, 0.0, window=(5, 6, 5, 6))
    with pytest.raises(ValueError, match="x_min < x_max"):
        distance_to_path(Circle(1.0), 0.0, 0.0, window=(1, -1, -1, 1))
    with pytest.raises(TypeError, match="path must be"):
        distance_to_path("circle", 0.0, 0.0, window=(-1, 1, -1, 1))
    with pytest.raises(ValueError, match="resolution"):
        distance_to_path(Circle(1.0), 0.0, 0.0, window=(-2, 2, -2, 2), resolution=3)


@pytest.mark.parametrize("text, match", [
    ("y - sin(x) # a comment", "comment"),
    ("y - sin(x)\nimport os", "several lines"),
    ("y - x; x", "several lines"),
    ("sin(" * 99 + "x" + ")" * 99, "at most 60 are allowed"),
    ("y - " + "exp(" * 4 + "x" + ")" * 4, "nests functions more than 3 deep"),
    ("y - " + "+".join(f"sin({k})" for k in range(11)), "calls 11 functions"),
    ("y - " + "*".join(["10**15"] * 30) + "*x", "at most 60 are allowed"),
    ("y - 1e200 * 1e200 * x", "not finite or larger than 1e"),
    ("y + acos(2)", "not a real number"),
    ("y - exp(10**15)", "not finite or larger"),
    ("y + acos(x**2 + 2)", "not a finite real number anywhere"),
    ("sqrt(-1 - x**2 - y**2)", "not a finite real number anywhere"),
    ("y - tan(exp(sin(x*y)))*tan(exp(cos(x*y)))*tan(exp(sin(x+y)))", "operations"),
])
def test_costly_or_meaningless_expressions_are_refused_in_words(text, match):
    """Bounded cost: the tree's size and nesting, the numbers in it and the size of its
    derivatives are limited; potentials that are nowhere finite and real are refused; every
    failure is a ValueError in words (never a RecursionError, OverflowError or a hang)."""
    assert len(text) <= 500
    with pytest.raises(ValueError, match=match):
        Path.from_expression(text)


def test_a_path_is_built_within_its_time_bound(monkeypatch):
    """The time bound behind the structural limits turns a slow build into a ValueError."""
    import snaketutor.paths as paths_mod

    monkeypatch.setattr(paths_mod, "MAX_BUILD_SECONDS", 1e-4)
    with pytest.raises(ValueError, match="took longer than"):
        Path.from_expression("y - sin(x)*cos(y) + exp(-x**2)*atan2(y, 1 + x**2)")


def test_derivative_errors_become_value_errors(monkeypatch):
    import snaketutor.paths as paths_mod

    def deep(*args, **kwargs):
        raise RecursionError("maximum recursion depth exceeded")

    monkeypatch.setattr(paths_mod.sp, "diff", deep)
    with pytest.raises(ValueError, match="derivatives could not be built"):
        Path.from_expression("y - sin(x)")


# --- named paths for the command line and the explorer (path_from_spec) -----------------------

@pytest.mark.parametrize("spec, want", [
    ("sinusoid", "Sinusoid(amplitude=1.0, frequency=1.0)"),
    (" Sinusoid ", "Sinusoid(amplitude=1.0, frequency=1.0)"),
    ("sinusoid:2,3", "Sinusoid(amplitude=2.0, frequency=3.0)"),
    ("line", "Line(slope=0.5, intercept=0.0)"),
    ("line:2", "Line(slope=2.0, intercept=0.0)"),
    ("line:1,2", "Line(slope=1.0, intercept=2.0)"),
    ("circle", "Circle(radius=2.0, center=(0.0, 0.0))"),
    ("circle:3", "Circle(radius=3.0, center=(0.0, 0.0))"),
    ("circle:3,1,2", "Circle(radius=3.0, center=(1.0, 2.0))"),
    ("y - x", "Path('-x + y')"),
])
def test_path_from_spec_builds_the_named_path(spec, want):
    assert repr(path_registry.path_from_spec(spec)) == want


def test_path_from_spec_returns_a_path_as_it_is():
    p = Sinusoid()
    assert path_registry.path_from_spec(p) is p


@pytest.mark.parametrize("spec, error, message", [
    ("line:a", ValueError, r"^path 'line:a': the numbers after ':' must be comma-separated "
                           r"reals, e.g\. line:1,1$"),
    ("circle:x", ValueError, r"^path 'circle:x': the numbers after ':' must be comma-separated "
                             r"reals, e\.g\. circle:2$"),
    ("sinusoid:1", ValueError, r"^path 'sinusoid:1': sinusoid takes 0 or 2 numbers after ':' "
                               r"\(the paper's y = sin x"),
    ("sinusoid:1,2,3", ValueError, r"^path 'sinusoid:1,2,3': sinusoid takes 0 or 2 numbers"),
    ("line:1,2,3", ValueError, r"^path 'line:1,2,3': line takes 0 or 1 or 2 numbers after ':' "
                               r"\(the line y = 0\.5 x \(line:a,b for y = a x \+ b\)\)$"),
    ("circle:1,2", ValueError, r"^path 'circle:1,2': circle takes 0 or 1 or 3 numbers"),
    ("circle:1,2,3,4", ValueError, r"^path 'circle:1,2,3,4': circle takes 0 or 1 or 3 numbers"),
    (3, TypeError, r"^path must be a string \(sinusoid, line, circle or an expression in x and y\) "
                   r"or a Path, got int$"),
])
def test_path_from_spec_refusals_say_what_is_accepted(spec, error, message):
    with pytest.raises(error, match=message):
        path_registry.path_from_spec(spec)


def test_the_named_paths_come_from_one_registry():
    """PATHS holds each named path once: the command line's help (PATH_SPECS), the parser
    (path_from_spec) and the book's menus are read from it."""
    assert tuple(path_registry.PATHS) == ("sinusoid", "line", "circle")
    assert path_registry.PATH_SPECS == {name: e.spec_help
                                        for name, e in path_registry.PATHS.items()}
    assert path_registry.PATH_SPECS["circle"] == ("the circle of radius 2 m about the origin "
                                          "(circle:R or circle:R,cx,cy)")
    assert path_registry.PATHS["line"].arities == (0, 1, 2)
    # a menu: label -> specification; a bare name has its entry's label, numbers the path's name
    menu = path_registry.PATHS.menu("sinusoid", "line:0.5,0.5", "circle", "circle:3", typed=True)
    assert menu == {"sinusoid y = sin x (the paper's)": "sinusoid",
                    "line y = 0.5 x + 0.5": "line:0.5,0.5", "circle R = 2": "circle",
                    "circle R = 3": "circle:3", "typed expression Φ(x, y) =": None}
    assert list(path_registry.PATHS.menu()) == ["sinusoid y = sin x (the paper's)",
                                                "line y = 0.5 x", "circle R = 2"]
    assert [repr(path_registry.path_from_spec(s)) for s in menu.values() if s] == [
        "Sinusoid(amplitude=1.0, frequency=1.0)", "Line(slope=0.5, intercept=0.5)",
        "Circle(radius=2.0, center=(0.0, 0.0))", "Circle(radius=3.0, center=(0.0, 0.0))"]
    # a recorded potential is read back as the registered path it is, else None
    typed = Path.from_expression("x**2 + y**2 - 4")
    assert repr(path_registry.PATHS.match(typed)) == "Circle(radius=2.0, center=(0.0, 0.0))"
    assert path_registry.PATHS.match(Path.from_expression("y - 2*x")) is None
    assert repr(path_registry.PATHS.match(Path.from_expression(str(Line(0.5).expr)))) == \
        "Line(slope=0.5, intercept=0.0)"


def test_the_book_menus_are_the_registry_s():
    from snaketutor.book.closed_loop import CLOSED_LOOP_PATHS
    from snaketutor.book.guidance import GUIDANCE_PATHS

    assert GUIDANCE_PATHS == path_registry.PATHS.menu("sinusoid", "line:0.5,0.5", "circle",
                                                      typed=True)
    assert CLOSED_LOOP_PATHS == path_registry.PATHS.menu(typed=True)
    assert [k for k, v in GUIDANCE_PATHS.items() if v is None] == ["typed expression Φ(x, y) ="]


def test_a_new_named_path_is_one_register_line():
    registry = path_registry.PathRegistry()
    entry = registry.register("ellipse", lambda a=2.0, b=1.0: Path.from_expression(
        f"x**2/{a:g}**2 + y**2/{b:g}**2 - 1"), "ellipse 2 x 1", "the ellipse (ellipse:a,b)",
        arities=(0, 2))
    assert registry["ellipse"] is entry and len(registry) == 1
    assert registry.parse("ellipse:3,1").expr == x**2 / 9 + y**2 - 1
    assert registry.parse("y - x").expr == y - x                 # anything else: a potential
    assert registry.spec_help() == {"ellipse": "the ellipse (ellipse:a,b)"}
    with pytest.raises(ValueError, match=r"^path 'ellipse:1': ellipse takes 0 or 2 numbers "
                                         r"after ':' \(the ellipse \(ellipse:a,b\)\)$"):
        registry.parse("ellipse:1")
    with pytest.raises(TypeError, match=r"^path must be a string \(ellipse or an expression"):
        registry.parse(2.0)


@pytest.mark.parametrize("call, error, message", [
    (lambda r: r.register("line", Sinusoid, "l", "h", arities=(0,)), ValueError,
     r"^name 'line' is registered already"),
    (lambda r: r.register("Two words", Sinusoid, "l", "h", arities=(0,)), ValueError,
     r"^name must be a lower-case word \(letters, digits, '_'\), got 'Two words'$"),
    (lambda r: r.register("a:b", Sinusoid, "l", "h", arities=(0,)), ValueError,
     r"^name must be a lower-case word"),
    (lambda r: r.register(3, Sinusoid, "l", "h", arities=(0,)), ValueError,
     r"^name must be a lower-case word .* got 3$"),
    (lambda r: r.register("p", "Sinusoid", "l", "h", arities=(0,)), TypeError,
     r"^factory must be callable as factory\(\*numbers\) -> Path, got str$"),
    (lambda r: r.register("p", Sinusoid, "", "h", arities=(0,)), ValueError,
     r"^label must not be empty$"),
    (lambda r: r.register("p", Sinusoid, "l", None, arities=(0,)), TypeError,
     r"^spec_help must be text"),
    (lambda r: r.register("p", Sinusoid, "l", "h", arities=[0, 2]), ValueError,
     r"^arities must be a non-empty tuple of distinct counts of numbers from 0 to 16, "
     r"got \[0, 2\]$"),
    (lambda r: r.register("p", Sinusoid, "l", "h", arities=(0, 0)), ValueError,
     r"^arities must be"),
    (lambda r: r.register("p", Sinusoid, "l", "h", arities=(True,)), ValueError,
     r"^arities must be"),
    (lambda r: r["ellipse"], KeyError,
     r"name 'ellipse' is not a registered path; the paths are \('sinusoid', 'line', "
     r"'circle'\)"),
    (lambda r: r[3], TypeError, r"^name must be the name of a path \(a str\), got int$"),
    (lambda r: r.menu("circle", "circle:2"), ValueError,
     r"^specs: 'circle:2' has the label 'circle R = 2' of 'circle'; each path of a menu "
     r"needs its own$"),
    (lambda r: r.menu("circle:x"), ValueError, r"^path 'circle:x': the numbers after ':'"),
    (lambda r: r.menu(3), TypeError, r"^spec must be text"),
    (lambda r: r.menu(typed="yes"), TypeError, r"^typed must be True or False"),
    (lambda r: r.match("circle"), TypeError, r"^path must be a snaketutor.paths.Path"),
])
def test_bad_input_to_the_registry_is_refused_by_name(call, error, message):
    with pytest.raises(error, match=message):
        call(path_registry.PATHS)
    assert tuple(path_registry.PATHS) == ("sinusoid", "line", "circle")      # nothing was added


def test_names_and_reprs():
    assert Line(2.0, 1.5).name == "line y = 2 x + 1.5"
    assert Circle(2.5).name == "circle R = 2.5"
    assert Sinusoid(0.5, 2.0).name == "sinusoid y = 0.5 sin(2 x)"
    assert Sinusoid().name == "sinusoid y = sin x"
    assert repr(Path(y - x)) == "Path('-x + y')"
    assert repr(Line(1.0)) == "Line(slope=1.0, intercept=0.0)"


@pytest.mark.parametrize("call, error, message", [
    (lambda: Line("a"), TypeError, r"^slope must be a real number"),
    (lambda: Line(1.0, np.nan), ValueError, r"^intercept must be finite"),
    (lambda: Circle(-1.0), ValueError, r"^radius must be > 0"),
    (lambda: Circle(1.0, (np.nan, 0.0)), ValueError, r"^center\[0\] must be finite"),
    (lambda: Circle(1.0, (0.0, np.inf)), ValueError, r"^center\[1\] must be finite"),
    (lambda: Sinusoid().phi(ca.SX.sym("a"), ca.MX.sym("b")), TypeError,
     r"^x and y must both be SX or both MX \(CasADi cannot mix them\)$"),
    (lambda: Sinusoid().phi(ca.SX.sym("a", 3), ca.SX.sym("b", 2)), ValueError,
     r"^x and y must have the same shape, got \(3, 1\) and \(2, 1\)$"),
    (lambda: Sinusoid().phi(np.nan, ca.SX.sym("b")), ValueError, r"^x must be finite"),
    (lambda: Sinusoid().phi(ca.SX.sym("a"), np.nan), ValueError, r"^y must be finite"),
])
def test_refusals_name_the_parameter(call, error, message):
    with pytest.raises(error, match=message):
        call()


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_casadi_mixed_with_numbers_of_every_shape(kind):
    """A symbol with a number, a list or a DM on either side; a scalar symbol against a
    vector and a vector against a scalar: the result has the vector's shape and the values
    of the numeric evaluation."""
    path = Circle(1.5, center=(0.5, -0.25))
    xs, ys = np.array([0.3, -1.0, 2.0]), np.array([0.7, 0.1, -0.4])
    X, Y, s = kind.sym("X", 3), kind.sym("Y", 3), kind.sym("s")

    def value(expr, sym, val):
        return np.asarray(ca.Function("f", [sym], [expr])(val)).ravel()

    for numeric in (ys, list(ys), ca.DM(ys)):
        out = path.phi(X, numeric)
        assert isinstance(out, kind) and out.shape == (3, 1)
        np.testing.assert_allclose(value(out, X, xs), path.phi(xs, ys), rtol=1e-14)
    for numeric in (xs, ca.DM(xs)):
        out = path.phi(numeric, Y)
        assert isinstance(out, kind) and out.shape == (3, 1)
        np.testing.assert_allclose(value(out, Y, ys), path.phi(xs, ys), rtol=1e-14)
    out = path.phi(s, ys)                                  # scalar symbol, vector number
    assert out.shape == (3, 1)
    np.testing.assert_allclose(value(out, s, 0.3), path.phi(0.3, ys), rtol=1e-14)
    out = path.phi(X, 0.7)                                 # vector symbol, scalar number
    assert out.shape == (3, 1)
    np.testing.assert_allclose(value(out, X, xs), path.phi(xs, 0.7), rtol=1e-14)
    gx, gy = path.grad(s, ys)                              # derivatives broadcast alike
    assert gx.shape == gy.shape == (3, 1)
    (hxx, _), _ = Line(0.5).hessian(X, Y)                  # a constant of the symbols' kind
    assert isinstance(hxx, kind) and hxx.shape == (3, 1)


def _circle_points():
    """Points outside and inside the unit circle in every direction, and their distances."""
    angle = np.linspace(0.1, 6.2, 25)
    r = np.r_[np.full(13, 2.0), np.full(12, 0.4)]
    return r * np.cos(angle), r * np.sin(angle), np.abs(r - 1.0)


def test_distance_traced_polyline_alone_is_as_fine_as_the_grid():
    """newton_steps = 0: the distance to the traced zero set itself, accurate to about the
    square of the grid spacing (6 mm here, so to 2e-5 m), and no better than that."""
    px, py, true = _circle_points()
    d = distance_to_path(Circle(1.0), px, py, window=(-3, 3, -3, 3), resolution=1000,
                         newton_steps=0)
    assert np.max(np.abs(d - true)) < 2e-5
    assert np.max(np.abs(d - true)) > 1e-9               # the polish did not run
    coarse = distance_to_path(Circle(1.0), px, py, window=(-3, 3, -3, 3), resolution=10,
                              newton_steps=0)            # the smallest grid allowed
    assert np.max(np.abs(coarse - true)) < 0.2


def test_distance_newton_polish_converges_quadratically():
    """From the polyline of a 100-point grid (error ~1e-3), three Newton steps on the
    optimality conditions reach machine precision; two do not yet, and are then rejected."""
    px, py, true = _circle_points()
    d3 = distance_to_path(Circle(1.0), px, py, window=(-3, 3, -3, 3), resolution=100,
                          newton_steps=3)
    np.testing.assert_allclose(d3, true, rtol=0, atol=1e-14)
    sx, sy = np.array([0.3, -1.1, 2.0, 0.1]), np.array([1.5, -0.9, 0.2, 0.05])
    # a mixed second derivative, and a gradient of norm below 1 (a scaled, tilted ellipse)
    for path in (Sinusoid(0.7, 1.3), Path.from_expression("0.3*(x**2 + x*y + 2*y**2 - 1)")):
        fine = distance_to_path(path, sx, sy, window=(-5, 5, -5, 5))
        np.testing.assert_allclose(distance_to_path(path, sx, sy, window=(-5, 5, -5, 5),
                                                    resolution=200, newton_steps=4),
                                   fine, rtol=0, atol=1e-13, err_msg=path.name)


def test_distance_keeps_the_broadcast_shape_and_names_bad_input():
    d = distance_to_path(Circle(1.0), np.zeros((2, 1)), np.array([0.5, 2.0, 3.0]),
                         window=(-4, 4, -4, 4))
    assert d.shape == (2, 3)
    np.testing.assert_allclose(d, [[0.5, 1.0, 2.0]] * 2, atol=1e-12)
    for bad, message in [
        (dict(window=(0, 1, 0)), r"^window must be \(x_min, x_max, y_min, y_max\) of finite "
                                 r"numbers: "),
        (dict(window=(0, 1, 0, np.nan)), r"^window must be \(x_min, x_max, y_min, y_max\) of "
                                         r"finite numbers: window must be finite"),
        (dict(window=(0, 0, 0, 1)), r"^window must have x_min < x_max and y_min < y_max"),
        (dict(window=(0, 1, 1, 1)), r"^window must have x_min < x_max and y_min < y_max"),
        (dict(window=(-3, 3, -3, 3), resolution=9), r"^resolution must be an integer >= 10"),
        (dict(window=(-3, 3, -3, 3), resolution=12.0), r"^resolution must be an integer >= 10"),
        (dict(window=(-3, 3, -3, 3), resolution=True), r"^resolution must be an integer >= 10"),
    ]:
        with pytest.raises(ValueError, match=message):
            distance_to_path(Circle(1.0), 0.0, 0.0, **bad)
    assert distance_to_path(Circle(1.0), 2.0, 0.0, window=(-3, 3, -3, 3), resolution=10) \
        == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ValueError, match=r"^x must be finite"):
        distance_to_path(Circle(1.0), np.nan, 0.0, window=(-3, 3, -3, 3))
    with pytest.raises(ValueError, match=r"^y must be finite"):
        distance_to_path(Circle(1.0), 0.0, np.inf, window=(-3, 3, -3, 3))


# --- the parser's refusals, in full, and its limits at their boundaries ---------------------

ALLOWED = ("Allowed: numbers, the variables x and y, the constants pi and e, + - * / ** and "
           "parentheses, and the functions sin(), cos(), tan(), exp(), log(), sqrt(), sinh(), "
           "cosh(), tanh(), asin(), acos(), atan(), atan2().")


def _uses(what):
    return f"expression refused: it uses {what}, which is not allowed. {ALLOWED}"


NOT_FINITE = ("expression refused: a purely numeric part of it is not finite or larger than "
              "1e+300 in magnitude (such as 1/0, log(0) or exp(10**15): inf when evaluated)")
NOT_REAL = ("expression refused: a purely numeric part of it is not a real number (such as "
            "acos(2) or log(-1))")
BIG_EXPONENT = _uses("a numeric exponent larger than 100 in absolute value")
ONE_EXPRESSION = ("expression refused: it has several lines or statements; a potential is one "
                  "expression, e.g. y - sin(x)")


@pytest.mark.parametrize("text, message", [
    ("x" * 501, "expression refused: it is 501 characters long; at most 500 are allowed"),
    ("x # c", "expression refused: it contains '#', a comment; a potential is one expression, "
              "e.g. y - sin(x)"),
    ("x; y", ONE_EXPRESSION), ("x\ny", ONE_EXPRESSION), ("x\r+ y", ONE_EXPRESSION),
    ("  ", "expression refused: it is empty. Type a potential such as y - sin(x)"),
    ("x +", "expression refused: it does not parse (invalid syntax). Write it in Python "
            "syntax, e.g. y - 0.5*sin(1.5*x), with ** for powers"),
    ("__x + y", _uses("the name '__x' (double-underscore names are internals)")),
    ("x.y", _uses("attribute access (a dot, as in a.b)")),
    ("x + 1000000000000001", _uses("an integer literal larger than 1e+15")),
    ("True", _uses("the constant True")), ("None", _uses("the constant None")),
    ("...", _uses("the constant Ellipsis")), ("'s'", _uses("a string")),
    ("b's'", _uses("a string")), ("1j", _uses("a complex number (such as 1j)")),
    ("1e999", _uses("a non-finite number (such as 1e999)")),
    ("sin", _uses("the function name 'sin' without a call")),
    ("z", _uses("the name 'z' (a potential is a function of x and y only)")),
    ("not x", _uses("the operator 'not'")), ("~x", _uses("the operator '~'")),
    ("x // y", _uses("the operator //")), ("x % y", _uses("the operator %")),
    ("x @ y", _uses("the operator @")), ("x & y", _uses("the operator &")),
    ("x | y", _uses("the operator |")), ("x ^ y", _uses("the operator ^ (use ** for powers)")),
    ("x << y", _uses("the operator <<")), ("x >> y", _uses("the operator >>")),
    ("sin(x)(y)", _uses("a call of something other than a function name (such as sin(x))")),
    ("foo(x)", _uses("the function 'foo'")),
    ("sin(x, k=1)", _uses("keyword arguments")), ("sin(*x)", _uses("starred arguments")),
    ("atan2(x)", "expression refused: atan2() takes 2 arguments, got 1"),
    ("sin(x, y)", "expression refused: sin() takes 1 argument, got 2"),
    ("[x]", _uses("a list")), ("(x, y)", _uses("a tuple (a comma)")), ("{x}", _uses("a set")),
    ("{x: y}", _uses("a dictionary")), ("x[0]", _uses("indexing or slicing (brackets)")),
    ("x if y else 1", _uses("a conditional expression (if/else)")),
    ("x < y", _uses("a comparison")), ("x and y", _uses("and/or")),
    ("(z := 1)", _uses("an assignment expression (:=)")), ("lambda: 1", _uses("a lambda function")),
    ("[a for a in b]", _uses("a comprehension")), ("{a for a in b}", _uses("a comprehension")),
    ("{a: a for a in b}", _uses("a comprehension")),
    ("(a for a in b)", _uses("a generator expression")), ("f'{x}'", _uses("a string")),
    ("x**100.5", BIG_EXPONENT), ("x**-101", BIG_EXPONENT), ("x**(-(-101))", BIG_EXPONENT),
    ("x**(pi*32)", BIG_EXPONENT), ("x**(e*37)", BIG_EXPONENT), ("x**(E*37)", BIG_EXPONENT),
    ("x**(50+51)", BIG_EXPONENT), ("x**(150-49)", BIG_EXPONENT), ("x**(202/2)", BIG_EXPONENT),
    ("x**(1/0)", BIG_EXPONENT), ("x**(2**7)", BIG_EXPONENT), ("x**((-2)**7)", BIG_EXPONENT),
    ("x**exp(5)", BIG_EXPONENT), ("x**log(0)", BIG_EXPONENT), ("x**exp(1000)", BIG_EXPONENT),
    ("x**acos(2)", BIG_EXPONENT), ("x**(0**-1)", BIG_EXPONENT),
    ("x**(1e200**2)", _uses("a power of numbers whose value exceeds 1e300")),
    ("1e10**31 + x", _uses("a power of numbers whose value exceeds 1e300")),
    ("(-1e10)**31 + x", _uses("a power of numbers whose value exceeds 1e300")),
    ("1e-10**-31 + x", _uses("a power of numbers whose value exceeds 1e300")),   # 1e310
    ("0**-1 + x", NOT_FINITE), ("x + 1e301", NOT_FINITE), ("x - 1e301", NOT_FINITE),
    ("1e300*10 + x", NOT_FINITE), ("-1e300*10 + x", NOT_FINITE), ("x + +1e301", NOT_FINITE),
    ("y + 1e299 * 10 - 1e300 * 10", NOT_FINITE), ("1/0 + x", NOT_FINITE),
    ("log(0) + x", NOT_FINITE), ("x - exp(1000)", NOT_FINITE), ("1e300 + 1e300 + x", NOT_FINITE),
    ("2e300 - 1e299 + x", NOT_FINITE), ("x + 1e200 * 1e101", NOT_FINITE),
    ("x*(1e300 + 1e300)", NOT_FINITE),
    ("(1/0)*x + 2**2", NOT_FINITE),          # a good numeric part does not end the search
    ("1e4**75.1 + x", _uses("a power of numbers whose value exceeds 1e300")),   # 10**300.4
    ("1e10**+31 + x", _uses("a power of numbers whose value exceeds 1e300")),
    ("x**(20/0.1)", BIG_EXPONENT), ("x**(101*1**2)", BIG_EXPONENT),
    ("x**(101*0**0)", BIG_EXPONENT),          # 0**0 is 1
    ("acos(2) + x", NOT_REAL), ("x + log(-1)", NOT_REAL), ("asin(-2) + x", NOT_REAL),
    ("sqrt(-1) + x", NOT_REAL),
    ("-" * 23 + "x", "expression refused: it is nested more than 24 levels deep"),
    ("sin(cos(exp(tan(x))))", "expression refused: it nests functions more than 3 deep (as in "
                              "sin(cos(exp(tan(x)))) and deeper), which makes its second "
                              "derivatives too large"),
    ("+".join(["sin(x)"] * 11), "expression refused: it calls 11 functions; at most 10 are "
                                "allowed, so that its derivatives stay quick to compute"),
    ("+".join(["x"] * 31), "expression refused: it has 61 parts (numbers, names, operators, "
                           "calls); at most 60 are allowed, so that its derivatives stay quick "
                           "to compute"),
])
def test_parser_refusals_in_full(text, message):
    with pytest.raises(ValueError) as err:
        parse_expression(text)
    assert str(err.value) == message


NOT_SMOOTH = {
    "abs": "abs(.) has a kink at 0", "Abs": "Abs(.) has a kink at 0",
    "sign": "sign(.) jumps at 0", "sgn": "sign(.) jumps at 0",
    "floor": "floor(.) jumps at every integer", "ceil": "ceil(.) jumps at every integer",
    "ceiling": "ceiling(.) jumps at every integer", "round": "round(.) jumps",
    "min": "min(.) has a kink where its arguments are equal",
    "max": "max(.) has a kink where its arguments are equal",
    "Min": "Min(.) has a kink where its arguments are equal",
    "Max": "Max(.) has a kink where its arguments are equal",
    "Heaviside": "Heaviside(.) jumps at 0", "heaviside": "Heaviside(.) jumps at 0",
    "mod": "mod(.) jumps",
}


@pytest.mark.parametrize("name", sorted(NOT_SMOOTH))
def test_non_smooth_functions_refused_saying_why(name):
    with pytest.raises(ValueError) as err:
        parse_expression(f"y - {name}(x)")
    assert str(err.value) == (
        f"expression refused: {NOT_SMOOTH[name]}, so the potential would not be twice "
        "continuously differentiable (the paper's (6) asks for a C^2 potential: the guidance "
        "field (9) needs its gradient everywhere). Use a smooth function instead, e.g. "
        f"sqrt(x**2 + 0.01) for a rounded |x|. {ALLOWED}")


def test_parser_limits_are_inclusive():
    """Each limit admits its boundary value: 500 characters, 10**15, |exponent| 100, numbers up
    to 1e300, 60 parts, 10 calls, functions 3 deep, 24 levels."""
    assert parse_expression("x +" + " " * 496 + "y") == x + y              # 500 characters
    assert parse_expression("x + 1000000000000000") == x + 10**15
    assert parse_expression("x**100") == x**100 and parse_expression("x**-100") == x**-100
    assert parse_expression("x**(pi*31)") == x ** (31 * sp.pi)
    assert parse_expression("x**(e*36)") == x ** (36 * sp.E)
    assert parse_expression("1e10**30 + x") == x + sp.Float(1e300)
    # the sign of the exponent counts: 0.1**-31 is 1e31, 1e10**-31 is 1e-310 (both allowed)
    assert parse_expression("0.1**(-31) + x") == x + sp.Float(0.1) ** -31
    assert parse_expression("1e10**-31 + x") == x + sp.Float(1e10) ** -31
    assert parse_expression("0**50 + x") == x and parse_expression("(-0.0)**99 + x") == x
    assert parse_expression("0**0 + x") == x + 1
    # the numeric exponents are evaluated as written: 150 - 100, 1/2, 5/1, 0**2 = 0**0.5 = 0,
    # 60 * 0**0 = 60
    assert parse_expression("x**(150-100)") == x**50
    assert parse_expression("x**(1/2)") == sp.sqrt(x)
    assert parse_expression("x**(5/1)") == x**5
    assert parse_expression("x**(101*0**2)") == 1 and parse_expression("x**(0**0.5)") == 1
    assert parse_expression("x**(60*0**0)") == x**60
    assert parse_expression("1e300*1.0 + x") == x + sp.Float(1e300)
    assert parse_expression("x - 1e300") == x - sp.Float(1e300)
    sixty = "(-x+x+x+x+x)+" + "+".join(["(x+x+x+x+x)"] * 5)                # 60 parts
    assert parse_expression(sixty) == 28 * x
    with pytest.raises(ValueError, match="it has 61 parts"):
        parse_expression("-" + sixty)
    assert parse_expression("+".join(["sin(x)"] * 10)) == 10 * sp.sin(x)
    assert parse_expression("sin(cos(exp(x)))") == sp.sin(sp.cos(sp.exp(x)))
    assert parse_expression("-" * 22 + "x") == x                         # 24 levels with x
    assert parse_expression("(" * 150 + "x" + ")" * 150) == x            # parentheses: no level


def test_parser_builds_the_expression_node_by_node():
    """Integers stay exact, floats are floats, every operator and name means what it says."""
    assert parse_expression("x/2 + 3*y - 1.5") == x / 2 + 3 * y - sp.Float(1.5)
    assert parse_expression("x/2").args == (sp.Rational(1, 2), x)
    assert parse_expression("x - y") == x - y and parse_expression("x*y") == x * y
    assert parse_expression("x**y") == x**y and parse_expression("x/y") == x / y
    assert parse_expression("+x - (-y)") == x + y
    assert parse_expression("pi*x + e*y + E") == sp.pi * x + sp.E * y + sp.E
    for name, (arity, twin) in expressions.ALLOWED_FUNCTIONS.items():
        args = "x" if arity == 1 else "y, x"
        want = twin(x) if arity == 1 else twin(y, x)
        assert parse_expression(f"{name}({args})") == want, name
    assert parse_expression("sin(1e300*10) + x") == x + sp.sin(sp.Float(1e301))


def test_non_string_refused_in_full():
    with pytest.raises(TypeError) as err:
        parse_expression(3)
    assert str(err.value) == "text must be a string, got int"


def test_parser_refuses_outside_the_real_domain_without_warnings():
    """acos(2), asin(-2), log(0): refused in words, and numpy's own RuntimeWarnings silenced."""
    import warnings

    for text, message in (("acos(2) + x", NOT_REAL), ("asin(-2) + x", NOT_REAL),
                          ("log(0) + x", NOT_FINITE), ("sqrt(-1) + x", NOT_REAL)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(ValueError) as err:
                parse_expression(text)
        assert str(err.value) == message, text


# --- more from mutation testing -------------------------------------------------------------


@pytest.mark.parametrize("window, point", [
    ((-1, 1, -2, 2), (-0.5, 0.0)), ((-1, 1, -2, 2), (0.5, 0.0)),     # foot on x_min, x_max
    ((-2, 2, -1, 1), (0.0, -0.5)), ((-2, 2, -1, 1), (0.0, 0.5)),     # foot on y_min, y_max
])
def test_distance_foot_point_on_the_window_edge_counts_as_inside(window, point):
    """The window is closed: a foot point exactly on its edge is inside, so the Newton-polished
    distance is kept (the traced polyline alone is off by about 1e-5 here)."""
    d = distance_to_path(Circle(1.0), *point, window=window)
    assert d == pytest.approx(0.5, abs=1e-13)
    assert abs(distance_to_path(Circle(1.0), *point, window=window, newton_steps=0) - 0.5) > 1e-7


def test_distance_window_test_uses_each_coordinate():
    """A foot point (2, -1) inside x in [0.5, 3.5], y in [-3, 3]: its y below x_min is no
    reason to drop it."""
    d = distance_to_path(Circle(1.0, center=(2.0, 0.0)), 2.0, -0.5, window=(0.5, 3.5, -3, 3))
    assert d == pytest.approx(0.5, abs=1e-13)


def test_distance_of_many_points_at_once():
    """More points than one chunk of the point-to-segment search: every one is answered."""
    a = np.linspace(0.0, 2 * np.pi, 7000, endpoint=False)
    d = distance_to_path(Circle(1.0), 1.5 * np.cos(a), 1.5 * np.sin(a), window=(-2, 2, -2, 2))
    assert d.shape == (7000,)
    np.testing.assert_allclose(d, 0.5, rtol=0, atol=1e-12)


def test_path_names_and_refusals_in_full():
    assert Sinusoid().name == "sinusoid y = sin x"
    assert Sinusoid(amplitude=1.0, frequency=2.0).name == "sinusoid y = 1 sin(2 x)"
    assert Sinusoid(amplitude=2.0, frequency=1.0).name == "sinusoid y = 2 sin(1 x)"
    assert Path.from_expression("y - x", name="mine").name == "mine"
    for call, error, message in [
        (lambda: Sinusoid(amplitude=np.nan), ValueError, "amplitude must be finite, got nan"),
        (lambda: Sinusoid(frequency=0.0), ValueError, "frequency must be > 0, got 0.0"),
        (lambda: Path("y - x"), TypeError,
         "expr must be a sympy expression; to build a path from text use "
         "Path.from_expression(text), which parses it safely"),
        (lambda: Path.from_expression("y + acos(x**2 + 2)"), ValueError,
         "expression refused: y + acos(x**2 + 2) is not a finite real number anywhere on the "
         "sample x, y in [-10, 10] (e.g. acos of a number larger than 1, or an exp that "
         "overflows), so it defines no path"),
        (lambda: Line(0.0).phi(-2e9, 0.0), ValueError,
         "x must be at most 1e+09 in magnitude, got -2e+09"),
    ]:
        with pytest.raises(error) as err:
            call()
        assert str(err.value) == message
    assert Line(0.0).phi(1e9, -1e9) == -1e9 and Line(1.0).phi(-1e9, 0.0) == 1e9   # inclusive


def test_path_refuses_symbolic_infinities_and_other_symbols_in_full():
    """A sympy potential built by hand (not parsed) is checked too: every kind of infinity, nan
    and I is refused in words, and extra symbols are named, sorted."""
    z, a = sp.symbols("z a")
    with pytest.raises(ValueError) as err:
        Path(x + y + z + a)
    assert str(err.value) == ("expr must be an expression in x and y only (the real symbols "
                              "snaketutor.paths.x, snaketutor.paths.y); it also uses a, z")
    for expr in (y + sp.zoo * x, y + sp.oo * x, y - sp.oo * x, y + sp.nan * x, y + sp.I * x,
                 y + sp.zoo, x + sp.oo, x - sp.oo):
        with pytest.raises(ValueError) as err:
            Path(expr)
        assert str(err.value) == ("expression refused: it is not finite and real (division by "
                                  "zero, log(0) or a complex number)"), expr


@pytest.mark.parametrize("call, error, message", [
    (lambda: Path(sp.Abs(x) - y), ValueError,
     "expression refused: Abs(x) is not differentiable everywhere, and the potential must be "
     "C^2 ((6) in the paper). (sympy writes sqrt(x**2) as Abs(x) for a real x.)"),
    (lambda: Path(sp.Integer(3)), ValueError,
     "expression refused: 3 does not depend on x or y, so its zero set is empty or the whole "
     "plane: it defines no path"),
    (lambda: check_path("circle"), TypeError,
     "path must be a snaketutor.paths.Path (Line, Sinusoid, Circle or "
     "Path.from_expression('y - sin(x)')), got str"),
    (lambda: Line(0.0).phi(1j, 0.0), TypeError, "x must be real numbers, got complex values"),
    (lambda: Line(0.0).phi(0.0, np.array([1j])), TypeError,
     "y must be real numbers, got complex values"),
    (lambda: Line(0.0).phi("a", 0.0), TypeError,
     "x must be a real number, a numpy array or a CasADi SX/MX expression, got str"),
    (lambda: Line(0.0).phi(0.0, [[1.0], [1.0, 2.0]]), TypeError,
     "y must be a real number, a numpy array or a CasADi SX/MX expression, got list"),
])
def test_potential_and_point_refusals_in_full(call, error, message):
    with pytest.raises(error) as err:
        call()
    assert str(err.value) == message


def test_integer_points_are_evaluated_as_floats():
    assert Line(0.5, intercept=1).phi(2, 3) == 1.0
    value = Circle(1.0).phi(np.array([2, 0]), np.array([0, 3]))
    assert value.dtype == float and list(value) == [3.0, 8.0]
