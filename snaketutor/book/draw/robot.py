"""The robot drawn: its links, link centres, centre of mass and head, and what is drawn with it.

- :data:`LINK_COLOR`, :data:`CENTRE_COLOR`, :func:`robot_axes`, :func:`draw_robot`: an
  equal-aspect axes in metres and the robot in a configuration ``q`` as in the paper's Fig. 6
  (links red, link centres blue).
- :func:`wave_configuration`, :func:`~snaketutor.book.kinematics.robot_gallery`,
  :func:`~snaketutor.book.kinematics.kinematics_grid`: shapes whose joint angles follow a sine wave
  along the body, one panel each (the static companion of
  :func:`snaketutor.book.kinematics.kinematics_explorer`).
- :func:`draw_link_velocities`, :func:`draw_offsets`: arrows of the link-centre velocities (5)
  and of the link centres' offsets from the centre of mass (4).
- :func:`~snaketutor.book.intro.draw_corridor`, :func:`~snaketutor.book.intro.draw_rigid_body`: the
  corridor of the paper's Fig. 1 and a rigid body of the robot's length in it.

Figures read configurations; they never solve. All lengths are in metres; axes are labelled
with units.

References
----------
Figures 1 and 6 and equations (4) and (5) of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..._validation import check_chain, check_real, renamed
from ...kinematics import (
    link_ends,
    link_positions,
    link_velocities,
    n_links_of,
)
from ..toolkit.arguments import checked

__all__ = ["LINK_COLOR", "CENTRE_COLOR", "robot_axes", "draw_robot", "wave_configuration",
           "draw_link_velocities", "draw_offsets", "draw_link_ends"]


#: colour of the links in the robot figures (red, as in the paper's Fig. 6)
LINK_COLOR = "tab:red"


#: colour of the link centres in the robot figures (blue, as in the paper's Fig. 6)
CENTRE_COLOR = "tab:blue"


@checked()
def robot_axes(ax=None, *, title: str | None = None):
    """An equal-aspect axes labelled ``x [m]``, ``y [m]`` (a new figure when ``ax`` is None)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    return ax


@renamed(l="half_length")
@checked()
def draw_robot(ax, q, half_length, *, color=LINK_COLOR, centre_color=CENTRE_COLOR, alpha=1.0,
               mark_com=True, mark_head=True, label=None, linewidth=3.0):
    """Draw the robot in configuration ``q`` as in the paper's Fig. 6.

    Links are red segments, link centres blue dots; the centre of mass ``p`` is a black cross
    and the head link's centre a star.

    Parameters
    ----------
    ax : matplotlib Axes
    q : array_like, shape (N+2,)
        Configuration ``(p_x, p_y, theta_1..theta_N)``.
    half_length : float
        l [m], half the length of one link.

    Returns
    -------
    ax
    """
    q = np.asarray(q, dtype=float)
    n_links_of(q)
    (xt, yt), (xh, yh) = link_ends(q, half_length)
    X, Y = link_positions(q, half_length)
    for i in range(X.shape[-1]):
        ax.plot([xt[i], xh[i]], [yt[i], yh[i]], "-", color=color, lw=linewidth, alpha=alpha,
                solid_capstyle="round", label=label if i == 0 else None)
    ax.plot(X, Y, "o", color=centre_color, ms=4, alpha=alpha)
    if mark_com:
        ax.plot(q[0], q[1], "kx", ms=8, mew=2, alpha=alpha)
    if mark_head:
        ax.plot(X[-1], Y[-1], "*", color="gold", mec="k", ms=12, alpha=alpha)
    return ax


@renamed(n="n_links")
@checked()
def wave_configuration(n_links: int, amplitude: float, phase: float = 0.0,
                       phase_step: float = np.pi / 3, heading: float = 0.0,
                       p=(0.0, 0.0)) -> np.ndarray:
    """A configuration whose joint angles follow a sine wave along the body (for figures).

    ``phi_i = amplitude * sin(phase + (i - 1) * phase_step)`` for the joints ``i = 1..N-1``;
    the link angles ``theta`` satisfy ``D theta = phi`` and have the mean ``heading``.

    Parameters
    ----------
    n_links : int
        N, the number of links, ``N >= 2``.
    amplitude, phase, phase_step, heading : float
        Joint-angle amplitude, the wave's phase at the first joint, the phase step from one
        joint to the next, and the mean link angle [rad].
    p : (float, float)
        Centre of mass [m].

    Returns
    -------
    q : ndarray, shape (N+2,)
        ``(p_x, p_y, theta_1..theta_N)``.

    Examples
    --------
    >>> from snaketutor.kinematics import relative_angles
    >>> q = wave_configuration(3, 0.2, phase=np.pi / 2, phase_step=np.pi)
    >>> relative_angles(q[2:]).round(12).tolist(), bool(abs(q[2:].mean()) < 1e-15)
    ([0.2, -0.2], True)
    """
    n = check_chain("n_links", n_links)
    amplitude = check_real("amplitude", amplitude)
    phase = check_real("phase", phase)
    phase_step = check_real("phase_step", phase_step)
    heading = check_real("heading", heading)
    px, py = (check_real("p", float(v)) for v in np.asarray(p, dtype=float).reshape(2))
    phi = amplitude * np.sin(phase + phase_step * np.arange(n - 1))
    # theta_i = theta_{i+1} + phi_i, from the head (theta_n = 0) back to the tail
    theta = np.concatenate([np.cumsum(phi[::-1])[::-1], [0.0]])
    theta += heading - theta.mean()
    return np.concatenate([[px, py], theta])


@renamed(l="half_length")
@checked()
def draw_link_velocities(ax, q, qdot, half_length, *, scale: float = 1.0, color="tab:green",
                         head_only: bool = False, label=None):
    """Arrows of the link-centre velocities (5) at the link centres.

    Parameters
    ----------
    ax : matplotlib Axes
    q, qdot : array_like, shape (N+2,)
        Configuration and configuration velocity.
    half_length : float
        l [m], half the length of one link.
    scale : float
        Arrow length [m] per [m/s] of speed.
    head_only : bool
        Draw only the head link's arrow.
    """
    X, Y = link_positions(q, half_length)
    Xd, Yd = link_velocities(q, qdot, half_length)
    sl = slice(-1, None) if head_only else slice(None)
    ax.quiver(X[sl], Y[sl], scale * Xd[sl], scale * Yd[sl], angles="xy", scale_units="xy",
              scale=1.0, color=color, width=0.006, label=label, zorder=4)
    return ax


@renamed(l="half_length")
@checked()
def draw_offsets(ax, q, half_length, *, color="tab:purple", label="offsets from p"):
    """Arrows from the centre of mass ``p`` to every link centre: ``-l K^T cos/sin(theta)`` of (4).
    """
    q = np.asarray(q, dtype=float)
    X, Y = link_positions(q, half_length)
    ax.quiver(np.full_like(X, q[0]), np.full_like(Y, q[1]), X - q[0], Y - q[1], angles="xy",
              scale_units="xy", scale=1.0, color=color, width=0.005, label=label, zorder=4)
    return ax


@renamed(l="half_length")
@checked()
def draw_link_ends(ax, q, half_length, *, color="k", size=3.0, label=None):
    """Mark both ends of every link (the joints and the two free ends) as small dots."""
    (xt, yt), (xh, yh) = link_ends(np.asarray(q, dtype=float), half_length)
    ax.plot(np.r_[xt, xh[-1]], np.r_[yt, yh[-1]], "o", color=color, ms=size, zorder=5,
            label=label)
    return ax
