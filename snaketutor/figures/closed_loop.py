"""A recorded closed loop of Section 4 drawn: the paper's Figs. 4, 5 and 6, and runs at a glance.

- :func:`figure4_angles_velocities`: Fig. 4, the joint angles and the configuration velocities
  (3) against the limits (11c), (11d).
- :func:`figure5_link_errors`: Fig. 5, each link's error (8a) over time.
- :func:`snapshot_indices`, :func:`figure6_snapshots`: Fig. 6, the robot
  on the path at a few times.
- :func:`closed_loop_summary`, :func:`closed_loop_grid`: one run at a glance (drawn by
  :func:`snaketutor.widgets.closed_loop_explorer`) and a grid of runs (its static companion).

Every function reads a :class:`snaketutor.simulation.SimulationResult`; nothing is solved. The
animations of a run are in :mod:`snaketutor.figures.player`.

References
----------
Section 4 and Figures 4, 5 and 6 of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from matplotlib.transforms import ScaledTranslation

from .._validation import check_int, check_real
from ..kinematics import head_position, link_ends
from ..model import kinematic_model
from ..paths import Path, check_path
from ..paths import y as _y
from ..scenario import SNAPSHOT_TIMES
from ..simulation import SimulationResult
from .fields import draw_path
from .robot import draw_robot, robot_axes

__all__ = [
    "snapshot_indices",
    "figure4_angles_velocities",
    "figure5_link_errors",
    "figure6_snapshots",
    "closed_loop_summary",
    "closed_loop_grid",
]



def _check_result(result):
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a snaketutor.simulation.SimulationResult (from "
                        f"simulate() or SimulationResult.load()), got {type(result).__name__}")
    return result


def _result_path(result, path=None) -> Path:
    """The run's path: ``path`` if given, else rebuilt from the potential recorded in ``info``."""
    if path is not None:
        return check_path(path)
    return Path.from_expression(result.info["path"])


def _result_window(result, indices, l, pad=0.5):
    (xt, yt), (xh, yh) = link_ends(result.q[indices], l)
    xs, ys = np.r_[xt.ravel(), xh.ravel()], np.r_[yt.ravel(), yh.ravel()]
    return (xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad)


def _error_unit(result) -> str:
    """The unit of e = Phi: metres when Phi = y - f(x) (a vertical offset), else Phi's own."""
    try:
        expr = _result_path(result).expr
        if sp.simplify(sp.diff(expr, _y) - 1) == 0:
            return "[m]"
    except (ValueError, TypeError):  # pragma: no cover - the recorded path is always parseable
        pass
    return "[unit of Φ]"


def snapshot_indices(result, times=SNAPSHOT_TIMES) -> list[int]:
    """Sample indices nearest to ``times`` [s] (those inside the run only).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> snapshot_indices(SimpleNamespace(t=np.arange(0, 15.05, 0.1)), (3, 6, 20))
    [30, 60]
    """
    t = np.asarray(result.t, dtype=float)
    out = []
    for s in times:
        s = check_real("times", float(s), nonnegative=True)
        if s <= t[-1] + 1e-9:
            out.append(int(np.argmin(np.abs(t - s))))
    return out


def figure4_angles_velocities(result, *, figsize=(7.0, 6.0)):
    """The paper's Fig. 4: joint angles phi (left) and configuration velocities qdot (right).

    Left: ``phi_i(t_k)`` [deg] with the limits ``+-phi_max`` of (11c). Right, as in the paper,
    the configuration velocities ``qdot = u + V_c,gen`` ((3), the TRUE current), drawn as the
    steps they are (the input is held over each interval): the linear ones [m/s] on top, the
    link-angle rates [deg/s] below. The limits of (11d) bound the INPUT ``u``, not ``qdot``:
    for the link angles the two coincide (the current does not turn the links), for the
    position the dashed lines ``+-u_max`` bound ``u`` and the dotted ones ``u_max + V_c`` bound
    ``qdot`` itself.

    Parameters
    ----------
    result : SimulationResult
        A recorded closed loop (nothing is solved).

    Returns
    -------
    matplotlib Figure

    References
    ----------
    Fig. 4, (3), (11c), (11d) of the paper.
    """
    result = _check_result(result)
    s = result.info["settings"]
    current = np.asarray(result.info["current"], dtype=float)
    t = result.t
    n = result.n_links
    qdot = kinematic_model(result.q[:-1], result.u, current)           # (3)
    tt = t                                                             # steps over [t_k, t_k+1)
    steps = np.vstack([qdot, qdot[-1:]])
    fig = plt.figure(figsize=figsize, layout="constrained")
    gs = fig.add_gridspec(2, 2)
    ax_phi = fig.add_subplot(gs[:, 0])
    ax_lin = fig.add_subplot(gs[0, 1])
    ax_ang = fig.add_subplot(gs[1, 1], sharex=ax_lin)
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, max(n - 1, 1)))
    phi = np.rad2deg(result.joint_angles)
    for i in range(n - 1):
        ax_phi.plot(t, phi[:, i], lw=1.3, color=colors[i], label=rf"$\phi_{i + 1}$")
    lim = np.rad2deg(s["joint_limit"])
    ax_phi.axhline(lim, color="k", ls="--", lw=1, label=rf"$\pm\phi_{{\max}}$ = ±{lim:g}° (11c)")
    ax_phi.axhline(-lim, color="k", ls="--", lw=1)
    ax_phi.set_ylabel("joint angle φ [deg]")
    ax_phi.set_title("relative joint angles φ = Dθ")
    vmax = s["linear_rate_limit"]
    for i, (name, color) in enumerate(((r"$\dot p_x$", "tab:blue"), (r"$\dot p_y$", "tab:orange"))):
        ax_lin.step(tt, steps[:, i], where="post", lw=1.4, color=color, label=name)
        for sign in (1, -1):
            ax_lin.axhline(sign * vmax + current[i], color=color, ls=":", lw=1)
    ax_lin.axhline(vmax, color="k", ls="--", lw=1, label=rf"$\pm u_{{\max}}$ = ±{vmax:g} m/s (11d)")
    ax_lin.axhline(-vmax, color="k", ls="--", lw=1)
    ax_lin.plot([], [], "k:", lw=1, label=r"$\pm u_{\max} + V_c$ (bound on $\dot q$)")
    ax_lin.set_ylabel("linear velocity [m/s]")
    ax_lin.set_title(r"configuration velocities $\dot q = u + V_{c,gen}$ (3)")
    wmax = np.rad2deg(s["angular_rate_limit"])
    for i in range(n):
        ax_ang.step(tt, np.rad2deg(steps[:, 2 + i]), where="post", lw=1.1,
                    color=plt.cm.plasma(i / max(n - 1, 1) * 0.85), label=rf"$\dot\theta_{i + 1}$")
    ax_ang.axhline(wmax, color="k", ls="--", lw=1, label=rf"±{wmax:g}°/s (11d)")
    ax_ang.axhline(-wmax, color="k", ls="--", lw=1)
    ax_ang.set_ylabel("link-angle rate [deg/s]")
    for ax in (ax_phi, ax_ang):
        ax.set_xlabel("time t [s]")
    for ax, ncol in ((ax_phi, 3), (ax_lin, 2), (ax_ang, 4)):
        ax.grid(True, alpha=0.3)
        ax.set_xlim(t[0], t[-1])
        # below its panel (and its x label), where it hides no curve; constrained layout
        # makes the room
        below = 0.3 if ax is ax_lin else 0.5                        # [in] below the axes
        ax.legend(fontsize=9, ncol=ncol, loc="upper center", handlelength=1.5,
                  columnspacing=1.0, bbox_to_anchor=(0.5, 0.0),
                  bbox_transform=ax.transAxes + ScaledTranslation(0, -below,
                                                                  fig.dpi_scale_trans))
    return fig


def figure5_link_errors(result, *, zoom_after: float | None = 3.0, figsize=(7.0, 3.4)):
    """The paper's Fig. 5: each link's error ``e_p,i(t_k) = Phi(X_i, Y_i)`` (8a) over time.

    With ``zoom_after`` a second panel repeats the curves from that time on, where the start-up
    no longer dominates the scale.

    Parameters
    ----------
    result : SimulationResult
    zoom_after : float or None
        [s] start of the zoomed panel; None for one panel.

    Returns
    -------
    matplotlib Figure
    """
    result = _check_result(result)
    t, e = result.t, result.link_errors
    n = result.n_links
    if zoom_after is not None:
        zoom_after = check_real("zoom_after", zoom_after, nonnegative=True)
        if zoom_after >= t[-1] - 1e-9:
            zoom_after = None          # nothing to zoom into: one panel
    panels = 1 if zoom_after is None else 2
    fig, axes = plt.subplots(1, panels, figsize=figsize, layout="constrained", squeeze=False)
    axes = axes[0]
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, n))
    unit = _error_unit(result)
    for ax in axes:
        for i in range(n):
            name = f"link {i + 1}" + (" (tail)" if i == 0 else " (head)" if i == n - 1 else "")
            ax.plot(t, e[:, i], lw=1.3, color=colors[i], label=name)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(r"link error $e_{p,i} = \Phi(X_i, Y_i)$ " + unit)
        ax.grid(True, alpha=0.3)
    axes[0].set_title("closed-loop link errors")
    axes[0].set_xlim(t[0], t[-1])
    if zoom_after is not None:
        keep = t >= zoom_after
        axes[1].set_xlim(zoom_after, t[-1])
        span = max(float(np.abs(e[keep]).max()), 1e-12)
        axes[1].set_ylim(-1.1 * span, 1.1 * span)
        axes[1].set_title(f"zoom: t ≥ {zoom_after:g} s")
    axes[-1].legend(fontsize=9, ncol=2, loc="lower right")
    return fig


def figure6_snapshots(result, times=SNAPSHOT_TIMES, *, path=None, ax=None, figsize=(7.0, 3.0),
                      trail: bool = True):
    """The paper's Fig. 6: the robot on the path at the samples nearest to ``times``.

    Links are red segments, link centres blue dots (as in the paper), the centre of mass a cross
    and the head a star; the head's trajectory is dotted.

    Parameters
    ----------
    result : SimulationResult
    times : sequence of float
        [s], default (3, 6, 10, 13) s, the paper's "roughly" stated times.
    path : Path, optional
        Default: rebuilt from ``result.info["path"]``.
    ax : matplotlib Axes, optional

    Returns
    -------
    ax
    """
    result = _check_result(result)
    path = _result_path(result, path)
    l = result.info["settings"]["half_length"]
    idx = snapshot_indices(result, times)
    if not idx:
        raise ValueError(f"times: none of {tuple(times)} s lies inside the run "
                         f"(0 to {result.t[-1]:g} s)")
    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    robot_axes(ax, title="the robot on the path near t = "
               + ", ".join(f"{result.t[k]:g}" for k in idx) + " s")
    window = _result_window(result, idx, l)
    if trail:
        hx, hy = head_position(result.q, l)
        keep = (hx > window[0]) & (hx < window[1])
        ax.plot(hx[keep], hy[keep], ":", color="0.5", lw=1, label="head's trajectory")
    draw_path(ax, path, (window[0] - 1, window[1] + 1, window[2] - 1, window[3] + 1))
    for j, k in enumerate(idx):
        draw_robot(ax, result.q[k], l, mark_com=True, mark_head=True,
                   label="links" if j == 0 else None)
        (xt, yt), (xh, yh) = link_ends(result.q[k], l)
        ax.annotate(f"t = {result.t[k]:g} s", (result.q[k, 0], max(yt.max(), yh.max()) + 0.12),
                    ha="center", va="bottom", fontsize=9)
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2] - 0.1, window[3] + 0.2)
    ax.legend(fontsize=9, loc="lower right")
    return ax


def closed_loop_summary(result, *, path=None, times=None, title: str | None = None,
                        figsize=(7.0, 3.4)):
    """One run at a glance: the robot at a few times on the path (left), link errors (right).

    Used by :func:`snaketutor.widgets.closed_loop_explorer`; reads a recorded result.

    Returns
    -------
    matplotlib Figure
    """
    result = _check_result(result)
    if times is None:
        end = result.t[-1]
        times = [end * f for f in (0.2, 0.45, 0.7, 0.9)]
    fig, (ax_r, ax_e) = plt.subplots(1, 2, figsize=figsize, layout="constrained",
                                     gridspec_kw={"width_ratios": [1.6, 1.0]})
    figure6_snapshots(result, times, path=path, ax=ax_r)
    m = result.metrics
    t, e = result.t, result.link_errors
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, result.n_links))
    for i in range(result.n_links):
        ax_e.plot(t, e[:, i], lw=1.1, color=colors[i])
    ax_e.set_xlabel("time t [s]")
    ax_e.set_ylabel(r"link errors $e_{p,i}$ " + _error_unit(result))
    ax_e.grid(True, alpha=0.3)
    ax_e.set_title(f"mean |e| = {m['avg_link_error']:.4f}\nactive = {m['active_constraints']}, "
                   f"failed solves = {m.get('failures', 0)}", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def closed_loop_grid(results, titles=None, *, ncols: int = 2, times=None,
                     panel_size=(3.5, 2.4)):
    """Static companion of the closed-loop explorer: one panel per precomputed run.

    Each panel shows the path, the head's trajectory and the robot at a few times, titled with
    the case and its average link error (Table 1's definition).

    Parameters
    ----------
    results : sequence of SimulationResult
    titles : sequence of str, optional
    ncols : int
        Panels per row (two fill the book's 7 in column).
    times : sequence of float, optional
        [s] snapshot times; default 25 %, 60 % and 95 % of each run.
    panel_size : (float, float)
        [in] width and height of one panel.

    Returns
    -------
    matplotlib Figure
    """
    results = [_check_result(r) for r in results]
    if not results:
        raise ValueError("results must hold at least one SimulationResult")
    titles = [None] * len(results) if titles is None else list(titles)
    if len(titles) != len(results):
        raise ValueError(f"titles must have one entry per result ({len(results)}), "
                         f"got {len(titles)}")
    ncols = check_int("ncols", ncols, minimum=1)
    nrows = -(-len(results) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel_size[0] * ncols, panel_size[1] * nrows),
                             layout="constrained", squeeze=False)
    for ax in axes.ravel()[len(results):]:
        ax.axis("off")
    for ax, res, name in zip(axes.ravel(), results, titles, strict=False):   # spare axes: off
        snap = times if times is not None else [res.t[-1] * f for f in (0.25, 0.6, 0.95)]
        figure6_snapshots(res, snap, ax=ax)
        label = f"{name}: " if name else ""
        ax.set_title(f"{label}mean |e| = {res.metrics['avg_link_error']:.4f}", fontsize=9)
        ax.legend().remove()
        for txt in list(ax.texts):
            txt.set_fontsize(9)
    return fig
