"""Estimators of the closed loop (:mod:`snaketutor.loop`): what the controller is told.

The paper (Section 4) gives its MPC the configuration exactly and tries three estimates of the
ocean current, each an estimator here:

- :class:`KnownCurrent` (``"known"``): the true current, ``V_c_hat = V_c``;
- :class:`StochasticCurrent` (``"stochastic"``): a fresh draw ``V_c_hat ~ N(V_c, 0.04^2 I_2)``
  at every sample, held over the horizon;
- :class:`UnknownCurrent` (``"unknown"``): ``V_c_hat = 0``.

:data:`ESTIMATORS` maps those names to the classes (one registry line per estimator); each is
built as ``cls(current, seed=...)`` from the scenario's true current.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import numpy as np

from ._validation import check_current, check_int, check_real
from .scenario import STOCHASTIC_STD

__all__ = ["KnownCurrent", "StochasticCurrent", "UnknownCurrent", "ESTIMATORS",
           "make_estimator"]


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
    current : (float, float)
        The true current V_c [m/s].
    seed : int
        Unused (no randomness); accepted so that every estimator is built alike.
    """

    def __init__(self, current, seed: int = 0):
        self.current = check_current("current", current)

    def estimate(self, t: float, measurement):
        return measurement, self.current.copy()


class StochasticCurrent(_ExactState):
    """The paper's "stochastic current estimate": ``V_c_hat ~ N(V_c, std^2 I_2)``, drawn afresh
    at every sample from a generator seeded at every :meth:`reset` (the same seed gives the
    same draws).

    Parameters
    ----------
    current : (float, float)
        The true current V_c [m/s].
    seed : int
        The seed of ``numpy.random.default_rng``.
    std : float
        [m/s], default the paper's 0.04.
    """

    def __init__(self, current, seed: int = 0, std: float = STOCHASTIC_STD):
        self.current = check_current("current", current)
        self.seed = check_int("seed", seed, minimum=0)
        self.std = check_real("std", std, nonnegative=True)
        self.reset(None)

    def reset(self, q0) -> None:
        self._rng = np.random.default_rng(self.seed)

    def estimate(self, t: float, measurement):
        return measurement, self._rng.normal(self.current, self.std)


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
        check_current("current", current)

    def estimate(self, t: float, measurement):
        return measurement, np.zeros(2)


ESTIMATORS = {
    "known": KnownCurrent,
    "stochastic": StochasticCurrent,
    "unknown": UnknownCurrent,
}
"""The current estimates by name (Section 4): ``name -> class``, each built as
``cls(current, seed=seed)``."""


def make_estimator(name: str, current, seed: int = 0):
    """The estimator ``name`` (one of :data:`ESTIMATORS`) for the true ``current``."""
    if not isinstance(name, str) or name not in ESTIMATORS:
        raise ValueError(f"estimate must be one of {tuple(ESTIMATORS)}, got {name!r}")
    return ESTIMATORS[name](current, seed=seed)
