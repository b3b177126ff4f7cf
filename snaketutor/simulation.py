"""The closed loop of Section 4, run and recorded: the MPC in feedback with the kinematic
plant (3).

At every sample ``t_k = k delta`` the MPC is solved from the measured configuration with a
current ESTIMATE, the plan's first input is applied, and the plant integrates the TRUE current
with RK4 over one interval: :class:`snaketutor.loop.ClosedLoop` with a
:class:`snaketutor.plants.KinematicPlant` and one of the estimators of
:mod:`snaketutor.estimators`. The metrics of Table 1 are defined here, once.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np

from ._validation import (
    check_configuration,
    check_current,
    check_int,
    check_real,
    whole_multiple,
)
from .estimators import ESTIMATORS, make_estimator
from .kinematics import relative_angles
from .loop import ClosedLoop, Estimator, input_after_failure
from .mpc import ShapeMPC
from .obstacles import check_obstacles, check_start_clear, clearance
from .plants import KinematicPlant
from .scenario import PAPER_CURRENT, PAPER_DURATION, STOCHASTIC_STD, paper_initial_state

__all__ = ["simulate", "SimulationResult", "closed_loop_metrics", "ESTIMATES",
           "ACTIVE_TOLERANCE", "STOCHASTIC_STD", "PAPER_CURRENT", "paper_initial_state",
           "input_after_failure"]

ESTIMATES = tuple(ESTIMATORS)
"""How the MPC's current estimate V_c_hat is formed (Section 4): the names of
:data:`snaketutor.estimators.ESTIMATORS`."""

ACTIVE_TOLERANCE = math.radians(0.1)
"""[rad] a relative-angle constraint counts as active within 0.1 deg of phi_max (our reading)."""


def closed_loop_metrics(link_errors, joint_angles, u, solve_times, *, joint_limit,
                        input_limits, active_tolerance: float = ACTIVE_TOLERANCE) -> dict:
    """The columns of Table 1, and a few more, from a recorded closed loop.

    Parameters
    ----------
    link_errors : ndarray, shape (K+1, N)
        e_p at the samples t_k = k delta, k = 0..K (t = 0 included).
    joint_angles : ndarray, shape (K+1, N-1)
        phi at the same samples [rad].
    u : ndarray, shape (K, N+2)
        The applied inputs.
    solve_times : ndarray, shape (K,)
        Wall time of each MPC solve [s] (nan where a solve failed).
    joint_limit : float
        phi_max [rad].
    input_limits : ndarray, shape (N+2,)
        u_max.

    Returns
    -------
    dict with
        ``avg_link_error``: mean of |e_p,i(t_k)| over all links i and samples k (Table 1, col 1);
        ``rms_link_error``: the root mean square of the same numbers;
        ``avg_solve_time`` [s]: mean over the successful solves (Table 1, col 2);
        ``active_constraints``: the number of samples at which some |phi_i| is within
        ``active_tolerance`` of phi_max (Table 1, col 3, our reading);
        ``max_joint_violation`` [rad], ``max_input_violation``: largest excess over the limits
        (0 when satisfied).
    """
    e = np.abs(np.asarray(link_errors, dtype=float))
    phi = np.abs(np.asarray(joint_angles, dtype=float))
    u = np.asarray(u, dtype=float)
    times = np.asarray(solve_times, dtype=float)
    active = np.any(phi >= joint_limit - active_tolerance, axis=1)
    return {
        "avg_link_error": float(e.mean()),
        "rms_link_error": float(np.sqrt(np.mean(e ** 2))),
        "avg_solve_time": float(np.nanmean(times)) if np.any(np.isfinite(times)) else float("nan"),
        "median_solve_time": (float(np.nanmedian(times)) if np.any(np.isfinite(times))
                              else float("nan")),
        "active_constraints": int(active.sum()),
        "max_joint_violation": float(np.clip(phi - joint_limit, 0, None).max(initial=0.0)),
        "max_input_violation": float(np.clip(np.abs(u) - np.asarray(input_limits)[None, :], 0,
                                             None).max(initial=0.0)),
    }


@dataclass
class SimulationResult:
    """A recorded closed loop. Arrays are indexed by sample k (t_k = k delta).

    Attributes
    ----------
    t : ndarray, shape (K+1,)
        Sample times [s].
    q : ndarray, shape (K+1, N+2)
        Configurations.
    u : ndarray, shape (K, N+2)
        Applied inputs (u held over [t_k, t_k+1)).
    link_errors : ndarray, shape (K+1, N)
        e_p at every sample.
    joint_angles : ndarray, shape (K+1, N-1)
        phi = D theta [rad].
    estimates : ndarray, shape (K, 2)
        The current estimate used by each solve [m/s].
    solve_times : ndarray, shape (K,)
        Wall time of each solve [s]; nan where it failed.
    iterations : ndarray, shape (K,)
        Solver iterations per solve (-1 where it failed).
    failures : list of (int, str)
        (sample, explanation) of every failed solve.
    metrics : dict
        :func:`closed_loop_metrics` of the run.
    info : dict
        The settings of the run (JSON-serialisable).
    """

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    link_errors: np.ndarray
    joint_angles: np.ndarray
    estimates: np.ndarray
    solve_times: np.ndarray
    iterations: np.ndarray
    failures: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    _ARRAYS = ("t", "q", "u", "link_errors", "joint_angles", "estimates", "solve_times",
               "iterations")

    @property
    def n_links(self) -> int:
        return self.q.shape[1] - 2

    #: The version of the file layout :meth:`save` writes (files without one are version 0,
    #: the same layout).
    FORMAT = 1

    def save(self, filename) -> FilePath:
        """Save to ``.npz`` (arrays, and the rest as JSON) so plots can be redrawn."""
        filename = FilePath(filename)
        if filename.suffix != ".npz":
            raise ValueError(f"filename must end in .npz, got {str(filename)!r}")
        meta = {"format": self.FORMAT, "failures": self.failures, "metrics": self.metrics,
                "info": self.info}
        np.savez_compressed(filename, **{k: getattr(self, k) for k in self._ARRAYS},
                            meta=np.array(json.dumps(_json_safe(meta))))
        return filename

    @classmethod
    def load(cls, filename) -> SimulationResult:
        """Load a result written by :meth:`save`, checking every field.

        Raises
        ------
        FileNotFoundError
            When there is no such file.
        ValueError
            When the file is not a saved result, is of another format version, or a field has
            the wrong type, shape or values; the message names the field.
        """
        try:
            data = np.load(filename, allow_pickle=False)
        except FileNotFoundError:
            raise
        except (OSError, EOFError, ValueError) as exc:
            raise ValueError(f"{filename}: not a readable .npz file "
                             f"({str(exc).splitlines()[0][:80]})") from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError(f"{filename}: not a readable .npz file (a single array)")
        with data:
            missing = [k for k in (*cls._ARRAYS, "meta") if k not in data.files]
            if missing:
                raise ValueError(f"{filename}: not a saved SimulationResult (no "
                                 f"{', '.join(missing)})")
            arrays = {k: data[k] for k in cls._ARRAYS}
            meta_text = str(data["meta"])
        try:
            meta = json.loads(meta_text)
        except ValueError:
            raise ValueError(f"{filename}: its meta field is not JSON") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{filename}: its meta field must be a JSON object")
        version = meta.get("format", 0)
        if version not in (0, cls.FORMAT):
            raise ValueError(f"{filename}: written in format {version!r}, which this version of "
                             f"snaketutor does not read (it reads formats 0 and {cls.FORMAT}: "
                             "save it again with a matching version)")
        fields = _checked_fields(str(filename), arrays, meta)
        return cls(**fields)

    def to_json(self) -> str:
        """The whole result as strict JSON (arrays as nested lists; nan, e.g. the solve time
        of a failed solve, as null)."""
        out = {k: getattr(self, k).tolist() for k in self._ARRAYS}
        out.update(failures=self.failures, metrics=self.metrics, info=self.info)
        return json.dumps(_json_safe(out), allow_nan=False)


def _checked_fields(source: str, arrays: dict, meta: dict) -> dict:
    """The fields of a loaded result, each checked: types, shapes that agree, finite values."""
    def bad(field, why):
        return ValueError(f"{source}: field {field!r} {why}")

    out = {}
    for name, arr in arrays.items():
        if arr.dtype.kind not in "fiu":
            raise bad(name, f"must be numbers, got dtype {arr.dtype}")
        out[name] = arr.astype(int) if name == "iterations" else arr.astype(float)
    t, q = out["t"], out["q"]
    if t.ndim != 1 or t.size < 1:
        raise bad("t", f"must be a 1-D array of sample times, got shape {t.shape}")
    n_s = t.size - 1
    if q.ndim != 2 or q.shape[0] != n_s + 1 or q.shape[1] < 4:
        raise bad("q", f"must have shape ({n_s + 1}, N+2) with N >= 2, got {q.shape}")
    n = q.shape[1] - 2
    shapes = {"u": (n_s, n + 2), "link_errors": (n_s + 1, n), "joint_angles": (n_s + 1, n - 1),
              "estimates": (n_s, 2), "solve_times": (n_s,), "iterations": (n_s,)}
    for name, shape in shapes.items():
        if out[name].shape != shape:
            raise bad(name, f"must have shape {shape} (from t and q), got {out[name].shape}")
    for name in ("t", "q", "u", "link_errors", "joint_angles", "estimates"):
        if not np.all(np.isfinite(out[name])):
            raise bad(name, "must contain only finite numbers (no nan or inf)")
    times = out["solve_times"]
    if np.any(np.isinf(times)) or np.any(times[np.isfinite(times)] < 0):
        raise bad("solve_times", "must be >= 0 [s], or nan for a failed solve")
    if np.any(out["iterations"] < -1):
        raise bad("iterations", "must be >= 0, or -1 for a failed solve")
    if n_s and not np.all(np.diff(t) > 0):
        raise bad("t", "must increase")
    failures = meta.get("failures")
    if not isinstance(failures, list) or not all(
            isinstance(f, list) and len(f) == 2 and isinstance(f[0], int)
            and not isinstance(f[0], bool) and 0 <= f[0] < n_s and isinstance(f[1], str)
            for f in failures):
        raise bad("failures", f"must be a list of [sample, explanation] pairs with samples "
                              f"0..{n_s - 1}, got {str(failures)[:80]}")
    for name in ("metrics", "info"):
        if not isinstance(meta.get(name), dict):
            raise bad(name, f"must be a JSON object, got {type(meta.get(name)).__name__}")
    return dict(out, failures=[tuple(f) for f in failures], metrics=meta["metrics"],
                info=meta["info"])


def _json_safe(value):
    """``value`` with every non-finite float replaced by None (JSON has no nan/inf)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def simulate(mpc: ShapeMPC, q0=None, duration: float = PAPER_DURATION, current=PAPER_CURRENT,
             estimate="known", seed: int = 0, progress=None, obstacles=None) -> SimulationResult:
    """Run the MPC in closed loop with the kinematic plant, as in Section 4.

    Parameters
    ----------
    mpc : ShapeMPC
        The controller (built once; re-solved every sample, warm-started).
    q0 : array_like, shape (N+2,), optional
        Initial configuration; default the paper's, p = (-1, -1) m and all angles zero.
    duration : float
        [s], a whole multiple of the MPC's delta (default 15 s: our reading of the paper,
        whose snapshots run to t = 13 s).
    current : (float, float)
        The TRUE current V_c [m/s] that the plant integrates.
    estimate : {"known", "stochastic", "unknown"} or Estimator
        The MPC's estimate: V_c itself; a fresh draw from N(V_c, 0.04^2 I_2) at every sample
        from a generator seeded by ``seed``; or zero (:mod:`snaketutor.estimators`). Or any
        object with the :class:`snaketutor.loop.Estimator` methods.
    seed : int
        Seed of the stochastic estimate (the same seed gives identical results).
    progress : callable, optional
        Called as ``progress(k, K)`` after every sample (e.g. to drive a progress bar).
    obstacles : sequence of snaketutor.obstacles.Disc, optional
        The obstacle field the run's clearance is measured against (beyond the paper); default
        the MPC's own ``mpc.obstacles``. Give it to measure a controller that does not know
        the obstacles (the head-only or the unconstrained shape MPC) in the same field. With
        obstacles, ``metrics`` has ``min_clearance`` [m] (the exact
        :func:`snaketutor.obstacles.clearance` over all samples) and ``collision_samples``
        (samples with clearance < 0); ``q0`` must be clear of every obstacle.

    Returns
    -------
    SimulationResult

    Notes
    -----
    A failed solve does not end the run: the next input of the last successful plan is applied
    (the plan shifted by the number of samples since it was made; its last input when it runs
    out), the failure is recorded in ``result.failures`` and a warning is issued. Before the
    first successful plan there is no plan to fall back on: the input is zero (the robot drifts
    with the current).
    """
    if not isinstance(mpc, ShapeMPC):
        raise TypeError(f"mpc must be a ShapeMPC, got {type(mpc).__name__}")
    s = mpc.settings
    n = s.n_links
    q = paper_initial_state(n) if q0 is None else check_configuration("q0", q0, n)
    duration = check_real("duration", duration, positive=True)
    K = whole_multiple("duration", duration, s.dt)
    true_current = check_current("current", current)
    seed = check_int("seed", seed, minimum=0)
    field_ = mpc.obstacles if obstacles is None else check_obstacles("obstacles", obstacles)
    check_start_clear("q0", q, field_, s.half_length)
    if isinstance(estimate, str):
        estimator, estimate_name = make_estimator(estimate, true_current, seed), estimate
    elif isinstance(estimate, Estimator):
        estimator, estimate_name = estimate, type(estimate).__name__
    else:
        raise ValueError(f"estimate must be one of {ESTIMATES} or an Estimator, got "
                         f"{estimate!r}")
    loop = ClosedLoop(mpc, KinematicPlant(n, s.dt, true_current), estimator, q)

    def warn(sample):
        if sample.failure is not None:
            warnings.warn(f"t = {sample.t:.2f} s: {sample.failure}; applying the previous "
                          f"plan's next input", RuntimeWarning, stacklevel=4)

    wall = time.perf_counter()
    samples = loop.run(K, observers=[warn], progress=progress)
    wall = time.perf_counter() - wall

    qs = np.vstack([q] + [smp.q_next for smp in samples])
    us = np.array([smp.u for smp in samples])
    estimates = np.array([smp.current_estimate for smp in samples])
    solve_times = np.array([smp.solve_time for smp in samples])
    iterations = np.array([smp.iterations for smp in samples], dtype=int)
    failures = [(smp.k, str(smp.failure)) for smp in samples if smp.failure is not None]
    link_errors = mpc.link_errors(qs)
    joint_angles = relative_angles(qs[:, 2:])
    metrics = closed_loop_metrics(link_errors, joint_angles, us, solve_times,
                                  joint_limit=s.joint_limit, input_limits=s.input_limits)
    metrics["wall_time"] = wall
    metrics["failures"] = len(failures)
    if field_:                                       # beyond the paper: Fig. 1's clearance
        gap = clearance(qs, field_, s.half_length)
        metrics["min_clearance"] = float(gap.min())
        metrics["collision_samples"] = int(np.sum(gap < 0))
    info = {
        "path": str(mpc.path.expr), "settings": mpc.settings_dict(), "duration": duration,
        "current": true_current.tolist(), "estimate": estimate_name, "seed": seed,
        "solver": mpc.solver_name,
    }
    if field_:
        info["obstacles"] = [o.to_dict() for o in field_]
        info["obstacle_margin"] = mpc.obstacle_margin if mpc.obstacles else None
    if mpc.link_weights != "paper":
        info["link_weights"] = mpc.link_weights
    info = json.loads(json.dumps(info))   # plain JSON types, so a loaded result compares equal
    return SimulationResult(t=s.dt * np.arange(K + 1), q=qs, u=us, link_errors=link_errors,
                            joint_angles=joint_angles, estimates=estimates,
                            solve_times=solve_times, iterations=iterations, failures=failures,
                            metrics=metrics, info=info)
