"""Making the MPC real-time: the back-ends compared in lock-step closed loops, the solve time
against the horizon (the paper's Table 1 column), the steps from the paper-faithful baseline to
the default, and the OCP in the banded form the default solver works on.

- :func:`compare_backends`, :func:`compare_controllers`: closed loops of several back-ends (or
  any controllers) advancing in lock-step, one row of statistics each;
- :func:`horizon_sweep`: the same for several horizons T, the paper's column
  (:func:`paper_solve_times`) beside it;
- :data:`LADDER`, :func:`ladder`, :func:`error_spread`, :func:`converged_variants`: rows (a
  comparison, or the benchmark's record of :mod:`snaketutor.book.records`) read as the
  ladder;
- :func:`banded_ocp`, :func:`build_time`: the structure, and what building a back-end costs.

Timings are wall times on whatever machine runs the code; nothing here asserts them.

References
----------
Section 4 (the average solution time of 0.28 s) and Table 1 (solution times against the horizon)
of the paper.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import time
from dataclasses import dataclass

import numpy as np

from .._validation import (
    check_configuration,
    check_current,
    check_int,
    check_limit,
    check_progress,
    check_real,
    check_sequence,
    check_times,
)
from ..estimators import KnownCurrent
from ..kinematics import relative_angles
from ..loop import ClosedLoop, run_lockstep
from ..mpc import ShapeMPC
from ..paper import PAPER
from ..paths import Path, check_path
from ..plants import KinematicPlant
from ..scenario import PAPER_CURRENT, paper_initial_state, paper_path
from ..simulation import closed_loop_metrics
from ..solvers import BACKENDS
from ..solvers.banded import BandedOCP
from .table1 import PAPER_TABLE1

__all__ = [
    "compare_backends",
    "compare_controllers",
    "solve_time_stats",
    "HorizonSweep",
    "horizon_sweep",
    "SWEEP_SOLVERS",
    "SWEEP_HORIZONS",
    "paper_solve_times",
    "LADDER",
    "ladder",
    "error_spread",
    "converged_variants",
    "banded_ocp",
    "build_time",
]

SWEEP_SOLVERS = ("ipm", "rti", "ipopt", "fatrop", "sqp", "opti-mx")
"""The back-ends of the horizon sweep: the quick ones, and the paper-faithful baseline."""

SWEEP_HORIZONS = (0.5, 1.0, 1.5, 2.0, 2.5)
"""[s] the horizons of the sweep (the paper's Table 1 has 0.2 s too; at delta = 0.1 s that is
M = 2 intervals)."""


def _variant(spec, name: str = "variants") -> tuple[str, str, object]:
    """A variant as (label, solver, jit) from a solver name or such a tuple."""
    if isinstance(spec, str):
        label, solver, jit = spec, spec, None
    elif isinstance(spec, tuple) and len(spec) == 3:
        label, solver, jit = spec
    else:
        raise TypeError(f"{name}: a variant must be a solver name or a tuple (label, solver, "
                        f"jit), got {spec!r}")
    if not isinstance(label, str) or not label:
        raise TypeError(f"{name}: a variant's label must be a non-empty string, got {label!r}")
    BACKENDS.check(solver, f"{name}: {label!r}'s solver")
    if jit is not None and not isinstance(jit, bool):
        raise TypeError(f"{name}: variant {label!r}: jit must be True, False or None, got "
                        f"{jit!r}")
    return label, solver, jit


def _variants(variants, name: str = "variants") -> list[tuple[str, str, object]]:
    single = isinstance(variants, tuple) and len(variants) == 3 and \
        isinstance(variants[1], str) and (variants[2] is None or isinstance(variants[2], bool))
    if isinstance(variants, str) or single:
        variants = [variants]
    try:
        items = list(variants)
    except TypeError:
        raise TypeError(f"{name} must be a list of solver names or (label, solver, jit) "
                        f"tuples, got {variants!r}") from None
    out = [_variant(v, name) for v in items]
    if not out:
        raise ValueError(f"{name} must name at least one back-end")
    labels = [v[0] for v in out]
    if len(set(labels)) != len(labels):
        raise ValueError(f"variants: the labels must be distinct, got {labels}")
    return out


def solve_time_stats(times_s) -> dict:
    """``median_ms``, ``mean_ms``, ``p99_ms`` and ``max_ms`` of solve times given in seconds,
    the nan of failed solves left out (all nan when none succeeded)."""
    t = check_times("times_s", times_s) * 1e3
    t = t[np.isfinite(t)]
    if t.size == 0:
        nan = float("nan")
        return {"median_ms": nan, "mean_ms": nan, "p99_ms": nan, "max_ms": nan}
    return {"median_ms": float(np.median(t)), "mean_ms": float(t.mean()),
            "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max())}


def _row(label, controller, build, samples, q0, fallbacks0) -> dict:
    s = controller.settings
    qs = np.vstack([q0] + [smp.q_next for smp in samples])
    times = np.array([smp.solve_time for smp in samples])
    m = closed_loop_metrics(controller.link_errors(qs), relative_angles(qs[:, 2:]),
                            np.array([smp.u for smp in samples]), times,
                            joint_limit=s.joint_limit, input_limits=s.input_limits)
    iters = np.array([smp.iterations for smp in samples[1:]], dtype=float)
    iters = iters[iters >= 0]
    is_mpc = isinstance(controller, ShapeMPC)
    return {"variant": label, "solver": controller.solver_name,
            "jit": bool(controller.backend.jit) if is_mpc else False,
            "horizon": s.horizon, "dt": s.dt, "M": s.steps, "steps": len(times),
            "cold_ms": float(times[0] * 1e3), **solve_time_stats(times[1:]),
            "iterations": float(np.median(iters)) if iters.size else float("nan"),
            "build_s": build, "loop_s": float(sum(smp.wall_time for smp in samples)),
            "avg_link_error": m["avg_link_error"],
            "fallbacks": int(controller.fallbacks - fallbacks0),
            "failures": sum(1 for smp in samples if smp.failure is not None)}


def compare_controllers(controllers, *, steps: int, current=PAPER_CURRENT, q0=None,
                        progress=None) -> list[dict]:
    """Closed loops of controllers that are already built, advancing in lock-step.

    Every sample each controller solves once, in turn, from its own state, applies its first
    input and integrates the plant (3) (:func:`snaketutor.loop.run_lockstep`), so that a slow
    period of the machine hits all of them alike. What :func:`compare_backends` and
    ``benchmarks/bench_solvers.py`` (which adds do-mpc) run.

    Parameters
    ----------
    controllers : list of (label, controller, build_s)
        ``controller`` is a :class:`~snaketutor.mpc.ShapeMPC` or behaves like one in the loop
        (:class:`snaketutor.loop.Controller`) and has ``settings``, ``solver_name``,
        ``fallbacks`` and ``link_errors(q)``.
    steps : int
        Closed-loop samples (>= 2).
    current : (float, float)
        The current [m/s], known to the controllers; the plant (3) integrates it.
    q0 : array_like, optional
        The start of every loop; default the paper's.
    progress : callable, optional
        ``progress(done, steps)`` after every sample.

    Returns
    -------
    list of dict
        One row per controller, in order, with the keys listed in :func:`compare_backends`.
    """
    steps = check_limit("max_samples", "steps", check_int("steps", steps, minimum=2))
    current = check_current("current", current)
    check_progress(progress)
    if not isinstance(controllers, (list, tuple)) or not controllers or not all(
            isinstance(c, tuple) and len(c) == 3 for c in controllers):
        raise TypeError("controllers must be a non-empty list of (label, controller, build_s) "
                        "tuples")
    for label, c, _ in controllers:
        if isinstance(c, type) or not all(hasattr(c, a) for a in (
                "settings", "solver_name", "fallbacks", "link_errors", "solve", "reset")):
            raise TypeError(f"controllers: {label!r} must be a ShapeMPC or behave like one "
                            f"(settings, solver_name, fallbacks, link_errors, solve, reset), "
                            f"got {type(c).__name__}")
    n = controllers[0][1].settings.n_links
    q = paper_initial_state(n) if q0 is None else check_configuration("q0", q0, n)
    loops = [ClosedLoop(c, KinematicPlant(n, c.settings.dt, current), KnownCurrent(current), q)
             for _, c, _ in controllers]
    before = [c.fallbacks for _, c, _ in controllers]
    samples = run_lockstep(loops, steps, progress=progress)
    return [_row(label, c, build, smp, q, f0)
            for (label, c, build), smp, f0 in zip(controllers, samples, before, strict=True)]


def compare_backends(variants, *, steps: int = 20, horizon: float = PAPER.horizon,
                     dt: float = PAPER.dt,
                     current=PAPER_CURRENT, q0=None, path: Path | None = None,
                     progress=None) -> list[dict]:
    """Closed loops of several back-ends on the same problem, advancing in lock-step.

    Each variant is built once (timed), then every sample each solves once, in turn, from its
    own state, applies its first input and integrates the plant (3)
    (:func:`compare_controllers`).

    Parameters
    ----------
    variants : list of str or (label, solver, jit)
        Back-ends (names of :data:`snaketutor.solvers.BACKENDS`, with ``jit=None``), or
        labelled ones with an explicit ``jit``, e.g. ``("ipm, no JIT", "ipm", False)``.
    steps : int
        Closed-loop samples (>= 2).
    horizon, dt : float
        T and delta [s] of every variant (T a whole multiple of delta).
    current : (float, float)
        The current [m/s], known to the MPC.
    q0 : array_like, optional
        The start; default the paper's.
    path : Path, optional
        Default the paper's ``Sinusoid()``.
    progress : callable, optional
        ``progress(done, steps)`` after every sample.

    Returns
    -------
    list of dict
        One row per variant, in order: ``variant``, ``solver``, ``jit`` (compiled code really
        used), ``horizon``, ``dt``, ``M``, ``steps``, ``cold_ms`` (the first solve),
        ``median_ms``, ``mean_ms``, ``p99_ms``, ``max_ms`` (over the warm solves, samples
        2..steps), ``iterations`` (median), ``build_s``, ``loop_s`` (wall time of the loop,
        the plant included), ``avg_link_error`` (Table 1's, over the samples of the loop),
        ``fallbacks``, ``failures``.
    """
    chosen = _variants(variants)
    steps = check_int("steps", steps, minimum=2)
    settings = ShapeMPC.settings_for(horizon=horizon, dt=dt)   # T and delta, before any build
    current = check_current("current", current)
    path = paper_path() if path is None else path
    check_path(path)
    check_progress(progress)
    q = paper_initial_state(settings.n_links) if q0 is None else check_configuration(
        "q0", q0, settings.n_links)
    controllers = []
    for label, solver, jit in chosen:
        start = time.perf_counter()
        mpc = ShapeMPC(path, horizon=horizon, dt=dt, solver=solver, jit=jit)
        controllers.append((label, mpc, time.perf_counter() - start))
    return compare_controllers(controllers, steps=steps, current=current, q0=q,
                               progress=progress)


# ------------------------------------------------------------------------ the horizon sweep


def paper_solve_times() -> dict:
    """The paper's Table 1 solution times [s] with the current known, by horizon T [s].

    Taken from :data:`snaketutor.studies.table1.PAPER_TABLE1` (its rows ``T_mpc = 0.2 ... 2.5 s``
    and "Known current" at T = 2 s), in increasing T.

    Examples
    --------
    >>> times = paper_solve_times()
    >>> sorted(times)
    [0.2, 0.5, 1.0, 1.5, 2.0, 2.5]
    >>> times[2.0]
    0.2779

    References
    ----------
    Table 1 of the paper.
    """
    rows = sorted((c for c in PAPER_TABLE1 if c.estimate == "known"), key=lambda c: c.horizon)
    return {c.horizon: c.paper_solve_time for c in rows}


@dataclass
class HorizonSweep:
    """What :func:`horizon_sweep` returns.

    Attributes
    ----------
    rows : list of dict
        One row per (horizon, variant), the keys of :func:`compare_backends`.
    horizons : tuple of float
        [s], in the order run.
    variants : tuple of str
        The variants' labels.
    dt : float
        delta [s].
    wall_time : float
        [s] to run the whole sweep, the builds included.
    """

    rows: list
    horizons: tuple
    variants: tuple
    dt: float
    wall_time: float

    def series(self, variant: str, key: str = "median_ms"):
        """``(T, values)`` of one variant against the horizon, as arrays."""
        if variant not in self.variants:
            raise ValueError(f"variant must be one of {list(self.variants)}, got {variant!r}")
        rows = sorted((r for r in self.rows if r["variant"] == variant), key=lambda r: r["horizon"])
        if not rows or key not in rows[0]:
            raise ValueError(f"key must be one of {sorted(self.rows[0])}, got {key!r}")
        return (np.array([r["horizon"] for r in rows]), np.array([r[key] for r in rows]))


def horizon_sweep(solvers=SWEEP_SOLVERS, horizons=SWEEP_HORIZONS, *, dt: float = PAPER.dt,
                  steps: int = 25, current=PAPER_CURRENT, progress=None) -> HorizonSweep:
    """Solve time against the horizon for several back-ends: the paper's Table 1 column.

    For every horizon T the variants run :func:`compare_backends`' lock-step closed loop of
    ``steps`` samples from the paper's start, the current known; the rows report the median
    (and mean, 99th percentile, ...) of the warm solve times.

    Parameters
    ----------
    solvers : list of str or (label, solver, jit)
        The variants, as for :func:`compare_backends`; default :data:`SWEEP_SOLVERS`.
    horizons : sequence of float
        [s], each a whole multiple of ``dt``; default :data:`SWEEP_HORIZONS`.
    dt : float
        delta [s] (default the paper's 0.1 s).
    steps : int
        Closed-loop samples per horizon (>= 2).
    current : (float, float)
        [m/s].
    progress : callable, optional
        ``progress(done, total)`` after every sample, ``total = steps * len(horizons)``.

    Returns
    -------
    HorizonSweep

    References
    ----------
    Table 1 of the paper (its solution-time column: :func:`paper_solve_times`).
    """
    start = time.perf_counter()
    chosen = _variants(solvers, "solvers")
    steps = check_limit("max_samples", "steps", check_int("steps", steps, minimum=2))
    dt = check_real("dt", dt, positive=True)
    try:
        horizons = tuple(check_sequence("horizons", horizons,
                                        lambda name, h: check_real(name, h, positive=True),
                                        item="horizon"))
    except TypeError:
        raise TypeError(f"horizons must be a sequence of numbers [s], got {horizons!r}") from None
    for i, h in enumerate(horizons):
        try:
            ShapeMPC.settings_for(horizon=h, dt=dt)    # each a positive multiple of dt
        except ValueError as exc:
            raise ValueError(f"horizons[{i}]: {exc}") from None
    current = check_current("current", current)
    check_progress(progress)
    rows = []
    total = steps * len(horizons)
    for i, h in enumerate(horizons):
        inner = None if progress is None else (lambda k, o=i * steps: progress(o + k, total))
        rows += compare_backends(chosen, steps=steps, horizon=h, dt=dt, current=current,
                                 progress=None if inner is None else (lambda k, _s, f=inner: f(k)))
    return HorizonSweep(rows, horizons, tuple(v[0] for v in chosen), dt,
                        time.perf_counter() - start)


def converged_variants(rows) -> list:
    """The labels of the variants that solve (11) to convergence: all but the real-time
    iterations (``rti...``), which take one QP per sample."""
    return [r["variant"] for r in _rows_of(rows) if not str(r["variant"]).startswith("rti")]


def _rows_of(rows) -> list:
    rows = getattr(rows, "rows", rows)           # a record with .rows, or the rows themselves
    if rows is None or isinstance(rows, (str, bytes, dict)) or not hasattr(rows, "__iter__"):
        raise TypeError(f"rows must be a list of rows (dicts with 'variant'), or a record "
                        f"holding them as .rows, got {type(rows).__name__}")
    rows = list(rows)
    if not all(isinstance(r, dict) and "variant" in r for r in rows):
        raise TypeError("rows must be a list of rows (dicts with 'variant'), or a record "
                        "holding them as .rows")
    return rows


def error_spread(rows, variants=None, reference: str = "ipm") -> float:
    """The largest deviation [%] of the variants' closed-loop errors from ``reference``'s.

    Parameters
    ----------
    rows : list of dict, or a record with ``.rows``
        Rows with ``variant`` and ``avg_link_error`` (the record, or :func:`compare_backends`).
    variants : list of str, optional
        Default every row.
    reference : str
        The variant whose error is the reference.

    Returns
    -------
    float
        ``max |e_v / e_ref - 1| * 100`` over the variants (0 for an empty list).
    """
    rows = _rows_of(rows)
    by = {r["variant"]: r for r in rows}
    if reference not in by:
        raise ValueError(f"reference must be one of {sorted(by)}, got {reference!r}")
    variants = list(by) if variants is None else check_sequence("variants", variants,
                                                                 minimum=0)
    unknown = [v for v in variants if v not in by]
    if unknown:
        raise ValueError(f"variants {unknown} are not in the rows {sorted(by)}")
    ref = by[reference]["avg_link_error"]
    return float(max((100 * abs(by[v]["avg_link_error"] / ref - 1) for v in variants), default=0.0))


LADDER = (
    ("opti-mx", "the paper's formulation: Opti on an MX graph, ipopt, cold start every sample"),
    ("opti", "the graph expanded to SX (scalar operations); primal warm start from the "
             "shifted plan"),
    ("ipopt", "nlpsol directly: input limits as simple bounds, primal-dual warm start"),
    ("ipopt, JIT", "the same, its functions compiled to machine code"),
    ("fatrop", "structure: the KKT system factorised stage by stage (Riccati recursion)"),
    ("fatrop, JIT", "the same, compiled"),
    ("ipm, no JIT", "structure written for this OCP: inputs eliminated, banded Cholesky"),
    ("ipm", "the default: the same, its stage functions compiled"),
    ("rti", "real-time iteration: one Gauss-Newton QP per sample, not converged"),
)
"""The steps from the paper-faithful baseline to the default and beyond: (variant, what
changes), in the order of the chapter."""


def ladder(rows, steps=LADDER) -> list[dict]:
    """The steps of :data:`LADDER` with their times, each against the baseline and the step
    before.

    Parameters
    ----------
    rows : list of dict, or a record with ``.rows``
        The record, or rows of :func:`compare_backends` (labels as in :data:`LADDER`).
    steps : sequence of (str, str)
        (variant, what changes); variants absent from ``rows`` are skipped.

    Returns
    -------
    list of dict
        Per step present: ``variant``, ``change``, ``median_ms``, ``p99_ms``, ``iterations``,
        ``speedup_vs_baseline`` (the first step's median over this one's), ``gain`` (the
        previous present step's median over this one's), ``error_vs_baseline_pct``.
    """
    by = {r["variant"]: r for r in _rows_of(rows)}
    steps = check_sequence("steps", steps)
    if not all(isinstance(s, (tuple, list)) and len(s) == 2 for s in steps):
        raise TypeError("steps must be a sequence of (variant, what changes) pairs, as LADDER")
    present = [(v, c) for v, c in steps if v in by]
    if not present:
        raise ValueError(f"none of the steps {[v for v, _ in steps]} is in the rows {sorted(by)}")
    base = by[present[0][0]]
    out, previous = [], None
    for v, change in present:
        r = by[v]
        out.append({"variant": v, "change": change, "median_ms": r["median_ms"],
                    "p99_ms": r["p99_ms"], "iterations": r["iterations"],
                    "speedup_vs_baseline": base["median_ms"] / r["median_ms"],
                    "gain": previous["median_ms"] / r["median_ms"] if previous else 1.0,
                    "error_vs_baseline_pct": 100 * (r["avg_link_error"] / base["avg_link_error"]
                                                    - 1)})
        previous = r
    return out


# ------------------------------------------------------------------ structure, builds


def banded_ocp(mpc: ShapeMPC) -> BandedOCP:
    """The OCP of ``mpc`` in the form the default solver works on (:mod:`snaketutor.solvers.ipm`).

    The inputs are eliminated through the exact dynamics (11b), the configurations
    ``x = (q_1, ..., q_M)`` are the only variables, and the Hessian is a band matrix
    (:class:`snaketutor.solvers.banded.BandedOCP`). For the ``"ipm"`` and ``"rti"`` back-ends this
    is the back-end's own object; for the others one is built (interpreted, no JIT).

    Parameters
    ----------
    mpc : ShapeMPC

    Returns
    -------
    snaketutor.solvers.banded.BandedOCP

    References
    ----------
    (3), (11) and (12) in the paper.
    """
    if not isinstance(mpc, ShapeMPC):
        raise TypeError(f"mpc must be a ShapeMPC, got {type(mpc).__name__}")
    view = mpc.backend.view                  # the form the back-end iterates on
    if isinstance(view, BandedOCP):
        return view
    return BandedOCP(mpc.ocp, jit=False)


def build_time(solver: str = "ipm", *, jit=None, cold_cache: bool = False,
               path: Path | None = None, **settings) -> float:
    """Seconds to build a :class:`~snaketutor.mpc.ShapeMPC`, with the JIT cache as found or empty.

    Parameters
    ----------
    solver : str
        A back-end of :data:`snaketutor.solvers.BACKENDS`.
    jit : bool or None
        As for ShapeMPC.
    cold_cache : bool
        Build with an empty, temporary JIT cache (``SolverOptions.jit_cache``), so that compiled
        code is compiled afresh, not reused; the folder is removed afterwards.
    path : Path, optional
        Default the paper's ``Sinusoid()``.
    **settings
        Other fields of :class:`~snaketutor.mpc_settings.MPCSettings` (e.g. ``horizon``).

    Returns
    -------
    float
        [s], the wall time of the construction.
    """
    BACKENDS.check(solver)
    if not isinstance(cold_cache, bool):
        raise TypeError(f"cold_cache must be True or False, got {cold_cache!r}")
    path = paper_path() if path is None else path
    check_path(path)
    with _empty_cache() if cold_cache else contextlib.nullcontext() as folder:
        if folder is not None:
            settings = dict(settings, jit_cache=folder)
        start = time.perf_counter()
        ShapeMPC(path, solver=solver, jit=jit, **settings)
        return time.perf_counter() - start


@contextlib.contextmanager
def _empty_cache():
    folder = tempfile.mkdtemp(prefix="snaketutor_jit_")
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)
