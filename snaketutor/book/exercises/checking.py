"""What every self-check shares: the error, the success message, tolerances and helpers.

:class:`~snaketutor.book.exercises.ExerciseError` and
:class:`~snaketutor.book.exercises.CheckPassed` are handed on by
:mod:`snaketutor.book.exercises`; the rest is what the checks of its modules share: the
tolerances of every comparison (``RTOL``, ``ATOL``), numbers in messages (``num``,
``vec``), comparing (``close``), and a student's answer checked (``check_answer``,
``as_float_array``) and called (``ask``) so that whatever it raises is reported in
words.
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_callable

__all__ = []   # ExerciseError and CheckPassed are documented where they are shown: the package

RTOL = 1e-8   # relative tolerance of every comparison (answers are exact formulas)
ATOL = 1e-10  # absolute tolerance, for entries that are zero


class ExerciseError(AssertionError):
    """An exercise answer is wrong; the message says what is wrong, in words.

    A subclass of ``AssertionError``, so a failed check reads like a failed ``assert`` in a
    notebook and in pytest, but its message is always specific.
    """

    # the name the package shows (tracebacks, doctests, pickles): snaketutor.book.exercises.<class>
    __module__ = "snaketutor.book.exercises"


class CheckPassed(str):
    """The message of a passed check (a ``str`` that shows without quotes in a notebook).

    Examples
    --------
    >>> CheckPassed("Correct.")
    Correct.
    """

    # the name the package shows (tracebacks, doctests, pickles): snaketutor.book.exercises.<class>
    __module__ = "snaketutor.book.exercises"

    def __repr__(self) -> str:
        return str(self)


def num(value) -> str:
    """A number in 4 significant digits, without numpy's ``np.float64(...)`` wrapper."""
    value = float(value)
    if value == 0.0:
        return "0"
    return f"{value:.4g}"


def vec(values) -> str:
    return "(" + ", ".join(num(v) for v in np.ravel(values)) + ")"


def close(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=RTOL, atol=ATOL))


MAX_SAMPLES = 1000
"""The most sample points a check may try your function at."""


def check_answer(name: str, fn, form: str = "") -> None:
    """``fn`` must be a function (your answer); with ``form`` (e.g. ``"gain(q, r)"``) one that
    takes as many positional arguments, checked before it is ever called."""
    if not callable(fn) or isinstance(fn, type):
        raise TypeError(f"{name} must be a function (your answer), got {type(fn).__name__}")
    if form:
        n_args = form.count(",") + 1
        check_callable(name, fn, n_args, form)


def ask(fn, args, described: str):
    """Call the student's function; turn any exception into a message naming the call."""
    try:
        return fn(*args)
    except ExerciseError:
        raise
    except Exception as exc:  # the student's code may raise anything: report it in words
        raise ExerciseError(
            f"your function raised {type(exc).__name__}: {exc} -- when called as {described}"
        ) from exc


def as_float_array(value, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ExerciseError(
            f"{what} is not an array of numbers: got {type(value).__name__} {value!r:.80}"
        ) from None
    if not np.all(np.isfinite(arr)):
        raise ExerciseError(f"{what} contains nan or inf: {arr!r:.200}")
    return arr
