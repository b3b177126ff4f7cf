"""The closed loop of Section 4 as a scenario, run and recorded: the MPC in feedback with the
kinematic plant (3).

At every sample ``t_k = k delta`` the MPC is solved from the measured configuration with a
current ESTIMATE, the plan's first input is applied, and the plant integrates the TRUE current
with RK4 over one interval. :func:`simulate` sets this scenario up (the controller, a plant of
:data:`snaketutor.plants.PLANTS`, an estimator of :mod:`snaketutor.estimators`, the start and
the obstacle field), runs it through :meth:`snaketutor.loop.ClosedLoop.run` with the
recorders of :mod:`snaketutor.recorders` as observers, and returns what they collected as a
:class:`snaketutor.results.SimulationResult`. The metrics of Table 1 are defined here, once
(:func:`closed_loop_metrics`; the clearance from obstacles is
:func:`snaketutor.obstacle_motion.obstacle_metrics`).
The controller is any :class:`PathController`, the paper's
:class:`snaketutor.mpc.ShapeMPC` or another.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
import time
import warnings
from typing import Protocol, runtime_checkable

import numpy as np

from ._validation import (
    as_finite_array,
    check_configuration,
    check_instance,
    check_int,
    check_limit,
    check_progress,
    check_real,
    check_times,
    whole_multiple,
)
from .currents import check_current_profile
from .estimators import ESTIMATORS, make_estimator
from .kalman import KalmanCurrent
from .kinematics import relative_angles
from .limits import using
from .loop import ClosedLoop, Controller, Estimator, Plant
from .mpc_settings import MPCSettings
from .obstacle_motion import obstacle_metrics
from .obstacles import check_obstacles, check_start_clear
from .paths import Path, check_path
from .plants import PLANTS, KinematicPlant, TrackingPlant
from .recorders import FailureWarner, StepRecorder, TrajectoryRecorder
from .results import SimulationResult
from .scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state
from .shape_metrics import link_errors as path_link_errors

__all__ = ["simulate", "PathController", "closed_loop_metrics", "dynamic_metrics", "ESTIMATES",
           "ACTIVE_TOLERANCE", "FAILURE_WARNING_FRACTION", "FailedSolvesWarning"]

ESTIMATES = tuple(ESTIMATORS)
"""How the MPC's current estimate V_c_hat is formed (Section 4): the names of
:data:`snaketutor.estimators.ESTIMATORS`."""

ACTIVE_TOLERANCE = math.radians(0.1)
"""[rad] a relative-angle constraint counts as active within 0.1 deg of phi_max (our reading)."""

FAILURE_WARNING_FRACTION = 0.25
"""A run in which more than this fraction of the solves failed ends with a
:class:`FailedSolvesWarning` (the command line then exits with code 1): its metrics describe
the fallback inputs more than the controller."""


class FailedSolvesWarning(RuntimeWarning):
    """More than :data:`FAILURE_WARNING_FRACTION` of a run's solves failed."""


@runtime_checkable
class PathController(Controller, Protocol):
    """What :func:`simulate` needs of a controller: the loop's
    :class:`~snaketutor.loop.Controller` (``reset``, ``solve``), and what the scenario and
    its metrics read (:class:`snaketutor.mpc.ShapeMPC` is one; a controller of another kind
    declares the same four members).

    Attributes
    ----------
    path : snaketutor.paths.Path
        The path to follow: the link errors e_p (8a) of Table 1 are measured against it.
    settings : snaketutor.mpc_settings.MPCSettings
        The robot (``n_links``, ``half_length``), the sampling interval ``dt`` and the limits
        the run is measured against (``joint_limit``, ``input_limits``); recorded as the
        result's ``info["settings"]``. A controller that is no MPC still states them in an
        ``MPCSettings`` (its horizon and weights unused).
    obstacles : tuple of snaketutor.obstacles.Disc
        The obstacle field the controller knows (empty: none): the field the run's clearance
        is measured in unless :func:`simulate` is given another.
    """

    path: Path
    settings: MPCSettings
    obstacles: tuple

    def describe(self) -> dict:
        """The rest of the controller's settings for the result's ``info``, JSON-serialisable
        (:meth:`snaketutor.mpc.ShapeMPC.describe`: its solver, obstacle margin and link
        weights); may be empty, and names none of the keys ``simulate`` records itself
        (``path``, ``settings``, ``duration``, ``current``, ``estimate``, ``seed``, ...)."""


_PATH_CONTROLLER = ("reset", "solve", "path", "settings", "obstacles", "describe")
_SCENARIO_INFO = {"path", "settings", "duration", "current", "estimate", "seed",
                  "measurement_noise", "current_profile", "estimator", "plant",
                  "plant_settings", "obstacles"}                  # what simulate records


def _check_controller(mpc) -> None:
    """``mpc`` when it is a :class:`PathController`; otherwise an error naming ``mpc`` and
    what it lacks."""
    accepts = ("a ShapeMPC, or a controller with the PathController protocol of "
               "snaketutor.simulation (" + ", ".join(_PATH_CONTROLLER) + ")")
    if inspect.isclass(mpc):
        raise TypeError(f"mpc must be {accepts}, got the class {mpc.__name__} itself: pass an "
                        f"instance")
    if not isinstance(mpc, PathController):
        missing = [m for m in _PATH_CONTROLLER
                   if inspect.getattr_static(mpc, m, None) is None]
        raise TypeError(f"mpc must be {accepts}, got {type(mpc).__name__}"
                        + (f" without {', '.join(missing)}" if missing else ""))
    check_instance("mpc.settings", mpc.settings, MPCSettings, "an MPCSettings (the robot, "
                   "delta and the limits the run is measured against)")
    check_path(mpc.path)
    check_obstacles("mpc.obstacles", mpc.obstacles)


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
    e = as_finite_array("link_errors", link_errors)
    if e.ndim != 2 or e.shape[0] < 1 or e.shape[1] < 2:
        raise ValueError(f"link_errors must have shape (K+1, N), N >= 2, got {e.shape}")
    k1, n = e.shape
    e = np.abs(e)
    phi = np.abs(_shaped("joint_angles", joint_angles, (k1, n - 1), "link_errors"))
    u = _shaped("u", u, (k1 - 1, n + 2), "link_errors")
    times = check_times("solve_times", solve_times, k1 - 1)
    joint_limit = check_real("joint_limit", joint_limit, positive=True)
    limits = _shaped("input_limits", input_limits, (n + 2,), "link_errors")
    if np.any(limits <= 0):
        raise ValueError(f"input_limits must be > 0, got {limits.tolist()}")
    active_tolerance = check_real("active_tolerance", active_tolerance, nonnegative=True)
    active = np.any(phi >= joint_limit - active_tolerance, axis=1)
    return {
        "avg_link_error": float(e.mean()),
        "rms_link_error": float(np.sqrt(np.mean(e ** 2))),
        "avg_solve_time": float(np.nanmean(times)) if np.any(np.isfinite(times)) else float("nan"),
        "median_solve_time": (float(np.nanmedian(times)) if np.any(np.isfinite(times))
                              else float("nan")),
        "active_constraints": int(active.sum()),
        "max_joint_violation": float(np.clip(phi - joint_limit, 0, None).max(initial=0.0)),
        "max_input_violation": float(np.clip(np.abs(u) - limits[None, :], 0,
                                             None).max(initial=0.0)),
    }


def _shaped(name: str, value, shape: tuple, source: str = "") -> np.ndarray:
    """``value`` as a finite float array of exactly ``shape`` (read from ``source``)."""
    arr = as_finite_array(name, value)
    if arr.shape != shape:
        origin = f" (from the shape of {source})" if source else ""
        raise ValueError(f"{name} must have shape {shape}{origin}, got {arr.shape}")
    return arr


def dynamic_metrics(forces, tracking_errors, max_tracking_errors, saturated, *,
                    limits) -> dict:
    """What a dynamic plant adds to :func:`closed_loop_metrics`.

    Returns
    -------
    dict with ``max_tracking_position`` [m] and ``max_tracking_angle`` [rad] (the largest
    ``|q - q_ref|`` at the controller's ticks and the intervals' ends, over p and over theta),
    ``rms_tracking_angle`` [rad] (of the intervals' ends), ``max_force`` [N] and ``max_torque``
    [N m] (the largest generalised forces used), ``rms_force`` [N], ``rms_torque`` [N m] and
    ``saturated_fraction`` (of the ticks' components at their limit) and, when ``limits``
    (the controller's, shape (N+2,)) is given, ``force_limit``, ``torque_limit``.
    """
    F = as_finite_array("forces", forces)
    if F.ndim != 3 or min(F.shape) < 1 or F.shape[2] < 4:
        raise ValueError(f"forces must have shape (K, n_c, N+2) with K, n_c >= 1, got "
                         f"{F.shape}")
    K, m = F.shape[0], F.shape[2]
    worst = _shaped("max_tracking_errors", max_tracking_errors, (K, m), "forces")
    e = _shaped("tracking_errors", tracking_errors, (K, m), "forces")
    saturated = _shaped("saturated", saturated, (K,), "forces")
    if np.any((saturated < 0) | (saturated > 1)):
        raise ValueError("saturated must hold fractions in [0, 1]")
    if limits is not None:
        limits = _shaped("limits", limits, (m,), "forces")
        if np.any(limits <= 0):
            raise ValueError(f"limits must be > 0, got {limits.tolist()}")
    return {
        "max_tracking_position": float(worst[:, :2].max()),
        "max_tracking_angle": float(worst[:, 2:].max()),
        "rms_tracking_angle": float(np.sqrt(np.mean(e[:, 2:] ** 2))),
        "max_force": float(np.abs(F[..., :2]).max()),
        "max_torque": float(np.abs(F[..., 2:]).max()),
        "rms_force": float(np.sqrt(np.mean(F[..., :2] ** 2))),
        "rms_torque": float(np.sqrt(np.mean(F[..., 2:] ** 2))),
        "saturated_fraction": float(np.mean(saturated)),
        **({} if limits is None else {"force_limit": float(limits[0]),
                                      "torque_limit": float(limits[2])}),
    }


def _plant_of(plant, settings, true_current, *, measurement_noise: float, seed: int):
    """The plant of :func:`simulate` and its name: one of :data:`snaketutor.plants.PLANTS`
    built for the controller's robot and sampling interval, or a Plant object (checked against
    them and the true current)."""
    if isinstance(plant, str):
        plant_obj = PLANTS.build(plant, n_links=settings.n_links,
                                 half_length=settings.half_length, dt=settings.dt,
                                 current=true_current, measurement_noise=measurement_noise,
                                 seed=seed)
        return plant_obj, plant
    accepts = f"one of {tuple(PLANTS)} or a Plant object (dt, nu, reset, state, measure, step)"
    if not inspect.isclass(plant) and not isinstance(plant, Plant):
        raise ValueError(f"plant must be {accepts}, got {type(plant).__name__}")
    check_instance("plant", plant, Plant, accepts)
    if measurement_noise > 0:
        raise ValueError("measurement_noise applies to the plants made by name; a Plant "
                         "object measures as it does itself: give measurement_noise = 0")
    dt = plant.dt
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or \
            abs(dt - settings.dt) > 1e-12:
        raise ValueError(f"plant.dt must equal the controller's delta = {settings.dt:g} s, "
                         f"got {dt!r}")
    n = settings.n_links
    if plant.nu != n + 2:
        raise ValueError(f"plant.nu must be the controller's input size N + 2 = {n + 2}, got "
                         f"{plant.nu!r}")
    own = getattr(plant, "current", None)
    constant = not callable(true_current)
    if own is not None and not (own is true_current or (
            constant and not callable(own)
            and np.allclose(np.asarray(own, dtype=float), true_current))):
        shown = own if callable(own) else list(np.asarray(own, dtype=float))
        raise ValueError(f"plant's current {shown} differs from current = "
                         f"{true_current if callable(true_current) else true_current.tolist()}"
                         ": give both the same TRUE current")
    return plant, type(plant).__name__


def simulate(mpc: PathController, q0=None, duration: float = PAPER_DURATION,
             current=PAPER_CURRENT,
             estimate="known", seed: int = 0, progress=None, obstacles=None, *,
             measurement_noise: float = 0.0, plant="kinematic",
             limits=None) -> SimulationResult:
    """Run the MPC in closed loop with the kinematic plant, as in Section 4 (or with the
    robot's dynamics under a low-level controller, ``plant="dynamic"``).

    Parameters
    ----------
    mpc : ShapeMPC or PathController
        The controller (built once; re-solved every sample, warm-started): the paper's
        :class:`snaketutor.mpc.ShapeMPC`, or any controller with the :class:`PathController`
        protocol (the loop's ``reset`` and ``solve``, and the ``path``, ``settings``,
        ``obstacles`` and ``describe()`` the scenario reads). Its ``solve`` may raise a
        :class:`snaketutor.loop.ControllerError`, recorded as a failed solve.
    q0 : array_like, shape (N+2,), optional
        Initial configuration; default the paper's, p = (-1, -1) m and all angles zero.
    duration : float
        [s], a whole multiple of the MPC's delta (default 15 s: our reading of the paper,
        whose snapshots run to t = 13 s).
    current : (float, float) or callable
        The TRUE current V_c [m/s] that the plant integrates: a constant pair, or a function
        of time ``current(t) -> (V_cx, V_cy)`` (e.g. :class:`snaketutor.currents.StepCurrent`).
    estimate : {"known", "stochastic", "unknown", "kalman"} or Estimator
        The MPC's estimate: V_c itself; a fresh draw from N(V_c, 0.04^2 I_2) at every sample
        from a generator seeded by ``seed``; zero; or a Kalman filter on the measured
        positions and the applied inputs (:class:`snaketutor.kalman.KalmanCurrent`, assuming
        the sensor's ``measurement_noise``) -- :mod:`snaketutor.estimators`. Or any object
        with the :class:`snaketutor.loop.Estimator` methods (e.g. a ``KalmanCurrent`` tuned
        by hand).
    seed : int
        Seed of the stochastic estimate and of the measurement noise, two independent streams
        (the same seed gives identical results).
    progress : callable, optional
        Called as ``progress(k, K)`` after every sample (e.g. to drive a progress bar).
    obstacles : sequence of snaketutor.obstacles.Disc, optional
        The obstacle field the run's clearance is measured against (beyond the paper); default
        the MPC's own ``mpc.obstacles``. Give it to measure a controller that does not know
        the obstacles (the head-only or the unconstrained shape MPC) in the same field. With
        obstacles, ``metrics`` has (:func:`snaketutor.obstacle_motion.obstacle_metrics`)
        ``min_clearance`` [m], the smallest clearance along the whole motion, between the
        samples too;
        ``min_sample_clearance`` [m], the smallest at the samples;
        ``collision_samples``, the samples with clearance < 0; and ``collision_intervals``,
        the intervals during which some link overlaps a disc. ``q0`` must be clear of every
        obstacle.
    measurement_noise : float
        sigma [m] >= 0, default 0: the controller measures the centre of mass with Gaussian
        noise of this standard deviation in each coordinate, the joint angles exactly
        (:class:`snaketutor.plants.KinematicPlant`). The "known", "stochastic" and "unknown"
        estimates hand the MPC the raw measurement.
    plant : {"kinematic", "dynamic"} or Plant
        The system the MPC acts on, a name of :data:`snaketutor.plants.PLANTS` built for the
        controller's robot and delta: the kinematic model (3), as in the paper; the
        underwater snake robot's dynamics (:class:`snaketutor.dynamics.SnakeDynamics`, the
        MPC's N and l, the literature's parameters) under the computed-torque controller that
        tracks the plan (:class:`snaketutor.plants.DynamicPlant` with its defaults); or any
        object with the :class:`snaketutor.loop.Plant` protocol, the MPC's delta and
        ``nu = N + 2`` (a :class:`~snaketutor.plants.DynamicPlant` with other gains, limits or
        parameters). A plant with a ``current`` must have ``current`` as its true current. A
        :class:`~snaketutor.plants.TrackingPlant` has its forces, tracking errors and settings
        recorded. The Kalman filter (``estimate="kalman"`` or a
        :class:`~snaketutor.kalman.KalmanCurrent`) needs the kinematic plant: its model is (3),
        and with any other plant it is refused (see Raises).
    limits : snaketutor.limits.Limits, optional
        The bounds on the work of this call (default the active ones,
        :func:`snaketutor.limits.active_limits`): ``duration / delta`` samples at most
        ``max_samples``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    TypeError, ValueError
        For an argument that is not accepted (checked before the first sample; the message
        names it), for more samples than the limit ``max_samples``, and for the Kalman filter
        with a plant that is not a :class:`~snaketutor.plants.KinematicPlant`: the filter's
        model (3) takes the commanded velocity ``u_p`` as the centre of mass's rate, while the
        dynamic plant's low-level controller realises the plan's reference, so the current is
        not observable as the filter models it (measured on the paper's setting: 148 of 150
        solves failed, the joints reached 134-156 deg).

    Warns
    -----
    FailedSolvesWarning
        When more than :data:`FAILURE_WARNING_FRACTION` of the solves failed.

    Notes
    -----
    A failed solve does not end the run: the next input of the last successful plan is applied
    (the plan shifted by the number of samples since it was made; its last input when it runs
    out), the failure is recorded in ``result.failures`` and a warning is issued. Before the
    first successful plan there is no plan to fall back on: the input is zero (the robot drifts
    with the current).
    """
    with using(limits):
        return _simulate(mpc, q0, duration, current, estimate, seed, progress, obstacles,
                         measurement_noise, plant)


def _simulate(mpc, q0, duration, current, estimate, seed, progress, obstacles,
              measurement_noise, plant) -> SimulationResult:
    _check_controller(mpc)
    own = mpc.describe()                   # the controller's settings, checked before the run
    if not isinstance(own, dict) or set(own) & _SCENARIO_INFO:
        raise TypeError(f"mpc.describe() must return a dict of the controller's own settings, "
                        f"none of them named as the scenario's {sorted(_SCENARIO_INFO)}, got "
                        f"{str(own)[:120]}")
    s = mpc.settings
    n = s.n_links
    q = paper_initial_state(n) if q0 is None else check_configuration("q0", q0, n)
    duration = check_real("duration", duration, positive=True)
    K = check_limit("max_samples", "duration", whole_multiple("duration", duration, s.dt),
                    what="duration / dt samples")
    true_current = check_current_profile("current", current)
    seed = check_int("seed", seed, minimum=0)
    noise = check_real("measurement_noise", measurement_noise, nonnegative=True)
    check_progress(progress)
    field_ = mpc.obstacles if obstacles is None else check_obstacles("obstacles", obstacles)
    check_start_clear("q0", q, field_, s.half_length)
    if isinstance(estimate, str):
        estimator = make_estimator(estimate, true_current, seed, measurement_noise=noise)
        estimate_name = estimate
    else:
        accepts = f"one of {ESTIMATES} or an Estimator object (reset, estimate, applied)"
        if not inspect.isclass(estimate) and not isinstance(estimate, Estimator):
            raise ValueError(f"estimate must be {accepts}, got {estimate!r}"[:300])
        estimator = check_instance("estimate", estimate, Estimator, accepts)
        estimate_name = str(getattr(estimate, "name", type(estimate).__name__))
    kinematic = PLANTS.check(plant).kinematic if isinstance(plant, str) else \
        isinstance(plant, KinematicPlant)
    if isinstance(estimator, KalmanCurrent) and not kinematic:
        shown = plant if isinstance(plant, str) else type(plant).__name__
        raise ValueError(
            f"estimate={estimate_name!r} (the Kalman filter) works with the kinematic plant "
            f"only, not with plant={shown!r}: the filter's model (3) takes the commanded "
            "velocity u_p as the rate of the centre of mass, while the dynamic plant's "
            "low-level controller realises the plan's reference, so the current is not "
            "observable as the filter models it (on the paper's setting 148 of 150 solves "
            "failed). Use plant='kinematic', or estimate='known', 'stochastic' or 'unknown'.")
    plant, plant_name = _plant_of(plant, s, true_current, measurement_noise=noise, seed=seed)
    loop = ClosedLoop(mpc, plant, estimator, q)
    record = TrajectoryRecorder(q, true_current)
    observers = [FailureWarner(stacklevel=5), record]     # 5: the caller of simulate
    steps = StepRecorder(plant) if isinstance(plant, TrackingPlant) else None
    if steps is not None:
        observers.append(steps)
    wall = time.perf_counter()
    loop.run(K, observers=observers, progress=progress)
    wall = time.perf_counter() - wall

    qs, us, solve_times, failures = record.q, record.u, record.solve_times, record.failures
    link_errors = np.asarray(path_link_errors(mpc.path, qs, s.half_length, n), dtype=float)
    joint_angles = relative_angles(qs[:, 2:])
    metrics = closed_loop_metrics(link_errors, joint_angles, us, solve_times,
                                  joint_limit=s.joint_limit, input_limits=s.input_limits)
    metrics["wall_time"] = wall
    metrics["failures"] = len(failures)
    if len(failures) > FAILURE_WARNING_FRACTION * K:
        warnings.warn(f"{len(failures)} of the {K} solves failed (more than "
                      f"{FAILURE_WARNING_FRACTION:.0%}): the run's metrics describe the "
                      f"fallback inputs more than the controller; the first failure, at "
                      f"t = {failures[0][0] * s.dt:.2f} s: "
                      f"{failures[0][1].splitlines()[0]}", FailedSolvesWarning, stacklevel=3)
    if field_:                                       # beyond the paper: Fig. 1's clearance
        ticks = steps.ticks if steps is not None else None
        metrics.update(obstacle_metrics(qs, field_, s.half_length, ticks=ticks))
    info = {
        "path": str(mpc.path.expr), "settings": dataclasses.asdict(s), "duration": duration,
        "current": (repr(true_current) if callable(true_current)
                    else true_current.tolist()),
        "estimate": estimate_name, "seed": seed,
    }
    info.update(own)
    if noise > 0:
        info["measurement_noise"] = noise
    if callable(true_current) and hasattr(true_current, "describe"):
        info["current_profile"] = str(true_current.describe())
    if not isinstance(estimate, str):
        info["estimator"] = repr(estimate)[:200]
    forces = tracking = None
    if plant_name != "kinematic":
        info["plant"] = plant_name
    if steps is not None:
        info["plant_settings"] = plant.describe()
        forces, tracking = steps.forces, steps.tracking_errors
        metrics.update(dynamic_metrics(forces, tracking, steps.max_tracking_errors,
                                       steps.saturated, limits=steps.limits))
    if field_:
        info["obstacles"] = [o.to_dict() for o in field_]
        info.setdefault("obstacle_margin", None)      # a controller that knows no obstacles
    info = json.loads(json.dumps(info))   # plain JSON types, so a loaded result compares equal
    return SimulationResult(t=s.dt * np.arange(K + 1), q=qs, u=us, link_errors=link_errors,
                            joint_angles=joint_angles, estimates=record.current_estimates,
                            solve_times=solve_times, iterations=record.iterations,
                            failures=failures, metrics=metrics, info=info,
                            measurements=record.measurements,
                            position_estimates=record.position_estimates,
                            true_currents=record.true_currents,
                            covariances=record.covariances, forces=forces,
                            tracking_errors=tracking)
