"""Paths as zero level sets of a potential, and the guidance vector field around them.

- :data:`PATH_WINDOW`, :func:`path_axes`: the default window of the path figures and an
  equal-aspect axes limited to it.
- :func:`draw_potential`: filled contours of the potential ``Phi`` with the path, its zero level
  set (6).
- :func:`draw_guidance_field`: streamlines or arrows of the guidance field (9).
- :func:`~snaketutor.book.guidance.draw_guidance_decomposition`: the guidance vector (9) at a few
  points, split into its tangential part ``h R(pi/2) grad Phi`` and its normal part ``-k e grad
  Phi``.
- :func:`~snaketutor.book.guidance.draw_guidance_case`,
  :func:`~snaketutor.book.guidance.guidance_grid`: integral curves of (9) and their error ``|Phi|``
  against the Lyapunov prediction (the static companion of
  :func:`snaketutor.book.guidance.guidance_explorer`).
- :func:`draw_path`: the path alone as a curve, for the figures of the robot on it.
- :func:`guidance_window`: a window that follows the path and a curve near it (the explorers'
  plotting window).

All lengths are in metres; axes are labelled with units.

References
----------
Equations (6) and (9) of the paper.
"""

from __future__ import annotations

import contourpy
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm

from ..._validation import as_finite_array, check_real
from ...guidance import guidance_vector
from ...paths import Path
from ..toolkit.arguments import checked
from .robot import robot_axes

__all__ = ["PATH_WINDOW", "path_axes", "draw_potential", "draw_guidance_field", "draw_path",
           "guidance_window"]


#: [m] default window (x_min, x_max, y_min, y_max) of the path figures
PATH_WINDOW = (-4.0, 4.0, -3.0, 3.0)


@checked()
def path_axes(ax=None, *, window=PATH_WINDOW, title: str | None = None):
    """Equal-aspect axes ``x [m]``, ``y [m]`` limited to ``window`` (a new figure if None)."""
    ax = robot_axes(ax, title=title)
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    return ax


def plane_grid(window, resolution):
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
    X, Y = plane_grid(window, resolution)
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
    X, Y = plane_grid(window, resolution)
    with np.errstate(all="ignore"):
        U, V = guidance_vector(path, X, Y, k, h)
        speed = np.hypot(U, V)
        Z = np.asarray(path.phi(*plane_grid(window, 201)), dtype=float)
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
    GX, GY = plane_grid(window, 201)
    ax.contour(GX, GY, Z, levels=[0.0], colors="k", linewidths=2.2)
    path_axes(ax, window=window, title=ax.get_title() or f"{path.name}: k = {k:g}, h = {h:+g}")
    return art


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
    X, Y = plane_grid(window, resolution)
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
    pts = as_finite_array("points", points, finite=False)   # non-finite ones are ignored
    if pts.ndim == 0 or pts.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), points (x, y) [m], got shape "
                         f"{pts.shape}")
    pts = pts.reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        raise ValueError("points must hold at least one finite point (x, y)")
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    box = [x0 - reach, x1 + reach, y0 - reach, y1 + reach]          # the neighbourhood
    half = 0.5 * closed_extent
    search = (box[0] - half, box[1] + half, box[2] - half, box[3] + half)
    X, Y = plane_grid(search, resolution)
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
