"""The robot's clearance from obstacles along the motion between two samples (beyond the
paper).

Between two samples the kinematic model (3) with the input held and a constant current moves
the configuration on a straight line, ``q(t) = q_a + t (q_b - q_a)``, ``t`` in [0, 1]. Every
point of a link then moves on a known curve, and the clearance along the whole motion can be
bounded from the two samples (the book, chapter *Threading a cluttered corridor*, proves it),
from the exact clearance at a sample of :mod:`snaketutor.obstacles`:

- :func:`link_end_weights` and :func:`rotation_bound`: how far a point of a link can leave
  the chord of its own motion, ``delta = (1/8) sum_k gamma_ik (Delta theta_k)^2``, from the
  link ends of (4);
- :func:`motion_constraints`: the smooth rows that guarantee the margin along the motion
  (the MPC's constraints), with their defaults :data:`OBSTACLE_SUBDIVISIONS`,
  :data:`MAX_SUBDIVISIONS` and :data:`TRAVEL_SMOOTHING`;
- :func:`interval_clearance_bound`: a lower bound of each link's clearance along the motion;
- :func:`interval_clearances` and :func:`motion_clearance`: the clearance along a recorded
  motion, by branch and bound on that bound, within a stated tolerance of the true minimum
  (:data:`MOTION_TOLERANCE`, :data:`MOTION_PIECES`);
- :func:`obstacle_metrics`: a recorded run's clearance, along the motion and at the samples.

References
----------
Fig. 1 and (3), (4) of the paper; Liljebaeck et al. (2013), *Snake Robots*, ch. 2 (link ends).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ._validation import (
    as_finite_array,
    check_int,
    check_length,
    check_limit,
    check_real,
    is_symbolic,
)
from .kinematics import k_matrix, link_ends, n_links_of
from .obstacles import check_margin, check_obstacles, clearance, link_distances_squared

__all__ = ["OBSTACLE_SUBDIVISIONS", "TRAVEL_SMOOTHING", "MOTION_TOLERANCE", "MOTION_PIECES",
           "MAX_SUBDIVISIONS", "link_end_weights", "rotation_bound", "motion_constraints",
           "interval_clearance_bound", "interval_clearances", "motion_clearance",
           "obstacle_metrics"]


OBSTACLE_SUBDIVISIONS = 1
"""s, the pieces into which :func:`motion_constraints` cuts each interval of the MPC's
horizon by default (ours: chosen by measurement, see the chapter *Threading a cluttered
corridor*)."""

MAX_SUBDIVISIONS = 32
"""The most pieces :func:`motion_constraints` (and the MPC's ``obstacle_subdivisions``) cut an
interval into: the rows and the build time grow linearly with them, and beyond a few pieces
the bound no longer moves (the chapter *Threading a cluttered corridor* measures s = 1, 2)."""

TRAVEL_SMOOTHING = 1e-5
"""epsilon [m^2] of the smooth maximum of a link's two end travels in
:func:`motion_constraints`, ``(L_t^2 + L_h^2) / 2 + sqrt(((L_t^2 - L_h^2) / 2)^2 + eps^2)``,
which exceeds ``max(L_t^2, L_h^2)`` by at most eps (ours: a distance of about 0.01 mm)."""

MOTION_TOLERANCE = 1e-9
"""[m] how far :func:`motion_clearance` may be below the true smallest clearance along a
motion (it is never above it, up to rounding), unless the piece budget
:data:`MOTION_PIECES` runs out first."""

MOTION_PIECES = 1024
"""The most pieces :func:`interval_clearances` keeps open in one interval. Near a link that
passes over a disc's centre the distance behaves like ``|x|`` and both bounds close only
linearly in the piece length (a tolerance of 1e-9 m would take some 10^9 pieces); an interval
that reaches this many is closed with its guaranteed lower bound, then at most a few tenths of
a millimetre below the minimum, where the link overlaps the disc by nearly its radius."""


def _end_coefficients(n: int, l: float):
    """``(c_tail, c_head)``, each (N, N): link i's tail-side end is
    ``p + sum_k c_tail[i, k] (cos theta_k, sin theta_k)`` and its head-side end likewise, by
    (4): ``X_i = p_x - l sum_k K_ki cos theta_k`` and the ends ``X_i -+ l cos theta_i``."""
    Kt = k_matrix(n).T
    eye = np.eye(n)
    return -l * (Kt + eye), -l * (Kt - eye)


def link_end_weights(n_links: int, half_length: float) -> np.ndarray:
    """``gamma[i, k] = max(|c_tail[i, k]|, |c_head[i, k]|)`` [m], shape (N, N): the weight of
    link k's angle in the position of link i's points.

    Every point of link i is ``p + sum_k c_k (cos theta_k, sin theta_k)`` with ``c_k`` between
    the coefficients of its two ends (forward kinematics (4)), so ``|c_k| <= gamma[i, k]``.

    Examples
    --------
    Two links of length 1: the tail link's outer end is ``p - 0.75 e_1 - 0.25 e_2``:

    >>> link_end_weights(2, 0.5)
    array([[0.75, 0.25],
           [0.25, 0.75]])
    """
    n = check_limit("max_links", "n_links", check_int("n_links", n_links, minimum=2))
    l = check_length("half_length", half_length)
    tail, head = _end_coefficients(n, l)
    gamma = np.maximum(np.abs(tail), np.abs(head))
    return np.where(gamma < 1e-14 * l, 0.0, gamma)


def rotation_bound(qa, qb, half_length, n_links: int | None = None):
    """How far any point of each link can leave the chord of its own motion.

    Along ``q(t) = q_a + t (q_b - q_a)``, ``t`` in [0, 1], a point of link i moves as
    ``w(t) = p(t) + sum_k c_k (cos theta_k(t), sin theta_k(t))``: ``p`` and every
    ``theta_k`` are linear in t. Its distance from the chord point
    ``(1 - t) w(0) + t w(1)`` is at most ``4 t (1 - t) delta_i <= delta_i`` with

    .. math::

        \\delta_i = \\frac{1}{8} \\sum_k \\gamma_{ik}\\, (\\theta_{k}(1) - \\theta_k(0))^2,

    :func:`link_end_weights`' gamma (the second derivative of ``w`` is bounded by
    ``sum_k |c_k| (Delta theta_k)^2``, and a function that vanishes at both ends of [0, 1]
    is at most ``t (1 - t) / 2`` times its second derivative's bound).

    Parameters
    ----------
    qa, qb : array_like, shape (..., N+2), or CasADi vectors
        The configurations at the start and the end of the motion.
    half_length : float
        l [m].

    Returns
    -------
    ndarray, shape (..., N) [m], or a CasADi column of N entries.

    Examples
    --------
    The second of two links turns by 0.4 rad about the fixed centre of mass, which moves the
    first link's points too:

    >>> qa, qb = np.zeros(4), np.array([0.0, 0.0, 0.0, 0.4])
    >>> rotation_bound(qa, qb, 0.5).round(6)
    array([0.005, 0.015])
    """
    l = check_length("half_length", half_length)
    symbolic = is_symbolic(qa, qb)
    if symbolic:
        n = n_links_of(qa, n_links, "qa")
        n_links_of(qb, n, "qb")
        dth = qb[2:] - qa[2:]
        return ca.mtimes(ca.DM(link_end_weights(n, l)), dth * dth) / 8.0
    qa, qb, n = _motion_ends(qa, qb, n_links)
    dth = qb[..., 2:] - qa[..., 2:]
    return (dth * dth) @ link_end_weights(n, l).T / 8.0


def _smooth_max(x, y, sqrt):
    """``(x + y) / 2 + sqrt(((x - y) / 2)^2 + eps^2)``: at least ``max(x, y)``, at most
    ``eps`` (:data:`TRAVEL_SMOOTHING`) above it, smooth everywhere."""
    return 0.5 * (x + y) + sqrt(0.25 * (x - y) ** 2 + TRAVEL_SMOOTHING ** 2)


def _motion_ends(qa, qb, n_links):
    """``qa`` and ``qb`` as float arrays of one broadcast shape (..., N+2), and N; errors name
    the argument."""
    qa = as_finite_array("qa", qa)
    n = n_links_of(qa, n_links, "qa")
    qb = as_finite_array("qb", qb, last_dim=n + 2)
    try:
        qa, qb = np.broadcast_arrays(qa, qb)
    except ValueError:
        raise ValueError(f"qa and qb must have shapes that broadcast together, got "
                         f"{qa.shape} and {qb.shape}") from None
    return qa, qb, n


def _end_travel_squared(qa, qb, l, n_links):
    """Squared travel of every link's tail-side and head-side end from ``qa`` to ``qb``."""
    (axa, aya), (bxa, bya) = link_ends(qa, l, n_links)
    (axb, ayb), (bxb, byb) = link_ends(qb, l, n_links)
    tail = (axb - axa) ** 2 + (ayb - aya) ** 2
    head = (bxb - bxa) ** 2 + (byb - bya) ** 2
    return tail, head


def motion_constraints(qa, qb, obstacles, half_length, margin: float = 0.0,
                       n_links: int | None = None, subdivisions: int = OBSTACLE_SUBDIVISIONS):
    """Rows whose nonnegativity keeps every link ``margin`` clear of every disc along the
    whole straight motion from ``qa`` to ``qb`` (not only at its ends).

    The motion is cut into ``subdivisions`` equal pieces, whose ends ``q_0 = qa, ...,
    q_s = qb`` are configurations of the motion itself. With ``rho = r + margin``,
    ``a = d(q_i)^2 - rho^2`` and ``b = d(q_{i+1})^2 - rho^2`` (``d`` the distance from the
    disc's centre to the link's segment), ``L_t, L_h`` the travels of the link's tail-side and
    head-side ends over the piece and ``delta`` of :func:`rotation_bound` over it, the rows of
    disc k, piece i and link are

    - ``b >= 0``: the piece's end clears the disc by the margin
      (:func:`~snaketutor.obstacles.clearance_constraints` at ``q_{i+1}``);
    - ``a + b - L^2 - 4 delta (2 rho + delta) >= 0`` with ``L^2`` the smooth maximum
      ``(L_t^2 + L_h^2) / 2 + sqrt(((L_t^2 - L_h^2) / 2)^2 + eps^2)`` of the two travels
      (``eps`` = :data:`TRAVEL_SMOOTHING`): at least the larger travel, which is what the
      proof needs, and one smooth row where two rows ``L_t^2`` and ``L_h^2`` would coincide
      for a link that does not turn.

    With ``a >= 0`` at the start (the previous interval's row) every point of the link stays
    at least ``rho`` from the centre for all t in [0, 1]; from a start inside the margin
    (``a < 0``) no point comes closer than the start's distance ``d(q_a)``. The proof is in
    the chapter *Threading a cluttered corridor*. More pieces tighten the bound (its
    conservatism shrinks with the square of a piece's length) at the price of more rows.

    Parameters
    ----------
    qa, qb : array_like, shape (..., N+2), or CasADi vectors
    obstacles : sequence of Disc
    half_length : float
        l [m].
    margin : float or CasADi scalar
        [m] >= 0 (a CasADi expression with CasADi configurations: the MPC's margin plus a
        tightening that is a parameter of the solve).
    subdivisions : int
        s >= 1, the number of pieces.

    Returns
    -------
    ndarray, shape (..., n_obstacles, s, 2, N) [m^2]: per disc and piece the rows (end sample,
    motion), links tail to head; or a CasADi column in that order.

    Examples
    --------
    A two-link robot sliding 0.2 m along x past a disc 1 m above it, without turning:

    >>> qa, qb = np.zeros(4), np.array([0.2, 0.0, 0.0, 0.0])
    >>> from snaketutor.obstacles import Disc
    >>> c = motion_constraints(qa, qb, [Disc((0.0, 1.0), 0.5)], 0.5, margin=0.1)
    >>> c.shape, c.round(4)[0, 0]
    ((1, 1, 2, 2), array([[0.64, 0.68],
           [1.24, 1.28]]))
    """
    obs = check_obstacles("obstacles", obstacles)
    l = check_length("half_length", half_length)
    m = check_margin(margin)
    pieces = check_int("subdivisions", subdivisions, minimum=1, maximum=MAX_SUBDIVISIONS)
    symbolic = is_symbolic(qa, qb)
    if not symbolic:
        if is_symbolic(m):
            raise TypeError("margin may be a CasADi expression only with CasADi "
                            "configurations")
        qa, qb, n_links = _motion_ends(qa, qb, n_links)
    else:
        n_links = n_links_of(qa, n_links, "qa")
        n_links_of(qb, n_links, "qb")
    ends = [qa + (i / pieces) * (qb - qa) for i in range(1, pieces)]
    ends = [qa, *ends, qb]
    d2 = [link_distances_squared(q, obs, l, n_links) for q in ends]
    travel = [_end_travel_squared(ends[i], ends[i + 1], l, n_links) for i in range(pieces)]
    delta = [rotation_bound(ends[i], ends[i + 1], l, n_links) for i in range(pieces)]
    if symbolic:
        if not obs:
            return ca.SX(0, 1)
        n = n_links
        rows = []
        for k, o in enumerate(obs):
            rho = o.radius + m
            for i in range(pieces):
                a = d2[i][k * n:(k + 1) * n] - rho ** 2
                b = d2[i + 1][k * n:(k + 1) * n] - rho ** 2
                turn = 4.0 * delta[i] * (2.0 * rho + delta[i])
                rows += [b, a + b - _smooth_max(*travel[i], ca.sqrt) - turn]
        return ca.vertcat(*rows)
    rho = np.array([o.radius for o in obs])[:, None] + m                # (n_obs, 1)
    out = []
    for i in range(pieces):
        a, b = d2[i] - rho ** 2, d2[i + 1] - rho ** 2
        dl = delta[i][..., None, :]
        turn = 4.0 * dl * (2.0 * rho + dl)
        L2 = _smooth_max(*travel[i], np.sqrt)[..., None, :]
        out.append(np.stack([b, a + b - L2 - turn], axis=-2))
    return np.stack(out, axis=-3)


def _quadratic_min(c0, c1, c2, lo, hi):
    """The smallest value of ``c0 + c1 t + c2 t^2`` over ``lo <= t <= hi`` (``inf`` where the
    interval is empty), elementwise."""
    def at(t):
        return c0 + t * (c1 + t * c2)
    out = np.minimum(at(lo), at(hi))
    vertex = -c1 / (2.0 * np.where(c2 > 0, c2, 1.0))
    inside = (c2 > 0) & (vertex > lo) & (vertex < hi)
    out = np.where(inside, np.minimum(out, at(np.clip(vertex, lo, hi))), out)
    return np.where(lo <= hi, out, np.inf)


def interval_clearance_bound(qa, qb, obstacles, half_length, n_links: int | None = None):
    """A lower bound of each link's clearance from each disc along the straight motion from
    ``qa`` to ``qb`` (t in [0, 1]), exact for a motion without turning.

    A point of the link moves within ``delta`` (:func:`rotation_bound`) of the chord between
    its two positions ``w_a, w_b``, and on a chord ``|w(t) - o|^2 = (1 - t) |w_a - o|^2 +
    t |w_b - o|^2 - t (1 - t) |w_b - w_a|^2``. The point's travel is at most ``L``, the larger
    of the link's two ends', so every point is at least ``sqrt(h) - delta`` from the centre,

    .. math::

        h = \\min_{t,\\,\\lambda \\in [0, 1]} \\Big((1 - t)\\,|w_a(\\lambda) - o|^2
            + t\\,|w_b(\\lambda) - o|^2 - t (1 - t) L^2\\Big),

    with ``lambda`` the point's place along the link. For each t the bracket is a quadratic in
    lambda, smallest at an end of the link or at the foot of the perpendicular on its line;
    each of the three is a quadratic in t, minimised in closed form (the foot only where it
    lies on the link). Without turning ``L`` is every point's travel and ``delta = 0``: the
    bound is the clearance itself. The bound minus the radius is returned; with turning it
    approaches the true clearance as the motion is cut into shorter pieces (the gap shrinks
    with the square of their length).

    Returns
    -------
    ndarray, shape (..., n_obstacles, N) [m].

    Examples
    --------
    The robot slides 0.2 m along itself, 1 m below a disc's centre: the links cover the foot
    of the perpendicular throughout, and the bound is the true clearance, 0.5 m:

    >>> qa, qb = np.array([-0.1, 0.0, 0.0, 0.0]), np.array([0.1, 0.0, 0.0, 0.0])
    >>> from snaketutor.obstacles import Disc
    >>> interval_clearance_bound(qa, qb, [Disc((0.0, 1.0), 0.5)], 0.5).round(6)
    array([[0.5, 0.5]])
    """
    obs = check_obstacles("obstacles", obstacles)
    l = check_length("half_length", half_length)
    if is_symbolic(qa, qb):
        raise TypeError("interval_clearance_bound is numpy only; the MPC's smooth rows are "
                        "motion_constraints")
    qa, qb, n = _motion_ends(qa, qb, n_links)
    batch = qa.shape[:-1] + (len(obs), n)
    if not obs:
        return np.zeros(batch)
    (axa, aya), (bxa, bya) = (tuple(v[..., None, :] for v in end) for end in link_ends(qa, l))
    (axb, ayb), (bxb, byb) = (tuple(v[..., None, :] for v in end) for end in link_ends(qb, l))
    tail, head = _end_travel_squared(qa, qb, l, n)
    L2 = np.broadcast_to(np.maximum(tail, head)[..., None, :], batch)
    c = np.array([o.center for o in obs])
    cx, cy = c[:, 0, None], c[:, 1, None]
    # |w(lambda) - o|^2 = alpha + 2 beta lambda + 4 l^2 lambda^2 at either end of the motion
    alpha_a = (axa - cx) ** 2 + (aya - cy) ** 2
    alpha_b = (axb - cx) ** 2 + (ayb - cy) ** 2
    beta_a = (axa - cx) * (bxa - axa) + (aya - cy) * (bya - aya)
    beta_b = (axb - cx) * (bxb - axb) + (ayb - cy) * (byb - ayb)
    gamma = 4.0 * l * l
    dalpha, dbeta = alpha_b - alpha_a, beta_b - beta_a
    zero, one = np.zeros(batch), np.ones(batch)
    # lambda = 0 and lambda = 1 (the link's ends): quadratics in t
    at_tail = _quadratic_min(alpha_a, dalpha - L2, L2, zero, one)
    at_head = _quadratic_min(alpha_a + 2 * beta_a + gamma, dalpha + 2 * dbeta - L2, L2,
                             zero, one)
    # the foot of the perpendicular, lambda = -beta / gamma, where it is on the link:
    # -gamma <= beta_a + t dbeta <= 0
    moving = dbeta != 0
    step = np.where(moving, dbeta, 1.0)
    t1, t2 = (-gamma - beta_a) / step, -beta_a / step
    on_link = (beta_a >= -gamma) & (beta_a <= 0)
    lo = np.where(moving, np.minimum(t1, t2), np.where(on_link, 0.0, 1.0))
    hi = np.where(moving, np.maximum(t1, t2), np.where(on_link, 1.0, 0.0))
    lo, hi = np.maximum(lo, 0.0), np.minimum(hi, 1.0)
    at_foot = _quadratic_min(alpha_a - beta_a ** 2 / gamma,
                             dalpha - 2 * beta_a * dbeta / gamma - L2,
                             L2 - dbeta ** 2 / gamma, lo, hi)
    h = np.minimum(np.minimum(at_tail, at_head), at_foot)
    delta = rotation_bound(qa, qb, l, n)[..., None, :]
    radius = np.array([o.radius for o in obs])[:, None]
    return np.sqrt(np.maximum(h, 0.0)) - delta - radius


def interval_clearances(q, obstacles, half_length, n_links: int | None = None, *,
                        tol: float = MOTION_TOLERANCE,
                        max_pieces: int = MOTION_PIECES) -> np.ndarray:
    """The smallest clearance over each interval of the motion through the rows of ``q``.

    Between ``q[k]`` and ``q[k + 1]`` the configuration is taken to move on a straight line
    (the kinematic model (3) with the input held and a constant current: exactly what it
    does). Branch and bound: each interval's smallest exact clearance at the points evaluated
    so far (:func:`~snaketutor.obstacles.clearance`) is an upper bound of its minimum; every
    piece of the interval whose :func:`interval_clearance_bound` is not within ``tol`` of it
    is halved, until none is left or the interval has ``max_pieces`` open. The result is a
    lower bound of each interval's minimum and at most ``tol`` below it (up to rounding)
    unless the budget ran out (:data:`MOTION_PIECES`: only where a link passes close over a
    disc's centre).

    Parameters
    ----------
    q : array_like, shape (K+1, N+2)
        Configurations at the samples, K >= 1.
    obstacles : sequence of Disc
    half_length : float
        l [m].
    tol : float
        [m] > 0, default :data:`MOTION_TOLERANCE`.
    max_pieces : int
        >= 2, the most pieces open in one interval, default :data:`MOTION_PIECES`.

    Returns
    -------
    ndarray, shape (K,) [m] (``inf`` without obstacles).

    Examples
    --------
    A straight two-link robot from x = -1 to 1 moves sideways from y = -0.3 to 0.3 past a
    disc ahead of its head: at the samples the head is 0.224 m from the disc, half-way only
    0.1 m:

    >>> q = np.array([[0.0, -0.3, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]])
    >>> from snaketutor.obstacles import Disc
    >>> disc = [Disc((1.3, 0.0), 0.2)]
    >>> clearance(q, disc, 0.5).round(4)
    array([0.2243, 0.2243])
    >>> interval_clearances(q, disc, 0.5).round(6)
    array([0.1])
    """
    obs = check_obstacles("obstacles", obstacles)
    l = check_length("half_length", half_length)
    tol = check_real("tol", tol, positive=True)
    pieces = check_int("max_pieces", max_pieces, minimum=2)
    q = as_finite_array("q", q)
    n = n_links_of(q, n_links, "q")
    if q.ndim != 2 or len(q) < 2:
        raise ValueError(f"q must have shape (K+1, N+2) with K >= 1 intervals, got "
                         f"{q.shape}")
    K = len(q) - 1
    if not obs:
        return np.full(K, np.inf)
    at = clearance(q, obs, l, n)
    upper = np.minimum(at[:-1], at[1:])                   # (K,): values seen so far
    lower = np.full(K, np.inf)
    iv, t0, t1 = np.arange(K), np.zeros(K), np.ones(K)
    start, step = q[:-1], q[1:] - q[:-1]
    for _ in range(64):                                    # 2^-64: far below rounding
        qa = start[iv] + t0[:, None] * step[iv]
        qb = start[iv] + t1[:, None] * step[iv]
        bound = interval_clearance_bound(qa, qb, obs, l, n).min(axis=(-2, -1))
        # closed: within tol of the best value seen, or the interval's budget spent
        done = (bound >= upper[iv] - tol) | (np.bincount(iv, minlength=K)[iv] > pieces // 2)
        np.minimum.at(lower, iv[done], bound[done])
        keep = ~done
        if not keep.any():
            break
        iv, t0, t1 = iv[keep], t0[keep], t1[keep]
        tm = 0.5 * (t0 + t1)
        np.minimum.at(upper, iv, clearance(start[iv] + tm[:, None] * step[iv], obs, l, n))
        iv, t0, t1 = np.r_[iv, iv], np.r_[t0, tm], np.r_[tm, t1]
    else:                                                  # pragma: no cover (rounding)
        np.minimum.at(lower, iv, upper[iv] - tol)
    return np.minimum(lower, upper)


def motion_clearance(q, obstacles, half_length, n_links: int | None = None, *,
                     tol: float = MOTION_TOLERANCE) -> float:
    """The robot's smallest clearance along the whole motion through the samples ``q``.

    The motion between two samples is the straight line of :func:`interval_clearances`; the
    result is at most ``tol`` below the true minimum and never above it (up to rounding). With
    one sample it is that sample's :func:`~snaketutor.obstacles.clearance`.

    Examples
    --------
    >>> q = np.array([[0.0, -0.3, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]])
    >>> from snaketutor.obstacles import Disc
    >>> round(motion_clearance(q, [Disc((1.3, 0.0), 0.2)], 0.5), 6)
    0.1
    """
    q = as_finite_array("q", q)
    if q.ndim == 2 and len(q) == 1:
        return float(clearance(q[0], obstacles, half_length, n_links))
    return float(interval_clearances(q, obstacles, half_length, n_links, tol=tol).min())


def obstacle_metrics(q, obstacles, half_length, *, ticks=None) -> dict:
    """The clearance of a recorded run from an obstacle field (beyond the paper).

    Between two samples the kinematic plant (3), its input held, moves the configuration on a
    straight line when the current is constant over the interval (a constant one, or
    :class:`snaketutor.currents.StepCurrent`, which steps at sample times); along it the
    clearance is computed by :func:`interval_clearances`, at most
    :data:`MOTION_TOLERANCE` below the true minimum. For a current that
    changes within an interval the same straight line between the recorded samples is used.

    Parameters
    ----------
    q : ndarray, shape (K+1, N+2)
        The configurations at the samples.
    obstacles : sequence of Disc
    half_length : float
        l [m].
    ticks : sequence of ndarray, shape (n_c + 1, N+2), optional
        Per interval, the configurations at finer times (a dynamic plant's controller ticks):
        the motion is then taken straight between those.

    Returns
    -------
    dict with ``min_clearance`` [m] along the motion, ``min_sample_clearance`` [m] at the
    samples, ``collision_samples`` (samples with clearance < 0) and ``collision_intervals``
    (intervals along which some link overlaps a disc).
    """
    q = as_finite_array("q", q)
    if q.ndim != 2 or len(q) < 2:
        raise ValueError(f"q must have shape (K+1, N+2) with K >= 1 intervals, got {q.shape}")
    at = clearance(q, obstacles, half_length)
    if ticks is None:
        along = interval_clearances(q, obstacles, half_length)
    else:
        if not isinstance(ticks, (list, tuple, np.ndarray)) or len(ticks) != len(q) - 1:
            raise ValueError(f"ticks must be a sequence of {len(q) - 1} arrays (one per "
                             f"interval, each of shape (n_c + 1, {q.shape[1]})), got "
                             f"{type(ticks).__name__}")
        along = np.empty(len(ticks))
        for k, t in enumerate(ticks):
            t = as_finite_array(f"ticks[{k}]", t)
            if t.ndim != 2 or len(t) < 2 or t.shape[1] != q.shape[1]:
                raise ValueError(f"ticks[{k}] must have shape (n_c + 1, {q.shape[1]}) with "
                                 f"n_c >= 1 and as many columns as q, got {t.shape}")
            along[k] = interval_clearances(t, obstacles, half_length).min()
        along = np.minimum(along, np.minimum(at[:-1], at[1:]))
    return {"min_clearance": float(along.min()), "min_sample_clearance": float(at.min()),
            "collision_samples": int(np.sum(at < 0)),
            "collision_intervals": int(np.sum(along < 0))}
