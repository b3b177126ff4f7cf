"""Symbolic derivations (sympy) of the paper's kinematic results, and of the equations of
motion of the rigid links (:mod:`snaketutor.dynamics`).

The book derives, rather than restates, the equations it uses: this module holds those
derivations so a chapter can show each step and the tests can check them for many ``n``.
Each derivation returns sympy objects; the numeric twins live in :mod:`snaketutor.kinematics`
(and, for the guidance field, :mod:`snaketutor.guidance`), and the two are tested against each
other.

References
----------
(1), (4), (5) and (10) in the paper; Liljebaeck et al. (2013), ch. 2.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import sympy as sp

from ._validation import check_chain, check_links, renamed

__all__ = [
    "addition_matrix_sym",
    "difference_matrix_sym",
    "k_matrix_sym",
    "kinematic_symbols",
    "ForwardKinematicsDerivation",
    "derive_forward_kinematics",
    "VelocityDerivation",
    "derive_link_velocities",
    "LyapunovDerivation",
    "derive_lyapunov",
    "DynamicsDerivation",
    "derive_equations_of_motion",
]


@renamed(n="n_links")
def addition_matrix_sym(n_links: int) -> sp.Matrix:
    """Exact addition matrix ``A`` of (1), an ``(n-1) x n`` sympy Matrix."""
    n = check_chain("n_links", n_links, dims=2)
    return sp.Matrix(n - 1, n, lambda i, j: 1 if j in (i, i + 1) else 0)


@renamed(n="n_links")
def difference_matrix_sym(n_links: int) -> sp.Matrix:
    """Exact difference matrix ``D`` of (1), an ``(n-1) x n`` sympy Matrix."""
    n = check_chain("n_links", n_links, dims=2)
    return sp.Matrix(n - 1, n, lambda i, j: 1 if j == i else (-1 if j == i + 1 else 0))


@renamed(n="n_links")
def k_matrix_sym(n_links: int) -> sp.Matrix:
    """Exact ``K = A^T (D D^T)^{-1} D`` (below (4) in the paper), with rational entries.

    Examples
    --------
    >>> k_matrix_sym(3)
    Matrix([
    [2/3, -1/3, -1/3],
    [  1,    0,   -1],
    [1/3,  1/3, -2/3]])
    """
    A = addition_matrix_sym(n_links)
    D = difference_matrix_sym(n_links)
    return A.T * (D * D.T).inv() * D


@renamed(n="n_links")
def kinematic_symbols(n_links: int):
    """The symbols of an ``n``-link robot: ``(p_x, p_y, l, theta)`` with ``theta`` an n-vector.

    ``l`` is positive (half a link's length); the angles are real.
    """
    n = check_chain("n_links", n_links)
    px, py = sp.symbols("p_x p_y", real=True)
    l = sp.Symbol("l", positive=True)
    theta = sp.Matrix(sp.symbols(f"theta_1:{n + 1}", real=True))
    return px, py, l, theta


@dataclass(frozen=True)
class ForwardKinematicsDerivation:
    """The forward kinematics (4) derived from the joint constraints.

    Attributes
    ----------
    n_links : int
        n, the number of links (``n`` is its old name, kept for one release).
    symbols : tuple
        ``(p_x, p_y, l, theta)``.
    unknowns_x, unknowns_y : sympy.Matrix
        The link-centre unknowns ``X_1..X_n``, ``Y_1..Y_n``.
    equations_x, equations_y : list of sympy.Eq
        The ``n - 1`` joint constraints ``D X + l A cos(theta) = 0`` (consecutive links meet at
        their ends) and the centre-of-mass definition ``e^T X / n = p_x`` (likewise for y).
    X, Y : sympy.Matrix
        The solution of those equations.
    X_paper, Y_paper : sympy.Matrix
        The right-hand sides of (4): ``-l K^T cos(theta) + e p_x`` and
        ``-l K^T sin(theta) + e p_y``.
    """

    n_links: int
    symbols: tuple
    unknowns_x: sp.Matrix
    unknowns_y: sp.Matrix
    equations_x: list
    equations_y: list
    X: sp.Matrix
    Y: sp.Matrix
    X_paper: sp.Matrix
    Y_paper: sp.Matrix

    @property
    def n(self) -> int:
        """The old name of :attr:`n_links` (kept for one release)."""
        warnings.warn(f"{type(self).__name__}.n is now {type(self).__name__}.n_links (the "
                      f"old name is kept for one release)", DeprecationWarning, stacklevel=2)
        return self.n_links

    def residual(self) -> tuple[sp.Matrix, sp.Matrix]:
        """``(X - X_paper, Y - Y_paper)``, simplified; both zero when (4) is right."""
        return (sp.simplify(self.X - self.X_paper), sp.simplify(self.Y - self.Y_paper))

    def matches_paper(self) -> bool:
        """True when the derived link centres equal (4) identically."""
        rx, ry = self.residual()
        return rx.is_zero_matrix is True and ry.is_zero_matrix is True


@renamed(n="n_links")
def derive_forward_kinematics(n_links: int) -> ForwardKinematicsDerivation:
    """Solve the joint constraints and the centre-of-mass definition for the link centres.

    Link ``i`` has centre ``(X_i, Y_i)``, angle ``theta_i`` and half length ``l``; its head-side
    end ``X_i + l cos(theta_i)`` meets the tail-side end ``X_{i+1} - l cos(theta_{i+1})`` of the
    next link. That gives ``D X + l A cos(theta) = 0`` ((n-1) equations), and the centre of mass
    of n equal links is ``p_x = e^T X / n`` (one more). The n x n linear system has a unique
    solution, which this function computes with sympy and returns beside the paper's (4).

    Examples
    --------
    >>> d = derive_forward_kinematics(3)
    >>> d.matches_paper()
    True
    """
    n = check_links("n_links", n_links)
    px, py, l, theta = kinematic_symbols(n)
    A, D = addition_matrix_sym(n), difference_matrix_sym(n)
    K = k_matrix_sym(n)
    e = sp.ones(n, 1)
    cos_t = theta.applyfunc(sp.cos)
    sin_t = theta.applyfunc(sp.sin)

    Xs = sp.Matrix(sp.symbols(f"X_1:{n + 1}", real=True))
    Ys = sp.Matrix(sp.symbols(f"Y_1:{n + 1}", real=True))

    def equations(U, trig, p):
        joint = D * U + l * A * trig
        eqs = [sp.Eq(joint[i], 0) for i in range(n - 1)]
        eqs.append(sp.Eq((e.T * U)[0] / n, p))
        return eqs

    eq_x = equations(Xs, cos_t, px)
    eq_y = equations(Ys, sin_t, py)
    sol_x = sp.solve(eq_x, list(Xs), dict=True)
    sol_y = sp.solve(eq_y, list(Ys), dict=True)
    if len(sol_x) != 1 or len(sol_y) != 1:  # pragma: no cover - the system is always regular
        raise RuntimeError("the joint constraints do not have a unique solution")
    X = Xs.subs(sol_x[0]).applyfunc(sp.expand)
    Y = Ys.subs(sol_y[0]).applyfunc(sp.expand)
    X_paper = (-l * K.T * cos_t + e * px).applyfunc(sp.expand)
    Y_paper = (-l * K.T * sin_t + e * py).applyfunc(sp.expand)
    return ForwardKinematicsDerivation(
        n, (px, py, l, theta), Xs, Ys, eq_x, eq_y, X, Y, X_paper, Y_paper
    )


@dataclass(frozen=True)
class VelocityDerivation:
    """The link velocities (5) obtained by differentiating (4) in time.

    Attributes
    ----------
    n_links : int
        n, the number of links (``n`` is its old name, kept for one release).
    t : sympy.Symbol
        Time.
    q_of_t : sympy.Matrix
        ``(p_x(t), p_y(t), theta_1(t), ..., theta_n(t))`` as functions of ``t``.
    Xdot, Ydot : sympy.Matrix
        ``d/dt`` of (4).
    Xdot_paper, Ydot_paper : sympy.Matrix
        The right-hand sides of (5): ``l K^T S(theta) thetadot + e pdot_x`` and
        ``-l K^T C(theta) thetadot + e pdot_y``.
    """

    n_links: int
    t: sp.Symbol
    q_of_t: sp.Matrix
    Xdot: sp.Matrix
    Ydot: sp.Matrix
    Xdot_paper: sp.Matrix
    Ydot_paper: sp.Matrix

    @property
    def n(self) -> int:
        """The old name of :attr:`n_links` (kept for one release)."""
        warnings.warn(f"{type(self).__name__}.n is now {type(self).__name__}.n_links (the "
                      f"old name is kept for one release)", DeprecationWarning, stacklevel=2)
        return self.n_links

    def matches_paper(self) -> bool:
        """True when ``d/dt`` of (4) equals (5) identically."""
        rx = sp.simplify(self.Xdot - self.Xdot_paper)
        ry = sp.simplify(self.Ydot - self.Ydot_paper)
        return rx.is_zero_matrix is True and ry.is_zero_matrix is True


@renamed(n="n_links")
def derive_link_velocities(n_links: int) -> VelocityDerivation:
    """Differentiate (4) with respect to time and return it beside (5).

    Examples
    --------
    >>> derive_link_velocities(3).matches_paper()
    True
    """
    n = check_links("n_links", n_links)
    t = sp.Symbol("t", real=True)
    l = sp.Symbol("l", positive=True)
    px = sp.Function("p_x", real=True)(t)
    py = sp.Function("p_y", real=True)(t)
    theta = sp.Matrix([sp.Function(f"theta_{i}", real=True)(t) for i in range(1, n + 1)])
    K = k_matrix_sym(n)
    e = sp.ones(n, 1)
    X = -l * K.T * theta.applyfunc(sp.cos) + e * px
    Y = -l * K.T * theta.applyfunc(sp.sin) + e * py
    thetadot = theta.diff(t)
    S = sp.diag(*[sp.sin(th) for th in theta])
    C = sp.diag(*[sp.cos(th) for th in theta])
    Xdot_paper = l * K.T * S * thetadot + e * px.diff(t)
    Ydot_paper = -l * K.T * C * thetadot + e * py.diff(t)
    q_of_t = sp.Matrix([px, py, *theta])
    return VelocityDerivation(n, t, q_of_t, X.diff(t), Y.diff(t), Xdot_paper, Ydot_paper)


@dataclass(frozen=True)
class LyapunovDerivation:
    """The Lyapunov argument (10) for the guidance field (9), for a GENERIC potential.

    ``Phi`` is an undefined sympy Function of two arguments and the point moves as
    ``xi(t) = (x(t), y(t))``; nothing about the path is assumed beyond differentiability.

    Attributes
    ----------
    t, k, h : sympy.Symbol
        Time, the gain (positive) and the direction (real; ``h = +-1`` in (9)).
    xi : sympy.Matrix
        ``(x(t), y(t))``.
    Phi : sympy.FunctionClass
        The generic potential; ``e = Phi(x(t), y(t))`` is the error (8a).
    e : sympy.Expr
    grad : sympy.Matrix
        ``grad Phi`` at ``xi(t)`` (7).
    R : sympy.Matrix
        ``R(pi/2) = [[0, -1], [1, 0]]``.
    chi : sympy.Matrix
        The field (9), ``h R(pi/2) grad Phi - k e grad Phi``.
    tangential : sympy.Expr
        ``grad Phi^T h R(pi/2) grad Phi``, simplified: 0 (the tangential part is orthogonal
        to the gradient).
    V : sympy.Expr
        ``e^2 / 2``.
    Vdot_chain : sympy.Expr
        ``dV/dt`` by the chain rule, still in ``x'(t)``, ``y'(t)`` ((10a): ``e grad Phi^T xi'``).
    Vdot_raw : sympy.Expr
        ``Vdot_chain`` with ``xi' = chi`` substituted, unsimplified.
    Vdot : sympy.Expr
        ``Vdot_raw`` simplified (factored).
    Vdot_paper : sympy.Expr
        (10b): ``-k ||grad Phi||^2 e^2``.
    """

    t: sp.Symbol
    k: sp.Symbol
    h: sp.Symbol
    xi: sp.Matrix
    Phi: sp.FunctionClass
    e: sp.Expr
    grad: sp.Matrix
    R: sp.Matrix
    chi: sp.Matrix
    tangential: sp.Expr
    V: sp.Expr
    Vdot_chain: sp.Expr
    Vdot_raw: sp.Expr
    Vdot: sp.Expr
    Vdot_paper: sp.Expr

    def matches_paper(self) -> bool:
        """True when ``dV/dt`` along ``xi' = chi`` equals (10b) identically (and the tangential
        part contributes nothing)."""
        return sp.simplify(self.Vdot - self.Vdot_paper) == 0 and self.tangential == 0

    def in_xy(self, expr):
        """``expr`` with ``x(t), y(t)`` replaced by plain symbols ``x, y`` (for display)."""
        if not isinstance(expr, sp.Basic):
            raise TypeError(f"expr must be a sympy expression, got {type(expr).__name__}")
        x, y = sp.symbols("x y", real=True)
        return expr.subs({self.xi[0]: x, self.xi[1]: y})


def derive_lyapunov() -> LyapunovDerivation:
    """Derive (10) for the field (9) and a generic potential ``Phi(x, y)``.

    Steps: ``e = Phi(x(t), y(t))`` (8a); ``V = e^2 / 2``; ``dV/dt`` by the chain rule
    (``e grad Phi^T xi'``, (10a) with (8b)); substitute ``xi' = chi`` from (9); simplify. The
    tangential part drops out because ``a^T R(pi/2) a = 0`` for every vector ``a``, leaving
    ``-k ||grad Phi||^2 e^2`` (10b), whatever ``h`` is.

    Returns
    -------
    LyapunovDerivation

    References
    ----------
    (8), (9), (10) in the paper.

    Examples
    --------
    >>> d = derive_lyapunov()
    >>> d.matches_paper()
    True
    >>> d.in_xy(d.Vdot)
    -k*(Derivative(Phi(x, y), x)**2 + Derivative(Phi(x, y), y)**2)*Phi(x, y)**2
    """
    t = sp.Symbol("t", real=True)
    k = sp.Symbol("k", positive=True)
    h = sp.Symbol("h", real=True)
    xt = sp.Function("x", real=True)(t)
    yt = sp.Function("y", real=True)(t)
    Phi = sp.Function("Phi", real=True)
    e = Phi(xt, yt)                                               # (8a)
    grad = sp.Matrix([sp.diff(e, xt), sp.diff(e, yt)])            # (7)
    alpha = sp.Symbol("alpha", real=True)
    R = sp.Matrix([[sp.cos(alpha), -sp.sin(alpha)],
                   [sp.sin(alpha), sp.cos(alpha)]]).subs(alpha, sp.pi / 2)
    chi = h * R * grad - k * e * grad                             # (9)
    tangential = sp.simplify((grad.T * (h * R * grad))[0])
    V = e**2 / 2
    Vdot_chain = sp.diff(V, t)                                    # e grad^T xi'   (10a), (8b)
    Vdot_raw = Vdot_chain.subs({sp.Derivative(xt, t): chi[0], sp.Derivative(yt, t): chi[1]})
    Vdot = sp.factor(sp.expand(Vdot_raw))
    Vdot_paper = -k * (grad[0] ** 2 + grad[1] ** 2) * e**2        # (10b)
    return LyapunovDerivation(t, k, h, sp.Matrix([xt, yt]), Phi, e, grad, R, chi, tangential,
                              V, Vdot_chain, Vdot_raw, Vdot, Vdot_paper)


@dataclass(frozen=True)
class DynamicsDerivation:
    """Lagrange's equations of the rigid links in the coordinates (2), derived from (5).

    Attributes
    ----------
    n_links : int
        n, the number of links (``n`` is its old name, kept for one release).
    q, qdot, qddot : sympy.Matrix
        ``(p_x, p_y, theta_1..theta_n)`` and their rates, as plain symbols.
    params : tuple of sympy.Symbol
        ``(m, J, l)``: a link's mass, moment of inertia about its centre, half length.
    Xdot, Ydot : sympy.Matrix
        The link velocities (5) in these symbols.
    T : sympy.Expr
        The kinetic energy ``sum_i m/2 (Xdot_i^2 + Ydot_i^2) + J/2 thetadot_i^2``.
    M : sympy.Matrix
        Its Hessian in ``qdot``: the mass matrix.
    lhs : sympy.Matrix
        ``d/dt dT/dqdot - dT/dq``, the left-hand side of Lagrange's equations (equal to the
        generalised forces).
    """

    n_links: int
    q: sp.Matrix
    qdot: sp.Matrix
    qddot: sp.Matrix
    params: tuple
    Xdot: sp.Matrix
    Ydot: sp.Matrix
    T: sp.Expr
    M: sp.Matrix
    lhs: sp.Matrix

    @property
    def n(self) -> int:
        """The old name of :attr:`n_links` (kept for one release)."""
        warnings.warn(f"{type(self).__name__}.n is now {type(self).__name__}.n_links (the "
                      f"old name is kept for one release)", DeprecationWarning, stacklevel=2)
        return self.n_links

    def energy_is_quadratic_form(self) -> bool:
        """True when ``T = 1/2 qdot^T M qdot`` identically (T is quadratic in qdot)."""
        r = sp.expand(self.T - (self.qdot.T * self.M * self.qdot)[0, 0] / 2)
        return sp.simplify(r) == 0

    def centre_of_mass_decouples(self) -> bool:
        """True when ``M`` is block diagonal with ``n m I_2`` for p (because K 1 = 0)."""
        m = self.params[0]
        block = sp.simplify(self.M[:2, :2] - self.n_links * m * sp.eye(2))
        cross = sp.simplify(self.M[:2, 2:])
        return block.is_zero_matrix is True and cross.is_zero_matrix is True


@renamed(n="n_links")
def derive_equations_of_motion(n_links: int) -> DynamicsDerivation:
    """The rigid links' kinetic energy from (5), the mass matrix as its Hessian, and
    Lagrange's equations ``d/dt dT/dqdot - dT/dq = Q``.

    Examples
    --------
    >>> d = derive_equations_of_motion(2)
    >>> d.energy_is_quadratic_form(), d.centre_of_mass_decouples()
    (True, True)
    """
    n = check_links("n_links", n_links)
    m, J, l = sp.symbols("m J l", positive=True)
    names = ["p_x", "p_y"] + [f"theta_{i}" for i in range(1, n + 1)]
    q = sp.Matrix(sp.symbols(names, real=True))
    qdot = sp.Matrix(sp.symbols([rf"\dot{{{s}}}" for s in names], real=True))
    qddot = sp.Matrix(sp.symbols([rf"\ddot{{{s}}}" for s in names], real=True))
    theta, thetadot = q[2:, 0], qdot[2:, 0]
    K = k_matrix_sym(n)
    e = sp.ones(n, 1)
    S = sp.diag(*[sp.sin(th) for th in theta])
    C = sp.diag(*[sp.cos(th) for th in theta])
    Xdot = l * K.T * S * thetadot + e * qdot[0]                       # (5a)
    Ydot = -l * K.T * C * thetadot + e * qdot[1]                      # (5b)
    T = (m / 2 * (Xdot.T * Xdot + Ydot.T * Ydot)[0, 0]
         + J / 2 * (thetadot.T * thetadot)[0, 0])
    M = sp.hessian(T, list(qdot))
    dT_dqdot = sp.Matrix([T.diff(v) for v in qdot])
    # d/dt of dT/dqdot along the motion: its q-derivative times qdot, qdot-derivative times qddot
    ddt = dT_dqdot.jacobian(q) * qdot + dT_dqdot.jacobian(qdot) * qddot
    lhs = ddt - sp.Matrix([T.diff(v) for v in q])
    return DynamicsDerivation(n, q, qdot, qddot, (m, J, l), Xdot, Ydot, T, M, lhs)
