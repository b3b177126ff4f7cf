"""The back-end protocol: what :class:`~snaketutor.mpc.ShapeMPC` hands a solver, what the
solver hands back, and how it says how the solve went.

Every back-end solves the SAME problem, the OCP (11)-(13) of the paper, from the pieces
ShapeMPC builds once (CasADi functions of one stage: the stage cost (12a), the terminal cost
(12b), the RK4 step of (3) for (11b), the joint angles ``D theta`` of (11c)). A back-end

- is built once, as ``Backend(functions, settings, name=..., jit=...)``;
- solves a :class:`SolveRequest` (the measured state (11e), the current estimate of (11b), a
  start for the iterations and, for a warm start, the previous solve's multipliers) and
  returns a :class:`Solution`;
- says how the solve went in a :class:`SolveStatus`: success, the algorithm that produced the
  iterate, its own return code, a sentence in words, iterations, wall time, the attempt that a
  fallback replaced, and (when profiling) the time of each part of the solve.

Nothing travels as a string another module must parse back.

References
----------
(11)-(13) in the paper.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .._jit import compiler_available
from .._validation import check_int, check_limit, check_real, check_text

__all__ = ["SolverOptions", "SolveStatus", "SolveRequest", "Solution", "NLPMultipliers",
           "LimitMultipliers", "Backend", "BackendSpec", "Registry", "TimingPart", "EVALUATION",
           "SOLVER", "PYTHON", "STAGE_FUNCTIONS", "check_problem"]


@dataclass(frozen=True)
class SolverOptions:
    """Numerical settings of the back-ends (none of them is stated in the paper: all ours).

    Every field is validated at construction; a wrong value raises an error naming the field.
    Give them to :class:`~snaketutor.mpc.ShapeMPC` as keywords (``ShapeMPC(path, tol=1e-10)``)
    or as ``solver_options=SolverOptions(...)``.
    """

    tol: float = 1e-8
    """Convergence tolerance of every converged back-end: ipopt's and fatrop's ``tol``,
    sqpmethod's ``tol_pr`` and ``tol_du``, the structured interior point's KKT error; and the
    accuracy of the real-time iteration's QP."""
    max_iter: int = 500
    """Iteration limit of the general NLP solvers (ipopt, fatrop, sqpmethod), the cold solves
    that the structured back-ends hand to ipopt included."""
    ipm_max_iter: int = 30
    """Iteration limit of the structured interior point (``"ipm"``); a solve that needs more is
    handed to ipopt (counted in ``ShapeMPC.fallbacks``)."""
    qp_max_iter: int = 50
    """Iteration limit of the real-time iteration's QP solver (``"rti"``, ``"rti-hpipm"``)."""
    ipopt_warm_mu: float = 1e-6
    """Initial barrier parameter of ipopt's warm-started solves (``mu_init``)."""
    fatrop_warm_mu: float = 1e-5
    """Initial barrier parameter of fatrop's warm-started solves (``mu_init``)."""
    jit_cache: str | None = None
    """The folder of the compiled-object cache of JIT compilation; None: ``$SNAKETUTOR_JIT_CACHE``
    or ``~/.cache/snaketutor/jit`` (``snaketutor._jit``). A relative name is made absolute here,
    against the current folder (the compilation itself runs elsewhere); an empty one is
    refused."""

    def __post_init__(self):
        for name in ("tol", "ipopt_warm_mu", "fatrop_warm_mu"):
            object.__setattr__(self, name, check_real(name, getattr(self, name), positive=True))
        for name, minimum in (("max_iter", 1), ("ipm_max_iter", 0), ("qp_max_iter", 1)):
            value = check_int(name, getattr(self, name), minimum=minimum)
            object.__setattr__(self, name, check_limit("max_solver_iterations", name, value))
        if self.jit_cache is not None:
            if not isinstance(self.jit_cache, (str, os.PathLike)):
                raise TypeError(f"jit_cache must be None or a folder name, got "
                                f"{type(self.jit_cache).__name__}")
            folder = os.fspath(self.jit_cache)
            if isinstance(folder, bytes):
                raise TypeError("jit_cache must be None or a folder name (text), got bytes")
            if not folder.strip():
                raise ValueError("jit_cache must be None or a folder name, got an empty string")
            object.__setattr__(self, "jit_cache", os.path.abspath(folder))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names of the options, in order."""
        return tuple(f.name for f in dataclasses.fields(cls))


#: The OCP's stage functions every back-end is built from (``ShapeMPC.functions``).
STAGE_FUNCTIONS = ("stage_cost", "terminal_cost", "dynamics", "joint_angles")


def check_problem(functions, settings) -> None:
    """What every back-end is built from, checked before anything is built: ``functions``,
    the OCP's CasADi functions of one stage (:attr:`snaketutor.mpc.ShapeMPC.functions`), and
    ``settings``, an :class:`~snaketutor.mpc.MPCSettings`."""
    if not isinstance(functions, Mapping) or not all(
            isinstance(functions.get(k), ca.Function) for k in STAGE_FUNCTIONS):
        raise TypeError(f"functions must be the OCP's stage functions (ShapeMPC.functions: a "
                        f"dict with the CasADi Functions {', '.join(STAGE_FUNCTIONS)}), got "
                        f"{type(functions).__name__}")
    if isinstance(settings, type) or not isinstance(getattr(settings, "solver_options", None),
                                                    SolverOptions):
        raise TypeError(f"settings must be an MPCSettings (ShapeMPC.settings), got "
                        f"{type(settings).__name__}")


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
        :attr:`~snaketutor.solvers.base.Backend.timing_parts`; filled inside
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


@dataclass(frozen=True)
class NLPMultipliers:
    """The multipliers of an nlpsol solve (ipopt, fatrop, sqpmethod): of the constraints ``g``
    and of the simple bounds on the variables, in :class:`~snaketutor.solvers.nlpsol.StagedNLP`'s
    layout."""

    lam_g: np.ndarray
    lam_x: np.ndarray


@dataclass(frozen=True)
class LimitMultipliers:
    """The multipliers ``z >= 0`` of the structured interior point's limits ``G x + h >= 0``
    (the lower limits first, then the upper ones; :class:`~snaketutor.solvers.banded.BandedOCP`)."""

    z: np.ndarray


@dataclass(frozen=True)
class SolveRequest:
    """What a back-end is asked to solve.

    Attributes
    ----------
    q : ndarray, shape (N+2,)
        The measured configuration, (11e).
    current : ndarray, shape (2,)
        The current estimate V_c_hat of (11b) [m/s].
    q_guess, u_guess : ndarray, shapes (M+1, N+2) and (M, N+2)
        The start of the iterations: the previous plan shifted by one sample (a warm solve) or
        :attr:`cold_guess`.
    multipliers : NLPMultipliers or LimitMultipliers or None
        The previous solve's multipliers, for a warm start; None asks for a cold solve.
    cold_guess : (ndarray, ndarray)
        The guess of a cold solve (the robot keeping its shape and drifting with the current),
        for a back-end that starts cold or falls back to a cold solver.
    obstacle_tightening : float
        [m] added to the obstacle margin in this solve (beyond the paper: the estimate's
        uncertainty, :meth:`snaketutor.mpc.ShapeMPC.obstacle_tightening`); 0 without.
    """

    q: np.ndarray
    current: np.ndarray
    q_guess: np.ndarray
    u_guess: np.ndarray
    multipliers: NLPMultipliers | LimitMultipliers | None
    cold_guess: tuple
    obstacle_tightening: float = 0.0

    @property
    def warm(self) -> bool:
        """Whether the previous solve's multipliers are handed in."""
        return self.multipliers is not None


@dataclass
class Solution:
    """What a back-end returns: its (last) iterate, the cost there, how the solve went and the
    multipliers that warm-start the next solve."""

    q: np.ndarray                 # (M+1, N+2)
    u: np.ndarray                 # (M, N+2)
    cost: float
    status: SolveStatus
    multipliers: NLPMultipliers | LimitMultipliers | None = None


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
    """A solver of the OCP (11)-(13). Subclasses implement :meth:`solve`.

    You may read the following attributes:

    - ``name``: the registry name it was built under (:data:`snaketutor.solvers.BACKENDS`);
    - ``settings``: the :class:`~snaketutor.mpc.MPCSettings` it solves for (its
      ``solver_options`` are the back-end's :class:`SolverOptions`);
    - :attr:`jit`: whether compiled code is in use;
    - ``fallbacks``: how many solves were handed to a fallback solver;
    - :attr:`timing_parts` and :attr:`timing_rest`: what the keys of ``status.timings``
      measure, and what the rest of a solve's time is.

    Profiling is one documented hook, :meth:`profiling`: inside it the statuses carry the
    time of each part of the solve. Nothing outside a back-end touches its internals.
    """

    #: What each key of ``SolveStatus.timings`` measures (set by each back-end).
    timing_parts: Mapping[str, TimingPart] = {}
    #: What the rest of the solve's time (``solve_time`` less the parts) is.
    timing_rest: TimingPart = TimingPart("the solver's own work", SOLVER)

    def __init__(self, functions: Mapping, settings, *, name: str, jit: bool = False):
        check_problem(functions, settings)
        self.name = check_text("name", name)
        self.settings = settings
        self.options: SolverOptions = settings.solver_options
        self._jit = bool(jit)
        self._profiling = False
        self.fallbacks = 0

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
        (:attr:`timing_parts`). The measurements cost a few microseconds per solve."""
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
        ``factory(functions, settings, name=, jit=, **preset)`` returns the :class:`Backend`.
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
    obstacles : bool
        Whether it solves the OCP with obstacle constraints (beyond the paper: the nonlinear
        ``c(q_j, q_{j+1}) >= 0`` of the OCP function ``"obstacle_constraints"``, with the
        margin's tightening a parameter of each solve).
    """

    name: str
    factory: Callable[..., Backend]
    description: str
    jit_default: bool = False
    compiles: bool = True
    converged: bool = True
    preset: Mapping = field(default_factory=dict)
    obstacles: bool = False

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


class Registry(Mapping):
    """The back-ends by name: ``name -> BackendSpec``. One :meth:`register` line adds one.

    A read-only mapping (``name in BACKENDS``, ``sorted(BACKENDS)``,
    ``BACKENDS["ipm"].description``) with :meth:`build`, the one place a back-end is made.
    """

    def __init__(self):
        self._specs: dict[str, BackendSpec] = {}

    def register(self, name: str, factory: Callable[..., Backend], description: str,
                 **kwargs) -> BackendSpec:
        """Add a back-end; ``kwargs`` are the other fields of :class:`BackendSpec`."""
        if not isinstance(name, str) or not name:
            raise TypeError(f"name must be a non-empty string, got {name!r}")
        if name in self._specs:
            raise ValueError(f"a back-end named {name!r} is registered already")
        spec = BackendSpec(name, factory, description, **kwargs)
        self._specs[name] = spec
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

    def check(self, name, what: str = "solver") -> BackendSpec:
        """The spec of ``name``, or a ValueError naming ``what`` and the accepted names."""
        check_text("what", what)
        if not isinstance(name, str) or name not in self._specs:
            raise ValueError(f"{what} must be one of {sorted(self._specs)}, got {name!r}")
        return self._specs[name]

    def build(self, name: str, functions: Mapping, settings, jit: bool | None = None) -> Backend:
        """Build the back-end ``name`` for the OCP ``functions`` and ``settings``."""
        spec = self.check(name)
        return spec.factory(functions, settings, name=name, jit=spec.resolve_jit(jit),
                            **spec.preset)
