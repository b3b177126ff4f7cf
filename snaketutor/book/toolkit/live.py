"""Helpers of the live explorers (ipywidgets): drawing into an output, the page's layout.

:func:`render_into` draws a figure into an ``ipywidgets.Output`` (with its alt text) and
:func:`live_output` ties a drawing to its controls; the layout helpers (``fill``,
``column``, ``wrap``, ``side_label``) lay the controls out in columns that wrap
below each other, so nothing is cut off on a projector or a phone.
"""

from __future__ import annotations

import inspect
import math

import ipywidgets as widgets
import matplotlib.pyplot as plt

from ... import paper
from ...mpc_settings import MPCSettings
from .arguments import checked

__all__ = ["JOINT_LIMIT_DEG", "render_into", "live_output"]


PAPER = MPCSettings()   # the paper's values (13) and Section 4, defined in MPCSettings


JOINT_LIMIT_DEG = math.degrees(paper.PAPER.joint_limit)
"""[deg] joint-angle limit of the paper's simulation study ((11c), Section 4), read from
:data:`snaketutor.paper.PAPER`."""


def _check_keywords(name: str, func, keywords) -> None:
    """``func`` must take the keyword arguments ``keywords`` (checked before it is called)."""
    try:
        signature = inspect.signature(func)
    except (TypeError, ValueError):
        return
    try:
        signature.bind(**dict.fromkeys(keywords))
    except TypeError:
        raise TypeError(f"{name} must take the keyword arguments {sorted(keywords)}; "
                        f"{getattr(func, '__name__', type(func).__name__)}{signature} does "
                        f"not") from None


@checked(out="output", draw="callable", alt="alt")
def render_into(out, draw, *, alt=None, **kwargs):
    """Run ``draw(**kwargs)`` and put what it shows (figures, HTML, printed text) into ``out``.

    The outputs are captured in the kernel and written to the Output widget's state directly,
    instead of being captured by the front end (``with out:``, as ``interactive_output`` does).
    A headless executor (the book build, nbval) then routes no messages back to the kernel for
    the widget; nbclient can wait forever, now and then, when it does (seen here with both
    ipykernel 6 and 7). In JupyterLab the result is the same either way.

    Parameters
    ----------
    out : ipywidgets.Output
    draw : callable
        Called as ``draw(**kwargs)``.
    alt : str or callable, optional
        The text alternative of the images ``draw`` shows (what the figure shows, in words), or
        a function of the same ``kwargs`` that returns it; by default ``draw.alt_text`` when
        ``draw`` has one. It is stored in each image output's metadata
        (``{"image/png": {"alt": ...}}``), where the book's offline widget script reads it
        and sets it as the ``alt`` of the rendered image.

    Returns
    -------
    whatever ``draw`` returns
    """
    from IPython.utils.capture import capture_output

    _check_keywords("draw", draw, kwargs)
    if callable(alt):
        _check_keywords("alt", alt, kwargs)
    with capture_output() as captured:
        result = draw(**kwargs)
    alt = getattr(draw, "alt_text", None) if alt is None else alt
    text = alt(**kwargs) if callable(alt) else alt
    outputs = []
    if captured.stdout:
        outputs.append({"output_type": "stream", "name": "stdout", "text": captured.stdout})
    for rich in captured.outputs:
        metadata = dict(rich.metadata or {})
        if text:
            for mime in rich.data:
                if mime.startswith("image/"):
                    metadata[mime] = {**metadata.get(mime, {}), "alt": str(text)}
        outputs.append({"output_type": "display_data", "data": rich.data,
                        "metadata": metadata})
    plt.close("all")
    out.outputs = tuple(outputs)
    return result


@checked(draw="callable", controls="widget_map", alt="alt")
def live_output(draw, controls, *, alt=None):
    """An Output widget showing ``draw(**values of controls)``, redrawn when a control changes
    (what ``ipywidgets.interactive_output`` does, through :func:`render_into`; ``alt`` as
    there)."""
    _check_keywords("draw", draw, controls)
    if callable(alt):
        _check_keywords("alt", alt, controls)
    out = widgets.Output()

    def update(_=None):
        render_into(out, draw, alt=alt, **{name: w.value for name, w in controls.items()})

    for w in controls.values():
        w.observe(update, names="value")
    update()
    return out


# Layouts that follow the width of the page (a 1024 px projector, a notebook beside a side
# panel, a phone): every control fills its column (width 100 %, up to a maximum), the columns
# are at least COLUMN_WIDTH wide and wrap below each other where the row is narrower than two of
# them. A slider's track is its width less the label (LABEL_WIDTH) and the readout (~95 px): at
# least 150 px in a column of COLUMN_WIDTH.
LABEL_WIDTH = "120px"


COLUMN_WIDTH = "365px"   # 120 px label + a 150 px track + the readout and margins


def fill(max_width: str = "460px") -> widgets.Layout:
    """A control that fills its column (less its 2 px margins), up to ``max_width``."""
    return widgets.Layout(width="calc(100% - 4px)", max_width=max_width, min_width="0")


def column(children) -> widgets.VBox:
    return widgets.VBox(children, layout=widgets.Layout(flex=f"1 1 {COLUMN_WIDTH}", min_width="0",
                                                        max_width="100%"))


def wrap(children, align: str = "flex-start") -> widgets.HBox:
    """A row whose items wrap onto the next line where it is narrow."""
    return widgets.HBox(children, layout=widgets.Layout(flex_flow="row wrap", width="100%",
                                                        align_items=align,
                                                        grid_gap="2px 6px"))


def side_label(text: str) -> widgets.HTML:
    """A label in the labels' column, for a control whose own description would sit above it."""
    return widgets.HTML(f"<div style='text-align: right; padding-right: 8px'>{text}</div>",
                        layout=widgets.Layout(width=LABEL_WIDTH, flex="0 0 auto"))
