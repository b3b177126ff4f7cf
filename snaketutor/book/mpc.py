"""One MPC plan drawn: the predicted robots on the path, and the plan's signals against limits.

- :func:`~snaketutor.book.draw.robot.draw_link_ends`: both ends of every link (the joints and the
  two free ends) as dots.
- :func:`draw_prediction`: a recorded plan on the path, the predicted robots fading with time,
  the head's predicted trajectory and the guidance field (9) at the head.
- :func:`draw_plan_signals`: the plan's joint angles and inputs against their limits (11c),
  (11d).

The plans are recorded ones; nothing is solved here. All lengths are in metres.

References
----------
Equations (9), (11c) and (11d) of the paper.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_int, renamed
from ..guidance import guidance_vector
from ..kinematics import head_position, link_ends, relative_angles
from ..paths import Path
from .draw.fields import draw_path
from .draw.robot import LINK_COLOR, draw_robot, robot_axes
from .toolkit.arguments import checked

__all__ = ["draw_prediction", "draw_plan_signals"]


@renamed(l="half_length")
@checked()
def draw_prediction(ax, path: Path, q_plan, half_length, *, k: float, h: float, every: int = 5,
                    window=None, arrow_scale: float = 0.15):
    """An MPC plan drawn on the path: predicted robots, the head's trajectory, the field (9).

    The configurations ``q_plan[0], q_plan[every], ...`` (and the last) are drawn with an
    opacity fading from 1 (now) to 0.25 (the end of the horizon); the head's predicted
    positions are joined by a line, and the guidance vector ``chi`` (9) is drawn as an arrow at
    the head of each drawn configuration (length ``arrow_scale`` [m] per [m/s]).

    Parameters
    ----------
    ax : matplotlib Axes
    path : snaketutor.paths.Path
    q_plan : array_like, shape (M+1, N+2)
        The predicted configurations (a recorded plan; nothing is solved here).
    half_length : float
        l [m], half the length of one link.
    k, h : float
        Gain and direction of the guidance field (9).
    every : int
        Draw every ``every``-th configuration.
    window : (x_min, x_max, y_min, y_max), optional
        Axes limits [m]; by default the plan's extent plus a margin.
    """
    l = half_length
    q_plan = np.asarray(q_plan, dtype=float)
    every = check_int("every", every, minimum=1)
    hx, hy = head_position(q_plan, l)
    if window is None:
        (xt, yt), (xh, yh) = link_ends(q_plan, l)
        xs, ys = np.r_[xt.ravel(), xh.ravel()], np.r_[yt.ravel(), yh.ravel()]
        pad = 0.4
        window = (xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad)
    robot_axes(ax)
    draw_path(ax, path, (window[0] - 1, window[1] + 1, window[2] - 1, window[3] + 1))
    steps = list(range(0, len(q_plan), every))
    if steps[-1] != len(q_plan) - 1:
        steps.append(len(q_plan) - 1)
    alphas = np.linspace(1.0, 0.25, len(steps))
    for j, a in zip(steps, alphas, strict=True):
        draw_robot(ax, q_plan[j], l, alpha=a, mark_com=(j == 0), linewidth=2.5)
    ax.plot(hx, hy, "-", color="goldenrod", lw=1.5, label="head's predicted trajectory", zorder=3)
    cx, cy = guidance_vector(path, hx[steps], hy[steps], k, h)
    ax.quiver(hx[steps], hy[steps], arrow_scale * cx, arrow_scale * cy, angles="xy",
              scale_units="xy", scale=1.0, color="tab:green", width=0.004, zorder=4,
              label=r"guidance $\mathbf{v}_{g,N}$ (9) at the head")
    ax.plot([], [], "-", color=LINK_COLOR, lw=2.5, label="predicted robot (fading with time)")
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    return ax


@checked(q="configurations")
def draw_plan_signals(axes, t, q, u, *, joint_limit: float, angular_rate_limit: float,
                      linear_rate_limit: float):
    """The joint angles and inputs of a plan against their limits (11c), (11d), on three axes.

    Parameters
    ----------
    axes : three matplotlib Axes
        Joint angles [deg]; linear inputs u_px, u_py [m/s]; angular inputs [deg/s].
    t : array_like, shape (M+1,)
        Times of the plan [s].
    q : array_like, shape (M+1, N+2)
        Predicted configurations.
    u : array_like, shape (M, N+2)
        Inputs, held over each interval (drawn as steps).
    joint_limit, angular_rate_limit : float
        [rad], [rad/s].
    linear_rate_limit : float
        [m/s].
    """
    t, q, u = (np.asarray(v, dtype=float) for v in (t, q, u))
    if len(t) != len(q) or len(u) != len(q) - 1 or u.shape[1] != q.shape[1]:
        raise ValueError(f"t, q and u must be one plan: t (M+1,), q (M+1, N+2), u (M, N+2); "
                         f"got shapes {t.shape}, {q.shape} and {u.shape}")
    ax_phi, ax_lin, ax_ang = axes
    phi = np.rad2deg(relative_angles(q[:, 2:]))
    for i in range(phi.shape[1]):
        ax_phi.plot(t, phi[:, i], "o-", ms=2.5, lw=1.2, label=rf"$\phi_{i + 1}$")
    lim = np.rad2deg(joint_limit)
    for ax, value in ((ax_phi, lim), (ax_lin, linear_rate_limit),
                      (ax_ang, np.rad2deg(angular_rate_limit))):
        ax.axhline(value, color="k", ls="--", lw=1)
        ax.axhline(-value, color="k", ls="--", lw=1)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("time in the horizon t [s]")
    ax_phi.set_ylabel("joint angle φ [deg]")
    ax_phi.set_title("joint angles and limit (11c)")
    tt = np.r_[t[: len(u)], t[len(u)]]
    for i, name in enumerate(("$u_{p_x}$", "$u_{p_y}$")):
        ax_lin.step(tt, np.r_[u[:, i], u[-1, i]], where="post", lw=1.5, label=name)
    ax_lin.set_ylabel("linear input [m/s]")
    ax_lin.set_title("linear inputs and limit (11d)")
    for i in range(2, u.shape[1]):
        ax_ang.step(tt, np.rad2deg(np.r_[u[:, i], u[-1, i]]), where="post", lw=1.2,
                    label=rf"$u_{{\theta_{i - 1}}}$")
    ax_ang.set_ylabel("angular input [deg/s]")
    ax_ang.set_title("link-angle rates and limit (11d)")
    for ax in axes:
        ax.legend(fontsize=9, ncol=2, loc="best")
    return axes
