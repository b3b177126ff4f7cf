"""The robot drawn: its links, link centres, centre of mass and head, and what is drawn with it.

- :data:`LINK_COLOR`, :data:`CENTRE_COLOR`, :func:`robot_axes`, :func:`draw_robot`: an
  equal-aspect axes in metres and the robot in a configuration ``q`` as in the paper's Fig. 6
  (links red, link centres blue).
- :func:`wave_configuration`, :func:`robot_gallery`, :func:`kinematics_grid`: shapes whose joint
  angles follow a sine wave along the body, one panel each (the static companion of
  :func:`snaketutor.widgets.kinematics_explorer`).
- :func:`draw_link_velocities`, :func:`draw_offsets`: arrows of the link-centre velocities (5)
  and of the link centres' offsets from the centre of mass (4).
- :func:`draw_corridor`, :func:`draw_rigid_body`: the corridor of the paper's Fig. 1 and a rigid
  body of the robot's length in it.

Figures read configurations; they never solve. All lengths are in metres; axes are labelled
with units.

References
----------
Figures 1 and 6 and equations (4) and (5) of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .._validation import check_chain, check_int, check_real
from ..kinematics import link_ends, link_positions, link_velocities, n_links_of
from ._arguments import checked

__all__ = [
    "LINK_COLOR",
    "CENTRE_COLOR",
    "robot_axes",
    "draw_robot",
    "wave_configuration",
    "robot_gallery",
    "kinematics_grid",
    "draw_link_velocities",
    "draw_offsets",
    "draw_corridor",
    "draw_rigid_body",
]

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


@checked()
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


@checked()
def wave_configuration(n: int, amplitude: float, phase: float = 0.0, phase_step: float = np.pi / 3,
                       heading: float = 0.0, p=(0.0, 0.0)) -> np.ndarray:
    """A configuration whose joint angles follow a sine wave along the body (for figures).

    ``phi_i = amplitude * sin(phase + (i - 1) * phase_step)`` for the joints ``i = 1..n-1``;
    the link angles ``theta`` satisfy ``D theta = phi`` and have the mean ``heading``.

    Parameters
    ----------
    n : int
        Number of links, ``n >= 2``.
    amplitude, phase, phase_step, heading : float
        Joint-angle amplitude, the wave's phase at the first joint, the phase step from one
        joint to the next, and the mean link angle [rad].
    p : (float, float)
        Centre of mass [m].

    Returns
    -------
    q : ndarray, shape (n+2,)
        ``(p_x, p_y, theta_1..theta_n)``.

    Examples
    --------
    >>> from snaketutor.kinematics import relative_angles
    >>> q = wave_configuration(3, 0.2, phase=np.pi / 2, phase_step=np.pi)
    >>> relative_angles(q[2:]).round(12).tolist(), bool(abs(q[2:].mean()) < 1e-15)
    ([0.2, -0.2], True)
    """
    n = check_chain("n", n)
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


@checked()
def robot_gallery(configurations, l, *, ncols: int = 2, panel_size=(3.5, 2.4), legend=True):
    """One panel per configuration, on shared axes, CoM (cross) and head (star) marked.

    Parameters
    ----------
    configurations : dict
        ``{title: q}``, each ``q`` of shape (N+2,).
    l : float
        Half the length of one link [m].
    ncols : int
        Panels per row.
    panel_size : (float, float)
        [in] width and height of one panel (two panels fill the book's 7 in column).

    Returns
    -------
    fig : matplotlib Figure
    """
    items = list(configurations.items())
    if not items:
        raise ValueError("configurations must hold at least one {title: q} entry")
    ncols = check_int("ncols", ncols, minimum=1)
    rows = -(-len(items) // ncols)
    fig, axes = plt.subplots(rows, ncols, figsize=(panel_size[0] * ncols, panel_size[1] * rows),
                             sharex=True, sharey=True, squeeze=False, layout="constrained")
    reach = max((np.asarray(q).size - 2) * l for _, q in items) * 1.05
    for k, ax in enumerate(axes.flat):
        if k >= len(items):
            ax.set_visible(False)
            continue
        title, q = items[k]
        robot_axes(ax, title=title)
        ax.title.set_fontsize(10)
        draw_robot(ax, q, l, linewidth=2.5)
        cx, cy = np.asarray(q, dtype=float)[:2]
        ax.set_xlim(cx - reach, cx + reach)
        ax.set_ylim(cy - 0.6 * reach, cy + 0.6 * reach)
        if k // ncols < rows - 1:
            ax.set_xlabel("")
        if k % ncols:
            ax.set_ylabel("")
    if legend:
        ax0 = axes.flat[0]
        ax0.plot([], [], "kx", mew=2, label="centre of mass p")
        ax0.plot([], [], "*", color="gold", mec="k", ms=10, label="head")
        ax0.legend(loc="upper left", fontsize=9)
    return fig


@checked(amplitudes_deg="reals", phase_steps_deg="reals", phase_deg="real", heading_deg="real")
def kinematics_grid(n: int = 6, l: float = 0.2, amplitudes_deg=(10.0, 25.0),
                    phase_steps_deg=(0.0, 60.0, 120.0), phase_deg: float = 90.0,
                    heading_deg: float = 0.0):
    """Static companion of :func:`snaketutor.widgets.kinematics_explorer`: a grid of shapes.

    One panel per (amplitude, phase step) pair of :func:`wave_configuration` (rows: amplitudes,
    columns: phase steps), each with the centre of mass (cross) and the head (star) marked.

    Returns
    -------
    fig : matplotlib Figure
    """
    configurations = {
        f"amplitude {amp:g}°, phase step {step:g}°": wave_configuration(
            n, np.deg2rad(amp), np.deg2rad(phase_deg), np.deg2rad(step), np.deg2rad(heading_deg))
        for amp in amplitudes_deg for step in phase_steps_deg
    }
    fig = robot_gallery(configurations, l, ncols=len(phase_steps_deg),
                        panel_size=(7.0 / len(phase_steps_deg), 2.2), legend=False)
    for ax in fig.axes:
        ax.title.set_fontsize(9)
    fig.suptitle(f"Joint-angle waves, N = {n} links, l = {l:g} m, phase {phase_deg:g}° "
                 "(cross: centre of mass p, star: head)", fontsize=10)
    return fig


@checked()
def draw_link_velocities(ax, q, qdot, l, *, scale: float = 1.0, color="tab:green",
                         head_only: bool = False, label=None):
    """Arrows of the link-centre velocities (5) at the link centres.

    Parameters
    ----------
    ax : matplotlib Axes
    q, qdot : array_like, shape (N+2,)
        Configuration and configuration velocity.
    l : float
        Half the length of one link [m].
    scale : float
        Arrow length [m] per [m/s] of speed.
    head_only : bool
        Draw only the head link's arrow.
    """
    X, Y = link_positions(q, l)
    Xd, Yd = link_velocities(q, qdot, l)
    sl = slice(-1, None) if head_only else slice(None)
    ax.quiver(X[sl], Y[sl], scale * Xd[sl], scale * Yd[sl], angles="xy", scale_units="xy",
              scale=1.0, color=color, width=0.006, label=label, zorder=4)
    return ax


@checked()
def draw_offsets(ax, q, l, *, color="tab:purple", label="offsets from p"):
    """Arrows from the centre of mass ``p`` to every link centre: ``-l K^T cos/sin(theta)`` of (4).
    """
    q = np.asarray(q, dtype=float)
    X, Y = link_positions(q, l)
    ax.quiver(np.full_like(X, q[0]), np.full_like(Y, q[1]), X - q[0], Y - q[1], angles="xy",
              scale_units="xy", scale=1.0, color=color, width=0.005, label=label, zorder=4)
    return ax


@checked(centre_xy="own")
def draw_corridor(ax, centre_xy, half_width: float, *, color="0.6", margin: float = 2.5):
    """Fill the walls of a corridor of half-width ``half_width`` around a centre line.

    The walls are the offset curves ``c(s) +- half_width n(s)`` of the centre line ``c``
    (``n`` its unit normal); everything beyond them is obstacle. The axes limits are set to the
    centre line's extent plus ``margin * half_width`` above and below, and in ``x`` to the
    centre line's extent less ``half_width`` at either end (where the offset walls stop).

    Parameters
    ----------
    ax : matplotlib Axes
    centre_xy : array_like, shape (M, 2)
        Points of the centre line [m], ordered along it.
    half_width : float
        Half the corridor's width [m].
    """
    half_width = check_real("half_width", half_width, positive=True)
    c = np.asarray(centre_xy, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] < 3:
        raise ValueError(f"centre_xy must have shape (M, 2) with M >= 3, got {c.shape}")
    t = np.gradient(c, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    normal = np.c_[-t[:, 1], t[:, 0]]
    upper, lower = c + half_width * normal, c - half_width * normal
    y_top = c[:, 1].max() + margin * half_width
    y_bot = c[:, 1].min() - margin * half_width
    x0, x1 = c[0, 0], c[-1, 0]
    ax.fill(np.r_[upper[:, 0], x1, x0], np.r_[upper[:, 1], y_top, y_top], color=color,
            label="obstacles", zorder=0)
    ax.fill(np.r_[lower[:, 0], x1, x0], np.r_[lower[:, 1], y_bot, y_bot], color=color, zorder=0)
    ax.plot(c[:, 0], c[:, 1], "k--", lw=1, label="centre line (the path)", zorder=1)
    ax.set_xlim(min(x0, x1) + half_width, max(x0, x1) - half_width)
    ax.set_ylim(y_bot, y_top)
    return ax


@checked()
def draw_rigid_body(ax, centre, heading: float, length: float, *, color="tab:orange",
                    label="rigid body of the same length", linewidth=5.0):
    """A straight body of ``length`` [m] centred at ``centre`` [m], along ``heading`` [rad]."""
    d = 0.5 * check_real("length", length, positive=True) * np.array([np.cos(heading),
                                                                      np.sin(heading)])
    cx, cy = np.asarray(centre, dtype=float).reshape(2)
    ax.plot([cx - d[0], cx + d[0]], [cy - d[1], cy + d[1]], "-", color=color, lw=linewidth,
            alpha=0.85, solid_capstyle="round", label=label, zorder=2)
    return ax
