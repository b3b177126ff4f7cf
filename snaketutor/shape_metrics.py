"""How well does the robot's shape fit the path? The link errors and Remark 1's alternatives.

The paper measures the fit of the robot to the path ``P = {Phi = 0}`` ((6)) by the vector of
*link errors* ``e_p``: the potential ``Phi`` ((8a)) evaluated at the N link centres given by the
forward kinematics (4). Remark 1 of the paper names two alternatives, "the errors at both ends
of each link" and "the area between the link and the path", and says they would make the MPC
problem more complicated and more expensive. This module computes all of them for numpy
configurations, so the book can compare them:

- :func:`link_errors` -- ``e_p``, ``Phi`` at the link centres ((8a) with (4)); numpy or CasADi.
- :func:`link_end_errors` -- ``Phi`` at both ends of every link (Remark 1); numpy or CasADi.
- :func:`normalized_link_errors` -- ``Phi / ||grad Phi||`` at the link centres, the first-order
  signed distance; numpy or CasADi.
- :func:`link_distances` -- the exact signed distance of every link centre from the path
  (numerical: :func:`snaketutor.paths.distance_to_path`); numpy only.
- :func:`link_areas` -- for every link, the integral along the link of the exact distance from
  the path (Remark 1's area); numpy only: it has no closed form.
- :func:`chord_configuration` -- the configuration whose joints all lie on the path (every
  link a chord of it): zero end errors, a reference "fitted" shape.

Configurations are ``q = (p_x, p_y, theta_1..theta_N)`` ((2)), tail link first, ``l`` (the
keyword ``half_length``) is half a link's length (:mod:`snaketutor.kinematics`).

References
----------
(2), (4), (6), (7), (8a) and Remark 1 in the paper.
"""

from __future__ import annotations

import numbers

import casadi as ca
import numpy as np

from ._validation import (
    MAX_MAGNITUDE,
    as_finite_array,
    check_chain,
    check_int,
    check_length,
    check_limit,
    check_resolution,
    holds_bool,
    is_symbolic,
    renamed,
)
from .kinematics import link_ends, link_positions, n_links_of
from .paper import PAPER
from .paths import check_path, distance_to_path

__all__ = [
    "link_errors",
    "link_end_errors",
    "normalized_link_errors",
    "link_distances",
    "link_areas",
    "chord_configuration",
]


# --------------------------------------------------------------------------------------------
# Argument checks
# --------------------------------------------------------------------------------------------

def _check_q(q, n_links, *, numeric_only: bool = False):
    """``q`` as a finite float array of shape (..., N+2) (or a CasADi vector); returns it."""
    if is_symbolic(q):
        if numeric_only:
            raise TypeError(
                "q must be a numpy configuration here: this metric has no closed form, so it "
                "cannot be a CasADi expression (Remark 1 in the paper)"
            )
        n_links_of(q, n_links)
        return q
    if isinstance(q, ca.DM):
        q = np.asarray(q, dtype=float).ravel()
    q = as_finite_array("q", q)
    if q.ndim == 0:
        raise ValueError("q must be a configuration (p_x, p_y, theta_1..theta_N), got a scalar")
    n_links_of(q, n_links)
    return q


def _check_window(window):
    if window is None:
        return None
    try:
        if isinstance(window, (str, bytes)) or np.iscomplexobj(window) or holds_bool(window):
            raise TypeError
        values = tuple(float(v) for v in window)
    except (TypeError, ValueError):
        raise ValueError(
            f"window must be None or (x_min, x_max, y_min, y_max) in metres, got {window!r}"
        ) from None
    if len(values) != 4 or not all(np.isfinite(values)) or \
            max(abs(v) for v in values) > MAX_MAGNITUDE:
        raise ValueError(
            "window must be None or four finite numbers (x_min, x_max, y_min, y_max), "
            f"got {window!r}"
        )
    if not (values[1] > values[0] and values[3] > values[2]):
        raise ValueError(f"window must have x_min < x_max and y_min < y_max, got {window!r}")
    return values


# --------------------------------------------------------------------------------------------
# Closed-form metrics: numpy and CasADi
# --------------------------------------------------------------------------------------------

@renamed(l="half_length")
def link_errors(path, q, half_length, n_links: int | None = None):
    """The link errors ``e_p``: the potential at the link centres, (8a) with (4) in the paper.

    ``e_{p,i} = Phi(X_i, Y_i)`` with ``X = -l K^T cos(theta) + e p_x`` and
    ``Y = -l K^T sin(theta) + e p_y``. This is the shape metric the paper's MPC penalises
    (``e_p^T Q e_p`` in (12a) and (12b)).

    Parameters
    ----------
    path : snaketutor.paths.Path
        The path, the zero level set of ``Phi`` (6).
    q : array_like, shape (..., N+2), or CasADi SX/MX vector of length N+2
        Configuration(s) ``(p_x, p_y, theta_1..theta_N)`` [m, m, rad...].
    half_length : float
        l [m], half the length of one link, ``> 0``.
    n_links : int, optional
        If given, ``q`` must have length ``n_links + 2``.

    Returns
    -------
    ndarray, shape (..., N), or CasADi column vector (N x 1)
        ``Phi`` at the link centres, tail first; in the units of ``Phi`` (metres for a line
        ``y - a x - b``, square metres for a circle ``x^2 + y^2 - R^2``).

    Raises
    ------
    TypeError, ValueError
        For a ``path`` that is not a Path, ``l <= 0``, a ``q`` of the wrong length or with
        non-finite entries.

    References
    ----------
    (4), (8a), (12) and Remark 1 in the paper.

    Examples
    --------
    A straight robot lying 0.1 m above the x-axis (the line ``Phi = y``):

    >>> from snaketutor.paths import Line
    >>> link_errors(Line(0.0), [0.0, 0.1, 0.0, 0.0, 0.0], half_length=0.2).round(12)
    array([0.1, 0.1, 0.1])
    """
    check_path(path)
    q = _check_q(q, n_links)
    X, Y = link_positions(q, half_length, n_links)          # (4)
    return path.phi(X, Y)                          # (8a) at every link centre


@renamed(l="half_length")
def link_end_errors(path, q, half_length, n_links: int | None = None):
    """The potential at both ends of every link, Remark 1's first alternative to ``e_p``.

    Link ``i`` runs from ``(X_i - l cos theta_i, Y_i - l sin theta_i)`` (its tail-side end) to
    ``(X_i + l cos theta_i, Y_i + l sin theta_i)`` (its head-side end), with the centres
    ``X_i, Y_i`` of (4). Consecutive links share a joint, so the head-side end of link ``i`` is
    the tail-side end of link ``i + 1``: the ``2 N`` values hold ``N + 1`` distinct points.

    Parameters
    ----------
    path : snaketutor.paths.Path
    q : array_like, shape (..., N+2), or CasADi SX/MX vector of length N+2
        Configuration(s) [m, m, rad...].
    half_length : float
        l [m], half the length of one link, ``> 0``.
    n_links : int, optional
        If given, ``q`` must have length ``n_links + 2``.

    Returns
    -------
    tail, head : ndarrays, shape (..., N), or CasADi column vectors
        ``Phi`` at the tail-side and the head-side end of every link.

    References
    ----------
    Remark 1, (4) and (8a) in the paper.

    Examples
    --------
    A straight two-link robot through the origin, tilted by 0.1 rad: on the line ``Phi = y``
    the joint (the origin) has error 0 and the free ends ``-+ 2 l sin(0.1)``, here ``l = 0.5`` m.

    >>> import numpy as np
    >>> from snaketutor.paths import Line
    >>> tail, head = link_end_errors(Line(0.0), [0.0, 0.0, 0.1, 0.1], half_length=0.5)
    >>> np.allclose(tail, [-np.sin(0.1), 0.0]), np.allclose(head, [0.0, np.sin(0.1)])
    (True, True)
    """
    check_path(path)
    q = _check_q(q, n_links)
    (xt, yt), (xh, yh) = link_ends(q, half_length, n_links)
    return path.phi(xt, yt), path.phi(xh, yh)


@renamed(l="half_length")
def normalized_link_errors(path, q, half_length, n_links: int | None = None):
    """``Phi / ||grad Phi||`` at the link centres: the first-order signed distance to the path.

    Near the path, ``Phi(xi) ~ grad Phi^T (xi - xi*)`` for the nearest path point ``xi*``, so
    ``Phi / ||grad Phi||`` approximates the signed distance; it is exact for a straight line
    and is the classical correction of a potential towards a distance. It stays a closed-form
    expression (an MPC could use it), at the price of a square root and a division. Not used
    by the paper; Remark 1 motivates comparing it.

    Parameters
    ----------
    path : snaketutor.paths.Path
        Its gradient (7) must not vanish at the link centres.
    q : array_like, shape (..., N+2), or CasADi SX/MX vector of length N+2
    half_length : float
        l [m], half the length of one link, ``> 0``.
    n_links : int, optional

    Returns
    -------
    ndarray, shape (..., N), or CasADi column vector
        Approximate signed distances [m].

    Raises
    ------
    ValueError
        (numpy) If ``grad Phi`` vanishes at a link centre.

    References
    ----------
    (4), (7) and (8a) in the paper.

    Examples
    --------
    On the unit circle, link centres at radius ``r = 1.9`` and ``2.1``: ``(r^2 - 1) / (2 r)``
    instead of the distances 0.9 and 1.1.

    >>> from snaketutor.paths import Circle
    >>> normalized_link_errors(Circle(1.0), [2.0, 0.0, 0.0, 0.0], half_length=0.1).round(4)
    array([0.6868, 0.8119])
    """
    check_path(path)
    q = _check_q(q, n_links)
    X, Y = link_positions(q, half_length, n_links)
    phi, gx, gy = path.phi_and_grad(X, Y)
    if is_symbolic(phi):
        return phi / ca.sqrt(gx * gx + gy * gy)
    norm = np.hypot(gx, gy)
    if np.any(norm == 0.0):
        raise ValueError(
            "grad Phi vanishes at a link centre: Phi / ||grad Phi|| is undefined there")
    return phi / norm


# --------------------------------------------------------------------------------------------
# Metrics built on the exact distance: numpy only
# --------------------------------------------------------------------------------------------

def _distances(path, px, py, window, resolution):
    """Exact unsigned distances of the points (px, py) to the path.

    With ``window=None`` the search window is the points' bounding box grown by a margin, and
    the result is accepted only when every distance is at most the distance to the window's
    edge: any path point outside the window is farther than that edge, so the distance found
    inside is then the global one. Otherwise the margin doubles (at most 8 times).
    """
    if window is not None:
        return distance_to_path(path, px, py, window=window, resolution=resolution)
    lo = np.array([px.min(), py.min()])
    hi = np.array([px.max(), py.max()])
    margin = max(1.0, float(np.max(hi - lo)))
    for _ in range(8):
        win = (lo[0] - margin, hi[0] + margin, lo[1] - margin, hi[1] + margin)
        try:
            d = distance_to_path(path, px, py, window=win, resolution=resolution)
        except ValueError:            # no point of the path inside this window yet
            margin *= 2.0
            continue
        to_edge = np.minimum.reduce([px - win[0], win[1] - px, py - win[2], win[3] - py])
        if np.all(d <= to_edge):
            return d
        margin *= 2.0
    raise ValueError(
        f"the path has no point within {margin / 2:.3g} m of the robot (searched a window grown "
        "8 times); pass window=(x_min, x_max, y_min, y_max) to say where to look"
    )


def _check_resolution(resolution):
    if (isinstance(resolution, bool) or not isinstance(resolution, numbers.Integral)
            or resolution < 10):
        raise ValueError(f"resolution must be an integer >= 10, got {resolution!r}")
    return check_resolution("resolution", int(resolution), minimum=10)


@renamed(l="half_length")
def link_distances(path, q, half_length, n_links: int | None = None, *, window=None,
                   resolution: int = 400):
    """The exact signed distance of every link centre from the path, computed numerically.

    The magnitude is the Euclidean distance from the link centre (4) to the nearest point of
    ``P = {Phi = 0}`` (:func:`snaketutor.paths.distance_to_path`: marching squares on a grid,
    then Newton's method on the foot point, to machine precision where it converges); the sign
    is that of ``Phi`` ((8a)). This is what the paper chose *not* to put in the MPC: it has no
    closed form in ``q``.

    Parameters
    ----------
    path : snaketutor.paths.Path
    q : array_like, shape (..., N+2)
        Configuration(s) [m, m, rad...] (numpy only).
    half_length : float
        l [m], half the length of one link, ``> 0``.
    n_links : int, optional
    window : (x_min, x_max, y_min, y_max) or None
        Where to look for the path [m]. None: around the robot, grown until the result is
        provably the global nearest distance (see Notes).
    resolution : int, default 400
        Grid points per axis for tracing the path.

    Returns
    -------
    ndarray, shape (..., N)
        Signed distances [m].

    Notes
    -----
    With ``window=None`` a distance is accepted only if it does not exceed the distance from
    the point to the edge of the search window (any path point outside the window is farther
    than the edge), so the nearest path point cannot lie outside the window.

    References
    ----------
    (4), (8a) and Remark 1 in the paper (distances versus potentials, Section 3.3).

    Examples
    --------
    On the unit circle the distance of a point at radius ``r`` is ``r - 1``; link centres at
    ``r = 1.9`` and ``2.1``:

    >>> from snaketutor.paths import Circle
    >>> link_distances(Circle(1.0), [2.0, 0.0, 0.0, 0.0], half_length=0.1).round(12)
    array([0.9, 1.1])
    """
    check_path(path)
    q = _check_q(q, n_links, numeric_only=True)
    window = _check_window(window)
    resolution = _check_resolution(resolution)
    X, Y = link_positions(q, half_length, n_links)
    d = _distances(path, X.ravel(), Y.ravel(), window, resolution).reshape(X.shape)
    return np.sign(path.phi(X, Y)) * d


def _crossings(path, xt, yt, ux, uy, l, scan):
    """Arc-length positions ``s`` in (-l, l) where the segments cross ``Phi = 0``.

    ``xt, yt`` are the segments' centres and ``ux, uy`` their unit directions (flat arrays of
    length S). ``Phi`` is scanned at ``scan`` equally spaced points; every sign change is then
    bisected to the last bit. Returns a list (one per segment) of sorted arrays.
    """
    s = np.linspace(-l, l, scan)
    f = path.phi(xt[:, None] + s * ux[:, None], yt[:, None] + s * uy[:, None])   # (S, scan)
    roots = [[] for _ in range(len(xt))]
    # exact zeros at interior scan points
    for seg, k in zip(*np.nonzero(f[:, 1:-1] == 0.0), strict=True):
        roots[seg].append(s[k + 1])
    seg, k = np.nonzero(f[:, :-1] * f[:, 1:] < 0.0)
    if len(seg):
        a, b = s[k].copy(), s[k + 1].copy()
        fa = f[seg, k]
        for _ in range(64):     # bisection: the bracket halves to below 2^-64 of scan spacing
            m = 0.5 * (a + b)
            fm = path.phi(xt[seg] + m * ux[seg], yt[seg] + m * uy[seg])
            left = np.sign(fm) == np.sign(fa)
            a = np.where(left, m, a)
            fa = np.where(left, fm, fa)
            b = np.where(left, b, m)
        for i, r in zip(seg, 0.5 * (a + b), strict=True):
            roots[i].append(r)
    return [np.sort(np.asarray(r, dtype=float)) for r in roots]


@renamed(l="half_length")
def link_areas(path, q, half_length, n_links: int | None = None, *, samples: int = 16,
               scan: int = 65,
               window=None, resolution: int = 400):
    """For every link, the area between the link and the path, Remark 1's second alternative.

    The area of link ``i`` is the integral along the link of the exact distance from the path,

        A_i = integral_{-l}^{l} dist(c_i + s t_i, P) ds        [m^2],

    with ``c_i`` the link centre (4), ``t_i = (cos theta_i, sin theta_i)`` and ``dist`` the
    Euclidean distance to ``P = {Phi = 0}``. For a link parallel to a straight path at distance
    ``d`` it is the rectangle ``2 l d``; for a link crossing the path it counts both sides
    positively (Remark 1's "absolute value of the area").

    Parameters
    ----------
    path : snaketutor.paths.Path
    q : array_like, shape (..., N+2)
        Configuration(s) [m, m, rad...] (numpy only: the area has no closed form in ``q``).
    half_length : float
        l [m], half the length of one link, ``> 0``.
    n_links : int, optional
    samples : int, default 16
        Gauss-Legendre nodes per smooth piece of a link, ``>= 1``.
    scan : int, default 65
        Points per link at which ``Phi`` is scanned for crossings, ``>= 2``.
    window : (x_min, x_max, y_min, y_max) or None
        Where to look for the path [m]; None grows it automatically.
    resolution : int, default 400
        Grid points per axis for tracing the path.

    Returns
    -------
    ndarray, shape (..., N)
        The area of every link [m^2], tail first.

    Notes
    -----
    Method and accuracy:

    1. Crossings: ``Phi`` is scanned at ``scan`` equally spaced points of every link, and each
       sign change is bisected to machine precision. The distance has a kink at a crossing, so
       the link is split there into pieces on which it is smooth.
    2. Quadrature: Gauss-Legendre with ``samples`` nodes on every piece, exact for a distance
       that is a polynomial of degree ``2 samples - 1`` along the piece (a straight path: any
       ``samples >= 1`` is exact) and converging exponentially for an analytic distance
       (a circle's chord: error below 1e-15 m^2 with the default 16 nodes).
    3. Distances at the nodes: :func:`snaketutor.paths.distance_to_path` (grid tracing plus
       Newton polish, machine precision where Newton converges), all nodes in one call; with
       ``window=None`` the search window grows until the nearest path point provably lies in
       it (see :func:`link_distances`).

    Two crossings closer together than ``2 l / (scan - 1)`` along a link are missed (the
    integrand keeps a kink, and the quadrature loses its exponential accuracy there); a path
    touching a link tangentially needs no split (the distance stays smooth).

    References
    ----------
    Remark 1, (4) and (6) in the paper.

    Examples
    --------
    A straight two-link robot crossing the x-axis (``Phi = y``) at 30 degrees at its centre
    of mass: each link has one end on the path, so its area is
    ``integral_0^{2l} s sin(30 deg) ds = 2 l^2 sin(30 deg) = 0.25`` m^2 for ``l = 0.5`` m.

    >>> import numpy as np
    >>> from snaketutor.paths import Line
    >>> q = [0.0, 0.0, np.pi / 6, np.pi / 6]
    >>> link_areas(Line(0.0), q, half_length=0.5).round(12)
    array([0.25, 0.25])
    """
    check_path(path)
    q = _check_q(q, n_links, numeric_only=True)
    l = check_length("half_length", half_length)
    samples = check_int("samples", samples, minimum=1)
    scan = check_int("scan", scan, minimum=2)
    check_limit("max_grid_points", "scan", samples * scan, what="samples x scan points")
    window = _check_window(window)
    resolution = _check_resolution(resolution)

    X, Y = link_positions(q, l, n_links)
    theta = q[..., 2:]
    shape = X.shape
    cx, cy = X.ravel(), Y.ravel()
    ux, uy = np.cos(theta).ravel(), np.sin(theta).ravel()
    roots = _crossings(path, cx, cy, ux, uy, l, scan)

    nodes, weights = np.polynomial.legendre.leggauss(samples)
    owner, s_all, w_all = [], [], []
    for i, r in enumerate(roots):
        breaks = np.concatenate([[-l], r, [l]])
        a, b = breaks[:-1], breaks[1:]
        keep = b > a
        a, b = a[keep], b[keep]
        half = 0.5 * (b - a)
        s = (0.5 * (a + b))[:, None] + half[:, None] * nodes[None, :]     # (pieces, samples)
        w = half[:, None] * weights[None, :]
        s_all.append(s.ravel())
        w_all.append(w.ravel())
        owner.append(np.full(s.size, i))
    owner = np.concatenate(owner)
    s_all = np.concatenate(s_all)
    w_all = np.concatenate(w_all)
    px = cx[owner] + s_all * ux[owner]
    py = cy[owner] + s_all * uy[owner]
    d = _distances(path, px, py, window, resolution)
    areas = np.bincount(owner, weights=w_all * d, minlength=len(cx))
    return areas.reshape(shape)


# --------------------------------------------------------------------------------------------
# A reference shape: every joint on the path
# --------------------------------------------------------------------------------------------

def _project_to_path(path, point, steps=50):
    """A path point near ``point``, by steps ``xi <- xi - Phi grad Phi / ||grad Phi||^2``."""
    xi = np.array(point, dtype=float)
    for _ in range(steps):
        phi, gx, gy = path.phi_and_grad(xi[0], xi[1])
        g2 = float(gx * gx + gy * gy)
        if g2 == 0.0:
            raise ValueError(
                f"grad Phi vanishes at {tuple(xi)}: cannot project start onto the path")
        step = float(phi) / g2 * np.array([float(gx), float(gy)])
        xi = xi - step
        if np.all(np.abs(step) <= 1e-15 * (1.0 + np.abs(xi))):
            break
    if not abs(float(path.phi(xi[0], xi[1]))) <= 1e-10 * (1.0 + np.abs(xi).max()):
        raise ValueError(f"start {tuple(point)} could not be projected onto the path")
    return xi


@renamed(l="half_length")
def chord_configuration(path, start, n_links: int, half_length: float, *, h: int = PAPER.h,
                        scan: int = 721):
    """The configuration whose joints and both ends all lie on the path: every link a chord.

    Starting from the path point nearest-ish to ``start`` (Newton steps onto ``Phi = 0``) as the
    tail end, each next joint is the point of the path at distance ``2 l`` from the previous
    one, found as the root of ``Phi(xi_k + 2 l (cos psi, sin psi)) = 0`` in the link angle
    ``psi`` closest to the previous link's angle (within +-90 deg; scanned at ``scan`` angles,
    then bisected to machine precision). The first link starts along the path's tangent
    ``h R(pi/2) grad Phi`` ((9)'s travel direction). The centre of mass is the mean of the link
    centres, so :func:`snaketutor.kinematics.link_positions` reproduces the chords' midpoints.

    This is the shape that makes Remark 1's end errors (:func:`link_end_errors`) vanish; its
    link errors ``e_p`` do not vanish (a chord's midpoint is off a curved path).

    Parameters
    ----------
    path : snaketutor.paths.Path
    start : (float, float)
        A point at (or near) the path where the tail end goes [m].
    n_links : int
        N, ``>= 2``.
    half_length : float
        l [m], half the length of one link, ``> 0``.
    h : {1, -1}, default -1
        Direction along the path from the tail to the head, as in (9) (``-1`` is ``+x`` on the
        paper's sinusoid).
    scan : int, default 721
        Angles scanned per joint, ``>= 3``.

    Returns
    -------
    q : ndarray, shape (N+2,)
        ``(p_x, p_y, theta_1..theta_N)``.

    Raises
    ------
    ValueError
        If no point of the path lies at distance ``2 l`` ahead of a joint (the path ends, or
        turns by more than 90 deg within one link).

    References
    ----------
    (2), (4) and Remark 1 in the paper.

    Examples
    --------
    On a straight line every chord is the line itself:

    >>> from snaketutor.paths import Line
    >>> chord_configuration(Line(1.0), (0.0, 0.0), 3, 0.5).round(6)
    array([1.06066 , 1.06066 , 0.785398, 0.785398, 0.785398])
    """
    check_path(path)
    n = check_chain("n_links", n_links)
    l = check_length("half_length", half_length)
    start = as_finite_array("start", start)
    if start.shape != (2,):
        raise ValueError(f"start must be a point (x, y) in metres, got shape {start.shape}")
    if isinstance(h, bool) or h not in (1, -1):
        raise ValueError(f"h must be +1 or -1 (the direction of travel, as in (9)), got {h!r}")
    scan = check_resolution("scan", scan, minimum=3, dims=1)
    joint = _project_to_path(path, start)
    _, gx, gy = path.phi_and_grad(joint[0], joint[1])
    psi = float(np.arctan2(h * float(gx), -h * float(gy)))   # h R(pi/2) grad Phi = h (-gy, gx)
    joints, angles = [joint], []
    offsets = np.linspace(-np.pi / 2, np.pi / 2, scan)
    for i in range(n):
        cand = psi + offsets
        f = path.phi(joint[0] + 2 * l * np.cos(cand), joint[1] + 2 * l * np.sin(cand))
        zero = np.nonzero(f == 0.0)[0]
        change = np.nonzero(f[:-1] * f[1:] < 0.0)[0]
        roots = [float(cand[k]) for k in zero]
        for k in change:
            a, b, fa = cand[k], cand[k + 1], f[k]
            for _ in range(64):
                m = 0.5 * (a + b)
                fm = path.phi(joint[0] + 2 * l * np.cos(m), joint[1] + 2 * l * np.sin(m))
                if np.sign(fm) == np.sign(fa):
                    a, fa = m, fm
                else:
                    b = m
            roots.append(0.5 * (a + b))
        if not roots:
            raise ValueError(
                f"no point of the path at distance 2 l = {2 * l:g} m ahead of joint {i} "
                f"(at {tuple(np.round(joint, 4))}): the path ends or turns too sharply there"
            )
        psi = min(roots, key=lambda r: abs(r - psi))
        joint = joint + 2 * l * np.array([np.cos(psi), np.sin(psi)])
        joints.append(joint)
        angles.append(psi)
    joints = np.array(joints)
    centres = 0.5 * (joints[:-1] + joints[1:])
    return np.r_[centres.mean(axis=0), np.array(angles)]
