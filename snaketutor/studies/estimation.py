"""The current estimated in the loop: Table 1's three estimates beside a Kalman filter.

The paper closes its current study with "including an estimator in the loop is a viable
strategy" (Section 4). This study puts one there (:class:`snaketutor.kalman.KalmanCurrent`)
and compares it with the paper's three estimates for three currents (:data:`PROFILES`: the
paper's constant one, a step at t = 6 s, a rotating one), with the centre of mass measured
exactly or with noise:

- :func:`estimation_runs`: one closed loop per (current, noise, estimate);
- :func:`monte_carlo`: the same over several seeds, where the randomness acts;
- :func:`gap_closure`: how much of the unknown-current penalty an estimate wins back;
- :func:`estimate_error`: the current estimate's error after a transient;
- :func:`nees_runs`: the filter's normalised estimation error squared over seeds (its
  consistency check, :func:`snaketutor.kalman.nees`);
- :func:`filter_step_response`: the filter alone (no MPC) on a step of the current.

References
----------
Section 4 and Table 1 of the paper; (3) (the model the filter uses).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .._validation import (
    as_finite_array,
    check_flag,
    check_instance,
    check_int,
    check_limit,
    check_progress,
    check_real,
    check_sequence,
)
from ..currents import RandomWalkCurrent, RotatingCurrent, StepCurrent, check_current_profile
from ..kalman import DEFAULT_PROCESS_STD, KalmanCurrent, nees
from ..loop import ClosedLoop
from ..mpc import ShapeMPC
from ..paper import PAPER
from ..plants import KinematicPlant
from ..recorders import TrajectoryRecorder
from ..results import SimulationResult, check_result
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state, paper_path
from ..simulation import ESTIMATES, simulate

__all__ = ["PROFILES", "PROFILE_LABELS", "STEP_TIME", "EstimationRow", "estimation_runs",
           "monte_carlo", "gap_closure", "estimate_error", "nees_runs",
           "filter_step_response", "rise_time", "random_walk_profile"]

STEP_TIME = 6.0
"""[s] when the step current steps."""

PROFILES: dict[str, object] = {
    "constant": PAPER_CURRENT,
    "step": StepCurrent(STEP_TIME, (0.25, -0.2)),
    "rotating": RotatingCurrent(),
}
"""The currents of the study: the paper's constant (-0.2, 0.1) m/s; a step from it to
(0.25, -0.2) m/s at t = 6 s; the paper's current turning by a quarter circle in 15 s."""

PROFILE_LABELS = {"constant": "constant", "step": "step at 6 s", "rotating": "rotating"}


@dataclass
class EstimationRow:
    """One closed loop of the study.

    Attributes
    ----------
    profile : str
        A key of :data:`PROFILES`.
    noise : float
        sigma [m] of the position measurement.
    estimate : str
        One of :data:`snaketutor.simulation.ESTIMATES`.
    metrics : dict
        The run's :func:`~snaketutor.simulation.closed_loop_metrics`, plus
        ``estimate_rms`` [m/s], the current estimate's RMS error over t >= ``after``.
    result : SimulationResult or None
    """

    profile: str
    noise: float
    estimate: str
    metrics: dict
    result: SimulationResult | None = field(default=None, repr=False)

    @property
    def avg_link_error(self) -> float:
        return self.metrics["avg_link_error"]


def estimate_error(result: SimulationResult, after: float = 0.0) -> float:
    """[m/s] the RMS over the samples ``t >= after`` of ``|V_c_hat - V_c|`` (both
    components)."""
    check_result("result", result)
    after = check_real("after", after, nonnegative=True)
    keep = result.t[:-1] >= after - 1e-9
    if not np.any(keep):
        raise ValueError(f"after = {after:g} s is beyond the run ({result.t[-1]:g} s)")
    err = result.current_estimates[keep] - result.true_currents[keep]
    return float(np.sqrt(np.mean(np.sum(err ** 2, axis=1))))


def _check_profile(profile):
    if isinstance(profile, str):
        if profile not in PROFILES:
            raise ValueError(f"profile must be one of {list(PROFILES)}, got {profile!r}")
        return profile, PROFILES[profile]
    return getattr(profile, "describe", lambda: repr(profile))(), \
        check_current_profile("profile", profile)


def _estimator(estimate, noise, process_std):
    if estimate not in ESTIMATES:
        raise ValueError(f"estimate must be one of {ESTIMATES}, got {estimate!r}")
    if estimate == "kalman":
        return KalmanCurrent(process_std=process_std, measurement_noise=noise)
    return estimate


def _study_mpc(mpc) -> ShapeMPC:
    """The study's MPC: the paper's (T = 2 s), built once, or the one given."""
    if mpc is None:
        return ShapeMPC(paper_path())
    return check_instance("mpc", mpc, ShapeMPC, "None or a ShapeMPC")


def estimation_runs(profiles: Sequence = tuple(PROFILES), noises: Sequence[float] = (0.0, 0.01),
                    estimates: Sequence[str] = ESTIMATES, *, seed: int = 0,
                    duration: float = PAPER_DURATION, after: float = 8.0,
                    process_std: float = DEFAULT_PROCESS_STD, mpc: ShapeMPC | None = None,
                    keep_results: bool = True, progress=None) -> list[EstimationRow]:
    """One closed loop for every (profile, noise, estimate), the paper's scenario otherwise.

    Parameters
    ----------
    profiles : sequence of str or current functions
        Keys of :data:`PROFILES` (or current functions, named by their ``describe()``).
    noises : sequence of float
        sigma [m] of the position measurement.
    estimates : sequence of str
    seed : int
        Seed of the stochastic estimate and of the measurement noise.
    duration : float
        [s].
    after : float
        [s] the current estimate's error is measured from then on (2 s after the step).
    process_std : float
        sigma_a [m/s^2] of the filter.
    mpc : ShapeMPC, optional
        Default the paper's (T = 2 s), built once.
    keep_results : bool
    progress : callable, optional
        ``progress(done, total)`` after every run.
    """
    check_progress(progress)
    chosen = [_check_profile(p) for p in check_sequence("profiles", profiles)]
    noises = check_sequence("noises", noises,
                            lambda name, s: check_real(name, s, nonnegative=True))
    estimates = check_sequence("estimates", estimates)
    process_std = check_real("process_std", process_std, nonnegative=True)
    for e in estimates:
        _estimator(e, 0.0, process_std)
    seed = check_int("seed", seed, minimum=0)
    duration = check_real("duration", duration, positive=True)
    after = check_real("after", after, nonnegative=True)
    check_flag("keep_results", keep_results)
    mpc = _study_mpc(mpc)
    rows, total = [], len(chosen) * len(noises) * len(estimates)
    for name, current in chosen:
        for sigma in noises:
            for e in estimates:
                r = simulate(mpc, paper_initial_state(mpc.n_links), duration, current,
                             estimate=_estimator(e, sigma, process_std), seed=seed,
                             measurement_noise=sigma)
                metrics = dict(r.metrics, estimate_rms=estimate_error(r, after))
                rows.append(EstimationRow(name, sigma, e, metrics,
                                          r if keep_results else None))
                if progress is not None:
                    progress(len(rows), total)
    return rows


def monte_carlo(profile="step", noise: float = 0.01, estimates: Sequence[str] = ESTIMATES, *,
                seeds: Sequence[int] = range(20), duration: float = PAPER_DURATION,
                after: float = 8.0, process_std: float = DEFAULT_PROCESS_STD,
                mpc: ShapeMPC | None = None, progress=None) -> dict:
    """The closed loop over several seeds (the measurement noise and the stochastic draws).

    Returns
    -------
    dict
        ``estimate -> {"avg_link_error": array (seeds,), "estimate_rms": array (seeds,),
        "results": [SimulationResult, ...]}``; ``"seeds"``: the seeds.
    """
    check_progress(progress)
    seeds = check_sequence("seeds", seeds, lambda name, s: check_int(name, s, minimum=0))
    _, current = _check_profile(profile)
    noise = check_real("noise", noise, nonnegative=True)
    estimates = check_sequence("estimates", estimates)
    process_std = check_real("process_std", process_std, nonnegative=True)
    for e in estimates:
        _estimator(e, 0.0, process_std)
    duration = check_real("duration", duration, positive=True)
    after = check_real("after", after, nonnegative=True)
    mpc = _study_mpc(mpc)
    out: dict = {"seeds": seeds}
    total, done = len(seeds) * len(estimates), 0
    for e in estimates:
        errors, rms, results = [], [], []
        for s in seeds:
            r = simulate(mpc, paper_initial_state(mpc.n_links), duration, current,
                         estimate=_estimator(e, noise, process_std), seed=s,
                         measurement_noise=noise)
            errors.append(r.metrics["avg_link_error"])
            rms.append(estimate_error(r, after))
            results.append(r)
            done += 1
            if progress is not None:
                progress(done, total)
        out[e] = {"avg_link_error": np.array(errors), "estimate_rms": np.array(rms),
                  "results": results}
    return out


def gap_closure(unknown, known, estimated):
    """The fraction of the gap between the unknown-current error and the known-current error
    that an estimate closes: ``(e_unknown - e_est) / (e_unknown - e_known)`` (1: as good as
    knowing the current; 0: as bad as ignoring it). Works on numbers or arrays."""
    unknown, known, estimated = (as_finite_array(name, v) for name, v in (
        ("unknown", unknown), ("known", known), ("estimated", estimated)))
    gap = unknown - known
    if np.any(gap <= 0):
        raise ValueError("the unknown-current error must exceed the known-current error")
    out = (unknown - estimated) / gap
    return float(out) if out.ndim == 0 else out


def nees_runs(results: Sequence[SimulationResult]) -> np.ndarray:
    """The NEES ``e^T P^-1 e`` of the state ``(p_x, p_y, V_cx, V_cy)`` at every solve of each
    run (a filter's: its covariances must be finite), shape (runs, K)."""
    out = []
    for r in check_sequence("results", results, check_result):
        if not np.all(np.isfinite(r.covariances)):
            raise ValueError("every result must come from an estimator with a covariance "
                             "(estimate='kalman')")
        x = np.c_[r.q[:-1, :2], r.true_currents]
        x_hat = np.c_[r.position_estimates, r.current_estimates]
        out.append(nees(x - x_hat, r.covariances))
    return np.array(out)


def filter_step_response(process_std: float = DEFAULT_PROCESS_STD, noise: float = 0.01, *,
                         measurement_std: float | None = None, t_step: float = 1.0,
                         duration: float = 6.0, dt: float = PAPER.dt, seed: int = 0,
                         current: Callable | None = None):
    """The filter alone on a step of the current: the plant (3) driven by a fixed input
    (no MPC: a closed loop, :class:`snaketutor.loop.ClosedLoop`, whose controller always
    applies it), measured with noise sigma (``noise``), the filter tuned with ``process_std`` and
    ``measurement_std`` (default ``noise``). With ``noise=0`` and ``measurement_std=0.01`` it
    is the filter's deterministic response, the mean over noise realisations (the filter is
    linear).

    Returns
    -------
    t : ndarray (K,)
    estimates : ndarray (K, 2)
        V_c_hat at each sample [m/s].
    truth : ndarray (K, 2)
    stds : ndarray (K, 2)
        The filter's standard deviations of V_cx, V_cy.
    """
    process_std = check_real("process_std", process_std, nonnegative=True)
    noise = check_real("noise", noise, nonnegative=True)
    seed = check_int("seed", seed, minimum=0)
    duration = check_real("duration", duration, positive=True)
    dt = check_real("dt", dt, positive=True)
    check_limit("max_integration_steps", "duration", round(duration / dt),
                what="duration / dt steps")
    current = StepCurrent(t_step, (0.25, -0.2)) if current is None else \
        check_current_profile("current", current)
    plant = KinematicPlant(2, dt, current, measurement_noise=noise, seed=seed)
    kf = KalmanCurrent(process_std=process_std, measurement_noise=noise,
                       measurement_std=measurement_std)
    loop = ClosedLoop(_FixedInput(np.array([0.3, 0.2, 0.0, 0.0])), plant, kf, np.zeros(4))
    record = TrajectoryRecorder(loop.state.copy(), current)
    samples = loop.run(round(duration / dt), observers=[record])
    t = np.array([smp.t for smp in samples])
    stds = np.sqrt(np.diagonal(record.covariances, axis1=1, axis2=2)[:, 2:])
    return t, record.current_estimates, record.true_currents, stds


class _FixedInput:
    """A controller that always applies the same input (the filter's step response needs no
    MPC): a Controller of :mod:`snaketutor.loop` whose plan is that input, held."""

    solve_time, iterations = 0.0, 0

    def __init__(self, u):
        self.u0 = u

    def reset(self) -> None:
        pass

    def solve(self, q, current):
        return self

    def input_at(self, k: int):
        return self.u0


def rise_time(t, estimates, truth, *, t_step: float, fraction: float = 0.9) -> float:
    """[s] from ``t_step`` until the estimate has covered ``fraction`` of the step (in the
    direction of the step, its larger component), inf if it never does."""
    t = as_finite_array("t", t)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"t must be increasing sample times [s], shape (K,) with K >= 2, got "
                         f"shape {t.shape}")
    est, truth = as_finite_array("estimates", estimates), as_finite_array("truth", truth)
    for name, arr in (("estimates", est), ("truth", truth)):
        if arr.shape != (t.size, 2):
            raise ValueError(f"{name} must have shape ({t.size}, 2) (one current per time of "
                             f"t), got {arr.shape}")
    t_step = check_real("t_step", t_step)
    fraction = check_real("fraction", fraction, positive=True)
    if fraction > 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction:g}")
    if not t[0] < t_step <= t[-1]:
        raise ValueError(f"t_step must lie within the samples ({t[0]:g}, {t[-1]:g}] s, got "
                         f"{t_step:g}")
    before, after = truth[np.searchsorted(t, t_step) - 1], truth[-1]
    i = int(np.argmax(np.abs(after - before)))
    progress_ = (est[:, i] - before[i]) / (after[i] - before[i])
    reached = np.flatnonzero((t >= t_step) & (progress_ >= fraction))
    return float(t[reached[0]] - t_step) if reached.size else float("inf")


def random_walk_profile(seed: int, process_std: float = DEFAULT_PROCESS_STD,
                        duration: float = PAPER_DURATION) -> RandomWalkCurrent:
    """A current drawn from the filter's own model (for the consistency check)."""
    return RandomWalkCurrent(process_std, 0.1, duration, seed=seed)
