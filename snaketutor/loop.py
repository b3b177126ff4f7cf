"""The closed loop of Section 4, written once: a controller, a plant and an estimator.

At every sample ``t_k = k delta`` one :meth:`ClosedLoop.step`

1. reads the plant's sensors (:meth:`Plant.measure`);
2. hands the measurement to the estimator, which returns the state and the current the
   controller is to use (:meth:`Estimator.estimate`): the paper's "known", "stochastic" and
   "unknown" current estimates are estimators, so is a filter;
3. asks the controller for a plan from them (:meth:`Controller.solve`, the MPC (11)); when the
   solve fails, the last successful plan's next input is applied instead
   (:func:`input_after_failure`) and the failure is recorded;
4. lets the plant integrate its TRUE dynamics over one interval with that input held
   (:meth:`Plant.step`; the kinematic plant (3) with RK4 in :mod:`snaketutor.plants`);
5. tells the estimator which input was applied (:meth:`Estimator.applied`).

It returns what happened as a :class:`Sample`. :meth:`ClosedLoop.run` steps it several times
and hands every sample to observers (recording, timing, progress): the simulation of
:func:`snaketutor.simulation.simulate`, the profiling of :mod:`snaketutor.profiling` and the
lock-step comparisons of :mod:`snaketutor.studies.realtime` all drive this one loop.

The three seams are small protocols (do-mpc's ``controller.make_step`` /
``simulator.make_step`` / ``estimator.make_step`` are their shape): a new plant, estimator or
controller is one new class with these methods, never a copy of the loop.

References
----------
Section 4 of the paper (the closed loop, the current estimates); Fig. 3 (the scheme).
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ._validation import (
    check_callable,
    check_int,
    check_limit,
    check_progress,
)

__all__ = ["ControllerError", "Plan", "ReferencePlan", "Controller", "CovarianceController",
           "Plant", "Estimator", "Sample", "ClosedLoop", "input_after_failure", "run_lockstep"]


class ControllerError(RuntimeError):
    """A controller's solve failed; the message says why in words.

    The loop's failure type: :class:`ClosedLoop` records a ``ControllerError`` raised by
    :meth:`Controller.solve` and applies the last plan's next input instead
    (:func:`input_after_failure`); anything else propagates.
    :class:`snaketutor.mpc.MPCSolveError` is one.
    """


@runtime_checkable
class Plan(Protocol):
    """What a controller's solve returns (:class:`snaketutor.mpc_plans.MPCPlan` is one).

    ``u0`` is the input applied now; ``input_at(k)`` the input the plan foresees ``k >= 0``
    samples after it was made (``input_at(0)`` is ``u0``; beyond the plan's end its last
    one): what the loop applies while later solves fail. ``solve_time`` [s] is the solver's
    own time and ``iterations`` its iterations (each recorded per sample).
    """

    @property
    def u0(self) -> np.ndarray: ...

    def input_at(self, k: int) -> np.ndarray: ...

    @property
    def solve_time(self) -> float: ...

    @property
    def iterations(self) -> int: ...


@runtime_checkable
class ReferencePlan(Plan, Protocol):
    """A plan that also predicts the state: what a plant whose low-level controller tracks
    the plan needs (:class:`snaketutor.plants.DynamicPlant`; an
    :class:`~snaketutor.mpc_plans.MPCPlan` is one).

    ``state_at(j)`` is the predicted state ``j`` samples after the plan was made
    (``state_at(0)`` the state it started from), for ``j`` from 0 to at least 1; ``current``
    the current estimate [m/s], ``(V_cx, V_cy)``, the prediction assumed.
    """

    @property
    def current(self) -> np.ndarray: ...

    def state_at(self, j: int) -> np.ndarray: ...


@runtime_checkable
class Controller(Protocol):
    """What the loop needs of a controller (:class:`snaketutor.mpc.ShapeMPC` is one).

    ``solve(q, current)`` returns a :class:`Plan` (its ``u0`` applied), or raises a
    :class:`ControllerError` (explained in words, e.g. :class:`~snaketutor.mpc.MPCSolveError`)
    when it fails; ``reset()`` forgets the previous plan before a new run. A controller that
    is also a :class:`CovarianceController` is handed the estimator's covariance, when the
    estimator has one.
    """

    def reset(self) -> None: ...

    def solve(self, q, current): ...


@runtime_checkable
class CovarianceController(Controller, Protocol):
    """A controller whose solve uses the uncertainty of the estimate it is given: it declares
    ``uses_covariance = True`` and its ``solve(q, current, covariance=P)`` takes the
    estimator's covariance ``P`` (:class:`snaketutor.mpc.ShapeMPC`, which tightens its
    obstacle margin by it, :meth:`~snaketutor.mpc.ShapeMPC.obstacle_tightening`).
    """

    uses_covariance: bool

    def solve(self, q, current, *, covariance=None): ...


@runtime_checkable
class Plant(Protocol):
    """What the loop needs of a plant: the system the controller acts on.

    ``dt`` [s] is its sampling interval; ``nu`` the size of its input (the loop sizes the
    input it applies without a plan by it); ``reset(q0)`` starts it at ``q0``; ``state`` is
    its state now; ``measure()`` what its sensors report of it; ``step(u, plan)`` integrates
    its true dynamics over one interval with the input ``u`` held (``plan``, the controller's
    whole :class:`Plan` or None after a failure, for a plant whose low-level controller
    tracks it) and returns the new state.
    """

    dt: float
    nu: int

    def reset(self, q0) -> None: ...

    @property
    def state(self) -> np.ndarray: ...

    def measure(self) -> np.ndarray: ...

    def step(self, u, plan=None) -> np.ndarray: ...


@runtime_checkable
class Estimator(Protocol):
    """What the loop needs of an estimator.

    ``reset(q0)`` before a run; ``estimate(t, measurement)`` returns ``(q_hat, current_hat)``,
    the configuration and the current [m/s] the controller uses at time ``t``;
    ``applied(u)`` is told the input applied over the interval that follows.
    """

    def reset(self, q0) -> None: ...

    def estimate(self, t: float, measurement) -> tuple[np.ndarray, np.ndarray]: ...

    def applied(self, u) -> None: ...


@dataclass
class Sample:
    """One step of the closed loop.

    Attributes
    ----------
    k : int
        The sample index; ``t = k delta``.
    t : float
        [s].
    q : ndarray
        The plant's true state at ``t`` (the configuration, shape (N+2,), for the package's
        plants).
    measurement : ndarray
        What the sensors reported.
    q_estimate : ndarray
        The state the controller started from.
    current_estimate : ndarray, shape (2,)
        The current [m/s] the controller predicted with.
    plan : Plan or None
        The controller's plan; None when the solve failed.
    failure : Exception or None
        The controller's error when the solve failed (its message says why in words).
    u : ndarray, shape (nu,)
        The input applied over ``[t, t + delta)`` (``plant.nu``).
    q_next : ndarray
        The plant's state at ``t + delta``.
    call_time : float
        [s] wall time of the controller's ``solve`` call (its own overhead included).
    wall_time : float
        [s] wall time of the whole step (estimate, solve, plant).
    covariance : ndarray or None
        The estimator's covariance right after its estimate, when it has one (an estimator
        with a ``covariance`` attribute, e.g. a filter); None otherwise.
    """

    k: int
    t: float
    q: np.ndarray
    measurement: np.ndarray
    q_estimate: np.ndarray
    current_estimate: np.ndarray
    plan: object
    failure: Exception | None
    u: np.ndarray
    q_next: np.ndarray
    call_time: float
    wall_time: float
    covariance: np.ndarray | None = None

    @property
    def solve_time(self) -> float:
        """[s] the solver's own time, ``plan.solve_time``; nan when the solve failed."""
        return float("nan") if self.plan is None else float(self.plan.solve_time)

    @property
    def iterations(self) -> int:
        """The solver's iterations; -1 when the solve failed."""
        return -1 if self.plan is None else int(self.plan.iterations)


_CONTROLLER = ("reset", "solve")
_PLANT = ("dt", "nu", "reset", "state", "measure", "step")
_ESTIMATOR = ("reset", "estimate", "applied")


def _lookup(obj, name):
    """``obj``'s attribute ``name`` without running it (a property is not evaluated)."""
    try:
        return inspect.getattr_static(obj, name)
    except AttributeError:
        return None


def _check_observers(observers, n_args: int, form: str) -> tuple:
    """``observers`` as a tuple of callables that take ``n_args`` positional arguments."""
    if isinstance(observers, (str, bytes)) or not isinstance(observers, Iterable) or \
            callable(observers):
        raise TypeError(f"observers must be a list of callables {form}, got "
                        f"{type(observers).__name__}")
    observers = tuple(observers)
    for i, observe in enumerate(observers):
        check_callable(f"observers[{i}]", observe, n_args, form)
    return observers


def input_after_failure(last_plan, since: int, nu: int) -> np.ndarray:
    """The input applied when a solve fails: the last successful plan's input ``since``
    samples after it was made (``last_plan.input_at(since)``: its last input once it runs
    out), zero without any plan; ``nu`` is the input's size (the plant's ``nu``)."""
    since = check_int("since", since, minimum=0)
    nu = check_int("nu", nu, minimum=1)
    if last_plan is None:
        return np.zeros(nu)
    if inspect.isclass(last_plan) or not isinstance(last_plan, Plan):
        raise TypeError(f"last_plan must be None or a Plan (u0, input_at, solve_time, "
                        f"iterations; e.g. an MPCPlan), got {type(last_plan).__name__}")
    u = last_plan.input_at(since)
    if not isinstance(u, np.ndarray) or u.shape != (nu,):
        raise ValueError(f"nu must be the size of last_plan's inputs: nu = {nu}, but "
                         f"last_plan.input_at({since}) is a {type(u).__name__} of shape "
                         f"{np.shape(u)}")
    return u


class ClosedLoop:
    """A controller in feedback with a plant through an estimator, stepped sample by sample.

    Parameters
    ----------
    controller : Controller
        E.g. :class:`snaketutor.mpc.ShapeMPC`.
    plant : Plant
        E.g. :class:`snaketutor.plants.KinematicPlant`.
    estimator : Estimator
        E.g. :class:`snaketutor.estimators.KnownCurrent`.
    q0 : array_like, shape (N+2,)
        The start; the loop is reset to it (and may be :meth:`reset` again).
    failures : tuple of exception types
        The controller errors that are recorded and survived (the previous plan's next input
        applied); anything else propagates. Default :class:`ControllerError`.

    You may read ``k`` (samples done), ``t``, ``state`` (the plant's), ``last_plan`` and
    ``controller``, ``plant``, ``estimator``, and ``hands_covariance``: whether the
    controller is a :class:`CovarianceController` that uses the estimator's covariance.
    """

    def __init__(self, controller, plant, estimator, q0, *, failures=(ControllerError,)):
        for name, obj, members in (("controller", controller, _CONTROLLER),
                                   ("plant", plant, _PLANT), ("estimator", estimator, _ESTIMATOR)):
            if inspect.isclass(obj):
                raise TypeError(f"{name} must be an object with the {name.capitalize()} "
                                f"protocol of snaketutor.loop, got the class {obj.__name__} "
                                f"itself: pass an instance, e.g. {obj.__name__}(...)")
            missing = [m for m in members if _lookup(obj, m) is None]
            if missing:
                raise TypeError(f"{name} must implement the {name.capitalize()} protocol of "
                                f"snaketutor.loop ({', '.join(members)}), got "
                                f"{type(obj).__name__} without {', '.join(missing)}")
        self.controller, self.plant, self.estimator = controller, plant, estimator
        self.hands_covariance = (isinstance(controller, CovarianceController)
                                 and controller.uses_covariance is True)
        self._failures = tuple(failures)
        self.reset(q0)

    @property
    def state(self) -> np.ndarray:
        """The plant's state now."""
        return self.plant.state

    @property
    def t(self) -> float:
        """[s] the time of the next sample."""
        return self.k * self.plant.dt

    def reset(self, q0) -> None:
        """Start again at ``q0``: the controller forgets its plan, plant and estimator start."""
        self.controller.reset()
        self.plant.reset(q0)
        self.estimator.reset(self.plant.state)
        self.k = 0
        self.last_plan = None
        self._since = 0

    def step(self) -> Sample:
        """One sample of the loop (see the module's description); returns what happened."""
        start = time.perf_counter()
        k, t = self.k, self.k * self.plant.dt
        q = self.plant.state.copy()
        y = self.plant.measure()
        q_hat, v_hat = self.estimator.estimate(t, y)
        covariance = getattr(self.estimator, "covariance", None)
        extra = ({"covariance": covariance}
                 if self.hands_covariance and covariance is not None else {})
        call = time.perf_counter()
        try:
            plan = self.controller.solve(q_hat, current=v_hat, **extra)
        except self._failures as exc:
            call = time.perf_counter() - call
            plan, failure = None, exc
            self._since += 1
            u = input_after_failure(self.last_plan, self._since, self.plant.nu)
        else:
            call = time.perf_counter() - call
            if inspect.isclass(plan) or not isinstance(plan, Plan):
                raise TypeError(f"controller.solve must return a Plan (u0, input_at, "
                                f"solve_time, iterations) of snaketutor.loop, got "
                                f"{type(plan).__name__}")
            failure = None
            self.last_plan, self._since = plan, 0
            u = plan.u0
        q_next = self.plant.step(u, plan)
        self.estimator.applied(u)
        self.k += 1
        return Sample(k, t, q, y, q_hat, v_hat, plan, failure, u, q_next, call,
                      time.perf_counter() - start,
                      None if covariance is None else np.array(covariance, dtype=float))

    def run(self, steps: int, *, observers: Sequence[Callable[[Sample], None]] = (),
            progress=None) -> list[Sample]:
        """Step the loop ``steps`` times; each sample goes to every observer, then
        ``progress(done, steps)`` is called. Returns the samples. ``steps`` is at most the
        limit ``max_samples`` (:class:`snaketutor.limits.Limits`)."""
        steps = check_limit("max_samples", "steps", check_int("steps", steps, minimum=1))
        observers = _check_observers(observers, 1, "observe(sample)")
        check_progress(progress)
        samples = []
        for i in range(steps):
            sample = self.step()
            samples.append(sample)
            for observe in observers:
                observe(sample)
            if progress is not None:
                progress(i + 1, steps)
        return samples


def run_lockstep(loops: Iterable[ClosedLoop], steps: int, *, observers=(),
                 progress=None) -> list[list[Sample]]:
    """Several closed loops advancing together: at every sample each steps once, in turn, so
    that a slow period of the machine hits all of them alike (how solvers are compared).

    ``observers`` are called as ``observe(i, sample)`` with the loop's index; ``progress`` as
    ``progress(done, steps)`` after every round. Returns each loop's samples.
    """
    if isinstance(loops, (str, bytes)) or not isinstance(loops, Iterable):
        raise TypeError(f"loops must be a non-empty list of ClosedLoop objects, got "
                        f"{type(loops).__name__}")
    loops = list(loops)
    if not loops or not all(isinstance(loop, ClosedLoop) for loop in loops):
        raise TypeError("loops must be a non-empty list of ClosedLoop objects")
    steps = check_limit("max_samples", "steps", check_int("steps", steps, minimum=1))
    observers = _check_observers(observers, 2, "observe(i, sample)")
    check_progress(progress)
    out = [[] for _ in loops]
    for k in range(steps):
        for i, loop in enumerate(loops):
            sample = loop.step()
            out[i].append(sample)
            for observe in observers:
                observe(i, sample)
        if progress is not None:
            progress(k + 1, steps)
    return out
