"""A sensitivity study of what the paper leaves open: the closed loop with the paper's unstated
or ambiguous choices (l, N, R's angular weight, R's size, the duration) varied one at a time.

- :func:`sensitivity`: the choices varied one at a time (:data:`SENSITIVITY_VARIANTS`);
- :func:`current_penalty`: the unknown current's penalty against how tightly the body fits
  (:data:`PENALTY_VARIANTS`).

References
----------
Section 4, (13) and Table 1 of the paper.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._validation import (
    as_finite_array,
    check_flag,
    check_instance,
    check_progress,
    check_real,
    check_sequence,
    check_text,
    whole_multiple,
)
from ..mpc import ShapeMPC
from ..mpc_settings import MPCSettings
from ..paper import PAPER
from ..results import SimulationResult
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state, paper_path
from ..simulation import simulate
from .readings import error_definitions, window
from .table1 import check_settings

__all__ = ["Variant", "SENSITIVITY_VARIANTS", "SensitivityRow", "SensitivityStudy",
           "sensitivity", "PENALTY_VARIANTS", "PenaltyRow", "current_penalty", "penalty_ratio"]


@dataclass(frozen=True)
class Variant:
    """One run of the sensitivity study: a group, a label, and the settings it changes.

    Attributes
    ----------
    group : str
        What is varied (``"l"``, ``"N"``, ``"R"``, ``"diagnostic"``).
    label : str
        The value, in words.
    settings : dict
        Keyword arguments for :class:`snaketutor.mpc.ShapeMPC` that differ from ours.
    stated : bool
        True when the paper states the parameter (then the run is a diagnostic, not an
        alternative reading).
    """

    group: str
    label: str
    settings: dict
    stated: bool = False

    def __post_init__(self):
        check_text("group", self.group)
        check_text("label", self.label)
        if not isinstance(self.settings, dict):
            raise TypeError(f"settings must be a dict of ShapeMPC settings, got "
                            f"{type(self.settings).__name__}")
        check_flag("stated", self.stated)


_R_ANG = MPCSettings().R[-1]   # (13c), the angular weight of R: 30 pi / 180

SENSITIVITY_VARIANTS: tuple[Variant, ...] = (
    Variant("l", "l = 0.1 m", {"half_length": 0.1}),
    Variant("l", "l = 0.15 m", {"half_length": 0.15}),
    Variant("l", "l = 0.3 m", {"half_length": 0.3}),
    Variant("N", "N = 4 (R of (13c) has 2 + 4 entries)", {"n_links": 4}),
    Variant("N", "N = 8", {"n_links": 8}),
    Variant("R", "R angular weight 30π/180 / 10", {"R": (0.01, 0.01) + (_R_ANG / 10,) * 6}),
    Variant("R", "R angular weight 30π/180 / 100", {"R": (0.01, 0.01) + (_R_ANG / 100,) * 6}),
    Variant("R", "R of (13c) on links 1-4 only (N = 6)",
            {"R": (0.01, 0.01) + (_R_ANG,) * 4 + (0.0, 0.0)}),
    Variant("R", "R of (13c) on links 3-6 only (N = 6)",
            {"R": (0.01, 0.01) + (0.0, 0.0) + (_R_ANG,) * 4}),
    Variant("diagnostic", "angular rate limit 60°/s (paper: 40°/s)",
            {"angular_rate_limit": math.radians(60.0)}, stated=True),
    Variant("diagnostic", "w_N = 0.1 (paper: 1)", {"w_N": 0.1}, stated=True),
)
"""The runs of :func:`sensitivity` beyond our baseline (l = 0.2 m, N = 6, (13c) as
diag(0.01 I_2, 30π/180 I_N)); each changes one thing.

(13c) prints ``I_4`` for the link-angle rates while (13a) has N = 6 weights; the readings
consistent with the print are N = 4 links (the ``"N"`` run), or N = 6 links with only four of
the six rates weighted: the four nearest the tail or the four nearest the head (the two
``"R of (13c) on ..."`` runs; the other two rates are then free within (11d))."""


@dataclass
class SensitivityRow:
    """One run (or one window of the long baseline run) of the sensitivity study.

    Attributes
    ----------
    group, label : str
    stated : bool
        The varied parameter is stated in the paper (a diagnostic run).
    metrics : dict
        :func:`snaketutor.simulation.closed_loop_metrics` of the run.
    errors : dict
        :func:`~snaketutor.studies.readings.error_definitions` of the run (without the distance).
    result : SimulationResult or None
    """

    group: str
    label: str
    stated: bool
    metrics: dict
    errors: dict
    result: SimulationResult | None = field(default=None, repr=False)


@dataclass
class SensitivityStudy:
    """What :func:`sensitivity` returns.

    Attributes
    ----------
    baseline : SimulationResult
        Our Table 1 "Known current" run (the first ``duration`` seconds of ``long``).
    long : SimulationResult
        The same closed loop run for ``long_duration`` seconds.
    rows : list of SensitivityRow
        Baseline first, then the durations, then one row per variant.
    definitions : dict
        :func:`~snaketutor.studies.readings.error_definitions` of the baseline, the Euclidean
        distance included.
    wall_time : float
        [s] to compute the whole study.
    """

    baseline: SimulationResult
    long: SimulationResult
    rows: list
    definitions: dict
    wall_time: float

    def records(self) -> list[dict]:
        """One flat dict per row (for a table)."""
        return [{"group": r.group, "value": r.label,
                 "stated in paper": "yes (diagnostic)" if r.stated else "no",
                 "avg_link_error": r.metrics["avg_link_error"],
                 "mean_abs_steady": r.errors["mean_abs_steady"],
                 "mean_sq_steady": r.errors["mean_sq_steady"],
                 "active_constraints": r.metrics["active_constraints"],
                 "avg_solve_time": r.metrics["avg_solve_time"]} for r in self.rows]


def _variant(name: str, value) -> Variant:
    return check_instance(name, value, Variant, "a Variant")


def sensitivity(progress=None, *, duration: float = PAPER_DURATION, durations=(10.0, 20.0, 30.0),
                variants=SENSITIVITY_VARIANTS, transient: float = 5.0,
                horizon: float = PAPER.horizon) -> SensitivityStudy:
    """The closed loop with the paper's unstated or ambiguous choices varied one at a time.

    The baseline is our Table 1 "Known current" case (T = 2 s, l = 0.2 m, N = 6). It is run
    once for the longest of ``durations`` (and ``duration``); every shorter duration, the
    baseline included, is a window of that one run (:func:`~snaketutor.studies.readings.window`).
    Each :class:`Variant` is a run of ``duration`` seconds. Every row reports the error in three
    readings (Table 1's mean |e|, and mean |e| and mean e^2 with the first ``transient``
    seconds left out).

    Parameters
    ----------
    progress : callable, optional
        ``progress(done, total)`` over all closed-loop samples of the study.
    duration : float
        [s] of the baseline and of every variant (default 15 s).
    durations : sequence of float
        Other durations [s] of the baseline to report.
    variants : sequence of Variant
        The runs beyond the baseline; default :data:`SENSITIVITY_VARIANTS`.
    transient : float
        [s] left out by the steady-state readings.
    horizon : float
        T_mpc [s] of every run (default 2 s, the paper's main setting).

    Returns
    -------
    SensitivityStudy
    """
    start = time.perf_counter()
    check_progress(progress)
    duration = check_real("duration", duration, positive=True)
    transient = check_real("transient", transient, nonnegative=True)
    horizon = check_real("horizon", horizon, positive=True)
    durations = check_sequence("durations", durations,
                               lambda name, d: check_real(name, d, positive=True), minimum=0)
    variants = check_sequence("variants", variants, _variant, minimum=0)
    for v in variants:
        check_settings(v.settings)
    if transient >= min([duration] + durations):
        raise ValueError(f"transient = {transient} s must be shorter than every duration")
    long_duration = max([duration] + durations)
    mpcs = [ShapeMPC(paper_path(), horizon=horizon)] + [
        ShapeMPC(paper_path(), horizon=horizon, **v.settings) for v in variants]
    runs = [(mpcs[0], long_duration)] + [(m, duration) for m in mpcs[1:]]
    Ks = [round(d / m.settings.dt) for m, d in runs]
    total, done = sum(Ks), 0
    results = []
    for (mpc, d), K in zip(runs, Ks, strict=True):
        inner = None if progress is None else (lambda k, _K, o=done: progress(o + k, total))
        results.append(simulate(mpc, paper_initial_state(mpc.n_links), d, PAPER_CURRENT,
                                progress=inner))
        done += K
    long = results[0]
    baseline = window(long, duration)

    def row(group, label, stated, res):
        return SensitivityRow(group, label, stated, res.metrics,
                              error_definitions(res, transient, distance=False), res)

    rows = [row("baseline", f"ours: l = 0.2 m, N = 6, R = (13c), {duration:g} s", False,
                baseline)]
    for d in sorted(set(durations) - {duration}):
        rows.append(row("duration", f"duration {d:g} s", False, window(long, d)))
    for v, res in zip(variants, results[1:], strict=True):
        rows.append(row(v.group, v.label, v.stated, res))
    definitions = error_definitions(baseline, transient)
    return SensitivityStudy(baseline, long, rows, definitions, time.perf_counter() - start)


PENALTY_VARIANTS: tuple[Variant, ...] = (
    Variant("fit", "ours: (13)", {}),
    Variant("fit", "R angular weight / 10", {"R": (0.01, 0.01) + (_R_ANG / 10,) * 6}),
    Variant("fit", "R angular weight / 100", {"R": (0.01, 0.01) + (_R_ANG / 100,) * 6}),
    Variant("fit", "w_N = 0.1", {"w_N": 0.1}, stated=True),
    Variant("fit", "R / 10 and w_N = 0.1",
            {"R": (0.01, 0.01) + (_R_ANG / 10,) * 6, "w_N": 0.1}, stated=True),
)
"""The settings of :func:`current_penalty`: ours, and the weights of the sensitivity study
that fit the body more tightly (each run with the current known and unknown)."""


@dataclass
class PenaltyRow:
    """One setting of :func:`current_penalty`: the closed loop with the current known and
    unknown.

    Attributes
    ----------
    label : str
    stated : bool
        The setting changes a value the paper states.
    settings : dict
        The keyword settings of :class:`snaketutor.mpc.ShapeMPC` that differ from ours.
    known, unknown : SimulationResult
        The runs with ``V_c_hat = V_c`` and ``V_c_hat = 0``.
    reused : tuple of bool
        Whether ``known`` / ``unknown`` was taken from the runs handed in.
    """

    label: str
    stated: bool
    settings: dict
    known: SimulationResult = field(repr=False)
    unknown: SimulationResult = field(repr=False)
    reused: tuple = (False, False)

    @property
    def known_error(self) -> float:
        """Table 1's reading (mean ``|e|``) of the known-current run [m]: how tightly it fits."""
        return self.known.metrics["avg_link_error"]

    @property
    def unknown_error(self) -> float:
        """Table 1's reading of the unknown-current run [m]."""
        return self.unknown.metrics["avg_link_error"]

    @property
    def ratio(self) -> float:
        """unknown / known: the penalty as Table 1 shows it."""
        return self.unknown_error / self.known_error

    @property
    def offset(self) -> float:
        """unknown - known [m]: the penalty in metres."""
        return self.unknown_error - self.known_error


def penalty_ratio(known_error, offset):
    """The unknown/known ratio when not knowing the current adds ``offset`` to the error.

    ``ratio = (known_error + offset) / known_error = 1 + offset / known_error``: the same
    offset is a large factor for a body that fits tightly (small ``known_error``) and a small
    one for a body that fits loosely.

    Parameters
    ----------
    known_error : float or array_like
        > 0 [m], the average link error with the current known.
    offset : float or array_like
        >= 0 [m], what not knowing the current adds.

    Returns
    -------
    float or ndarray

    References
    ----------
    Table 1 of the paper (its rows "Known current" and "Unknown current").

    Examples
    --------
    >>> round(penalty_ratio(0.00299, 0.01928 - 0.00299), 2)     # the paper's own rows
    6.45
    """
    e = as_finite_array("known_error", known_error)
    d = as_finite_array("offset", offset)
    if not np.all(np.isfinite(e)) or np.any(e <= 0):
        raise ValueError(f"known_error must be positive [m], got {known_error!r}")
    if not np.all(np.isfinite(d)) or np.any(d < 0):
        raise ValueError(f"offset must be non-negative [m], got {offset!r}")
    out = 1.0 + d / e
    return float(out) if out.ndim == 0 else out


def _plain(value):
    return json.loads(json.dumps(value))


def current_penalty(progress=None, *, variants=PENALTY_VARIANTS, duration: float = PAPER_DURATION,
                    horizon: float = PAPER.horizon, reuse=()) -> list[PenaltyRow]:
    """The unknown current's penalty (Table 1's last row over its "Known current") for
    settings that fit the body more or less tightly.

    Each :class:`Variant` is run at the paper's scenario with ``V_c_hat = V_c`` and with
    ``V_c_hat = 0`` (Section 4). A run among ``reuse`` with the same settings, estimate,
    duration, current and path is taken instead of running it again (the closed loop is
    deterministic, so it is the same run).

    Parameters
    ----------
    progress : callable, optional
        ``progress(done, total)`` over the closed-loop samples actually run.
    variants : sequence of Variant
        Default :data:`PENALTY_VARIANTS`.
    duration : float
        [s] of every run (default 15 s).
    horizon : float
        T_mpc [s] (default 2 s, the rows "Known current" and "Unknown current").
    reuse : sequence of SimulationResult
        Runs already made, e.g. Table 1's and the sensitivity study's.

    Returns
    -------
    list of PenaltyRow
        In the order of ``variants``.

    References
    ----------
    Section 4 and Table 1 of the paper.
    """
    check_progress(progress)
    duration = check_real("duration", duration, positive=True)
    horizon = check_real("horizon", horizon, positive=True)
    variants = check_sequence("variants", variants, _variant)
    for v in variants:
        check_settings(v.settings)
    reuse = check_sequence("reuse", reuse, lambda name, r: check_instance(
        name, r, SimulationResult, "a SimulationResult"), minimum=0)
    path = str(paper_path().expr)
    current = list(map(float, PAPER_CURRENT))

    def found(settings, estimate):
        for r in reuse:
            i = r.info
            if (i.get("settings") == settings and i.get("estimate") == estimate
                    and i.get("duration") == duration and i.get("current") == current
                    and i.get("path") == path and "window" not in i):
                return r
        return None

    plan = []
    for v in variants:
        target = _plain(dataclasses.asdict(ShapeMPC.settings_for(horizon=horizon,
                                                                 **v.settings)))
        K = whole_multiple("duration", duration, target["dt"])
        plan.append([(v, est, found(target, est), K) for est in ("known", "unknown")])
    total = sum(K for pair in plan for _v, _e, r, K in pair if r is None)
    done, rows = 0, []
    for pair in plan:
        runs = []
        for v, est, r, K in pair:
            if r is None:
                mpc = ShapeMPC(paper_path(), horizon=horizon, **v.settings)
                inner = (None if progress is None
                         else (lambda k, _K, o=done: progress(o + k, total)))
                r = simulate(mpc, paper_initial_state(mpc.n_links), duration, PAPER_CURRENT,
                             estimate=est, progress=inner)
                done += K
            runs.append(r)
        v = pair[0][0]
        rows.append(PenaltyRow(v.label, v.stated, dict(v.settings), runs[0], runs[1],
                               (pair[0][2] is not None, pair[1][2] is not None)))
    return rows
