"""The closed loops the static explorer shows: a grid of runs of the paper's scenario.
"""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np

from ..._validation import check_real
from ...mpc import ShapeMPC
from ...path_registry import path_from_spec
from ...results import SimulationResult
from ...scenario import PAPER_CURRENT, paper_initial_state
from ...simulation import ESTIMATES, simulate
from ..toolkit.arguments import checked

__all__ = ["closed_loop_static_runs"]


@checked(horizons="positives", w_N="nonnegs", estimates="texts", reuse="results0", jit="flag",
         progress="progress")
def closed_loop_static_runs(horizons=(0.5, 1.0, 2.0), w_N=(0.0, 1.0, 5.0),
                            estimates=("known", "stochastic", "unknown"), *, path=None,
                            duration: float = 10.0, current=PAPER_CURRENT, reuse=(),
                            jit: bool | None = False, progress=None) -> list[SimulationResult]:
    """The closed loops of a grid, for the explorer of the static page
    (:func:`snaketutor.book.closed_loop.static.closed_loop_static_explorer`).

    One run from the paper's start for every horizon ``T``, head weight ``w_N`` and current
    estimate, with the paper's other settings (13); one MPC is built per ``(T, w_N)`` and run
    once per estimate. The default grid (3 x 3 x 3 = 27 runs of 10 s) takes about 12 s here.

    Parameters
    ----------
    horizons : sequence of float
        [s] prediction horizons (whole multiples of 0.1 s).
    w_N : sequence of float
        Weights of the head-velocity term (13a).
    estimates : sequence of str
        Names of :data:`snaketutor.simulation.ESTIMATES`.
    path : Path or str, optional
        Default the paper's sinusoid (:func:`snaketutor.path_registry.path_from_spec`).
    duration : float
        [s] length of every run.
    current : (float, float)
        [m/s] the true current.
    reuse : iterable of SimulationResult
        Runs already made (e.g. the chapter's main run): one whose settings, path, duration,
        current, estimate and seed are those of a grid point is used instead of a new run.
    jit : bool or None
        Passed to :class:`snaketutor.mpc.ShapeMPC`; ``False`` (default) builds each MPC in a
        fraction of a second without a compiler, and solves nearly as fast here.
    progress : callable, optional
        Called as ``progress(done, total)`` after every run.

    Returns
    -------
    list of SimulationResult
        In the order of the grid (horizon, then w_N, then estimate).
    """
    path = path_from_spec("sinusoid" if path is None else path)
    duration = check_real("duration", duration, positive=True)
    for e in estimates:
        if e not in ESTIMATES:
            raise ValueError(f"estimates must be among {ESTIMATES}, got {e!r}")
    reuse = list(reuse)
    for r in reuse:
        if not isinstance(r, SimulationResult):
            raise TypeError(f"reuse must hold SimulationResults, got {type(r).__name__}")
    true_current = [float(v) for v in np.asarray(current, dtype=float).reshape(2)]
    total = len(horizons) * len(w_N) * len(estimates)
    runs = []
    for horizon in horizons:
        for w in w_N:
            settings = json.loads(json.dumps(dataclasses.asdict(
                ShapeMPC.settings_for(horizon=float(horizon), w_N=float(w)))))
            mpc = None
            for estimate in estimates:
                wanted = {"path": str(path.expr), "settings": settings,
                          "duration": duration, "current": true_current,
                          "estimate": estimate, "seed": 0}
                found = next((r for r in reuse
                              if all(r.info.get(key) == value for key, value in wanted.items())),
                             None)
                if found is None:
                    if mpc is None:
                        mpc = ShapeMPC(path, horizon=float(horizon), w_N=float(w), jit=jit)
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)   # failures: recorded
                        found = simulate(mpc, paper_initial_state(mpc.n_links), duration,
                                         true_current, estimate=estimate)
                runs.append(found)
                if progress is not None:
                    progress(len(runs), total)
    return runs
