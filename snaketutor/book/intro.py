"""The introduction's figures: the corridor a snake robot fits through, a rigid body that does
not, and the block diagram of the scheme (Fig. 3).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import FancyBboxPatch

from .._validation import as_finite_array, check_real
from .toolkit.arguments import checked

__all__ = ["draw_corridor", "draw_rigid_body", "scheme_diagram"]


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
    c = as_finite_array("centre_xy", centre_xy)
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


@checked()
def scheme_diagram(ax=None):
    """The modules of the scheme and their signals, the paper's Fig. 3 redrawn.

    Guidance (9) -> MPC (11)-(12) -> low-level force/torque controller -> AIAUV, with the
    robot's configuration ``q`` fed back through the forward kinematics (4) and the link errors
    (8a): the link errors ``e_p`` go to the MPC, the head position ``p_N`` to the guidance, and
    the guidance's velocity ``v_{g,N}`` for the head to the MPC.

    Returns
    -------
    ax
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(10, 3.6))
    boxes = {  # name: (centre x, centre y, width, height, text)
        "guidance": (1.2, 3.0, 2.0, 1.1, "Guidance\nvector field (9)"),
        "mpc": (4.3, 3.0, 2.0, 1.1, "Kinematic MPC\n(11)–(12)"),
        "low": (7.3, 3.0, 2.0, 1.1, "Low-level\nforce/torque\ncontroller"),
        "robot": (10.0, 3.0, 1.6, 1.1, "AIAUV"),
        "kin": (5.8, 0.8, 4.4, 1.0,
                "Forward kinematics (4) and\nlink errors $e_{p,i} = \\Phi(X_i, Y_i)$ (8a)"),
    }
    for name, (x, y, w, h, text) in boxes.items():
        face = "#dbe9f6" if name in ("guidance", "mpc") else "#eeeeee"
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.05",
                                    fc=face, ec="k", lw=1.2))
        ax.text(x, y, text, ha="center", va="center", fontsize=10)

    def arrow(xy_from, xy_to, text=None, text_xy=None, connection="arc3"):
        ax.annotate("", xy=xy_to, xytext=xy_from,
                    arrowprops=dict(arrowstyle="-|>", lw=1.4, color="k",
                                    connectionstyle=connection, shrinkA=0, shrinkB=0))
        if text:
            ax.text(*text_xy, text, ha="center", va="bottom", fontsize=11)

    arrow((2.25, 3.0), (3.25, 3.0), r"$\mathbf{v}_{g,N}$", (2.75, 3.08))
    arrow((5.35, 3.0), (6.25, 3.0), r"$\mathbf{q}_r, \dot{\mathbf{q}}_r$", (5.8, 3.08))
    arrow((8.35, 3.0), (9.15, 3.0), r"$\tau$", (8.75, 3.08))
    # feedback: q from the robot down to the kinematics block
    ax.plot([10.85, 11.3, 11.3], [3.0, 3.0, 0.8], "k-", lw=1.4)
    arrow((11.3, 0.8), (8.05, 0.8), r"$\mathbf{q}$", (9.6, 0.86))
    # e_p up to the MPC, p_N to the guidance
    arrow((4.3, 1.35), (4.3, 2.4), r"$\mathbf{e}_p$", (4.55, 1.75))
    ax.plot([3.55, 1.2], [0.8, 0.8], "k-", lw=1.4)
    arrow((1.2, 0.8), (1.2, 2.4), r"$\mathbf{p}_N$", (1.5, 1.75))
    ax.set_xlim(0, 11.6)
    ax.set_ylim(0.1, 3.8)
    ax.set_aspect("equal")
    ax.axis("off")
    return ax
