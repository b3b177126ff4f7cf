"""Kinematics of the planar snake robot in the paper's coordinates.

The configuration is ``q = (p_x, p_y, theta_1, ..., theta_N)`` ((2) in the paper): the centre
of mass ``p`` and the absolute link angles, links indexed from the tail (1) to the head (N).
``l`` is HALF the length of a link (Liljebaeck et al.'s convention), so a link is ``2 l`` long;
the functions take it as ``half_length`` and the number of links ``N`` as ``n_links`` (the
formulas keep the paper's symbols ``l`` and ``N``).

Every function takes numpy arrays (with any leading batch axes: ``q`` of shape ``(..., N+2)``)
and CasADi ``SX``/``MX`` column vectors alike, through the same code, so the simulator, the
plots and the MPC's symbolic graph share one implementation.

References
----------
Equations (1), (4) and (5) of the paper; Liljebaeck et al. (2013), *Snake Robots*, ch. 2.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ._validation import (
    as_finite_array,
    check_chain,
    check_int,
    check_length,
    check_text,
    is_symbolic,
    renamed,
    symbolic_length,
)

__all__ = [
    "addition_matrix",
    "difference_matrix",
    "k_matrix",
    "link_positions",
    "link_velocities",
    "link_ends",
    "relative_angles",
    "head_position",
    "head_velocity",
    "n_links_of",
]


@renamed(n="n_links")
def addition_matrix(n_links: int) -> np.ndarray:
    """The addition matrix ``A`` of (1) in the paper.

    ``A @ v`` is the vector of sums of adjacent entries, ``(v_1 + v_2, ..., v_{n-1} + v_n)``.

    Parameters
    ----------
    n_links : int
        Number of links n, ``n >= 2``.

    Returns
    -------
    ndarray, shape (n-1, n)

    Raises
    ------
    TypeError, ValueError
        If ``n_links`` is not an integer ``>= 2``.

    References
    ----------
    (1) in the paper.

    Examples
    --------
    >>> addition_matrix(3)
    array([[1., 1., 0.],
           [0., 1., 1.]])
    """
    n = check_chain("n_links", n_links, dims=2)
    return np.eye(n - 1, n) + np.eye(n - 1, n, k=1)


@renamed(n="n_links")
def difference_matrix(n_links: int) -> np.ndarray:
    """The difference matrix ``D`` of (1) in the paper.

    ``D @ v`` is ``(v_1 - v_2, ..., v_{n-1} - v_n)``; for the link angles it gives the joint
    angles ``phi_i = theta_i - theta_{i+1}``.

    Parameters
    ----------
    n_links : int
        Number of links n, ``n >= 2``.

    Returns
    -------
    ndarray, shape (n-1, n)

    References
    ----------
    (1) in the paper.

    Examples
    --------
    >>> difference_matrix(3)
    array([[ 1., -1.,  0.],
           [ 0.,  1., -1.]])
    """
    n = check_chain("n_links", n_links, dims=2)
    return np.eye(n - 1, n) - np.eye(n - 1, n, k=1)


@lru_cache(maxsize=64)
def _k_matrix_cached(n: int) -> np.ndarray:
    A = addition_matrix(n)
    D = difference_matrix(n)
    K = A.T @ np.linalg.solve(D @ D.T, D)
    K.setflags(write=False)
    return K


@renamed(n="n_links")
def k_matrix(n_links: int) -> np.ndarray:
    """The matrix ``K = A^T (D D^T)^{-1} D`` of the forward kinematics (4).

    ``-l K^T cos(theta)`` is the vector of the link centres' x-coordinates relative to the
    centre of mass (and likewise with ``sin`` for y).

    Parameters
    ----------
    n_links : int
        Number of links n, ``n >= 2``.

    Returns
    -------
    ndarray, shape (n, n)
        A fresh (writable) array.

    References
    ----------
    Text below (4) in the paper; Liljebaeck et al. (2013).

    Examples
    --------
    >>> k_matrix(2)
    array([[ 0.5, -0.5],
           [ 0.5, -0.5]])
    """
    n = check_chain("n_links", n_links, dims=2)
    return _k_matrix_cached(n).copy()


def n_links_of(q, n_links: int | None = None, name: str = "q") -> int:
    """Number of links ``N`` of a configuration ``q`` of length ``N + 2``.

    Raises a clear error when ``q`` is too short (fewer than 2 links), is not a vector, or
    (when ``n_links`` is given) does not have length ``n_links + 2``.
    """
    check_text("name", name)
    if n_links is not None:
        n_links = check_int("n_links", n_links, minimum=2)
    if is_symbolic(q):
        length = symbolic_length(name, q)
    else:
        shape = np.shape(as_finite_array(name, q))   # a ragged or non-numeric q is named
        if len(shape) == 0:
            raise ValueError(f"{name} must be a vector (p_x, p_y, theta_1..theta_N), got a scalar")
        length = shape[-1]
    if n_links is not None and length != n_links + 2:
        raise ValueError(
            f"{name} must have length n_links + 2 = {n_links + 2} "
            f"(p_x, p_y and {n_links} link angles), got length {length}"
        )
    if length < 4:
        raise ValueError(
            f"{name} must have length N + 2 with N >= 2 links (p_x, p_y, theta_1..theta_N), "
            f"got length {length}"
        )
    return length - 2


def _split(q, name: str, n_links: int | None):
    """Return (px, py, theta, symbolic?) for a numpy or CasADi configuration."""
    if isinstance(q, ca.DM):
        q = np.asarray(q).ravel()
    n = n_links_of(q, n_links, name)
    if is_symbolic(q):
        if q.shape[0] == 1:
            q = q.T
        return q[0], q[1], q[2:], True
    q = as_finite_array(name, q, last_dim=n + 2)
    return q[..., 0], q[..., 1], q[..., 2:], False


def relative_angles(theta):
    """Joint (relative link) angles ``phi = D theta``, ``phi_i = theta_i - theta_{i+1}``.

    Parameters
    ----------
    theta : array_like, shape (..., N), or CasADi vector
        Absolute link angles [rad].

    Returns
    -------
    phi : ndarray, shape (..., N-1), or CasADi vector
        Joint angles [rad]; the constraint (11c) bounds these.

    References
    ----------
    Section 2.1 and (11c) in the paper.

    Examples
    --------
    >>> relative_angles([0.3, 0.1, 0.0])
    array([0.2, 0.1])
    """
    if isinstance(theta, ca.DM):
        theta = np.asarray(theta).ravel()
    if is_symbolic(theta):
        n = symbolic_length("theta", theta)
        if n < 2:
            raise ValueError("theta must have at least 2 link angles")
        theta = theta if theta.shape[1] == 1 else theta.T
        return theta[:-1] - theta[1:]
    theta = as_finite_array("theta", theta)
    if theta.ndim == 0 or theta.shape[-1] < 2:
        raise ValueError(f"theta must have at least 2 link angles along its last axis, "
                         f"got shape {theta.shape}")
    return theta[..., :-1] - theta[..., 1:]


@renamed(l="half_length")
def link_positions(q, half_length, n_links: int | None = None):
    """Positions of the link centres, (4) in the paper.

    ``X = -l K^T cos(theta) + e p_x``, ``Y = -l K^T sin(theta) + e p_y``.

    Parameters
    ----------
    q : array_like, shape (..., N+2), or CasADi SX/MX vector of length N+2
        Configuration ``(p_x, p_y, theta_1, ..., theta_N)`` [m, m, rad...].
    half_length : float
        l [m], half the length of one link, ``l > 0``.
    n_links : int, optional
        If given, ``q`` must have length ``n_links + 2``.

    Returns
    -------
    X, Y : ndarray, shape (..., N), or CasADi column vectors (N x 1)
        Link centres [m], tail (index 0) to head (index N-1).

    Raises
    ------
    ValueError, TypeError
        For ``half_length <= 0``, fewer than two links, a wrong length or non-finite values.

    References
    ----------
    (4) in the paper; Liljebaeck et al. (2013).

    Examples
    --------
    A straight robot along x: the centres are spaced by ``2 l`` around ``p``.

    >>> X, Y = link_positions([0.0, 0.0, 0.0, 0.0, 0.0], half_length=0.5)
    >>> X.round(12), Y.round(12)
    (array([-1.,  0.,  1.]), array([0., 0., 0.]))
    """
    l = check_length("half_length", half_length)
    px, py, theta, symbolic = _split(q, "q", n_links)
    n = n_links_of(q if not isinstance(q, ca.DM) else np.asarray(q).ravel())
    K = _k_matrix_cached(n)
    if symbolic:
        Kt = ca.DM(K.T)
        X = -l * ca.mtimes(Kt, ca.cos(theta)) + px
        Y = -l * ca.mtimes(Kt, ca.sin(theta)) + py
        return X, Y
    # -l K^T c as a row-vector product over the batch: (c @ K)_i = sum_j c_j K_ji
    X = -l * (np.cos(theta) @ K) + px[..., None]
    Y = -l * (np.sin(theta) @ K) + py[..., None]
    return X, Y


@renamed(l="half_length")
def link_velocities(q, qdot, half_length, n_links: int | None = None):
    """Linear velocities of the link centres, (5) in the paper.

    ``Xdot = l K^T S(theta) thetadot + e pdot_x``, ``Ydot = -l K^T C(theta) thetadot + e pdot_y``,
    the time derivative of (4).

    Parameters
    ----------
    q : array_like, shape (..., N+2), or CasADi vector
        Configuration ``(p_x, p_y, theta_1..theta_N)``.
    qdot : array_like, shape (..., N+2), or CasADi vector
        Configuration velocity ``(pdot_x, pdot_y, thetadot_1..thetadot_N)`` [m/s, rad/s].
    half_length : float
        l [m], half the length of one link, ``l > 0``.
    n_links : int, optional
        If given, ``q`` and ``qdot`` must have length ``n_links + 2``.

    Returns
    -------
    Xdot, Ydot : ndarray, shape (..., N), or CasADi column vectors
        Link centre velocities [m/s].

    References
    ----------
    (5) in the paper.

    Examples
    --------
    Turning a straight two-link robot about its centre of mass at 1 rad/s:

    >>> Xd, Yd = link_velocities([0, 0, 0, 0], [0, 0, 1.0, 1.0], half_length=0.5)
    >>> Xd.round(12), Yd.round(12)
    (array([0., 0.]), array([-0.5,  0.5]))
    """
    l = check_length("half_length", half_length)
    px, py, theta, sym_q = _split(q, "q", n_links)
    n = theta.shape[0] if sym_q else theta.shape[-1]
    dpx, dpy, dtheta, sym_qd = _split(qdot, "qdot", None)
    n_qd = dtheta.shape[0] if sym_qd else dtheta.shape[-1]
    if n_qd != n:
        raise ValueError(
            f"qdot must have the same length as q, N + 2 = {n + 2} (pdot_x, pdot_y and {n} "
            f"link angle rates), got length {n_qd + 2}"
        )
    if sym_q and sym_qd and type(theta) is not type(dtheta):
        raise TypeError(
            "q and qdot must be CasADi expressions of the same kind (both SX or both MX), "
            f"got {type(theta).__name__} and {type(dtheta).__name__}"
        )
    if sym_q != sym_qd and (dtheta if sym_q else theta).ndim > 1:
        raise ValueError(
            "with a CasADi q or qdot, the other one must be a single configuration "
            "(a vector of length N + 2), not a batch"
        )
    if not (sym_q or sym_qd):
        try:
            np.broadcast_shapes(theta.shape[:-1], dtheta.shape[:-1])
        except ValueError:
            raise ValueError(
                f"the batch shapes of q {theta.shape[:-1]} and qdot {dtheta.shape[:-1]} "
                "do not broadcast"
            ) from None
    K = _k_matrix_cached(n)
    if sym_q or sym_qd:
        Kt = ca.DM(K.T)
        Xd = l * ca.mtimes(Kt, ca.sin(theta) * dtheta) + dpx
        Yd = -l * ca.mtimes(Kt, ca.cos(theta) * dtheta) + dpy
        return Xd, Yd
    Xd = l * ((np.sin(theta) * dtheta) @ K) + dpx[..., None]
    Yd = -l * ((np.cos(theta) * dtheta) @ K) + dpy[..., None]
    return Xd, Yd


@renamed(l="half_length")
def link_ends(q, half_length, n_links: int | None = None):
    """Tail-side and head-side end points of every link, for drawing and for Remark 1.

    Link ``i`` runs from ``(X_i - l cos theta_i, Y_i - l sin theta_i)`` to
    ``(X_i + l cos theta_i, Y_i + l sin theta_i)``; consecutive links meet at their ends.

    Returns
    -------
    (Xt, Yt), (Xh, Yh) : tuples of ndarrays, shape (..., N), or CasADi vectors
        Tail-side ends and head-side ends [m].

    Examples
    --------
    >>> (Xt, Yt), (Xh, Yh) = link_ends([0, 0, 0, 0], half_length=0.5)
    >>> Xt.round(12), Xh.round(12)
    (array([-1.,  0.]), array([0., 1.]))
    """
    l = check_length("half_length", half_length)
    X, Y = link_positions(q, l, n_links)
    _, _, theta, symbolic = _split(q, "q", n_links)
    cos, sin = (ca.cos, ca.sin) if symbolic else (np.cos, np.sin)
    return (X - l * cos(theta), Y - l * sin(theta)), (X + l * cos(theta), Y + l * sin(theta))


@renamed(l="half_length")
def head_position(q, half_length, n_links: int | None = None):
    """Position ``p_N = (X_N, Y_N)`` of the head link's centre (last entries of (4)).

    Returns
    -------
    x, y : floats or ndarrays of the batch shape, or CasADi scalars
    """
    X, Y = link_positions(q, half_length, n_links)
    if is_symbolic(X):
        return X[-1], Y[-1]
    return X[..., -1], Y[..., -1]


@renamed(l="half_length")
def head_velocity(q, qdot, half_length, n_links: int | None = None):
    """Velocity ``pdot_N = (Xdot_N, Ydot_N)`` of the head link (last entries of (5)).

    The MPC's head-velocity term in (12a) compares this with the guidance vector (9).
    """
    Xd, Yd = link_velocities(q, qdot, half_length, n_links)
    if is_symbolic(Xd):
        return Xd[-1], Yd[-1]
    return Xd[..., -1], Yd[..., -1]
