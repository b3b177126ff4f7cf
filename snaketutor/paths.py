"""Paths as the zero level set of a potential function, (6)-(8) in the paper.

A path is ``P = {xi in R^2 | Phi(x, y) = 0}`` for a twice continuously differentiable
potential ``Phi`` ((6) in the paper). The path-following error of a point is the potential
itself, ``e = Phi(xi)`` ((8a)), and the guidance field (9) is built from ``Phi`` and its
gradient ``grad Phi = (dPhi/dx, dPhi/dy)`` ((7)).

Every path keeps its potential as a sympy expression in the real symbols
:data:`~snaketutor.expressions.x` and :data:`~snaketutor.expressions.y` (so it can be displayed
and differentiated exactly) and evaluates ``Phi``, its gradient and its Hessian for numpy arrays
(broadcast, as numpy does) and for CasADi ``SX``/``MX`` symbols (returning CasADi expressions)
through the same methods: the simulator, the plots and the MPC share one implementation.

Ready-made paths: :class:`Line`, :class:`Sinusoid` (the paper's path is ``Sinusoid()``,
``Phi = y - sin x``) and :class:`Circle`. Any other potential comes from a typed expression
through :meth:`Path.from_expression`, which parses the text with
:func:`snaketutor.expressions.parse_expression` -- against an allow-list of numbers, ``x``,
``y``, arithmetic and smooth functions -- and never hands it to ``eval``, ``sympify`` or
``parse_expr``: typed text may come from a widget on a shared course server. ``x``, ``y`` and
``ALLOWED_FUNCTIONS`` are those of :mod:`snaketutor.expressions`, exported here as well. The
named paths of the command line and the book's menus (``"sinusoid"``, ``"circle:3"``) are
:mod:`snaketutor.path_registry`'s.

References
----------
(6), (7), (8) in the paper; Yao and Cao (2020) for the vector-field framework.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import signal
import threading
import warnings

import casadi as ca
import numpy as np
import sympy as sp

from ._validation import (
    MAX_MAGNITUDE,
    SYMBOLIC_TYPES,
    as_finite_array,
    check_broadcast,
    check_int,
    check_real,
    check_resolution,
)
from .expressions import ALLOWED_FUNCTIONS, parse_expression, x, y

__all__ = [
    "x",
    "y",
    "Path",
    "check_path",
    "Line",
    "Sinusoid",
    "Circle",
    "ALLOWED_FUNCTIONS",
    "distance_to_path",
]

# sympy atoms that make a potential non-smooth (sympy may create some itself: sqrt(x**2) is
# Abs(x) for a real x).
_NOT_SMOOTH_SYMPY = (sp.Abs, sp.sign, sp.floor, sp.ceiling, sp.Heaviside, sp.Max, sp.Min,
                     sp.Piecewise, sp.DiracDelta, sp.re, sp.im, sp.arg, sp.Mod)


# --------------------------------------------------------------------------------------------
# Evaluation: numpy and CasADi from one sympy expression
# --------------------------------------------------------------------------------------------

# What sympy's LambdaPrinter writes, mapped to CasADi's elementwise functions.
_CASADI_NAMESPACE = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "exp": ca.exp, "log": ca.log,
    "sqrt": ca.sqrt, "sinh": ca.sinh, "cosh": ca.cosh, "tanh": ca.tanh, "asin": ca.asin,
    "acos": ca.acos, "atan": ca.atan, "atan2": ca.atan2, "pi": math.pi, "e": math.e,
    "E": math.e,
}


def _compile(expr: sp.Expr):
    """(numpy function, CasADi function, is_constant) of one expression in x and y."""
    f_np = sp.lambdify((x, y), expr, modules="numpy")
    f_ca = sp.lambdify((x, y), expr, modules=[_CASADI_NAMESPACE])
    return f_np, f_ca, not expr.free_symbols


def _check_point_scalar(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if abs(value) > MAX_MAGNITUDE:
        raise ValueError(f"{name} must be at most {MAX_MAGNITUDE:g} in magnitude, got {value:g}")


def _as_numeric(name: str, value):
    """A float (fast path) or a finite float array; raises naming ``name``."""
    if type(value) is float or type(value) is int:
        value = float(value)
        _check_point_scalar(name, value)
        return value
    if isinstance(value, ca.DM):
        value = np.asarray(value, dtype=float)
        if value.shape[1:] == (1,):
            value = value[:, 0]
    if isinstance(value, (bool, str, bytes)):
        raise TypeError(
            f"{name} must be a real number, a numpy array or a CasADi SX/MX expression, "
            f"got {type(value).__name__}"
        )
    try:
        return as_finite_array(name, value)
    except TypeError as exc:
        if "complex" in str(exc):
            raise
        raise TypeError(
            f"{name} must be a real number, a numpy array or a CasADi SX/MX expression, "
            f"got {type(value).__name__}"
        ) from None


def _symbolic_pair(xv, yv):
    """Make both coordinates CasADi of one kind; return (x, y, shape of the result)."""
    if not isinstance(xv, SYMBOLIC_TYPES):
        xv = ca.DM(_as_numeric("x", xv)) if not isinstance(xv, ca.DM) else xv
    if not isinstance(yv, SYMBOLIC_TYPES):
        yv = ca.DM(_as_numeric("y", yv)) if not isinstance(yv, ca.DM) else yv
    if isinstance(xv, SYMBOLIC_TYPES) and isinstance(yv, SYMBOLIC_TYPES) and \
            type(xv) is not type(yv):
        raise TypeError("x and y must both be SX or both MX (CasADi cannot mix them)")
    if xv.numel() == 1:
        shape = yv.shape
    elif yv.numel() == 1 or xv.shape == yv.shape:
        shape = xv.shape
    else:
        raise ValueError(f"x and y must have the same shape, got {xv.shape} and {yv.shape}")
    return xv, yv, shape


def _sym_broadcast(value, like, shape):
    """``value`` as a CasADi expression of ``shape`` and of the kind of ``like``."""
    kind = type(like) if isinstance(like, SYMBOLIC_TYPES) else ca.SX
    if isinstance(value, SYMBOLIC_TYPES) and value.shape == shape:
        return value
    return kind.ones(*shape) * value


class Path:
    """A path: the zero level set of a C^2 potential ``Phi(x, y)``, (6) in the paper.

    Parameters
    ----------
    expr : sympy.Expr
        The potential in the real symbols :data:`snaketutor.paths.x <snaketutor.expressions.x>`
        and :data:`snaketutor.paths.y <snaketutor.expressions.y>`. It must depend on ``x`` or
        ``y`` and be smooth (no ``Abs``, ``sign``, ``floor``, ``Max``, ``Min``, ``Piecewise``...).
        To build a path from text, use :meth:`from_expression`, which parses safely; this
        constructor takes only sympy expressions.
    name : str, optional
        A short name for titles and legends.

    Attributes
    ----------
    expr : sympy.Expr
        ``Phi(x, y)``.
    grad_expr : tuple of sympy.Expr
        ``(dPhi/dx, dPhi/dy)``, (7) in the paper.
    hessian_expr : tuple of tuples of sympy.Expr
        ``((Phi_xx, Phi_xy), (Phi_xy, Phi_yy))``.
    name : str

    Notes
    -----
    ``phi``, ``grad`` and ``hessian`` take floats, numpy arrays (broadcast against each other;
    the results have the broadcast shape even where a derivative is constant) and CasADi
    ``SX``/``MX`` expressions (the results are CasADi expressions of the same kind and shape).
    Non-finite numeric input is refused with a ``ValueError`` naming ``x`` or ``y``.

    References
    ----------
    (6), (7) and (8a) in the paper.

    Examples
    --------
    >>> from snaketutor.paths import Path, x, y
    >>> import sympy as sp
    >>> path = Path(y - sp.sin(x), name="sinusoid")
    >>> float(path.phi(0.0, 1.0)), [float(g) for g in path.grad(0.0, 1.0)]
    (1.0, [-1.0, 1.0])
    """

    def __init__(self, expr, name: str | None = None):
        if isinstance(expr, str):
            raise TypeError(
                "expr must be a sympy expression; to build a path from text use "
                "Path.from_expression(text), which parses it safely"
            )
        if not isinstance(expr, sp.Expr):
            raise TypeError(f"expr must be a sympy expression in x and y, "
                            f"got {type(expr).__name__}")
        _check_potential(expr)
        self.expr = expr
        if name is not None and not isinstance(name, str):
            raise TypeError(f"name must be None or text, got {type(name).__name__}")
        self.name = name if name is not None else f"Φ = {sp.sstr(expr)}"
        try:
            gx, gy = sp.diff(expr, x), sp.diff(expr, y)
            hxx, hxy, hyy = sp.diff(gx, x), sp.diff(gx, y), sp.diff(gy, y)
            ops = sum(sp.count_ops(e) for e in (expr, gx, gy, hxx, hxy, hyy))
            if ops > MAX_DERIVATIVE_OPS:
                raise ValueError(f"expression refused: its derivatives up to the second have "
                                 f"{ops} operations; at most {MAX_DERIVATIVE_OPS} are allowed, "
                                 "so that the guidance field and the MPC stay quick to build")
            self._f = [_compile(e) for e in (expr, gx, gy, hxx, hxy, hyy)]
        except (RecursionError, OverflowError, MemoryError, ZeroDivisionError) as exc:
            raise ValueError(f"expression refused: its derivatives could not be built "
                             f"({type(exc).__name__}); write a simpler potential") from None
        self.grad_expr = (gx, gy)
        self.hessian_expr = ((hxx, hxy), (hxy, hyy))
        _check_finite_somewhere(self)

    # -- construction from text ---------------------------------------------------------
    @classmethod
    def from_expression(cls, text: str, name: str | None = None) -> Path:
        """A path from a typed potential, parsed safely (never evaluated).

        The text is parsed with :func:`ast.parse` (which only parses) and its syntax tree is
        checked against an allow-list: int and float literals (no complex, none huge), the names
        ``x``, ``y``, ``pi``, ``e``, unary ``+``/``-``, binary ``+ - * / **`` (a numeric exponent
        at most 100 in absolute value), and calls by bare name of the smooth functions in
        :data:`~snaketutor.expressions.ALLOWED_FUNCTIONS` with the right number of positional
        arguments. Anything else (attributes, subscripts, lambdas, comprehensions, strings,
        keywords, other names...) is refused. The sympy expression is then built node by node
        from the checked tree, so neither ``eval`` nor ``sympify`` ever sees the text.

        Parameters
        ----------
        text : str
            The potential, e.g. ``"y - 0.5*sin(1.5*x)"``; at most 500 characters.
        name : str, optional
            Defaults to ``"Φ = <text>"``.

        Raises
        ------
        ValueError
            Saying in words what is not allowed (and what is), when the text does not parse,
            uses anything outside the allow-list, uses a non-smooth function (``abs``,
            ``sign``, ``floor``, ``min``/``max``...), does not depend on ``x`` or ``y``, or is
            not finite (``1/0``).
        TypeError
            If ``text`` is not a string.

        Examples
        --------
        >>> p = Path.from_expression("y - 0.5*sin(1.5*x)")
        >>> p.expr
        y - 0.5*sin(1.5*x)
        >>> Path.from_expression("__import__('os')")
        Traceback (most recent call last):
        ...
        ValueError: expression refused: it uses the name '__import__' (double-underscore names are
        internals), which is not allowed. ...
        """
        with _time_limit(MAX_BUILD_SECONDS, "building its derivatives"):
            expr = parse_expression(text)
            return cls(expr, name=name if name is not None else f"Φ = {text.strip()}")

    # -- evaluation -----------------------------------------------------------------------
    def _eval(self, which, xv, yv):
        """Evaluate the compiled functions ``which`` (indices) at (x, y)."""
        if isinstance(xv, SYMBOLIC_TYPES) or isinstance(yv, SYMBOLIC_TYPES):
            xs, ys, shape = _symbolic_pair(xv, yv)
            like = xs if isinstance(xs, SYMBOLIC_TYPES) else ys
            out = []
            for i in which:
                _, f_ca, _ = self._f[i]
                out.append(_sym_broadcast(f_ca(xs, ys), like, shape))
            return out
        xa, ya = _as_numeric("x", xv), _as_numeric("y", yv)
        scalar = type(xa) is float and type(ya) is float
        if not scalar:
            check_broadcast(("x", "y"), xa, ya)
        out = []
        for i in which:
            f_np, _, _ = self._f[i]
            value = f_np(xa, ya)
            if not scalar:
                shape = np.broadcast_shapes(np.shape(xa), np.shape(ya))
                if np.shape(value) != shape:
                    value = np.broadcast_to(value, shape).astype(float)
            else:
                value = float(value)
            out.append(value)
        return out

    def phi(self, x, y):
        """The potential ``Phi(x, y)``, i.e. the path-following error ``e`` of (8a).

        Parameters
        ----------
        x, y : float, array_like or CasADi SX/MX
            Coordinates [m]; numpy inputs broadcast against each other.

        Returns
        -------
        float, ndarray (broadcast shape) or CasADi expression

        References
        ----------
        (6) and (8a) in the paper.
        """
        return self._eval((0,), x, y)[0]

    def grad(self, x, y):
        """The gradient ``(dPhi/dx, dPhi/dy)`` at (x, y), (7) in the paper.

        Returns
        -------
        tuple of two floats, ndarrays (broadcast shape) or CasADi expressions
            Constant derivatives are broadcast to the input's shape.

        References
        ----------
        (7) in the paper.
        """
        gx, gy = self._eval((1, 2), x, y)
        return gx, gy

    def phi_and_grad(self, x, y):
        """``(Phi, dPhi/dx, dPhi/dy)`` in one call (one input check), for inner loops."""
        phi, gx, gy = self._eval((0, 1, 2), x, y)
        return phi, gx, gy

    def hessian(self, x, y):
        """The Hessian ``((Phi_xx, Phi_xy), (Phi_xy, Phi_yy))`` at (x, y).

        Not an equation of the paper; used to project points onto the path
        (:func:`distance_to_path`) and to check the gradient.
        """
        hxx, hxy, hyy = self._eval((3, 4, 5), x, y)
        return (hxx, hxy), (hxy, hyy)

    # -- display ----------------------------------------------------------------------------
    def latex(self) -> str:
        r"""LaTeX of ``\Phi(x, y) = ...``."""
        return r"\Phi(x, y) = " + sp.latex(self.expr)

    def _repr_latex_(self) -> str:
        return f"${self.latex()}$"

    def __repr__(self) -> str:
        return f"{type(self).__name__}({sp.sstr(self.expr)!r})" if type(self) is Path else \
            f"{type(self).__name__}({self._params()})"

    def _params(self) -> str:  # pragma: no cover - overridden
        return ""



def check_path(path) -> Path:
    """Return ``path`` if it is a :class:`Path`; otherwise raise a ``TypeError`` that says what
    is accepted. The one check every public function taking a path uses."""
    if isinstance(path, type) and issubclass(path, Path):
        raise TypeError(f"path must be a snaketutor.paths.Path, got the class {path.__name__} "
                        f"itself: pass an instance, e.g. {path.__name__}()")
    if not isinstance(path, Path):
        raise TypeError(
            "path must be a snaketutor.paths.Path (Line, Sinusoid, Circle or "
            f"Path.from_expression('y - sin(x)')), got {type(path).__name__}"
        )
    return path

def _check_potential(expr: sp.Expr) -> None:
    extra = expr.free_symbols - {x, y}
    if extra:
        names = ", ".join(sorted(str(s) for s in extra))
        raise ValueError(
            f"expr must be an expression in x and y only (the real symbols "
            f"snaketutor.paths.x, snaketutor.paths.y); it also uses {names}"
        )
    if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan) or expr.has(sp.I):
        raise ValueError("expression refused: it is not finite and real (division by zero, "
                         "log(0) or a complex number)")
    bad = [a for a in expr.atoms(sp.Function) if isinstance(a, _NOT_SMOOTH_SYMPY)]
    if bad or expr.has(sp.Piecewise):
        raise ValueError(
            f"expression refused: {sp.sstr(bad[0]) if bad else 'a Piecewise'} is not "
            "differentiable everywhere, and the potential must be C^2 ((6) in the paper). "
            "(sympy writes sqrt(x**2) as Abs(x) for a real x.)"
        )
    if not expr.free_symbols:
        raise ValueError(
            f"expression refused: {sp.sstr(expr)} does not depend on x or y, so its zero "
            "set is empty or the whole plane: it defines no path"
        )


MAX_DERIVATIVE_OPS = 800
"""Operations in a potential and its first and second derivatives together, at most."""

MAX_BUILD_SECONDS = 5.0
"""[s] a typed potential that takes longer than this to parse and differentiate is refused (a
bound behind the structural limits of :mod:`snaketutor.expressions`, which keep every allowed
text well below it)."""

#: The sample of the plane on which a potential must be finite and real somewhere.
_SAMPLE = np.meshgrid(np.linspace(-10.0, 10.0, 21), np.linspace(-10.0, 10.0, 21))


def _check_finite_somewhere(path: Path) -> None:
    """Refuse a potential that is not a finite real number anywhere on a sample of the plane
    (``y + acos(2)`` is nan everywhere, ``y - exp(10**15)`` is -inf)."""
    f_np = path._f[0][0]
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            values = np.asarray(f_np(*_SAMPLE))
        except (ValueError, TypeError, ArithmeticError):
            values = np.array([np.nan])
    if values.dtype.kind == "c" or not np.any(np.isfinite(values.real)):
        raise ValueError(
            f"expression refused: {sp.sstr(path.expr)} is not a finite real number anywhere on "
            "the sample x, y in [-10, 10] (e.g. acos of a number larger than 1, or an exp that "
            "overflows), so it defines no path")


class _TimeUp(Exception):
    pass


@contextlib.contextmanager
def _time_limit(seconds: float, doing: str):
    """Raise a ValueError when the block runs longer than ``seconds`` (in the main thread of a
    platform with ``signal.setitimer``; elsewhere the block runs unbounded)."""
    usable = (hasattr(signal, "setitimer") and
              threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return

    def alarm(signum, frame):
        raise _TimeUp

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except _TimeUp:
        raise ValueError(f"expression refused: {doing} took longer than {seconds:g} s; write a "
                         "simpler potential") from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _number(value: float) -> sp.Expr:
    """A parameter as a sympy number: an Integer when it is integral (clean display)."""
    return sp.Integer(int(value)) if float(value).is_integer() and abs(value) < 1e15 \
        else sp.Float(value)


class Line(Path):
    """The straight line ``y = a x + b``: ``Phi = y - a x - b``.

    Parameters
    ----------
    slope : float
        ``a`` [-]. (A vertical line ``x = c`` is ``Path.from_expression("x - c")``.)
    intercept : float, default 0.0
        ``b`` [m].

    Notes
    -----
    ``||grad Phi|| = sqrt(1 + a^2)`` everywhere, so ``Phi / sqrt(1 + a^2)`` is the signed
    distance to the line.

    References
    ----------
    Text below (6) in the paper (``Phi = y - a x``).

    Examples
    --------
    >>> line = Line(0.5, intercept=1.0)
    >>> float(line.phi(2.0, 2.0))
    0.0
    >>> line.grad([0.0, 1.0], 0.0)
    (array([-0.5, -0.5]), array([1., 1.]))
    """

    def __init__(self, slope: float, intercept: float = 0.0):
        self.slope = check_real("slope", slope)
        self.intercept = check_real("intercept", intercept)
        a, b = _number(self.slope), _number(self.intercept)
        super().__init__(y - a * x - b, name=f"line y = {self.slope:g} x + {self.intercept:g}")

    def _params(self) -> str:
        return f"slope={self.slope!r}, intercept={self.intercept!r}"


class Sinusoid(Path):
    """The sinusoid ``y = A sin(w x)``: ``Phi = y - A sin(w x)``; the paper's path is ``A = w = 1``.

    Parameters
    ----------
    amplitude : float, default 1.0
        ``A`` [m].
    frequency : float, default 1.0
        ``w`` [rad/m], ``> 0``.

    Notes
    -----
    ``dPhi/dy = 1``, so ``||grad Phi|| >= 1`` everywhere; on the path it varies between 1
    (crests) and ``sqrt(1 + A^2 w^2)`` (zero crossings).

    References
    ----------
    Text below (6) and Section 4 in the paper (``Phi = y - sin x``).

    Examples
    --------
    >>> path = Sinusoid()
    >>> path.expr
    y - sin(x)
    >>> [float(g) for g in path.grad(0.0, 0.0)]
    [-1.0, 1.0]
    """

    def __init__(self, amplitude: float = 1.0, frequency: float = 1.0):
        self.amplitude = check_real("amplitude", amplitude)
        self.frequency = check_real("frequency", frequency, positive=True)
        A, w = _number(self.amplitude), _number(self.frequency)
        super().__init__(y - A * sp.sin(w * x), name=(
            "sinusoid y = sin x" if self.amplitude == 1.0 and self.frequency == 1.0
            else f"sinusoid y = {self.amplitude:g} sin({self.frequency:g} x)"))

    def _params(self) -> str:
        return f"amplitude={self.amplitude!r}, frequency={self.frequency!r}"


class Circle(Path):
    """The circle of radius ``R`` about ``c``: ``Phi = (x - c_x)^2 + (y - c_y)^2 - R^2``.

    Parameters
    ----------
    radius : float
        ``R`` [m], ``> 0``.
    center : pair of floats, default (0.0, 0.0)
        ``(c_x, c_y)`` [m].

    Notes
    -----
    ``grad Phi = 2 (x - c_x, y - c_y)`` vanishes at the centre, where the Lyapunov argument
    (10) gives no decrease; ``Phi`` grows quadratically with the distance from the centre.

    References
    ----------
    Text below (6) in the paper (``Phi = x^2 + y^2 - R^2``).

    Examples
    --------
    >>> c = Circle(2.0)
    >>> float(c.phi(2.0, 0.0)), float(c.phi(0.0, 0.0))
    (0.0, -4.0)
    """

    def __init__(self, radius: float, center=(0.0, 0.0)):
        self.radius = check_real("radius", radius, positive=True)
        try:
            cx, cy = center
        except (TypeError, ValueError):
            raise ValueError(f"center must be a pair (c_x, c_y) of real numbers, "
                             f"got {center!r}") from None
        self.center = (check_real("center[0]", cx), check_real("center[1]", cy))
        cx_s, cy_s = (_number(c) for c in self.center)
        R = _number(self.radius)
        super().__init__((x - cx_s) ** 2 + (y - cy_s) ** 2 - R**2,
                         name=f"circle R = {self.radius:g}")

    def _params(self) -> str:
        return f"radius={self.radius!r}, center={self.center!r}"


# --------------------------------------------------------------------------------------------
# The exact distance, for comparison with the error e = Phi
# --------------------------------------------------------------------------------------------

def distance_to_path(path: Path, x, y, *, window, resolution: int = 400,
                     newton_steps: int = 30):
    """Euclidean distance from points to the part of the path inside ``window``, numerically.

    The paper uses the potential ``e = Phi`` ((8a)) instead of the distance to the path; this
    function computes the distance so the two can be compared. The zero level set is traced
    on a ``resolution x resolution`` grid over ``window`` (marching squares, contourpy), the
    nearest point of that polyline is found, and the foot point is then polished by Newton's
    method on the optimality conditions of ``min ||xi - p||^2 s.t. Phi(xi) = 0``
    (``xi - p + lambda grad Phi(xi) = 0``, ``Phi(xi) = 0``), to machine precision where it
    converges.

    Parameters
    ----------
    path : Path
    x, y : array_like
        Query points [m] (broadcast against each other).
    window : tuple (x_min, x_max, y_min, y_max)
        Where to look for the path [m]. Only path points inside it count: make it larger than
        the query region by at least the largest distance you expect.
    resolution : int, default 400
        Grid points per axis for tracing the zero set.
    newton_steps : int, default 30
        Newton iterations of the polish.

    Returns
    -------
    ndarray
        Unsigned distances [m], shape of the broadcast query points.

    Raises
    ------
    ValueError
        If the window is empty or contains no point of the path.

    Examples
    --------
    >>> d = distance_to_path(Circle(1.0), [2.0, 0.5], [0.0, 0.0], window=(-3, 3, -3, 3))
    >>> d.round(12)
    array([1. , 0.5])
    """
    import contourpy

    check_path(path)
    try:
        if isinstance(window, (str, bytes)) or not hasattr(window, "__len__") or \
                len(window) != 4:
            raise ValueError(f"got {str(window)[:60]!r}")
        x0, x1, y0, y1 = (check_real("window", v) for v in window)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"window must be (x_min, x_max, y_min, y_max) of finite numbers: "
                         f"{exc}") from None
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"window must have x_min < x_max and y_min < y_max, got {tuple(window)}")
    if (isinstance(resolution, bool) or not isinstance(resolution, numbers.Integral)
            or resolution < 10):
        raise ValueError(f"resolution must be an integer >= 10, got {resolution!r}")
    resolution = check_resolution("resolution", int(resolution), minimum=10)
    newton_steps = check_int("newton_steps", newton_steps, minimum=0, maximum=1000)
    px = _as_numeric("x", x)
    py = _as_numeric("y", y)
    px, py = np.broadcast_arrays(np.asarray(px, float), np.asarray(py, float))
    shape = px.shape
    P = np.stack([px.ravel(), py.ravel()], axis=-1)

    gx_, gy_ = np.linspace(x0, x1, resolution), np.linspace(y0, y1, resolution)
    GX, GY = np.meshgrid(gx_, gy_)
    lines = contourpy.contour_generator(GX, GY, path.phi(GX, GY)).lines(0.0)
    segments = [np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines if len(ln) > 1]
    if not segments:
        raise ValueError(f"the path has no point inside window {tuple(window)}")
    seg = np.concatenate(segments)                      # (S, 2, 2): start and end points
    a, b = seg[:, 0], seg[:, 1]
    ab = b - a
    ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)

    foot = np.empty_like(P)
    chunk = max(1, 2_000_000 // max(len(seg), 1))
    for start in range(0, len(P), chunk):               # nearest point on the polyline
        p = P[start:start + chunk, None, :]
        s = np.clip(np.einsum("psj,sj->ps", p - a, ab) / ab2, 0.0, 1.0)
        q = a + s[..., None] * ab
        d2 = np.einsum("psj,psj->ps", p - q, p - q)
        idx = np.argmin(d2, axis=1)
        foot[start:start + chunk] = q[np.arange(len(idx)), idx]
    d_poly = np.linalg.norm(P - foot, axis=1)

    # Newton on F(xi, lam) = (xi - p + lam grad Phi(xi), Phi(xi)) = 0.
    xi = foot.copy()
    phi0, gx0, gy0 = path.phi_and_grad(xi[:, 0], xi[:, 1])
    g2 = np.maximum(gx0**2 + gy0**2, 1e-300)
    lam = -((xi[:, 0] - P[:, 0]) * gx0 + (xi[:, 1] - P[:, 1]) * gy0) / g2
    ok = np.ones(len(P), bool)
    with np.errstate(all="ignore"):
        for _ in range(newton_steps):
            phi, gx, gy = path.phi_and_grad(xi[:, 0], xi[:, 1])
            (hxx, hxy), (_, hyy) = path.hessian(xi[:, 0], xi[:, 1])
            F = np.stack([xi[:, 0] - P[:, 0] + lam * gx, xi[:, 1] - P[:, 1] + lam * gy, phi], -1)
            J = np.zeros((len(P), 3, 3))
            J[:, 0, 0] = 1 + lam * hxx
            J[:, 0, 1] = J[:, 1, 0] = lam * hxy
            J[:, 1, 1] = 1 + lam * hyy
            J[:, 0, 2] = J[:, 2, 0] = gx
            J[:, 1, 2] = J[:, 2, 1] = gy
            det = np.linalg.det(J)
            good = np.isfinite(det) & (np.abs(det) > 1e-14)
            ok &= good
            step = np.zeros_like(F)
            if good.any():
                step[good] = np.linalg.solve(J[good], F[good][..., None])[..., 0]
            xi = xi - step[:, :2]
            lam = lam - step[:, 2]
            if np.all(np.abs(step[ok]) < 1e-15 * (1 + np.abs(xi[ok]).max())):
                break
        phi, gx, gy = path.phi_and_grad(xi[:, 0], xi[:, 1])
        d_newton = np.linalg.norm(P - xi, axis=1)
        # Accept the polish only where it converged onto the path (|Phi| / ||grad Phi|| is the
        # first-order distance to the zero set) and did not jump to a farther stationary point
        # (the polyline's distance is accurate to about the grid spacing squared).
        spacing = max((x1 - x0), (y1 - y0)) / (resolution - 1)
        on_path = np.abs(phi) <= 1e-9 * np.sqrt(gx**2 + gy**2) * (1 + np.abs(xi).max(axis=1))
        # ... and stayed inside the window: only path points inside it count.
        inside = (xi[:, 0] >= x0) & (xi[:, 0] <= x1) & (xi[:, 1] >= y0) & (xi[:, 1] <= y1)
        accept = (ok & np.isfinite(d_newton) & on_path & inside
                  & (d_newton <= d_poly + spacing))
    return np.where(accept, d_newton, d_poly).reshape(shape)
