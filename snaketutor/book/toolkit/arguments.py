"""What the figures' arguments accept, checked before anything is drawn.

Every public function of :mod:`snaketutor.book` is decorated with :func:`checked`: each of
its parameters has a kind (by name in :data:`ARGUMENTS`, or given to the decorator), and the
kind's check runs on the argument before the function's body, so that a wrong argument is
refused by name with what it accepts instead of failing deep inside matplotlib. A parameter
whose default is None also accepts None. A function with a parameter of no known kind cannot
be decorated (a LookupError at import): a new figure states what each argument accepts.
"""

from __future__ import annotations

import functools
import inspect
import re
from collections.abc import Mapping

from ..._validation import (
    as_finite_array,
    check_callable,
    check_chain,
    check_figsize,
    check_instance,
    check_int,
    check_length,
    check_links,
    check_progress,
    check_real,
    check_resolution,
    check_sequence,
    check_text,
    check_times,
    check_window,
)


def check_axes(name: str, ax, *, optional: bool = True):
    """None (when ``optional``) or a matplotlib Axes."""
    if ax is None and optional:
        return None
    from matplotlib.axes import Axes

    return check_instance(name, ax, Axes, "a matplotlib Axes" + (" or None" if optional
                                                                  else ""))


def _real(name, value):
    check_real(name, value)


def _positive(name, value):
    check_real(name, value, positive=True)


def _length(name, value):
    check_length(name, value)


def _nonneg(name, value):
    check_real(name, value, nonnegative=True)


def _count(name, value):
    check_int(name, value, minimum=1, maximum=10_000)


def _index(name, value):
    check_int(name, value, minimum=0, maximum=10_000)


def _text(name, value):
    if value is not None:                  # None: no text (matplotlib's convention)
        check_text(name, value, empty=True)


def _word(name, value):
    check_text(name, value)


def _color(name, value):
    from matplotlib.colors import is_color_like

    if isinstance(value, (bool, int, float)) or not is_color_like(value):
        raise ValueError(f"{name} must be a matplotlib colour (a name such as 'tab:blue', "
                         f"'0.6' or '#1f77b4', or an RGB(A) tuple), got {value!r}")


def _cmap(name, value):
    import matplotlib
    from matplotlib.colors import Colormap

    if isinstance(value, Colormap):
        return
    if not isinstance(value, str) or value not in matplotlib.colormaps:
        raise ValueError(f"{name} must be a matplotlib colour map (a name such as 'viridis'), "
                         f"got {value!r}")


def _axes(name, value):
    check_axes(name, value, optional=False)


def _axes_list(name, value):
    check_sequence(name, value, lambda n, v: check_axes(n, v, optional=False))


def _path(name, value):
    from ...paths import Path

    check_instance(name, value, Path, "a snaketutor.paths.Path")


def _result(name, value):
    from ...results import check_result

    check_result(name, value)


def _dynamic_result(name, value):
    from ...results import check_result

    check_result(name, value, dynamic=True)


def _results(name, value):
    check_sequence(name, value, _result)


def _result_map(name, value):
    if not isinstance(value, Mapping) or not value:
        raise TypeError(f"{name} must be a non-empty dict name -> SimulationResult, got "
                        f"{type(value).__name__}")
    for key, r in value.items():
        _result(f"{name}[{key!r}]", r)


def _mapping(name, value):
    if not isinstance(value, Mapping):
        raise TypeError(f"{name} must be a dict, got {type(value).__name__}")


def _array(name, value):
    as_finite_array(name, value)


def _shaped(ndim: int, last: int | None = None, minimum: int = 1):
    def check(name, value):
        arr = as_finite_array(name, value)
        if arr.ndim != ndim or (last is not None and arr.shape[-1] != last) or \
                (arr.ndim and arr.shape[0] < minimum):
            shape = ", ".join(["n"] * (ndim - (last is not None))
                              + ([str(last)] if last is not None else []))
            raise ValueError(f"{name} must be an array of shape ({shape}), at least "
                             f"{minimum} long, got shape {arr.shape}")
    return check


def _configuration(name, value):
    arr = as_finite_array(name, value)
    if arr.ndim != 1 or arr.size < 4:
        raise ValueError(f"{name} must be a configuration (p_x, p_y, theta_1..theta_N), "
                         f"N >= 2, got shape {arr.shape}")


def _configurations(name, value):
    arr = as_finite_array(name, value)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 4:
        raise ValueError(f"{name} must be configurations of shape (K, N+2), N >= 2, got "
                         f"shape {arr.shape}")


def _pair(name, value):
    arr = as_finite_array(name, value)
    if arr.shape != (2,):
        raise ValueError(f"{name} must be a pair of numbers, got shape {arr.shape}")


def _interval(name, value):
    _pair(name, value)
    lo, hi = (float(v) for v in value)
    if not lo < hi:
        raise ValueError(f"{name} must be (low, high) with low < high, got {(lo, hi)}")


def _times(name, value):
    times = check_times(name, value)
    if not times.size or not all(t == t for t in times):
        raise ValueError(f"{name} must be times [s] >= 0, at least one, got {value!r}")


def _reals(name, value):
    check_sequence(name, value, lambda n, v: check_real(n, v))


def _positives(name, value):
    check_sequence(name, value, lambda n, v: check_real(n, v, positive=True))


def _nonnegs(name, value):
    check_sequence(name, value, lambda n, v: check_real(n, v, nonnegative=True))


def _texts(name, value):
    check_sequence(name, value, lambda n, v: check_text(n, v, empty=True))


def _links_seq(name, value):
    check_sequence(name, value, lambda n, v: check_links(n, v))


def _gain(name, value):
    check_real(name, value, positive=True)


def _direction(name, value):
    from ...guidance import check_direction

    try:
        check_direction(value)
    except (TypeError, ValueError) as exc:
        raise type(exc)(str(exc).replace("h must", f"{name} must", 1)) from None


def _directions(name, value):
    check_sequence(name, value, _direction)


def _uid(name, value):
    if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]{0,63}", value):
        raise ValueError(f"{name} must be an HTML id: a letter, then up to 63 letters, digits, "
                         f"'_' or '-', got {value!r}")


def _pixels(name, value):
    check_int(name, value, minimum=16, maximum=10_000)


def _fontsize(name, value):
    check_real(name, value, positive=True, maximum=200.0)


def _linewidth(name, value):
    check_real(name, value, nonnegative=True, maximum=100.0)


def _alpha(name, value):
    value = check_real(name, value, nonnegative=True)
    if value > 1:
        raise ValueError(f"{name} must be in [0, 1], got {value:g}")


def _loc(name, value):
    from matplotlib.legend import Legend

    if not isinstance(value, str) or value not in Legend.codes:
        raise ValueError(f"{name} must be one of matplotlib's legend locations "
                         f"{sorted(Legend.codes)}, got {value!r}")


def _levels(name, value):
    if isinstance(value, (int,)) and not isinstance(value, bool):
        check_int(name, value, minimum=1, maximum=1000)
    else:
        check_sequence(name, value, lambda n, v: check_real(n, v))


def _resolution(name, value):
    check_resolution(name, value, minimum=2)


def _frames(name, value):
    check_int(name, value, minimum=2, maximum=10_000)


def _links(name, value):
    check_links(name, value)


def _chain(name, value):
    check_chain(name, value)


def _callable_any(name, value):
    if not callable(value) or isinstance(value, type):
        raise TypeError(f"{name} must be a function, got {type(value).__name__}")


def _obstacles(name, value):
    from ...obstacles import check_obstacles

    check_obstacles(name, value)


def _instances(module: str, cls: str, what: str):
    def check(name, value):
        import importlib

        kind = getattr(importlib.import_module(module), cls)
        check_sequence(name, value, lambda n, v: check_instance(n, v, kind, what))
    return check


def _instance(module: str, cls: str, what: str):
    def check(name, value):
        import importlib

        check_instance(name, value, getattr(importlib.import_module(module), cls), what)
    return check


def _output(name, value):
    import ipywidgets

    check_instance(name, value, ipywidgets.Output, "an ipywidgets.Output")


def _alt(name, value):
    if not (isinstance(value, str) or callable(value)) or isinstance(value, type):
        raise TypeError(f"{name} must be text or a function of the drawing's arguments that "
                        f"returns it, got {type(value).__name__}")


def _widget_map(name, value):
    import ipywidgets

    if not isinstance(value, Mapping) or not value or not all(
            isinstance(k, str) and isinstance(w, ipywidgets.ValueWidget)
            for k, w in value.items()):
        raise TypeError(f"{name} must be a non-empty dict name -> ipywidgets control (a widget "
                        f"with a value), got {type(value).__name__}")


def _progress(name, value):
    check_progress(value)


def _results0(name, value):
    check_sequence(name, value, _result, minimum=0)


def _anything(name, value):
    """A flag (any value with a truth value, Python's convention) or an argument the
    function checks itself."""


KINDS = {
    "real": _real, "positive": _positive, "length": _length, "nonneg": _nonneg,
    "count": _count,
    "index": _index, "text": _text, "word": _word, "color": _color, "cmap": _cmap,
    "axes": _axes, "axes_list": _axes_list, "path": _path, "result": _result,
    "dynamic_result": _dynamic_result, "results": _results, "result_map": _result_map,
    "mapping": _mapping, "array": _array, "vector": _shaped(1), "matrix": _shaped(2),
    "array3": _shaped(3), "points": _shaped(2, 2), "configuration": _configuration,
    "configurations": _configurations, "pair": _pair, "interval": _interval,
    "times": _times, "reals": _reals, "positives": _positives, "nonnegs": _nonnegs,
    "texts": _texts, "links": _links, "chain": _chain, "links_seq": _links_seq, "gain": _gain,
    "direction": _direction, "directions": _directions, "uid": _uid, "pixels": _pixels,
    "fontsize": _fontsize, "linewidth": _linewidth, "alpha": _alpha, "loc": _loc,
    "levels": _levels, "resolution": _resolution, "frames": _frames,
    "window": lambda name, value: check_window(name, value),
    "window_or_auto": lambda name, value: None if isinstance(value, str) and value == "auto"
    else check_window(name, value),
    "figsize": lambda name, value: check_figsize(name, value),
    "callable": _callable_any, "obstacles": _obstacles, "flag": _anything,
    "own": _anything,
    "steps": _instances("snaketutor.plants", "DynamicStep", "a DynamicStep"),
    "profiles": _instances("snaketutor.profiling", "SolveProfile", "a SolveProfile"),
    "table1_rows": _instances("snaketutor.studies.table1", "Table1Row", "a Table1Row"),
    "sampling_cases": _instances("snaketutor.studies.sampling", "SamplingCase",
                                 "a SamplingCase"),
    "controls": _instances("snaketutor.book.toolkit.explorer", "Control", "a Control"),
    "sensitivity_study": _instance("snaketutor.studies.sensitivity", "SensitivityStudy",
                                   "a SensitivityStudy (from sensitivity())"),
    "horizon_sweep": _instance("snaketutor.studies.realtime", "HorizonSweep",
                               "a HorizonSweep (from horizon_sweep())"),
    "rows": lambda name, value: check_sequence(name, value, lambda n, v: _mapping(n, v)),
    "callable1": lambda name, value: check_callable(name, value, 1, f"{name}(...)"),
    "output": _output, "alt": _alt, "widget_map": _widget_map, "progress": _progress,
    "results0": _results0,
}
"""Kind -> its check, ``check(name, value)`` (raises TypeError or ValueError naming ``name``)."""


ARGUMENTS = {
    "active_tol": "nonneg", "after": "nonneg", "alpha": "alpha", "amplitude": "real",
    "anchors": "points", "angular_rate_limit": "positive", "annotate": "index",
    "arrow_scale": "positive", "arrows": "count", "aspect": "positive",
    "ax": "axes", "ax_error": "axes", "ax_lam": "axes", "ax_plane": "axes", "ax_u": "axes",
    "ax_value": "axes", "ax_y": "axes", "axes": "axes_list", "band": "matrix",
    "bounds": "interval", "centre": "pair", "centre_color": "color", "centre_xy": "points",
    "closed_extent": "positive", "cmap": "cmap", "color": "color", "color_by_speed": "flag",
    "colorbar": "flag", "component": "index", "configurations": "mapping",
    "coordinate": "index", "current": "pair", "density": "positive", "dim": "count",
    "dpi": "count", "dt": "positive", "duration": "positive", "dynamic": "dynamic_result",
    "errors": "mapping", "estimates": "mapping", "every": "count", "field": "flag",
    "figsize": "figsize", "fontsize": "fontsize", "fps": "positive", "gap": "nonneg",
    "h": "direction", "half_width": "positive", "head_only": "flag", "heading": "real",
    "height": "positive", "height_px": "pixels", "hessian": "matrix", "interval": "positive",
    "joint_limit": "positive", "k": "gain", "kd": "index", "kind": "word",
    "kinematic": "result", "half_length": "length", "label": "text", "labels": "texts",
    "lam_label": "text", "lam_lower": "vector", "lam_upper": "vector", "legend": "flag",
    "legend_loc": "loc", "length": "positive", "levels": "levels", "limit": "positive",
    "linear_rate_limit": "positive", "linewidth": "linewidth", "live": "rows",
    "live_label": "text", "margin": "nonneg", "mark_com": "flag", "mark_head": "flag",
    "max_frames": "frames", "max_width_px": "pixels", "min_width": "nonneg",
    "multipliers": "array3", "n_links": "chain", "ncols": "count", "nees_by_label": "mapping",
    "noises": "nonnegs", "obstacle_names": "texts", "obstacles": "obstacles", "p": "pair",
    "pad": "nonneg", "panel_size": "figsize", "paper": "mapping", "paper_value": "positive",
    "path": "path", "paths": "mapping", "pattern": "matrix", "phase": "real",
    "phase_step": "real", "plans_u": "matrix", "plans_y": "matrix", "points": "points",
    "process_stds": "nonnegs", "profile_labels": "mapping", "q": "configuration",
    "q_plan": "configurations", "qdot": "configuration", "reach": "positive",
    "recorded": "rows", "recorded_label": "text", "render": "callable",
    "resolution": "resolution", "result": "result", "results": "results",
    "runs": "mapping", "scale": "positive", "size": "positive", "start": "pair",
    "starts": "points", "stds": "mapping", "step": "index", "studies": "mapping",
    "study": "sensitivity_study", "sweep": "horizon_sweep", "t": "vector",
    "theta": "vector", "theta_i": "real", "theta_next": "real", "times": "times",
    "title": "text", "titles": "texts", "trail": "flag", "truth": "matrix",
    "u": "configurations", "u_label": "text", "u_limit": "positive",
    "u_plan": "configurations", "uid": "uid", "value": "vector", "value_label": "text",
    "width_px": "pixels", "widths": "vector", "window": "window", "xi": "points",
    "y_label": "text", "y_target": "real", "ylim": "interval", "zoom_after": "nonneg",
    "zorder": "real", "rows": "table1_rows", "profiles": "profiles", "controls": "controls",
}
"""Parameter name -> its kind in :data:`KINDS`, one meaning per name across the figures."""


def checked(**kinds):
    """Check every argument of the decorated function by its kind before the call.

    ``kinds`` gives the kind of a parameter whose name is not in :data:`ARGUMENTS` (or means
    something else here). A parameter whose default is None, or whose kind ends in ``"?"``,
    also accepts None. Raises a LookupError at decoration for a parameter of no known kind.
    """
    def decorate(func):
        signature = inspect.signature(func)
        table = {}
        for p in signature.parameters.values():
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            kind = kinds.get(p.name, ARGUMENTS.get(p.name))
            if kind is None or kind.rstrip("?") not in KINDS:
                raise LookupError(f"{func.__qualname__}: parameter {p.name!r} has no kind "
                                  f"(give it to @checked or add it to ARGUMENTS)")
            table[p.name] = (KINDS[kind.rstrip("?")], p.default is None or kind.endswith("?"))

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            bound = signature.bind(*args, **kwargs)
            for name, value in bound.arguments.items():
                check, optional = table.get(name, (None, False))
                if check is not None and not (optional and value is None):
                    check(name, value)
            return func(*args, **kwargs)

        return wrapper

    return decorate
