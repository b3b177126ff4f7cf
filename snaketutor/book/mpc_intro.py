"""The ideas of MPC drawn: the receding horizon, a transcription's structure, the multipliers of
the limits, and what the snake's MPC trades off.

- :func:`draw_receding_horizon`: successive plans over time, the first piece of each, the one
  that is applied, highlighted; the closed loop is what the first pieces add up to.
- :func:`draw_sparsity`: the nonzero pattern of a matrix (a constraint Jacobian, a Hessian).
- :func:`draw_limit_multipliers`: a planned signal against its limits, and the multipliers of
  the two limits below it (nonzero only where the limit is active).
- :func:`draw_shape_tradeoff`: one plan of the snake's MPC (11)-(13): the head's velocity
  against the guidance vector (9) at the head, and the links' errors (8a).

The plans are recorded ones; nothing is solved here. Times are in seconds, lengths in metres.

References
----------
Equations (8a), (9), (11) and (12a) of the paper; Rawlings, Mayne and Diehl (2017), Chapters 1
and 8, for the receding horizon and the transcriptions.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_finite_array, check_int, check_real, renamed
from ..guidance import guidance_vector
from ..kinematics import head_position, head_velocity, link_positions
from ..model import current_vector
from ..paths import Path
from .draw.fields import draw_path
from .draw.robot import draw_robot, robot_axes
from .toolkit.arguments import checked

__all__ = ["draw_receding_horizon", "draw_sparsity", "draw_limit_multipliers",
           "draw_shape_tradeoff"]


#: colour of what is applied (the closed loop) in the receding-horizon figure
APPLIED_COLOR = "k"


def _steps(t0, dt, values):
    """Times and values of a piecewise-constant signal for ``ax.step(where="post")``."""
    values = np.asarray(values, dtype=float)
    t = t0 + dt * np.arange(len(values) + 1)
    return t, np.r_[values, values[-1:]]


@checked()
def draw_receding_horizon(ax_y, ax_u, dt, plans_y, plans_u, *, every: int = 5,
                          y_label: str = "output", u_label: str = "input",
                          y_target: float | None = None, u_limit: float | None = None,
                          cmap: str = "viridis", fontsize: float = 9.0,
                          legend_loc: str = "best"):
    """Successive MPC plans over time, their applied first pieces highlighted.

    Plan ``n`` is made at the sample ``t_n = n dt`` and covers ``[t_n, t_n + M dt]``. Every
    ``every``-th plan is drawn as a thin line (its output on ``ax_y``, its inputs as steps on
    ``ax_u``), its first interval thick: the only piece of it that is applied. The closed loop,
    in black, is made of the first pieces of *all* plans: the measured outputs
    ``plans_y[:, 0]`` and the applied inputs ``plans_u[:, 0]``. One legend, on ``ax_y``,
    names what both axes show.

    Parameters
    ----------
    ax_y, ax_u : matplotlib Axes
        For the output and for the input.
    dt : float
        Sampling interval [s], also the length of one interval of the plans.
    plans_y : array_like, shape (n_s, M+1)
        A predicted output of each plan (e.g. a position), ``plans_y[n, 0]`` the measured one.
    plans_u : array_like, shape (n_s, M)
        The planned inputs of each plan, held over each interval; ``plans_u[n, 0]`` is applied.
    every : int
        Draw every ``every``-th plan.
    y_label, u_label : str
        Axis labels, with units.
    y_target, u_limit : float, optional
        A target output (dotted line) and a symmetric input limit (dashed lines).
    cmap : str
        Colour map of the drawn plans (early to late).
    fontsize : float
        Font size of the legend [pt].
    legend_loc : str
        Where the legend goes on ``ax_y`` (matplotlib's ``loc``).

    Returns
    -------
    list of int
        The indices ``n`` of the plans drawn.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, (ax_y, ax_u) = plt.subplots(2, 1)
    >>> y = np.tile(np.linspace(0.0, 1.0, 5), (4, 1))
    >>> draw_receding_horizon(ax_y, ax_u, 0.1, y, np.ones((4, 4)), every=2)
    [0, 2]
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    dt = check_real("dt", dt, positive=True)
    every = check_int("every", every, minimum=1)
    plans_y = np.asarray(plans_y, dtype=float)
    plans_u = np.asarray(plans_u, dtype=float)
    if plans_y.ndim != 2 or plans_u.ndim != 2 or len(plans_y) != len(plans_u):
        raise ValueError("plans_y and plans_u must be 2-D, one row per plan, as many rows")
    if plans_y.shape[1] != plans_u.shape[1] + 1:
        raise ValueError(f"plans_y needs one column more than plans_u (M+1 outputs, M "
                         f"inputs), got {plans_y.shape[1]} and {plans_u.shape[1]}")
    n_s, M = plans_u.shape
    drawn = list(range(0, n_s, every))
    colours = plt.get_cmap(cmap)(np.linspace(0.0, 0.85, len(drawn)))
    for n, colour in zip(drawn, colours, strict=True):
        t0 = n * dt
        label = "plan made at $t_n$" if n == drawn[0] else None
        ax_y.plot(t0 + dt * np.arange(M + 1), plans_y[n], "-", color=colour, lw=1.2,
                  alpha=0.9, label=label)
        ax_y.plot(t0 + dt * np.arange(2), plans_y[n, :2], "-", color=colour, lw=4.0,
                  solid_capstyle="butt")
        ax_y.plot(t0, plans_y[n, 0], "o", color=colour, ms=5, zorder=4)
        ts, us = _steps(t0, dt, plans_u[n])
        ax_u.step(ts, us, where="post", color=colour, lw=1.2, alpha=0.9, label=label)
        ax_u.plot([t0, t0 + dt], [plans_u[n, 0]] * 2, "-", color=colour, lw=4.0,
                  solid_capstyle="butt")
    t_loop = dt * np.arange(n_s)
    ax_y.plot(t_loop, plans_y[:, 0], "-", color=APPLIED_COLOR, lw=1.8,
              label="closed loop (measured)")
    ts, us = _steps(0.0, dt, plans_u[:, 0])
    ax_u.step(ts, us, where="post", color=APPLIED_COLOR, lw=1.8,
              label="closed loop (applied)")
    ax_y.plot([], [], "-", color="0.5", lw=4.0, solid_capstyle="butt",
              label="its first piece, the one applied")
    if y_target is not None:
        ax_y.axhline(y_target, color="0.4", ls=":", lw=1.2, label="target")
    if u_limit is not None:
        for sign in (1.0, -1.0):
            ax_u.axhline(sign * u_limit, color="0.4", ls="--", lw=1.0,
                         label="input limit" if sign > 0 else None)
    ax_y.set_ylabel(y_label)
    ax_u.set_ylabel(u_label)
    ax_u.set_xlabel("time t [s]")
    handles, labels = {}, []
    for ax in (ax_y, ax_u):
        ax.grid(True, alpha=0.3)
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in handles:
                handles[label] = handle
                labels.append(label)
    ax_y.legend([handles[k] for k in labels], labels, fontsize=fontsize, loc=legend_loc)
    return drawn


@checked(pattern="own")
def draw_sparsity(ax, pattern, *, title: str | None = None, color: str = "tab:blue",
                  fontsize: float = 9.0):
    """The nonzero pattern of a matrix (a constraint Jacobian, a Hessian): one coloured cell
    per entry that can be nonzero, white elsewhere, rows downwards.

    Parameters
    ----------
    ax : matplotlib Axes
    pattern : array_like, shape (m, n)
        The matrix, or a boolean array of its structural nonzeros.
    title : str, optional
    color : str
        Colour of a nonzero entry's cell.
    fontsize : float
        Font size of the tick labels [pt]; the title's is at least 10.

    Returns
    -------
    int
        The number of nonzeros drawn.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> draw_sparsity(ax, [[1.0, 0.0], [2.0, 3.0]])
    3
    >>> plt.close(fig)
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.ticker import MaxNLocator

    if isinstance(pattern, np.ndarray) and pattern.dtype == bool:
        nonzero = pattern                      # the structural nonzeros, given as booleans
    else:
        nonzero = as_finite_array("pattern", pattern) != 0
    if nonzero.ndim != 2:
        raise ValueError(f"pattern must be a 2-D array, got shape {nonzero.shape}")
    m, n = nonzero.shape
    ax.imshow(nonzero, cmap=ListedColormap(["white", color]), vmin=0, vmax=1,
              interpolation="nearest", aspect="equal")
    ax.set_xlim(-0.5, n - 0.5)
    ax.set_ylim(m - 0.5, -0.5)
    ax.tick_params(labelsize=fontsize)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, integer=True))
    if title:
        ax.set_title(title, fontsize=max(fontsize, 10.0))
    return int(nonzero.sum())


@checked(steps="flag")
def draw_limit_multipliers(ax_value, ax_lam, t, value, limit, lam_upper, lam_lower, *,
                           steps: bool = False, value_label: str = "value",
                           lam_label: str = "multiplier λ", active_tol: float = 1e-6,
                           fontsize: float = 9.0):
    """A planned signal against its limits ``|value| <= limit``, the two multipliers below it.

    The signal is drawn on ``ax_value`` (as steps, held over each interval, when ``steps``),
    the limits dashed, and the samples where a limit is active (within ``active_tol``)
    ringed. The multipliers of the upper and of the lower limit are bars on ``ax_lam``, the
    lower one drawn downwards, so each bar sits on the side of its limit.

    Parameters
    ----------
    ax_value, ax_lam : matplotlib Axes
    t : array_like, shape (n,)
        Times of the samples [s] (the start of each interval when ``steps``).
    value : array_like, shape (n,)
        The signal.
    limit : float
        The symmetric limit, > 0.
    lam_upper, lam_lower : array_like, shape (n,)
        The multipliers (>= 0) of ``value <= limit`` and of ``-limit <= value``.
    steps : bool
        Draw the signal as held over each interval (an input).
    value_label, lam_label : str
        Axis labels, with units.
    active_tol : float
        A limit counts as active within this distance.
    fontsize : float
        Legend font size [pt].

    Returns
    -------
    ndarray of bool, shape (n,)
        Where a limit is active.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, (a, b) = plt.subplots(2, 1)
    >>> draw_limit_multipliers(a, b, [0, 1, 2], [1.0, 0.2, -1.0], 1.0,
    ...                        [0.3, 0.0, 0.0], [0.0, 0.0, 0.1]).tolist()
    [True, False, True]
    >>> plt.close(fig)
    """
    t, value, lam_upper, lam_lower = (np.asarray(v, dtype=float).ravel()
                                      for v in (t, value, lam_upper, lam_lower))
    limit = check_real("limit", limit, positive=True)
    if not len(t) == len(value) == len(lam_upper) == len(lam_lower):
        raise ValueError("t, value, lam_upper and lam_lower must have the same length")
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    if steps:
        ts, vs = _steps(t[0], dt, value)
        ax_value.step(ts, vs, where="post", color="tab:blue", lw=1.6, label=value_label)
    else:
        ax_value.plot(t, value, "o-", color="tab:blue", ms=3, lw=1.4, label=value_label)
    for sign in (1.0, -1.0):
        ax_value.axhline(sign * limit, color="0.3", ls="--", lw=1.0,
                         label="limits" if sign > 0 else None)
    active = limit - np.abs(value) <= active_tol
    x_mark = t + dt / 2 if steps else t
    ax_value.plot(x_mark[active], value[active], "o", mfc="none", mec="tab:red", ms=8,
                  mew=1.5, label="limit active")
    width = 0.8 * dt
    offset = dt / 2 if steps else 0.0
    ax_lam.bar(t + offset, lam_upper, width=width, color="tab:red",
               label="of the upper limit")
    ax_lam.bar(t + offset, -lam_lower, width=width, color="tab:purple",
               label="of the lower limit (drawn < 0)")
    ax_lam.axhline(0.0, color="k", lw=0.8)
    ax_value.set_ylabel(value_label)
    ax_lam.set_ylabel(lam_label)
    ax_lam.set_xlabel("time in the horizon t [s]")
    for ax in (ax_value, ax_lam):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=fontsize, loc="best")
    return active


@renamed(l="half_length")
@checked()
def draw_shape_tradeoff(ax, path: Path, q_plan, u_plan, current, half_length, *, k: float,
                        h: float, step: int = 0, arrow_scale: float = 0.4, window=None,
                        fontsize: float = 10.0):
    """What the snake's MPC trades off, on one plan: the head pulled along the field (9), the
    body fitted to the path.

    Drawn: the path; the plan's head trajectory; the robot at ``q_plan[step]``, and faintly
    at the end of the horizon (and now, ``q_plan[0]``, when ``step > 0``); at ``step``, the
    head's velocity ``pdot_N`` (5) for ``qdot = u + V_c,gen`` (3) and the guidance vector
    ``v_g,N`` (9) at the head, both as arrows from the head (``arrow_scale`` metres per m/s),
    the two costs written beside the head and below the body, and each link's error
    ``e_i = Phi(X_i, Y_i)`` (8a) as a segment from the link centre to ``(X_i, Y_i - e_i)``:
    for a path ``Phi = y - f(x)``, the paper's sinusoid among them, the error *is*
    this vertical offset and the segment ends on the path.

    Parameters
    ----------
    ax : matplotlib Axes
    path : snaketutor.paths.Path
    q_plan : array_like, shape (M+1, N+2)
        The plan's configurations.
    u_plan : array_like, shape (M, N+2)
        The plan's inputs.
    current : (float, float)
        The current estimate of the plan [m/s].
    half_length : float
        l [m], half the length of one link.
    k, h : float
        Gain and direction of the guidance field (9).
    step : int
        The stage ``j`` whose robot, errors and head velocities are drawn, ``0 <= j < M``.
    arrow_scale : float
        [m] of arrow per [m/s].
    window : (x_min, x_max, y_min, y_max), optional
        Axes limits [m]; by default the plan's extent plus a margin.
    fontsize : float
        Font size of the annotations [pt].

    Returns
    -------
    dict
        What was drawn, at ``step``: ``"head_velocity"`` and ``"guidance"`` (each shape
        (2,)) [m/s], ``"errors"`` (shape (N,)).
    """
    l = half_length
    q_plan = np.asarray(q_plan, dtype=float)
    u_plan = np.asarray(u_plan, dtype=float)
    M = len(u_plan)
    if q_plan.ndim != 2 or len(q_plan) != M + 1:
        raise ValueError(f"q_plan must have one row more than u_plan (M+1 = {M + 1} rows), "
                         f"got shape {q_plan.shape}")
    step = check_int("step", step, minimum=0)
    if step >= M:
        raise ValueError(f"step must be < M = {M} (a stage with an input), got {step}")
    if u_plan.shape[1:] != q_plan.shape[1:]:
        raise ValueError(f"u_plan must have the columns of q_plan (N+2 = {q_plan.shape[1]}), "
                         f"got shape {u_plan.shape}")
    n = q_plan.shape[1] - 2
    q = q_plan[step]
    qdot = u_plan[step] + current_vector(n, current)                 # (3)
    pdot = np.array(head_velocity(q, qdot, l), dtype=float)           # (5), head link
    hx, hy = head_position(q_plan, l)
    v_g = np.array(guidance_vector(path, hx[step], hy[step], k, h), dtype=float)  # (9)
    X, Y = link_positions(q, l)
    errors = np.asarray(path.phi(X, Y), dtype=float)                  # (8a)
    if window is None:
        pad = 0.5
        xs = np.r_[hx, q_plan[:, 0], X]
        ys = np.r_[hy, q_plan[:, 1], Y]
        window = (xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad)
    robot_axes(ax)
    draw_path(ax, path, (window[0] - 1, window[1] + 1, window[2] - 1, window[3] + 1))
    ax.plot(hx, hy, "-", color="goldenrod", lw=1.5, label="head's planned trajectory")
    draw_robot(ax, q_plan[-1], l, alpha=0.3, mark_com=False, linewidth=2.0,
               label="planned robot at the horizon's end")
    if step > 0:
        draw_robot(ax, q_plan[0], l, alpha=0.3, mark_com=False, linewidth=2.0)
    draw_robot(ax, q, l, mark_com=False, linewidth=3.0)
    for i in range(n):
        ax.plot([X[i], X[i]], [Y[i], Y[i] - errors[i]], "-", color="tab:purple", lw=1.6,
                label=r"link error $e_i = \Phi(X_i, Y_i)$" if i == 0 else None)
    for vec, colour, label in ((pdot, "tab:blue", r"head velocity $\dot{\mathbf{p}}_N$"),
                               (v_g, "tab:green", r"guidance $\mathbf{v}_{g,N}$")):
        ax.quiver(hx[step], hy[step], arrow_scale * vec[0], arrow_scale * vec[1],
                  angles="xy", scale_units="xy", scale=1.0, color=colour, width=0.006,
                  zorder=6, label=label)
    tip = np.array([hx[step], hy[step]]) + arrow_scale * v_g
    ax.annotate(r"head: $w_N\|\dot{\mathbf{p}}_N - \mathbf{v}_{g,N}\|^2$",
                xy=tip, xytext=(8, 4), textcoords="offset points", fontsize=fontsize,
                color="tab:green")
    ax.annotate(r"body: $\mathbf{e}_p^T\mathbf{Q}\,\mathbf{e}_p$",
                xy=(X.mean(), min(Y.min(), (Y - errors).min())), xytext=(0, -10),
                textcoords="offset points", fontsize=fontsize, color="tab:purple",
                ha="center", va="top")
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    return {"head_velocity": pdot, "guidance": v_g, "errors": errors}
