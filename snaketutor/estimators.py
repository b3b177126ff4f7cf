"""Estimators of the closed loop (:mod:`snaketutor.loop`): what the controller is told.

The paper (Section 4) gives its MPC the configuration exactly and tries three estimates of the
ocean current, each an estimator here:

- :class:`KnownCurrent` (``"known"``): the true current, ``V_c_hat = V_c``;
- :class:`StochasticCurrent` (``"stochastic"``): a fresh draw ``V_c_hat ~ N(V_c, 0.04^2 I_2)``
  at every sample, held over the horizon;
- :class:`UnknownCurrent` (``"unknown"``): ``V_c_hat = 0``.

These three hand the MPC the measurement as it is: the exact configuration in the paper's
simulation, the noisy one when the plant's sensors are noisy. A fourth is a real estimator:

- :class:`~snaketutor.kalman.KalmanCurrent` (``"kalman"``): a Kalman filter on the centre of
  mass and the current, fed the measured positions and the applied inputs (model (3)).

:data:`ESTIMATORS` maps those names to the classes (one registry line per estimator); each is
built as ``cls(current, seed=...)`` from the scenario's true current (a pair, or a function of
time: :mod:`snaketutor.currents`), plus ``measurement_noise=sigma`` for a class whose
constructor takes it (:func:`make_estimator`).

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import inspect

import numpy as np

from ._validation import as_finite_array, check_int, check_real
from .currents import check_current_profile, evaluate_current
from .kalman import KalmanCurrent
from .scenario import STOCHASTIC_STD

__all__ = ["KnownCurrent", "StochasticCurrent", "UnknownCurrent", "KalmanCurrent",
           "ESTIMATORS", "make_estimator"]


def _current_at(current, t: float) -> np.ndarray:
    """The true current at ``t``: a copy of a constant pair, or a profile's value."""
    if callable(current):
        return evaluate_current(current, t)
    return current.copy()


def _measured(t, measurement):
    """``(t, measurement)`` checked: a time [s] and a finite configuration (p, theta)."""
    t = check_real("t", t)
    y = as_finite_array("measurement", measurement)
    if y.ndim != 1 or y.size < 4:
        raise ValueError(f"measurement must be a configuration (p_x, p_y, theta_1..theta_N), "
                         f"N >= 2, got shape {y.shape}")
    return t, y


class _ExactState:
    """The configuration is measured exactly and handed on; the inputs are not needed."""

    def reset(self, q0) -> None:
        pass

    def applied(self, u) -> None:
        pass


class KnownCurrent(_ExactState):
    """The paper's "known current": the controller is given the true current.

    Parameters
    ----------
    current : (float, float) or callable
        The true current V_c [m/s], or a function of time ``current(t)``.
    seed : int
        Unused (no randomness); accepted so that every estimator is built alike.
    measurement_noise : float
        sigma [m] >= 0 of the sensor's position noise (default 0): the measurement is handed
        on as it is, and :attr:`covariance` says how uncertain it is.
    """

    def __init__(self, current, seed: int = 0, *, measurement_noise: float = 0.0):
        self.current = check_current_profile("current", current)
        check_int("seed", seed, minimum=0)
        self.measurement_noise = check_real("measurement_noise", measurement_noise,
                                            nonnegative=True)

    @property
    def covariance(self):
        """The covariance (4, 4) of the error of what is handed on, ``(p_x, p_y, V_cx,
        V_cy)``: ``diag(sigma^2, sigma^2, 0, 0)`` (the raw position, the exact current); None
        with an exact sensor."""
        if self.measurement_noise == 0:
            return None
        return np.diag([self.measurement_noise ** 2] * 2 + [0.0, 0.0])

    def estimate(self, t: float, measurement):
        t, y = _measured(t, measurement)
        return y, _current_at(self.current, t)


class StochasticCurrent(_ExactState):
    """The paper's "stochastic current estimate": ``V_c_hat ~ N(V_c, std^2 I_2)``, drawn afresh
    at every sample from a generator seeded at every :meth:`reset` (the same seed gives the
    same draws).

    Parameters
    ----------
    current : (float, float) or callable
        The true current V_c [m/s], or a function of time ``current(t)``.
    seed : int
        The seed of ``numpy.random.default_rng``.
    std : float
        [m/s], default the paper's 0.04.
    """

    def __init__(self, current, seed: int = 0, std: float = STOCHASTIC_STD):
        self.current = check_current_profile("current", current)
        self.seed = check_int("seed", seed, minimum=0)
        self.std = check_real("std", std, nonnegative=True)
        self.reset(None)

    def reset(self, q0) -> None:
        """Restart the draws (``q0``, the start, is not needed: None or a configuration)."""
        if q0 is not None:
            as_finite_array("q0", q0)
        self._rng = np.random.default_rng(self.seed)

    def estimate(self, t: float, measurement):
        t, y = _measured(t, measurement)
        return y, self._rng.normal(_current_at(self.current, t), self.std)


class UnknownCurrent(_ExactState):
    """The paper's "unknown current": the controller assumes no current, ``V_c_hat = 0``.

    Parameters
    ----------
    current : (float, float)
        The true current (unused: this estimator knows nothing of it).
    seed : int
        Unused.
    """

    def __init__(self, current=(0.0, 0.0), seed: int = 0):
        check_current_profile("current", current)
        check_int("seed", seed, minimum=0)

    def estimate(self, t: float, measurement):
        _, y = _measured(t, measurement)
        return y, np.zeros(2)


ESTIMATORS = {
    "known": KnownCurrent,
    "stochastic": StochasticCurrent,
    "unknown": UnknownCurrent,
    "kalman": KalmanCurrent,
}
"""The current estimates by name (Section 4, and the filter): ``name -> class``, each built
as ``cls(current, seed=seed)`` (plus ``measurement_noise=sigma`` when it takes one)."""


def make_estimator(name: str, current, seed: int = 0, measurement_noise: float = 0.0):
    """The estimator ``name`` (one of :data:`ESTIMATORS`) for the true ``current``; a class
    whose constructor has a ``measurement_noise`` parameter (the filter) is told the sensor's
    sigma [m]."""
    if not isinstance(name, str) or name not in ESTIMATORS:
        raise ValueError(f"estimate must be one of {tuple(ESTIMATORS)}, got {name!r}")
    cls = ESTIMATORS[name]
    seed = check_int("seed", seed, minimum=0)
    noise = check_real("measurement_noise", measurement_noise, nonnegative=True)
    if "measurement_noise" in inspect.signature(cls).parameters:
        return cls(current, seed=seed, measurement_noise=noise)
    return cls(current, seed=seed)
