"""A recorded closed loop animated: a matplotlib animation for notebooks, HTML players for pages.

- :func:`closed_loop_animation`: a matplotlib ``FuncAnimation`` of the run, at most
  ``max_frames`` frames.
- :func:`closed_loop_animation_html`: the same as a self-contained HTML player that embeds one
  PNG image per frame (``to_jshtml``).
- :func:`closed_loop_player_html`: a small self-contained SVG and JavaScript player that embeds
  only the link ends (4) of each frame; its script is the package data file ``player.js``.

Every function reads a :class:`snaketutor.results.SimulationResult`; nothing is solved.

References
----------
Section 4 and equation (4) of the paper.
"""

from __future__ import annotations

import functools
import hashlib
import json
from importlib.resources import files

import contourpy
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation

from ..._validation import check_int, check_real
from ...kinematics import head_position, link_ends, link_positions
from ...obstacles import check_obstacles
from ..draw.fields import draw_path
from ..draw.robot import CENTRE_COLOR, LINK_COLOR, robot_axes
from .arguments import checked
from .results import checked_result, result_path, result_window

__all__ = ["closed_loop_animation", "closed_loop_animation_html", "closed_loop_player_html"]


@functools.cache
def _player_js() -> str:
    """The player's script (the package data file ``player.js``), ``%(uid)s`` for its element."""
    return files("snaketutor.book.toolkit").joinpath("player.js").read_text(encoding="utf-8")


@checked()
def closed_loop_animation(result, *, max_frames: int = 40, interval: int = 150, path=None,
                          figsize=(7.0, 2.8), dpi: int = 100, trail: bool = True):
    """An animation of a recorded run (matplotlib ``FuncAnimation``), at most ``max_frames``.

    The frames are samples spread evenly over the run, the first and the last included. Embed
    it with :func:`closed_loop_animation_html` (which closes the figure), or save it yourself.

    Parameters
    ----------
    result : SimulationResult
    max_frames : int
        Upper bound on the number of frames (the embedded size grows with it).
    interval : int
        [ms] between frames when played.
    path : Path, optional
    figsize, dpi
        Size of each frame.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        With the attribute ``frame_indices`` (the samples shown).
    """
    result = checked_result(result)
    max_frames = check_int("max_frames", max_frames, minimum=1)
    interval = check_int("interval", interval, minimum=1)
    path = result_path(result, path)
    l = result.info["settings"]["half_length"]
    K = len(result.t) - 1
    frames = np.unique(np.round(np.linspace(0, K, min(max_frames, K + 1))).astype(int))
    fig, ax = plt.subplots(figsize=figsize, dpi=dpi, layout="constrained")
    window = result_window(result, slice(None), l, pad=0.3)
    robot_axes(ax)
    draw_path(ax, path, (window[0] - 1, window[1] + 1, window[2] - 1, window[3] + 1), label=None)
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    hx, hy = head_position(result.q, l)
    (trail_line,) = ax.plot([], [], ":", color="0.4", lw=1)
    (links_line,) = ax.plot([], [], "-", color=LINK_COLOR, lw=3, solid_capstyle="round")
    (centres,) = ax.plot([], [], "o", color=CENTRE_COLOR, ms=3)
    (head,) = ax.plot([], [], "*", color="gold", mec="k", ms=10)
    title = ax.set_title("")

    def update(k):
        (xt, yt), (xh, yh) = link_ends(result.q[k], l)
        # one polyline through all link ends (the links are joined at the joints)
        links_line.set_data(np.r_[xt, xh[-1]], np.r_[yt, yh[-1]])
        X, Y = link_positions(result.q[k], l)
        centres.set_data(X, Y)
        head.set_data([X[-1]], [Y[-1]])
        if trail:
            trail_line.set_data(hx[: k + 1], hy[: k + 1])
        err = np.abs(result.link_errors[k]).mean()
        title.set_text(f"t = {result.t[k]:5.1f} s    mean |e_p| = {err:.3f} m")
        return links_line, centres, head, trail_line, title

    anim = FuncAnimation(fig, update, frames=[int(k) for k in frames], interval=interval,
                         blit=False, repeat=True)
    anim.frame_indices = frames
    return anim


@checked()
def closed_loop_animation_html(result, *, max_frames: int = 40, **kwargs) -> str:
    """:func:`closed_loop_animation` as a self-contained HTML/JavaScript player (``to_jshtml``).

    The frames are embedded as PNG images; the figure is closed afterwards so the notebook does
    not show it a second time. Returns the HTML text (display it with ``IPython.display.HTML``).
    """
    anim = closed_loop_animation(result, max_frames=max_frames, **kwargs)
    try:
        markup = anim.to_jshtml(default_mode="once")
    finally:
        plt.close(anim._fig)
    return markup


@checked()
def closed_loop_player_html(result, *, max_frames: int = 200, fps: float = 10.0, path=None,
                            width_px: int = 760, uid: str | None = None,
                            obstacles=()) -> str:
    """A small self-contained HTML player (SVG and JavaScript) of a recorded run.

    The alternative to :func:`closed_loop_animation_html` for the web page: instead of one
    image per frame it embeds, per frame, only the ``N + 1`` link ends of the robot (computed
    here with :func:`snaketutor.kinematics.link_ends`, (4)), and the browser draws the links,
    the link centres (the midpoints of the ends), the head and its trail. A 15 s run at every
    sample is a few tens of kB, against ~16 kB per frame for embedded PNG frames.

    Parameters
    ----------
    result : SimulationResult
    max_frames : int
        Upper bound on the number of frames (samples spread evenly, first and last included).
    fps : float
        Frames per second when played (10 with delta = 0.1 s and every sample is real time).
    path : Path, optional
        Default: rebuilt from ``result.info["path"]``.
    width_px : int
        Width of the drawing [px].
    uid : str, optional
        The id of the HTML element (default derived from the data), for several players on one
        page.
    obstacles : sequence of snaketutor.obstacles.Disc
        Discs drawn (grey) in the field (beyond the paper); default none.

    Returns
    -------
    str
        HTML; display it with ``IPython.display.HTML``.
    """
    result = checked_result(result)
    max_frames = check_int("max_frames", max_frames, minimum=1)
    fps = check_real("fps", fps, positive=True)
    width_px = check_int("width_px", width_px, minimum=100)
    path = result_path(result, path)
    l = result.info["settings"]["half_length"]
    K = len(result.t) - 1
    frames = np.unique(np.round(np.linspace(0, K, min(max_frames, K + 1))).astype(int))
    x0, x1, y0, y1 = result_window(result, slice(None), l, pad=0.3)
    (xt, yt), (xh, yh) = link_ends(result.q[frames], l)
    ends = np.empty((len(frames), 2 * (result.n_links + 1)))
    ends[:, 0:-2:2], ends[:, 1:-2:2] = xt, -yt          # SVG's y axis points down: y -> -y
    ends[:, -2], ends[:, -1] = xh[:, -1], -yh[:, -1]
    hx, hy = head_position(result.q, l)
    gx, gy = np.linspace(x0 - 1, x1 + 1, 500), np.linspace(y0 - 1, y1 + 1, 300)
    GX, GY = np.meshgrid(gx, gy)
    with np.errstate(all="ignore"):
        Z = np.asarray(path.phi(GX, GY), dtype=float)
    lines = contourpy.contour_generator(GX, GY, Z).lines(0.0)

    def r3(a):  # [m], rounded to the millimetre
        return np.round(np.asarray(a, dtype=float), 3).tolist()

    data = {
        "ends": [r3(e) for e in ends], "t": r3(result.t[frames]),
        "err": np.round(np.abs(result.link_errors[frames]).mean(axis=1), 4).tolist(),
        "index": frames.tolist(), "head": r3(np.c_[hx, -hy].ravel()),
        "ms": int(round(1000 / fps)), "dot": round(0.03 * max(l / 0.2, 0.5), 3),
    }
    payload = json.dumps(data, separators=(",", ":"))
    uid = uid or "snaketutor-player-" + hashlib.sha1(payload.encode()).hexdigest()[:10]
    stroke = 0.02 * (x1 - x0) / 10
    discs_svg = "".join(
        f'<circle cx="{o.center[0]:.3f}" cy="{-o.center[1]:.3f}" r="{o.radius:.3f}" '
        f'fill="#bbb" stroke="none"/>' for o in check_obstacles("obstacles", obstacles))
    path_svg = discs_svg + "".join(
        f'<polyline points="{" ".join(f"{px:.3f},{-py:.3f}" for px, py in ln)}" fill="none" '
        f'stroke="black" stroke-width="{stroke:.4f}"/>' for ln in lines if len(ln) > 1)
    grid = []
    for gxv in range(int(np.ceil(x0)), int(np.floor(x1)) + 1):
        grid.append(f'<line x1="{gxv}" y1="{-y1}" x2="{gxv}" y2="{-y0}"/>'
                    f'<text x="{gxv}" y="{-y0 - 0.05:.2f}" font-size="{0.14 * (y1 - y0) / 3:.3f}"'
                    f' text-anchor="middle" fill="#666" stroke="none">{gxv}</text>')
    for gyv in range(int(np.ceil(y0)), int(np.floor(y1)) + 1):
        grid.append(f'<line x1="{x0}" y1="{-gyv}" x2="{x1}" y2="{-gyv}"/>'
                    f'<text x="{x0 + 0.05:.2f}" y="{-gyv - 0.04:.2f}" '
                    f'font-size="{0.14 * (y1 - y0) / 3:.3f}" fill="#666" stroke="none">'
                    f'{gyv}</text>')
    height_px = int(round(width_px * (y1 - y0) / (x1 - x0)))
    return (
        f'<div id="{uid}" class="snaketutor-player" style="max-width:{width_px}px">'
        f'<svg viewBox="{x0:.3f} {-y1:.3f} {x1 - x0:.3f} {y1 - y0:.3f}" width="100%" '
        f'style="max-height:{height_px}px;background:#fff;border:1px solid #ddd" '
        f'role="img" aria-label="animation of the robot following the path">'
        f'<g stroke="#e8e8e8" stroke-width="{stroke / 2:.4f}">{"".join(grid)}</g>'
        f'{path_svg}'
        f'<polyline class="trail" fill="none" stroke="#888" stroke-width="{stroke:.4f}" '
        f'stroke-dasharray="{3 * stroke:.4f} {3 * stroke:.4f}"/>'
        f'<polyline class="links" fill="none" stroke="#d62728" stroke-width="{0.05 * l / 0.2:.4f}"'
        f' stroke-linecap="round" stroke-linejoin="round"/>'
        f'<g class="centres" fill="#1f77b4"></g>'
        f'<circle class="head" r="{0.06 * max(l / 0.2, 0.5):.3f}" fill="gold" stroke="black" '
        f'stroke-width="{stroke / 2:.4f}"/></svg>'
        f'<div style="font-family:monospace;font-size:90%">'
        f'<button type="button">&#9654; play</button> '
        f'<input type="range" min="0" max="{len(frames) - 1}" value="0" step="1" '
        f'style="width:50%;vertical-align:middle" aria-label="frame"/> '
        f'<span class="label"></span> <span style="color:#666">(x, y in m; '
        f'{len(frames)} frames)</span></div>'
        f'<script type="application/json">{payload}</script>'
        f'<script>\n{_player_js() % {"uid": uid}}</script></div>'
    )
