"""Fig. 1 of the paper in closed loop (beyond the paper): a cluttered corridor along the
sinusoid, three controllers that differ in one setting each, clearance measured exactly.

- :data:`PAPER_FIELD`: discs on both sides of the paper's sinusoid at its first crest and
  trough, the inner ones where the paper-weight body cuts the bend;
- :data:`VARIANTS`: (a) head-only following (``link_weights="head"``), (b) the paper's shape
  MPC, (c) the shape MPC with the obstacles as constraints;
- :func:`run_variants`: the three closed loops at the paper's setting, each measured against
  the same field (:func:`snaketutor.simulation.simulate` with ``obstacles=``);
- :func:`comparison_rows`: the chapter's table;
- :func:`compare_backends`: the default back-end and ipopt on the SAME states of one closed
  loop: solve times, their ratio and the plans' agreement (``benchmarks/bench_obstacles.py``).

References
----------
Fig. 1, Section 4 of the paper.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

import numpy as np

from .._validation import check_current, check_int, check_limit, check_progress, check_real
from ..currents import check_current_profile
from ..estimators import KnownCurrent
from ..kinematics import head_position
from ..loop import ClosedLoop
from ..mpc import MPCSolveError, ShapeMPC
from ..obstacle_motion import obstacle_metrics
from ..obstacles import Disc, check_obstacles
from ..paths import Sinusoid
from ..plants import KinematicPlant
from ..recorders import TrajectoryRecorder
from ..results import check_result
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state
from ..simulation import simulate
from ..solvers import BACKENDS

__all__ = ["corridor_field", "PAPER_FIELD", "VARIANTS", "run_variants", "comparison_rows",
           "head_advance", "compare_backends"]


def corridor_field(gap: float = 0.15, inner_radius: float = 0.25,
                   outer_radius: float = 0.2, path: Sinusoid | None = None,
                   bends: int = 2) -> tuple[Disc, ...]:
    """Discs on both sides of the sinusoid ``y = A sin(w x)`` (default the paper's, A = w = 1)
    at its first crest (x = pi / (2 w)) and, with ``bends=2``, its first trough: each disc's
    edge ``gap`` [m] from the path along the vertical, the inner one (inside the bend, where a
    body that cuts the corner goes) of radius ``inner_radius``, the outer one of
    ``outer_radius``. Inner then outer disc, crest first."""
    gap = check_real("gap", gap, positive=True)
    ri = check_real("inner_radius", inner_radius, positive=True)
    ro = check_real("outer_radius", outer_radius, positive=True)
    path = Sinusoid() if path is None else path
    if not isinstance(path, Sinusoid):
        raise TypeError(f"path must be a Sinusoid, got {type(path).__name__}")
    if isinstance(bends, bool) or bends not in (1, 2):
        raise ValueError(f"bends must be 1 or 2, got {bends!r}")
    A, w = path.amplitude, path.frequency
    out = []
    for x, side in ((math.pi / (2 * w), 1.0), (3 * math.pi / (2 * w), -1.0))[:bends]:
        y = side * A                                      # the crest or the trough
        out.append(Disc((x, y - side * (gap + ri)), ri))  # inside the bend
        out.append(Disc((x, y + side * (gap + ro)), ro))  # outside
    return tuple(out)


PAPER_FIELD = corridor_field()
"""The chapter's field: a corridor 0.3 m wide at the sinusoid's first crest and trough."""

VARIANTS = {
    "head-only": {"link_weights": "head"},
    "shape MPC": {},
    "shape MPC + obstacles": {"obstacles": PAPER_FIELD},
}
"""The three controllers, each one setting away from the next: (a) only the head's error and
velocity in the cost; (b) the paper's OCP (11)-(13); (c) (b) with the obstacle constraints."""


def _field(field) -> tuple[Disc, ...]:
    """The obstacle field of a study: at least one disc."""
    field = check_obstacles("field", field)
    if not field:
        raise ValueError("field must hold at least one obstacle (a Disc)")
    return field


def head_advance(result) -> float:
    """[m] how far the head moved along x (the sinusoid is travelled towards +x)."""
    check_result("result", result)
    x0, _ = head_position(result.q[0], result.info["settings"]["half_length"])
    x1, _ = head_position(result.q[-1], result.info["settings"]["half_length"])
    return float(x1 - x0)


def run_variants(field=PAPER_FIELD, *, duration: float = PAPER_DURATION,
                 current=PAPER_CURRENT, variants=None, progress=None, **settings) -> dict:
    """The closed loops of :data:`VARIANTS` (or ``variants``) at the paper's setting, each
    measured against ``field`` (the constrained variant avoids ``field`` itself).

    Returns
    -------
    dict of name -> SimulationResult (``metrics["min_clearance"]`` along the motion,
    ``["min_sample_clearance"]``, ``["collision_samples"]``, ``["collision_intervals"]``)
    """
    field = _field(field)
    variants = VARIANTS if variants is None else variants
    if not isinstance(variants, Mapping) or not all(
            isinstance(k, str) and isinstance(v, Mapping) for k, v in variants.items()):
        raise TypeError(f"variants must be a dict name -> ShapeMPC settings (as VARIANTS), got "
                        f"{type(variants).__name__}")
    duration = check_real("duration", duration, positive=True)
    current = check_current_profile("current", current)
    check_progress(progress)
    out = {}
    for name, kwargs in variants.items():
        kwargs = dict(kwargs)
        if "obstacles" in kwargs:
            kwargs["obstacles"] = field
        mpc = ShapeMPC(Sinusoid(), **kwargs, **settings)
        out[name] = simulate(mpc, duration=duration, current=current, obstacles=field,
                             progress=progress)
    return out


def comparison_rows(results: dict) -> list[dict]:
    """One row per variant: min clearance along the motion and at the samples [m], collision
    samples, head advance [m], average link error [m] (Table 1's column 1), median solve time
    [ms], failed solves."""
    if not isinstance(results, Mapping) or not results:
        raise TypeError(f"results must be a non-empty dict name -> SimulationResult (from "
                        f"run_variants), got {type(results).__name__}")
    rows = []
    for name, r in results.items():
        check_result(f"results[{name!r}]", r)
        if "min_clearance" not in r.metrics:
            raise ValueError(f"results[{name!r}] must be a run measured against obstacles "
                             f"(its metrics have no min_clearance)")
        m = r.metrics
        rows.append({"controller": name, "min_clearance": m["min_clearance"],
                     "min_sample_clearance": m["min_sample_clearance"],
                     "collision_samples": m["collision_samples"], "advance": head_advance(r),
                     "avg_link_error": m["avg_link_error"],
                     "median_solve_ms": 1e3 * m["median_solve_time"],
                     "failures": m["failures"]})
    return rows


def compare_backends(steps: int = 150, field=PAPER_FIELD, *, current=PAPER_CURRENT,
                     reference: str = "ipopt") -> dict:
    """The default back-end and ``reference`` on the same states of one closed loop.

    The loop (:class:`snaketutor.loop.ClosedLoop`, the kinematic plant, the known current)
    is driven by the default back-end (``ipm``); an observer of every sample has
    ``reference`` (warm-started from its own previous plan) solve the OCP from the same
    measured state.

    Returns
    -------
    dict with the median and 90th percentile of the warm solve times [ms] of each, the ratio
    of the medians, the largest differences between their plans (``max_plan_difference`` [m or
    rad] over all configurations; ``max_cost_difference``, relative), ipm's fallbacks, and the
    run's :func:`snaketutor.obstacle_motion.obstacle_metrics` (``min_clearance`` along the motion,
    ``min_sample_clearance``, ``collision_samples``, ``collision_intervals``).
    """
    steps = check_limit("max_samples", "steps", check_int("steps", steps, minimum=2))
    field = _field(field)
    current = check_current("current", current)
    BACKENDS.check(reference, "reference")
    ipm = ShapeMPC(Sinusoid(), obstacles=field)
    ref = ShapeMPC(Sinusoid(), obstacles=field, solver=reference)
    times = {"ipm": [], reference: []}
    diffs = {"plan": 0.0, "cost": 0.0, "ref_failures": 0}

    def solve_reference(sample):
        """``reference`` from the state the loop's ipm solved from; compare the plans."""
        try:
            other = ref.solve(sample.q_estimate, current)
        except MPCSolveError:
            diffs["ref_failures"] += 1
            other = None
        if sample.k > 0:                             # the first solves are cold
            times["ipm"].append(sample.plan.solve_time)
            if other is not None:
                times[reference].append(other.solve_time)
        if other is not None:
            plan = sample.plan
            diffs["plan"] = max(diffs["plan"], float(np.abs(plan.q - other.q).max()))
            diffs["cost"] = max(diffs["cost"],
                                abs(plan.cost - other.cost) / max(1.0, abs(other.cost)))

    plant = KinematicPlant(ipm.n_links, ipm.settings.dt, np.asarray(current, dtype=float))
    loop = ClosedLoop(ipm, plant, KnownCurrent(current), paper_initial_state(ipm.n_links),
                      failures=())                   # a failed ipm solve ends the comparison
    record = TrajectoryRecorder(loop.state.copy(), current)
    loop.run(steps, observers=[solve_reference, record])
    plan_diff, cost_diff, ref_failures = diffs["plan"], diffs["cost"], diffs["ref_failures"]
    clear = obstacle_metrics(record.q, field, ipm.settings.half_length)
    t_ipm, t_ref = (1e3 * np.array(times[k]) for k in ("ipm", reference))
    return {
        "steps": steps, "reference": reference,
        "ipm_median_ms": float(np.median(t_ipm)), "ipm_p90_ms": float(np.percentile(t_ipm, 90)),
        "ref_median_ms": float(np.median(t_ref)), "ref_p90_ms": float(np.percentile(t_ref, 90)),
        "speed_ratio": float(np.median(t_ref) / np.median(t_ipm)),
        "max_plan_difference": plan_diff, "max_cost_difference": cost_diff,
        "ipm_fallbacks": ipm.fallbacks, "ref_failures": ref_failures,
        **clear, "timestamp": time.strftime("%Y-%m-%d %H:%M"),
    }
