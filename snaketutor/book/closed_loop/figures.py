"""A recorded closed loop of Section 4 drawn: the paper's Figs. 4, 5 and 6, and runs at a glance.

- :func:`figure4_angles_velocities`: Fig. 4, the joint angles and the configuration velocities
  (3) against the limits (11c), (11d).
- :func:`figure5_link_errors`: Fig. 5, each link's error (8a) over time.
- :func:`snapshot_indices`, :func:`figure6_snapshots`: Fig. 6, the robot
  on the path at a few times, each labelled with its time (:func:`label_rows` keeps the
  labels of robots close together apart).
- :func:`closed_loop_summary`, :func:`closed_loop_grid`: one run at a glance (drawn by
  :func:`snaketutor.book.closed_loop.live.closed_loop_explorer`) and a grid of runs (its
  static companion).

Every function reads a :class:`snaketutor.results.SimulationResult`; nothing is solved. The
animations of a run are in :mod:`snaketutor.book.toolkit.player`.

References
----------
Section 4 and Figures 4, 5 and 6 of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import patheffects

from ..._validation import check_int, check_real
from ...kinematics import head_position, link_ends
from ...model import kinematic_model
from ...scenario import SNAPSHOT_TIMES
from ..draw.fields import draw_path, guidance_window
from ..draw.robot import draw_robot, robot_axes
from ..toolkit.arguments import checked
from ..toolkit.results import checked_result, error_unit, result_path, result_window

__all__ = ["snapshot_indices", "figure4_angles_velocities", "figure5_link_errors",
           "figure6_snapshots", "closed_loop_summary", "closed_loop_grid", "label_rows"]


@checked(result="own")
def snapshot_indices(result, times=SNAPSHOT_TIMES) -> list[int]:
    """Sample indices nearest to ``times`` [s] (those inside the run only).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> snapshot_indices(SimpleNamespace(t=np.arange(0, 15.05, 0.1)), (3, 6, 20))
    [30, 60]
    """
    if isinstance(result, type) or not hasattr(result, "t"):
        raise TypeError(f"result must be a SimulationResult (or anything with its sample times "
                        f"t), got {type(result).__name__}")
    t = np.asarray(result.t, dtype=float)
    out = []
    for s in times:
        s = check_real("times", float(s), nonnegative=True)
        if s <= t[-1] + 1e-9:
            out.append(int(np.argmin(np.abs(t - s))))
    return out


@checked()
def figure4_angles_velocities(result, *, figsize=(7.0, 7.6)):
    """The paper's Fig. 4: joint angles phi and configuration velocities qdot, stacked.

    Top: ``phi_i(t_k)`` [deg] with the limits ``+-phi_max`` of (11c) (the paper's left
    panel). Middle and bottom, as in the paper's right panel, the configuration velocities
    ``qdot = u + V_c,gen`` ((3), the TRUE current), drawn as the steps they are (the input is
    held over each interval): the linear ones [m/s], then the link-angle rates [deg/s]. The
    limits of (11d) bound the INPUT ``u``, not ``qdot``: for the link angles the two coincide
    (the current does not turn the links), for the position the dashed lines ``+-u_max``
    bound ``u`` and the dotted ones ``u_max + V_c`` bound ``qdot`` itself. The three panels
    share the time axis; each legend sits to the right of its panel.

    Parameters
    ----------
    result : SimulationResult
        A recorded closed loop (nothing is solved).
    figsize : (float, float)
        [in] the figure's size; the default fits a book's column (7 in).

    Returns
    -------
    matplotlib Figure

    References
    ----------
    Fig. 4, (3), (11c), (11d) of the paper.
    """
    result = checked_result(result)
    s = result.info["settings"]
    t = result.t
    n = result.n_links
    currents = getattr(result, "true_currents", None)
    if (currents is not None and len(currents) and np.all(np.isfinite(currents))
            and np.ptp(currents, axis=0).max() > 0):                    # V_c(t) changes
        qdot = np.array(result.u, dtype=float)                         # (3), V_c(t_n)
        qdot[:, :2] += currents
        current = np.vstack([currents, currents[-1:]])
    else:
        current = (np.asarray(currents[0], dtype=float) if currents is not None
                   and len(currents) and np.all(np.isfinite(currents))
                   else np.asarray(result.info["current"], dtype=float))
        qdot = kinematic_model(result.q[:-1], result.u, current)       # (3)
    steps = np.vstack([qdot, qdot[-1:]])                               # over [t_k, t_k+1)
    fig, (ax_phi, ax_lin, ax_ang) = plt.subplots(3, 1, figsize=figsize, sharex=True,
                                                 layout="constrained")
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, max(n - 1, 1)))
    phi = np.rad2deg(result.joint_angles)
    for i in range(n - 1):
        ax_phi.plot(t, phi[:, i], lw=1.3, color=colors[i], label=rf"$\phi_{i + 1}$")
    lim = np.rad2deg(s["joint_limit"])
    ax_phi.axhline(lim, color="k", ls="--", lw=1, label=rf"$\pm${lim:g}° (11c)")
    ax_phi.axhline(-lim, color="k", ls="--", lw=1)
    ax_phi.set_ylabel("joint angle φ [deg]")
    ax_phi.set_title("relative joint angles φ = Dθ", fontsize=10)
    vmax = s["linear_rate_limit"]
    for i, (name, color) in enumerate(((r"$\dot p_x$", "tab:blue"),
                                       (r"$\dot p_y$", "tab:orange"))):
        ax_lin.step(t, steps[:, i], where="post", lw=1.4, color=color, label=name)
        for sign in (1, -1):
            if current.ndim == 1:
                ax_lin.axhline(sign * vmax + current[i], color=color, ls=":", lw=1)
            else:
                ax_lin.step(t, sign * vmax + current[:, i], where="post", color=color,
                            ls=":", lw=1)
    ax_lin.axhline(vmax, color="k", ls="--", lw=1, label=rf"$\pm${vmax:g} m/s (11d)")
    ax_lin.axhline(-vmax, color="k", ls="--", lw=1)
    ax_lin.plot([], [], "k:", lw=1, label=r"$\pm u_{\max} + V_c$")
    ax_lin.set_ylabel("linear [m/s]")
    ax_lin.set_title(r"configuration velocities $\dot q = u + V_{c,gen}$ (3)", fontsize=10)
    wmax = np.rad2deg(s["angular_rate_limit"])
    for i in range(n):
        ax_ang.step(t, np.rad2deg(steps[:, 2 + i]), where="post", lw=1.1,
                    color=plt.cm.plasma(i / max(n - 1, 1) * 0.85),
                    label=rf"$\dot\theta_{i + 1}$")
    ax_ang.axhline(wmax, color="k", ls="--", lw=1, label=rf"±{wmax:g}°/s (11d)")
    ax_ang.axhline(-wmax, color="k", ls="--", lw=1)
    ax_ang.set_ylabel("link-angle rate [deg/s]")
    ax_ang.set_xlabel("time t [s]")
    for ax in (ax_phi, ax_lin, ax_ang):
        ax.grid(True, alpha=0.3)
        ax.set_xlim(t[0], t[-1])
        ax.legend(fontsize=9, loc="center left", bbox_to_anchor=(1.01, 0.5),
                  borderaxespad=0.0)
    return fig


@checked()
def figure5_link_errors(result, *, zoom_after: float | None = 3.0, figsize=(7.0, 3.6)):
    """The paper's Fig. 5: each link's error ``e_p,i(t_k) = Phi(X_i, Y_i)`` (8a) over time.

    With ``zoom_after`` a second panel repeats the curves from that time on, where the start-up
    no longer dominates the scale. One legend, below the panels, names the links.

    Parameters
    ----------
    result : SimulationResult
    zoom_after : float or None
        [s] start of the zoomed panel; None for one panel.
    figsize : (float, float)
        [in] the figure's size; the default fits a book's column (7 in).

    Returns
    -------
    matplotlib Figure
    """
    result = checked_result(result)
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
    unit = error_unit(result)
    for ax in axes:
        for i in range(n):
            name = f"link {i + 1}" + (" (tail)" if i == 0 else " (head)" if i == n - 1 else "")
            ax.plot(t, e[:, i], lw=1.3, color=colors[i], label=name)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("time t [s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel(r"link error $e_{p,i} = \Phi(X_i, Y_i)$ " + unit)
    axes[0].set_title("closed-loop link errors", fontsize=10)
    axes[0].set_xlim(t[0], t[-1])
    if zoom_after is not None:
        keep = t >= zoom_after
        axes[1].set_xlim(zoom_after, t[-1])
        span = max(float(np.abs(e[keep]).max()), 1e-12)
        axes[1].set_ylim(-1.1 * span, 1.1 * span)
        axes[1].set_title(f"zoom: t ≥ {zoom_after:g} s", fontsize=10)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
               ncol=3, fontsize=9)
    return fig


@checked()
def figure6_snapshots(result, times=SNAPSHOT_TIMES, *, path=None, ax=None, figsize=(7.0, 3.1),
                      trail: bool = True, window=None):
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
    window : (x_min, x_max, y_min, y_max), optional
        [m] the region shown; default the snapshots' robots padded by 0.5 m.

    Returns
    -------
    ax
    """
    result = checked_result(result)
    path = result_path(result, path)
    l = result.info["settings"]["half_length"]
    idx = snapshot_indices(result, times)
    if not idx:
        raise ValueError(f"times: none of {tuple(times)} s lies inside the run "
                         f"(0 to {result.t[-1]:g} s)")
    own_figure = ax is None
    if own_figure:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    robot_axes(ax)
    ax.set_title("the robot near t = " + ", ".join(f"{result.t[k]:g}" for k in idx) + " s",
                 fontsize=10)
    if window is None:
        window = result_window(result, idx, l)
    window = tuple(float(v) for v in window)
    if trail:
        hx, hy = head_position(result.q, l)
        keep = (hx > window[0]) & (hx < window[1])
        ax.plot(hx[keep], hy[keep], ":", color="0.5", lw=1, label="head's trajectory")
    draw_path(ax, path, (window[0] - 1, window[1] + 1, window[2] - 1, window[3] + 1))
    anchors, texts = [], []
    for j, k in enumerate(idx):
        draw_robot(ax, result.q[k], l, mark_com=True, mark_head=True,
                   label="links" if j == 0 else None)
        (xt, yt), (xh, yh) = link_ends(result.q[k], l)
        anchors.append((float(result.q[k, 0]), float(max(yt.max(), yh.max())) + 0.08))
        texts.append(f"t = {result.t[k]:g} s")
    # labels of robots close together go on rows further up, so that none overlaps another
    fontsize = 9.0
    xlim, ylim = (window[0], window[1]), (window[2] - 0.1, window[3] + 0.2)
    for _ in range(2):   # the rows raise the top, which shrinks the scale: place them twice
        scale = _points_per_metre(ax, xlim, ylim)           # [pt/m], a lower estimate
        widths = [0.55 * fontsize * len(text) / scale for text in texts]   # [m], DejaVu Sans
        height = 1.35 * fontsize / scale                                  # [m]
        rows = label_rows(anchors, widths, height)
        top = max([y + (row + 1) * height for (_, y), row in zip(anchors, rows, strict=True)],
                  default=window[3])
        ylim = (ylim[0], max(window[3] + 0.2, top + 0.3 * height))
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    for text, (x, y), row in zip(texts, anchors, rows, strict=True):
        ax.annotate(text, (x, y + row * height), ha="center", va="bottom", fontsize=fontsize,
                    path_effects=[patheffects.withStroke(linewidth=3, foreground="white")])
    if own_figure:
        ax.legend(fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=3)
    else:
        ax.legend(fontsize=9, loc="lower right")
    return ax


def _points_per_metre(ax, xlim, ylim) -> float:
    """[pt/m] of an equal-aspect axes showing ``xlim`` x ``ylim`` in the box the figure gives
    it before any layout engine runs (a constrained layout then enlarges the box a little:
    the estimate errs towards wider labels, i.e. labels further apart)."""
    fig = ax.figure
    box = ax.get_position(original=True)
    width = box.width * fig.get_figwidth() * 72.0
    height = box.height * fig.get_figheight() * 72.0
    return min(width / (xlim[1] - xlim[0]), height / (ylim[1] - ylim[0]))


@checked()
def label_rows(anchors, widths, height: float, gap: float = 0.0) -> list[int]:
    """Rows for labels so that no two overlap: label ``i`` is a box of width ``widths[i]``
    centred on ``anchors[i][0]`` with its bottom at ``anchors[i][1] + row * height`` (y up, any
    one unit); each label, in order, takes the lowest row where it overlaps none placed before.

    Examples
    --------
    >>> label_rows([(0, 0), (0.5, 0), (3, 0), (0.2, 5)], [1, 1, 1, 1], 0.5)
    [0, 1, 0, 0]
    """
    if len(widths) != len(anchors):
        raise ValueError(f"anchors and widths must have one entry per label each, got "
                         f"{len(anchors)} anchors and {len(widths)} widths")
    placed, rows = [], []
    for (x, y), w in zip(anchors, widths, strict=True):
        row = 0
        while True:
            box = (x - w / 2, x + w / 2, y + row * height, y + (row + 1) * height)
            if not any(box[0] < b[1] + gap and b[0] < box[1] + gap and box[2] < b[3]
                       and b[2] < box[3] for b in placed):
                break
            row += 1
        placed.append(box)
        rows.append(row)
    return rows


@checked()
def closed_loop_summary(result, *, path=None, times=None, title: str | None = None,
                        figsize=(7.0, 3.4)):
    """One run at a glance: the robot at a few times on the path (left), link errors (right).

    Used by :func:`snaketutor.book.closed_loop.live.closed_loop_explorer`; reads a recorded
    result. The left panel shows the whole run and the path near it
    (:func:`snaketutor.book.draw.fields.guidance_window`): a small closed path, such as a circle
    the robot does not reach, is shown whole.

    Returns
    -------
    matplotlib Figure
    """
    result = checked_result(result)
    if times is None:
        end = result.t[-1]
        times = [end * f for f in (0.2, 0.45, 0.7, 0.9)]
    fig, (ax_r, ax_e) = plt.subplots(1, 2, figsize=figsize, layout="constrained",
                                     gridspec_kw={"width_ratios": [1.6, 1.0]})
    # the region shown holds the whole run and the path near it (a small closed path whole)
    path = result_path(result, path)
    l = result.info["settings"]["half_length"]
    (xt, yt), (xh, yh) = link_ends(result.q, l)
    window = guidance_window(path, np.c_[np.r_[xt.ravel(), xh.ravel()],
                                         np.r_[yt.ravel(), yh.ravel()]],
                             reach=1.0, pad=0.4, min_width=0.0, aspect=None)
    m = result.metrics
    t, e = result.t, result.link_errors
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, result.n_links))
    for i in range(result.n_links):
        ax_e.plot(t, e[:, i], lw=1.1, color=colors[i])
    ax_e.set_xlabel("time t [s]")
    ax_e.set_ylabel(r"link errors $e_{p,i}$ " + error_unit(result))
    ax_e.grid(True, alpha=0.3)
    ax_e.set_title(f"mean |e| = {m['avg_link_error']:.4f}\nactive = {m['active_constraints']}, "
                   f"failed solves = {m.get('failures', 0)}", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    # the robots last: their labels are placed on the figure as laid out; the legend below
    # the axes, where it covers no robot
    figure6_snapshots(result, times, path=path, ax=ax_r, window=window)
    ax_r.title.set_fontsize(10)
    ax_r.legend(fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=3,
                frameon=False)
    return fig


@checked()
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
    times : sequence of float, optional
        [s] snapshot times; default 25 %, 60 % and 95 % of each run.

    Returns
    -------
    matplotlib Figure
    """
    results = [checked_result(r) for r in results]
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
