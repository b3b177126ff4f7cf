"""Self-check of the distance between a point and a segment (beyond the paper: obstacles).

:func:`check_segment_distance` runs a student's ``distance(a, b, c)`` on seeded segments and
points against :func:`snaketutor.obstacles.segment_distance_squared` and recognises the usual
slips: the distance to the infinite line through the segment (no clamping of the foot point),
to the nearer end point only, to the midpoint, or the squared distance.

References
----------
Fig. 1 of the paper; :mod:`snaketutor.obstacles`.
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_int
from ...obstacles import segment_distance_squared
from .checking import CheckPassed, ExerciseError, ask, check_answer, num, vec

__all__ = ["check_segment_distance"]


def _variants(a, b, c):
    """The right distance and typical wrong ones."""
    d = b - a
    L2 = float(d @ d)
    right = float(np.sqrt(segment_distance_squared(*a, *b, *c, L2)))
    t = float((c - a) @ d / L2)
    foot = a + t * d
    return right, {
        "you measured the distance to the infinite line through the segment: clamp the foot "
        "point's parameter t = (c - a).(b - a) / |b - a|^2 to [0, 1]":
            float(np.linalg.norm(c - foot)),
        "you measured the distance to the nearer end point only: the closest point can lie "
        "between the ends": float(min(np.linalg.norm(c - a), np.linalg.norm(c - b))),
        "you measured the distance to the midpoint (the link centre (4)), not to the whole "
        "segment": float(np.linalg.norm(c - (a + b) / 2)),
        "you returned the squared distance: take its square root":
            float(segment_distance_squared(*a, *b, *c, L2)),
    }


def check_segment_distance(fn, *, seed: int = 0) -> CheckPassed:
    """Check your ``fn(a, b, c)``: the distance [m] from the point ``c`` to the segment from
    ``a`` to ``b`` (each a numpy array of shape (2,)).

    Parameters
    ----------
    fn : callable
        Your distance, called as ``fn(a, b, c)``; returns a float.
    seed : int, default 0
        Seed of the random segments and points.

    Returns
    -------
    CheckPassed

    Raises
    ------
    ExerciseError
        Saying what is wrong ("you measured the distance to the infinite line ...", "... to the
        nearer end point only", "... to the midpoint", "you returned the squared distance"),
        or at which segment and point your value differs.

    Examples
    --------
    >>> import numpy as np
    >>> def distance(a, b, c):
    ...     t = np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    ...     return float(np.linalg.norm(c - (a + t * (b - a))))
    >>> check_segment_distance(distance)
    Correct: your distance agrees with the exact one at 12 segments and points.
    """
    check_answer("fn", fn, "fn(a, b, c)")
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
    for k in range(12):
        a, b = rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.0, 1.0, 2)
        # every third point beyond an end, the others beside the segment
        s = (1.6 if k % 3 == 0 else 0.5) + rng.uniform(-0.3, 0.3)
        c = a + s * (b - a) + rng.uniform(-0.5, 0.5) * np.array([-(b - a)[1], (b - a)[0]])
        described = f"fn(a={vec(a)}, b={vec(b)}, c={vec(c)})"
        got = ask(fn, (a.copy(), b.copy(), c.copy()), described)
        try:
            got = float(got)
        except (TypeError, ValueError):
            raise ExerciseError(f"{described} returned {got!r}, not a number") from None
        right, wrong = _variants(a, b, c)
        if abs(got - right) <= 1e-9 * max(1.0, right):
            continue
        for message, value in wrong.items():
            if abs(got - value) <= 1e-9 * max(1.0, abs(value)):
                raise ExerciseError(f"{message} (at {described}: yours {num(got)}, the exact "
                                    f"distance {num(right)})")
        raise ExerciseError(f"{described} returned {num(got)}; the exact distance is "
                            f"{num(right)}")
    return CheckPassed("Correct: your distance agrees with the exact one at 12 segments and "
                       "points.")
