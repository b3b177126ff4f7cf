"""Figures for the book. Plotting reads configurations and recorded results; it never solves.

All lengths are in metres; axes are labelled with units.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .kinematics import link_ends, link_positions, n_links_of

__all__ = ["draw_robot", "robot_axes"]

LINK_COLOR = "tab:red"
CENTRE_COLOR = "tab:blue"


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


def draw_robot(ax, q, l, *, color=LINK_COLOR, centre_color=CENTRE_COLOR, alpha=1.0,
               mark_com=True, mark_head=True, label=None, linewidth=3.0):
    """Draw the robot in configuration ``q`` as in the paper's Fig. 6.

    Links are red segments, link centres blue dots; the centre of mass ``p`` is a black cross
    and the head link's centre a star.

    Parameters
    ----------
    ax : matplotlib Axes
    q : array_like, shape (N+2,)
        Configuration ``(p_x, p_y, theta_1..theta_N)``.
    l : float
        Half the length of one link [m].

    Returns
    -------
    ax
    """
    q = np.asarray(q, dtype=float)
    n_links_of(q)
    (xt, yt), (xh, yh) = link_ends(q, l)
    X, Y = link_positions(q, l)
    for i in range(X.shape[-1]):
        ax.plot([xt[i], xh[i]], [yt[i], yh[i]], "-", color=color, lw=linewidth, alpha=alpha,
                solid_capstyle="round", label=label if i == 0 else None)
    ax.plot(X, Y, "o", color=centre_color, ms=4, alpha=alpha)
    if mark_com:
        ax.plot(q[0], q[1], "kx", ms=8, mew=2, alpha=alpha)
    if mark_head:
        ax.plot(X[-1], Y[-1], "*", color="gold", mec="k", ms=12, alpha=alpha)
    return ax
