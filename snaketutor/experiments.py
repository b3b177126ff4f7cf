"""Table 1 of the paper reproduced, and a sensitivity study of what the paper leaves open.

One home for the computations that the Table 1 chapter, the command line
(``python -m snaketutor table1``) and the tests share:

- :data:`PAPER_TABLE1`: the paper's eight cases with the paper's three numbers each.
- :func:`table1`: our closed loop for each case, with the metrics of
  :func:`snaketutor.simulation.closed_loop_metrics` (defined there, once).
- :func:`format_table1`, :func:`table1_html`, :func:`write_table1_csv`: ours beside the paper's.
- :func:`error_definitions`, :func:`window`: other readings of "average link error".
- :func:`sensitivity`: the closed loop for the choices the paper does not state (``l``, ``N``,
  R's angular weight, the duration) and the error's definition.
- :func:`path_from_spec`: ``"sinusoid"``, ``"line"``, ``"circle"`` or a typed potential -> a path.

Nothing here is tuned to match the paper: every run uses the paper's stated values and our
documented reading of the unstated ones, unless a sensitivity row says otherwise.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import csv
import dataclasses
import html
import io
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._validation import check_int, check_real
from .mpc import MPCSettings, ShapeMPC
from .kinematics import k_matrix, link_positions
from .paths import Circle, Line, Path, Sinusoid, check_path, distance_to_path
from .simulation import (
    PAPER_CURRENT,
    SimulationResult,
    closed_loop_metrics,
    paper_initial_state,
    simulate,
)

__all__ = [
    "Table1Case",
    "Table1Row",
    "PAPER_TABLE1",
    "CASE_KEYS",
    "table1",
    "table1_records",
    "format_table1",
    "table1_html",
    "write_table1_csv",
    "window",
    "error_definitions",
    "ERROR_DEFINITIONS",
    "Variant",
    "SENSITIVITY_VARIANTS",
    "SensitivityRow",
    "SensitivityStudy",
    "sensitivity",
    "path_from_spec",
    "PATH_SPECS",
    "link_speed_bounds",
    "average_error_lower_bound",
    "html_table",
]

# ---------------------------------------------------------------------------------- Table 1


@dataclass(frozen=True)
class Table1Case:
    """One row of the paper's Table 1: the case and the paper's three numbers.

    Attributes
    ----------
    key : str
        Short name (``"T0.2"``, ..., ``"known"``, ``"stochastic"``, ``"unknown"``).
    label : str
        The row's name as in the paper.
    horizon : float
        T_mpc [s].
    estimate : str
        The current estimate, one of :data:`snaketutor.simulation.ESTIMATES`.
    paper_error, paper_solve_time, paper_active : float, float, int
        The paper's "Avg. link error", "Avg. solution time [s]" and "Nr. active rel. angle
        constraints".
    """

    key: str
    label: str
    horizon: float
    estimate: str
    paper_error: float
    paper_solve_time: float
    paper_active: int


PAPER_TABLE1: tuple[Table1Case, ...] = (
    Table1Case("T0.2", "T_mpc = 0.2 s", 0.2, "known", 0.00703, 0.0193, 51),
    Table1Case("T0.5", "T_mpc = 0.5 s", 0.5, "known", 0.00336, 0.0536, 35),
    Table1Case("T1", "T_mpc = 1 s", 1.0, "known", 0.00294, 0.1237, 20),
    Table1Case("T1.5", "T_mpc = 1.5 s", 1.5, "known", 0.00296, 0.1872, 14),
    Table1Case("T2.5", "T_mpc = 2.5 s", 2.5, "known", 0.00302, 0.3489, 12),
    Table1Case("known", "Known current", 2.0, "known", 0.00299, 0.2779, 12),
    Table1Case("stochastic", "Stochastic current est.", 2.0, "stochastic", 0.00359, 0.2516, 13),
    Table1Case("unknown", "Unknown current", 2.0, "unknown", 0.01928, 0.2754, 14),
)
"""The paper's Table 1, row by row: the first five with the current known, the last three at
T_mpc = 2 s."""

CASE_KEYS: tuple[str, ...] = tuple(c.key for c in PAPER_TABLE1)
"""The short names of the eight cases, in the paper's order."""


@dataclass
class Table1Row:
    """Our closed loop for one case of Table 1.

    Attributes
    ----------
    case : Table1Case
    metrics : dict
        :func:`snaketutor.simulation.closed_loop_metrics` of the run (plus wall time, failures).
    result : SimulationResult or None
        The recorded run (None when ``keep_results=False``).
    """

    case: Table1Case
    metrics: dict
    result: SimulationResult | None = field(default=None, repr=False)

    @property
    def avg_link_error(self) -> float:
        return self.metrics["avg_link_error"]

    @property
    def avg_solve_time(self) -> float:
        return self.metrics["avg_solve_time"]

    @property
    def active_constraints(self) -> int:
        return self.metrics["active_constraints"]


def _select_cases(cases) -> list[Table1Case]:
    if cases is None:
        return list(PAPER_TABLE1)
    if isinstance(cases, (str, Table1Case)):
        cases = [cases]
    try:
        cases = list(cases)
    except TypeError:
        raise TypeError(f"cases must be None or a list of case keys {list(CASE_KEYS)}, "
                        f"got {cases!r}") from None
    by_key = {c.key: c for c in PAPER_TABLE1}
    chosen = []
    for c in cases:
        if isinstance(c, Table1Case):
            chosen.append(c)
        elif isinstance(c, str) and c in by_key:
            chosen.append(by_key[c])
        else:
            raise ValueError(f"cases: unknown case {c!r}; the cases are {list(CASE_KEYS)}")
    if not chosen:
        raise ValueError(f"cases must name at least one case of {list(CASE_KEYS)}")
    return chosen


def _check_progress(progress):
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be None or a callable progress(done, total), "
                        f"got {type(progress).__name__}")


def _check_settings(settings: dict, forbidden=("horizon",)) -> None:
    fields = {f.name for f in dataclasses.fields(MPCSettings)}
    for name in settings:
        if name in forbidden:
            raise ValueError(f"{name} is set by each case and cannot be given here")
        if name not in fields:
            raise TypeError(f"unknown setting {name!r}; accepted: {sorted(fields - set(forbidden))}")


def table1(progress=None, *, cases=None, duration: float = 15.0, seed: int = 0,
           current=PAPER_CURRENT, keep_results: bool = True, **settings) -> list[Table1Row]:
    """Run the closed loop for the cases of the paper's Table 1.

    Every case uses the paper's path ``Phi = y - sin x``, start ``p = (-1, -1)`` m with all
    link angles zero, current ``V_c = (-0.2, 0.1)`` m/s and the paper's settings (13)
    (:class:`snaketutor.mpc.MPCSettings`), with the case's horizon and current estimate.

    Parameters
    ----------
    progress : callable, optional
        ``progress(done, total)``, called after every closed-loop sample of every case
        (``total`` = the samples of all cases together), e.g. a
        :class:`snaketutor.progress.TextProgress`.
    cases : list of str, optional
        Keys of the cases to run (:data:`CASE_KEYS`); default all eight, in the paper's order.
    duration : float
        [s] of each closed loop (default 15 s, our reading of the paper).
    seed : int
        Seed of the stochastic estimate.
    current : (float, float)
        The true current [m/s].
    keep_results : bool
        Keep each :class:`~snaketutor.simulation.SimulationResult` in its row.
    **settings
        Any other field of :class:`snaketutor.mpc.MPCSettings` (not ``horizon``, which each
        case sets), e.g. ``half_length=0.1`` for a sensitivity run.

    Returns
    -------
    list of Table1Row
        In the order of ``cases``.

    References
    ----------
    Table 1 and Section 4 of the paper.
    """
    _check_progress(progress)
    chosen = _select_cases(cases)
    duration = check_real("duration", duration, positive=True)
    seed = check_int("seed", seed)
    if not isinstance(keep_results, bool):
        raise TypeError(f"keep_results must be True or False, got {keep_results!r}")
    _check_settings(settings)
    configs = [MPCSettings(horizon=c.horizon, **settings) for c in chosen]   # validate first
    steps = []
    for s in configs:
        K = round(duration / s.dt)
        if K < 1 or abs(K * s.dt - duration) > 1e-9 * max(duration, 1.0):
            raise ValueError(f"duration must be a positive whole multiple of dt = {s.dt} s, "
                             f"got {duration}")
        steps.append(K)
    total, done = sum(steps), 0
    rows = []
    for case, K in zip(chosen, steps):
        mpc = ShapeMPC(Sinusoid(), horizon=case.horizon, **settings)
        offset = done
        inner = None if progress is None else (lambda k, _K, o=offset: progress(o + k, total))
        result = simulate(mpc, paper_initial_state(mpc.n_links), duration, current,
                          estimate=case.estimate, seed=seed, progress=inner)
        done += K
        result.info["case"] = case.key
        rows.append(Table1Row(case, dict(result.metrics), result if keep_results else None))
    return rows


_COLUMNS = (
    ("key", "key"), ("case", "case"), ("horizon_s", "T_mpc [s]"), ("estimate", "estimate"),
    ("avg_link_error", "avg. link error"), ("paper_avg_link_error", "paper"),
    ("avg_solve_time_s", "avg. solution time [s]"), ("paper_avg_solve_time_s", "paper"),
    ("active_constraints", "active rel. angle constraints"), ("paper_active_constraints", "paper"),
    ("rms_link_error", "RMS link error"), ("max_joint_violation_rad", "max joint violation [rad]"),
    ("max_input_violation", "max input violation"), ("failures", "failed solves"),
    ("wall_time_s", "wall time [s]"),
)


def table1_records(rows) -> list[dict]:
    """One flat dict per row: our three numbers beside the paper's, and a few more.

    The keys are those of the CSV file (:func:`write_table1_csv`).
    """
    out = []
    for row in rows:
        if not isinstance(row, Table1Row):
            raise TypeError(f"rows must be Table1Row objects (from table1()), got {type(row).__name__}")
        c, m = row.case, row.metrics
        out.append({
            "key": c.key, "case": c.label, "horizon_s": c.horizon, "estimate": c.estimate,
            "avg_link_error": m["avg_link_error"], "paper_avg_link_error": c.paper_error,
            "avg_solve_time_s": m["avg_solve_time"], "paper_avg_solve_time_s": c.paper_solve_time,
            "active_constraints": m["active_constraints"],
            "paper_active_constraints": c.paper_active,
            "rms_link_error": m["rms_link_error"],
            "max_joint_violation_rad": m["max_joint_violation"],
            "max_input_violation": m["max_input_violation"],
            "failures": m.get("failures", 0), "wall_time_s": m.get("wall_time", float("nan")),
        })
    return out


def write_table1_csv(rows, file) -> None:
    """Write :func:`table1_records` as CSV to a path or an open text file."""
    records = table1_records(rows)
    keys = [k for k, _ in _COLUMNS]
    if isinstance(file, io.TextIOBase) or hasattr(file, "write"):
        writer = csv.DictWriter(file, fieldnames=keys, lineterminator="\n")
        writer.writeheader()
        writer.writerows(records)
        return
    with open(file, "w", newline="", encoding="utf-8") as fh:
        write_table1_csv(rows, fh)


def format_table1(rows) -> str:
    """A plain-text table: our three columns beside the paper's, row by row.

    Examples
    --------
    >>> row = Table1Row(PAPER_TABLE1[0], {"avg_link_error": 0.1, "avg_solve_time": 0.002,
    ...                                   "active_constraints": 7})
    >>> print(format_table1([row]))  # doctest: +NORMALIZE_WHITESPACE
    case                     avg. link error      avg. solution time [s]  active rel. angle constr.
                             ours      paper      ours      paper         ours  paper
    T_mpc = 0.2 s            0.10000   0.00703    0.0020    0.0193           7     51
    """
    records = []
    for row in rows:
        if not isinstance(row, Table1Row):
            raise TypeError(f"rows must be Table1Row objects (from table1()), got {type(row).__name__}")
        records.append(row)
    lines = [
        f"{'case':<25}{'avg. link error':<21}{'avg. solution time [s]':<24}"
        f"active rel. angle constr.",
        f"{'':<25}{'ours':<10}{'paper':<11}{'ours':<10}{'paper':<14}{'ours':>4}  {'paper':>5}",
    ]
    for row in records:
        c, m = row.case, row.metrics
        lines.append(
            f"{c.label:<25}{m['avg_link_error']:<10.5f}{c.paper_error:<11.5f}"
            f"{m['avg_solve_time']:<10.4f}{c.paper_solve_time:<14.4f}"
            f"{m['active_constraints']:>4d}  {c.paper_active:>5d}"
        )
    return "\n".join(lines)


def table1_html(rows) -> str:
    """An HTML table of ours beside the paper's numbers, with the error ratio ours/paper."""
    head = ("<thead><tr><th rowspan='2'>case</th><th colspan='3'>avg. link error</th>"
            "<th colspan='2'>avg. solution time [s]</th>"
            "<th colspan='2'>nr. active rel. angle constraints</th></tr>"
            "<tr><th>ours</th><th>paper</th><th>ours / paper</th><th>ours</th><th>paper</th>"
            "<th>ours</th><th>paper</th></tr></thead>")
    body = []
    for r in table1_records(rows):
        ratio = r["avg_link_error"] / r["paper_avg_link_error"]
        body.append(
            f"<tr><td>{html.escape(r['case'])}</td><td>{r['avg_link_error']:.5f}</td>"
            f"<td>{r['paper_avg_link_error']:.5f}</td><td>{ratio:.1f}</td>"
            f"<td>{r['avg_solve_time_s']:.4f}</td><td>{r['paper_avg_solve_time_s']:.4f}</td>"
            f"<td>{r['active_constraints']}</td><td>{r['paper_active_constraints']}</td></tr>"
        )
    return (f"<table class='table snaketutor-table1'>{head}<tbody>{''.join(body)}"
            f"</tbody></table>")


# --------------------------------------------------------------------------- error readings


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
        from .kinematics import link_positions

        if path is None:
            path = Path.from_expression(result.info["path"])
        l = result.info["settings"]["half_length"]
        X, Y = link_positions(result.q, l)
        pad = 2.0 + float(np.abs(e).max())
        win = (X.min() - pad, X.max() + pad, Y.min() - pad, Y.max() + pad)
        out["mean_distance"] = float(np.mean(distance_to_path(path, X, Y, window=win,
                                                              resolution=600)))
    return out


# ------------------------------------------------------------------------------ sensitivity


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


_R_ANG = 30.0 * math.pi / 180.0   # (13c), the angular weight of R

SENSITIVITY_VARIANTS: tuple[Variant, ...] = (
    Variant("l", "l = 0.1 m", {"half_length": 0.1}),
    Variant("l", "l = 0.15 m", {"half_length": 0.15}),
    Variant("l", "l = 0.3 m", {"half_length": 0.3}),
    Variant("N", "N = 4 (R of (13c) has 2 + 4 entries)", {"n_links": 4}),
    Variant("N", "N = 8", {"n_links": 8}),
    Variant("R", "R angular weight 30π/180 / 10", {"R": (0.01, 0.01) + (_R_ANG / 10,) * 6}),
    Variant("R", "R angular weight 30π/180 / 100", {"R": (0.01, 0.01) + (_R_ANG / 100,) * 6}),
    Variant("diagnostic", "angular rate limit 60°/s (paper: 40°/s)",
            {"angular_rate_limit": math.radians(60.0)}, stated=True),
    Variant("diagnostic", "w_N = 0.1 (paper: 1)", {"w_N": 0.1}, stated=True),
)
"""The runs of :func:`sensitivity` beyond our baseline (l = 0.2 m, N = 6, (13c) as
diag(0.01 I_2, 30π/180 I_N)); each changes one thing."""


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
        :func:`error_definitions` of the run (without the distance).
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
        :func:`error_definitions` of the baseline, the Euclidean distance included.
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


def sensitivity(progress=None, *, duration: float = 15.0, durations=(10.0, 20.0, 30.0),
                variants=SENSITIVITY_VARIANTS, transient: float = 5.0,
                horizon: float = 2.0) -> SensitivityStudy:
    """The closed loop with the paper's unstated or ambiguous choices varied one at a time.

    The baseline is our Table 1 "Known current" case (T = 2 s, l = 0.2 m, N = 6). It is run
    once for the longest of ``durations`` (and ``duration``); every shorter duration, the
    baseline included, is a window of that one run (:func:`window`). Each :class:`Variant` is a
    run of ``duration`` seconds. Every row reports the error in three readings (Table 1's
    mean |e|, and mean |e| and mean e^2 with the first ``transient`` seconds left out).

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
    _check_progress(progress)
    duration = check_real("duration", duration, positive=True)
    transient = check_real("transient", transient, nonnegative=True)
    horizon = check_real("horizon", horizon, positive=True)
    try:
        durations = [float(d) for d in durations]
    except (TypeError, ValueError):
        raise TypeError(f"durations must be a sequence of numbers [s], got {durations!r}") from None
    durations = [check_real("durations", d, positive=True) for d in durations]
    variants = list(variants)
    for v in variants:
        if not isinstance(v, Variant):
            raise TypeError(f"variants must be Variant objects, got {type(v).__name__}")
        _check_settings(v.settings)
    if transient >= min([duration] + durations):
        raise ValueError(f"transient = {transient} s must be shorter than every duration")
    long_duration = max([duration] + durations)
    mpcs = [ShapeMPC(Sinusoid(), horizon=horizon)] + [ShapeMPC(Sinusoid(), horizon=horizon,
                                                                **v.settings) for v in variants]
    runs = [(mpcs[0], long_duration)] + [(m, duration) for m in mpcs[1:]]
    Ks = [round(d / m.settings.dt) for m, d in runs]
    total, done = sum(Ks), 0
    results = []
    for (mpc, d), K in zip(runs, Ks):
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
    for v, res in zip(variants, results[1:]):
        rows.append(row(v.group, v.label, v.stated, res))
    definitions = error_definitions(baseline, transient)
    return SensitivityStudy(baseline, long, rows, definitions, time.perf_counter() - start)


# ------------------------------------------------------------------------------------ paths

PATH_SPECS = {
    "sinusoid": "the paper's y = sin x (sinusoid:A,w for y = A sin(w x))",
    "line": "the line y = 0.5 x (line:a,b for y = a x + b)",
    "circle": "the circle of radius 2 m about the origin (circle:R or circle:R,cx,cy)",
}
"""Named paths accepted by :func:`path_from_spec`; anything else is read as a potential."""


def path_from_spec(spec) -> Path:
    """A path from a short specification, for the command line and the explorer.

    Parameters
    ----------
    spec : str or Path
        ``"sinusoid"`` (the paper's ``y - sin x``; ``"sinusoid:A,w"`` for ``y - A sin(w x)``),
        ``"line"`` (``y = 0.5 x``; ``"line:a,b"`` for ``y = a x + b``), ``"circle"`` (radius
        2 m about the origin; ``"circle:R"`` or ``"circle:R,cx,cy"``), or any potential
        ``Phi(x, y)`` in Python syntax, e.g. ``"y - 0.5*sin(1.5*x)"``
        (:meth:`snaketutor.paths.Path.from_expression`). A Path is returned as it is.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        For a malformed specification or a refused expression; the message says what is
        accepted.

    Examples
    --------
    >>> path_from_spec("sinusoid").expr
    y - sin(x)
    >>> path_from_spec("line:1,2").expr
    -x + y - 2
    >>> path_from_spec("x**2/4 + y**2 - 1").expr
    x**2/4 + y**2 - 1
    """
    if isinstance(spec, Path):
        return spec
    if not isinstance(spec, str):
        raise TypeError(f"path must be a string (sinusoid, line, circle or an expression in "
                        f"x and y) or a Path, got {type(spec).__name__}")
    text = spec.strip()
    name, _, args = text.partition(":")
    name = name.strip().lower()
    if name in PATH_SPECS:
        try:
            values = [float(a) for a in args.split(",")] if args.strip() else []
        except ValueError:
            raise ValueError(f"path {spec!r}: the numbers after ':' must be comma-separated "
                             f"reals, e.g. {name}:{'1,1' if name != 'circle' else '2'}") from None
        allowed = {"sinusoid": (0, 2), "line": (0, 1, 2), "circle": (0, 1, 3)}[name]
        if len(values) not in allowed:
            raise ValueError(f"path {spec!r}: {name} takes {' or '.join(map(str, allowed))} "
                             f"numbers after ':' ({PATH_SPECS[name]})")
        if name == "sinusoid":
            return Sinusoid(*values) if values else Sinusoid()
        if name == "line":
            return Line(*values) if values else Line(0.5)
        if not values:
            return Circle(2.0)
        return Circle(values[0], center=tuple(values[1:3])) if len(values) == 3 else Circle(values[0])
    return Path.from_expression(text)


# ------------------------------------------------------------- a bound on the start-up's share


def link_speed_bounds(n_links: int = 6, half_length: float = 0.2, *,
                      linear_rate_limit: float = 1.0,
                      angular_rate_limit: float = math.radians(40.0),
                      current=PAPER_CURRENT) -> np.ndarray:
    """The fastest each link centre can move while the input respects (11d) [m/s].

    From (4)-(5), link i's centre moves with ``(Xdot_i, Ydot_i) = pdot + l sum_j K_ji
    thetadot_j (sin theta_j, -cos theta_j)``, where ``pdot = u_p + V_c`` ((3)) and
    ``|u_px|, |u_py| <= v_max``, ``|thetadot_j| = |u_theta_j| <= omega_max`` ((11d)). Hence

        s_i = sqrt((v_max + |V_cx|)^2 + (v_max + |V_cy|)^2) + l omega_max sum_j |K_ji|.

    Parameters
    ----------
    n_links : int
    half_length : float
        l [m].
    linear_rate_limit, angular_rate_limit : float
        v_max [m/s] and omega_max [rad/s] of (11d).
    current : (float, float)
        The true current [m/s].

    Returns
    -------
    ndarray, shape (N,)

    References
    ----------
    (3), (4), (5) and (11d) in the paper.

    Examples
    --------
    >>> link_speed_bounds(2, 0.5, angular_rate_limit=1.0, current=(0.0, 0.0)).round(4)
    array([1.9142, 1.9142])
    """
    n = check_int("n_links", n_links, minimum=2)
    l = check_real("half_length", half_length, positive=True)
    v = check_real("linear_rate_limit", linear_rate_limit, positive=True)
    w = check_real("angular_rate_limit", angular_rate_limit, positive=True)
    c = np.asarray(current, dtype=float)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"current must be (V_cx, V_cy) in m/s, got {current!r}")
    p_max = math.hypot(v + abs(c[0]), v + abs(c[1]))
    return p_max + l * w * np.abs(k_matrix(n)).sum(axis=0)


def average_error_lower_bound(path: Path | None = None, q0=None, *, half_length: float = 0.2,
                              duration: float = 15.0, dt: float = 0.1,
                              linear_rate_limit: float = 1.0,
                              angular_rate_limit: float = math.radians(40.0),
                              current=PAPER_CURRENT, gradient_bound: float | None = None,
                              power: int = 1) -> float:
    """A lower bound on Table 1's average link error that holds for EVERY controller.

    While the inputs respect (11d), link centre i moves no faster than ``s_i``
    (:func:`link_speed_bounds`), and ``|Phi|`` changes along its way by at most
    ``G = sup ||grad Phi||`` per metre, so at every sample

        |e_p,i(t_k)| >= max(0, |e_p,i(0)| - G s_i t_k),

    and the mean of ``|e_p,i(t_k)|^power`` over the links and the samples ``k = 0..K``
    (t = 0 included) is at least the mean of the right-hand side to the same power.

    Parameters
    ----------
    path : Path, optional
        Default the paper's ``Sinusoid()``.
    q0 : array_like, optional
        Start; default the paper's (:func:`snaketutor.simulation.paper_initial_state`).
    half_length, duration, dt : float
        l [m], the run's length [s] and delta [s].
    linear_rate_limit, angular_rate_limit, current
        As in :func:`link_speed_bounds`.
    gradient_bound : float, optional
        ``G``; needed unless the path is a :class:`~snaketutor.paths.Sinusoid`
        (``G = sqrt(1 + A^2 w^2)``) or a :class:`~snaketutor.paths.Line`
        (``G = sqrt(1 + a^2)``), where it is known exactly.
    power : {1, 2}
        1 for the mean of |e| (Table 1, ours), 2 for the mean of e^2.

    Returns
    -------
    float

    References
    ----------
    (3), (4), (5), (8a) and (11d) in the paper; Table 1.

    Examples
    --------
    >>> round(average_error_lower_bound(), 5)     # the paper's setting, l = 0.2 m, 15 s
    0.00377
    """
    path = Sinusoid() if path is None else path
    check_path(path)
    if gradient_bound is None:
        if isinstance(path, Sinusoid):
            gradient_bound = math.sqrt(1.0 + (path.amplitude * path.frequency) ** 2)
        elif isinstance(path, Line):
            gradient_bound = math.sqrt(1.0 + path.slope ** 2)
        else:
            raise ValueError("gradient_bound (an upper bound on ||grad Phi|| where the robot "
                             "can be) is needed for this path")
    G = check_real("gradient_bound", gradient_bound, positive=True)
    q0 = paper_initial_state() if q0 is None else np.asarray(q0, dtype=float)
    if q0.ndim != 1 or q0.size < 4 or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 must be a finite configuration of length N + 2 >= 4, got {q0!r}")
    n = q0.size - 2
    duration = check_real("duration", duration, positive=True)
    dt = check_real("dt", dt, positive=True)
    if power not in (1, 2) or isinstance(power, bool):
        raise ValueError(f"power must be 1 (mean |e|) or 2 (mean e^2), got {power!r}")
    l = check_real("half_length", half_length, positive=True)
    X, Y = link_positions(q0, l)
    e0 = np.abs(np.asarray(path.phi(X, Y), dtype=float))             # |e_p(0)|, (8a)
    s = link_speed_bounds(n, l, linear_rate_limit=linear_rate_limit,
                          angular_rate_limit=angular_rate_limit, current=current)
    t = dt * np.arange(round(duration / dt) + 1)
    floor = np.clip(e0[None, :] - G * s[None, :] * t[:, None], 0.0, None)
    return float(np.mean(floor ** power))


def html_table(records, columns=None, formats=None) -> str:
    """A small HTML table of a list of dicts (for the book; no pandas needed).

    Parameters
    ----------
    records : list of dict
    columns : list of (key, header), optional
        Default every key of the first record.
    formats : dict, optional
        key -> format spec (e.g. ``".5f"``); others are shown with ``str``.
    """
    records = list(records)
    if not records:
        raise ValueError("records must hold at least one row")
    columns = [(k, k) for k in records[0]] if columns is None else list(columns)
    formats = formats or {}
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h in columns)
    body = []
    for r in records:
        cells = []
        for k, _ in columns:
            v = r[k]
            text = format(v, formats[k]) if k in formats and v is not None else str(v)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append(f"<tr>{''.join(cells)}</tr>")
    return (f"<table class='table snaketutor-table'><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>")
