"""Labelled sketches of the robot's geometry, drawn before the algebra that describes it.

- :func:`link_sketch`: one link and the joint to the next, with every symbol of Section 2.1
  written where it belongs: the link angles ``theta_i`` and ``theta_{i+1}``, the joint angle
  ``phi_i = theta_i - theta_{i+1}``, the link centre ``(X_i, Y_i)``, the link's two ends and
  its half-length ``l``.
- :func:`chain_sketch`: a whole (short) robot, what the forward kinematics (4) is given (the
  centre of mass ``p`` and the link angles) and what it returns (the link centres), with the
  two facts that fix the answer: neighbouring links meet at a joint, and ``p`` is the mean of
  the link centres.

Both are sketches, not plots: no axes, no units, the half-length drawn as one unit unless
``half_length`` is given. Every text is at least 9 pt at the figure's own size.

References
----------
Section 2.1 and equations (2) and (4) of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc

from ..._validation import check_length, check_real, renamed
from ...kinematics import link_ends, link_positions
from ..toolkit.arguments import checked
from .robot import CENTRE_COLOR, LINK_COLOR

__all__ = ["link_sketch", "chain_sketch"]


#: the smallest font a sketch may use [pt]
MIN_FONTSIZE = 9.0


#: the link angles of :func:`chain_sketch`'s default robot, tail first [deg]
CHAIN_ANGLES_DEG = (-55.0, -20.0, 20.0, 55.0)


def _fontsize(fontsize) -> float:
    fontsize = check_real("fontsize", fontsize, positive=True)
    if fontsize < MIN_FONTSIZE:
        raise ValueError(f"fontsize must be at least {MIN_FONTSIZE:g} pt, got {fontsize:g}")
    return fontsize


def _angle_arc(ax, centre, radius, start, stop, label, fontsize, *, color="k",
               label_radius=1.25, label_xy=None, reference=True):
    """An arc from the angle ``start`` to ``stop`` [rad] about ``centre``, labelled at its
    middle (or at ``label_xy``); with ``reference``, a dashed ray along the angle ``start``."""
    cx, cy = centre
    lo, hi = sorted((start, stop))
    ax.add_patch(Arc((cx, cy), 2 * radius, 2 * radius, theta1=np.rad2deg(lo),
                     theta2=np.rad2deg(hi), color=color, lw=1.2))
    if reference:
        ray = 1.6 * radius
        ax.plot([cx, cx + ray * np.cos(start)], [cy, cy + ray * np.sin(start)], "--",
                color="0.45", lw=1.0)
    if label:
        mid = 0.5 * (start + stop)
        if label_xy is None:
            label_xy = (cx + label_radius * radius * np.cos(mid),
                        cy + label_radius * radius * np.sin(mid))
        ax.text(*label_xy, label, ha="center", va="center", fontsize=fontsize, color=color)


@renamed(l="half_length")
@checked()
def link_sketch(ax=None, *, theta_i: float = np.deg2rad(50.0),
                theta_next: float = np.deg2rad(15.0), half_length: float = 1.0,
                fontsize: float = 11.0):
    """Sketch link ``i``, its joint to link ``i+1`` and every symbol of Section 2.1 on them.

    Link ``i`` (red) has its centre ``(X_i, Y_i)`` (blue dot) and the angle ``theta_i`` to the
    x-axis (the dashed ray); its two ends lie at the half-length ``l`` on either side of the
    centre, the tail-side end ``(X_i - l cos theta_i, Y_i - l sin theta_i)`` and the head-side
    end ``(X_i + l cos theta_i, Y_i + l sin theta_i)``. The head-side end is joint ``i``, where
    link ``i+1`` begins; the joint angle ``phi_i = theta_i - theta_{i+1}`` is the angle between
    link ``i``'s direction (dotted, prolonged) and link ``i+1``. These are the quantities the
    configuration (2) and the forward kinematics (4) of the paper are written in.

    Parameters
    ----------
    ax : matplotlib Axes, optional
        Where to draw; a new figure of 7 x 4 in when None.
    theta_i, theta_next : float
        The angles of link ``i`` and link ``i+1`` to the x-axis [rad]. The arc of ``phi_i``
        reads best for ``theta_i - theta_next`` between about 20° and 60°.
    half_length : float
        l, half the length of a link, in the sketch's units (> 0).
    fontsize : float
        Size of every label [pt], at least 9.

    Returns
    -------
    ax

    Raises
    ------
    ValueError
        If ``half_length <= 0`` or ``fontsize < 9``.

    References
    ----------
    Section 2.1 (the angles, ``phi_i = theta_i - theta_{i+1}``), (2) (the configuration) and
    (4) (the link centres) of the paper.

    Examples
    --------
    >>> ax = link_sketch()
    >>> [t.get_text() for t in ax.texts if t.get_text().startswith("link")]
    ['link $i$', 'link $i+1$']
    """
    theta_i = check_real("theta_i", theta_i)
    theta_next = check_real("theta_next", theta_next)
    l = check_length("half_length", half_length)
    fs = _fontsize(fontsize)
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 4.0), layout="constrained")
    t_i = np.array([np.cos(theta_i), np.sin(theta_i)])
    t_n = np.array([np.cos(theta_next), np.sin(theta_next)])
    n_i = np.array([-t_i[1], t_i[0]])                  # link i's left normal
    centre = np.zeros(2)
    tail, head = centre - l * t_i, centre + l * t_i    # the ends of link i
    centre_next = head + l * t_n
    end_next = head + 2 * l * t_n

    n_n = np.array([-t_n[1], t_n[0]])                  # link i+1's left normal
    # the previous link, faded: the chain goes on towards the tail
    prev_dir = np.array([np.cos(theta_i - 0.45), np.sin(theta_i - 0.45)])
    ax.plot(*np.c_[tail - 0.8 * l * prev_dir, tail], "-", color=LINK_COLOR, lw=4,
            alpha=0.25, solid_capstyle="round")
    # link i and link i+1
    for a, b in ((tail, head), (head, end_next)):
        ax.plot(*np.c_[a, b], "-", color=LINK_COLOR, lw=5, solid_capstyle="round", zorder=2)
    ax.plot(*np.c_[centre, centre_next], "o", color=CENTRE_COLOR, ms=8, zorder=3)
    ax.plot(*tail, "o", mfc="white", mec="k", ms=8, mew=1.5, zorder=4)
    ax.plot(*head, "o", mfc="white", mec="k", ms=9, mew=1.5, zorder=4)

    # names of the links
    ax.text(*(centre - 0.5 * l * t_i - 0.4 * l * n_i), "link $i$", fontsize=fs,
            ha="center", va="center", rotation=np.rad2deg(theta_i), color=LINK_COLOR)
    ax.text(*(centre_next + 0.45 * l * t_n + 0.4 * l * n_n), "link $i+1$", fontsize=fs,
            ha="center", va="center", rotation=np.rad2deg(theta_next), color=LINK_COLOR)
    # the centres
    ax.annotate("$(X_i, Y_i)$", centre, xytext=(0.35 * l, -0.95 * l), fontsize=fs,
                ha="left", va="top", color=CENTRE_COLOR,
                arrowprops=dict(arrowstyle="-", color=CENTRE_COLOR, lw=0.8))
    ax.annotate("$(X_{i+1}, Y_{i+1})$", centre_next,
                xytext=(centre_next[0] + 0.3 * l, centre_next[1] - 1.0 * l),
                fontsize=fs, ha="left", va="top", color=CENTRE_COLOR,
                arrowprops=dict(arrowstyle="-", color=CENTRE_COLOR, lw=0.8))
    # the angles: theta_i at the centre, theta_{i+1} at the next centre, phi_i at the joint
    _angle_arc(ax, centre, 0.55 * l, 0.0, theta_i, r"$\theta_i$", fs, label_radius=1.4)
    _angle_arc(ax, centre_next, 0.75 * l, 0.0, theta_next, r"$\theta_{i+1}$", fs,
               label_xy=(centre_next[0] + 1.45 * l, centre_next[1] + 0.1 * l))
    ax.plot(*np.c_[head, head + 0.9 * l * t_i], ":", color="k", lw=1.2)
    _angle_arc(ax, head, 0.7 * l, theta_next, theta_i, "", fs, reference=False,
               color="tab:green")
    mid_phi = 0.5 * (theta_i + theta_next)
    ax.annotate(r"$\phi_i = \theta_i - \theta_{i+1}$",
                head + 0.7 * l * np.array([np.cos(mid_phi), np.sin(mid_phi)]),
                xytext=(head[0] + 0.3 * l, head[1] + 1.05 * l), fontsize=fs, ha="left",
                va="bottom", color="tab:green",
                arrowprops=dict(arrowstyle="-", color="tab:green", lw=0.8))
    # the half-length: two dimension lines, on the upper-left side of link i
    off = 0.3 * l * n_i
    for a, b in ((tail, centre), (centre, head)):
        ax.annotate("", a + off, b + off,
                    arrowprops=dict(arrowstyle="<->", color="0.3", lw=1.0,
                                    shrinkA=0, shrinkB=0))
        mid = 0.5 * (a + b) + off + 0.2 * l * n_i
        ax.text(*mid, "$l$", fontsize=fs, ha="center", va="center", color="0.2")
    # the ends
    ax.annotate("tail-side end\n"
                r"$(X_i - l\cos\theta_i,\ Y_i - l\sin\theta_i)$",
                tail, xytext=(tail[0] + 0.2 * l, tail[1] - 0.8 * l), fontsize=fs,
                ha="center", va="top",
                arrowprops=dict(arrowstyle="-", color="k", lw=0.8))
    ax.annotate("head-side end = joint $i$\n"
                r"$(X_i + l\cos\theta_i,\ Y_i + l\sin\theta_i)$",
                head, xytext=(head[0] - 0.9 * l, head[1] + 0.75 * l), fontsize=fs,
                ha="center", va="bottom",
                arrowprops=dict(arrowstyle="-", color="k", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlim(tail[0] - 1.6 * l, end_next[0] + 1.6 * l)
    ax.set_ylim(min(tail[1], centre_next[1] - 1.0 * l) - 0.75 * l, head[1] + 1.5 * l)
    ax.axis("off")
    return ax


@renamed(l="half_length")
@checked()
def chain_sketch(ax=None, *, theta=None, half_length: float = 1.0, fontsize: float = 11.0):
    """Sketch what the forward kinematics (4) is given and what it returns, for a short robot.

    Given the centre of mass ``p`` (black cross) and the link angles ``theta_1..theta_N``,
    (4) returns the link centres ``(X_i, Y_i)`` (blue dots). Two facts fix them: neighbouring
    links meet at a joint (open circles: the head-side end of link ``i`` is the tail-side end
    of link ``i+1``), and ``p`` is the mean of the link centres, so the arrows from ``p`` to
    the centres, the offsets ``-l K^T cos(theta)`` and ``-l K^T sin(theta)``, add up to zero.

    Parameters
    ----------
    ax : matplotlib Axes, optional
        Where to draw; a new figure of 7 x 3.2 in when None.
    theta : array_like, shape (N,), optional
        The link angles [rad], tail first, ``N >= 2``; by default a four-link robot bent
        into a V, at -55°, -20°, 20° and 55°.
    half_length : float
        l, half the length of a link, in the sketch's units (> 0).
    fontsize : float
        Size of every label [pt], at least 9.

    Returns
    -------
    ax

    Raises
    ------
    ValueError
        If ``theta`` has fewer than two angles, ``half_length <= 0`` or ``fontsize < 9``.

    References
    ----------
    (2) (the configuration) and (4) (the forward kinematics) of the paper.

    Examples
    --------
    >>> ax = chain_sketch()
    >>> "joints: the ends meet" in [t.get_text() for t in ax.texts]
    True
    """
    if theta is None:
        theta = np.deg2rad(CHAIN_ANGLES_DEG)
    theta = np.asarray(theta, dtype=float).ravel()
    if theta.size < 2 or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta must hold at least two finite angles, got {theta.size}")
    l = check_length("half_length", half_length)
    fs = _fontsize(fontsize)
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 3.2), layout="constrained")
    n = theta.size
    q = np.r_[0.0, 0.0, theta]
    X, Y = link_positions(q, l)
    (xt, yt), (xh, yh) = link_ends(q, l)
    for i in range(n):
        ax.plot([xt[i], xh[i]], [yt[i], yh[i]], "-", color=LINK_COLOR, lw=5,
                solid_capstyle="round", zorder=2)
    ax.quiver(np.zeros(n), np.zeros(n), X, Y, angles="xy", scale_units="xy", scale=1.0,
              color="tab:purple", width=0.004, zorder=3)
    ax.plot(X, Y, "o", color=CENTRE_COLOR, ms=8, zorder=4)
    ax.plot(xh[:-1], yh[:-1], "o", mfc="white", mec="k", ms=9, mew=1.5, zorder=5)
    ax.plot(0.0, 0.0, "kx", ms=11, mew=2.5, zorder=6)

    # what is given, what is returned, and the two facts
    ax.annotate(r"$\mathbf{p} = (p_x, p_y)$" "\n" "the mean of the centres", (0.0, 0.0),
                xytext=(0.0, 1.0 * l), fontsize=fs, ha="center", va="bottom",
                arrowprops=dict(arrowstyle="-", color="k", lw=0.8, shrinkB=6))
    ax.annotate("$(X_1, Y_1)$", (X[0], Y[0]), xytext=(X[0] - 1.1 * l, Y[0]),
                fontsize=fs, ha="right", va="center", color=CENTRE_COLOR,
                arrowprops=dict(arrowstyle="-", color=CENTRE_COLOR, lw=0.8))
    ax.annotate("$(X_N, Y_N)$", (X[-1], Y[-1]), xytext=(X[-1] + 1.1 * l, Y[-1]),
                fontsize=fs, ha="left", va="center", color=CENTRE_COLOR,
                arrowprops=dict(arrowstyle="-", color=CENTRE_COLOR, lw=0.8))
    ax.text(xt[0] - 0.2 * l, yt[0], "link 1 (tail)", fontsize=fs, ha="right",
            va="center", color=LINK_COLOR)
    ax.text(xh[-1] + 0.2 * l, yh[-1], f"link {n} = N (head)", fontsize=fs,
            ha="left", va="center", color=LINK_COLOR)
    joint = (n - 1) // 2
    ax.annotate("joints: the ends meet", (xh[joint], yh[joint]),
                xytext=(xh[joint], yh[joint] - 0.8 * l), fontsize=fs,
                ha="center", va="top",
                arrowprops=dict(arrowstyle="-", color="k", lw=0.8, shrinkB=6))
    k = n - 2                           # the arrow to the last-but-one centre
    ax.text(0.55 * X[k] + 0.25 * l, 0.55 * Y[k] + 0.1 * l, "offsets",
            fontsize=fs, ha="left", va="bottom", color="tab:purple")
    # the link angle of the tail link, to the dashed x-direction
    _angle_arc(ax, (X[0], Y[0]), 0.6 * l, 0.0, theta[0], r"$\theta_1$", fs,
               label_radius=1.6)
    xs, ys = np.r_[xt, xh], np.r_[yt, yh]
    ax.set_aspect("equal")
    ax.set_xlim(xs.min() - 2.6 * l, xs.max() + 2.6 * l)
    ax.set_ylim(ys.min() - 1.3 * l, max(ys.max(), 1.8 * l) + 0.4 * l)
    ax.axis("off")
    return ax
