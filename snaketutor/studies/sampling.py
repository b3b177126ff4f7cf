"""The paper's conjecture (Section 5): a shorter horizon with finer sampling, tested as closed
loops compared on a common time grid.

References
----------
Section 5 of the paper (the conjecture); (11a) and Table 1 (the error).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .._validation import (
    as_finite_array,
    check_current,
    check_progress,
    check_real,
    check_sequence,
    whole_multiple,
)
from ..mpc import ShapeMPC
from ..results import SimulationResult
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_path
from ..simulation import simulate
from ..solvers import BACKENDS, DEFAULT_SOLVER
from .realtime import solve_time_stats

__all__ = ["on_grid", "SamplingCase", "sampling_study", "PAPER_CONJECTURE"]

PAPER_CONJECTURE = ((2.0, 0.1), (0.5, 0.025))
"""(T [s], delta [s]) of the paper's main setting and of a shorter horizon with finer sampling,
both M = 20 intervals: the conjecture of the paper's Section 5."""


def on_grid(result: SimulationResult, grid: float = 0.1):
    """The samples of a recorded closed loop at the times ``0, grid, 2 grid, ...``.

    Runs with different sampling intervals delta are compared on a common grid: for delta =
    0.025 s and a grid of 0.1 s every fourth sample is taken. The plant (3) with the input held
    is integrated exactly, so these are the true states at the grid times, not interpolations.

    Parameters
    ----------
    result : SimulationResult
    grid : float
        [s], a whole multiple of the run's delta.

    Returns
    -------
    t : ndarray, shape (G,)
        The grid times [s].
    link_errors : ndarray, shape (G, N)
        e_p at those times.

    Examples
    --------
    >>> import numpy as np
    >>> from snaketutor.simulation import SimulationResult
    >>> r = SimulationResult(t=0.05 * np.arange(5), q=np.zeros((5, 4)), u=np.zeros((4, 4)),
    ...                      link_errors=np.arange(10.0).reshape(5, 2),
    ...                      joint_angles=np.zeros((5, 1)), estimates=np.zeros((4, 2)),
    ...                      solve_times=np.zeros(4), iterations=np.zeros(4, dtype=int),
    ...                      info={"settings": {"dt": 0.05}})
    >>> t, e = on_grid(r, 0.1)
    >>> t.tolist(), e[:, 0].tolist()
    ([0.0, 0.1, 0.2], [0.0, 4.0, 8.0])
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult, got {type(result).__name__}")
    grid = check_real("grid", grid, positive=True)
    dt = float(result.info["settings"]["dt"])
    every = whole_multiple("grid", grid, dt, "the run's dt")
    idx = np.arange(0, len(result.t), every)
    return result.t[idx], result.link_errors[idx]


@dataclass
class SamplingCase:
    """One closed loop of :func:`sampling_study`.

    Attributes
    ----------
    horizon, dt : float
        T and delta [s].
    M : int
        Intervals of the horizon, T / delta.
    grid : float
        [s] the common grid of the comparison.
    grid_error : float
        Mean |e_p| over the links and the grid times (Table 1's average at the grid).
    own_error : float
        Mean |e_p| over the links and all of the run's own samples.
    median_ms, mean_ms, p99_ms, max_ms : float
        Solve times [ms] over the warm solves.
    build_s : float
        [s] to build the controller.
    fallbacks : int
        Solves the back-end handed to its fallback (``"ipm"``: to ipopt).
    result : SimulationResult
    """

    horizon: float
    dt: float
    M: int
    grid: float
    grid_error: float
    own_error: float
    median_ms: float
    mean_ms: float
    p99_ms: float
    max_ms: float
    build_s: float
    fallbacks: int
    result: SimulationResult = field(repr=False)

    @property
    def solves_per_second(self) -> float:
        """Solves per second of robot time, 1 / delta."""
        return 1.0 / self.dt

    @property
    def load(self) -> float:
        """The computational load, median solve time / delta (the share of each sample spent
        solving)."""
        return self.median_ms / (1e3 * self.dt)

    @property
    def load_max(self) -> float:
        """The worst sample's load, largest solve time / delta."""
        return self.max_ms / (1e3 * self.dt)

    def record(self) -> dict:
        """The case as a flat dict (for a table)."""
        return {"horizon": self.horizon, "dt": self.dt, "M": self.M,
                "grid_error": self.grid_error, "own_error": self.own_error,
                "median_ms": self.median_ms, "mean_ms": self.mean_ms, "p99_ms": self.p99_ms,
                "max_ms": self.max_ms, "fallbacks": self.fallbacks,
                "solves_per_s": self.solves_per_second, "load_pct": 100 * self.load,
                "load_max_pct": 100 * self.load_max,
                "solve_s_per_robot_s": self.mean_ms * 1e-3 / self.dt}


def _pair(name: str, value) -> tuple[float, float]:
    """A case (T, delta) [s]: two positive numbers."""
    arr = as_finite_array(name, value)
    if arr.shape != (2,) or np.any(arr <= 0):
        raise ValueError(f"{name} must be a pair (T, delta) of positive times [s], got "
                         f"{str(value)[:60]}")
    return float(arr[0]), float(arr[1])


def sampling_study(cases=PAPER_CONJECTURE, *, duration: float = PAPER_DURATION,
                   grid: float = 0.1, solver: str = DEFAULT_SOLVER, jit=None,
                   current=PAPER_CURRENT,
                   progress=None) -> list[SamplingCase]:
    """The paper's conjecture: closed loops with other horizons and sampling intervals.

    The paper's conclusions conjecture "that for this problem, the relevant part of the
    solution does not lie very far off into the future, and so predicting on a shorter absolute
    time horizon with finer discretization should be investigated". Each case (T, delta) is a
    closed loop of ``duration`` seconds (:func:`snaketutor.simulation.simulate`, the paper's
    start, current and weights, the current known) with the given back-end; its error is
    compared with the others' on the common ``grid``.

    Parameters
    ----------
    cases : sequence of (float, float)
        (T, delta) [s] pairs; default :data:`PAPER_CONJECTURE`, (2, 0.1) and (0.5, 0.025).
    duration : float
        [s] of every run, a whole multiple of ``grid``.
    grid : float
        [s], the comparison's time grid, a whole multiple of every case's delta.
    solver : str
        The back-end (default the default, ``"ipm"``).
    jit : bool or None
        As for :class:`~snaketutor.mpc.ShapeMPC`.
    current : (float, float)
        [m/s].
    progress : callable, optional
        ``progress(done, total)`` over the samples of all runs.

    Returns
    -------
    list of SamplingCase

    References
    ----------
    Section 5 of the paper (the conjecture); (11a) and Table 1 (the error).
    """
    if isinstance(cases, tuple) and len(cases) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in cases):
        raise TypeError(f"cases must be a sequence of (T, delta) pairs [s], got the single pair "
                        f"{cases!r}: wrap it in a list")
    pairs = check_sequence("cases", cases, _pair, item="(T, delta) pair")
    duration = check_real("duration", duration, positive=True)
    grid = check_real("grid", grid, positive=True)
    BACKENDS.check(solver).resolve_jit(jit)        # a wrong solver or jit is refused here
    current = check_current("current", current)
    check_progress(progress)
    whole_multiple("duration", duration, grid, "grid")
    for h, d in pairs:
        ShapeMPC.settings_for(horizon=h, dt=d)
        if abs(round(grid / d) * d - grid) > 1e-9 * max(grid, 1.0) or round(grid / d) < 1:
            raise ValueError(f"grid = {grid} s must be a whole multiple of every case's delta; "
                             f"case (T = {h}, delta = {d}) is not")
    total = sum(round(duration / d) for _, d in pairs)
    done, out = 0, []
    for h, d in pairs:
        start = time.perf_counter()
        mpc = ShapeMPC(paper_path(), horizon=h, dt=d, solver=solver, jit=jit)
        build = time.perf_counter() - start
        inner = None if progress is None else (lambda k, _K, o=done: progress(o + k, total))
        result = simulate(mpc, duration=duration, current=current, progress=inner)
        done += round(duration / d)
        _, errors = on_grid(result, grid)
        out.append(SamplingCase(h, d, mpc.steps, grid, float(np.abs(errors).mean()),
                                float(result.metrics["avg_link_error"]),
                                **solve_time_stats(result.solve_times[1:]), build_s=build,
                                fallbacks=int(mpc.fallbacks),
                                result=result))
    return out
