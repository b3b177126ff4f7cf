"""Plants of the closed loop (:mod:`snaketutor.loop`): the systems the controller acts on.

- :class:`KinematicPlant`: the paper's simulation (Section 4), the kinematic model (3) with
  the TRUE current, integrated with RK4 over each sampling interval, the input held. The
  current may also be a function of time (:mod:`snaketutor.currents`), and the sensors may
  measure the centre of mass with Gaussian noise (the joint angles exactly, as from encoders).

References
----------
(3) and Section 4 of the paper.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import as_finite_array, check_configuration, check_int, check_real
from .currents import check_current_profile, evaluate_current
from .model import kinematic_model, rk4_step

__all__ = ["KinematicPlant", "NOISE_STREAM", "GAUSS_NODES"]

NOISE_STREAM = 0x6E6F6973
"""The second word of the measurement noise's seed, ``default_rng((seed, NOISE_STREAM))``: a
stream independent of the stochastic estimate's ``default_rng(seed)``."""

GAUSS_NODES = (0.5 - math.sqrt(3) / 6, 0.5 + math.sqrt(3) / 6)
"""The two Gauss-Legendre nodes on [0, 1] at which a time-varying current is evaluated."""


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

    You may read ``n_links``, ``dt``, ``current``, ``measurement_noise``, ``t`` (the time of
    the state) and ``state``.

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
        self.n_links = check_int("n_links", n_links, minimum=2)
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
