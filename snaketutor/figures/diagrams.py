"""The scheme of the paper as a block diagram: its modules and the signals between them.

- :func:`scheme_diagram`: the paper's Fig. 3 redrawn, the guidance (9), the kinematic MPC
  (11)-(12), the low-level controller and the robot, with the feedback through the forward
  kinematics (4) and the link errors (8a).

References
----------
Figure 3 of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.patches import FancyBboxPatch

from ._arguments import checked

__all__ = ["scheme_diagram"]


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
