"""The back-end protocol: what a controller hands a solver, what the solver hands back, and
how it says how the solve went.

Every back-end solves a :class:`~snaketutor.ocp.problem.StageOCP` (the paper's OCP (11)-(13) is one,
:func:`snaketutor.ocp.shape.shape_ocp`; a back-end never imports the model). A back-end

- is built once, as ``Backend(problem, options, name=..., jit=...)`` from the problem and its
  numerical options (:class:`~snaketutor.solvers.SolverOptions`), by the registry;
- solves a :class:`SolveRequest` (the measured state (11e), the parameter vector, e.g. the
  current estimate of (11b), a start for the iterations and, for a warm start, the previous
  solve's multipliers) and returns a :class:`Solution`;
- says how the solve went in a :class:`SolveStatus`: success, the algorithm that produced the
  iterate, its own return code, a sentence in words, iterations, wall time, the attempt that a
  fallback replaced, and (when profiling) the time of each part of the solve.

The registry (:class:`Registry`) declares what each back-end needs of a problem (capability
flags), which constraint groups it handles, and which helper makes its first (cold) solve and
takes over a solve it does not finish: that policy lives in one place, :class:`Staged`.
Multipliers are read by constraint group (:meth:`Multipliers.lower`). Nothing travels as a
string another module must parse back.

References
----------
(11)-(13) in the paper.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from .._jit import compiler_available
from .._validation import check_flag, check_text
from ..ocp import StageOCP
from .timing import NULL_TIMER, PartTimer

__all__ = ["SolveStatus", "SolveRequest", "Solution", "Multipliers", "NLPMultipliers",
           "LimitMultipliers", "Backend", "BackendSpec", "Registry", "Staged", "TimingPart",
           "EVALUATION", "SOLVER", "PYTHON", "check_problem"]


def check_problem(problem, options) -> None:
    """What every back-end is built from, checked before anything is built: ``problem``, a
    :class:`~snaketutor.ocp.problem.StageOCP` (``ShapeMPC(...).ocp``), and ``options``, its
    :class:`~snaketutor.solvers.SolverOptions` (``ShapeMPC(...).settings.solver_options``)."""
    if not isinstance(problem, StageOCP):
        raise TypeError(f"problem must be a StageOCP (snaketutor.ocp; ShapeMPC(...).ocp), got "
                        f"{type(problem).__name__}")
    if isinstance(options, type) or not callable(getattr(type(options), "field_names", None)) \
            or not hasattr(options, "tol"):
        raise TypeError(f"options must be a SolverOptions (snaketutor.solvers), got "
                        f"{type(options).__name__}")


@dataclass(frozen=True)
class SolveStatus:
    """How one solve went.

    Attributes
    ----------
    success : bool
        The returned iterate is a plan to apply (converged, or for the real-time iteration its
        QP solved).
    solver : str
        The algorithm that produced the returned iterate: ``"ipm"`` (the structured interior
        point), ``"ipopt"``, ``"fatrop"``, ``"sqpmethod"``, ``"rti"``, ...
    code : str
        That algorithm's own return code, as it gives it (ipopt's ``"Solve_Succeeded"``, the
        structured interior point's ``"converged"``, ...).
    message : str
        What happened, in words.
    iterations : int
        Iterations of ``solver`` (-1 where it does not say).
    solve_time : float
        [s] wall time of the back-end's whole solve (a replaced attempt included).
    fallback_from : SolveStatus or None
        The attempt that did not finish and was handed over to ``solver``; None when the first
        attempt's iterate is returned.
    timings : mapping of str to float
        [s] per part of the solve, keys as the back-end's
        ``timing_parts``; filled inside
        :meth:`~snaketutor.solvers.base.Backend.profiling` (and by the nlpsol back-ends
        always, from the solver's own statistics).
    """

    success: bool
    solver: str
    code: str
    message: str
    iterations: int
    solve_time: float
    fallback_from: SolveStatus | None = None
    timings: Mapping[str, float] = field(default_factory=dict)

    @property
    def fallback(self) -> bool:
        """True when a fallback solver replaced the first attempt."""
        return self.fallback_from is not None


class Multipliers:
    """A solve's multipliers, read by constraint group (subclasses hold the back-end's own
    vectors, handed back unchanged to warm-start the next solve).

    ``lower(name)`` and ``upper(name)``: the multipliers (>= 0) of group ``name``'s lower and
    upper bounds, shape (stages, rows), through the ``layout`` of the back-end that made them
    (a :class:`~snaketutor.ocp.transcription.Transcription` or a
    :class:`~snaketutor.solvers.banded.BandedOCP`).
    """

    layout: object

    def _pair(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def lower(self, name: str) -> np.ndarray:
        """The lower bounds' multipliers (>= 0) of group ``name``, shape (stages, rows)."""
        return self._checked_pair(name)[0]

    def upper(self, name: str) -> np.ndarray:
        """The upper bounds' multipliers (>= 0) of group ``name``, shape (stages, rows)."""
        return self._checked_pair(name)[1]

    def _checked_pair(self, name) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_pair` of ``name``, a group's name (text); an unknown one is a ValueError
        that lists the groups."""
        check_text("name", name)
        try:
            return self._pair(name)
        except KeyError as err:
            raise ValueError(f"name must name a constraint group: {err.args[0]}") from None

    def _need_layout(self):
        if self.layout is None:
            raise ValueError("these multipliers carry no layout: they cannot be read by group")


@dataclass(frozen=True)
class NLPMultipliers(Multipliers):
    """The multipliers of an nlpsol solve (ipopt, fatrop, sqpmethod): of the constraints ``g``
    and of the simple bounds on the variables, in a
    :class:`~snaketutor.ocp.transcription.Transcription`'s
    layout (CasADi's sign: > 0 where an upper bound is active)."""

    lam_g: np.ndarray
    lam_x: np.ndarray
    layout: object = field(default=None, repr=False, compare=False)

    def _pair(self, name):
        self._need_layout()
        lam = self.layout.group_multipliers(self.lam_g, self.lam_x, name)
        return np.maximum(-lam, 0.0), np.maximum(lam, 0.0)


@dataclass(frozen=True)
class LimitMultipliers(Multipliers):
    """The multipliers ``z >= 0`` of the structured interior point's rows: its limits
    ``G x + h >= 0`` (the lower limits first, then the upper ones), then the nonlinear rows
    (:class:`~snaketutor.solvers.banded.BandedOCP`)."""

    z: np.ndarray
    layout: object = field(default=None, repr=False, compare=False)

    def _pair(self, name):
        self._need_layout()
        return self.layout.group_multipliers(self.z, name)


@dataclass(frozen=True)
class SolveRequest:
    """What a back-end is asked to solve.

    Attributes
    ----------
    x0 : ndarray, shape (nx,)
        The measured state, (11e).
    p : ndarray, shape (np,)
        The parameter vector (the problem's blocks in order: the current estimate V_c_hat of
        (11b) [m/s], with obstacles the margin's tightening [m]):
        :meth:`~snaketutor.ocp.problem.StageOCP.parameter_vector`.
    x_guess, u_guess : ndarray, shapes (M+1, nx) and (M, nu)
        The start of the iterations: the previous plan shifted by one sample (a warm solve) or
        :attr:`cold_guess`.
    multipliers : Multipliers or None
        The previous solve's multipliers, for a warm start; None asks for a cold solve.
    cold_guess : (ndarray, ndarray)
        The guess of a cold solve, for a back-end that starts cold or falls back to a cold
        solver.
    """

    x0: np.ndarray
    p: np.ndarray
    x_guess: np.ndarray
    u_guess: np.ndarray
    multipliers: Multipliers | None
    cold_guess: tuple

    @property
    def warm(self) -> bool:
        """Whether the previous solve's multipliers are handed in."""
        return self.multipliers is not None


@dataclass
class Solution:
    """What a back-end returns: its (last) iterate, the cost there, how the solve went and the
    multipliers that warm-start the next solve."""

    x: np.ndarray                 # (M+1, nx)
    u: np.ndarray                 # (M, nu)
    cost: float
    status: SolveStatus
    multipliers: Multipliers | None = None


#: A kind of work in a solve: evaluating the problem's CasADi functions.
EVALUATION = "function evaluation"
#: A kind of work in a solve: the solver's own work and its linear algebra.
SOLVER = "solver and linear algebra"
#: A kind of work in a solve: Python and numpy around the rest.
PYTHON = "Python and numpy"


@dataclass(frozen=True)
class TimingPart:
    """What one key of :attr:`SolveStatus.timings` measures: a label and a kind
    (:data:`EVALUATION`, :data:`SOLVER` or :data:`PYTHON`)."""

    label: str
    kind: str


class Backend(ABC):
    """A solver of a :class:`~snaketutor.ocp.problem.StageOCP`. Subclasses implement :meth:`solve`.

    You may read the following attributes:

    - ``name``: the registry name it was built under (:data:`snaketutor.solvers.BACKENDS`);
    - ``problem``: the :class:`~snaketutor.ocp.problem.StageOCP` it solves;
    - ``options``: its :class:`~snaketutor.solvers.SolverOptions`;
    - :attr:`jit`: whether compiled code is in use;
    - ``fallbacks``: how many solves were handed to a fallback solver;
    - :attr:`view`: the form of the problem it iterates on (a
      :class:`~snaketutor.ocp.transcription.Transcription`, a
      :class:`~snaketutor.solvers.banded.BandedOCP`,
      CasADi's Opti);
    - ``timing_parts`` and :attr:`timing_rest`: what the keys of ``status.timings``
      measure, and what the rest of a solve's time is.

    Profiling is one documented hook, :meth:`profiling`: inside it the statuses carry the
    time of each part of the solve, measured by an injected timer (:attr:`timer`). Nothing
    outside a back-end touches its internals.
    """

    #: What each key of ``SolveStatus.timings`` measures (set by each back-end).
    timing_parts: Mapping[str, TimingPart] = {}
    #: What the rest of the solve's time (``solve_time`` less the parts) is.
    timing_rest: TimingPart = TimingPart("the solver's own work", SOLVER)

    def __init__(self, problem, options, *, name: str, jit: bool = False):
        check_problem(problem, options)
        self.name = check_text("name", name)
        self.problem = problem
        self.options = options
        self._jit = bool(jit)
        self._profiling = False
        self._part_timer = PartTimer()
        self.fallbacks = 0

    @property
    def view(self):
        """The form of the problem this back-end iterates on (None where it is CasADi's own)."""
        return None

    @property
    def timer(self):
        """The timer of the solve under way: a :class:`~snaketutor.solvers.timing.PartTimer`
        inside :meth:`profiling`, :data:`~snaketutor.solvers.timing.NULL_TIMER` outside."""
        return self._part_timer if self._profiling else NULL_TIMER

    def take_timings(self) -> dict:
        """The parts' seconds measured by :attr:`timer` since the last call ({} outside
        :meth:`profiling`)."""
        return self._part_timer.take() if self._profiling else {}

    @property
    def jit(self) -> bool:
        """Whether this back-end's functions run as compiled code."""
        return self._jit

    @property
    def profiling_on(self) -> bool:
        """Whether the statuses currently carry the parts' timings (see :meth:`profiling`)."""
        return self._profiling

    @contextlib.contextmanager
    def profiling(self) -> Iterator[Backend]:
        """Within the block, every solve's ``status.timings`` holds the seconds of each part
        (``timing_parts``). The measurements cost a few microseconds per solve."""
        before, self._profiling = self._profiling, True
        try:
            yield self
        finally:
            self._profiling = before

    @abstractmethod
    def solve(self, request: SolveRequest) -> Solution:
        """Solve the OCP for ``request``; never raise for a solver failure: report it in the
        returned status (``success=False``, with the last iterate)."""


@dataclass(frozen=True)
class BackendSpec:
    """One entry of the registry: how to build a back-end and what it is.

    Attributes
    ----------
    name : str
    factory : callable
        ``factory(problem, options, name=, jit=, **preset)`` returns the :class:`Backend`.
    description : str
        One line for tables and error messages.
    jit_default : bool
        Compiled by default (``jit=None``) where a compiler works: back-ends whose compiled
        code is small (one stage, mapped), about a second to compile.
    compiles : bool
        False for back-ends that are never compiled (CasADi Opti).
    converged : bool
        False for the real-time iteration (one QP per sample, not the optimum of (11)).
    preset : mapping
        Fixed keyword arguments of the factory (e.g. the QP solver of ``"rti-hpipm"``).
    options : tuple of Option
        The numerical options it declares (:mod:`snaketutor.solvers.options`).
    requires : frozenset of str
        The problem's capability flags it needs (:class:`~snaketutor.ocp.problem.Capabilities`).
    nonlinear : bool
        Whether it solves nonlinear constraint groups (beyond the paper: the obstacles).
    cold_start : str or None
        The helper (:meth:`Registry.register_helper`) that makes the first, cold solve of a
        run (the back-ends that warm-start from a converged plan).
    fallback : str or None
        The helper that takes over a solve this back-end does not finish.
    """

    name: str
    factory: Callable[..., Backend]
    description: str
    jit_default: bool = False
    compiles: bool = True
    converged: bool = True
    preset: Mapping = field(default_factory=dict)
    options: tuple = ()
    requires: frozenset = frozenset()
    nonlinear: bool = False
    cold_start: str | None = None
    fallback: str | None = None

    @property
    def obstacles(self) -> bool:
        """Whether it solves the OCP with obstacle constraints (a nonlinear group)."""
        return self.nonlinear

    def resolve_jit(self, jit: bool | None) -> bool:
        """Whether to compile: ``True``/``False`` as asked (never for a back-end that does not
        compile), ``None`` as :attr:`jit_default` where a compiler works."""
        if jit is not None and not isinstance(jit, bool):
            raise TypeError(f"jit must be True, False or None (automatic), got {jit!r}")
        if not self.compiles:
            return False
        if jit is None:
            return self.jit_default and compiler_available()
        return jit

    def refusal(self, problem) -> str | None:
        """Why this back-end cannot solve ``problem``, in words; None when it can."""
        missing = [flag for flag in sorted(self.requires)
                   if not getattr(problem.capabilities, flag)]
        if missing:
            return (f"solver {self.name!r} needs {' and '.join(missing)} "
                    f"({'; '.join(_FLAG_WORDS[f] for f in missing)}), which {problem.name} "
                    "does not have")
        nonlinear = [g for g in problem.groups if not g.linear and g.kind != "input"]
        if nonlinear and not self.nonlinear:
            words = ", ".join(g.words or g.name for g in nonlinear)
            return f"solver {self.name!r} does not handle {words}"
        return None


_FLAG_WORDS = {
    "linear_exact_dynamics": "dynamics that are linear and exact over an interval",
    "eliminable_inputs": "inputs that can be solved from the dynamics",
    "least_squares": "a cost that is a sum of squares",
}


class Staged(Backend):
    """A back-end with its declared cold start and fallback (the registry builds it): the one
    place that policy lives.

    A request without multipliers (the first of a run) goes to ``cold``; otherwise
    ``primary`` solves it, and a solve it does not finish is handed to ``fallback`` (from the
    same guess): ``fallbacks`` counts those, and the returned status's ``fallback_from`` holds
    the primary's attempt. Everything else (``jit``, ``view``, ``timing_parts``,
    :meth:`profiling`) is the primary's.
    """

    def __init__(self, primary: Backend, *, cold: Backend | None = None,
                 fallback: Backend | None = None):
        super().__init__(primary.problem, primary.options, name=primary.name, jit=primary.jit)
        self.primary, self.cold, self.fallback = primary, cold, fallback
        self.timing_parts, self.timing_rest = primary.timing_parts, primary.timing_rest

    @property
    def jit(self) -> bool:
        return self.primary.jit

    @property
    def view(self):
        return self.primary.view

    @contextlib.contextmanager
    def profiling(self):
        with self.primary.profiling():
            yield self

    @property
    def profiling_on(self) -> bool:
        return self.primary.profiling_on

    def solve(self, request: SolveRequest) -> Solution:
        if not request.warm and self.cold is not None:
            return self.cold.solve(request)
        start = time.perf_counter()
        sol = self.primary.solve(request)
        if sol.status.success or self.fallback is None:
            return sol
        self.fallbacks += 1
        attempt = sol.status
        sol = self.fallback.solve(request)
        sol.status = dataclasses.replace(sol.status, solve_time=time.perf_counter() - start,
                                         fallback_from=attempt)
        return sol


class Registry(Mapping):
    """The back-ends by name: ``name -> BackendSpec``. One :meth:`register` line adds one.

    A read-only mapping (``name in BACKENDS``, ``sorted(BACKENDS)``,
    ``BACKENDS["ipm"].description``) with :meth:`build`, the one place a back-end is made.
    Helpers (:meth:`register_helper`: a cold ipopt solve) are built only as another back-end's
    cold start or fallback and are not names a user picks.
    """

    def __init__(self):
        self._specs: dict[str, BackendSpec] = {}
        self._helpers: dict[str, BackendSpec] = {}

    def register(self, name: str, factory: Callable[..., Backend], description: str,
                 **kwargs) -> BackendSpec:
        """Add a back-end; ``kwargs`` are the other fields of :class:`BackendSpec`."""
        if not isinstance(name, str) or not name:
            raise TypeError(f"name must be a non-empty string, got {name!r}")
        if name in self._specs or name in self._helpers:
            raise ValueError(f"a back-end named {name!r} is registered already")
        spec = BackendSpec(name, factory, description, **kwargs)
        for helper in (spec.cold_start, spec.fallback):
            if helper is not None and helper not in self._helpers:
                raise ValueError(f"back-end {name!r} names the helper {helper!r}, which is not "
                                 f"registered (register_helper first)")
        self._specs[name] = spec
        return spec

    def register_helper(self, name: str, factory: Callable[..., Backend], description: str,
                        **kwargs) -> BackendSpec:
        """Add a helper: a back-end that only serves as another's cold start or fallback."""
        if name in self._specs or name in self._helpers:
            raise ValueError(f"a back-end named {name!r} is registered already")
        spec = BackendSpec(name, factory, description, **kwargs)
        self._helpers[name] = spec
        return spec

    def __getitem__(self, name: str) -> BackendSpec:
        try:
            return self._specs[name]
        except KeyError:
            raise KeyError(f"no back-end named {name!r}; the back-ends are "
                           f"{sorted(self._specs)}") from None

    def __iter__(self):
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def names(self, *, converged: bool | None = None, obstacles: bool | None = None,
              compiles: bool | None = None) -> tuple[str, ...]:
        """The back-ends' names in registration order, optionally only those that converge,
        handle obstacles or compile (``True``) or those that do not (``False``)."""
        flags = {"converged": converged, "obstacles": obstacles, "compiles": compiles}
        for key, value in flags.items():
            if value is not None:
                check_flag(key, value)
        out = []
        for name, spec in self._specs.items():
            if converged is not None and spec.converged != converged:
                continue
            if obstacles is not None and spec.obstacles != obstacles:
                continue
            if compiles is not None and spec.compiles != compiles:
                continue
            out.append(name)
        return tuple(out)

    def option_groups(self) -> list[tuple]:
        """Every back-end's and helper's declared options, in registration order."""
        return [spec.options for spec in (*self._specs.values(), *self._helpers.values())]

    def check(self, name, what: str = "solver", problem=None) -> BackendSpec:
        """The spec of ``name``, or a ValueError naming ``what`` and the accepted names; with
        ``problem``, also a ValueError when the back-end cannot solve it (saying which can)."""
        check_text("what", what)
        if not isinstance(name, str) or name not in self._specs:
            raise ValueError(f"{what} must be one of {sorted(self._specs)}, got {name!r}")
        spec = self._specs[name]
        if problem is not None:
            if not isinstance(problem, StageOCP):
                raise TypeError(f"problem must be None or a StageOCP (snaketutor.ocp; "
                                f"ShapeMPC(...).ocp), got {type(problem).__name__}")
            why = spec.refusal(problem)
            if why is not None:
                able = sorted(k for k, v in self._specs.items() if v.refusal(problem) is None)
                raise ValueError(f"{why}; for this problem use one of {able}")
        return spec

    def build(self, name: str, problem, options, jit: bool | None = None) -> Backend:
        """Build the back-end ``name`` for ``problem`` (a StageOCP) with ``options`` (its
        SolverOptions), wrapped with its declared cold start and fallback."""
        check_problem(problem, options)
        spec = self.check(name, problem=problem)
        backend = spec.factory(problem, options, name=name, jit=spec.resolve_jit(jit),
                               **spec.preset)
        if spec.cold_start is None and spec.fallback is None:
            return backend
        helpers = {}
        for helper in {spec.cold_start, spec.fallback} - {None}:
            h = self._helpers[helper]
            helpers[helper] = h.factory(problem, options, name=helper,
                                        jit=h.resolve_jit(False), **h.preset)
        return Staged(backend, cold=helpers.get(spec.cold_start),
                      fallback=helpers.get(spec.fallback))
