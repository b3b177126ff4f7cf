"""Explorers for the static page: precomputed cases, switched by sliders in plain JavaScript.

The rendered book runs no kernel, so the ipywidgets explorers cannot recompute anything there.
These explorers compute a grid of cases when the page is built, draw each case as small SVG
images, and embed them in one self-contained block of HTML whose sliders and lists (plain
JavaScript, the package data file ``explorer.js``) show the case chosen; no network, no
kernel.

- :class:`Control`, :class:`StaticView`, :func:`static_explorer`: the generic explorer, a grid
  of cases drawn by any function; the chapters' explorers (e.g.
  :func:`snaketutor.book.kinematics.kinematics_static_explorer`) are built on it.
"""

from __future__ import annotations

import base64
import functools
import hashlib
import html
import inspect
import itertools
import json
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib.resources import files

import numpy as np

from ..._validation import (
    check_int,
    check_sequence,
    check_text,
)
from .arguments import checked

__all__ = ["Control", "StaticView", "static_explorer"]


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
            if v == value or (is_number(v) and is_number(value)
                              and math.isclose(float(v), float(value), rel_tol=1e-9,
                                               abs_tol=1e-12)):
                return i
        raise ValueError(f"{value!r} is not a value of the control {self.name!r} (values: "
                         f"{list(self.values)})")


def is_number(v) -> bool:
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
def explorer_script() -> str:
    """The explorer's script (package data ``explorer.js``), ``%(uid)s`` its element."""
    return files("snaketutor.book.toolkit").joinpath("explorer.js").read_text(encoding="utf-8")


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
        f"<script>\n{explorer_script() % {'uid': uid}}</script></div>")
    return "".join(parts)
