"""Paths as zero level sets of a potential, and the guidance vector field around them.

- :data:`PATH_WINDOW`, :func:`path_axes`: the default window of the path figures and an
  equal-aspect axes limited to it.
- :func:`draw_potential`: filled contours of the potential ``Phi`` with the path, its zero level
  set (6).
- :func:`draw_guidance_field`: streamlines or arrows of the guidance field (9).
- :func:`draw_guidance_decomposition`: the guidance vector (9) at a few points, split into its
  tangential part ``h R(pi/2) grad Phi`` and its normal part ``-k e grad Phi``.
- :func:`draw_guidance_case`, :func:`guidance_grid`: integral curves of (9) and their error
  ``|Phi|`` against the Lyapunov prediction (the static companion of
  :func:`snaketutor.widgets.guidance_explorer`).
- :func:`draw_path`: the path alone as a curve, for the figures of the robot on it.
- :func:`guidance_window`: a window that follows the path and a curve near it (the explorers'
  plotting window).

All lengths are in metres; axes are labelled with units.

References
----------
Equations (6) and (9) of the paper.
"""

from __future__ import annotations

import contourpy  # matplotlib's own dependency
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.ticker import MaxNLocator

from .._validation import as_finite_array, check_real
from ..guidance import check_direction, check_gain, guidance_vector, integral_curve
from ..paths import Circle, Path, Sinusoid, check_path
from ._arguments import checked
from .robot import robot_axes

__all__ = [
    "PATH_WINDOW",
    "path_axes",
    "draw_potential",
    "draw_guidance_field",
    "draw_guidance_decomposition",
    "draw_guidance_case",
    "guidance_grid",
    "draw_path",
    "guidance_window",
]

#: [m] default window (x_min, x_max, y_min, y_max) of the path figures
PATH_WINDOW = (-4.0, 4.0, -3.0, 3.0)


@checked()
def path_axes(ax=None, *, window=PATH_WINDOW, title: str | None = None):
    """Equal-aspect axes ``x [m]``, ``y [m]`` limited to ``window`` (a new figure if None)."""
    ax = robot_axes(ax, title=title)
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    return ax


def _grid(window, resolution):
    gx = np.linspace(window[0], window[1], resolution)
    gy = np.linspace(window[2], window[3], resolution)
    return np.meshgrid(gx, gy)


@checked()
def draw_potential(ax, path: Path, *, window=PATH_WINDOW, levels: int = 21,
                   resolution: int = 201, colorbar: bool = True, cmap: str = "RdBu_r"):
    """Filled contours of ``Phi`` with the path, the zero level set (6), drawn in black.

    The colour scale is centred on ``Phi = 0`` (blue below the path's level, red above).

    Returns
    -------
    The ``contourf`` set.
    """
    X, Y = _grid(window, resolution)
    with np.errstate(all="ignore"):
        Z = np.asarray(path.phi(X, Y), dtype=float)
    finite = Z[np.isfinite(Z)]
    lim = max(float(np.max(np.abs(finite))) if finite.size else 1.0, 1e-12)
    norm = TwoSlopeNorm(vmin=-lim, vcenter=0.0, vmax=lim)
    cs = ax.contourf(X, Y, Z, levels=np.linspace(-lim, lim, levels), cmap=cmap, norm=norm)
    ax.contour(X, Y, Z, levels=cs.levels, colors="k", linewidths=0.3, alpha=0.4)
    ax.contour(X, Y, Z, levels=[0.0], colors="k", linewidths=2.2)
    ax.plot([], [], "k-", lw=2.2, label=r"path $\Phi = 0$")
    if colorbar:
        ax.figure.colorbar(cs, ax=ax, shrink=0.85, label=r"$\Phi(x, y)$")
    path_axes(ax, window=window, title=ax.get_title() or path.name)
    return cs


@checked()
def draw_guidance_field(ax, path: Path, k: float, h: float, *, window=PATH_WINDOW,
                        kind: str = "stream", resolution: int = 41, density: float = 1.1,
                        color_by_speed: bool = True):
    """Streamlines (``kind="stream"``) or arrows (``"quiver"``) of the field (9), with the path.

    Arrows are normalised to one length (the speed is shown by colour), so the direction is
    readable where the field is strong and where it is weak.

    Returns
    -------
    The stream plot or quiver object.
    """
    if kind not in ("stream", "quiver"):
        raise ValueError(f"kind must be 'stream' or 'quiver', got {kind!r}")
    X, Y = _grid(window, resolution)
    with np.errstate(all="ignore"):
        U, V = guidance_vector(path, X, Y, k, h)
        speed = np.hypot(U, V)
        Z = np.asarray(path.phi(*_grid(window, 201)), dtype=float)
    with np.errstate(all="ignore"):
        log_speed = np.log10(np.where(speed > 0, speed, np.nan))
    finite = log_speed[np.isfinite(log_speed)]
    # colour range without the extremes (the speed vanishes at a critical point of Phi)
    lo, hi = (np.percentile(finite, [2, 100]) if finite.size else (0.0, 1.0))
    norm = plt.Normalize(vmin=lo, vmax=max(hi, lo + 1e-9))
    log_speed = np.nan_to_num(log_speed, nan=lo)
    if kind == "stream":
        art = ax.streamplot(X, Y, U, V, color=log_speed if color_by_speed else "0.3",
                            cmap="viridis", norm=norm if color_by_speed else None,
                            density=density, linewidth=0.8, arrowsize=0.9)
    else:
        n = np.where(speed > 0, speed, 1.0)
        if color_by_speed:
            art = ax.quiver(X, Y, U / n, V / n, log_speed, cmap="viridis", norm=norm,
                            angles="xy", pivot="mid", scale=resolution * 0.9, width=0.004)
        else:
            art = ax.quiver(X, Y, U / n, V / n, color="0.3", angles="xy", pivot="mid",
                            scale=resolution * 0.9, width=0.004)
    GX, GY = _grid(window, 201)
    ax.contour(GX, GY, Z, levels=[0.0], colors="k", linewidths=2.2)
    path_axes(ax, window=window, title=ax.get_title() or f"{path.name}: k = {k:g}, h = {h:+g}")
    return art


#: colours of the two parts of (9) and of their sum, in :func:`draw_guidance_decomposition`
_DECOMPOSITION_COLORS = {"tangential": "tab:blue", "normal": "tab:orange", "field": "k"}


@checked(ax="axes?")
def draw_guidance_decomposition(ax, path: Path, points, k: float, h: float, *,
                                window=PATH_WINDOW, levels=None, arrow_scale=None,
                                annotate: int | None = 0, fontsize: float = 10.0,
                                legend: bool = True):
    """The guidance vector (9) at a few points, drawn with its tangential and normal parts.

    At each point ``xi`` three arrows start: the tangential part ``h R(pi/2) grad Phi(xi)``
    (blue: along the level set through ``xi``), the normal part ``-k e(xi) grad Phi(xi)``
    (orange: across the level sets, towards the path) and their sum, the guidance vector
    ``chi(xi)`` of (9) (black). Thin dashed lines close the parallelogram of the sum. Behind
    them: a few level sets ``Phi = c`` (thin grey, labelled with ``c``) and the path, the zero
    level set (6), in black. All arrows share one scale, so their lengths compare.

    Parameters
    ----------
    ax : matplotlib Axes or None
        Where to draw; None makes a new figure of 7 x 4.4 in.
    path : snaketutor.paths.Path
        The path (its potential ``Phi``).
    points : array_like, shape (n, 2)
        The points ``xi`` [m] where the arrows start.
    k : float
        Guidance gain ``k > 0`` of (9).
    h : {1, -1}
        Direction of travel in (9).
    window : (x_min, x_max, y_min, y_max)
        The plotted region [m].
    levels : sequence of float, optional
        The level sets drawn besides the path; default six values spread over the window.
    arrow_scale : float, optional
        Drawn length [m] per 1 m/s of velocity; default makes the longest arrow a sixth of
        the window's width.
    annotate : int or None, default 0
        Index of the point whose arrows get text labels (None: no labels on the arrows).
    fontsize : float, default 10
        Size [pt] of the legend, the arrow labels and the level-set labels.
    legend : bool, default True
        Draw a legend naming the three arrows.

    Returns
    -------
    dict
        ``"tangential"``, ``"normal"``, ``"field"``: the three
        :class:`matplotlib.quiver.Quiver` objects (their ``U``, ``V`` are the vectors [m/s],
        their offsets the points), and ``"ax"``.

    Raises
    ------
    TypeError, ValueError
        For a ``path`` that is not a :class:`~snaketutor.paths.Path`, ``k <= 0``, ``h`` not 1
        or -1, or ``points`` not an array of finite pairs.

    References
    ----------
    (9) in the paper (and (6) for the path).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from snaketutor.paths import Sinusoid
    >>> art = draw_guidance_decomposition(None, Sinusoid(), [[0.5, 1.2]], k=2.7, h=-1)
    >>> t, n, chi = (float(art[name].U[0]) for name in ("tangential", "normal", "field"))
    >>> bool(np.isclose(t + n, chi))
    True
    """
    check_path(path)
    k = check_gain(k)
    h = check_direction(h)
    pts = as_finite_array("points", points, last_dim=2).reshape(-1, 2)
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 4.4), layout="constrained")
    px, py = pts[:, 0], pts[:, 1]
    phi, gx, gy = (np.asarray(v, dtype=float) * np.ones_like(px)
                   for v in path.phi_and_grad(px, py))
    parts = {
        "tangential": (-h * gy, h * gx),        # h R(pi/2) grad Phi; R(pi/2)(a, b) = (-b, a)
        "normal": (-k * phi * gx, -k * phi * gy),  # -k e grad Phi
    }
    parts["field"] = guidance_vector(path, px, py, k, h)     # chi, (9)
    parts["field"] = tuple(np.asarray(c, dtype=float) * np.ones_like(px) for c in parts["field"])
    if arrow_scale is None:
        longest = max(float(np.max(np.hypot(*v))) for v in parts.values())
        arrow_scale = (window[1] - window[0]) / 6 / max(longest, 1e-12)
    # the level sets and the path
    X, Y = _grid(window, 201)
    with np.errstate(all="ignore"):
        Z = np.asarray(path.phi(X, Y), dtype=float)
    if levels is None:
        finite = np.abs(Z[np.isfinite(Z)])
        top = float(np.percentile(finite, 60)) if finite.size else 1.0
        levels = MaxNLocator(6, symmetric=True).tick_values(-top, top)
    levels = np.unique(np.asarray(levels, dtype=float))
    levels = levels[levels != 0]
    if levels.size:
        cs = ax.contour(X, Y, Z, levels=levels, colors="0.6", linewidths=0.8,
                        linestyles="solid")
        ax.clabel(cs, fmt="%g", fontsize=fontsize)
    ax.contour(X, Y, Z, levels=[0.0], colors="k", linewidths=2.2)
    ax.plot([], [], "k-", lw=2.2, label=r"path $\Phi = 0$")
    ax.plot([], [], "-", color="0.6", lw=0.8, label=r"level sets $\Phi = c$")
    labels = {"tangential": r"tangential part $hR(\pi/2)\nabla\Phi$",
              "normal": r"normal part $-k\,e\,\nabla\Phi$",
              "field": r"guidance vector $\chi$ (9)"}
    widths = {"tangential": 0.006, "normal": 0.006, "field": 0.008}
    art = {}
    for name in ("tangential", "normal", "field"):
        u, v = parts[name]
        art[name] = ax.quiver(px, py, u, v, color=_DECOMPOSITION_COLORS[name], angles="xy",
                              scale_units="xy", scale=1.0 / arrow_scale, width=widths[name],
                              zorder=4 if name == "field" else 3, label=labels[name])
    # the parallelogram: tangential tip -> sum tip, normal tip -> sum tip
    (tu, tv), (nu, nv), (cu, cv) = (parts[n] for n in ("tangential", "normal", "field"))
    for i in range(len(px)):
        for du, dv in ((tu[i], tv[i]), (nu[i], nv[i])):
            ax.plot([px[i] + arrow_scale * du, px[i] + arrow_scale * cu[i]],
                    [py[i] + arrow_scale * dv, py[i] + arrow_scale * cv[i]],
                    ":", color="0.4", lw=1, zorder=2)
    ax.plot(px, py, "o", color="k", ms=4, zorder=5)
    if annotate is not None:
        i = int(annotate)
        for name, text in (("tangential", "tangential"), ("normal", "normal"),
                           ("field", r"$\chi$")):
            u, v = parts[name][0][i], parts[name][1][i]
            norm = max(float(np.hypot(u, v)), 1e-12)
            du, dv = u / norm, v / norm            # the label sits beyond the arrow's tip
            ax.annotate(text, (px[i] + arrow_scale * u, py[i] + arrow_scale * v),
                        xytext=(6 * du, 6 * dv), textcoords="offset points",
                        ha="left" if du > 0.3 else "right" if du < -0.3 else "center",
                        va="bottom" if dv > 0.3 else "top" if dv < -0.3 else "center",
                        fontsize=fontsize, color=_DECOMPOSITION_COLORS[name], zorder=6)
    path_axes(ax, window=window, title=ax.get_title() or None)
    if legend:      # below the axes, so that it hides no arrow
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2,
                  fontsize=fontsize, frameon=False)
    art["ax"] = ax
    return art


@checked(window="window_or_auto")
def draw_guidance_case(ax_plane, ax_error, path: Path, k: float, h: float, start,
                       *, duration: float = 6.0, dt: float = 0.01, window=PATH_WINDOW,
                       field: bool = True):
    """One integral curve of (9) in the plane and its ``|Phi(t)|`` on a log scale.

    The error panel also shows the Lyapunov prediction
    ``|Phi(0)| exp(-k int_0^t ||grad Phi||^2)`` (dashed), which the curve must follow.

    Returns
    -------
    t, xi : the integral curve (:func:`snaketutor.guidance.integral_curve`).

    Notes
    -----
    ``window="auto"`` follows the path and the curve: :func:`guidance_window` of the curve.
    """
    t, xi = integral_curve(path, start, k, h, duration, dt)
    if isinstance(window, str):
        if window != "auto":
            raise ValueError(f"window must be (x_min, x_max, y_min, y_max) or 'auto', "
                             f"got {window!r}")
        window = guidance_window(path, xi)
    if field:
        draw_guidance_field(ax_plane, path, k, h, window=window, density=0.7,
                            color_by_speed=False)
    else:
        path_axes(ax_plane, window=window)
    ax_plane.plot(xi[:, 0], xi[:, 1], "-", color="tab:red", lw=2, label="integral curve")
    ax_plane.plot(*xi[0], "o", color="tab:red", mec="k", label="start")
    ax_plane.plot(*xi[-1], ">", color="tab:red", mec="k", ms=8, label=f"t = {t[-1]:g} s")
    ax_plane.set_title(f"{path.name}\nk = {k:g}, h = {h:+g}", fontsize=9)
    phi, gx, gy = path.phi_and_grad(xi[:, 0], xi[:, 1])
    g2 = gx**2 + gy**2
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (g2[1:] + g2[:-1]) * np.diff(t))])
    floor = 1e-16
    ax_error.semilogy(t, np.maximum(np.abs(phi), floor), "-", color="tab:red", lw=2,
                      label=r"$|\Phi(\xi(t))|$")
    ax_error.semilogy(t, np.maximum(np.abs(phi[0]) * np.exp(-k * integral), floor), "k--", lw=1,
                      label=r"$|\Phi_0|\,e^{-k\int\|\nabla\Phi\|^2}$")
    ax_error.set_xlabel("t [s]")
    ax_error.set_ylabel(r"$|e| = |\Phi|$")
    ax_error.set_ylim(bottom=max(floor, min(1e-12, np.abs(phi).min() * 0.5 + floor)))
    ax_error.grid(True, which="both", alpha=0.3)
    return t, xi


@checked(cases="rows")
def guidance_grid(cases=None, *, duration: float = 6.0, dt: float = 0.01, window=PATH_WINDOW):
    """Static companion of :func:`snaketutor.widgets.guidance_explorer`: a grid of cases.

    Parameters
    ----------
    cases : list of dict, optional
        Each with keys ``path``, ``k``, ``h``, ``start``. The default shows the paper's
        sinusoid with a small and the paper's gain, the reverse direction, and a circle.

    Returns
    -------
    fig
    """
    if cases is None:
        cases = [
            dict(path=Sinusoid(), k=0.5, h=-1, start=(-1.0, -1.0)),
            dict(path=Sinusoid(), k=2.7, h=-1, start=(-1.0, -1.0)),
            dict(path=Sinusoid(), k=2.7, h=1, start=(-1.0, -1.0)),
            dict(path=Circle(2.0), k=2.7, h=-1, start=(0.2, 0.1)),
        ]
    # two cases side by side (the book's 7 in column), each its plane above its error
    ncols = min(len(cases), 2)
    rows = -(-len(cases) // ncols)
    fig, axes = plt.subplots(2 * rows, ncols, figsize=(7.0, 5.2 * rows), squeeze=False,
                             gridspec_kw={"height_ratios": [1.5, 1] * rows},
                             layout="constrained")
    for j, case in enumerate(cases):
        r, c = 2 * (j // ncols), j % ncols
        draw_guidance_case(axes[r, c], axes[r + 1, c], case["path"], case["k"], case["h"],
                           case["start"], duration=duration, dt=dt, window=window)
    for j in range(len(cases), rows * ncols):
        r, c = 2 * (j // ncols), j % ncols
        axes[r, c].set_visible(False)
        axes[r + 1, c].set_visible(False)
    axes[1, 0].legend(fontsize=9, loc="lower left")
    return fig


@checked()
def draw_path(ax, path: Path, window, *, resolution: int = 400, color="k", linewidth=1.5,
              label=r"path $\Phi = 0$", zorder=1):
    """Draw the path, the zero level set of ``Phi`` (6), inside ``window`` [m] as a curve.

    Parameters
    ----------
    ax : matplotlib Axes
    path : snaketutor.paths.Path
    window : (x_min, x_max, y_min, y_max)
        Region [m] in which the zero set is traced (on a ``resolution`` x ``resolution`` grid).
    """
    X, Y = _grid(window, resolution)
    with np.errstate(all="ignore"):
        Z = np.asarray(path.phi(X, Y), dtype=float)
    ax.contour(X, Y, Z, levels=[0.0], colors=[color], linewidths=linewidth, zorder=zorder)
    if label:
        ax.plot([], [], "-", color=color, lw=linewidth, label=label)
    return ax


@checked(aspect="positive?", points="own")
def guidance_window(path: Path, points, *, reach: float = 1.5, pad: float = 0.4,
                    min_width: float = 4.0, aspect: float | None = 4 / 3,
                    closed_extent: float = 12.0, resolution: int = 241):
    """A window [m] that holds ``points`` (e.g. an integral curve) and the path near them.

    The window is the bounding box of the points and of the part of the path, the zero set
    (6), that lies within ``reach`` of their bounding box; a
    closed piece of the path (a circle) of extent at most ``closed_extent`` that comes that
    near is taken whole. It is padded by ``pad``, at least ``min_width`` wide, and widened
    in x or y to the ratio ``aspect`` = width / height (for a panel of fixed shape with equal
    axes; None: as the bounding box is).

    Parameters
    ----------
    path : snaketutor.paths.Path
    points : array_like, shape (..., 2)
        Points that must be shown [m]; non-finite ones are ignored.

    Returns
    -------
    (x_min, x_max, y_min, y_max)

    Examples
    --------
    >>> from snaketutor.paths import Circle
    >>> x0, x1, y0, y1 = guidance_window(Circle(3.0), [(-1.0, -1.0), (-2.1, -2.1)])
    >>> bool(x0 < -3 < 3 < x1 and y0 < -3 < 3 < y1)
    True
    """
    reach = check_real("reach", reach, nonnegative=True)
    pad = check_real("pad", pad, nonnegative=True)
    if aspect is not None:
        aspect = check_real("aspect", aspect, positive=True)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        raise ValueError("points must hold at least one finite point (x, y)")
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    box = [x0 - reach, x1 + reach, y0 - reach, y1 + reach]          # the neighbourhood
    half = 0.5 * closed_extent
    search = (box[0] - half, box[1] + half, box[2] - half, box[3] + half)
    X, Y = _grid(search, resolution)
    with np.errstate(all="ignore"):
        Z = np.ma.masked_invalid(np.broadcast_to(np.asarray(path.phi(X, Y), dtype=float),
                                                 X.shape))
    keep = [pts]
    for line in contourpy.contour_generator(X, Y, Z).lines(0.0):
        if len(line) < 2:
            continue
        inside = ((line[:, 0] >= box[0]) & (line[:, 0] <= box[1])
                  & (line[:, 1] >= box[2]) & (line[:, 1] <= box[3]))
        if not inside.any():
            continue
        extent = np.ptp(line, axis=0).max()
        closed = np.allclose(line[0], line[-1]) and extent <= closed_extent
        keep.append(line if closed else line[inside])
    allp = np.vstack(keep)
    (x0, y0), (x1, y1) = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    if x1 - x0 < min_width:
        cx = 0.5 * (x0 + x1)
        x0, x1 = cx - 0.5 * min_width, cx + 0.5 * min_width
    width, height = x1 - x0, y1 - y0
    if aspect is None:
        pass
    elif width < aspect * height:
        cx = 0.5 * (x0 + x1)
        x0, x1 = cx - 0.5 * aspect * height, cx + 0.5 * aspect * height
    else:
        cy = 0.5 * (y0 + y1)
        y0, y1 = cy - 0.5 * width / aspect, cy + 0.5 * width / aspect
    return tuple(round(float(v), 3) for v in (x0, x1, y0, y1))
