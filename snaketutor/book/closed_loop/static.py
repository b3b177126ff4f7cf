"""The kernel-free explorer of recorded closed loops: a run's plane and its link errors in SVG.

- :func:`closed_loop_plane_svg`, :func:`closed_loop_errors_svg`: one recorded run drawn;
- :func:`closed_loop_static_explorer`: the static explorer of a grid of runs (of
  :func:`snaketutor.book.closed_loop.runs.closed_loop_static_runs`, or of the dynamic loop's).

References
----------
Section 4 and equation (8a) of the paper.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

import numpy as np

from ...kinematics import head_position, link_ends
from ...mpc_settings import MPCSettings
from ...path_registry import PATHS
from ...scenario import SNAPSHOT_TIMES
from ..toolkit.arguments import checked
from ..toolkit.explorer import Control, StaticView, is_number, static_explorer
from ..toolkit.results import checked_result, error_unit, result_path
from ..toolkit.svg import (
    INK,
    MARK_COM,
    MARK_HEAD,
    MARK_LINK,
    TICK_PX,
    Panel,
    fmt,
    legend_row,
    path_markup,
    plane_panel,
    robot_defs,
    robot_layer,
    svg_open,
)
from .figures import label_rows, snapshot_indices

__all__ = ["closed_loop_plane_svg", "closed_loop_errors_svg", "closed_loop_static_explorer"]


@checked()
def closed_loop_plane_svg(result, *, window=None, times=None, path=None,
                          width_px: int = 680) -> str:
    """A recorded closed loop as a small SVG: the path, the head's trajectory (dotted) and the
    robot at a few times (as the paper's Fig. 6), each labelled with its time; labels that
    would overlap are put on separate rows.

    The robots are drawn in data coordinates [m] inside a transformed group (as in
    :func:`~snaketutor.book.toolkit.svg.robot_svg`), one ``<g class='robot'>`` per snapshot.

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
    result = checked_result(result)
    path = result_path(result, path)
    l = result.info["settings"]["half_length"]
    if window is None:
        (xt, yt), (xh, yh) = link_ends(result.q, l)
        xs, ys = np.r_[xt.ravel(), xh.ravel()], np.r_[yt.ravel(), yh.ravel()]
        window = (xs.min() - 0.4, xs.max() + 0.4, ys.min() - 0.4, ys.max() + 0.4)
    window = tuple(round(float(v), 3) for v in window)
    idx = snapshot_indices(result, _snapshot_times(result, times))
    panel, height = plane_panel(window, width_px, left=46, right=8, bottom_extra=24)
    hx, hy = head_position(result.q, l)
    out = [svg_open(width_px, height, panel), "<defs>", panel.clip("c"), robot_defs(4.0, 5.2),
           "</defs>", panel.axes("x [m]", "y [m]"), "<g clip-path='url(#c)'>",
           path_markup(panel, path, window, width=1.6),
           f"<polyline class='trail' points='{panel.points(hx, hy)}' fill='none' "
           f"stroke='#666' stroke-width='1.3' stroke-dasharray='2 3'/>"]
    out += [robot_layer(result.q[k], l, panel) for k in idx]
    # a label above each robot; labels that would overlap go on rows further up
    labels, anchors = [], []
    for k in idx:
        (xt, yt), (xh, yh) = link_ends(result.q[k], l)
        labels.append(f"t = {result.t[k]:g} s")
        # (x, bottom of the label) in pixels, y up for label_rows
        anchors.append((float(panel.px(result.q[k, 0])),
                        -float(panel.py(max(yt.max(), yh.max()))) + 6))
    row_px = TICK_PX + 3
    rows = label_rows(anchors, [7.6 * len(text) for text in labels], row_px, gap=4.0)
    for text, (x, y), r in zip(labels, anchors, rows, strict=True):
        ty = max(-y - r * row_px, panel.top + TICK_PX)
        out.append(f"<text class='time' x='{fmt(x)}' y='{fmt(ty)}' "
                   f"font-size='{TICK_PX}' text-anchor='middle' fill='{INK}' "
                   f"stroke='white' stroke-width='3' paint-order='stroke'>{text}</text>")
    out.append("</g>")
    out.append(legend_row(
        [("<line x1='-7' y1='0' x2='7' y2='0' stroke='black' stroke-width='1.6'/>", "path"),
         ("<line x1='-7' y1='0' x2='7' y2='0' stroke='#666' stroke-width='1.3' "
          "stroke-dasharray='2 3'/>", "head's trajectory"),
         (MARK_LINK, "links"), (MARK_COM, "centre of mass"), (MARK_HEAD, "head")],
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
    (tail dark blue to head yellow, as
    :func:`~snaketutor.book.closed_loop.figures.figure5_link_errors`).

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
    result = checked_result(result)
    t, e = result.t, result.link_errors
    if ylim is None:
        span = max(float(np.abs(e).max()), 1e-6) * 1.05
        ylim = (-span, span)
    left, right, top = 52, 10, 8
    plot_w, plot_h = width_px - left - right, height_px - top - (2 * TICK_PX + 16 + 24)
    panel = Panel((t[0], t[-1], ylim[0], ylim[1]), left, top, plot_w, plot_h)
    colors = _viridis(result.n_links)
    out = [svg_open(width_px, height_px, panel), "<defs>", panel.clip("c"), "</defs>",
           panel.axes("time t [s]", f"e_p,i {error_unit(result)}"),
           "<g clip-path='url(#c)'>",
           f"<line x1='{fmt(left)}' y1='{fmt(panel.py(0.0))}' x2='{fmt(left + plot_w)}' "
           f"y2='{fmt(panel.py(0.0))}' stroke='#555' stroke-width='1'/>"]
    for i in range(result.n_links):
        out.append(f"<polyline class='link-error' points='{panel.points(t, e[:, i])}' "
                   f"fill='none' stroke='{colors[i]}' stroke-width='1.6'/>")
    out.append("</g>")
    n = result.n_links
    out.append(legend_row(
        [(f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{colors[0]}' stroke-width='3'/>",
          "link 1 (tail)"),
         (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{colors[-1]}' stroke-width='3'/>",
          f"link {n} (head)"),
         ("", "e_p,i = Φ(X_i, Y_i) (8a)")],
        left + 8, height_px - 12))
    out.append("</svg>")
    return "".join(out)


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
    """Static companion of :func:`~snaketutor.book.closed_loop.live.closed_loop_explorer`.

    Interactive without a kernel.

    Each recorded run is one case; the value of each control is read from the run itself
    (``result.info["settings"]`` or ``result.info``, e.g. ``horizon``, ``w_N``, ``R``,
    ``estimate``, ``duration``, ``path``), and each case is drawn as the robot on the path at
    a few times (:func:`closed_loop_plane_svg`, one window for all runs) and each link's error
    (:func:`closed_loop_errors_svg`, one error axis for all), with the metrics of Table 1 in
    the note. Nothing is solved here:
    :func:`snaketutor.book.closed_loop.runs.closed_loop_static_runs` runs a grid.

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
        HTML (:func:`~snaketutor.book.toolkit.explorer.static_explorer`).
    """
    results = [checked_result(r) for r in results]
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
        numeric = all(is_number(v) for v in vals)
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
            path = result_path(r)
            known = PATHS.match(path)          # a registered path keeps its own name
            paths[expr] = known if known is not None else path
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
