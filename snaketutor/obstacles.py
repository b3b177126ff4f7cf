"""Obstacles near the path and the robot's exact clearance from them (beyond the paper).

The paper's Fig. 1 is its motivation: in a cluttered place a robot whose head follows a safe
path can still hit obstacles with its body, while a robot that fits its whole shape to the
path does not. This module makes the claim measurable at the samples;
:mod:`snaketutor.obstacle_motion` bounds the clearance along the motion between them.

- :class:`Disc`: a circular obstacle, ``Disc(center=(x, y), radius=r)``; obstacle files
  (JSON lists of discs) are read by :func:`load_obstacles` and :func:`obstacles_from_json`.
- :func:`link_clearances`: the distance between every link, taken as the segment between its
  two joints (the link ends of (4)), and every disc, minus the disc's radius; negative when
  they overlap. Exact segment geometry: the closest point of the segment to the disc's centre.
- :func:`clearance`: the smallest of those numbers, the robot's clearance from the field.
- :func:`segment_distance_squared`: the squared distance from a point to a link's segment, the
  one formula used by numpy (any batch axes) and CasADi (the MPC's constraints) alike;
  :func:`link_distances_squared` applies it to every link and disc.
- :func:`clearance_constraints`: the smooth rows ``c(q) >= 0`` that keep every link a margin
  clear of every disc at one configuration.

The closest point of the segment from ``A`` (the link's tail-side end) to ``B`` (its head-side
end) to a point ``C`` is ``P = A + t (B - A)`` with

.. math::

    t = \\operatorname{clip}\\Big(\\frac{(C - A)\\cdot(B - A)}{\\|B - A\\|^2},\\,0,\\,1\\Big),

and ``||B - A|| = 2 l`` for every link, so the division is by the constant ``4 l^2``. The
squared distance ``||C - P||^2`` is continuously differentiable in the configuration (the
minimiser ``t`` is unique, Danskin's theorem) and twice differentiable except where ``t``
reaches 0 or 1; the book (chapter *Threading a cluttered corridor*) shows why that suffices
for the interior point.

References
----------
Fig. 1 and (4) of the paper; Liljebaeck et al. (2013), *Snake Robots*, ch. 2 (link ends).
"""

from __future__ import annotations

import json
import numbers
import os
import stat
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path as FilePath

import casadi as ca
import numpy as np

from ._validation import (
    as_finite_array,
    check_length,
    check_limit,
    check_real,
    check_text,
    is_symbolic,
)
from .kinematics import link_ends
from .limits import active_limits, using
from .paper import PAPER

__all__ = ["Disc", "OBSTACLE_MARGIN", "OBSTACLE_SIGMAS", "check_obstacles",
           "segment_distance_squared", "link_distances_squared", "link_clearances",
           "clearance", "clearance_constraints", "check_margin", "check_start_clear",
           "load_obstacles", "obstacles_from_json"]


OBSTACLE_MARGIN = PAPER.obstacle_margin
"""[m] the clearance the shape MPC keeps from every obstacle by default (ours: the paper has no
obstacles): small against a link (2 l = 0.4 m), large against the solver's tolerance."""

OBSTACLE_SIGMAS = 3.0
"""k, the standard deviations of the position estimate's error by which the shape MPC
tightens the obstacle margin when it is handed the estimate's covariance (ours): the error
stays within k sigma over an interval with probability at least ``1 - 2 exp(-k^2 / 2)``
(97.8 % for k = 3), and the robot touches a disc only if it exceeds ``margin + k sigma``."""


@dataclass(frozen=True)
class Disc:
    """A circular obstacle in the plane.

    Parameters
    ----------
    center : (float, float)
        The centre (x, y) [m], finite.
    radius : float
        [m], finite and > 0.

    Raises
    ------
    TypeError, ValueError
        For a centre that is not two finite numbers or a radius that is not a finite
        positive number; the message names the argument.

    Examples
    --------
    >>> Disc(center=(1.0, 0.5), radius=0.2)
    Disc(center=(1.0, 0.5), radius=0.2)
    """

    center: tuple
    radius: float

    def __post_init__(self):
        if isinstance(self.center, (str, bytes)):
            raise TypeError(f"center must be a pair (x, y) of finite numbers [m], got "
                            f"{self.center!r}")
        c = as_finite_array("center", self.center)
        if c.shape != (2,):
            raise ValueError(f"center must be a pair (x, y) [m], got shape {c.shape}")
        object.__setattr__(self, "center", (float(c[0]), float(c[1])))
        object.__setattr__(self, "radius", check_real("radius", self.radius, positive=True))

    def to_dict(self) -> dict:
        """``{"center": [x, y], "radius": r}``: the form of the obstacle files (JSON)."""
        return {"center": list(self.center), "radius": self.radius}

    def describe(self) -> str:
        """The disc in words, for messages: ``disc at (1.00, 0.50) m of radius 0.20 m``."""
        x, y = self.center
        return f"disc at ({x:.2f}, {y:.2f}) m of radius {self.radius:.2f} m"


def check_obstacles(name: str, obstacles) -> tuple[Disc, ...]:
    """``obstacles`` as a tuple of :class:`Disc`; a dict ``{"center": .., "radius": ..}`` is
    accepted for a disc. A single Disc, a string or anything that is not a sequence of
    obstacles raises an error naming ``name`` and the offending entry; so does a field of more
    than ``max_obstacles`` discs (:class:`snaketutor.limits.Limits`)."""
    check_text("name", name)
    if obstacles is None:
        return ()
    if isinstance(obstacles, (Disc, dict)):
        raise TypeError(f"{name} must be a list of obstacles (Disc), got a single "
                        f"{type(obstacles).__name__}: wrap it in a list")
    if isinstance(obstacles, (str, bytes)) or not isinstance(obstacles, Iterable):
        raise TypeError(f"{name} must be a list of obstacles (Disc), got "
                        f"{type(obstacles).__name__}")
    out = []
    bound = active_limits().max_obstacles
    for i, ob in enumerate(obstacles):
        if i >= bound:
            size = len(obstacles) if hasattr(obstacles, "__len__") else f"more than {bound}"
            check_limit("max_obstacles", name, bound + 1, what=f"{size} obstacles, at least")
        if isinstance(ob, Disc):
            out.append(ob)
        elif isinstance(ob, dict):
            unknown = set(ob) - {"center", "radius"}
            if unknown or set(ob) != {"center", "radius"}:
                raise ValueError(f"{name}[{i}] must have exactly the keys 'center' and "
                                 f"'radius', got {sorted(ob)}")
            try:
                out.append(Disc(**ob))
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"{name}[{i}]: {exc}") from None
        else:
            raise TypeError(f"{name}[{i}] must be an obstacle (Disc), got "
                            f"{type(ob).__name__}")
    return tuple(out)


def segment_distance_squared(ax, ay, bx, by, cx, cy, length_squared):
    """Squared distance from the point ``C`` to the segment ``A B`` of the given squared length.

    numpy (broadcasting over any batch axes) or CasADi (SX/MX) alike: the closest point is
    ``A + t (B - A)`` with ``t = clip((C - A).(B - A) / |B - A|^2, 0, 1)``.

    Parameters
    ----------
    ax, ay, bx, by : ndarray or CasADi
        The segment's end points [m].
    cx, cy : float or ndarray
        The point [m].
    length_squared : float
        ``|B - A|^2`` [m^2] (> 0; ``4 l^2`` for a link).

    Returns
    -------
    ndarray or CasADi expression, the squared distance [m^2].

    Examples
    --------
    >>> float(segment_distance_squared(0.0, 0.0, 1.0, 0.0, 0.5, 2.0, 1.0))
    4.0
    >>> float(segment_distance_squared(0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 1.0))
    1.0
    """
    if not is_symbolic(ax, ay, bx, by, cx, cy):
        ax, ay, bx, by, cx, cy = (as_finite_array(name, v) for name, v in (
            ("ax", ax), ("ay", ay), ("bx", bx), ("by", by), ("cx", cx), ("cy", cy)))
    length_squared = check_real("length_squared", length_squared, positive=True)
    dx, dy = bx - ax, by - ay
    wx, wy = cx - ax, cy - ay
    if is_symbolic(ax, ay, bx, by):
        t = ca.fmin(ca.fmax((wx * dx + wy * dy) / length_squared, 0.0), 1.0)
    else:
        t = np.clip((wx * dx + wy * dy) / length_squared, 0.0, 1.0)
    ex, ey = wx - t * dx, wy - t * dy
    return ex * ex + ey * ey


def _squared_distances(q, obs, l, n_links):
    """Squared segment distance of every link from every disc's centre: an (n_obs, N) array
    over the batch (numpy) or a column, obstacle by obstacle, links tail to head (CasADi)."""
    (ax, ay), (bx, by) = link_ends(q, l, n_links)
    L2 = 4.0 * l * l
    if is_symbolic(ax):
        rows = [segment_distance_squared(ax, ay, bx, by, o.center[0], o.center[1], L2)
                for o in obs]
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)
    if not obs:
        return np.zeros(ax.shape[:-1] + (0, ax.shape[-1]))
    c = np.array([o.center for o in obs])                     # (n_obs, 2)
    return segment_distance_squared(ax[..., None, :], ay[..., None, :], bx[..., None, :],
                                    by[..., None, :], c[:, 0, None], c[:, 1, None], L2)


def link_distances_squared(q, obstacles, half_length, n_links: int | None = None):
    """Squared distance of every link, the segment between its two joints (4), from every
    disc's centre: :func:`segment_distance_squared` for every link and disc.

    Parameters
    ----------
    q : array_like, shape (..., N+2), or a CasADi vector of length N+2
        Configurations (2).
    obstacles : sequence of Disc
    half_length : float
        l [m], half a link's length.
    n_links : int, optional

    Returns
    -------
    ndarray, shape (..., n_obstacles, N) [m^2]; for a CasADi ``q`` the same numbers as a
    column, obstacle by obstacle, links tail to head.

    Examples
    --------
    >>> link_distances_squared([0, 0, 0, 0], [Disc((0.5, 1.0), 0.5)], half_length=0.5)
    array([[1.25, 1.  ]])
    """
    obs = check_obstacles("obstacles", obstacles)
    l = check_length("half_length", half_length)
    return _squared_distances(q, obs, l, n_links)


def link_clearances(q, obstacles, half_length, n_links: int | None = None):
    """Clearance of every link from every obstacle: segment distance minus the radius.

    Parameters
    ----------
    q : array_like, shape (..., N+2), or a CasADi vector of length N+2
        Configurations (2).
    obstacles : sequence of Disc
    half_length : float
        l [m], half a link's length.
    n_links : int, optional

    Returns
    -------
    ndarray, shape (..., n_obstacles, N) [m], negative where a link overlaps a disc; for a
    CasADi ``q`` the same numbers as a column, obstacle by obstacle, links tail to head
    (smooth except where a link touches a centre; the MPC uses :func:`clearance_constraints`).

    Examples
    --------
    A straight two-link robot along x, from x = -1 to x = 1; a disc of radius 0.5 above it:

    >>> d = link_clearances([0, 0, 0, 0], [Disc((0.5, 1.0), 0.5)], half_length=0.5)
    >>> d.round(6)
    array([[0.618034, 0.5     ]])
    """
    obs = check_obstacles("obstacles", obstacles)
    l = check_length("half_length", half_length)
    d2 = _squared_distances(q, obs, l, n_links)
    if is_symbolic(d2):
        n = d2.shape[0] // max(len(obs), 1)
        r = ca.DM(np.repeat([o.radius for o in obs], n))
        return ca.sqrt(d2) - r
    return np.sqrt(d2) - np.array([o.radius for o in obs])[:, None]


def clearance_constraints(q, obstacles, half_length, margin: float = 0.0,
                          n_links: int | None = None):
    """The smooth form of "every link clears every disc by ``margin``": ``c(q) >= 0`` with

    ``c_{k,i}(q) = dist(link_i(q), centre_k)^2 - (r_k + margin)^2``,

    zero exactly where link i's segment is ``margin`` from disc k (the squared distance has no
    square root's kink at 0 and is continuously differentiable in ``q``).

    Returns
    -------
    ndarray, shape (..., n_obstacles, N), or a CasADi column (obstacle by obstacle, links tail
    to head) [m^2].

    Examples
    --------
    >>> c = clearance_constraints([0, 0, 0, 0], [Disc((0.5, 1.0), 0.5)], 0.5, margin=0.1)
    >>> c.round(6)
    array([[0.89, 0.64]])
    """
    obs = check_obstacles("obstacles", obstacles)
    l = check_length("half_length", half_length)
    m = check_margin(margin)
    d2 = _squared_distances(q, obs, l, n_links)
    if is_symbolic(d2):
        if not obs:
            return d2
        n = d2.shape[0] // len(obs)
        return ca.vertcat(*[d2[k * n:(k + 1) * n] - (o.radius + m) ** 2
                            for k, o in enumerate(obs)])
    if is_symbolic(m):
        raise TypeError("margin may be a CasADi expression only with a CasADi q")
    R2 = np.array([(o.radius + m) ** 2 for o in obs])
    return d2 - R2[:, None]


def check_margin(margin):
    """``margin`` as the margin of :func:`clearance_constraints` and
    :func:`snaketutor.obstacle_motion.motion_constraints`: a number >= 0 [m] (returned as a
    float), or a CasADi scalar (the MPC's margin with a tightening that is a parameter of the
    solve, returned as it is).

    Raises
    ------
    TypeError, ValueError
        For anything else; the message names ``margin``.

    Examples
    --------
    >>> check_margin(0.05)
    0.05
    """
    if is_symbolic(margin):
        if margin.numel() != 1:
            raise ValueError(f"margin must be a scalar, got a CasADi expression of shape "
                             f"{margin.shape}")
        return margin
    return check_real("margin", margin, nonnegative=True)


def clearance(q, obstacles, half_length, n_links: int | None = None):
    """The robot's clearance from the obstacles: the smallest link-obstacle clearance.

    The smallest distance between any link (the segment between its two joints, (4)) and any
    obstacle, minus the obstacle's radius [m]; negative when they overlap; ``inf`` without
    obstacles.

    Parameters
    ----------
    q : array_like, shape (..., N+2)
    obstacles : sequence of Disc
    half_length : float
        l [m].

    Returns
    -------
    float or ndarray of the batch shape ``(...)``.

    Examples
    --------
    >>> float(clearance([0, 0, 0, 0], [Disc((0.5, 1.0), 0.5)], half_length=0.5))
    0.5
    """
    if is_symbolic(q):
        raise TypeError("clearance is the numpy minimum; for CasADi use link_clearances "
                        "(one smooth row per link and obstacle)")
    d = link_clearances(q, obstacles, half_length, n_links)
    if d.shape[-2] == 0:
        out = np.full(d.shape[:-2], np.inf)
    else:
        out = d.min(axis=(-2, -1))
    return float(out) if out.ndim == 0 else out


def check_start_clear(name: str, q, obstacles, half_length) -> None:
    """Raise a ValueError naming ``name``, the link and the obstacle when the configuration
    ``q`` overlaps an obstacle (a run cannot start inside one)."""
    check_text("name", name)
    obs = check_obstacles("obstacles", obstacles)
    if not obs:
        return
    d = link_clearances(q, obs, half_length)
    if d.min() < 0:
        k, i = np.unravel_index(np.argmin(d), d.shape)
        raise ValueError(f"{name} overlaps obstacle {k} ({obs[k].describe()}): link {i + 1} "
                         f"is {-d[k, i]:.3g} m inside it; start the robot clear of every "
                         f"obstacle")


def obstacles_from_json(text: str, source: str = "obstacles") -> tuple[Disc, ...]:
    """Discs from JSON text: a list of ``{"center": [x, y], "radius": r}`` (at most
    ``max_obstacle_file_bytes`` characters and ``max_obstacles`` discs)."""
    check_text("text", text, empty=True)
    check_text("source", source)
    check_limit("max_obstacle_file_bytes", source, len(text), what="text size [characters]")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise ValueError(f"{source}: not valid JSON ({exc})") from None
    except RecursionError:
        raise ValueError(f"{source}: not an obstacle list (JSON nested too deeply)") from None
    if not isinstance(data, list):
        raise ValueError(f"{source}: must be a JSON list of discs "
                         f'[{{"center": [x, y], "radius": r}}, ...], got a '
                         f"{type(data).__name__}")
    for i, item in enumerate(data):
        if not isinstance(item, dict):
            raise ValueError(f"{source}: entry {i} must be an object "
                             f'{{"center": [x, y], "radius": r}}, got {item!r}')
        if isinstance(item.get("radius"), bool) or not isinstance(item.get("radius"),
                                                                   (numbers.Real, type(None))):
            raise ValueError(f"{source}: entry {i}: radius must be a number, got "
                             f"{item.get('radius')!r}")
    try:
        return check_obstacles(source, data)
    except TypeError as exc:
        raise ValueError(str(exc)) from None


def load_obstacles(filename, *, limits=None) -> tuple[Disc, ...]:
    """Discs from a JSON file (a list of ``{"center": [x, y], "radius": r}``).

    The file must be a regular file of at most ``max_obstacle_file_bytes`` (checked before it
    is read) holding at most ``max_obstacles`` discs (:class:`snaketutor.limits.Limits`;
    ``limits`` overrides the active ones for this call).

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        When the file is not such a list, not a regular file, or too large; the message names
        the file and the entry.
    """
    if not isinstance(filename, (str, os.PathLike)):
        raise TypeError(f"filename must be a file name (str or path), got "
                        f"{type(filename).__name__}")
    if isinstance(filename, str):
        check_text("filename", filename)
    path = FilePath(filename)
    with using(limits):
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{path}: not a regular file (an obstacle file is a JSON list "
                             f"of discs)")
        check_limit("max_obstacle_file_bytes", str(path), info.st_size, what="file size [bytes]")
        with open(path, "rb") as fh:                 # never more than the limit, even if it grew
            data = fh.read(active_limits().max_obstacle_file_bytes + 1)
        check_limit("max_obstacle_file_bytes", str(path), len(data), what="file size [bytes]")
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") \
                from None
        return obstacles_from_json(text, str(path))
