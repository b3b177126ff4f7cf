"""Bounds that hold for every controller: how fast a link can move under (11d), and hence how
small Table 1's average link error can be at best (the start-up's share).

References
----------
(3), (4), (5), (8a), (11d) and Table 1 of the paper.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_finite_array, check_chain, check_current, check_length, check_real
from ..kinematics import k_matrix, link_positions
from ..mpc_settings import MPCSettings
from ..paths import Line, Path, Sinusoid, check_path
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state, paper_path

__all__ = ["link_speed_bounds", "average_error_lower_bound"]

_PAPER = MPCSettings()


def link_speed_bounds(n_links: int = _PAPER.n_links, half_length: float = _PAPER.half_length, *,
                      linear_rate_limit: float = _PAPER.linear_rate_limit,
                      angular_rate_limit: float = _PAPER.angular_rate_limit,
                      current=PAPER_CURRENT) -> np.ndarray:
    """The fastest each link centre can move while the input respects (11d) [m/s].

    From (4)-(5), link i's centre moves with ``(Xdot_i, Ydot_i) = pdot + l sum_j K_ji
    thetadot_j (sin theta_j, -cos theta_j)``, where ``pdot = u_p + V_c`` ((3)) and
    ``|u_px|, |u_py| <= v_max``, ``|thetadot_j| = |u_theta_j| <= omega_max`` ((11d)). Hence

        s_i = sqrt((v_max + |V_cx|)^2 + (v_max + |V_cy|)^2) + l omega_max sum_j |K_ji|.

    Parameters
    ----------
    n_links : int
    half_length : float
        l [m].
    linear_rate_limit, angular_rate_limit : float
        v_max [m/s] and omega_max [rad/s] of (11d).
    current : (float, float)
        The true current [m/s].

    Returns
    -------
    ndarray, shape (N,)

    References
    ----------
    (3), (4), (5) and (11d) in the paper.

    Examples
    --------
    >>> link_speed_bounds(2, 0.5, angular_rate_limit=1.0, current=(0.0, 0.0)).round(4)
    array([1.9142, 1.9142])
    """
    n = check_chain("n_links", n_links, dims=2)
    l = check_length("half_length", half_length)
    v = check_real("linear_rate_limit", linear_rate_limit, positive=True)
    w = check_real("angular_rate_limit", angular_rate_limit, positive=True)
    c = check_current("current", current)
    p_max = math.hypot(v + abs(c[0]), v + abs(c[1]))
    return p_max + l * w * np.abs(k_matrix(n)).sum(axis=0)


def average_error_lower_bound(path: Path | None = None, q0=None, *,
                              half_length: float = _PAPER.half_length,
                              duration: float = PAPER_DURATION, dt: float = _PAPER.dt,
                              linear_rate_limit: float = _PAPER.linear_rate_limit,
                              angular_rate_limit: float = _PAPER.angular_rate_limit,
                              current=PAPER_CURRENT, gradient_bound: float | None = None,
                              power: int = 1) -> float:
    """A lower bound on Table 1's average link error that holds for EVERY controller.

    While the inputs respect (11d), link centre i moves no faster than ``s_i``
    (:func:`link_speed_bounds`), and ``|Phi|`` changes along its way by at most
    ``G = sup ||grad Phi||`` per metre, so at every sample

        |e_p,i(t_k)| >= max(0, |e_p,i(0)| - G s_i t_k),

    and the mean of ``|e_p,i(t_k)|^power`` over the links and the samples ``k = 0..K``
    (t = 0 included) is at least the mean of the right-hand side to the same power.

    Parameters
    ----------
    path : Path, optional
        Default the paper's ``Sinusoid()``.
    q0 : array_like, optional
        Start; default the paper's (:func:`snaketutor.scenario.paper_initial_state`).
    half_length, duration, dt : float
        l [m], the run's length [s] and delta [s].
    linear_rate_limit, angular_rate_limit, current
        As in :func:`link_speed_bounds`.
    gradient_bound : float, optional
        ``G``; needed unless the path is a :class:`~snaketutor.paths.Sinusoid`
        (``G = sqrt(1 + A^2 w^2)``) or a :class:`~snaketutor.paths.Line`
        (``G = sqrt(1 + a^2)``), where it is known exactly.
    power : {1, 2}
        1 for the mean of |e| (Table 1, ours), 2 for the mean of e^2.

    Returns
    -------
    float

    References
    ----------
    (3), (4), (5), (8a) and (11d) in the paper; Table 1.

    Examples
    --------
    >>> round(average_error_lower_bound(), 5)     # the paper's setting, l = 0.2 m, 15 s
    0.00377
    """
    path = paper_path() if path is None else path
    check_path(path)
    if gradient_bound is None:
        if isinstance(path, Sinusoid):
            gradient_bound = math.sqrt(1.0 + (path.amplitude * path.frequency) ** 2)
        elif isinstance(path, Line):
            gradient_bound = math.sqrt(1.0 + path.slope ** 2)
        else:
            raise ValueError("gradient_bound (an upper bound on ||grad Phi|| where the robot "
                             "can be) is needed for this path")
    G = check_real("gradient_bound", gradient_bound, positive=True)
    q0 = paper_initial_state() if q0 is None else as_finite_array("q0", q0)
    if q0.ndim != 1 or q0.size < 4 or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 must be a finite configuration of length N + 2 >= 4, got {q0!r}")
    n = q0.size - 2
    duration = check_real("duration", duration, positive=True)
    dt = check_real("dt", dt, positive=True)
    if power not in (1, 2) or isinstance(power, bool):
        raise ValueError(f"power must be 1 (mean |e|) or 2 (mean e^2), got {power!r}")
    l = check_length("half_length", half_length)
    X, Y = link_positions(q0, l)
    e0 = np.abs(np.asarray(path.phi(X, Y), dtype=float))             # |e_p(0)|, (8a)
    s = link_speed_bounds(n, l, linear_rate_limit=linear_rate_limit,
                          angular_rate_limit=angular_rate_limit, current=current)
    t = dt * np.arange(round(duration / dt) + 1)
    floor = np.clip(e0[None, :] - G * s[None, :] * t[:, None], 0.0, None)
    return float(np.mean(floor ** power))
