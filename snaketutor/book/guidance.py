"""The chapter *Guidance*: the field (9) decomposed, integral curves, and its explorers.

- :func:`draw_guidance_decomposition`, :func:`draw_guidance_case`, :func:`guidance_grid`: the
  field's parts at points, one integral curve and its error, a grid of cases (matplotlib);
- :func:`guidance_plane_svg`, :func:`guidance_error_svg`, ``guidance_curves``,
  :func:`guidance_static_explorer`: the kernel-free explorer (SVG);
- :func:`guidance_explorer`, ``guidance_figure``: the live explorer (ipywidgets) and its
  drawing.

References
----------
Equations (6), (9) and (10) of the paper.
"""

from __future__ import annotations

import html
import itertools
import math
import warnings
from collections.abc import Mapping, Sequence

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from .._validation import (
    as_finite_array,
    check_limit,
    check_real,
)
from ..guidance import (
    DivergedError,
    check_direction,
    check_gain,
    guidance_vector,
    integral_curve,
)
from ..paper import PAPER
from ..path_registry import PATHS, path_from_spec
from ..paths import Path, Sinusoid, check_path
from .draw.fields import PATH_WINDOW, draw_guidance_field, guidance_window, path_axes, plane_grid
from .toolkit.arguments import checked
from .toolkit.explorer import Control, StaticView, static_explorer
from .toolkit.live import LABEL_WIDTH, column, fill, live_output, side_label, wrap
from .toolkit.svg import RED, TICK_PX, Panel, fmt, legend_row, path_markup, plane_panel, svg_open

__all__ = ["draw_guidance_decomposition", "draw_guidance_case", "guidance_grid",
           "guidance_plane_svg", "guidance_error_svg", "guidance_static_explorer",
           "guidance_explorer", "GUIDANCE_PATHS"]


#: colours of the two parts of (9) and of their sum, in :func:`draw_guidance_decomposition`
_DECOMPOSITION_COLORS = {"tangential": "tab:blue", "normal": "tab:orange", "field": "k"}


@checked(ax="axes?", annotate="index?")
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
    if annotate is not None and not -len(px) <= int(annotate) < len(px):
        raise ValueError(f"annotate must be the index of one of the {len(px)} points "
                         f"(or None), got {int(annotate)}")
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
    X, Y = plane_grid(window, 201)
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

    Notes ----- ``window="auto"`` follows the path and the curve:
    :func:`~snaketutor.book.draw.fields.guidance_window` of the curve.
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
    """Static companion of :func:`snaketutor.book.guidance.guidance_explorer`: a grid of cases.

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
            dict(path=path_from_spec("circle"), k=2.7, h=-1, start=(0.2, 0.1)),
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
def guidance_plane_svg(path: Path, k: float, h: int, xi, *, window, width_px: int = 390,
                       arrows: int = 11) -> str:
    """An integral curve of (9) in the plane as a small SVG: the path (black), the directions
    of the field (grey arrows of one length), the curve (red) from its start (dot) to its
    end (arrowhead).

    Parameters
    ----------
    path : snaketutor.paths.Path
    k, h : float, {1, -1}
        Gain and direction of (9), for the arrows.
    xi : array_like, shape (n, 2)
        The curve [m] (:func:`snaketutor.guidance.integral_curve`).
    window : (x_min, x_max, y_min, y_max)
        [m] (equal axes), e.g. :func:`snaketutor.book.draw.fields.guidance_window`.
    width_px : int
    arrows : int
        Arrows across the width.

    Returns
    -------
    str
        SVG markup.
    """
    check_path(path)
    xi = np.asarray(xi, dtype=float).reshape(-1, 2)
    panel, height = plane_panel(window, width_px, left=46, right=8, bottom_extra=24)
    out = [svg_open(width_px, height, panel), "<defs>", panel.clip("c"), "</defs>",
           panel.axes("x [m]", "y [m]"), "<g clip-path='url(#c)'>"]
    # the field's directions on a coarse grid (the length does not show the speed)
    step = (panel.x1 - panel.x0) / arrows
    gx = panel.x0 + step * (np.arange(arrows) + 0.5)
    ny = max(int(round((panel.y1 - panel.y0) / step)), 1)
    gy = panel.y0 + (panel.y1 - panel.y0) / ny * (np.arange(ny) + 0.5)
    GX, GY = np.meshgrid(gx, gy)
    with np.errstate(all="ignore"):
        U, V = (np.broadcast_to(np.asarray(a, dtype=float), GX.shape)
                for a in guidance_vector(path, GX, GY, k, h))
    norm = np.hypot(U, V)
    ok = np.isfinite(norm) & (norm > 1e-12)
    length = 0.55 * step * panel.sx                                   # [px]
    d = []
    for x, y, u, v in zip(GX[ok], GY[ok], U[ok] / norm[ok], V[ok] / norm[ok], strict=True):
        ux, uy = u, -v                                                # pixels: y down
        tx, ty = panel.px(x) + 0.5 * length * ux, panel.py(y) + 0.5 * length * uy
        ax, ay = round(tx - length * ux), round(ty - length * uy)       # whole pixels
        bx, by = round(length * ux), round(length * uy)
        h1, h2 = (round(-5 * ux + 3 * uy), round(-5 * uy - 3 * ux)), \
            (round(-5 * ux - 3 * uy), round(-5 * uy + 3 * ux))
        d.append(f"M{ax} {ay}l{bx} {by}l{h1[0]} {h1[1]}m{-h1[0]} {-h1[1]}l{h2[0]} {h2[1]}")
    field = "".join(d).replace(" -", "-")
    out.append(f"<path class='field' d='{field}' fill='none' stroke='#8a8a8a' "
               f"stroke-width='1.2'/>")
    out.append(path_markup(panel, path, window))
    finite = np.all(np.isfinite(xi), axis=1)
    curve = xi[finite]
    out.append(f"<polyline class='curve' points='{panel.points(curve[:, 0], curve[:, 1])}'"
               f" fill='none' stroke='{RED}' stroke-width='2.5' stroke-linejoin='round'/>")
    out.append(f"<circle class='start' cx='{fmt(panel.px(curve[0, 0]))}' "
               f"cy='{fmt(panel.py(curve[0, 1]))}' r='5' fill='{RED}' stroke='black'/>")
    ex, ey = panel.px(curve[-1, 0]), panel.py(curve[-1, 1])
    back = curve[max(len(curve) - 8, 0)]
    dx, dy = ex - panel.px(back[0]), ey - panel.py(back[1])
    n = math.hypot(dx, dy)
    if n > 1e-9:
        ux, uy = dx / n, dy / n
        out.append(f"<polygon class='end' points='{fmt(ex + 6 * ux)},{fmt(ey + 6 * uy)} "
                   f"{fmt(ex - 6 * ux - 5 * uy)},{fmt(ey - 6 * uy + 5 * ux)} "
                   f"{fmt(ex - 6 * ux + 5 * uy)},{fmt(ey - 6 * uy - 5 * ux)}' fill='{RED}' "
                   f"stroke='black'/>")
    out.append("</g>")
    out.append(legend_row(
        [("<line x1='-7' y1='0' x2='7' y2='0' stroke='black' stroke-width='2.2'/>", "path"),
         (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{RED}' stroke-width='2.5'/>",
          "curve"),
         ("<path d='M-7 0L5 0l-5 -3M5 0l-5 3' stroke='#8a8a8a' fill='none' "
          "stroke-width='1.2'/>", "direction of χ")],
        panel.left + 8, height - 12))
    out.append("</svg>")
    return "".join(out)


#: [decades] the range of the error panel's log axis, 1e-12 to 1e2
_ERROR_DECADES = (-12.0, 2.0)


@checked()
def guidance_error_svg(path: Path, k: float, t, xi, *, width_px: int = 280,
                       height_px: int = 320) -> str:
    """``|Φ(ξ(t))|`` of an integral curve on a log scale (red) and the formula
    ``|Φ(0)| exp(-k ∫ ||∇Φ||² dt)`` of the Lyapunov argument (dashed), as a small SVG.

    The axis spans 1e-12 to 1e2 for every case, so cases compare at a glance.

    Parameters
    ----------
    path : snaketutor.paths.Path
    k : float
    t, xi : array_like, shapes (n,), (n, 2)
        The curve (:func:`snaketutor.guidance.integral_curve`).

    Returns
    -------
    str
        SVG markup.
    """
    check_path(path)
    k = check_real("k", k, nonnegative=True)
    t = as_finite_array("t", t)
    if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError(f"t must be at least two increasing times [s], got "
                         f"{np.array2string(t, threshold=6)}")
    xi = as_finite_array("xi", xi)
    if xi.shape != (len(t), 2):
        raise ValueError(f"xi must be one point (x, y) per time, shape ({len(t)}, 2), got "
                         f"shape {xi.shape}")
    with np.errstate(all="ignore"):
        phi, gx, gy = (np.asarray(a, dtype=float) for a in path.phi_and_grad(xi[:, 0], xi[:, 1]))
    g2 = gx**2 + gy**2
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (g2[1:] + g2[:-1]) * np.diff(t))])
    with np.errstate(all="ignore"):
        formula = np.abs(phi[0]) * np.exp(-k * integral)
    lo, hi = _ERROR_DECADES
    left, right, top = 64, 10, 8
    plot_w, plot_h = width_px - left - right, height_px - top - (2 * TICK_PX + 16 + 24)
    panel = Panel((t[0], t[-1], lo, hi), left, top, plot_w, plot_h, log_y=True)
    out = [svg_open(width_px, height_px, panel), "<defs>", panel.clip("c"), "</defs>",
           panel.axes("t [s]", "|e| = |Φ|", yticks=np.arange(lo, hi + 1, 3.0)),
           "<g clip-path='url(#c)'>"]
    floor = 10 ** (lo - 1)
    for name, values, style in (
            ("formula", formula, "stroke='black' stroke-width='1.4' stroke-dasharray='5 4'"),
            ("error", np.abs(phi), f"stroke='{RED}' stroke-width='2.5'")):
        ok = np.isfinite(values)
        v = np.clip(values[ok], floor, 10 ** (hi + 1))
        out.append(f"<polyline class='{name}' points='{panel.points(t[ok], v)}' "
                   f"fill='none' {style}/>")
    out.append("</g>")
    out.append(legend_row(
        [(f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{RED}' stroke-width='2.5'/>", "|Φ|"),
         ("<line x1='-7' y1='0' x2='7' y2='0' stroke='black' stroke-width='1.4' "
          "stroke-dasharray='5 4'/>", "formula (10)")],
        left + 8, height_px - 12))
    out.append("</svg>")
    return "".join(out)


# the static explorer's paths: label -> Path, from the registry's specifications
_GUIDANCE_PATHS = {label: path_from_spec(spec) for label, spec in
                   PATHS.menu("sinusoid", "line:0.5,0.5", "circle", "circle:3").items()}


_GUIDANCE_STARTS = ((-1.0, -1.0), (2.0, 2.5), (-3.0, 0.5))


class StepBudget:
    """The RK4 steps that curves integrated together may still take: all of them (a step of
    all cases at once counts one), retries at shorter steps included, count against
    ``max_explorer_steps`` (:mod:`snaketutor.limits`), and a step count beyond it is refused
    before it is taken."""

    def __init__(self):
        self.used = 0

    def take(self, steps: int, what: str) -> None:
        check_limit("max_explorer_steps", "duration", self.used + steps, what=what)
        self.used += steps


def _stable_curve(path, start, k, h, duration, dt, budget):
    """The integral curve of (9) from ``start``, its step cut (down to dt / 64) until RK4 is
    stable: far from a circle the field is stiff (``k ||grad Phi||^2 dt`` must stay small).
    The last finite curve is returned when none ends closer to the path than it starts; a
    DivergedError says so when none stayed finite."""
    curve, first = None, dt
    for _ in range(7):
        budget.take(math.ceil(duration / dt - 1e-9),
                    "duration / dt steps of all the curves, with the shorter steps of those "
                    "RK4 was not stable for")
        try:
            curve = integral_curve(path, start, k, h, duration, dt)
        except FloatingPointError:
            dt /= 2
            continue
        if _decreasing(path, curve[1]):
            break
        dt /= 2
    if curve is None:
        raise DivergedError(
            f"the integral curve of (9) for k = {k:g}, h = {h:+g} from ({start[0]:g}, "
            f"{start[1]:g}) m diverged at every step from {first:.3g} s down to "
            f"{2 * dt:.3g} s (RK4 is stable for about k |grad Phi|^2 dt < 2.8): choose a "
            "smaller dt or gain k, or a start nearer the path")
    return curve


def _decreasing(path, xi) -> bool:
    """Whether a computed curve is finite and ends no farther from the path than it starts."""
    if not np.all(np.isfinite(xi)):
        return False
    with np.errstate(all="ignore"):
        e0, e1 = (abs(float(path.phi(*xi[j]))) for j in (0, -1))
    return e1 <= e0 + 1e-9


def guidance_curves(path, cases, duration, dt, budget: StepBudget | None = None):
    """Integral curves of (9) for several ``(k, h, start)`` at once.

    The same RK4 steps as :func:`snaketutor.guidance.integral_curve` (``ceil(duration / dt)``
    equal steps, the field evaluated as in :func:`snaketutor.guidance.guidance_vector`),
    taken for all cases together; a case whose curve is not stable at this step (it ends
    farther from the path than it starts, or leaves the finite numbers, after which the batch
    steps it no further) is computed again, alone, with shorter steps (:func:`_stable_curve`).
    Every step, of every case and retry, counts against ``budget`` (a fresh
    :class:`StepBudget` when None).

    Returns
    -------
    dict ``(k, h, start) -> (t, xi)``

    Raises
    ------
    snaketutor.guidance.DivergedError
        For a case that diverged at every step tried, down to dt / 128.
    """
    from ..model import rk4_step

    K = np.array([c[0] for c in cases], dtype=float)
    H = np.array([float(c[1]) for c in cases])
    xi0 = np.array([c[2] for c in cases], dtype=float)
    n = max(1, math.ceil(duration / dt - 1e-9))
    step = duration / n
    budget = StepBudget() if budget is None else budget
    budget.take(n, "duration / dt steps of all the paths' curves")

    def field(xi, _u, K, H):
        ok = np.all(np.isfinite(xi), axis=1) & (np.abs(xi).max(axis=1) < 1e6)
        out = np.full_like(xi, np.nan)
        if ok.any():
            phi, gx, gy = path.phi_and_grad(xi[ok, 0], xi[ok, 1])
            k, h = K[ok], H[ok]
            out[ok, 0] = -h * gy - k * phi * gx           # (9), as guidance_vector
            out[ok, 1] = h * gx - k * phi * gy
        return out

    xi = np.full((n + 1, len(cases), 2), np.nan)
    xi[0] = xi0
    alive = np.ones(len(cases), dtype=bool)
    with np.errstate(all="ignore"):
        for i in range(n):
            # a case whose curve has left the finite numbers goes no further in the batch
            # (rk4_step takes finite states only): it is computed again, alone, below
            alive &= np.all(np.isfinite(xi[i]), axis=1)
            if not alive.any():
                break
            xi[i + 1, alive] = rk4_step(field, xi[i, alive], None, step, K[alive], H[alive])
    t = np.linspace(0.0, duration, n + 1)
    curves = {}
    for j, case in enumerate(cases):
        if _decreasing(path, xi[:, j]):
            curves[case] = (t, xi[:, j].copy())
        else:
            curves[case] = _stable_curve(path, case[2], case[0], case[1], duration, dt / 2,
                                         budget)
    return curves


@checked(k="positives", h="directions")
def guidance_static_explorer(paths: Mapping[str, Path] | None = None, k=(0.5, 1.0, 2.7, 6.0),
                             h=(-1, 1), starts: Sequence | None = None, *,
                             duration: float = 6.0, dt: float = 0.01,
                             uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.book.guidance.guidance_explorer`, interactive.

    For every path, gain ``k``, direction ``h`` and start, the integral curve of (9)
    (the RK4 steps of :func:`snaketutor.guidance.integral_curve`, taken for all cases of a path
    at once; the step is cut where the field is too stiff for it) is drawn in the plane
    (:func:`guidance_plane_svg`, in a window that holds the curves of every gain and the path
    near them, :func:`snaketutor.book.draw.fields.guidance_window`)
    and its error ``|Φ(t)|`` against the formula of the Lyapunov argument
    (:func:`guidance_error_svg`). The default grid has 4 paths x 4 gains x 2 directions x 3
    starts = 96 cases.

    Parameters
    ----------
    paths : mapping of str to Path, optional
        Label -> path; default the paper's sinusoid, a line, circles of radius 2 and 3 m.
    k : sequence of float
        Gains (the paper's 2.7 is shown first where present).
    h : sequence of {1, -1}
    starts : sequence of (float, float), optional
        [m]; default (-1, -1) (the paper's), (2, 2.5), (-3, 0.5).
    duration, dt : float
        [s] length of each curve, and the largest integration step.
    uid : str, optional

    Returns
    -------
    str
        HTML (:func:`~snaketutor.book.toolkit.explorer.static_explorer`).
    """
    paths = dict(_GUIDANCE_PATHS if paths is None else paths)
    for p in paths.values():
        check_path(p)
    starts = tuple(tuple(float(v) for v in s) for s in (starts or _GUIDANCE_STARTS))
    duration = check_real("duration", duration, positive=True)
    dt = check_real("dt", dt, positive=True)
    ks = tuple(float(v) for v in k)
    hs = tuple(int(v) for v in h)
    # all the paths' steps are refused at once, before any is taken; retries count later
    check_limit("max_explorer_steps", "duration", len(paths) * math.ceil(duration / dt - 1e-9),
                what=f"duration / dt steps x {len(paths)} paths")
    budget = StepBudget()                    # all the paths' curves and retries together
    curves, windows = {}, {}
    for label, p in paths.items():
        batch = guidance_curves(p, list(itertools.product(ks, hs, starts)), duration, dt,
                                budget)
        curves.update({(label, *case): c for case, c in batch.items()})
        # one window for all gains, so that moving the gain slider keeps the axes
        for hh, s in itertools.product(hs, starts):
            windows[label, hh, s] = guidance_window(
                p, np.vstack([batch[kk, hh, s][1] for kk in ks]))
    start_labels = tuple(f"({s[0]:g}, {s[1]:g}) m" + (" (the paper's)" if s == (-1.0, -1.0)
                                                      else "") for s in starts)
    controls = [
        Control("path", "path", tuple(paths), kind="select"),
        Control("k", "gain k", ks, default=2.7 if 2.7 in ks else None),
        Control("h", "direction h", hs, value_labels=tuple(f"h = {v:+d}" for v in hs),
                kind="select"),
        Control("start", "start", starts, value_labels=start_labels, kind="select"),
    ]

    def render(path, k, h, start):
        p = paths[path]
        t, xi = curves[path, k, h, start]
        with np.errstate(all="ignore"):
            e0, e1 = (abs(float(p.phi(*xi[j]))) for j in (0, -1))
        plane = guidance_plane_svg(p, k, h, xi, window=windows[path, h, start])
        error = guidance_error_svg(p, k, t, xi)
        where = f"({xi[-1, 0]:.2f}, {xi[-1, 1]:.2f}) m"
        alt_plane = (f"The {p.name} (black) with the directions of the guidance field (9) for "
                     f"k = {k:g}, h = {h:+d} (grey arrows) and the integral curve (red) from "
                     f"({start[0]:g}, {start[1]:g}) m to {where} after {t[-1]:g} s.")
        alt_error = (f"The path error |Φ| along the curve on a log scale, from {e0:.2g} at the "
                     f"start to {e1:.1e} at {t[-1]:g} s, on top of the dashed formula of the "
                     f"Lyapunov argument until the integrator's floor.")
        note = (f"{p.name}, k = {k:g}, h = {h:+d}, start ({start[0]:g}, {start[1]:g}) m: "
                f"|Φ| falls from {e0:.2g} to {e1:.1e} in {t[-1]:g} s; the curve ends at "
                f"{where}.")
        return StaticView((plane, error), (alt_plane, alt_error), note)

    return static_explorer(None, controls, render, uid=uid, max_width_px=760,
                           title="Integral curves of the guidance field (9), precomputed")


#: The explorer's ready-made paths (label -> specification for
#: :func:`snaketutor.path_registry.path_from_spec`, from
#: :data:`snaketutor.path_registry.PATHS`); None reads the text box.
GUIDANCE_PATHS = PATHS.menu("sinusoid", "line:0.5,0.5", "circle", typed=True)


def guidance_figure(choice, expression, k, h, x0, y0, duration):
    """The explorer's figure, or a message in words when the input cannot be drawn."""
    from IPython.display import HTML, display

    spec = GUIDANCE_PATHS[choice]
    try:
        path = path_from_spec(spec) if spec is not None else Path.from_expression(expression)
    except (ValueError, TypeError) as exc:
        display(HTML(f"<p style='color:#b00'><b>Cannot use this expression.</b> "
                     f"{html.escape(str(exc))}</p>"))
        return None
    fig, (ax_plane, ax_error) = plt.subplots(1, 2, figsize=(7.0, 3.6),
                                             gridspec_kw={"width_ratios": [1.4, 1]})
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            # the window follows the path near the start and the curve (a circle whole)
            t, xi = draw_guidance_case(ax_plane, ax_error, path, k, h, (x0, y0),
                                       duration=duration, dt=0.01, window="auto")
    except (FloatingPointError, ValueError) as exc:
        plt.close(fig)
        display(HTML(f"<p style='color:#b00'><b>The integral curve could not be computed.</b> "
                     f"{html.escape(str(exc))} (A typed potential may be undefined in part of "
                     f"the plane, e.g. log or sqrt of a negative number.)</p>"))
        return None
    ax_plane.legend(fontsize=9, loc="upper left", framealpha=0.85)
    ax_error.legend(fontsize=9, loc="lower left")
    final = abs(float(path.phi(*xi[-1])))
    ax_error.set_title(f"|Φ| at t = {t[-1]:g} s: {final:.1e}", fontsize=9)
    fig.tight_layout()
    plt.show()
    return path


def _guidance_alt(choice, expression, k, h, x0, y0, duration):
    path = f"the typed path {expression} = 0" if GUIDANCE_PATHS[choice] is None else \
        f"the path {choice}"
    return (f"Left: the integral curve of the guidance field (9) for {path}, gain k = {k:.2f}, "
            f"direction h = {h:+d}, from ({x0:g}, {y0:g}) m for {duration:g} s, drawn in red "
            "over the field's streamlines and the path in black. Right: its error |Φ| over "
            "time on a log scale, with the Lyapunov prediction dashed.")


guidance_figure.alt_text = _guidance_alt


def check_start(start) -> np.ndarray:
    """A start point (x0, y0) [m], or a ValueError naming ``start``."""
    xy = as_finite_array("start", start)
    if xy.shape != (2,):
        raise ValueError(f"start must be a point (x0, y0) [m], got shape {xy.shape}")
    return xy


@checked()
def guidance_explorer(k: float = PAPER.k, h: int = PAPER.h, start=PAPER.start,
                      duration: float = 6.0):
    """Path (ready-made or typed), gain k, direction h, start -> integral curve of (9), ``|Φ(t)|``.

    The typed potential is parsed safely (:meth:`snaketutor.paths.Path.from_expression`:
    checked against an allow-list, never evaluated); a refused or undefined expression is
    reported in words below the controls. The right panel shows ``|Φ(t)|`` on a log scale with
    the Lyapunov prediction ``|Φ(0)| exp(-k ∫ ||∇Φ||² dt)`` of (10); the plane's window follows
    the path near the start and the curve (:func:`snaketutor.book.draw.fields.guidance_window`).
    The static companions for the rendered book are
    :func:`snaketutor.book.guidance.guidance_grid` and, interactive without a kernel,
    :func:`snaketutor.book.guidance.guidance_static_explorer`.

    Parameters
    ----------
    k : float
        Initial gain (0.1 to 10).
    h : {1, -1}
        Initial direction; ``-1`` travels the paper's sinusoid towards +x.
    start : pair of floats
        Initial point [m], each coordinate within [-4, 4].
    duration : float
        Initial length of the curve [s] (1 to 20).

    Returns
    -------
    ipywidgets.VBox
    """
    k = check_gain(k)
    if not 0.1 <= k <= 10.0:
        raise ValueError(f"k must be between 0.1 and 10 in the explorer, got {k}")
    h = int(check_direction(h))
    x0, y0 = (float(v) for v in check_start(start))
    if not (-4 <= x0 <= 4 and -4 <= y0 <= 4):
        raise ValueError(f"start must lie in [-4, 4] x [-4, 4] in the explorer, got {(x0, y0)}")
    duration = check_real("duration", duration, positive=True)
    if not 1.0 <= duration <= 20.0:
        raise ValueError(f"duration must be between 1 and 20 s in the explorer, got {duration}")
    style = {"description_width": LABEL_WIDTH}
    common = dict(continuous_update=False, style=style, layout=fill())
    controls = {
        "choice": widgets.Dropdown(options=list(GUIDANCE_PATHS), description="path",
                                   style=style, layout=fill()),
        "expression": widgets.Text(value="y - 0.5*sin(1.5*x) - 0.2*x", description="Φ(x, y) =",
                                   placeholder="e.g. y - 0.5*sin(1.5*x)", **common),
        "k": widgets.FloatLogSlider(value=k, base=10, min=-1, max=1, step=0.05,
                                    description="gain k", readout_format=".2f", **common),
        # (its label is a widget of its own, beside it, as in the closed-loop explorer)
        "h": widgets.ToggleButtons(options=[("h = -1", -1), ("h = +1", 1)], value=h,
                                   style={"button_width": "80px"}),
        "x0": widgets.FloatSlider(value=x0, min=-4, max=4, step=0.1, description="start x [m]",
                                  **common),
        "y0": widgets.FloatSlider(value=y0, min=-4, max=4, step=0.1, description="start y [m]",
                                  **common),
        "duration": widgets.FloatSlider(value=duration, min=1, max=20, step=0.5,
                                        description="duration [s]", **common),
    }
    out = live_output(guidance_figure, controls)
    direction = widgets.HBox([side_label("direction"), controls["h"]],
                             layout=widgets.Layout(flex_flow="row wrap", align_items="center"))
    left = column([controls["choice"], controls["expression"], direction])
    right = column([controls[n] for n in ("k", "x0", "y0", "duration")])
    return widgets.VBox([wrap([left, right]), out])
