"""The dynamics of a planar underwater snake robot in the paper's coordinates, and the
low-level controller that makes it follow the MPC's plan.

The paper plans on the kinematic level, ``qdot = u + V_c,gen`` (3), and assumes
(Assumption 2, fully actuated) that a low-level controller turns the planned velocities into
forces. This module supplies what that assumption hides:

- :class:`SnakeDynamics`, the model of Kelasidi, Pettersen, Gravdahl and Liljebaeck (2014):
  N identical rigid links of length ``2 l``, mass ``m`` and moment of inertia ``J`` joined at
  their ends, moving in the horizontal plane in water with a constant irrotational current.
  On each link act added mass in its normal direction, linear and quadratic drag on the
  velocity relative to the current, added inertia and rotational drag. The equations of
  motion are derived, not typed: the kinetic energy is assembled from the link velocities
  (5), the mass matrix is its Hessian in ``qdot`` and Lagrange's equations give the rest
  (CasADi, built once). In the coordinates ``q = (p, theta)`` of (2) the joints' constraint
  forces never appear: every ``q`` is a connected chain.
- :class:`ComputedTorque`, the low-level controller: the model's own inverse dynamics plus
  PD feedback on the error to the planned trajectory, its generalised forces saturated.

The plant that uses both in the closed loop is :class:`snaketutor.plants.DynamicPlant`.

References
----------
(2), (3), (4), (5) and Assumption 2 of the paper; its conclusions (the first item of future
work). E. Kelasidi, K. Y. Pettersen, J. T. Gravdahl, P. Liljebaeck, "Modeling of underwater
snake robots", IEEE ICRA 2014, pp. 4540-4547 (the fluid forces (their (8)-(10)) and the
parameters' formulas); E. Kelasidi, P. Liljebaeck, K. Y. Pettersen, J. T. Gravdahl,
"Integral line-of-sight guidance for path following control of underwater snake robots:
theory and experiments", IEEE Trans. Robotics 33(3), 2017 (the cross-section and the
coefficients C_f, C_D, C_A, C_M). Computed torque: Siciliano et al., *Robotics* (2009),
ch. 8.5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ._validation import (
    as_finite_array,
    check_current,
    check_flag,
    check_int,
    check_length,
    check_limit,
    check_links,
    check_real,
)
from .kinematics import link_velocities
from .paper import PAPER

__all__ = ["SnakeDynamics", "ComputedTorque", "FluidParameters", "fluid_parameters",
           "link_fluid_forces", "WATER_DENSITY"]

WATER_DENSITY = 1000.0
"""rho [kg/m^3] (Kelasidi et al. 2014)."""


@dataclass(frozen=True)
class FluidParameters:
    """The link's physical parameters from its cross-section (Kelasidi et al. 2014, (10)).

    A link is an elliptic cylinder of length ``2 l`` with semi-axes ``a`` (the axis the
    normal flow meets) and ``b``, neutrally buoyant (its mass is the displaced water's).
    """

    mass: float
    """m = rho pi a b 2l [kg]."""
    inertia: float
    """J = m l^2 / 3 [kg m^2], a slender link about its centre (Kelasidi et al.)."""
    added_mass: float
    """mu_n = rho pi C_A a^2 2l [kg], in the link's normal direction."""
    added_inertia: float
    """lambda_1 = rho pi C_M (a^2 - b^2)^2 l^3 / 12 [kg m^2]."""
    drag: tuple
    """(c_t, c_n) = (rho pi C_f (a + b) 2l / 4, rho C_D a 2l): tangential and normal drag."""
    rotational_drag: tuple
    """(lambda_2, lambda_3) = (rho pi C_f (a + b) l^3 / 6, rho pi C_f (a + b) l^4 / 8)."""


def fluid_parameters(half_length: float = PAPER.half_length, a: float = 0.03,
                     b: float = 0.05, *,
                     density: float = WATER_DENSITY, C_f: float = 0.03, C_D: float = 2.0,
                     C_A: float = 1.0, C_M: float = 1.0) -> FluidParameters:
    """The link parameters of Kelasidi et al. (2014, their (10)) for a link of half length
    ``l`` [m] with an elliptic cross-section of semi-axes ``a``, ``b`` [m].

    The defaults are the cross-section and coefficients of Kelasidi et al. (2017): a = 0.03 m,
    b = 0.05 m, C_f = 0.03, C_D = 2, C_A = 1, C_M = 1; with their link (l = 0.07 m) they give
    their published c_t = 0.2639, c_n = 8.4, mu_n = 0.3958, lambda_1 = 2.2988e-7.

    Examples
    --------
    >>> p = fluid_parameters(0.07)
    >>> round(p.mass, 4), round(p.added_mass, 4), [round(c, 4) for c in p.drag]
    (0.6597, 0.3958, [0.2639, 8.4])
    """
    l = check_length("half_length", half_length)
    a = check_real("a", a, positive=True)
    b = check_real("b", b, positive=True)
    rho = check_real("density", density, positive=True)
    C_f, C_D, C_A, C_M = (check_real(n, v, nonnegative=True) for n, v in
                          (("C_f", C_f), ("C_D", C_D), ("C_A", C_A), ("C_M", C_M)))
    mass = rho * math.pi * a * b * 2 * l
    return FluidParameters(
        mass=mass,
        inertia=mass * l ** 2 / 3,
        added_mass=rho * math.pi * C_A * a ** 2 * 2 * l,
        added_inertia=rho * math.pi * C_M * (a ** 2 - b ** 2) ** 2 * l ** 3 / 12,
        drag=(0.5 * rho * math.pi * C_f * (a + b) / 2 * 2 * l, 0.5 * rho * C_D * 2 * a * 2 * l),
        rotational_drag=(rho * math.pi * C_f * (a + b) * l ** 3 / 6,
                         rho * math.pi * C_f * (a + b) * l ** 4 / 8),
    )


def _pair(name, value, default):
    if value is None and default is not None:
        value = default
    arr = as_finite_array(name, value)
    if arr.shape != (2,) or np.any(arr < 0):
        raise ValueError(f"{name} must be a pair of coefficients >= 0 (tangential, normal), "
                         f"got {value!r}")
    return (float(arr[0]), float(arr[1]))


def link_fluid_forces(theta, link_velocity, link_acceleration, theta_dot, current, *,
                      added_mass, linear_drag, quadratic_drag):
    """The fluid's forces on the link centres in the published form of Kelasidi et al.
    (2014, their (8)-(9)), written out with ``S_theta``, ``C_theta``: an independent
    formulation against which :meth:`SnakeDynamics.fluid_forces` is checked.

    ``f_A = -[[mu_n S^2, -mu_n S C], [-mu_n S C, mu_n C^2]] [Xdd; Ydd]
    - [[-mu_n S C, -mu_n S^2], [mu_n C^2, mu_n S C]] [diag(thetadot) V_x; diag(thetadot) V_y]``;
    the drag ``f_D = -[[c_t C, -c_n S], [c_t S, c_n C]] (v_r + sgn(v_r) v_r^2)`` on the
    relative velocity ``v_r`` in the link's frame (tangential, normal), one coefficient pair
    for the linear and one for the quadratic term.

    Parameters
    ----------
    theta, theta_dot : ndarray, shape (N,)
    link_velocity, link_acceleration : ndarray, shape (2, N)
        (Xdot, Ydot) and (Xddot, Yddot) of the link centres.
    current : (float, float)

    Returns
    -------
    f_added, f_drag : ndarray, shape (2, N)
        [N], the x- and y-forces on every link.
    """
    theta = as_finite_array("theta", theta)
    if theta.ndim != 1 or theta.size == 0:
        raise ValueError(f"theta must be the N link angles, shape (N,), got {theta.shape}")
    n = theta.size
    theta_dot = as_finite_array("theta_dot", theta_dot)
    link_velocity = as_finite_array("link_velocity", link_velocity)
    link_acceleration = as_finite_array("link_acceleration", link_acceleration)
    for name, arr, shape in (("theta_dot", theta_dot, (n,)),
                             ("link_velocity", link_velocity, (2, n)),
                             ("link_acceleration", link_acceleration, (2, n))):
        if arr.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, as theta has {n} links, got "
                             f"{arr.shape}")
    current = check_current("current", current)
    added_mass = check_real("added_mass", added_mass, nonnegative=True)
    linear_drag = _pair("linear_drag", linear_drag, None)
    quadratic_drag = _pair("quadratic_drag", quadratic_drag, None)
    s, c = np.sin(theta), np.cos(theta)
    mu = added_mass
    Vx, Vy = current
    xdd, ydd = link_acceleration
    f_added = -np.array([mu * s ** 2 * xdd - mu * s * c * ydd,
                         -mu * s * c * xdd + mu * c ** 2 * ydd])
    f_added -= np.array([-mu * s * c * theta_dot * Vx - mu * s ** 2 * theta_dot * Vy,
                         mu * c ** 2 * theta_dot * Vx + mu * s * c * theta_dot * Vy])
    vx, vy = link_velocity[0] - Vx, link_velocity[1] - Vy
    vt, vn = c * vx + s * vy, -s * vx + c * vy            # relative velocity in the link frame
    (ct, cn), (ct2, cn2) = linear_drag, quadratic_drag
    ft = ct * vt + ct2 * np.abs(vt) * vt
    fn = cn * vn + cn2 * np.abs(vn) * vn
    f_drag = -np.array([c * ft - s * fn, s * ft + c * fn])
    return f_added, f_drag


class SnakeDynamics:
    """The planar underwater snake robot of Kelasidi et al. (2014) in the coordinates (2).

    Parameters
    ----------
    n_links : int
        N >= 2.
    half_length : float
        l [m], half a link's length (the book's default 0.2 m, as the MPC's).
    mass : float, optional
        m [kg] of one link; default :func:`fluid_parameters`'s neutrally buoyant link.
    inertia : float, optional
        J [kg m^2] of one link about its centre; default m l^2 / 3.
    added_mass : float, optional
        mu_n [kg], the added mass of one link in its normal direction (0: none).
    added_inertia : float, optional
        lambda_1 [kg m^2], the added moment of inertia of one link.
    linear_drag : (float, float), optional
        (c_t, c_n) [N s/m], linear drag along and across a link, on the velocity relative to
        the current.
    quadratic_drag : (float, float), optional
        (c_t2, c_n2) [N s^2/m^2], quadratic drag along and across a link.
    rotational_drag : (float, float), optional
        (lambda_2 [N m s], lambda_3 [N m s^2]): the fluid torque ``-lambda_2 thetadot_i -
        lambda_3 thetadot_i |thetadot_i|`` on every link.
    fluid : bool
        False switches every fluid force off (added mass, added inertia and drag): the links
        in vacuum, whose kinetic energy is conserved.

    You may read ``n_links``, ``half_length``, ``mass``, ``inertia``, ``added_mass``,
    ``added_inertia``, ``linear_drag``, ``quadratic_drag``, ``rotational_drag``, ``fluid``
    and ``functions`` (the CasADi Functions, built once: ``M(q)``, ``bias(q, qdot, V_c)``,
    ``qddot(q, qdot, tau, V_c)``, ``fluid(q, qdot, qddot, V_c)``, ``T(q, qdot)``).

    Notes
    -----
    The equations of motion are Lagrange's for the rigid links' kinetic energy
    ``T = sum_i m/2 (Xdot_i^2 + Ydot_i^2) + J/2 thetadot_i^2`` with (5), and the fluid's
    forces as generalised forces ``Q = sum_i J_i^T f_i`` (``J_i`` the Jacobian of link i's
    centre (4)); the added mass's part proportional to ``qddot`` is moved to the left:

    ``(M_rb(q) + M_A(q)) qddot + n(q, qdot, V_c) = tau``

    with ``M_rb`` the Hessian of ``T`` in ``qdot``, ``M_A = sum_i mu_n J_i^T n_i n_i^T J_i +
    lambda_1 diag(0, 0, 1..1)`` (``n_i = (-sin theta_i, cos theta_i)``) and ``tau`` the
    generalised forces of the thrusters and joint motors (Assumption 2: all N + 2 are actuated).
    Because ``K 1 = 0`` (the link centres average to the centre of mass), ``M_rb`` is block
    diagonal: ``N m I_2`` for p and a configuration-dependent block for theta.

    References
    ----------
    Kelasidi et al. (2014), (5) in the paper; see the module's references.

    Examples
    --------
    >>> robot = SnakeDynamics()
    >>> round(robot.mass, 4), round(robot.added_mass, 4)
    (1.885, 1.131)
    >>> M = robot.mass_matrix([0, 0, 0, 0.1, 0.2, 0.1, 0, -0.1], include_added=False)
    >>> bool(np.allclose(M[:2, :2], 6 * robot.mass * np.eye(2))), bool(np.allclose(M[:2, 2:], 0))
    (True, True)
    """

    def __init__(self, n_links: int = PAPER.n_links, half_length: float = PAPER.half_length, *,
                 mass=None, inertia=None, added_mass=None, added_inertia=None,
                 linear_drag=None, quadratic_drag=None, rotational_drag=None,
                 fluid: bool = True):
        self.n_links = check_links("n_links", n_links)
        self.half_length = check_length("half_length", half_length)
        check_flag("fluid", fluid)
        self.fluid = fluid
        ref = fluid_parameters(self.half_length)
        self.mass = check_real("mass", ref.mass if mass is None else mass, positive=True)
        self.inertia = check_real("inertia", self.mass * self.half_length ** 2 / 3
                                  if inertia is None else inertia, positive=True)
        self.added_mass = check_real("added_mass", ref.added_mass if added_mass is None
                                     else added_mass, nonnegative=True)
        self.added_inertia = check_real("added_inertia", ref.added_inertia
                                        if added_inertia is None else added_inertia,
                                        nonnegative=True)
        # Kelasidi et al. write the linear and the quadratic drag with one pair (c_t, c_n):
        # the same numbers serve both by default (in their own units).
        self.linear_drag = _pair("linear_drag", linear_drag, ref.drag)
        self.quadratic_drag = _pair("quadratic_drag", quadratic_drag, ref.drag)
        self.rotational_drag = _pair("rotational_drag", rotational_drag, ref.rotational_drag)
        self.functions = self._build()

    # ------------------------------------------------------------------ derivation

    def _build(self) -> dict:
        n, l = self.n_links, self.half_length
        q, qd, qdd = (ca.SX.sym(name, n + 2) for name in ("q", "qdot", "qddot"))
        tau, vc = ca.SX.sym("tau", n + 2), ca.SX.sym("V_c", 2)
        theta, thetad = q[2:], qd[2:]
        Xd, Yd = link_velocities(q, qd, l)                           # (5)
        # the rigid links' kinetic energy, and the mass matrix as its Hessian in qdot
        T = 0.5 * self.mass * (ca.sumsqr(Xd) + ca.sumsqr(Yd)) + 0.5 * self.inertia * \
            ca.sumsqr(thetad)
        M_rb = ca.hessian(T, qd)[0]
        # Lagrange: d/dt dT/dqdot - dT/dq = M qdd + (d(M qd)/dq) qd - dT/dq
        c_rb = ca.jtimes(ca.mtimes(M_rb, qd), q, qd) - ca.gradient(T, q)
        # the link centres' accelerations Xdd = J qdd + Jdot qd
        v = ca.vertcat(Xd, Yd)
        Jv = ca.jacobian(v, qd)
        acc_bias = ca.jtimes(v, q, qd)                               # Jdot qd
        Xdd_b, Ydd_b = acc_bias[:n], acc_bias[n:]
        s, c = ca.sin(theta), ca.cos(theta)
        Jx, Jy = Jv[:n, :], Jv[n:, :]
        if self.fluid:
            mu = self.added_mass
            # normal components of the acceleration's two parts, n_i = (-s_i, c_i)
            Jn = ca.diag(-s) @ Jx + ca.diag(c) @ Jy                  # n_i^T J_i, row i
            M_A = mu * ca.mtimes(Jn.T, Jn)
            M_A[2:, 2:] += self.added_inertia * ca.SX.eye(n)
            an_bias = -s * Xdd_b + c * Ydd_b
            tc = c * vc[0] + s * vc[1]                              # t_i . V_c
            # f_A = -mu n (n.(J qdd + Jdot qd) + thetadot t.V_c): the bias part
            Q_A_bias = -mu * ca.mtimes(Jn.T, an_bias + thetad * tc)
            # drag on the relative velocity in the link frame
            vx, vy = Xd - vc[0], Yd - vc[1]
            vt, vn = c * vx + s * vy, -s * vx + c * vy
            (ct, cn), (ct2, cn2) = self.linear_drag, self.quadratic_drag
            ft = -(ct * vt + ct2 * ca.fabs(vt) * vt)
            fn = -(cn * vn + cn2 * ca.fabs(vn) * vn)
            fx, fy = c * ft - s * fn, s * ft + c * fn
            Q_D = ca.mtimes(Jx.T, fx) + ca.mtimes(Jy.T, fy)
            lam2, lam3 = self.rotational_drag
            Q_D[2:] += -lam2 * thetad - lam3 * ca.fabs(thetad) * thetad
        else:
            M_A = ca.SX.zeros(n + 2, n + 2)
            Q_A_bias = ca.SX.zeros(n + 2)
            Q_D = ca.SX.zeros(n + 2)
        M = M_rb + M_A
        bias = c_rb - Q_A_bias - Q_D                                 # M qdd + bias = tau
        qddot = ca.solve(M, tau - bias)
        fluid = Q_A_bias + Q_D - ca.mtimes(M_A, qdd)                 # the fluid's Q
        f = {
            "M": ca.Function("M", [q], [M]),
            "M_rb": ca.Function("M_rb", [q], [M_rb]),
            "bias": ca.Function("bias", [q, qd, vc], [bias]),
            "qddot": ca.Function("qddot", [q, qd, tau, vc], [qddot]),
            "fluid": ca.Function("fluid", [q, qd, qdd, vc], [fluid]),
            "drag": ca.Function("drag", [q, qd, vc], [Q_D]),
            "T": ca.Function("T", [q, qd], [T]),
        }
        # one RK4 step of the state x = (q, qdot) with tau held
        x, h = ca.SX.sym("x", 2 * (n + 2)), ca.SX.sym("h")

        def rhs(x_):
            return ca.vertcat(x_[n + 2:], f["qddot"](x_[:n + 2], x_[n + 2:], tau, vc))

        k1 = rhs(x)
        k2 = rhs(x + h / 2 * k1)
        k3 = rhs(x + h / 2 * k2)
        k4 = rhs(x + h * k3)
        f["rk4"] = ca.Function("rk4", [x, tau, vc, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        return f

    # ------------------------------------------------------------------ evaluation

    def _q(self, name, value):
        arr = as_finite_array(name, value)
        if arr.shape != (self.n_links + 2,):
            raise ValueError(f"{name} must have length N + 2 = {self.n_links + 2}, got shape "
                             f"{arr.shape}")
        return arr

    def mass_matrix(self, q, include_added: bool = True) -> np.ndarray:
        """M(q), shape (N+2, N+2): the Hessian of the kinetic energy in qdot, plus the added
        mass and inertia (``include_added``; False gives the rigid links' alone)."""
        q = self._q("q", q)
        f = self.functions["M" if include_added else "M_rb"]
        return np.asarray(f(q))

    def kinetic_energy(self, q, qdot) -> float | np.ndarray:
        """The links' kinetic energy [J], ``sum_i m/2 |v_i|^2 + J/2 thetadot_i^2`` with the
        link velocities (5); batches of shape (..., N+2) give shape (...)."""
        q = as_finite_array("q", q, last_dim=self.n_links + 2)
        qdot = as_finite_array("qdot", qdot, last_dim=self.n_links + 2)
        Xd, Yd = link_velocities(q, qdot, self.half_length)
        T = 0.5 * self.mass * (Xd ** 2 + Yd ** 2).sum(-1) + \
            0.5 * self.inertia * (qdot[..., 2:] ** 2).sum(-1)
        return float(T) if np.ndim(T) == 0 else T

    def accelerations(self, q, qdot, forces, current=(0.0, 0.0)) -> np.ndarray:
        """qddot, shape (N+2,), from ``M(q) qddot + n(q, qdot, V_c) = forces``.

        Parameters
        ----------
        q, qdot : array_like, shape (N+2,)
        forces : array_like, shape (N+2,)
            tau, the generalised forces [N, N, N m, ...] of the thrusters and joints.
        current : (float, float)
            V_c [m/s], constant and irrotational.
        """
        q, qdot = self._q("q", q), self._q("qdot", qdot)
        tau = self._q("forces", forces)
        vc = check_current("current", current)
        return np.asarray(self.functions["qddot"](q, qdot, tau, vc)).ravel()

    def inverse_dynamics(self, q, qdot, qddot, current=(0.0, 0.0)) -> np.ndarray:
        """The forces tau that give ``qddot``: ``M(q) qddot + n(q, qdot, V_c)``."""
        q, qdot, qddot = self._q("q", q), self._q("qdot", qdot), self._q("qddot", qddot)
        vc = check_current("current", current)
        M = np.asarray(self.functions["M"](q))
        return M @ qddot + np.asarray(self.functions["bias"](q, qdot, vc)).ravel()

    def fluid_forces(self, q, qdot, qddot, current=(0.0, 0.0)) -> np.ndarray:
        """The fluid's generalised forces [N, N, N m, ...]: added mass, added inertia, drag
        and rotational drag, ``sum_i J_i^T f_i`` plus the torques."""
        q, qdot, qddot = self._q("q", q), self._q("qdot", qdot), self._q("qddot", qddot)
        vc = check_current("current", current)
        return np.asarray(self.functions["fluid"](q, qdot, qddot, vc)).ravel()

    def drag_forces(self, q, qdot, current=(0.0, 0.0)) -> np.ndarray:
        """The drag's part of :meth:`fluid_forces` (linear, quadratic and rotational)."""
        q, qdot = self._q("q", q), self._q("qdot", qdot)
        vc = check_current("current", current)
        return np.asarray(self.functions["drag"](q, qdot, vc)).ravel()

    def step(self, q, qdot, forces, dt, current=(0.0, 0.0), substeps: int = 1):
        """Integrate over ``dt`` [s] with the forces held (RK4, ``substeps`` steps); returns
        the new ``(q, qdot)``."""
        q, qdot, tau = self._q("q", q), self._q("qdot", qdot), self._q("forces", forces)
        dt = check_real("dt", dt, positive=True)
        vc = check_current("current", current)
        substeps = check_limit("max_integration_steps", "substeps",
                               check_int("substeps", substeps, minimum=1))
        x = np.concatenate([q, qdot])
        h = dt / substeps
        for _ in range(substeps):
            x = np.asarray(self.functions["rk4"](x, tau, vc, h)).ravel()
        return x[:self.n_links + 2], x[self.n_links + 2:]

    def describe(self) -> dict:
        """The parameters, JSON-serialisable."""
        return {"n_links": self.n_links, "half_length": self.half_length, "mass": self.mass,
                "inertia": self.inertia, "added_mass": self.added_mass,
                "added_inertia": self.added_inertia, "linear_drag": list(self.linear_drag),
                "quadratic_drag": list(self.quadratic_drag),
                "rotational_drag": list(self.rotational_drag), "fluid": self.fluid}

    def __repr__(self) -> str:
        return (f"SnakeDynamics(n_links={self.n_links}, half_length={self.half_length}, "
                f"mass={self.mass:.4g}, added_mass={self.added_mass:.4g}, fluid={self.fluid})")


class ComputedTorque:
    """Computed torque plus PD: the low-level controller that tracks the MPC's plan.

    ``tau = M(q) (qdd_ref + K_d (qd_ref - qdot) + K_p (q_ref - q)) + n(q, qdot, V_c_hat)``,
    each component then clipped to its limit. With the model exact and no limit active the
    tracking error obeys ``e'' + K_d e' + K_p e = 0``: with ``K_p = omega^2`` and ``K_d = 2
    zeta omega`` every coordinate's error decays like a critically damped (``zeta = 1``)
    second-order system of natural frequency ``omega``.

    Parameters
    ----------
    model : SnakeDynamics
        The controller's model of the robot (its inverse dynamics); it may differ from the
        plant's (a model error).
    bandwidth : float
        omega [rad/s], the error dynamics' natural frequency. Default 20 rad/s: the error of
        a velocity step decays within half a sampling interval (delta = 0.1 s).
    damping : float
        zeta, default 1 (critically damped).
    force_limit : float
        [N] limit on each of the two linear generalised forces (the thrusters' net force on
        the centre of mass along x and y).
    torque_limit : float
        [N m] limit on each of the N angular generalised forces.

    You may read the parameters and ``Kp``, ``Kd``.
    """

    def __init__(self, model: SnakeDynamics, bandwidth: float = 20.0, damping: float = 1.0,
                 force_limit: float = 100.0, torque_limit: float = 20.0):
        if not isinstance(model, SnakeDynamics):
            raise TypeError(f"model must be a SnakeDynamics, got {type(model).__name__}")
        self.model = model
        self.bandwidth = check_real("bandwidth", bandwidth, positive=True)
        self.damping = check_real("damping", damping, positive=True)
        self.force_limit = check_real("force_limit", force_limit, positive=True)
        self.torque_limit = check_real("torque_limit", torque_limit, positive=True)
        self.Kp = self.bandwidth ** 2
        self.Kd = 2.0 * self.damping * self.bandwidth
        n = model.n_links
        self.limits = np.r_[np.full(2, self.force_limit), np.full(n, self.torque_limit)]
        q, qd = ca.SX.sym("q", n + 2), ca.SX.sym("qdot", n + 2)
        qr, vr, ar = (ca.SX.sym(s_, n + 2) for s_ in ("q_ref", "qdot_ref", "qddot_ref"))
        vc = ca.SX.sym("V_c", 2)
        a_cmd = ar + self.Kd * (vr - qd) + self.Kp * (qr - q)
        f = model.functions
        tau = ca.mtimes(f["M"](q), a_cmd) + f["bias"](q, qd, vc)
        lim = ca.DM(self.limits)
        tau = ca.fmin(ca.fmax(tau, -lim), lim)
        self.function = ca.Function("computed_torque", [q, qd, qr, vr, ar, vc], [tau])

    def __call__(self, q, qdot, q_ref, qdot_ref, qddot_ref, current_estimate) -> np.ndarray:
        """The saturated generalised forces tau, shape (N+2,)."""
        return np.asarray(self.function(q, qdot, q_ref, qdot_ref, qddot_ref,
                                        current_estimate)).ravel()

    def describe(self) -> dict:
        return {"bandwidth": self.bandwidth, "damping": self.damping,
                "force_limit": self.force_limit, "torque_limit": self.torque_limit}
