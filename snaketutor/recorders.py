"""Recorders: observers of :meth:`snaketutor.loop.ClosedLoop.run` that collect a run's arrays.

An observer is called with every :class:`snaketutor.loop.Sample` as the loop steps; each
recorder here keeps what one part of a :class:`snaketutor.results.SimulationResult` holds:

- :class:`TrajectoryRecorder`: the states, the applied inputs, the estimates handed to the
  controller, the solver's times and iterations, the failures, what the sensors measured and
  the true current at each sample;
- :class:`StepRecorder`: what a plant under a low-level controller did within each interval
  (a :class:`snaketutor.plants.TrackingPlant`: the forces, the tracking errors, the ticks);
- :class:`FailureWarner`: a warning for every failed solve, saying what was applied instead.

:func:`snaketutor.simulation.simulate` is a closed loop run with these observers; a study
that needs more of each sample adds an observer of its own (e.g. a second controller solving
from the same states) instead of writing the loop out again.

References
----------
Section 4 of the paper (the closed loop whose runs are recorded).
"""

from __future__ import annotations

import warnings

import numpy as np

from ._validation import as_finite_array, check_instance, check_int
from .currents import check_current_profile, evaluate_current
from .loop import Sample
from .plants import TrackingPlant

__all__ = ["TrajectoryRecorder", "StepRecorder", "FailureWarner"]


def _check_sample(sample) -> Sample:
    return check_instance("sample", sample, Sample, "a Sample of snaketutor.loop (what "
                          "ClosedLoop.step returns)")


class TrajectoryRecorder:
    """Collects each sample's state, input, estimates, solver statistics and measurement.

    Parameters
    ----------
    q0 : array_like
        The state the run starts from (the first row of :attr:`q`).
    current : (float, float) or callable
        The TRUE current the plant integrates (a pair, or a function of time,
        :mod:`snaketutor.currents`): :attr:`true_currents` holds its value at each sample.

    The arrays are indexed by sample k (``t_k = k delta``); read them after the run. You may
    read ``samples`` (the number recorded).
    """

    def __init__(self, q0, current):
        q0 = as_finite_array("q0", q0)
        if q0.ndim != 1 or q0.size < 1:
            raise ValueError(f"q0 must be a state (a 1-D array), got shape {q0.shape}")
        self._q0 = q0
        self._current = check_current_profile("current", current)
        self._samples: list[Sample] = []

    def __call__(self, sample) -> None:
        self._samples.append(_check_sample(sample))

    @property
    def samples(self) -> int:
        """The number of samples recorded."""
        return len(self._samples)

    @property
    def q(self) -> np.ndarray:
        """The states at ``t_0 .. t_K``, shape (K+1, n): the start, then each sample's
        ``q_next``."""
        return np.vstack([self._q0] + [smp.q_next for smp in self._samples])

    @property
    def u(self) -> np.ndarray:
        """The applied inputs, shape (K, nu)."""
        return np.array([smp.u for smp in self._samples])

    @property
    def current_estimates(self) -> np.ndarray:
        """The current estimate handed to the controller at each sample [m/s], (K, 2)."""
        return np.array([smp.current_estimate for smp in self._samples])

    @property
    def solve_times(self) -> np.ndarray:
        """[s] each solve's own time, nan where it failed, shape (K,)."""
        return np.array([smp.solve_time for smp in self._samples])

    @property
    def iterations(self) -> np.ndarray:
        """The solver's iterations at each sample, -1 where it failed, shape (K,)."""
        return np.array([smp.iterations for smp in self._samples], dtype=int)

    @property
    def failures(self) -> list[tuple[int, str]]:
        """(sample, explanation) of every failed solve."""
        return [(smp.k, str(smp.failure)) for smp in self._samples if smp.failure is not None]

    @property
    def measurements(self) -> np.ndarray:
        """The measured centre of mass at each sample [m], shape (K, 2)."""
        return np.array([smp.measurement[:2] for smp in self._samples])

    @property
    def position_estimates(self) -> np.ndarray:
        """The centre of mass handed to the controller at each sample [m], shape (K, 2)."""
        return np.array([smp.q_estimate[:2] for smp in self._samples], dtype=float)

    @property
    def true_currents(self) -> np.ndarray:
        """The true current at each sample's time [m/s], shape (K, 2)."""
        current = self._current
        return np.array([evaluate_current(current, smp.t) if callable(current) else current
                         for smp in self._samples])

    @property
    def covariances(self) -> np.ndarray:
        """The estimator's covariance (4, 4) of ``(p_x, p_y, V_cx, V_cy)`` at each sample, nan
        where it has none, shape (K, 4, 4)."""
        return np.array([np.full((4, 4), np.nan) if smp.covariance is None
                         or np.shape(smp.covariance) != (4, 4) else smp.covariance
                         for smp in self._samples])


class StepRecorder:
    """Collects a tracking plant's :class:`snaketutor.plants.DynamicStep` after each sample.

    Parameters
    ----------
    plant : snaketutor.plants.TrackingPlant
        The loop's plant (e.g. a :class:`snaketutor.plants.DynamicPlant`); its ``last_step``
        is read after every sample.

    You may read ``plant`` and ``steps`` (the list of :class:`~snaketutor.plants.DynamicStep`).
    """

    def __init__(self, plant):
        self.plant = check_instance("plant", plant, TrackingPlant, "a TrackingPlant of "
                                    "snaketutor.plants (last_step, controller; e.g. a "
                                    "DynamicPlant)")
        self.steps: list = []

    def __call__(self, sample) -> None:
        _check_sample(sample)
        self.steps.append(self.plant.last_step)

    @property
    def forces(self) -> np.ndarray:
        """The generalised forces of each tick, shape (K, n_c, N+2)."""
        return np.array([st.forces for st in self.steps])

    @property
    def tracking_errors(self) -> np.ndarray:
        """``q(t_k+1) - q_ref(t_k+1)`` of each interval, shape (K, N+2)."""
        return np.array([st.tracking_error for st in self.steps])

    @property
    def max_tracking_errors(self) -> list:
        """The largest ``|q - q_ref|`` of every coordinate within each interval."""
        return [st.max_tracking_error for st in self.steps]

    @property
    def saturated(self) -> list:
        """The fraction of each interval's force components at their limit."""
        return [st.saturated for st in self.steps]

    @property
    def ticks(self) -> list:
        """The configurations at the controller's ticks of each interval, (n_c + 1, N+2)."""
        return [st.q for st in self.steps]

    @property
    def limits(self) -> np.ndarray:
        """The low-level controller's force limits, shape (N+2,)."""
        return self.plant.controller.limits


class FailureWarner:
    """Warns (a ``RuntimeWarning``) at every failed solve: the time, the controller's
    explanation and that the previous plan's next input is applied.

    Parameters
    ----------
    stacklevel : int
        Of ``warnings.warn``, counted from this observer's call (default 2: the loop's
        ``run``); :func:`snaketutor.simulation.simulate` points it at its caller.
    """

    def __init__(self, stacklevel: int = 2):
        self.stacklevel = check_int("stacklevel", stacklevel, minimum=1)

    def __call__(self, sample) -> None:
        if _check_sample(sample).failure is not None:
            warnings.warn(f"t = {sample.t:.2f} s: {sample.failure}; applying the previous "
                          f"plan's next input", RuntimeWarning, stacklevel=self.stacklevel)
