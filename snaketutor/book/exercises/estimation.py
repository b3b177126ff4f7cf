"""Self-checks of the estimation exercises: the scalar filter's gain, and a filter tuned.

- :func:`check_scalar_gain`: a student's ``gain(q, r)``, the steady-state Kalman gain of the
  scalar random walk ``x_{k+1} = x_k + w``, ``z_k = x_k + v``, against the closed form
  (:func:`snaketutor.kalman.scalar_steady_gain`); the usual slips (the predicted or the
  updated variance instead of the gain, ``1 - K``, the other root, ``q`` forgotten) are named.
- :func:`check_filter_tuning`: a process noise ``sigma_a`` for
  :class:`snaketutor.kalman.KalmanCurrent` that follows a step of the current within 0.4 s
  while its estimate's noise stays below 4 cm/s, with 1 cm of position noise.

References
----------
(3) in the paper; :mod:`snaketutor.kalman`.
"""

from __future__ import annotations

import math

from ..._validation import check_real
from ...kalman import scalar_steady_gain, steady_noise_std
from ...paper import PAPER
from .checking import CheckPassed, ExerciseError, ask, check_answer, num

__all__ = ["check_scalar_gain", "check_filter_tuning"]

TUNING_RISE_TIME = 0.4
"""[s] the tuned filter must cover 90 % of a step of the current within this time."""

TUNING_NOISE_STD = 0.04
"""[m/s] ... while the noise of its estimate (each component) stays below this."""

_POINTS = ((0.3, 2.0), (1.0, 1.0), (1e-4, 1e-2), (4.0, 0.5), (2.5e-5, 1e-4))


def _variants(q, r):
    p = 0.5 * (q + math.sqrt(q * q + 4 * q * r))           # the predicted variance
    k = p / (p + r)
    return {
        "you returned the predicted variance P- = (q + sqrt(q^2 + 4 q r)) / 2, not the gain "
        "K = P- / (P- + r)": p,
        "you returned the updated variance P+ = (1 - K) P-, not the gain K = P- / (P- + r)":
            (1 - k) * p,
        "you returned 1 - K = r / (P- + r): the gain weighs the measurement, "
        "K = P- / (P- + r)": r / (p + r),
        "you took the negative root of P^2 - q P - q r = 0: a variance is positive, "
        "P- = (q + sqrt(q^2 + 4 q r)) / 2": (0.5 * (q - math.sqrt(q * q + 4 * q * r))
                                             / (0.5 * (q - math.sqrt(q * q + 4 * q * r)) + r)),
        "you divided by r instead of P- + r: K = P- / (P- + r)": p / r,
        "your gain has no q in it: without process noise the gain falls to 0; the predicted "
        "variance is P- = P+ + q": 0.0,
    }


def check_scalar_gain(gain) -> CheckPassed:
    """Check ``gain(q, r)``: the steady-state gain of the scalar filter of a random walk with
    process variance ``q`` and measurement variance ``r``.

    Raises
    ------
    ExerciseError
        Saying what is wrong (a recognised slip, or the numbers where it differs).

    Examples
    --------
    >>> from snaketutor.kalman import scalar_steady_gain
    >>> check_scalar_gain(scalar_steady_gain)   # doctest: +ELLIPSIS
    Correct: your gain matches K = P- / (P- + r) ... at 5 (q, r) pairs.
    """
    check_answer("gain", gain, "gain(q, r)")
    for q, r in _POINTS:
        value = ask(gain, (q, r), f"gain(q={num(q)}, r={num(r)})")
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ExerciseError(f"gain(q={num(q)}, r={num(r)}) must return a number, got "
                                f"{type(value).__name__}") from None
        right = scalar_steady_gain(q, r)
        if math.isclose(value, right, rel_tol=1e-6, abs_tol=1e-12):
            continue
        for why, wrong in _variants(q, r).items():
            if math.isclose(value, wrong, rel_tol=1e-6, abs_tol=1e-12):
                raise ExerciseError(f"{why} (at q = {num(q)}, r = {num(r)}: yours {num(value)}, "
                                    f"the gain {num(right)})")
        if not 0 <= value <= 1:
            raise ExerciseError(f"a Kalman gain of this filter lies between 0 and 1; yours is "
                                f"{num(value)} at q = {num(q)}, r = {num(r)} (the gain "
                                f"{num(right)})")
        raise ExerciseError(f"at q = {num(q)}, r = {num(r)} your gain is {num(value)}, the "
                            f"steady-state gain is {num(right)}: solve P = P r / (P + r) + q "
                            "for the predicted variance P first")
    return CheckPassed(f"Correct: your gain matches K = P- / (P- + r) with "
                       f"P- = (q + sqrt(q^2 + 4 q r)) / 2 at {len(_POINTS)} (q, r) pairs.")


def _rise_time(process_std: float, measurement_std: float = 0.01,
               dt: float = PAPER.dt) -> float:
    """[s] the deterministic step response of the steady-state filter to 90 % (the mean over
    noise realisations: the filter is linear)."""
    from ...studies.estimation import filter_step_response, rise_time

    t, est, truth, _ = filter_step_response(process_std, 0.0, measurement_std=measurement_std,
                                            t_step=2.0, duration=8.0, dt=dt)
    return round(rise_time(t, est, truth, t_step=2.0), 9)


def check_filter_tuning(process_std) -> CheckPassed:
    """Check a process noise ``sigma_a`` [m/s^2] for :class:`~snaketutor.kalman.KalmanCurrent`
    with 1 cm of position noise: 90 % of a step of the current within 0.4 s and an
    estimate's noise below 4 cm/s (each component, :func:`snaketutor.kalman.steady_noise_std`).

    Examples
    --------
    >>> check_filter_tuning(0.2)                 # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    snaketutor.book.exercises.ExerciseError: too slow: ... in 0.6 s (at most 0.4 s): ...
    """
    try:
        sa = check_real("process_std", process_std, positive=True)
    except (TypeError, ValueError) as exc:
        raise ExerciseError(f"process_std must be a number > 0 [m/s^2]: {exc}") from None
    rise = _rise_time(sa)
    noise = steady_noise_std(0.1, sa, 0.01)
    if rise > TUNING_RISE_TIME + 1e-9:
        raise ExerciseError(f"too slow: with sigma_a = {num(sa)} m/s^2 the estimate covers 90 % "
                            f"of the step in {num(rise)} s (at most {num(TUNING_RISE_TIME)} s): "
                            "a larger sigma_a trusts the model's current less and the new "
                            "positions more")
    if noise > TUNING_NOISE_STD:
        raise ExerciseError(f"too noisy: with sigma_a = {num(sa)} m/s^2 the step is followed in "
                            f"{num(rise)} s, but the estimate's noise is {num(100 * noise)} cm/s "
                            f"(at most {num(100 * TUNING_NOISE_STD)} cm/s): a smaller sigma_a "
                            "averages over more positions")
    return CheckPassed(f"Tuned: sigma_a = {num(sa)} m/s^2 follows the step in {num(rise)} s with "
                       f"{num(100 * noise)} cm/s of noise on the estimate.")

