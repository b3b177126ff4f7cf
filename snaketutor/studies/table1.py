"""Table 1 of the paper: its eight cases, and our closed loop for each.

- :data:`PAPER_TABLE1`: the paper's eight cases with the paper's three numbers each.
- :func:`table1`: our closed loop for each case, with the metrics of
  :func:`snaketutor.simulation.closed_loop_metrics` (defined there, once).

Nothing here is tuned to match the paper: every run uses the paper's stated values and our
documented reading of the unstated ones. Ours beside the paper's, as text, CSV or HTML:
:mod:`snaketutor.tables`.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field

from .._validation import check_int, check_progress, check_real, check_sequence, whole_multiple
from ..mpc import ShapeMPC
from ..mpc_settings import MPCSettings
from ..results import SimulationResult
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state, paper_path
from ..simulation import simulate
from ..solvers import SolverOptions

__all__ = ["Table1Case", "Table1Row", "PAPER_TABLE1", "CASE_KEYS", "table1", "check_settings"]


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


def check_settings(settings: dict, forbidden=("horizon",)) -> None:
    """Refuse keyword settings that are not fields of MPCSettings or SolverOptions, or that the
    study sets itself (``forbidden``)."""
    if not isinstance(settings, Mapping):
        raise TypeError(f"settings must be a dict of MPCSettings or SolverOptions fields, got "
                        f"{type(settings).__name__}")
    forbidden = check_sequence("forbidden", forbidden, minimum=0)
    fields = {f.name for f in dataclasses.fields(MPCSettings)} | set(
        SolverOptions.field_names())
    for name in settings:
        if name in forbidden:
            raise ValueError(f"{name} is set by each case and cannot be given here")
        if name not in fields:
            raise TypeError(f"unknown setting {name!r}; "
                            f"accepted: {sorted(fields - set(forbidden))}")


def table1(progress=None, *, cases=None, duration: float = PAPER_DURATION, seed: int = 0,
           current=PAPER_CURRENT, keep_results: bool = True, **settings) -> list[Table1Row]:
    """Run the closed loop for the cases of the paper's Table 1.

    Every case uses the paper's path ``Phi = y - sin x``, start ``p = (-1, -1)`` m with all
    link angles zero, current ``V_c = (-0.2, 0.1)`` m/s and the paper's settings (13)
    (:class:`snaketutor.mpc_settings.MPCSettings`), with the case's horizon and current estimate.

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
        Keep each :class:`~snaketutor.results.SimulationResult` in its row.
    **settings
        Any other field of :class:`snaketutor.mpc_settings.MPCSettings` (not ``horizon``, which each
        case sets), e.g. ``half_length=0.1`` for a sensitivity run.

    Returns
    -------
    list of Table1Row
        In the order of ``cases``.

    References
    ----------
    Table 1 and Section 4 of the paper.
    """
    check_progress(progress)
    chosen = _select_cases(cases)
    duration = check_real("duration", duration, positive=True)
    seed = check_int("seed", seed, minimum=0)
    if not isinstance(keep_results, bool):
        raise TypeError(f"keep_results must be True or False, got {keep_results!r}")
    check_settings(settings)
    configs = [ShapeMPC.settings_for(horizon=c.horizon, **settings) for c in chosen]
    steps = [whole_multiple("duration", duration, s.dt) for s in configs]   # validate first
    total, done = sum(steps), 0
    rows = []
    for case, K in zip(chosen, steps, strict=True):
        mpc = ShapeMPC(paper_path(), horizon=case.horizon, **settings)
        offset = done
        inner = None if progress is None else (lambda k, _K, o=offset: progress(o + k, total))
        result = simulate(mpc, paper_initial_state(mpc.n_links), duration, current,
                          estimate=case.estimate, seed=seed, progress=inner)
        done += K
        result.info["case"] = case.key
        rows.append(Table1Row(case, dict(result.metrics), result if keep_results else None))
    return rows
