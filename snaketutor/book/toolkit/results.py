"""Reading a recorded closed loop for a drawing: the checks and the small facts every figure
and SVG of a run needs (its path, the window around its robots, the unit of its errors).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..._validation import renamed
from ...kinematics import link_ends
from ...paths import Path, check_path
from ...paths import y as _y
from ...results import SimulationResult


def checked_result(result):
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a snaketutor.results.SimulationResult (from "
                        f"simulate() or SimulationResult.load()), got {type(result).__name__}")
    return result


def result_path(result, path=None) -> Path:
    """The run's path: ``path`` if given, else rebuilt from the potential recorded in ``info``."""
    if path is not None:
        return check_path(path)
    return Path.from_expression(result.info["path"])


@renamed(l="half_length")
def result_window(result, indices, half_length, pad=0.5):
    """The window ``(x_min, x_max, y_min, y_max)`` [m] around the robots of ``result`` at the
    samples ``indices`` (links of half-length ``half_length`` [m]), ``pad`` [m] beyond them."""
    (xt, yt), (xh, yh) = link_ends(result.q[indices], half_length)
    xs, ys = np.r_[xt.ravel(), xh.ravel()], np.r_[yt.ravel(), yh.ravel()]
    return (xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad)


def error_unit(result) -> str:
    """The unit of e = Phi: metres when Phi = y - f(x) (a vertical offset), else Phi's own."""
    try:
        expr = result_path(result).expr
        if sp.simplify(sp.diff(expr, _y) - 1) == 0:
            return "[m]"
    except (ValueError, TypeError):  # pragma: no cover - the recorded path is always parseable
        pass
    return "[unit of Φ]"
