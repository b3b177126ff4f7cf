"""Plants of the closed loop (:mod:`snaketutor.loop`): the systems the controller acts on.

- :class:`KinematicPlant`: the paper's simulation (Section 4), the kinematic model (3) with
  the TRUE current, integrated with RK4 over each sampling interval, the input held. The
  current may also be a function of time (:mod:`snaketutor.currents`), and the sensors may
  measure the centre of mass with Gaussian noise (the joint angles exactly, as from encoders).
- :class:`DynamicPlant`: the robot's dynamics (:mod:`snaketutor.dynamics`) under a low-level
  computed-torque controller that tracks the MPC's plan (the paper's future work).

:data:`PLANTS` is their registry (as :data:`snaketutor.estimators.ESTIMATORS` and
:data:`snaketutor.solvers.BACKENDS` are the estimators' and the solvers'): the names
:func:`snaketutor.simulation.simulate` takes, each built from the scenario (the robot, the
sampling interval, the true current, the sensor's noise and the seed) by one factory. A new
plant is one class and one :meth:`PlantRegistry.register` line.

References
----------
(3), Section 4, Assumption 2 and the conclusions of the paper.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import casadi as ca
import numpy as np

from ._validation import (
    as_finite_array,
    check_configuration,
    check_current,
    check_flag,
    check_instance,
    check_int,
    check_length,
    check_limit,
    check_links,
    check_real,
    check_text,
)
from .currents import check_current_profile, evaluate_current
from .dynamics import ComputedTorque, SnakeDynamics
from .loop import Plan, Plant, ReferencePlan
from .model import kinematic_model, rk4_step

__all__ = ["KinematicPlant", "DynamicPlant", "DynamicStep", "TrackingPlant", "PlantSpec",
           "PlantRegistry", "PLANTS", "NOISE_STREAM", "GAUSS_NODES", "MAX_SUBSTEPS"]

NOISE_STREAM = 0x6E6F6973
"""The second word of the measurement noise's seed, ``default_rng((seed, NOISE_STREAM))``: a
stream independent of the stochastic estimate's ``default_rng(seed)``."""

GAUSS_NODES = (0.5 - math.sqrt(3) / 6, 0.5 + math.sqrt(3) / 6)
"""The two Gauss-Legendre nodes on [0, 1] at which a time-varying current is evaluated."""

MAX_SUBSTEPS = 100
"""The most RK4 steps per controller tick of :class:`DynamicPlant`: each is unrolled into the
tick's CasADi function, whose build time grows with them (the default is 2)."""


class KinematicPlant:
    """The kinematic model (3), ``qdot = u + V_c,gen``, integrated by RK4 over each interval.

    Parameters
    ----------
    n_links : int
        N.
    dt : float
        delta [s], the sampling interval.
    current : (float, float) or callable
        The TRUE current V_c [m/s] (what the controller may only estimate): a constant pair,
        or a function of time ``current(t) -> (V_cx, V_cy)`` (:mod:`snaketutor.currents`).
    measurement_noise : float
        sigma [m] >= 0, default 0: :meth:`measure` adds independent ``N(0, sigma^2)`` noise
        to each coordinate of the centre of mass ``p``; the link angles are measured exactly.
    seed : int
        Seed of the measurement noise, ``numpy.random.default_rng((seed, NOISE_STREAM))``,
        restarted at every :meth:`reset` (independent of the stochastic estimate's draws).

    You may read ``n_links``, ``nu`` (N+2, the size of the input u), ``dt``, ``current``,
    ``measurement_noise``, ``t`` (the time of the state) and ``state``.

    Notes
    -----
    With a constant current the step is :func:`snaketutor.model.rk4_step` of (3), exactly as
    in the paper's simulation. With a time-varying current the right-hand side of (3) still
    does not depend on ``q``, so the step is ``q + delta u + int V_c,gen(t) dt`` over the
    interval; the integral is taken by two-point Gauss-Legendre quadrature (exact for cubics
    in t, and it never samples the interval's end points, so a step of the current at a
    sample time falls cleanly between two intervals).
    """

    def __init__(self, n_links: int, dt: float, current, measurement_noise: float = 0.0,
                 seed: int = 0):
        self.n_links = check_links("n_links", n_links)
        self.nu = self.n_links + 2
        self.dt = check_real("dt", dt, positive=True)
        self.current = check_current_profile("current", current)
        self.measurement_noise = check_real("measurement_noise", measurement_noise,
                                            nonnegative=True)
        self.seed = check_int("seed", seed, minimum=0)
        self._q = np.zeros(self.n_links + 2)
        self._k = 0
        self._rng = np.random.default_rng((self.seed, NOISE_STREAM))

    @property
    def t(self) -> float:
        """[s] the time of the current state, ``k delta``."""
        return self._k * self.dt

    def reset(self, q0) -> None:
        """Start at ``q0``, shape (N+2,), at t = 0, with the noise generator restarted."""
        self._q = check_configuration("q0", q0, self.n_links).copy()
        self._k = 0
        self._rng = np.random.default_rng((self.seed, NOISE_STREAM))

    @property
    def state(self) -> np.ndarray:
        """The configuration now, shape (N+2,)."""
        return self._q

    def true_current(self, t: float | None = None) -> np.ndarray:
        """The true current [m/s] at ``t`` (default now)."""
        if t is not None:
            t = check_real("t", t)
        if callable(self.current):
            return evaluate_current(self.current, self.t if t is None else t)
        return self.current.copy()

    def measure(self) -> np.ndarray:
        """The configuration as the controller measures it: exactly without noise; with
        ``measurement_noise`` sigma > 0, ``p + N(0, sigma^2 I_2)`` and the angles exactly."""
        y = self._q.copy()
        if self.measurement_noise > 0:
            y[:2] += self._rng.normal(0.0, self.measurement_noise, 2)
        return y

    def step(self, u, plan=None) -> np.ndarray:
        """Integrate (3) over one interval with ``u`` held (RK4, exact for (3)); ``plan`` is
        not needed by a kinematic plant."""
        if callable(self.current):
            t0, dt = self.t, self.dt
            drift = sum(evaluate_current(self.current, t0 + c * dt) for c in GAUSS_NODES)
            u = as_finite_array("u", u)
            if u.shape != self._q.shape:
                raise ValueError(f"u must have length n_links + 2 = {self._q.size}, got "
                                 f"shape {u.shape}")
            q = self._q + dt * u
            q[:2] += 0.5 * dt * drift                                       # (3)
            self._q = q
        else:
            self._q = rk4_step(kinematic_model, self._q, u, self.dt, self.current)   # (3)
        self._k += 1
        return self._q


@dataclass
class DynamicStep:
    """What the dynamic plant did over one sampling interval.

    Attributes
    ----------
    forces : ndarray, shape (n_c, N+2)
        The generalised forces tau [N, N, N m, ...] of each of the low-level controller's
        n_c ticks (held over a tick).
    tracking_error : ndarray, shape (N+2,)
        ``q(t + delta) - q_ref(t + delta)``: where the robot is against where the plan put it
        at the interval's end [m, m, rad, ...].
    velocity_error : ndarray, shape (N+2,)
        ``qdot(t + delta) - qdot_ref``.
    max_tracking_error : ndarray, shape (N+2,)
        The largest ``|q - q_ref|`` of every coordinate at the controller's ticks.
    saturated : float
        The fraction of the ticks' components at their limit.
    q, qdot : ndarray, shape (n_c + 1, N+2)
        The configuration and the velocity at the ticks ``t + j delta / n_c``, j = 0..n_c.
    q_ref, qdot_ref : ndarray, shape (n_c + 1, N+2)
        The reference at the same times.
    """

    forces: np.ndarray
    tracking_error: np.ndarray
    velocity_error: np.ndarray
    max_tracking_error: np.ndarray
    saturated: float
    q: np.ndarray
    qdot: np.ndarray
    q_ref: np.ndarray
    qdot_ref: np.ndarray


class DynamicPlant:
    """The underwater snake robot's dynamics under a low-level controller that tracks the
    MPC's plan: the plant of the paper's future work.

    Over each sampling interval ``[t, t + delta)`` the plan's first interval is the reference:
    ``q_ref(t + s) = q_0 + s qdot_ref`` with ``qdot_ref = (q_1 - q_0) / delta = u_0 +
    V_c_hat`` (the plan's configurations, linear in time because (3) holds ``u_0``) and
    ``qddot_ref = 0``. The controller (:class:`snaketutor.dynamics.ComputedTorque`, with the
    plan's current estimate V_c_hat) runs ``n_c = delta * control_rate`` times per interval,
    its forces held over a tick; between ticks the model
    (:class:`~snaketutor.dynamics.SnakeDynamics`, with the TRUE current) is integrated by RK4
    with ``substeps`` steps. The plan is read through the
    :class:`snaketutor.loop.ReferencePlan` protocol (``state_at(0)``, ``state_at(1)``,
    ``current``). When the MPC's solve failed (``plan`` is None), or the plan predicts no
    states (a :class:`~snaketutor.loop.Plan` only), the reference is ``q(t)`` moving with
    the velocity ``u`` plus the last plan's current estimate.

    Parameters
    ----------
    robot : snaketutor.dynamics.SnakeDynamics
        The true robot.
    dt : float
        delta [s], the MPC's sampling interval.
    current : (float, float)
        The TRUE current V_c [m/s].
    controller : ComputedTorque, optional
        Default ``ComputedTorque(robot)`` (the model exact, the default gains and limits).
    control_rate : float
        [Hz] of the low-level controller, default 100 Hz; ``dt * control_rate`` must be whole.
    substeps : int
        RK4 steps per controller tick (default 2).

    You may read ``robot``, ``controller``, ``dt``, ``current``, ``n_links``, ``nu`` (N+2,
    the size of the input), ``n_control``,
    ``state`` (q), ``velocity`` (qdot) and ``last_step`` (a :class:`DynamicStep`, None before
    the first step). ``measure()`` returns q exactly, as the kinematic plant's.
    """

    def __init__(self, robot, dt: float, current, *, controller=None,
                 control_rate: float = 100.0, substeps: int = 2):
        check_instance("robot", robot, SnakeDynamics, "a SnakeDynamics")
        self.robot = robot
        self.n_links = robot.n_links
        self.nu = self.n_links + 2
        self.dt = check_real("dt", dt, positive=True)
        self.current = check_current("current", current)
        controller = ComputedTorque(robot) if controller is None else controller
        check_instance("controller", controller, ComputedTorque, "a ComputedTorque")
        if controller.model.n_links != self.n_links:
            raise ValueError(f"controller must be built for {self.n_links} links, got a model "
                             f"of {controller.model.n_links}")
        self.controller = controller
        self.control_rate = check_real("control_rate", control_rate, positive=True)
        ticks = self.dt * self.control_rate
        if round(ticks) < 1 or abs(round(ticks) - ticks) > 1e-9 * max(ticks, 1.0):
            raise ValueError(f"control_rate must make dt * control_rate a whole number of "
                             f"controller ticks per sample, got {self.control_rate:g} Hz with "
                             f"dt = {self.dt:g} s ({ticks:.6g} ticks)")
        self.n_control = check_limit("max_integration_steps", "control_rate",
                                     int(round(ticks)), what="dt * control_rate ticks")
        self.substeps = check_int("substeps", substeps, minimum=1, maximum=MAX_SUBSTEPS)
        self._interval = self._build_tick()
        self._q = np.zeros(self.n_links + 2)
        self._qd = np.zeros(self.n_links + 2)
        self._current_hat = np.zeros(2)
        self.last_step = None

    def _build_tick(self):
        """One controller tick as one CasADi Function: the forces, then the substeps."""
        m = self.n_links + 2
        x = ca.MX.sym("x", 2 * m)
        qr, vr, vc_hat, vc = ca.MX.sym("q_ref", m), ca.MX.sym("v_ref", m), \
            ca.MX.sym("V_c_hat", 2), ca.MX.sym("V_c", 2)
        tau = self.controller.function(x[:m], x[m:], qr, vr, ca.MX.zeros(m), vc_hat)
        h = 1.0 / self.control_rate / self.substeps
        rk4 = self.robot.functions["rk4"]
        y = x
        for _ in range(self.substeps):
            y = rk4(y, tau, vc, h)
        tick = ca.Function("tick", [x, qr, vr, vc_hat, vc], [y, tau])
        # all ticks of one interval in one call: the state accumulated, q_ref per tick
        return tick.mapaccum("interval", self.n_control, [0], [0])

    def describe(self) -> dict:
        """The plant's settings, JSON-serialisable: the robot's, the controller's, the rates."""
        return {"robot": self.robot.describe(), "controller": self.controller.describe(),
                "control_rate": self.control_rate, "substeps": self.substeps}

    def reset(self, q0, qdot0=None) -> None:
        """Start at ``q0``, shape (N+2,), at rest (or with velocity ``qdot0``)."""
        self._q = check_configuration("q0", q0, self.n_links).copy()
        self._qd = (np.zeros(self.n_links + 2) if qdot0 is None
                    else check_configuration("qdot0", qdot0, self.n_links).copy())
        self._current_hat = np.zeros(2)
        self.last_step = None

    @property
    def state(self) -> np.ndarray:
        """The configuration q now, shape (N+2,)."""
        return self._q

    @property
    def velocity(self) -> np.ndarray:
        """The velocity qdot now, shape (N+2,)."""
        return self._qd

    def measure(self) -> np.ndarray:
        """The configuration as the controller measures it: exactly."""
        return self._q.copy()

    def step(self, u, plan=None) -> np.ndarray:
        """One sampling interval: the low-level controller tracks the plan's first interval
        (or ``u`` when there is no plan); returns the new q."""
        m = self.n_links + 2
        u = check_configuration("u", u, self.n_links)
        if plan is not None and (inspect.isclass(plan) or not isinstance(plan, Plan)):
            raise TypeError(f"plan must be None or a Plan of snaketutor.loop (e.g. an "
                            f"MPCPlan), got {type(plan).__name__}")
        if isinstance(plan, ReferencePlan):
            current_hat = np.asarray(plan.current, dtype=float)
            q_ref0 = np.asarray(plan.state_at(0), dtype=float)
            q_ref1 = np.asarray(plan.state_at(1), dtype=float)
            if current_hat.shape != (2,) or q_ref0.shape != (m,) or q_ref1.shape != (m,):
                q_shape = (q_ref0 if q_ref0.shape != (m,) else q_ref1).shape
                raise TypeError(f"plan must predict configurations of shape ({m},) "
                                f"(state_at) and a current (V_cx, V_cy), got shapes "
                                f"{q_shape} and {current_hat.shape}")
            self._current_hat = current_hat
            v_ref = (q_ref1 - q_ref0) / self.dt
        else:                      # no plan, or one without a prediction: track u
            q_ref0 = self._q.copy()
            v_ref = u + np.r_[self._current_hat, np.zeros(self.n_links)]
        x = np.concatenate([self._q, self._qd])
        s = np.arange(self.n_control) / self.control_rate        # the ticks' times in [0, dt)
        q_ref = q_ref0[:, None] + v_ref[:, None] * s[None, :]
        states, forces = self._interval(x, q_ref, v_ref, self._current_hat, self.current)
        states, forces = np.asarray(states), np.asarray(forces).T
        ticks = np.column_stack([x, states]).T                    # (n_c + 1, 2 (N+2))
        if not np.all(np.isfinite(ticks)):
            raise FloatingPointError("the dynamic plant's state is no longer finite (the "
                                     "controller's gains are too high for its rate?)")
        q_ref = np.vstack([q_ref.T, q_ref0 + self.dt * v_ref])
        error = ticks[:, :m] - q_ref
        self._q, self._qd = ticks[-1, :m].copy(), ticks[-1, m:].copy()
        limits = self.controller.limits
        saturated = float(np.mean(np.abs(forces) >= limits * (1 - 1e-9)))
        self.last_step = DynamicStep(forces, error[-1], self._qd - v_ref,
                                     np.abs(error).max(axis=0), saturated, ticks[:, :m],
                                     ticks[:, m:], q_ref, np.tile(v_ref, (len(ticks), 1)))
        return self._q


@runtime_checkable
class TrackingPlant(Plant, Protocol):
    """A plant under a low-level controller whose every interval is recorded
    (:class:`DynamicPlant` is one): ``last_step``, the :class:`DynamicStep` of the interval
    just integrated (None before the first); ``controller.limits``, the generalised forces'
    limits (shape (N+2,)) of that controller; and ``describe()``, its settings as a
    JSON-serialisable dict."""

    last_step: DynamicStep | None
    controller: ComputedTorque

    def describe(self) -> dict: ...


@dataclass(frozen=True)
class PlantSpec:
    """One plant of the registry.

    Attributes
    ----------
    name : str
        What :func:`snaketutor.simulation.simulate`'s ``plant=`` takes.
    factory : callable
        ``factory(*, n_links, half_length, dt, current, measurement_noise, seed) -> Plant``:
        the plant of a scenario (it refuses, by name, what it cannot simulate).
    description : str
        One line for menus and errors.
    kinematic : bool
        Whether the plant moves by the kinematic model (3), the model the Kalman filter
        (:class:`snaketutor.kalman.KalmanCurrent`) assumes.
    """

    name: str
    factory: Callable[..., Plant]
    description: str
    kinematic: bool = False

    def __post_init__(self):
        check_text("name", self.name)
        if inspect.isclass(self.factory) or not callable(self.factory):
            raise TypeError(f"factory must be a function factory(*, n_links, half_length, dt, "
                            f"current, measurement_noise, seed) -> Plant, got "
                            f"{type(self.factory).__name__}")
        check_text("description", self.description)
        check_flag("kinematic", self.kinematic)


class PlantRegistry(Mapping):
    """The plants by name: ``name -> PlantSpec``. One :meth:`register` line adds one.

    A read-only mapping (``name in PLANTS``, ``tuple(PLANTS)``, ``PLANTS["dynamic"]``) with
    :meth:`build`, the one place a plant is made from a scenario.
    """

    def __init__(self):
        self._specs: dict[str, PlantSpec] = {}

    def register(self, name: str, factory: Callable[..., Plant], description: str, *,
                 kinematic: bool = False) -> PlantSpec:
        """Add a plant (see :class:`PlantSpec` for the fields)."""
        spec = PlantSpec(name, factory, description, kinematic)
        if spec.name in self._specs:
            raise ValueError(f"a plant named {name!r} is registered already")
        self._specs[spec.name] = spec
        return spec

    def __getitem__(self, name: str) -> PlantSpec:
        try:
            return self._specs[name]
        except KeyError:
            raise KeyError(f"no plant named {name!r}; the plants are "
                           f"{tuple(self._specs)}") from None

    def __iter__(self):
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def check(self, name, what: str = "plant") -> PlantSpec:
        """The spec of ``name``, or a ValueError naming ``what`` and the accepted names."""
        check_text("what", what)
        if not isinstance(name, str) or name not in self._specs:
            raise ValueError(f"{what} must be one of {tuple(self._specs)} or a Plant object, "
                             f"got {name!r}")
        return self._specs[name]

    def build(self, name: str, *, n_links: int, half_length: float, dt: float, current,
              measurement_noise: float = 0.0, seed: int = 0) -> Plant:
        """The plant ``name`` of a scenario: the robot (``n_links``, ``half_length`` [m]), the
        sampling interval ``dt`` [s], the TRUE ``current`` (a pair, or a function of time),
        the sensor's ``measurement_noise`` sigma [m] and the ``seed`` of its noise."""
        spec = self.check(name)
        return spec.factory(n_links=check_links("n_links", n_links),
                            half_length=check_length("half_length", half_length),
                            dt=check_real("dt", dt, positive=True),
                            current=check_current_profile("current", current),
                            measurement_noise=check_real("measurement_noise", measurement_noise,
                                                         nonnegative=True),
                            seed=check_int("seed", seed, minimum=0))


def _kinematic(*, n_links, half_length, dt, current, measurement_noise, seed):
    """The paper's plant: (3) with the true current, the sensors' noise on p."""
    return KinematicPlant(n_links, dt, current, measurement_noise=measurement_noise, seed=seed)


def _dynamic(*, n_links, half_length, dt, current, measurement_noise, seed):
    """The robot's dynamics with the literature's parameters, its computed-torque controller
    with the defaults."""
    if callable(current):
        raise ValueError("plant='dynamic' takes a constant current (V_cx, V_cy); a current "
                         "that changes in time needs plant='kinematic'")
    if measurement_noise > 0:
        raise ValueError("plant='dynamic' measures its configuration exactly: "
                         "measurement_noise must be 0 with it")
    return DynamicPlant(SnakeDynamics(n_links, half_length), dt, current)


PLANTS = PlantRegistry()
"""The plants :func:`snaketutor.simulation.simulate` knows by name."""
PLANTS.register("kinematic", _kinematic, "the kinematic model (3) with the true current, "
                "integrated by RK4 (the paper's simulation)", kinematic=True)
PLANTS.register("dynamic", _dynamic, "the robot's dynamics under a computed-torque "
                "controller that tracks the plan (the literature's parameters)")
