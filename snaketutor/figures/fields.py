"""Paths as zero level sets of a potential, and the guidance vector field around them.

- :data:`PATH_WINDOW`, :func:`path_axes`: the default window of the path figures and an
  equal-aspect axes limited to it.
- :func:`draw_potential`: filled contours of the potential ``Phi`` with the path, its zero level
  set (6).
- :func:`draw_guidance_field`: streamlines or arrows of the guidance field (9).
- :func:`draw_guidance_case`, :func:`guidance_grid`: integral curves of (9) and their error
  ``|Phi|`` against the Lyapunov prediction (the static companion of
  :func:`snaketutor.widgets.guidance_explorer`).
- :func:`draw_path`: the path alone as a curve, for the figures of the robot on it.

All lengths are in metres; axes are labelled with units.

References
----------
Equations (6) and (9) of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm

from ..guidance import guidance_vector, integral_curve
from ..paths import Circle, Path, Sinusoid
from .robot import robot_axes

__all__ = [
    "PATH_WINDOW",
    "path_axes",
    "draw_potential",
    "draw_guidance_field",
    "draw_guidance_case",
    "guidance_grid",
    "draw_path",
]

#: [m] default window (x_min, x_max, y_min, y_max) of the path figures
PATH_WINDOW = (-4.0, 4.0, -3.0, 3.0)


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


def draw_guidance_case(ax_plane, ax_error, path: Path, k: float, h: float, start,
                       *, duration: float = 6.0, dt: float = 0.01, window=PATH_WINDOW,
                       field: bool = True):
    """One integral curve of (9) in the plane and its ``|Phi(t)|`` on a log scale.

    The error panel also shows the Lyapunov prediction
    ``|Phi(0)| exp(-k int_0^t ||grad Phi||^2)`` (dashed), which the curve must follow.

    Returns
    -------
    t, xi : the integral curve (:func:`snaketutor.guidance.integral_curve`).
    """
    t, xi = integral_curve(path, start, k, h, duration, dt)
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
