"""The small SVG kit of the static explorers: panels with axes and ticks, legends, the robot.

A ``Panel`` maps a window of the plane (metres) or of a plot onto pixels and draws its
frame, grid and ticks; ``svg_open`` opens an image of it; :func:`robot_svg` draws the robot
(4) as the matplotlib figures do (red links, blue centres, the centre of mass a black cross,
the head a gold star). The colours and fonts are those of the matplotlib figures. All lengths
are in metres.

References
----------
Equation (4) of the paper.
"""

from __future__ import annotations

import html
import math

import contourpy
import numpy as np

from ..._validation import (
    check_int,
    check_length,
    renamed,
)
from ...kinematics import link_ends, link_positions
from ...paths import Path
from .arguments import checked

__all__ = ["robot_svg"]


# colours as in the matplotlib figures (tab:red links, tab:blue centres)
RED, BLUE, GRID, INK = "#d62728", "#1f77b4", "#e3e3e3", "#222"


FONT = "font-family='DejaVu Sans, Verdana, Arial, sans-serif'"


TICK_PX, LABEL_PX = 13, 14      # >= 12 px (9 pt) where an image is shown at its own size


# --------------------------------------------------------------------------------------------
# small SVG plots
# --------------------------------------------------------------------------------------------

def fmt(v: float, nd: int = 1) -> str:
    """A number for SVG: rounded to ``nd`` decimals, no trailing zeros, no ``-0``."""
    return "%g" % (round(float(v), nd) + 0.0)


def simplify(x, y, tol: float = 0.3) -> np.ndarray:
    """Indices of the points of a polyline that keep it within ``tol`` of itself
    (Ramer-Douglas-Peucker; the first and last point are kept)."""
    pts = np.c_[np.asarray(x, dtype=float), np.asarray(y, dtype=float)]
    n = len(pts)
    if n < 3:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, d = pts[i], pts[j] - pts[i]
        seg = pts[i + 1: j] - a
        length = math.hypot(*d)
        dist = (np.hypot(seg[:, 0], seg[:, 1]) if length == 0
                else np.abs(d[0] * seg[:, 1] - d[1] * seg[:, 0]) / length)
        m = int(np.argmax(dist))
        if dist[m] > tol:
            stack += [(i, i + 1 + m), (i + 1 + m, j)]
            keep[i + 1 + m] = True
    return np.flatnonzero(keep)


def nice_ticks(lo: float, hi: float, target: int = 6) -> np.ndarray:
    raw = (hi - lo) / max(target, 1)
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw * 0.999)
    start = math.ceil(lo / step - 1e-9) * step
    return np.round(np.arange(start, hi + 1e-9 * step, step), 10)


def tick_label(v: float) -> str:
    s = f"{v:.10g}"
    return s.replace("-", "\u2212") if s != "-0" else "0"


class Panel:
    """The plot area of an SVG: a data window mapped onto a pixel box (y up, optionally log)."""

    def __init__(self, window, left, top, width, height, *, log_y=False):
        self.x0, self.x1, self.y0, self.y1 = (float(v) for v in window)
        self.left, self.top, self.width, self.height = left, top, width, height
        self.log_y = log_y
        self.sx = width / (self.x1 - self.x0)
        self.sy = height / (self.y1 - self.y0)

    def px(self, x):
        return self.left + (np.asarray(x, dtype=float) - self.x0) * self.sx

    def py(self, y):
        y = np.asarray(y, dtype=float)
        if self.log_y:
            y = np.log10(np.maximum(y, 1e-300))
        return self.top + (self.y1 - y) * self.sy

    def points(self, x, y, nd: int = 1, tol: float | None = 0.3) -> str:
        """``x,y x,y ...`` in pixels; with ``tol`` only the points needed to keep the line
        within ``tol`` pixels of itself (:func:`simplify`)."""
        px, py = self.px(x), self.py(y)
        if tol is not None:
            keep = simplify(px, py, tol)
            px, py = px[keep], py[keep]
        return " ".join(f"{fmt(a, nd)},{fmt(b, nd)}" for a, b in zip(px, py, strict=True))

    def transform(self) -> str:
        """The SVG transform from data coordinates (equal axes: sx == sy) to pixels."""
        return (f"matrix({fmt(self.sx, 4)} 0 0 {fmt(-self.sy, 4)} "
                f"{fmt(self.left - self.x0 * self.sx, 3)} {fmt(self.top + self.y1 * self.sy, 3)})")

    def clip(self, cid: str) -> str:
        return (f"<clipPath id='{cid}'><rect x='{fmt(self.left)}' y='{fmt(self.top)}' "
                f"width='{fmt(self.width)}' height='{fmt(self.height)}'/></clipPath>")

    def axes(self, xlabel: str, ylabel: str, *, xticks=None, yticks=None) -> str:
        """Grid, frame, tick labels and axis labels."""
        xt = nice_ticks(self.x0, self.x1, max(3, int(self.width // 70))) if xticks is None \
            else np.asarray(xticks)
        if self.log_y:
            yt = np.asarray(yticks)
            ylab = [f"1e{int(round(v)):d}".replace("-", "\u2212") if v != 0 else "1"
                    for v in yt]
            ypos = self.top + (self.y1 - yt) * self.sy
        else:
            yt = nice_ticks(self.y0, self.y1, max(3, int(self.height // 45))) \
                if yticks is None else np.asarray(yticks)
            ylab = [tick_label(v) for v in yt]
            ypos = self.py(yt)
        xpos = self.px(xt)
        bottom, right = self.top + self.height, self.left + self.width
        out = [f"<g stroke='{GRID}' stroke-width='1'>"]
        out += [f"<line x1='{fmt(x)}' y1='{fmt(self.top)}' x2='{fmt(x)}' y2='{fmt(bottom)}'/>"
                for x in xpos]
        out += [f"<line x1='{fmt(self.left)}' y1='{fmt(y)}' x2='{fmt(right)}' y2='{fmt(y)}'/>"
                for y in ypos]
        out.append(f"</g><rect x='{fmt(self.left)}' y='{fmt(self.top)}' width='{fmt(self.width)}' "
                   f"height='{fmt(self.height)}' fill='none' stroke='#555' stroke-width='1'/>")
        out.append(f"<g fill='{INK}' font-size='{TICK_PX}' text-anchor='middle'>")
        out += [f"<text x='{fmt(x)}' y='{fmt(bottom + TICK_PX + 3)}'>{tick_label(v)}</text>"
                for x, v in zip(xpos, xt, strict=True)]
        out.append("</g>")
        out.append(f"<g fill='{INK}' font-size='{TICK_PX}' text-anchor='end'>")
        out += [f"<text x='{fmt(self.left - 4)}' y='{fmt(y + 4.5)}'>{lab}</text>"
                for y, lab in zip(ypos, ylab, strict=True)]
        out.append("</g>")
        out.append(f"<text x='{fmt(self.left + self.width / 2)}' "
                   f"y='{fmt(bottom + 2 * TICK_PX + 8)}' font-size='{LABEL_PX}' "
                   f"text-anchor='middle' fill='{INK}'>{html.escape(xlabel)}</text>")
        cy = self.top + self.height / 2
        out.append(f"<text x='13' y='{fmt(cy)}' font-size='{LABEL_PX}' text-anchor='middle' "
                   f"fill='{INK}' transform='rotate(-90 13 {fmt(cy)})'>"
                   f"{html.escape(ylabel)}</text>")
        return "".join(out)


def plane_panel(window, width_px: int, *, left: int, right: int, bottom_extra: int,
                 top: int = 8):
    """The x-y plane of ``window`` (x0, x1, y0, y1) [m] at equal scale in an SVG
    ``width_px`` wide: its :class:`Panel` and the SVG's height (the ticks, their labels and
    ``bottom_extra`` pixels below, e.g. for a legend)."""
    plot_w = width_px - left - right
    x0, x1, y0, y1 = (float(v) for v in window)
    plot_h = plot_w * (y1 - y0) / (x1 - x0)
    height = int(math.ceil(top + plot_h + 2 * TICK_PX + 16 + bottom_extra))
    return Panel((x0, x1, y0, y1), left, top, plot_w, plot_h), height


def svg_open(width: int, height: int, panel: Panel) -> str:
    """The SVG element; ``data-window`` records the panel's data window (x0 x1 y0 y1, log10
    of y on a log axis) so that a test, or a reader of the markup, can map pixels back."""
    window = " ".join(fmt(v, 4) for v in (panel.x0, panel.x1, panel.y0, panel.y1))
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"viewBox='0 0 {width} {height}' data-window='{window}' {FONT}>"
            f"<rect width='{width}' height='{height}' fill='white'/>")


def star(x: float, y: float, outer: float, inner: float) -> np.ndarray:
    a = np.pi / 2 + np.arange(10) * np.pi / 5
    r = np.where(np.arange(10) % 2 == 0, outer, inner)
    return np.c_[x + r * np.cos(a), y + r * np.sin(a)]


@renamed(l="half_length")
def robot_layer(q, half_length, panel: Panel, *, com: bool = True) -> str:
    """The robot: links, link centres (in data coordinates, inside the panel's transform),
    the centre of mass (a cross) and the head link's centre (a star, in pixels).

    The markup is kept short for the static explorers: the styles are those of
    :func:`robot_defs` (classes), the link centres are zero-length segments ``M x y h0``
    drawn with round caps, and the head's star is a ``<use>`` of its symbol ``#head``.
    ``half_length`` is l [m], half the length of one link.
    """
    q = np.asarray(q, dtype=float)
    (xt, yt), (xh, yh) = link_ends(q, half_length)
    X, Y = link_positions(q, half_length)
    pts = " ".join(f"{fmt(a, 3)},{fmt(b, 3)}" for a, b in zip(np.r_[xt, xh[-1]], np.r_[yt, yh[-1]],
                                                          strict=True))
    dots = "".join(f"M{fmt(a, 3)} {fmt(b, 3)}h0" for a, b in zip(X, Y, strict=True))
    out = [f"<g class='robot'><g transform='{panel.transform()}'>"]
    if com:
        d = 5.0 / panel.sx
        cx, cy = q[0], q[1]
        out.append(f"<path class='com' d='M{fmt(cx - d, 3)} {fmt(cy - d, 3)}L{fmt(cx + d, 3)} "
                   f"{fmt(cy + d, 3)}M{fmt(cx - d, 3)} {fmt(cy + d, 3)}L{fmt(cx + d, 3)} "
                   f"{fmt(cy - d, 3)}'/>")
    out.append(f"<polyline class='links' points='{pts}'/><path class='centres' d='{dots}'/>"
               f"</g><use href='#head' x='{fmt(panel.px(X[-1]))}' y='{fmt(panel.py(Y[-1]))}'/>"
               f"</g>")
    return "".join(out)


def robot_defs(link_px: float = 5.0, dot_px: float = 6.4) -> str:
    """The robot's styles (classes ``links``, ``centres``, ``com``) and the head's star
    (symbol ``#head``), for :func:`robot_layer`."""
    common = "fill:none;stroke-linecap:round;stroke-linejoin:round;vector-effect:non-scaling-stroke"
    return (f"<style>.links{{{common};stroke:{RED};stroke-width:{fmt(link_px)}px}}"
            f".centres{{{common};stroke:{BLUE};stroke-width:{fmt(dot_px)}px}}"
            f".com{{{common};stroke:black;stroke-width:2.5px}}</style>"
            f"<symbol id='head' overflow='visible'><polygon points='"
            + " ".join(f"{fmt(a)},{fmt(-b)}" for a, b in star(0, 0, 9.0, 3.8))
            + "' fill='gold' stroke='black' stroke-width='1'/></symbol>")


def legend_row(items, x: float, y: float) -> str:
    """A row of legend entries ``(svg of the mark at (0, 0), text)`` starting at (x, y)."""
    out, pos = [], x
    for mark, text in items:
        out.append(f"<g transform='translate({fmt(pos)} {fmt(y)})'>{mark}</g>"
                   f"<text x='{fmt(pos + 14)}' y='{fmt(y + 4.5)}' font-size='{TICK_PX}' "
                   f"fill='{INK}'>{html.escape(text)}</text>")
        pos += 26 + 7.4 * len(text)
    return "".join(out)


MARK_COM = ("<path d='M-5 -5L5 5M-5 5L5 -5' stroke='black' stroke-width='2.5'/>")


MARK_HEAD = ("<polygon points='" + " ".join(f"{fmt(a)},{fmt(-b)}" for a, b in star(0, 0, 8, 3.4))
              + "' fill='gold' stroke='black'/>")


MARK_LINK = (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{RED}' stroke-width='5' "
              f"stroke-linecap='round'/><circle r='3' fill='{BLUE}'/>")


@renamed(l="half_length")
@checked()
def robot_svg(q, half_length, *, window, width_px: int = 640, legend: bool = True) -> str:
    """The robot in configuration ``q`` as a small SVG: links red, link centres blue, the centre
    of mass a cross and the head link's centre a star (as
    :func:`~snaketutor.book.draw.robot.draw_robot`).

    The robot is drawn in data coordinates [m] inside a group whose transform maps them to
    pixels (equal axes), so its coordinates can be read back from the markup: the polyline
    ``class='links'`` runs through the link ends (4) from the tail to the head, the path
    ``class='centres'`` is a dot ``M x y h0`` at every link centre
    (:func:`snaketutor.kinematics.link_positions`), the tail's first.

    Parameters
    ----------
    q : array_like, shape (N+2,)
    half_length : float
        l [m], half the length of one link.
    window : (x_min, x_max, y_min, y_max)
        [m] the plotted region.
    width_px : int
        Width of the image [px]; the height follows from the window (equal axes).
    legend : bool
        A row explaining the marks below the axes.

    Returns
    -------
    str
        SVG markup (attributes in single quotes).
    """
    l = check_length("half_length", half_length)
    width_px = check_int("width_px", width_px, minimum=200)
    panel, height = plane_panel(window, width_px, left=52, right=10,
                                 bottom_extra=24 if legend else 0)
    out = [svg_open(width_px, height, panel), "<defs>", panel.clip("c"), robot_defs(),
           "</defs>", panel.axes("x [m]", "y [m]"), "<g clip-path='url(#c)'>",
           robot_layer(q, l, panel), "</g>"]
    if legend:
        out.append(legend_row([(MARK_LINK, "links, link centres"),
                                (MARK_COM, "centre of mass p"), (MARK_HEAD, "head")],
                               panel.left + 10, height - 12))
    out.append("</svg>")
    return "".join(out)


def zero_set_lines(path: Path, window, resolution: int = 240):
    x0, x1, y0, y1 = window
    mx, my = 0.02 * (x1 - x0), 0.02 * (y1 - y0)
    gx = np.linspace(x0 - mx, x1 + mx, resolution)
    gy = np.linspace(y0 - my, y1 + my, int(resolution * (y1 - y0) / (x1 - x0)) + 2)
    X, Y = np.meshgrid(gx, gy)
    with np.errstate(all="ignore"):
        Z = np.ma.masked_invalid(np.broadcast_to(np.asarray(path.phi(X, Y), dtype=float),
                                                 X.shape))
    return [ln for ln in contourpy.contour_generator(X, Y, Z).lines(0.0) if len(ln) > 1]


def path_markup(panel: Panel, path: Path, window, *, width: float = 2.2) -> str:
    return "".join(f"<polyline class='path' points='{panel.points(ln[:, 0], ln[:, 1])}' "
                   f"fill='none' stroke='black' stroke-width='{fmt(width)}'/>"
                   for ln in zero_set_lines(path, window))
