"""Readings of the paper's "Avg. link error", which the paper does not define, and windows of a
recorded run.

- :func:`window`: the part of a recorded run between two times, its metrics recomputed (a
  window of one long run is the run of every shorter duration).
- :data:`ERROR_DEFINITIONS`, :func:`error_definitions`: the run's link error averaged in
  several ways.
- :class:`Reading`, :data:`READING_GRID`, :func:`reading_values`, :func:`score_readings`: the
  readings as a grid (signal x form x order of the means x start-up left out), and a
  scale-free score of each against the eight rows of Table 1.

References
----------
Table 1 and (8a) of the paper.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._validation import (
    as_finite_array,
    check_flag,
    check_real,
    check_sequence,
)
from ..kinematics import link_positions
from ..paths import Path, check_path, distance_to_path
from ..results import SimulationResult
from ..simulation import closed_loop_metrics
from .table1 import PAPER_TABLE1

__all__ = ["window", "ERROR_DEFINITIONS", "error_definitions", "READING_SIGNALS",
           "READING_FORMS", "READING_ORDERS", "READING_STARTS", "Reading", "reading_grid",
           "READING_GRID", "link_distances", "reading_values", "ReadingScore",
           "score_readings", "RATIO_ROWS"]


def _limits(result: SimulationResult):
    s = result.info["settings"]
    n = result.n_links
    limits = np.array([s["linear_rate_limit"]] * 2 + [s["angular_rate_limit"]] * n)
    return s["joint_limit"], limits


def window(result: SimulationResult, t_end: float | None = None,
           t_start: float = 0.0) -> SimulationResult:
    """The part of a recorded run with ``t_start <= t_k <= t_end``, with its metrics recomputed.

    The closed loop is causal and deterministic, so the first ``T`` seconds of a longer run are
    the run of duration ``T``: a window of one long run gives the metrics of every shorter
    duration without re-solving.

    Parameters
    ----------
    result : SimulationResult
    t_end : float, optional
        [s], default the end of the run.
    t_start : float
        [s], default 0.

    Returns
    -------
    SimulationResult
        Samples ``k0..k1`` of the states and errors and inputs ``k0..k1-1``; its metrics are
        :func:`snaketutor.simulation.closed_loop_metrics` of the window.
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult, got {type(result).__name__}")
    dt = float(result.info["settings"]["dt"])
    K = len(result.t) - 1
    t_end = K * dt if t_end is None else check_real("t_end", t_end, nonnegative=True)
    t_start = check_real("t_start", t_start, nonnegative=True)
    k0, k1 = round(t_start / dt), round(t_end / dt)
    if not 0 <= k0 < k1 <= K:
        raise ValueError(f"need 0 <= t_start < t_end <= {K * dt:g} s (the run's length), "
                         f"got t_start = {t_start}, t_end = {t_end}")
    sl, su = slice(k0, k1 + 1), slice(k0, k1)
    joint_limit, input_limits = _limits(result)
    metrics = closed_loop_metrics(result.link_errors[sl], result.joint_angles[sl],
                                  result.u[su], result.solve_times[su],
                                  joint_limit=joint_limit, input_limits=input_limits)
    failures = [f for f in result.failures if k0 <= f[0] < k1]
    metrics["failures"] = len(failures)
    info = dict(result.info, window=[k0 * dt, k1 * dt])
    return SimulationResult(t=result.t[sl], q=result.q[sl], u=result.u[su],
                            link_errors=result.link_errors[sl],
                            joint_angles=result.joint_angles[sl],
                            estimates=result.estimates[su], solve_times=result.solve_times[su],
                            iterations=result.iterations[su], failures=failures,
                            metrics=metrics, info=info)


ERROR_DEFINITIONS: dict[str, str] = {
    "mean_abs": "mean |e_p,i(t_k)| over all links and samples, t = 0 included (Table 1, ours)",
    "mean_abs_after_t0": "mean |e_p,i(t_k)|, the sample t = 0 left out",
    "mean_abs_steady": "mean |e_p,i(t_k)| over t_k >= transient (the transient left out)",
    "rms": "root mean square of e_p,i(t_k), all samples",
    "mean_sq": "mean e_p,i(t_k)^2, all samples",
    "mean_sq_steady": "mean e_p,i(t_k)^2 over t_k >= transient",
    "head_mean_abs": "mean |e_p,N(t_k)| of the head link only, all samples",
    "mean_distance": "mean Euclidean distance of the link centres to the path, all samples",
}
"""Readings of the paper's "Avg. link error", by key (the paper defines none of them)."""


def error_definitions(result: SimulationResult, transient: float = 5.0, *, path: Path | None = None,
                      distance: bool = True) -> dict[str, float]:
    """The run's link error averaged in each of the ways of :data:`ERROR_DEFINITIONS`.

    Parameters
    ----------
    result : SimulationResult
    transient : float
        [s], the start-up left out by the ``*_steady`` readings.
    path : Path, optional
        The path, for the Euclidean distance; default read from ``result.info["path"]``.
    distance : bool
        Compute ``mean_distance`` (numerically, with
        :func:`snaketutor.paths.distance_to_path`); otherwise it is left out.

    Returns
    -------
    dict
        Key -> value, keys as in :data:`ERROR_DEFINITIONS`.
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult, got {type(result).__name__}")
    path = None if path is None else check_path(path)
    check_flag("distance", distance)
    transient = check_real("transient", transient, nonnegative=True)
    e = np.asarray(result.link_errors, dtype=float)
    steady = result.t >= transient - 1e-9
    if not np.any(steady):
        raise ValueError(f"transient = {transient} s leaves no sample of a run of "
                         f"{result.t[-1]:g} s")
    out = {
        "mean_abs": float(np.mean(np.abs(e))),
        "mean_abs_after_t0": float(np.mean(np.abs(e[1:]))),
        "mean_abs_steady": float(np.mean(np.abs(e[steady]))),
        "rms": float(np.sqrt(np.mean(e ** 2))),
        "mean_sq": float(np.mean(e ** 2)),
        "mean_sq_steady": float(np.mean(e[steady] ** 2)),
        "head_mean_abs": float(np.mean(np.abs(e[:, -1]))),
    }
    if distance:
        out["mean_distance"] = float(np.mean(np.abs(link_distances(result, path))))
    return out


def link_distances(result: SimulationResult, path: Path | None = None) -> np.ndarray:
    """The signed Euclidean distance of every link centre to the path at every sample [m].

    The distance is computed numerically (:func:`snaketutor.paths.distance_to_path`, on a
    600 x 600 tracing grid polished by Newton's method) and carries the sign of
    ``e_p,i = Phi(X_i, Y_i)`` ((8a)), so that it can be averaged signed like the potential.

    Parameters
    ----------
    result : SimulationResult
    path : Path, optional
        The path; default read from ``result.info["path"]``.

    Returns
    -------
    ndarray, shape (K+1, N)

    References
    ----------
    (4) and (8a) in the paper.
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult, got {type(result).__name__}")
    if path is None:
        path = Path.from_expression(result.info["path"])
    check_path(path)
    e = np.asarray(result.link_errors, dtype=float)
    X, Y = link_positions(result.q, result.info["settings"]["half_length"])   # (4)
    pad = 2.0 + float(np.abs(e).max())
    win = (X.min() - pad, X.max() + pad, Y.min() - pad, Y.max() + pad)
    d = distance_to_path(path, X, Y, window=win, resolution=600)
    return np.where(e < 0, -d, d)


READING_SIGNALS: dict[str, str] = {
    "phi": "e_p,i = Phi at every link centre (8a)",
    "distance": "the signed distance of every link centre to the path",
    "head": "e_p,N = Phi at the head link alone",
}
"""What is averaged: the potential of (8a), the distance to the path, or the head alone."""

READING_FORMS: dict[str, str] = {
    "signed": "signed",
    "abs": "absolute value",
    "square": "square",
}
"""The form taken of the signal: signed, ``|.|``, or ``(.)^2``."""

READING_ORDERS: dict[str, str] = {
    "pointwise": "the form of every e_p,i(t_n), then the mean over links and samples",
    "links_first": "the mean over the links at each sample, its form, then over samples",
    "samples_first": "the mean over the samples for each link, its form, then over links",
}
"""Where the form is taken: of each link's error at each sample, or of a mean over the links
(the body's mean error at each sample), or of a mean over the samples (each link's mean
error over the run)."""

READING_STARTS: tuple[float, ...] = (0.0, 3.0, 5.0, 8.0)
"""[s] the start-up left out: none, or the samples t_n < 3, 5 or 8 s."""


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's "Avg. link error": a cell of the grid.

    ``value = mean_outer form(mean_inner signal)`` over the samples ``t_n >= start``, where the
    order says which mean comes first (see :data:`READING_ORDERS`; ``"pointwise"`` takes the
    form of every number and then the mean of all of them).

    Attributes
    ----------
    signal : str
        A key of :data:`READING_SIGNALS`.
    form : str
        A key of :data:`READING_FORMS`.
    order : str
        A key of :data:`READING_ORDERS`.
    start : float
        [s], the samples before it are left out.

    Raises
    ------
    ValueError
        If a field is not one of its allowed values; the message names the field.
    """

    signal: str
    form: str
    order: str
    start: float = 0.0

    def __post_init__(self):
        for name, allowed in (("signal", READING_SIGNALS), ("form", READING_FORMS),
                              ("order", READING_ORDERS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {list(allowed)}, "
                                 f"got {getattr(self, name)!r}")
        object.__setattr__(self, "start", check_real("start", self.start, nonnegative=True))

    @property
    def key(self) -> str:
        """A short name, e.g. ``"phi square links_first 5s"``."""
        return f"{self.signal} {self.form} {self.order} {self.start:g}s"

    def describe(self) -> str:
        """The reading in words (a line of a table)."""
        what = {"phi": "e", "distance": "d", "head": "e_N"}[self.signal]
        formed = {"signed": "{}", "abs": "|{}|", "square": "({})^2"}[self.form]
        if self.form == "signed" or self.order == "pointwise":
            text = "mean " + formed.format(what)
        elif self.order == "links_first":
            text = "mean_t " + formed.format(f"mean_i {what}")
        else:
            text = "mean_i " + formed.format(f"mean_t {what}")
        return text + (", all samples" if self.start == 0 else f", t >= {self.start:g} s")

    def value(self, signal, t) -> float:
        """The reading of one run's signal.

        Parameters
        ----------
        signal : array_like, shape (K+1, N)
            ``e_p`` (for ``"phi"`` and ``"head"``) or the signed distances (for
            ``"distance"``) at the samples ``t``.
        t : array_like, shape (K+1,)
            [s] the sample times.

        Returns
        -------
        float
            Signed for the ``"signed"`` form; >= 0 otherwise.
        """
        x = as_finite_array("signal", signal)
        t = as_finite_array("t", t)
        if x.ndim != 2 or t.shape != (x.shape[0],):
            raise ValueError(f"signal must have shape (K+1, N) and t shape (K+1,), got "
                             f"{x.shape} and {t.shape}")
        keep = t >= self.start - 1e-9
        if not np.any(keep):
            raise ValueError(f"start = {self.start} s leaves no sample of a run of "
                             f"{t[-1]:g} s")
        x = x[keep]
        if self.signal == "head":
            x = x[:, -1:]
        form = {"signed": lambda v: v, "abs": np.abs, "square": np.square}[self.form]
        if self.order == "pointwise":
            return float(np.mean(form(x)))
        axis = 1 if self.order == "links_first" else 0
        return float(np.mean(form(np.mean(x, axis=axis))))


def reading_grid(starts=READING_STARTS) -> tuple[Reading, ...]:
    """Every distinct reading of the grid signal x form x order x start.

    Where two cells are the same number they appear once: the signed form is linear, so the
    three orders give the same mean (kept as ``"pointwise"``); the head is one link, so its
    ``"links_first"`` is its ``"pointwise"`` and its ``"samples_first"`` is the signed mean
    (or its square): the head is read pointwise only.

    Parameters
    ----------
    starts : sequence of float
        [s] the start-ups to leave out (default :data:`READING_STARTS`).

    Returns
    -------
    tuple of Reading
        3 signals: 7 + 7 + 3 readings for each start.

    Examples
    --------
    >>> len(reading_grid())
    68
    """
    try:
        starts = [check_real("starts", s, nonnegative=True) for s in starts]
    except TypeError:
        raise ValueError(f"starts must be a sequence of times [s], got {starts!r}") from None
    if not starts:
        raise ValueError("starts must name at least one start-up time")
    out = []
    for start in starts:
        for signal in READING_SIGNALS:
            for form in READING_FORMS:
                for order in READING_ORDERS:
                    if form == "signed" and order != "pointwise":
                        continue
                    if signal == "head" and order != "pointwise":
                        continue
                    out.append(Reading(signal, form, order, start))
    return tuple(out)


READING_GRID: tuple[Reading, ...] = reading_grid()
"""The readings of :func:`reading_grid` at the start-ups :data:`READING_STARTS`: the successor
of :data:`ERROR_DEFINITIONS`, which names some of its cells (``mean_abs`` is
``Reading("phi", "abs", "pointwise")``, ``mean_sq_steady`` with 5 s is
``Reading("phi", "square", "pointwise", 5.0)``)."""


def _reading(name: str, value) -> Reading:
    if isinstance(value, type) or not isinstance(value, Reading):
        raise ValueError(f"readings must be a non-empty sequence of Reading objects; {name} is "
                         f"{value!r}"[:200])
    return value


def reading_values(result: SimulationResult, readings=READING_GRID, *,
                   path: Path | None = None, distances=None) -> dict[str, float]:
    """One run's link error in each reading.

    Parameters
    ----------
    result : SimulationResult
    readings : sequence of Reading
        Default :data:`READING_GRID`.
    path : Path, optional
        For the distance; default read from ``result.info["path"]``.
    distances : array_like, shape (K+1, N), optional
        :func:`link_distances` of the run, if already computed (it is the slow part).

    Returns
    -------
    dict
        ``reading.key -> value``, in the order of ``readings``.
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult, got {type(result).__name__}")
    readings = check_sequence("readings", readings, _reading)
    path = None if path is None else check_path(path)
    e = np.asarray(result.link_errors, dtype=float)
    if any(r.signal == "distance" for r in readings):
        distances = (link_distances(result, path) if distances is None
                     else as_finite_array("distances", distances))
        if distances.shape != e.shape:
            raise ValueError(f"distances must have the shape of the link errors {e.shape}, "
                             f"got {distances.shape}")
    return {r.key: r.value(distances if r.signal == "distance" else e, result.t)
            for r in readings}


RATIO_ROWS: dict[str, tuple[str, str]] = {
    "horizon": ("T0.2", "known"),
    "unknown": ("unknown", "known"),
    "stochastic": ("stochastic", "known"),
}
"""The three unit-free ratios of Table 1's rows that :func:`score_readings` reports."""


@dataclass(frozen=True)
class ReadingScore:
    """How well one reading of our runs fits the paper's column, scale-free.

    With ``r_c = ln(ours_c / paper_c)`` for the rows ``c`` (ours as ``|value|``):

    Attributes
    ----------
    reading : Reading
    spread : float
        The standard deviation of ``r_c`` over all the rows: 0 when ours is the paper's column
        times one constant (the score; smaller is better).
    spread_without_unknown : float
        The same without the unknown-current row.
    scale : float
        ``exp(mean r_c)``: the constant factor between ours and the paper's (in units of the
        reading: m or m^2).
    worst : float
        ``exp(max |r_c - mean r_c|)``: the factor by which the worst row is off once the
        scale is taken out.
    worst_without_unknown : float
        The same over the rows without the unknown current.
    ratios : dict
        Ours, ``name -> ours_top / ours_bottom`` for :data:`RATIO_ROWS`.
    paper_ratios : dict
        The paper's, the same ratios.
    """

    reading: Reading
    spread: float
    spread_without_unknown: float
    scale: float
    worst: float
    worst_without_unknown: float
    ratios: dict
    paper_ratios: dict


def score_readings(values: Mapping, paper: Mapping | None = None,
                   readings=READING_GRID) -> list[ReadingScore]:
    """Score every reading against the paper's column of Table 1, best first.

    Nothing is fitted: each reading is applied to our runs as they are, and the score says how
    far ours is from being the paper's column times a constant (which takes the unit and the
    overall level out, so that a squared reading, in m^2, compares as fairly as a mean ``|e|``).

    Parameters
    ----------
    values : mapping
        Case key -> :func:`reading_values` of our run of that case. The cases of
        :data:`RATIO_ROWS` must be among them.
    paper : mapping, optional
        Case key -> the paper's "Avg. link error"; default the values of
        :data:`~snaketutor.studies.table1.PAPER_TABLE1`.
    readings : sequence of Reading
        Default :data:`READING_GRID`; every one must have a value in every case.

    Returns
    -------
    list of ReadingScore
        Sorted by ``spread``, smallest first.

    References
    ----------
    Table 1 of the paper.
    """
    if not isinstance(values, Mapping):
        raise TypeError(f"values must be a mapping case -> reading values, got "
                        f"{type(values).__name__}")
    paper = {c.key: c.paper_error for c in PAPER_TABLE1} if paper is None else dict(paper)
    cases = [c for c in paper if c in values]
    needed = {c for pair in RATIO_ROWS.values() for c in pair}
    if not needed <= set(cases):
        raise ValueError(f"values must hold the cases {sorted(needed)} (and their paper "
                         f"values), got {sorted(values)}")
    if any(not paper[c] > 0 for c in cases):
        raise ValueError("paper values must be positive")
    readings = check_sequence("readings", readings, _reading)
    out = []
    for r in readings:
        try:
            ours = {c: abs(float(values[c][r.key])) for c in cases}
        except KeyError:
            raise ValueError(f"values: reading {r.key!r} is missing in some case") from None
        if min(ours.values()) == 0.0:
            logs = None
        else:
            logs = np.array([math.log(ours[c] / paper[c]) for c in cases])
        rest = np.array([c != "unknown" for c in cases])

        def stats(mask, logs=logs):
            if logs is None:
                return math.inf, math.inf
            dev = logs[mask] - logs[mask].mean()
            return float(np.std(logs[mask])), float(math.exp(np.abs(dev).max()))

        spread, worst = stats(np.ones(len(cases), bool))
        spread_rest, worst_rest = stats(rest)
        scale = math.nan if logs is None else math.exp(float(logs.mean()))
        out.append(ReadingScore(
            r, spread, spread_rest, scale, worst, worst_rest,
            {k: ours[a] / ours[b] if ours[b] else math.inf
             for k, (a, b) in RATIO_ROWS.items()},
            {k: paper[a] / paper[b] for k, (a, b) in RATIO_ROWS.items()}))
    return sorted(out, key=lambda s: s.spread)
