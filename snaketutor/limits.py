"""Bounds on the work one call may ask for: links, horizon steps, closed-loop samples,
obstacles, obstacle files, random walks, grids.

A typo such as ``duration=3e7``, ``n_links=100000`` or ``dt=1e-9`` would otherwise ask for
hours of computing or for more memory than the machine has. Every public function whose time
or memory grows with a number it is given checks that number here, before any work starts,
and refuses a larger one with an error that names the argument, its value and the limit:

>>> from snaketutor.mpc_settings import MPCSettings
>>> MPCSettings(n_links=100000)
Traceback (most recent call last):
...
ValueError: n_links = 100000 is beyond the limit max_links = 20 (snaketutor.limits.Limits); ...

The defaults are generous for teaching (the paper's problem is 6 links, 20 horizon steps and
150 samples) and each field's docstring says what its largest value costs on a 2-core
machine. A larger value is allowed on request, three ways:

- per call, with the keyword ``limits=`` of :class:`snaketutor.mpc.ShapeMPC`,
  :func:`snaketutor.simulation.simulate`, :class:`snaketutor.currents.RandomWalkCurrent` and
  :func:`snaketutor.obstacles.load_obstacles`: ``simulate(mpc, duration=5000.0,
  limits=Limits(max_samples=60_000))``;
- for a block of code, with :func:`override`: ``with override(max_links=40): ...``;
- for a whole process (a script, a notebook's kernel), with the environment variable
  ``SNAKETUTOR_LIMITS``, e.g. ``SNAKETUTOR_LIMITS="max_links=40,max_samples=60000"``; the
  command line also takes ``--limit max_links=40``.

The active limits are :func:`active_limits`: the innermost :func:`override`, else the
environment variable's, else :data:`DEFAULT_LIMITS`. No module-level switch is flipped:
:func:`override` sets a context variable for its block only (threads and asyncio tasks that
start inside the block inherit it).
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import numbers
import os
from dataclasses import dataclass

__all__ = ["Limits", "DEFAULT_LIMITS", "ENVIRONMENT_VARIABLE", "active_limits", "override",
           "using", "limits_from_text"]

ENVIRONMENT_VARIABLE = "SNAKETUTOR_LIMITS"
"""The environment variable of the process-wide limits: ``name=value`` pairs, comma
separated (``max_links=40,max_samples=60000``); the other fields keep their defaults."""


@dataclass(frozen=True)
class Limits:
    """The largest work one call may ask for. Every field is a positive integer, validated at
    construction (an error names the field).

    The costs quoted were measured on the 2-core machine this book is built on (CasADi 3.8,
    the default ``"ipm"`` back-end without JIT, other jobs running): they say what the largest
    allowed value asks for, not how fast the code is.
    """

    max_links: int = 20
    """N, the number of links of an MPC, a plant, a dynamic model or a derivation (also
    ``n_links`` of :func:`snaketutor.kinematics.k_matrix` and the symbolic derivations). The
    paper has 6.
    At 20 links and 20 horizon steps ``ShapeMPC`` builds in about 4 s and one warm solve takes
    about 0.05 s; at 50 links the build took 66 s and 1.3 GB."""

    max_horizon_steps: int = 100
    """M = T / delta, the number of intervals of the MPC's horizon (the paper's largest is 25:
    T = 2.5 s at delta = 0.1 s). At 100 steps and 20 links (the largest allowed problem)
    ``ShapeMPC`` builds in about 22 s, takes 0.75 GB, and one warm solve about 0.5 s."""

    max_samples: int = 10_000
    """K = duration / delta, the samples of one closed loop (:func:`snaketutor.simulation.simulate`,
    :meth:`snaketutor.loop.ClosedLoop.run`, the studies). The paper runs 150. At the paper's
    problem 10 000 samples take about a minute; the run keeps every sample's plan, about
    9 kB a sample there and 130 kB at the largest allowed problem (1.3 GB for 10 000)."""

    max_obstacles: int = 50
    """The discs of one obstacle field (the book's fields have 4). 50 discs at the paper's
    problem: the build takes about 6 s and 0.45 GB, a warm solve about 0.2 s."""

    max_obstacle_rows: int = 6_000
    """Obstacle constraints of one OCP: discs x links x horizon steps (the paper's problem with
    50 discs has 6 000). Each is a row of the interior point's Newton system: at 12 000 (12
    links, 50 discs) the build took 17 s and 1.3 GB, a warm solve 1.5 s."""

    max_obstacle_file_bytes: int = 1_000_000
    """The size of an obstacle file (:func:`snaketutor.obstacles.load_obstacles`) [bytes],
    checked before it is read: 50 discs take about 2 kB of JSON."""

    max_random_walk_steps: int = 1_000_000
    """The intervals ``duration / dt`` of a :class:`snaketutor.currents.RandomWalkCurrent`,
    all drawn at construction: 10^6 take 32 MB and about 0.1 s."""

    max_integration_steps: int = 1_000_000
    """Time steps of an open-loop integration (``duration / dt`` of
    :func:`snaketutor.guidance.integral_curve` and of the figures that draw one): 10^6 RK4
    steps of the guidance field take about a minute."""

    max_explorer_steps: int = 20_000
    """RK4 steps of a kernel-free explorer's curves, all its paths together
    (:func:`snaketutor.book.guidance.guidance_static_explorer`; a step advances every case of
    a path at once, and a curve RK4 is not stable for is integrated again at shorter steps,
    which count too). One step took about a millisecond here (4 ms on a machine shared by
    three processes), so 20 000 take about 20 s; the book's explorer takes 2 400."""

    max_solver_iterations: int = 10_000
    """The iteration limits of :class:`snaketutor.solvers.SolverOptions` (``max_iter``,
    ``ipm_max_iter``, ``qp_max_iter``): ipopt's own default is 3 000; one iteration at the
    paper's problem takes about 0.2 ms, at the largest allowed problem some 20 ms (200 s for
    10 000)."""

    max_grid_points: int = 1_000_000
    """Points of one sampling grid: a ``resolution`` squared (potential and field figures,
    :func:`snaketutor.paths.distance_to_path`), the ``samples`` x ``scan`` of
    :func:`snaketutor.shape_metrics.link_areas`, a progress bar's ``width``, an animation's
    frames. 10^6 points of a potential take about 0.1 s and 50 MB."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise TypeError(f"{f.name} must be a whole number, got {value!r} "
                                f"({type(value).__name__})")
            if value < 1:
                raise ValueError(f"{f.name} must be >= 1, got {value}")
            object.__setattr__(self, f.name, int(value))

    def replace(self, **changes) -> Limits:
        """These limits with some fields changed (unknown names are refused by name)."""
        unknown = set(changes) - set(self.field_names())
        if unknown:
            raise TypeError(f"unknown limit(s) {sorted(unknown)}; the limits are "
                            f"{list(self.field_names())}")
        return dataclasses.replace(self, **changes)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names of the limits, in order."""
        return tuple(f.name for f in dataclasses.fields(cls))


DEFAULT_LIMITS = Limits()
"""The limits that hold unless overridden."""

_ACTIVE: contextvars.ContextVar[Limits | None] = contextvars.ContextVar("snaketutor_limits",
                                                                         default=None)


def limits_from_text(text: str, source: str = ENVIRONMENT_VARIABLE,
                     base: Limits = DEFAULT_LIMITS) -> Limits:
    """``"max_links=40,max_samples=60000"`` as :class:`Limits` (the other fields from
    ``base``); an error names ``source`` and the entry it cannot read."""
    if not isinstance(source, str):
        raise TypeError(f"source must be text (what the limits are read from), got "
                        f"{type(source).__name__}")
    if not isinstance(base, Limits):
        raise TypeError(f"base must be a snaketutor.limits.Limits, got {type(base).__name__}")
    if not isinstance(text, str):
        raise TypeError(f"{source} (text) must be text name=value,..., got "
                        f"{type(text).__name__}")
    changes = {}
    for entry in (e.strip() for e in text.split(",")):
        if not entry:
            continue
        name, sep, value = (part.strip() for part in entry.partition("="))
        if not sep or name not in Limits.field_names():
            raise ValueError(f"{source}: {entry!r} is not name=value with a name of "
                             f"{list(Limits.field_names())}")
        try:
            number = int(value.replace("_", ""))
        except ValueError:
            raise ValueError(f"{source}: {name} must be a whole number, got {value!r}") from None
        changes[name] = number
    try:
        return base.replace(**changes)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: {exc}") from None


def active_limits() -> Limits:
    """The limits in force here: the innermost :func:`override`, else those of the
    environment variable ``SNAKETUTOR_LIMITS``, else :data:`DEFAULT_LIMITS`."""
    limits = _ACTIVE.get()
    if limits is not None:
        return limits
    text = os.environ.get(ENVIRONMENT_VARIABLE, "")
    return limits_from_text(text) if text.strip() else DEFAULT_LIMITS


def override(limits: Limits | None = None, **changes) -> contextlib.AbstractContextManager:
    """Run a block with other limits: ``with override(max_samples=60_000): ...``.

    Parameters
    ----------
    limits : Limits, optional
        The limits to start from; default the active ones.
    **changes
        Fields of :class:`Limits` to change.

    Both are checked at once, before the block.
    """
    if limits is not None and not isinstance(limits, Limits):
        raise TypeError(f"limits must be a snaketutor.limits.Limits, got "
                        f"{type(limits).__name__}")
    base = active_limits() if limits is None else limits
    return _block(base.replace(**changes) if changes else base)


@contextlib.contextmanager
def _block(limits: Limits):
    token = _ACTIVE.set(limits)
    try:
        yield limits
    finally:
        _ACTIVE.reset(token)


def using(limits) -> contextlib.AbstractContextManager:
    """The block of a call's ``limits=`` keyword: :func:`override` with ``limits`` (a
    :class:`Limits`), or nothing changed when it is None."""
    if limits is None:
        return contextlib.nullcontext()
    if not isinstance(limits, Limits):
        raise TypeError(f"limits must be None or a snaketutor.limits.Limits, got "
                        f"{type(limits).__name__}")
    return override(limits)
