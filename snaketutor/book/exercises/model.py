"""Self-check of the integrator: one classical Runge-Kutta (RK4) step.

:func:`check_rk4_step` runs a student's ``step(f, q, u, dt)`` on a pendulum, a linear system and
the paper's kinematic model (3), recognises the usual slips (an Euler or a midpoint step, wrong
weights, stages with a full step, a forgotten ``q`` or ``dt``) and otherwise reports the order of
accuracy the step shows.

References
----------
Section 4 of the paper (RK4); :mod:`snaketutor.model`.
"""

from __future__ import annotations

import math

import numpy as np

from ..._validation import check_int
from ...model import kinematic_model, rk4_step
from .checking import (
    CheckPassed,
    ExerciseError,
    as_float_array,
    ask,
    check_answer,
    close,
    num,
    vec,
)

__all__ = ["check_rk4_step"]


def _rk_variants(f, q, u, dt):
    """The package's RK4 step and typical wrong versions of it."""
    k1 = f(q, u)
    k2 = f(q + 0.5 * dt * k1, u)
    k3 = f(q + 0.5 * dt * k2, u)
    k4 = f(q + dt * k3, u)
    right = rk4_step(f, q, u, dt)  # the package's step
    full2 = f(q + dt * k1, u)
    full3 = f(q + dt * full2, u)
    full4 = f(q + dt * full3, u)
    return right, {
        "you took an explicit Euler step q + dt f(q, u), not RK4: RK4 averages four slopes, "
        "(k1 + 2 k2 + 2 k3 + k4) / 6": q + dt * k1,
        "you took a midpoint (RK2) step q + dt k2, not RK4: add k3 and k4 and average "
        "(k1 + 2 k2 + 2 k3 + k4) / 6": q + dt * k2,
        "your weights are wrong: RK4 is q + dt/6 (k1 + 2 k2 + 2 k3 + k4), not the plain "
        "mean of the four slopes": q + dt / 4 * (k1 + k2 + k3 + k4),
        "your stages k2 and k3 use a full step: k2 = f(q + dt/2 k1), k3 = f(q + dt/2 k2), "
        "only k4 = f(q + dt k3) uses the full step":
            q + dt / 6 * (k1 + 2 * full2 + 2 * full3 + full4),
        "your k3 is evaluated with k1 instead of k2: k3 = f(q + dt/2 k2)":
            q + dt / 6 * (k1 + 2 * k2 + 2 * f(q + 0.5 * dt * k1, u)
                          + f(q + dt * f(q + 0.5 * dt * k1, u), u)),
        "you returned the increment dt/6 (k1 + 2 k2 + 2 k3 + k4) without adding q":
            dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
        "you forgot the step length dt in q+ = q + dt/6 (k1 + 2 k2 + 2 k3 + k4)":
            q + 1 / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
    }


def _rk_problems(rng):
    """(name, f, q, u) test problems: nonlinear, linear, and the paper's model (3)."""
    A = np.array([[0.0, 1.0, 0.0], [-2.0, -0.3, 0.5], [0.1, 0.0, -1.0]])
    B = np.array([[0.0], [1.0], [0.5]])
    current = (-0.2, 0.1)
    return [
        ("a pendulum with an input, q' = (q_2, -sin q_1 + u)",
         lambda q, u: np.array([q[1], -np.sin(q[0]) + u[0]]),
         rng.uniform(-1.0, 1.0, 2), np.array([0.3])),
        ("a linear system q' = A q + B u",
         lambda q, u: A @ q + B @ u, rng.uniform(-1.0, 1.0, 3), np.array([-0.4])),
        ("the kinematic model (3) with the paper's current",
         lambda q, u: kinematic_model(q, u, current),
         rng.uniform(-1.0, 1.0, 5), rng.uniform(-0.5, 0.5, 5)),
    ]


def check_rk4_step(fn, *, seed: int = 0) -> CheckPassed:
    """Check your classical Runge-Kutta step ``fn(f, q, u, dt) -> q+``.

    ``k1 = f(q, u)``, ``k2 = f(q + dt/2 k1, u)``, ``k3 = f(q + dt/2 k2, u)``,
    ``k4 = f(q + dt k3, u)``, ``q+ = q + dt/6 (k1 + 2 k2 + 2 k3 + k4)``, with ``u`` held
    constant over the step: the paper integrates (3) and discretises (11b) with it.

    Parameters
    ----------
    fn : callable
        Your step, called as ``fn(f, q, u, dt)`` with ``f(q, u)`` the right-hand side, ``q``
        and ``u`` numpy arrays and ``dt`` a float [s]; it returns the new state, an array of
        the shape of ``q``. It is checked on a pendulum, a linear system and the paper's
        kinematic model (3), with two step lengths each, and must not change ``q`` in place.
    seed : int, default 0
        Seed of the random initial states.

    Returns
    -------
    CheckPassed

    Raises
    ------
    ExerciseError
        Saying what is wrong: "you took an explicit Euler step", "a midpoint (RK2) step",
        "your weights are wrong", "your stages k2 and k3 use a full step", "you returned the
        increment ... without adding q", "your step changed q in place", or how far it is
        from RK4, with the order of accuracy it shows.

    References
    ----------
    Section 4 of the paper; :func:`snaketutor.model.rk4_step`.

    Examples
    --------
    >>> def rk4(f, q, u, dt):
    ...     k1 = f(q, u)
    ...     k2 = f(q + dt / 2 * k1, u)
    ...     k3 = f(q + dt / 2 * k2, u)
    ...     k4 = f(q + dt * k3, u)
    ...     return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    >>> check_rk4_step(rk4)
    Correct: your step agrees with RK4 on 3 problems with 2 step lengths each.
    >>> check_rk4_step(lambda f, q, u, dt: q + dt * f(q, u))
    Traceback (most recent call last):
    ...
    snaketutor.book.exercises.ExerciseError: you took an explicit Euler step q + dt f(q, u), ...
    """
    check_answer("fn", fn, "fn(f, q, u, dt)")
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
    problems = _rk_problems(rng)
    steps = (0.1, 0.05)
    for name, f, q, u in problems:
        for dt in steps:
            q_arg = q.copy()
            out = ask(fn, (f, q_arg, u.copy(), dt), f"fn(f, q, u, dt={num(dt)}) on {name}")
            if not np.array_equal(q_arg, q):
                raise ExerciseError(
                    f"your step changed q in place (on {name}): return a new array, e.g. "
                    f"q + dt / 6 * (...), instead of updating q with +="
                )
            got = as_float_array(out, "your new state")
            if got.shape != q.shape:
                raise ExerciseError(
                    f"your step returned shape {got.shape}, expected {q.shape} (that of q), "
                    f"on {name}"
                )
            right, wrong = _rk_variants(f, q, u, dt)
            if close(got, right):
                continue
            for message, w in wrong.items():
                if close(got, w):
                    raise ExerciseError(f"{message} (seen on {name}, dt = {num(dt)})")
            order = _observed_order(fn, f, q, u)
            raise ExerciseError(
                f"your step differs from RK4 on {name} with dt = {num(dt)}: expected "
                f"{vec(right)}, got {vec(got)}" + (
                    f"; its local error shrinks like dt^{order + 1:.2g} when dt is halved, "
                    f"that of a method of order {order:.2g} (RK4 has order 4)"
                    if order is not None else "")
            )
    return CheckPassed(
        f"Correct: your step agrees with RK4 on {len(problems)} problems with {len(steps)} "
        f"step lengths each."
    )


def _observed_order(fn, f, q, u) -> float | None:
    """Order p of the student's step from its local errors at dt and dt/2 (error ~ dt^(p+1))."""
    errors = []
    for dt in (0.2, 0.1):
        exact = q
        for _ in range(200):  # the package's RK4 with 200 sub-steps as the exact solution
            exact = rk4_step(f, exact, u, dt / 200)
        try:
            got = np.asarray(fn(f, q.copy(), u.copy(), dt), dtype=float)
        except Exception:  # noqa: BLE001 - only an estimate for the message
            return None
        if got.shape != q.shape:
            return None
        errors.append(float(np.linalg.norm(got - exact)))
    if errors[1] <= 0 or errors[0] <= 0:
        return None
    return math.log2(errors[0] / errors[1]) - 1.0
