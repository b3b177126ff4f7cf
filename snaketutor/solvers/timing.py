"""Profiling by an injected timer: the mathematics of a solver never asks whether it is timed.

A solver wraps the few callables whose time it reports (a CasADi evaluation, a factorisation,
a triangular solve) once, with the timer it is handed: :data:`NULL_TIMER` hands every callable
back unchanged, so an untimed solve runs exactly the code it would without profiling;
a :class:`PartTimer` records each key's *exclusive* seconds (a wrapped call's time less that of
the wrapped calls inside it: an evaluation's assembly less its CasADi call).

References
----------
Used by :mod:`snaketutor.solvers.banded`, :mod:`snaketutor.solvers.ipm` and
:mod:`snaketutor.solvers.rti`; read through :meth:`snaketutor.solvers.base.Backend.profiling`.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Protocol

__all__ = ["Timer", "NullTimer", "NULL_TIMER", "PartTimer"]


class Timer(Protocol):
    """What a solver needs of a timer."""

    def wrap(self, key: str, fn: Callable) -> Callable: ...


class NullTimer:
    """The timer of an untimed solve: :meth:`wrap` returns ``fn`` itself."""

    def wrap(self, key: str, fn: Callable) -> Callable:
        return fn


NULL_TIMER = NullTimer()
"""The one untimed timer."""


class PartTimer:
    """Seconds per key, exclusive of the wrapped calls nested inside.

    You may read ``totals`` (key -> seconds since the last :meth:`take`).

    Examples
    --------
    >>> t = PartTimer()
    >>> inner = t.wrap("inner", lambda: None)
    >>> outer = t.wrap("outer", lambda: inner())
    >>> outer()
    >>> sorted(t.take())
    ['inner', 'outer']
    """

    def __init__(self, clock: Callable[[], float] = time.perf_counter):
        self.clock = clock
        self.totals: dict[str, float] = {}
        self._inner: list[float] = []

    def wrap(self, key: str, fn: Callable) -> Callable:
        clock, inner = self.clock, self._inner

        @functools.wraps(fn)
        def timed(*args, **kwargs):
            start = clock()
            inner.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                nested = inner.pop()
                elapsed = clock() - start
                self.totals[key] = self.totals.get(key, 0.0) + elapsed - nested
                if inner:
                    inner[-1] += elapsed

        return timed

    def take(self) -> dict[str, float]:
        """The seconds per key since the last call, and start again from zero."""
        out, self.totals = self.totals, {}
        return out
