"""Ocean currents that change in time: ``V_c(t) = (V_cx(t), V_cy(t))`` [m/s].

The paper's current is constant (Section 4). The model (3) does not need it to be: the current
still moves the centre of mass only, ``pdot = u_p + V_c(t)``, whatever ``V_c(t)`` does. A
time-varying current is any callable ``current(t) -> (V_cx, V_cy)``; three profiles are
provided, each a small frozen object with a readable ``repr`` and a ``describe()`` sentence:

- :class:`StepCurrent`: one value until ``t_step``, another from then on;
- :class:`RotatingCurrent`: a current of fixed speed whose direction turns at a fixed rate;
- :class:`TidalCurrent`: a mean plus a sinusoid in time (a tide's ebb and flood);
- :class:`RandomWalkCurrent`: a seeded random walk, the very model the Kalman filter of
  :mod:`snaketutor.kalman` assumes (for its consistency check).

:func:`check_current_profile` is the one check every public function applies: a constant pair
is returned as an array, a callable is probed at ``t = 0`` (its value must be a finite pair),
and :func:`evaluate_current` checks every later value.

References
----------
(3) and Section 4 of the paper (the constant current this generalises).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ._validation import (
    as_finite_array,
    check_callable,
    check_current,
    check_int,
    check_limit,
    check_real,
    check_text,
)
from .limits import using
from .paper import PAPER
from .scenario import PAPER_CURRENT

__all__ = ["StepCurrent", "RotatingCurrent", "TidalCurrent", "RandomWalkCurrent",
           "check_current_profile",
           "evaluate_current", "is_time_varying", "current_samples", "parse_current_step"]


def _pair(name: str, value) -> tuple[float, float]:
    arr = check_current(name, value)
    return float(arr[0]), float(arr[1])


@dataclass(frozen=True)
class StepCurrent:
    """``before`` for ``t < t_step``, ``after`` from ``t_step`` on [m/s].

    Parameters
    ----------
    t_step : float
        [s] the time of the step, >= 0.
    after : (float, float)
        The current from ``t_step`` on.
    before : (float, float)
        The current until then; default the paper's ``(-0.2, 0.1)``.

    Examples
    --------
    >>> step = StepCurrent(6.0, (0.25, -0.2))
    >>> step(5.9), step(6.0)
    (array([-0.2,  0.1]), array([ 0.25, -0.2 ]))
    """

    t_step: float
    after: tuple = (0.25, -0.2)
    before: tuple = PAPER_CURRENT

    def __post_init__(self):
        object.__setattr__(self, "t_step", check_real("t_step", self.t_step, nonnegative=True))
        object.__setattr__(self, "after", _pair("after", self.after))
        object.__setattr__(self, "before", _pair("before", self.before))

    def __call__(self, t: float) -> np.ndarray:
        return np.array(self.before if t < self.t_step else self.after, dtype=float)

    def describe(self) -> str:
        return (f"a step from {self.before} to {self.after} m/s at t = {self.t_step:g} s")


@dataclass(frozen=True)
class RotatingCurrent:
    """A current of constant ``speed`` [m/s] whose direction turns at ``rate`` [rad/s]:
    ``V_c(t) = speed (cos(angle0 + rate t), sin(angle0 + rate t))``.

    The defaults start at the paper's current (speed 0.224 m/s, pointing at 153.4 deg) and
    turn it by a quarter of a circle in 15 s.

    Examples
    --------
    >>> r = RotatingCurrent()
    >>> np.allclose(r(0.0), (-0.2, 0.1))
    True
    """

    speed: float = math.hypot(*PAPER_CURRENT)
    rate: float = (math.pi / 2) / 15.0
    angle0: float = math.atan2(PAPER_CURRENT[1], PAPER_CURRENT[0])

    def __post_init__(self):
        object.__setattr__(self, "speed", check_real("speed", self.speed, nonnegative=True))
        object.__setattr__(self, "rate", check_real("rate", self.rate))
        object.__setattr__(self, "angle0", check_real("angle0", self.angle0))

    def __call__(self, t: float) -> np.ndarray:
        a = self.angle0 + self.rate * t
        return np.array([self.speed * math.cos(a), self.speed * math.sin(a)])

    def describe(self) -> str:
        return (f"a current of {self.speed:.3g} m/s turning at "
                f"{math.degrees(self.rate):.3g} deg/s")


@dataclass(frozen=True)
class TidalCurrent:
    """``V_c(t) = mean + amplitude sin(2 pi t / period)`` [m/s], component by component.

    Parameters
    ----------
    mean : (float, float)
        Default the paper's current.
    amplitude : (float, float)
        Default (0.15, 0.0): the x-component swings by 0.15 m/s.
    period : float
        [s], > 0; default 20 s (much faster than a real tide, to show something in 15 s).
    """

    mean: tuple = PAPER_CURRENT
    amplitude: tuple = (0.15, 0.0)
    period: float = 20.0

    def __post_init__(self):
        object.__setattr__(self, "mean", _pair("mean", self.mean))
        object.__setattr__(self, "amplitude", _pair("amplitude", self.amplitude))
        object.__setattr__(self, "period", check_real("period", self.period, positive=True))

    def __call__(self, t: float) -> np.ndarray:
        s = math.sin(2 * math.pi * t / self.period)
        return np.asarray(self.mean) + np.asarray(self.amplitude) * s

    def describe(self) -> str:
        return (f"a tide {self.mean} + {self.amplitude} sin(2 pi t / {self.period:g} s) m/s")


class RandomWalkCurrent:
    """A current whose rate of change is white noise, constant over each interval:
    ``V_c(t) = V_k + a_k (t - k dt)`` on ``[k dt, (k+1) dt)``, ``a_k ~ N(0, sigma_a^2 I_2)``
    independent, ``V_{k+1} = V_k + dt a_k`` -- Labbe's discrete white-noise model, the one
    :class:`snaketutor.kalman.KalmanCurrent` assumes.

    Parameters
    ----------
    process_std : float
        sigma_a [m/s^2].
    dt : float
        [s] the interval over which each ``a_k`` is held (the loop's delta).
    duration : float
        [s] how long the walk is drawn (in whole intervals, the last one reaching it); from
        then on the current stays at its last value.
    start : (float, float)
        ``V_0`` [m/s], default the paper's current.
    seed : int
        Seed of ``numpy.random.default_rng``.
    limits : snaketutor.limits.Limits, optional
        ``duration / dt`` intervals at most ``max_random_walk_steps`` (all drawn at once);
        default the active limits.
    """

    def __init__(self, process_std: float = PAPER.process_std, dt: float = PAPER.dt,
                 duration: float = PAPER.duration, start=PAPER_CURRENT, seed: int = 0, *,
                 limits=None):
        self.process_std = check_real("process_std", process_std, nonnegative=True)
        self.dt = check_real("dt", dt, positive=True)
        self.duration = check_real("duration", duration, positive=True)
        self.start = _pair("start", start)
        self.seed = check_int("seed", seed, minimum=0)
        with using(limits):     # the intervals that cover the duration
            n = check_limit("max_random_walk_steps", "duration",
                            int(math.ceil(self.duration / self.dt - 1e-9)),
                            what="duration / dt intervals")
        rng = np.random.default_rng(self.seed)
        self._a = rng.normal(0.0, self.process_std, (n, 2))
        self._v = np.vstack([self.start, self.start + self.dt * np.cumsum(self._a, axis=0)])

    def __repr__(self) -> str:
        return (f"RandomWalkCurrent(process_std={self.process_std:g}, dt={self.dt:g}, "
                f"duration={self.duration:g}, start={self.start}, seed={self.seed})")

    def __call__(self, t: float) -> np.ndarray:
        n = len(self._a)
        k = int(math.floor(t / self.dt + 1e-9))
        if k >= n:
            return self._v[n].copy()
        k = max(k, 0)
        return self._v[k] + self._a[k] * (t - k * self.dt)

    def describe(self) -> str:
        return (f"a random walk from {self.start} m/s, its rate of change "
                f"N(0, {self.process_std:g}^2) m/s^2 held over {self.dt:g} s")


def is_time_varying(current) -> bool:
    """True when ``current`` is a function of time rather than a constant pair."""
    return callable(current)


def evaluate_current(current: Callable, t: float, name: str = "current") -> np.ndarray:
    """``current(t)`` checked: a finite array of shape (2,), or a ValueError naming ``name``
    and ``t``."""
    check_text("name", name)
    if not callable(current) or isinstance(current, type):
        check_callable(name, current, 1, f"{name}(t) -> (V_cx, V_cy)")
    t = check_real("t", t)
    try:
        value = current(t)
    except Exception as exc:   # the user's function failed: say where
        raise ValueError(f"{name}(t) failed at t = {t:g} s: {type(exc).__name__}: {exc}") \
            from exc
    try:
        arr = as_finite_array(f"{name}(t)", value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}(t) must return a finite pair (V_cx, V_cy) [m/s]; at "
                         f"t = {t:g} s: {exc}") from None
    if arr.shape != (2,):
        raise ValueError(f"{name}(t) must return a pair (V_cx, V_cy) [m/s], shape (2,); at "
                         f"t = {t:g} s it returned shape {arr.shape}")
    return arr


def check_current_profile(name: str, current):
    """A constant current as an array of shape (2,), or a callable checked at ``t = 0``.

    Raises
    ------
    ValueError
        When a constant is not a finite pair, or a function's value at ``t = 0`` is not (the
        message names ``name``).
    """
    check_text("name", name)
    if callable(current):
        check_callable(name, current, 1, f"{name}(t) -> (V_cx, V_cy)")
        evaluate_current(current, 0.0, name)
        return current
    return check_current(name, current)


def current_samples(current, t) -> np.ndarray:
    """The current at the times ``t`` (array of shape (n,)) as an array (n, 2)."""
    t = np.atleast_1d(as_finite_array("t", t))
    if t.ndim != 1:
        raise ValueError(f"t must be a 1-D array of times [s], got shape {t.shape}")
    if not callable(current):
        return np.tile(check_current("current", current), (t.size, 1))
    return np.array([evaluate_current(current, float(ti)) for ti in t])


def parse_current_step(text: str, before=PAPER_CURRENT) -> StepCurrent:
    """``"T:VX,VY"`` (the command line's ``--current-step``) as a :class:`StepCurrent` from
    ``before`` (default the paper's current) to ``(VX, VY)`` at ``t = T`` s.

    >>> parse_current_step("6:0.25,-0.2")
    StepCurrent(t_step=6.0, after=(0.25, -0.2), before=(-0.2, 0.1))
    """
    check_text("text", text)
    try:
        t_text, v_text = text.split(":")
        vx, vy = (float(v) for v in v_text.split(","))
        t_step = float(t_text)
    except ValueError:
        raise ValueError(f"current-step must be T:VX,VY (e.g. 6:0.25,-0.2), got {text!r}") \
            from None
    return StepCurrent(t_step, (vx, vy), before)
