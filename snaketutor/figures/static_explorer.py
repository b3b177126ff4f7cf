"""Explorers for the static page: precomputed cases, switched by sliders in plain JavaScript.

The rendered book runs no kernel, so the ipywidgets explorers of :mod:`snaketutor.widgets`
cannot recompute anything there. These explorers compute a grid of cases when the page is
built, draw each case as small SVG images, and embed them in one self-contained block of HTML
whose sliders and lists (plain JavaScript, the package data file ``static_explorer.js``) show
the case chosen; no network, no kernel.

- :class:`Control`, :class:`StaticView`, :func:`static_explorer`: the generic explorer, a grid
  of cases drawn by any function.
- :func:`robot_svg`, :func:`guidance_plane_svg`, :func:`guidance_error_svg`,
  :func:`closed_loop_plane_svg`, :func:`closed_loop_errors_svg`: the SVG drawings of one case
  (the robot (4); an integral curve of (9) and its error; a recorded closed loop).
- :func:`kinematics_static_explorer`, :func:`guidance_static_explorer`,
  :func:`closed_loop_static_explorer`: the static companions of
  :func:`snaketutor.widgets.kinematics_explorer`, :func:`~snaketutor.widgets.guidance_explorer`
  and :func:`~snaketutor.widgets.closed_loop_explorer`.

Like every figure these functions read configurations and recorded results and never solve an
MPC: the closed loops of :func:`closed_loop_static_explorer` are run by
:func:`snaketutor.widgets.closed_loop_static_runs`. All lengths are in metres.

References
----------
Equations (4), (6), (8a) and (9) and Section 4 of the paper.
"""

from __future__ import annotations

import base64
import dataclasses
import functools
import hashlib
import html
import inspect
import itertools
import json
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib.resources import files

import contourpy  # matplotlib's own dependency
import numpy as np

from .._validation import (
    as_finite_array,
    check_chain,
    check_int,
    check_length,
    check_real,
    check_sequence,
    check_text,
)
from ..guidance import guidance_vector, integral_curve
from ..kinematics import head_position, link_ends, link_positions, relative_angles
from ..mpc import MPCSettings
from ..paths import Circle, Line, Path, Sinusoid, check_path
from ..scenario import SNAPSHOT_TIMES
from ._arguments import checked
from .closed_loop import _check_result, _error_unit, _result_path, label_rows, snapshot_indices
from .fields import guidance_window
from .robot import wave_configuration

__all__ = [
    "Control",
    "StaticView",
    "static_explorer",
    "robot_svg",
    "guidance_plane_svg",
    "guidance_error_svg",
    "closed_loop_plane_svg",
    "closed_loop_errors_svg",
    "kinematics_static_explorer",
    "guidance_static_explorer",
    "closed_loop_static_explorer",
]

#: [deg] phi_max of (11c), Section 4: the kinematics explorer flags joint angles beyond it
_JOINT_LIMIT_DEG = math.degrees(MPCSettings().joint_limit)

# colours as in the matplotlib figures (tab:red links, tab:blue centres)
_RED, _BLUE, _GRID, _INK = "#d62728", "#1f77b4", "#e3e3e3", "#222"
_FONT = "font-family='DejaVu Sans, Verdana, Arial, sans-serif'"
_TICK_PX, _LABEL_PX = 13, 14      # >= 12 px (9 pt) where an image is shown at its own size


# --------------------------------------------------------------------------------------------
# the generic explorer
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Control:
    """One control of a static explorer: a slider over ``values`` or a list to choose from.

    Parameters
    ----------
    name : str
        The keyword under which ``render`` receives the value.
    label : str
        The visible label (also the control's accessible name).
    values : sequence
        The values of the grid, in the slider's order.
    value_labels : sequence of str, optional
        What the readout shows for each value; default ``f"{value:g}{unit}"`` for numbers,
        ``str(value)`` otherwise.
    default : optional
        The value shown first (one of ``values``); default the first.
    kind : {"auto", "slider", "select"}
        ``"auto"``: a slider when every value is a real number, else a list.
    unit : str
        Appended to the default value labels (e.g. ``" m"``, ``"°"``).
    """

    name: str
    label: str
    values: tuple
    value_labels: tuple | None = None
    default: object = None
    kind: str = "auto"
    unit: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"Control name must be an identifier, got {self.name!r}")
        check_text("label", self.label)
        check_text("unit", self.unit, empty=True)
        values = tuple(check_sequence("values", self.values))
        if not values:
            raise ValueError(f"Control {self.name!r} needs at least one value")
        object.__setattr__(self, "values", values)
        repeated = [v for i, v in enumerate(values) if self.index(v) != i]
        if repeated:
            raise ValueError(f"values of the control {self.name!r} must be distinct, got "
                             f"{repeated[0]!r} twice")
        numeric = all(isinstance(v, (int, float, np.integer, np.floating))
                      and not isinstance(v, bool) for v in values)
        if self.value_labels is None:
            labels = tuple(f"{v:g}{self.unit}" if numeric else f"{v}{self.unit}"
                           for v in values)
        else:
            labels = tuple(check_sequence("value_labels", self.value_labels,
                                          lambda n, v: check_text(n, v, empty=True)))
            if len(labels) != len(values):
                raise ValueError(f"Control {self.name!r}: {len(values)} values but "
                                 f"{len(labels)} value_labels")
        object.__setattr__(self, "value_labels", labels)
        if self.kind not in ("auto", "slider", "select"):
            raise ValueError(f"Control kind must be 'auto', 'slider' or 'select', "
                             f"got {self.kind!r}")
        if self.kind == "auto":
            object.__setattr__(self, "kind", "slider" if numeric and len(values) > 1
                               else "select")
        default = values[0] if self.default is None else self.default
        object.__setattr__(self, "default", values[self.index(default)])

    def index(self, value) -> int:
        """The position of ``value`` among the control's values (numbers within 1e-9)."""
        for i, v in enumerate(self.values):
            if v == value or (_is_number(v) and _is_number(value)
                              and math.isclose(float(v), float(value), rel_tol=1e-9,
                                               abs_tol=1e-12)):
                return i
        raise ValueError(f"{value!r} is not a value of the control {self.name!r} (values: "
                         f"{list(self.values)})")


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass(frozen=True)
class StaticView:
    """What one case of a static explorer shows.

    Parameters
    ----------
    images : str or bytes, or a sequence of them
        SVG markup (str) or PNG data (bytes), one per image slot; every case of an explorer
        has the same number of images, shown side by side (wrapping where the page is
        narrow).
    alts : str or sequence of str
        The alt text of each image: what it shows, in words.
    note : str
        One line of text shown below the images (numbers of the case).
    """

    images: tuple
    alts: tuple
    note: str = ""

    def __post_init__(self):
        images = (self.images,) if isinstance(self.images, (str, bytes)) else \
            tuple(check_sequence("images", self.images))
        alts = (self.alts,) if isinstance(self.alts, str) else \
            tuple(check_sequence("alts", self.alts))
        if not images or len(images) != len(alts):
            raise ValueError(f"a StaticView needs one alt text per image, got {len(images)} "
                             f"image(s) and {len(alts)} alt text(s)")
        for im in images:
            if not isinstance(im, (str, bytes)):
                raise TypeError(f"images: an image must be SVG markup (str) or PNG data "
                                f"(bytes), got {type(im).__name__}")
            if isinstance(im, str) and not im.lstrip().startswith("<svg") or \
                    isinstance(im, bytes) and not im.startswith(b"\x89PNG"):
                raise ValueError(f"images: an image must be SVG markup (starting with <svg) or "
                                 f"PNG data, got {im[:30]!r}")
        if not all(isinstance(a, str) and a.strip() for a in alts):
            raise ValueError("every image needs a non-empty alt text")
        object.__setattr__(self, "images", images)
        object.__setattr__(self, "alts", alts)
        object.__setattr__(self, "note", check_text("note", self.note, empty=True))


@functools.cache
def _explorer_js() -> str:
    """The explorer's script (package data ``static_explorer.js``), ``%(uid)s`` its element."""
    return files("snaketutor.figures").joinpath("static_explorer.js").read_text(encoding="utf-8")


def _image_size(image) -> tuple[int, int]:
    if isinstance(image, bytes):                       # PNG: width and height in the header
        if image[:8] != b"\x89PNG\r\n\x1a\n":
            raise ValueError("a bytes image must be PNG data")
        return int.from_bytes(image[16:20], "big"), int.from_bytes(image[20:24], "big")
    m = re.match(r"\s*<svg[^>]*?\swidth='(\d+)'[^>]*?\sheight='(\d+)'", image)
    if not m:
        m = re.match(r'\s*<svg[^>]*?\swidth="(\d+)"[^>]*?\sheight="(\d+)"', image)
    if not m:
        raise ValueError("an SVG image must start with <svg ... width='W' height='H'> (pixels)")
    return int(m.group(1)), int(m.group(2))


def _data_uri(image) -> str:
    if isinstance(image, bytes):
        return "data:image/png;base64," + base64.b64encode(image).decode("ascii")
    return "data:image/svg+xml;base64," + base64.b64encode(image.encode("utf-8")).decode("ascii")


def _split_common(texts: list[str]) -> tuple[str, list[str], str]:
    """``texts`` as (common prefix, the middles, common suffix): each text = pre + mid + post."""
    if len(texts) == 1:
        return "", texts, ""
    pre = os.path.commonprefix(texts)
    rest = [t[len(pre):] for t in texts]
    post = os.path.commonprefix([t[::-1] for t in rest])[::-1]
    mids = [t[: len(t) - len(post)] for t in rest]
    return pre, mids, post


@checked(cases="own")
def static_explorer(cases, controls: Sequence[Control], render: Callable[..., StaticView], *,
                    title: str | None = None, uid: str | None = None,
                    max_width_px: int = 760) -> str:
    """A kernel-free explorer: every case of a grid drawn once, shown by sliders and lists.

    Each case is drawn by ``render(**case)`` when this function runs (at build time); the
    HTML returned embeds every case's images (SVG text, or PNG), their alt texts and a note,
    and a small script that shows the case the controls select. The parts of the SVG images
    that every case shares (e.g. the axes) are stored once. Controls are native ``<input
    type=range>`` and ``<select>`` elements with a visible ``<label for=...>`` and an
    ``aria-label`` (keyboard operable, read by screen readers with their value); the images
    scale down with the page (``max-width: 100%``) and the controls wrap. Without JavaScript
    the first case is shown.

    Parameters
    ----------
    cases : iterable of dict, or None
        The cases, each ``{control name: value}`` with one value of every control; None for
        every combination of the controls' values (their Cartesian product). A combination
        that is not among the cases shows a message.
    controls : sequence of Control
    render : callable
        ``render(**case) -> StaticView`` (or a tuple ``(images, alts[, note])``).
    title : str, optional
        A heading shown above the controls and the accessible name of the group.
    uid : str, optional
        The id of the HTML element (default derived from the content).
    max_width_px : int
        Largest width of the block [px].

    Returns
    -------
    str
        HTML; display it with ``IPython.display.HTML``.

    Examples
    --------
    >>> square = lambda side: StaticView(
    ...     f"<svg xmlns='http://www.w3.org/2000/svg' width='40' height='40'>"
    ...     f"<rect width='{side}' height='{side}'/></svg>", f"a square of side {side} px")
    >>> markup = static_explorer(None, [Control("side", "side [px]", (10, 20, 30))], square)
    >>> markup.count("<input type='range'"), "http://" in markup.replace(
    ...     "http://www.w3.org/2000/svg", "")
    (1, False)
    """
    controls = list(controls)
    if not controls or not all(isinstance(c, Control) for c in controls):
        raise TypeError("controls must be a non-empty sequence of Control")
    names = [c.name for c in controls]
    if len(set(names)) != len(names):
        raise ValueError(f"control names must differ, got {names}")
    max_width_px = check_int("max_width_px", max_width_px, minimum=100)
    if cases is None:
        cases = [dict(zip(names, combo, strict=True))
                 for combo in itertools.product(*(c.values for c in controls))]
    else:
        cases = [dict(case) for case in cases]
    if not cases:
        raise ValueError("cases must hold at least one case")
    if not callable(render):
        raise TypeError(f"render must be callable as render(**case) -> StaticView, got "
                        f"{type(render).__name__}")
    try:
        signature = inspect.signature(render)
    except (TypeError, ValueError):                 # a builtin without a signature
        signature = None
    keys, views = {}, []
    for case in cases:
        if set(case) != set(names):
            raise ValueError(f"every case must give exactly the controls {names}, got "
                             f"{sorted(case)}")
        key = ",".join(str(c.index(case[c.name])) for c in controls)
        if key in keys:
            raise ValueError(f"two cases with the same values: {case}")
        if signature is not None:
            try:
                signature.bind(**case)
            except TypeError as exc:
                raise TypeError(f"render must accept the controls {names} as keywords, "
                                f"render(**case) -> StaticView: {exc}") from None
        view = render(**case)
        if not isinstance(view, StaticView):
            if not isinstance(view, tuple) or len(view) not in (2, 3):
                raise TypeError(f"render must return a StaticView or a tuple (images, "
                                f"alts[, note]), got {type(view).__name__}")
            view = StaticView(*view)
        if views and len(view.images) != len(views[0].images):
            raise ValueError("every case must have the same number of images")
        keys[key] = len(views)
        views.append(view)
    default_key = ",".join(str(c.index(c.default)) for c in controls)
    first = keys.get(default_key, 0)
    slots = []
    for s in range(len(views[0].images)):
        imgs = [v.images[s] for v in views]
        kinds = {isinstance(im, bytes) for im in imgs}
        if len(kinds) != 1:
            raise ValueError(f"image {s}: every case must give the same kind (SVG or PNG)")
        if kinds == {True}:
            slot = {"type": "png", "pre": "", "post": "",
                    "mid": [base64.b64encode(im).decode("ascii") for im in imgs]}
        else:
            pre, mids, post = _split_common(imgs)
            slot = {"type": "svg", "pre": pre, "mid": mids, "post": post}
        slot["alt"] = [v.alts[s] for v in views]
        slots.append(slot)
    data = {"cases": keys, "slots": slots, "notes": [v.note for v in views],
            "labels": [list(c.value_labels) for c in controls]}
    payload = json.dumps(data, separators=(",", ":"), ensure_ascii=False).replace("</", "<\\/")
    uid = uid or "snaketutor-explorer-" + hashlib.sha1(payload.encode()).hexdigest()[:10]
    if not re.fullmatch(r"[A-Za-z][\w-]*", uid):
        raise ValueError(f"uid must be a valid HTML id (letters, digits, - and _), got {uid!r}")
    esc = html.escape
    name = title or "precomputed explorer"
    parts = [
        f"<div id='{uid}' class='snaketutor-explorer' role='group' aria-label='{esc(name)}' "
        f"data-case='{first}' style='max-width:{max_width_px}px'>",
        f"<style>#{uid} .ste-controls{{display:flex;flex-wrap:wrap;gap:4px 20px;"
        f"align-items:center;margin:0 0 6px 0}}"
        f"#{uid} .ste-control{{display:flex;flex-wrap:wrap;align-items:center;gap:2px 6px;"
        f"flex:1 1 340px;min-width:0;max-width:100%}}"
        f"#{uid} .ste-control label{{flex:0 0 8em}}"
        f"#{uid} .ste-control input{{flex:1 1 150px;min-width:150px;max-width:100%;margin:0}}"
        f"#{uid} .ste-control select{{flex:1 1 12em;min-width:0;max-width:16em;"
        f"font:inherit;padding:2px}}"
        f"#{uid} .ste-control output{{flex:0 0 3.6em;font-variant-numeric:tabular-nums}}"
        f"#{uid} .ste-images{{display:flex;flex-wrap:wrap;gap:8px;align-items:flex-start}}"
        f"#{uid} .ste-images img{{max-width:100%;height:auto;display:block;"
        f"background:#fff}}"
        f"#{uid} .ste-note{{margin:4px 0 0 0}}"
        f"#{uid} .ste-missing{{color:#a40000;margin:4px 0 0 0}}</style>",
    ]
    if title:
        parts.append(f"<p style='font-weight:bold;margin:0 0 4px 0'>{esc(title)}</p>")
    parts.append("<div class='ste-controls'>")
    for ci, c in enumerate(controls):
        cid = f"{uid}-{c.name}"
        j = c.index(c.default)
        parts.append(f"<div class='ste-control'><label for='{cid}'>{esc(c.label)}</label>")
        if c.kind == "slider":
            parts.append(
                f"<input type='range' id='{cid}' data-control='{ci}' min='0' "
                f"max='{len(c.values) - 1}' step='1' value='{j}' aria-label='{esc(c.label)}' "
                f"aria-valuetext='{esc(c.value_labels[j])}'>"
                f"<output for='{cid}'>{esc(c.value_labels[j])}</output>")
        else:
            options = "".join(
                f"<option value='{i}'{' selected' if i == j else ''}>{esc(lab)}</option>"
                for i, lab in enumerate(c.value_labels))
            parts.append(f"<select id='{cid}' data-control='{ci}' aria-label='{esc(c.label)}'>"
                         f"{options}</select>")
        parts.append("</div>")
    parts.append("</div><div class='ste-images'>")
    for s, slot in enumerate(slots):
        image = views[first].images[s]
        w, h = _image_size(image)
        parts.append(f"<img data-slot='{s}' src='{_data_uri(image)}' width='{w}' height='{h}' "
                     f"alt='{esc(slot['alt'][first])}'>")
    parts.append(
        f"</div><p class='ste-note' aria-live='polite'>{esc(views[first].note)}</p>"
        f"<p class='ste-missing' hidden>This combination was not precomputed; the images show "
        f"the last one that was.</p>"
        f"<script type='application/json'>{payload}</script>"
        f"<script>\n{_explorer_js() % {'uid': uid}}</script></div>")
    return "".join(parts)


# --------------------------------------------------------------------------------------------
# small SVG plots
# --------------------------------------------------------------------------------------------

def _f(v: float, nd: int = 1) -> str:
    """A number for SVG: rounded to ``nd`` decimals, no trailing zeros, no ``-0``."""
    return "%g" % (round(float(v), nd) + 0.0)


def _simplify(x, y, tol: float = 0.3) -> np.ndarray:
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


def _nice_ticks(lo: float, hi: float, target: int = 6) -> np.ndarray:
    raw = (hi - lo) / max(target, 1)
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw * 0.999)
    start = math.ceil(lo / step - 1e-9) * step
    return np.round(np.arange(start, hi + 1e-9 * step, step), 10)


def _tick_label(v: float) -> str:
    s = f"{v:.10g}"
    return s.replace("-", "\u2212") if s != "-0" else "0"


class _Panel:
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
        within ``tol`` pixels of itself (:func:`_simplify`)."""
        px, py = self.px(x), self.py(y)
        if tol is not None:
            keep = _simplify(px, py, tol)
            px, py = px[keep], py[keep]
        return " ".join(f"{_f(a, nd)},{_f(b, nd)}" for a, b in zip(px, py, strict=True))

    def transform(self) -> str:
        """The SVG transform from data coordinates (equal axes: sx == sy) to pixels."""
        return (f"matrix({_f(self.sx, 4)} 0 0 {_f(-self.sy, 4)} "
                f"{_f(self.left - self.x0 * self.sx, 3)} {_f(self.top + self.y1 * self.sy, 3)})")

    def clip(self, cid: str) -> str:
        return (f"<clipPath id='{cid}'><rect x='{_f(self.left)}' y='{_f(self.top)}' "
                f"width='{_f(self.width)}' height='{_f(self.height)}'/></clipPath>")

    def axes(self, xlabel: str, ylabel: str, *, xticks=None, yticks=None) -> str:
        """Grid, frame, tick labels and axis labels."""
        xt = _nice_ticks(self.x0, self.x1, max(3, int(self.width // 70))) if xticks is None \
            else np.asarray(xticks)
        if self.log_y:
            yt = np.asarray(yticks)
            ylab = [f"1e{int(round(v)):d}".replace("-", "\u2212") if v != 0 else "1"
                    for v in yt]
            ypos = self.top + (self.y1 - yt) * self.sy
        else:
            yt = _nice_ticks(self.y0, self.y1, max(3, int(self.height // 45))) \
                if yticks is None else np.asarray(yticks)
            ylab = [_tick_label(v) for v in yt]
            ypos = self.py(yt)
        xpos = self.px(xt)
        bottom, right = self.top + self.height, self.left + self.width
        out = [f"<g stroke='{_GRID}' stroke-width='1'>"]
        out += [f"<line x1='{_f(x)}' y1='{_f(self.top)}' x2='{_f(x)}' y2='{_f(bottom)}'/>"
                for x in xpos]
        out += [f"<line x1='{_f(self.left)}' y1='{_f(y)}' x2='{_f(right)}' y2='{_f(y)}'/>"
                for y in ypos]
        out.append(f"</g><rect x='{_f(self.left)}' y='{_f(self.top)}' width='{_f(self.width)}' "
                   f"height='{_f(self.height)}' fill='none' stroke='#555' stroke-width='1'/>")
        out.append(f"<g fill='{_INK}' font-size='{_TICK_PX}' text-anchor='middle'>")
        out += [f"<text x='{_f(x)}' y='{_f(bottom + _TICK_PX + 3)}'>{_tick_label(v)}</text>"
                for x, v in zip(xpos, xt, strict=True)]
        out.append("</g>")
        out.append(f"<g fill='{_INK}' font-size='{_TICK_PX}' text-anchor='end'>")
        out += [f"<text x='{_f(self.left - 4)}' y='{_f(y + 4.5)}'>{lab}</text>"
                for y, lab in zip(ypos, ylab, strict=True)]
        out.append("</g>")
        out.append(f"<text x='{_f(self.left + self.width / 2)}' "
                   f"y='{_f(bottom + 2 * _TICK_PX + 8)}' font-size='{_LABEL_PX}' "
                   f"text-anchor='middle' fill='{_INK}'>{html.escape(xlabel)}</text>")
        cy = self.top + self.height / 2
        out.append(f"<text x='13' y='{_f(cy)}' font-size='{_LABEL_PX}' text-anchor='middle' "
                   f"fill='{_INK}' transform='rotate(-90 13 {_f(cy)})'>"
                   f"{html.escape(ylabel)}</text>")
        return "".join(out)


def _plane_panel(window, width_px: int, *, left: int, right: int, bottom_extra: int,
                 top: int = 8):
    """The x-y plane of ``window`` (x0, x1, y0, y1) [m] at equal scale in an SVG
    ``width_px`` wide: its :class:`_Panel` and the SVG's height (the ticks, their labels and
    ``bottom_extra`` pixels below, e.g. for a legend)."""
    plot_w = width_px - left - right
    x0, x1, y0, y1 = (float(v) for v in window)
    plot_h = plot_w * (y1 - y0) / (x1 - x0)
    height = int(math.ceil(top + plot_h + 2 * _TICK_PX + 16 + bottom_extra))
    return _Panel((x0, x1, y0, y1), left, top, plot_w, plot_h), height


def _svg_open(width: int, height: int, panel: _Panel) -> str:
    """The SVG element; ``data-window`` records the panel's data window (x0 x1 y0 y1, log10
    of y on a log axis) so that a test, or a reader of the markup, can map pixels back."""
    window = " ".join(_f(v, 4) for v in (panel.x0, panel.x1, panel.y0, panel.y1))
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"viewBox='0 0 {width} {height}' data-window='{window}' {_FONT}>"
            f"<rect width='{width}' height='{height}' fill='white'/>")


def _star(x: float, y: float, outer: float, inner: float) -> np.ndarray:
    a = np.pi / 2 + np.arange(10) * np.pi / 5
    r = np.where(np.arange(10) % 2 == 0, outer, inner)
    return np.c_[x + r * np.cos(a), y + r * np.sin(a)]


def _robot_layer(q, l, panel: _Panel, *, com: bool = True) -> str:
    """The robot: links, link centres (in data coordinates, inside the panel's transform),
    the centre of mass (a cross) and the head link's centre (a star, in pixels).

    The markup is kept short for the static explorers: the styles are those of
    :func:`_robot_defs` (classes), the link centres are zero-length segments ``M x y h0``
    drawn with round caps, and the head's star is a ``<use>`` of its symbol ``#head``.
    """
    q = np.asarray(q, dtype=float)
    (xt, yt), (xh, yh) = link_ends(q, l)
    X, Y = link_positions(q, l)
    pts = " ".join(f"{_f(a, 3)},{_f(b, 3)}" for a, b in zip(np.r_[xt, xh[-1]], np.r_[yt, yh[-1]],
                                                          strict=True))
    dots = "".join(f"M{_f(a, 3)} {_f(b, 3)}h0" for a, b in zip(X, Y, strict=True))
    out = [f"<g class='robot'><g transform='{panel.transform()}'>"]
    if com:
        d = 5.0 / panel.sx
        cx, cy = q[0], q[1]
        out.append(f"<path class='com' d='M{_f(cx - d, 3)} {_f(cy - d, 3)}L{_f(cx + d, 3)} "
                   f"{_f(cy + d, 3)}M{_f(cx - d, 3)} {_f(cy + d, 3)}L{_f(cx + d, 3)} "
                   f"{_f(cy - d, 3)}'/>")
    out.append(f"<polyline class='links' points='{pts}'/><path class='centres' d='{dots}'/>"
               f"</g><use href='#head' x='{_f(panel.px(X[-1]))}' y='{_f(panel.py(Y[-1]))}'/>"
               f"</g>")
    return "".join(out)


def _robot_defs(link_px: float = 5.0, dot_px: float = 6.4) -> str:
    """The robot's styles (classes ``links``, ``centres``, ``com``) and the head's star
    (symbol ``#head``), for :func:`_robot_layer`."""
    common = "fill:none;stroke-linecap:round;stroke-linejoin:round;vector-effect:non-scaling-stroke"
    return (f"<style>.links{{{common};stroke:{_RED};stroke-width:{_f(link_px)}px}}"
            f".centres{{{common};stroke:{_BLUE};stroke-width:{_f(dot_px)}px}}"
            f".com{{{common};stroke:black;stroke-width:2.5px}}</style>"
            f"<symbol id='head' overflow='visible'><polygon points='"
            + " ".join(f"{_f(a)},{_f(-b)}" for a, b in _star(0, 0, 9.0, 3.8))
            + "' fill='gold' stroke='black' stroke-width='1'/></symbol>")


def _legend_row(items, x: float, y: float) -> str:
    """A row of legend entries ``(svg of the mark at (0, 0), text)`` starting at (x, y)."""
    out, pos = [], x
    for mark, text in items:
        out.append(f"<g transform='translate({_f(pos)} {_f(y)})'>{mark}</g>"
                   f"<text x='{_f(pos + 14)}' y='{_f(y + 4.5)}' font-size='{_TICK_PX}' "
                   f"fill='{_INK}'>{html.escape(text)}</text>")
        pos += 26 + 7.4 * len(text)
    return "".join(out)


_MARK_COM = ("<path d='M-5 -5L5 5M-5 5L5 -5' stroke='black' stroke-width='2.5'/>")
_MARK_HEAD = ("<polygon points='" + " ".join(f"{_f(a)},{_f(-b)}" for a, b in _star(0, 0, 8, 3.4))
              + "' fill='gold' stroke='black'/>")
_MARK_LINK = (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{_RED}' stroke-width='5' "
              f"stroke-linecap='round'/><circle r='3' fill='{_BLUE}'/>")


@checked()
def robot_svg(q, l, *, window, width_px: int = 640, legend: bool = True) -> str:
    """The robot in configuration ``q`` as a small SVG: links red, link centres blue, the centre
    of mass a cross and the head link's centre a star (as
    :func:`~snaketutor.figures.robot.draw_robot`).

    The robot is drawn in data coordinates [m] inside a group whose transform maps them to
    pixels (equal axes), so its coordinates can be read back from the markup: the polyline
    ``class='links'`` runs through the link ends (4) from the tail to the head, the path
    ``class='centres'`` is a dot ``M x y h0`` at every link centre
    (:func:`snaketutor.kinematics.link_positions`), the tail's first.

    Parameters
    ----------
    q : array_like, shape (N+2,)
    l : float
        Half the length of one link [m].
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
    l = check_length("l", l)
    width_px = check_int("width_px", width_px, minimum=200)
    panel, height = _plane_panel(window, width_px, left=52, right=10,
                                 bottom_extra=24 if legend else 0)
    out = [_svg_open(width_px, height, panel), "<defs>", panel.clip("c"), _robot_defs(),
           "</defs>", panel.axes("x [m]", "y [m]"), "<g clip-path='url(#c)'>",
           _robot_layer(q, l, panel), "</g>"]
    if legend:
        out.append(_legend_row([(_MARK_LINK, "links, link centres"),
                                (_MARK_COM, "centre of mass p"), (_MARK_HEAD, "head")],
                               panel.left + 10, height - 12))
    out.append("</svg>")
    return "".join(out)


def _zero_set_lines(path: Path, window, resolution: int = 240):
    x0, x1, y0, y1 = window
    mx, my = 0.02 * (x1 - x0), 0.02 * (y1 - y0)
    gx = np.linspace(x0 - mx, x1 + mx, resolution)
    gy = np.linspace(y0 - my, y1 + my, int(resolution * (y1 - y0) / (x1 - x0)) + 2)
    X, Y = np.meshgrid(gx, gy)
    with np.errstate(all="ignore"):
        Z = np.ma.masked_invalid(np.broadcast_to(np.asarray(path.phi(X, Y), dtype=float),
                                                 X.shape))
    return [ln for ln in contourpy.contour_generator(X, Y, Z).lines(0.0) if len(ln) > 1]


def _path_markup(panel: _Panel, path: Path, window, *, width: float = 2.2) -> str:
    return "".join(f"<polyline class='path' points='{panel.points(ln[:, 0], ln[:, 1])}' "
                   f"fill='none' stroke='black' stroke-width='{_f(width)}'/>"
                   for ln in _zero_set_lines(path, window))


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
        [m] (equal axes), e.g. :func:`snaketutor.figures.fields.guidance_window`.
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
    panel, height = _plane_panel(window, width_px, left=46, right=8, bottom_extra=24)
    out = [_svg_open(width_px, height, panel), "<defs>", panel.clip("c"), "</defs>",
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
    out.append(_path_markup(panel, path, window))
    finite = np.all(np.isfinite(xi), axis=1)
    curve = xi[finite]
    out.append(f"<polyline class='curve' points='{panel.points(curve[:, 0], curve[:, 1])}'"
               f" fill='none' stroke='{_RED}' stroke-width='2.5' stroke-linejoin='round'/>")
    out.append(f"<circle class='start' cx='{_f(panel.px(curve[0, 0]))}' "
               f"cy='{_f(panel.py(curve[0, 1]))}' r='5' fill='{_RED}' stroke='black'/>")
    ex, ey = panel.px(curve[-1, 0]), panel.py(curve[-1, 1])
    back = curve[max(len(curve) - 8, 0)]
    dx, dy = ex - panel.px(back[0]), ey - panel.py(back[1])
    n = math.hypot(dx, dy)
    if n > 1e-9:
        ux, uy = dx / n, dy / n
        out.append(f"<polygon class='end' points='{_f(ex + 6 * ux)},{_f(ey + 6 * uy)} "
                   f"{_f(ex - 6 * ux - 5 * uy)},{_f(ey - 6 * uy + 5 * ux)} "
                   f"{_f(ex - 6 * ux + 5 * uy)},{_f(ey - 6 * uy - 5 * ux)}' fill='{_RED}' "
                   f"stroke='black'/>")
    out.append("</g>")
    out.append(_legend_row(
        [("<line x1='-7' y1='0' x2='7' y2='0' stroke='black' stroke-width='2.2'/>", "path"),
         (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{_RED}' stroke-width='2.5'/>",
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
    plot_w, plot_h = width_px - left - right, height_px - top - (2 * _TICK_PX + 16 + 24)
    panel = _Panel((t[0], t[-1], lo, hi), left, top, plot_w, plot_h, log_y=True)
    out = [_svg_open(width_px, height_px, panel), "<defs>", panel.clip("c"), "</defs>",
           panel.axes("t [s]", "|e| = |Φ|", yticks=np.arange(lo, hi + 1, 3.0)),
           "<g clip-path='url(#c)'>"]
    floor = 10 ** (lo - 1)
    for name, values, style in (
            ("formula", formula, "stroke='black' stroke-width='1.4' stroke-dasharray='5 4'"),
            ("error", np.abs(phi), f"stroke='{_RED}' stroke-width='2.5'")):
        ok = np.isfinite(values)
        v = np.clip(values[ok], floor, 10 ** (hi + 1))
        out.append(f"<polyline class='{name}' points='{panel.points(t[ok], v)}' "
                   f"fill='none' {style}/>")
    out.append("</g>")
    out.append(_legend_row(
        [(f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{_RED}' stroke-width='2.5'/>", "|Φ|"),
         ("<line x1='-7' y1='0' x2='7' y2='0' stroke='black' stroke-width='1.4' "
          "stroke-dasharray='5 4'/>", "formula (10)")],
        left + 8, height_px - 12))
    out.append("</svg>")
    return "".join(out)


@checked()
def closed_loop_plane_svg(result, *, window=None, times=None, path=None,
                          width_px: int = 680) -> str:
    """A recorded closed loop as a small SVG: the path, the head's trajectory (dotted) and the
    robot at a few times (as the paper's Fig. 6), each labelled with its time; labels that
    would overlap are put on separate rows.

    The robots are drawn in data coordinates [m] inside a transformed group (as in
    :func:`robot_svg`), one ``<g class='robot'>`` per snapshot.

    Parameters
    ----------
    result : SimulationResult
    window : (x_min, x_max, y_min, y_max), optional
        [m]; default the run's extent (every link end) padded by 0.4 m.
    times : sequence of float, optional
        [s] the snapshots; default the paper's (3, 6, 10, 13) s when the run is that long,
        else 20 %, 45 %, 70 % and 90 % of it.
    path : Path, optional
        Default: rebuilt from ``result.info["path"]``.
    width_px : int

    Returns
    -------
    str
        SVG markup.
    """
    result = _check_result(result)
    path = _result_path(result, path)
    l = result.info["settings"]["half_length"]
    if window is None:
        (xt, yt), (xh, yh) = link_ends(result.q, l)
        xs, ys = np.r_[xt.ravel(), xh.ravel()], np.r_[yt.ravel(), yh.ravel()]
        window = (xs.min() - 0.4, xs.max() + 0.4, ys.min() - 0.4, ys.max() + 0.4)
    window = tuple(round(float(v), 3) for v in window)
    idx = snapshot_indices(result, _snapshot_times(result, times))
    panel, height = _plane_panel(window, width_px, left=46, right=8, bottom_extra=24)
    hx, hy = head_position(result.q, l)
    out = [_svg_open(width_px, height, panel), "<defs>", panel.clip("c"), _robot_defs(4.0, 5.2),
           "</defs>", panel.axes("x [m]", "y [m]"), "<g clip-path='url(#c)'>",
           _path_markup(panel, path, window, width=1.6),
           f"<polyline class='trail' points='{panel.points(hx, hy)}' fill='none' "
           f"stroke='#666' stroke-width='1.3' stroke-dasharray='2 3'/>"]
    out += [_robot_layer(result.q[k], l, panel) for k in idx]
    # a label above each robot; labels that would overlap go on rows further up
    labels, anchors = [], []
    for k in idx:
        (xt, yt), (xh, yh) = link_ends(result.q[k], l)
        labels.append(f"t = {result.t[k]:g} s")
        # (x, bottom of the label) in pixels, y up for label_rows
        anchors.append((float(panel.px(result.q[k, 0])),
                        -float(panel.py(max(yt.max(), yh.max()))) + 6))
    row_px = _TICK_PX + 3
    rows = label_rows(anchors, [7.6 * len(text) for text in labels], row_px, gap=4.0)
    for text, (x, y), r in zip(labels, anchors, rows, strict=True):
        ty = max(-y - r * row_px, panel.top + _TICK_PX)
        out.append(f"<text class='time' x='{_f(x)}' y='{_f(ty)}' "
                   f"font-size='{_TICK_PX}' text-anchor='middle' fill='{_INK}' "
                   f"stroke='white' stroke-width='3' paint-order='stroke'>{text}</text>")
    out.append("</g>")
    out.append(_legend_row(
        [("<line x1='-7' y1='0' x2='7' y2='0' stroke='black' stroke-width='1.6'/>", "path"),
         ("<line x1='-7' y1='0' x2='7' y2='0' stroke='#666' stroke-width='1.3' "
          "stroke-dasharray='2 3'/>", "head's trajectory"),
         (_MARK_LINK, "links"), (_MARK_COM, "centre of mass"), (_MARK_HEAD, "head")],
        panel.left + 8, height - 12))
    out.append("</svg>")
    return "".join(out)


def _snapshot_times(result, times):
    if times is not None:
        return tuple(times)
    end = float(result.t[-1])
    if end >= SNAPSHOT_TIMES[-1] - 1e-9:
        return SNAPSHOT_TIMES
    return tuple(round(end * f, 1) for f in (0.2, 0.45, 0.7, 0.9))


def _viridis(n: int) -> list[str]:
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    return [to_hex(c) for c in colormaps["viridis"](np.linspace(0.0, 0.9, n))]


@checked()
def closed_loop_errors_svg(result, *, ylim=None, width_px: int = 680,
                           height_px: int = 210) -> str:
    """Each link's error ``e_p,i = Φ(X_i, Y_i)`` (8a) over a recorded run, as a small SVG
    (tail dark blue to head yellow, as :func:`~snaketutor.figures.closed_loop.figure5_link_errors`).

    Parameters
    ----------
    result : SimulationResult
    ylim : (float, float), optional
        Range of the error axis; default the run's own.
    width_px, height_px : int

    Returns
    -------
    str
        SVG markup.
    """
    result = _check_result(result)
    t, e = result.t, result.link_errors
    if ylim is None:
        span = max(float(np.abs(e).max()), 1e-6) * 1.05
        ylim = (-span, span)
    left, right, top = 52, 10, 8
    plot_w, plot_h = width_px - left - right, height_px - top - (2 * _TICK_PX + 16 + 24)
    panel = _Panel((t[0], t[-1], ylim[0], ylim[1]), left, top, plot_w, plot_h)
    colors = _viridis(result.n_links)
    out = [_svg_open(width_px, height_px, panel), "<defs>", panel.clip("c"), "</defs>",
           panel.axes("time t [s]", f"e_p,i {_error_unit(result)}"),
           "<g clip-path='url(#c)'>",
           f"<line x1='{_f(left)}' y1='{_f(panel.py(0.0))}' x2='{_f(left + plot_w)}' "
           f"y2='{_f(panel.py(0.0))}' stroke='#555' stroke-width='1'/>"]
    for i in range(result.n_links):
        out.append(f"<polyline class='link-error' points='{panel.points(t, e[:, i])}' "
                   f"fill='none' stroke='{colors[i]}' stroke-width='1.6'/>")
    out.append("</g>")
    n = result.n_links
    out.append(_legend_row(
        [(f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{colors[0]}' stroke-width='3'/>",
          "link 1 (tail)"),
         (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{colors[-1]}' stroke-width='3'/>",
          f"link {n} (head)"),
         ("", "e_p,i = Φ(X_i, Y_i) (8a)")],
        left + 8, height_px - 12))
    out.append("</svg>")
    return "".join(out)


# --------------------------------------------------------------------------------------------
# the three explorers of the book
# --------------------------------------------------------------------------------------------

def _wave_q(n_links, amplitude_deg, phase_deg, phase_step_deg, heading_deg):
    return wave_configuration(n_links, math.radians(amplitude_deg), math.radians(phase_deg),
                              math.radians(phase_step_deg), math.radians(heading_deg))


@checked(n_links="own", l="positives", amplitude_deg="reals", phase_deg="reals",
         phase_step_deg="reals", heading_deg="reals")
def kinematics_static_explorer(n_links=(3, 6, 10), l=(0.1, 0.2, 0.3),
                               amplitude_deg=(0.0, 10.0, 20.0, 30.0, 40.0),
                               phase_deg=(-90.0, 0.0, 90.0, 180.0),
                               phase_step_deg=(0.0, 60.0, 120.0, 180.0),
                               heading_deg=(0.0, 45.0), *, window=None, width_px: int = 640,
                               uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.widgets.kinematics_explorer`, interactive.

    Every combination of the values given is drawn with :func:`robot_svg` (one fixed window
    for all, so that sizes compare): the robot of ``n_links`` links of half-length ``l`` whose
    joint angles follow the wave ``φ_i = a sin(ψ + (i - 1) δ)`` (amplitude, phase, phase
    step; :func:`snaketutor.figures.robot.wave_configuration`) with the mean link angle
    ``heading``. The note gives the head's position and the largest joint angle, flagged
    beyond the 25° limit (11c). The default grid has 1440 cases (about 1 MB of HTML).

    Parameters
    ----------
    n_links, l, amplitude_deg, phase_deg, phase_step_deg, heading_deg : sequence of float
        The values of each slider ([m] for ``l``, [deg] for the angles); the explorer's
        defaults (6 links, 0.2 m, 20°, 90°, 60°, 0°) are shown first where present.
    window : (x_min, x_max, y_min, y_max), optional
        [m] one window for every case; default centred on the centre of mass (the origin) and
        large enough for the largest robot of the grid.
    width_px : int
        Width of the image [px].
    uid : str, optional
        The HTML element's id.

    Returns
    -------
    str
        HTML (:func:`static_explorer`).
    """
    def control(name, label, values, preferred, unit="°", kind=float):
        values = tuple(kind(v) for v in values)
        return Control(name, label, values, unit=unit,
                       default=preferred if preferred in values else None)

    controls = [
        control("n_links", "links N", check_sequence("n_links", n_links, check_chain), 6,
                "", int),
        control("l", "half-length l", [check_length("l", v) for v in l], 0.2,
                " m"),
        control("amplitude_deg", "amplitude a", amplitude_deg, 20.0),
        control("phase_deg", "phase ψ", phase_deg, 90.0),
        control("phase_step_deg", "phase step δ", phase_step_deg, 60.0),
        control("heading_deg", "heading", heading_deg, 0.0),
    ]
    if window is None:     # one window for every case: the extent of the grid's robots
        reach_x, reach_y = 0.0, 0.0
        for n, ll, a, ph, st, hd in itertools.product(*(c.values for c in controls)):
            (xt, yt), (xh, yh) = link_ends(_wave_q(n, a, ph, st, hd), ll)
            reach_x = max(reach_x, np.abs(xt).max(), np.abs(xh).max())
            reach_y = max(reach_y, np.abs(yt).max(), np.abs(yh).max())
        X = math.ceil((reach_x + 0.15) * 10) / 10
        Y = max(math.ceil((reach_y + 0.15) * 10) / 10, 0.35 * X)
        window = (-X, X, -Y, Y)

    def render(n_links, l, amplitude_deg, phase_deg, phase_step_deg, heading_deg):
        q = _wave_q(n_links, amplitude_deg, phase_deg, phase_step_deg, heading_deg)
        phi_max = float(np.degrees(np.abs(relative_angles(q[2:])).max()))
        hx, hy = (round(float(v[-1]), 2) + 0.0 for v in link_positions(q, l))
        over = phi_max > _JOINT_LIMIT_DEG + 1e-9
        limit = (f"beyond the {_JOINT_LIMIT_DEG:g}° joint limit (11c)" if over
                 else f"within the {_JOINT_LIMIT_DEG:g}° joint limit (11c)")
        wave = f"φ_i = {amplitude_deg:g}° sin({phase_deg:g}° + (i − 1)·{phase_step_deg:g}°)"
        alt = (f"The robot of {n_links} links of {2 * l:.2g} m for {wave}, heading "
               f"{heading_deg:g}°: centre of mass at the origin, head at ({hx:.2f}, {hy:.2f}) m,"
               f" largest joint angle {phi_max:.1f}°.")
        note = (f"Head at ({hx:.2f}, {hy:.2f}) m; largest |φ_i| = {phi_max:.1f}°, {limit}.")
        return StaticView(robot_svg(q, l, window=window, width_px=width_px), alt, note)

    return static_explorer(None, controls, render, uid=uid, max_width_px=max(width_px, 760),
                           title="The robot of a joint-angle wave (4), precomputed")


_GUIDANCE_PATHS = {
    "sinusoid y = sin x (the paper's)": Sinusoid(),
    "line y = 0.5 x + 0.5": Line(0.5, 0.5),
    "circle R = 2": Circle(2.0),
    "circle R = 3": Circle(3.0),
}
_GUIDANCE_STARTS = ((-1.0, -1.0), (2.0, 2.5), (-3.0, 0.5))


def _stable_curve(path, start, k, h, duration, dt):
    """The integral curve of (9) from ``start``, its step cut (down to dt / 64) until RK4 is
    stable: far from a circle the field is stiff (``k ||grad Phi||^2 dt`` must stay small)."""
    for _ in range(7):
        try:
            t, xi = integral_curve(path, start, k, h, duration, dt)
        except FloatingPointError:
            dt /= 2
            continue
        if _decreasing(path, xi):
            break
        dt /= 2
    return t, xi


def _decreasing(path, xi) -> bool:
    """Whether a computed curve is finite and ends no farther from the path than it starts."""
    if not np.all(np.isfinite(xi)):
        return False
    with np.errstate(all="ignore"):
        e0, e1 = (abs(float(path.phi(*xi[j]))) for j in (0, -1))
    return e1 <= e0 + 1e-9


def _guidance_curves(path, cases, duration, dt):
    """Integral curves of (9) for several ``(k, h, start)`` at once.

    The same RK4 steps as :func:`snaketutor.guidance.integral_curve` (``ceil(duration / dt)``
    equal steps, the field evaluated as in :func:`snaketutor.guidance.guidance_vector`),
    taken for all cases together; a case whose curve is not stable at this step is computed
    again, alone, with shorter steps (:func:`_stable_curve`).

    Returns
    -------
    dict ``(k, h, start) -> (t, xi)``
    """
    from ..model import rk4_step

    K = np.array([c[0] for c in cases], dtype=float)
    H = np.array([float(c[1]) for c in cases])
    xi0 = np.array([c[2] for c in cases], dtype=float)
    n = max(1, math.ceil(duration / dt - 1e-9))
    step = duration / n

    def field(xi, _u):
        ok = np.all(np.isfinite(xi), axis=1) & (np.abs(xi).max(axis=1) < 1e6)
        out = np.full_like(xi, np.nan)
        if ok.any():
            phi, gx, gy = path.phi_and_grad(xi[ok, 0], xi[ok, 1])
            k, h = K[ok], H[ok]
            out[ok, 0] = -h * gy - k * phi * gx           # (9), as guidance_vector
            out[ok, 1] = h * gx - k * phi * gy
        return out

    xi = np.empty((n + 1, len(cases), 2))
    xi[0] = xi0
    with np.errstate(all="ignore"):
        for i in range(n):
            xi[i + 1] = rk4_step(field, xi[i], None, step)
    t = np.linspace(0.0, duration, n + 1)
    curves = {}
    for j, case in enumerate(cases):
        if _decreasing(path, xi[:, j]):
            curves[case] = (t, xi[:, j].copy())
        else:
            curves[case] = _stable_curve(path, case[2], case[0], case[1], duration, dt / 2)
    return curves


@checked(k="positives", h="directions")
def guidance_static_explorer(paths: Mapping[str, Path] | None = None, k=(0.5, 1.0, 2.7, 6.0),
                             h=(-1, 1), starts: Sequence | None = None, *,
                             duration: float = 6.0, dt: float = 0.01,
                             uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.widgets.guidance_explorer`, interactive.

    For every path, gain ``k``, direction ``h`` and start, the integral curve of (9)
    (the RK4 steps of :func:`snaketutor.guidance.integral_curve`, taken for all cases of a path
    at once; the step is cut where the field is too stiff for it) is drawn in the plane
    (:func:`guidance_plane_svg`, in a window that holds the curves of every gain and the path
    near them, :func:`snaketutor.figures.fields.guidance_window`)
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
        HTML (:func:`static_explorer`).
    """
    paths = dict(_GUIDANCE_PATHS if paths is None else paths)
    for p in paths.values():
        check_path(p)
    starts = tuple(tuple(float(v) for v in s) for s in (starts or _GUIDANCE_STARTS))
    duration = check_real("duration", duration, positive=True)
    dt = check_real("dt", dt, positive=True)
    ks = tuple(float(v) for v in k)
    hs = tuple(int(v) for v in h)
    curves, windows = {}, {}
    for label, p in paths.items():
        batch = _guidance_curves(p, list(itertools.product(ks, hs, starts)), duration, dt)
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


#: how the closed-loop explorer labels the settings it can vary: name -> (label, unit)
_RUN_SETTINGS = {
    "horizon": ("horizon T", " s"), "w_N": ("head weight w_N", ""),
    "estimate": ("current estimate", ""), "duration": ("duration", " s"),
    "k": ("gain k", ""), "h": ("direction h", ""), "path": ("path", ""),
    "seed": ("seed", ""), "solver": ("solver", ""),
    "bandwidth": ("bandwidth ω", " rad/s"), "force_scale": ("force limits ×", ""),
}


def _run_value(result, name):
    info = result.info
    if name in info.get("settings", {}):
        value = info["settings"][name]
    elif name in info:
        value = info[name]
    else:
        raise ValueError(f"{name!r} is neither a setting nor an entry of a result's info")
    return tuple(value) if isinstance(value, list) else value


@checked(controls="texts")
def closed_loop_static_explorer(results: Iterable, controls: Sequence[str] = ("horizon", "w_N",
                                                                             "estimate"), *,
                                uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.widgets.closed_loop_explorer`, interactive.

    Each recorded run is one case; the value of each control is read from the run itself
    (``result.info["settings"]`` or ``result.info``, e.g. ``horizon``, ``w_N``, ``R``,
    ``estimate``, ``duration``, ``path``), and each case is drawn as the robot on the path at
    a few times (:func:`closed_loop_plane_svg`, one window for all runs) and each link's error
    (:func:`closed_loop_errors_svg`, one error axis for all), with the metrics of Table 1 in
    the note. Nothing is solved here: :func:`snaketutor.widgets.closed_loop_static_runs`
    runs a grid.

    Parameters
    ----------
    results : iterable of SimulationResult
        The runs; no two may have the same values of the controls.
    controls : sequence of str
        The settings the controls choose (each a slider over the values found, or a list).
    uid : str, optional

    Returns
    -------
    str
        HTML (:func:`static_explorer`).
    """
    results = [_check_result(r) for r in results]
    if not results:
        raise ValueError("results must hold at least one SimulationResult")
    controls = list(controls)
    values = {name: [] for name in controls}
    for r in results:
        for name in controls:
            v = _run_value(r, name)
            if v not in values[name]:
                values[name].append(v)
    paper = {**dataclasses.asdict(MPCSettings()), "estimate": "known"}
    ctrls = []
    for name in controls:
        vals = values[name]
        label, unit = _RUN_SETTINGS.get(name, (name, ""))
        numeric = all(_is_number(v) for v in vals)
        if numeric:
            vals = sorted(vals)
        default = paper.get(name)
        ctrls.append(Control(name, label, tuple(vals), unit=unit,
                             default=default if default in vals else None,
                             kind="auto" if numeric else "select"))
    by_case = {}
    for r in results:
        key = tuple(_run_value(r, name) for name in controls)
        if key in by_case:
            raise ValueError(f"two results with the same {dict(zip(controls, key, strict=True))}")
        by_case[key] = r
    l = results[0].info["settings"]["half_length"]
    xs, ys = [], []
    for r in results:
        (xt, yt), (xh, yh) = link_ends(r.q, l)
        xs += [xt.min(), xh.min(), xt.max(), xh.max()]
        ys += [yt.min(), yh.min(), yt.max(), yh.max()]
    window = tuple(round(float(v), 3) for v in (min(xs) - 0.4, max(xs) + 0.4, min(ys) - 0.4,
                                                 max(ys) + 0.6))
    span = max(float(np.abs(r.link_errors).max()) for r in results) * 1.05
    paths = {}

    def render(**case):
        r = by_case[tuple(case[name] for name in controls)]
        expr = r.info["path"]
        if expr not in paths:
            path = _result_path(r)
            known = [p for p in (Sinusoid(), Line(0.5), Circle(2.0)) if p.expr == path.expr]
            paths[expr] = known[0] if known else path
        path = paths[expr]
        m = r.metrics
        what = ", ".join(f"{c.label} = {c.value_labels[c.index(case[c.name])]}" for c in ctrls)
        times = [float(r.t[k]) for k in snapshot_indices(r, _snapshot_times(r, None))]
        plane = closed_loop_plane_svg(r, window=window, path=path)
        errors = closed_loop_errors_svg(r, ylim=(-span, span))
        alt_plane = (f"The robot on the path {path.name} at t = "
                     + ", ".join(f"{s:g}" for s in times)
                     + f" s (links red, centres blue, head a star) and the head's trajectory "
                     f"(dotted), for {what}.")
        e = np.abs(r.link_errors)
        late = e[r.t >= min(3.0, r.t[-1] / 2)]
        alt_errors = (f"Each link's error over {r.t[-1]:g} s, for {what}: from "
                      f"{e[0].max():.2g} at the start to at most {late.max():.2g} after "
                      f"{min(3.0, r.t[-1] / 2):g} s; mean |e_p| = {m['avg_link_error']:.4f}.")
        note = (f"{what}: mean |e_p| = {m['avg_link_error']:.4f} (Table 1), "
                f"{m['active_constraints']} samples with a joint at its limit, "
                f"{m.get('failures', 0)} failed solve(s).")
        return StaticView((plane, errors), (alt_plane, alt_errors), note)

    cases = [dict(zip(controls, key, strict=True)) for key in by_case]
    return static_explorer(cases, ctrls, render, uid=uid, max_width_px=760,
                           title="The closed loop, precomputed runs")
