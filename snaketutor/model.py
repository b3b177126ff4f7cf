"""The kinematic model with constant irrotational ocean currents, (3) in the paper, and RK4.

In the paper's coordinates ``q = (p_x, p_y, theta_1, ..., theta_N)`` ((2)) with the relative
configuration velocity as input, ``u := qdot_r``, the model is

    qdot = u + V_c,gen,        V_c,gen = (V_cx, V_cy, 0, ..., 0)        ((3) in the paper)

-- linear, time invariant and independent of ``q``: the current enters the centre of mass
``p`` only, the link angles are driven by ``u`` alone. The nonlinearity of the robot lives in
the forward kinematics (4)-(5) (:mod:`snaketutor.kinematics`), which the MPC uses only in its
cost.

:func:`rk4_step` is the classical fourth-order Runge-Kutta step, used by the simulator and by
the MPC's discretized dynamics (11b); it works on numpy arrays and CasADi symbols alike. For
(3) with the input held constant over the step it is exact: the right-hand side is constant,
so every stage equals it.

References
----------
(2), (3) and (11b) in the paper; Section 4 (RK4 for the simulation and the MPC).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ._validation import (
    SYMBOLIC_TYPES,
    as_finite_array,
    check_callable,
    check_chain,
    check_real,
    is_symbolic,
    symbolic_length,
)

__all__ = ["current_vector", "kinematic_model", "rk4_step", "simulate_open_loop"]


def _current_pair(current):
    """``current`` as (V_cx, V_cy): floats, or CasADi scalars when it is symbolic."""
    if isinstance(current, SYMBOLIC_TYPES):
        symbolic_length("current", current, expected=2)
        return current[0], current[1], True
    c = as_finite_array("current", current)
    if c.shape != (2,):
        raise ValueError(f"current must be a pair (V_cx, V_cy) [m/s], got shape {c.shape}")
    return float(c[0]), float(c[1]), False


def current_vector(n_links: int, current):
    """The generalized current ``V_c,gen = (V_cx, V_cy, 0, ..., 0)`` of (3) in the paper.

    A constant irrotational current moves every link by the same velocity, so in the paper's
    coordinates it enters the centre of mass ``p`` only and leaves the link angles alone.

    Parameters
    ----------
    n_links : int
        Number of links ``N >= 2``.
    current : pair of floats, or CasADi SX/MX vector of length 2
        ``(V_cx, V_cy)`` [m/s] in the global frame (e.g. an MPC parameter for the estimate).

    Returns
    -------
    ndarray, shape (N+2,), or CasADi column vector (N+2 x 1)

    References
    ----------
    (3) in the paper.

    Examples
    --------
    >>> current_vector(3, (-0.2, 0.1))
    array([-0.2,  0.1,  0. ,  0. ,  0. ])
    """
    n = check_chain("n_links", n_links)
    cx, cy, symbolic = _current_pair(current)
    if symbolic:
        kind = type(current)
        return ca.vertcat(cx, cy, kind.zeros(n, 1))
    v = np.zeros(n + 2)
    v[0], v[1] = cx, cy
    return v


def kinematic_model(q, u, current=(0.0, 0.0)):
    """The kinematic model ``qdot = u + V_c,gen``, (3) in the paper.

    Parameters
    ----------
    q : array_like, shape (..., N+2), or CasADi vector
        Configuration ``(p_x, p_y, theta_1..theta_N)`` [m, m, rad...]. The right-hand side
        does not depend on it; it fixes ``N`` and is checked.
    u : array_like, shape (..., N+2), or CasADi vector
        Relative configuration velocity ``u = qdot_r`` [m/s, m/s, rad/s...].
    current : pair of floats, or CasADi vector of length 2, default (0, 0)
        Constant irrotational current ``(V_cx, V_cy)`` [m/s].

    Returns
    -------
    qdot : ndarray of the broadcast shape of ``q`` and ``u``, or CasADi column vector

    Raises
    ------
    ValueError
        If ``q`` and ``u`` have different lengths, fewer than 4 entries (two links), or
        non-finite values; if ``current`` is not a pair.

    References
    ----------
    (3) in the paper.

    Examples
    --------
    >>> kinematic_model([0, 0, 0, 0], [1.0, 0, 0.5, 0], current=(-0.2, 0.1))
    array([0.8, 0.1, 0.5, 0. ])
    """
    if is_symbolic(q, u, current):
        nq = _sym_len("q", q)
        nu = _sym_len("u", u)
        if nq != nu:
            raise ValueError(f"u must have the length of q ({nq}), got length {nu}")
        if nq < 4:
            raise ValueError(f"q must have length N + 2 with N >= 2 links, got length {nq}")
        Vc = current_vector(nq - 2, current)
        u_col = u if not isinstance(u, SYMBOLIC_TYPES) or u.shape[1] == 1 else u.T
        if not isinstance(u_col, SYMBOLIC_TYPES):
            u_col = ca.DM(np.asarray(u_col, dtype=float).reshape(-1, 1))
        return u_col + Vc
    q = as_finite_array("q", q)
    u = as_finite_array("u", u)
    if q.ndim == 0 or q.shape[-1] < 4:
        raise ValueError(
            f"q must have length N + 2 with N >= 2 links (p_x, p_y, theta_1..theta_N) along "
            f"its last axis, got shape {q.shape}"
        )
    if u.ndim == 0 or u.shape[-1] != q.shape[-1]:
        raise ValueError(
            f"u must have length {q.shape[-1]} (that of q) along its last axis, got shape {u.shape}"
        )
    cx, cy, _ = _current_pair(current)
    qdot = np.broadcast_to(u, np.broadcast_shapes(q.shape, u.shape)).astype(float)  # copy
    qdot[..., 0] += cx  # the current enters p only, (3)
    qdot[..., 1] += cy
    return qdot


def _sym_len(name, v) -> int:
    if isinstance(v, SYMBOLIC_TYPES):
        return symbolic_length(name, v)
    if isinstance(v, ca.DM):
        return v.numel()
    arr = as_finite_array(name, v)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector when combined with CasADi symbols, "
                         f"got shape {arr.shape}")
    return arr.shape[0]


def rk4_step(f, q, u, dt, *args):
    """One classical Runge-Kutta (RK4) step of ``qdot = f(q, u, *args)``, ``u`` held constant.

    ``k1 = f(q)``, ``k2 = f(q + dt/2 k1)``, ``k3 = f(q + dt/2 k2)``, ``k4 = f(q + dt k3)``,
    ``q+ = q + dt/6 (k1 + 2 k2 + 2 k3 + k4)``. Only additions and scalar products are used, so
    the same call works for numpy arrays and for CasADi SX/MX symbols (the MPC's (11b)).

    Parameters
    ----------
    f : callable
        The right-hand side ``f(q, u, *args)``, returning an array (or CasADi expression) of the
        shape of ``q``. For the paper's model use :func:`kinematic_model`.
    q : array_like or CasADi expression
        State at the start of the step.
    u : array_like, CasADi expression or None
        Input, held constant over the step (zero-order hold).
    dt : float
        Step length [s], ``> 0``.
    *args
        Passed on to ``f`` (e.g. the current for :func:`kinematic_model`).

    Returns
    -------
    ndarray or CasADi expression
        The state after one step.

    Notes
    -----
    The local error is ``O(dt^5)`` and the global error ``O(dt^4)`` for smooth ``f``; for (3)
    with ``u`` constant on the step the step is exact (up to rounding): ``q + dt (u + V_c,gen)``.

    References
    ----------
    Section 4 of the paper (RK4 for the simulation and for (11b)).

    Examples
    --------
    Exact for the model (3) with a constant input:

    >>> rk4_step(kinematic_model, [0, 0, 0, 0], [1.0, 0, 0, 0.5], 0.1, (-0.2, 0.1))
    array([0.08, 0.01, 0.  , 0.05])
    """
    if not callable(f):
        raise TypeError(f"f must be callable as f(q, u, *args), got {type(f).__name__}")
    check_callable("f", f, 2 + len(args), "f(q, u, *args)")
    dt = check_real("dt", dt, positive=True)
    if not is_symbolic(q) and not isinstance(q, ca.DM):
        q = as_finite_array("q", q)
    k1 = f(q, u, *args)
    k2 = f(q + (0.5 * dt) * k1, u, *args)
    k3 = f(q + (0.5 * dt) * k2, u, *args)
    k4 = f(q + dt * k3, u, *args)
    return q + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def simulate_open_loop(q0, inputs, dt, current=(0.0, 0.0)):
    """Integrate (3) with RK4 under piecewise-constant inputs.

    Parameters
    ----------
    q0 : array_like, shape (N+2,)
        Initial configuration.
    inputs : array_like, shape (M, N+2)
        ``u_0, ..., u_{M-1}``; ``u_j`` is held over ``[j dt, (j+1) dt)``.
    dt : float
        Step length [s], ``> 0``.
    current : pair of floats, default (0, 0)
        ``(V_cx, V_cy)`` [m/s].

    Returns
    -------
    q : ndarray, shape (M+1, N+2)
        ``q_0, ..., q_M``.

    References
    ----------
    (3) in the paper; Section 4 (RK4).

    Examples
    --------
    >>> simulate_open_loop([0, 0, 0, 0], [[0, 0, 0, 0]] * 2, 0.5, current=(-0.2, 0.1))
    array([[ 0.  ,  0.  ,  0.  ,  0.  ],
           [-0.1 ,  0.05,  0.  ,  0.  ],
           [-0.2 ,  0.1 ,  0.  ,  0.  ]])
    """
    q0 = as_finite_array("q0", q0)
    if q0.ndim != 1 or q0.shape[0] < 4:
        raise ValueError(f"q0 must be a vector of length N + 2 >= 4, got shape {q0.shape}")
    inputs = as_finite_array("inputs", inputs)
    if inputs.ndim != 2 or inputs.shape[1] != q0.shape[0]:
        raise ValueError(
            f"inputs must have shape (M, {q0.shape[0]}) (one input per step, as long as q0), "
            f"got {inputs.shape}"
        )
    dt = check_real("dt", dt, positive=True)
    _current_pair(current)
    q = np.empty((inputs.shape[0] + 1, q0.shape[0]))
    q[0] = q0
    for j, u in enumerate(inputs):
        q[j + 1] = rk4_step(kinematic_model, q[j], u, dt, current)
    return q
