"""A stage-wise optimal control problem: the one object every solver consumes.

On a uniform grid of M intervals of length ``dt``,

.. math::

    \\min_{x_0..x_M,\\; u_0..u_{M-1}} \\; \\sum_{j=0}^{M-1} \\mathrm{dt}\\, L(x_j, u_j, p)
        + E(x_M)

subject to ``x_{j+1} = F(x_j, u_j, p)`` (the group ``"dynamics"``), ``x_0 = x(t)`` (the
group ``"initial_state"``) and, for every further :class:`ConstraintGroup`, ``lower <= c <=
upper`` at the group's stages, where ``c`` is a function of one state (``kind="state"``), the
input itself (``kind="input"``, a simple bound) or the two ends of an interval, ``x_j`` and
``x_{j+1}`` (``kind="interval"``).

``p`` is the first parameter block (the model's, e.g. the current estimate V_c_hat): the
dynamics, the costs and their residual forms take it as their third argument. Further blocks
(e.g. the obstacle margin's tightening) are read only by the groups that name them.

A :class:`StageOCP` holds the dimensions, the stage functions (CasADi), the named constraint
groups and what a solver may rely on (:class:`Capabilities`, each flag checked, never trusted).
It knows nothing of snake robots: :mod:`snaketutor.ocp.shape` builds the paper's OCP (11)-(13)
as one. :mod:`snaketutor.ocp.transcription` writes any StageOCP out as one NLP, the one place
the horizon is written; the banded view of the structured solvers
(:mod:`snaketutor.solvers.banded`) reads the same groups.

References
----------
(11) in the paper (the OCP's form); rockit (Gillis et al.) for the stage-wise vocabulary.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

__all__ = ["Parameter", "ConstraintGroup", "Capabilities", "StageOCP", "DYNAMICS",
           "INITIAL_STATE", "GROUP_KINDS"]

DYNAMICS = "dynamics"
"""The name of the rows ``x_{j+1} - F(x_j, u_j, p) = 0`` that every OCP has."""
INITIAL_STATE = "initial_state"
"""The name of the rows ``x_0 - x(t) = 0`` that every OCP has."""

GROUP_KINDS = ("state", "input", "interval")
"""What a group's rows read: one state, the input (a simple bound), an interval's two ends."""


@dataclass(frozen=True)
class Parameter:
    """A named block of the parameter vector, held over the horizon and set at every solve.

    Attributes
    ----------
    name : str
        E.g. ``"current"``.
    size : int
    description : str
        In words, with its unit.
    symbol : str
        The name of its CasADi symbol (e.g. ``"vc"``).
    default : tuple of float
        Its value when a solve does not give one (e.g. zero tightening).
    """

    name: str
    size: int
    description: str
    symbol: str = ""
    default: tuple = ()

    def __post_init__(self):
        if not isinstance(self.size, int) or self.size < 1:
            raise ValueError(f"parameter {self.name!r}: size must be an int >= 1, "
                             f"got {self.size!r}")
        if not self.symbol:
            object.__setattr__(self, "symbol", self.name)
        if self.default and len(self.default) != self.size:
            raise ValueError(f"parameter {self.name!r}: its default must have {self.size} "
                             f"entries, got {len(self.default)}")


@dataclass(frozen=True, eq=False)
class ConstraintGroup:
    """Rows of one kind, ``lower <= c <= upper``, at some stages of the horizon.

    Attributes
    ----------
    name : str
        How solvers, multipliers and explanations refer to the group (``"joint_limits"``).
    kind : {"state", "input", "interval"}
        ``"state"``: ``c = function(x_j, *blocks)``; ``"input"``: the input itself, a simple
        bound ``lower <= u_j <= upper`` (``function`` None); ``"interval"``:
        ``c = function(x_j, x_{j+1}, *blocks)`` with ``x_{j+1}`` the dynamics' result (a
        transcription writes ``F(x_j, u_j, p)`` there, so the rows belong to stage j).
    stages : tuple of int
        The stages j whose rows these are (0..M; an interval group's j names the interval
        from x_j to x_{j+1}, 0..M-1).
    lower, upper : float or ndarray
        The bounds, kept as given (a scalar for every row, or one per row); ``np.inf`` for no
        bound.
    function : casadi.Function or None
    parameters : tuple of str
        The parameter blocks the function takes after its variables, by name.
    linear : bool
        The rows are affine in the variables (checked by :meth:`StageOCP.check`).
    equation : str
        Where the rows come from (``"(11c)"``), for explanations.
    words : str
        The group in words (``"the joint-angle limits"``).
    """

    name: str
    kind: str
    stages: tuple
    lower: object
    upper: object
    function: ca.Function | None = None
    parameters: tuple = ()
    linear: bool = False
    equation: str = ""
    words: str = ""

    def __post_init__(self):
        if self.kind not in GROUP_KINDS:
            raise ValueError(f"group {self.name!r}: kind must be one of {GROUP_KINDS}, got "
                             f"{self.kind!r}")
        if (self.function is None) != (self.kind == "input"):
            raise ValueError(f"group {self.name!r}: a {self.kind} group "
                             f"{'has no' if self.kind == 'input' else 'needs a'} function")
        object.__setattr__(self, "stages", tuple(int(j) for j in self.stages))
        object.__setattr__(self, "parameters", tuple(self.parameters))

    def rows(self, nu: int) -> int:
        """Rows per stage (``nu`` for an input bound)."""
        return nu if self.function is None else int(self.function.size1_out(0))

    def bounds(self, nu: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` as arrays of one stage's rows."""
        n = self.rows(nu)
        return (np.broadcast_to(np.asarray(self.lower, dtype=float), (n,)).copy(),
                np.broadcast_to(np.asarray(self.upper, dtype=float), (n,)).copy())


@dataclass(frozen=True)
class Capabilities:
    """What a solver may rely on; each flag is checked by :meth:`StageOCP.check`.

    Attributes
    ----------
    linear_exact_dynamics : bool
        ``F`` is affine in (x, u) and is the model's exact flow over one interval (the
        real-time iteration's QP then yields a plan that obeys the model exactly).
    eliminable_inputs : bool
        ``StageOCP.eliminate(x_j, x_{j+1}, p)`` solves the dynamics for u_j: the structured
        solvers keep the states as their only variables.
    least_squares : bool
        The costs are ``L = ||r_L||^2`` and ``E = ||r_E||^2`` (Gauss-Newton).
    """

    linear_exact_dynamics: bool = False
    eliminable_inputs: bool = False
    least_squares: bool = False

    def names(self) -> tuple[str, ...]:
        """The flags that are set."""
        return tuple(k for k in ("linear_exact_dynamics", "eliminable_inputs",
                                 "least_squares") if getattr(self, k))


@dataclass(frozen=True, eq=False)
class StageOCP:
    """A stage-wise optimal control problem (see the module's description).

    Attributes
    ----------
    name : str
        In words (``"the shape OCP (11)-(13)"``).
    nx, nu, M : int
        Sizes of a state and an input, the number of intervals.
    dt : float
        [s] the interval's length; the stage costs are weighted by it.
    parameters : tuple of Parameter
        The first block is the model's (dynamics, costs); the others are read by the groups
        that name them.
    dynamics : casadi.Function
        ``F(x, u, p) -> x_next`` over one interval.
    stage_cost, terminal_cost : casadi.Function
        ``L(x, u, p)`` and ``E(x)``.
    stage_residual, terminal_residual : casadi.Function or None
        ``r_L(x, u, p)`` and ``r_E(x)`` with ``L = ||r_L||^2``, ``E = ||r_E||^2``.
    groups : tuple of ConstraintGroup
        In declaration order, which is the order of their rows within a stage.
    capabilities : Capabilities
    eliminate : casadi.Function or None
        ``u_j = eliminate(x_j, x_{j+1}, p)``, the dynamics solved for the input.
    functions : mapping of str to casadi.Function
        Every named function of the problem, the ones above included (what
        :attr:`snaketutor.mpc.ShapeMPC.functions` shows).
    x_symbol, u_symbol : str
        The names of the state and input symbols of a transcription (``"q"``, ``"u"``).
    data : mapping
        Build-time constants in JSON-able form (what :meth:`describe` reports).
    transcriptions : dict
        The NLPs built from this problem, one per layout
        (:func:`snaketutor.ocp.transcription.transcribe` fills it), so that every solver of
        the problem shares them.
    """

    name: str
    nx: int
    nu: int
    M: int
    dt: float
    parameters: tuple
    dynamics: ca.Function
    stage_cost: ca.Function
    terminal_cost: ca.Function
    groups: tuple = ()
    capabilities: Capabilities = field(default_factory=Capabilities)
    stage_residual: ca.Function | None = None
    terminal_residual: ca.Function | None = None
    eliminate: ca.Function | None = None
    functions: Mapping = field(default_factory=dict)
    x_symbol: str = "x"
    u_symbol: str = "u"
    data: Mapping = field(default_factory=dict)
    transcriptions: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self):
        names = [g.name for g in self.groups]
        taken = {DYNAMICS, INITIAL_STATE}
        clash = sorted(set(n for n in names if names.count(n) > 1) | (taken & set(names)))
        if clash:
            raise ValueError(f"{self.name}: group names must be unique and not "
                             f"{sorted(taken)}, got {clash}")
        blocks = {p.name for p in self.parameters}
        for g in self.groups:
            missing = [b for b in g.parameters if b not in blocks]
            if missing:
                raise ValueError(f"{self.name}: group {g.name!r} reads parameter blocks "
                                 f"{missing}, which the problem does not have "
                                 f"({sorted(blocks)})")
            last = self.M - 1 if g.kind in ("input", "interval") else self.M
            if any(j < 0 or j > last for j in g.stages):
                raise ValueError(f"{self.name}: group {g.name!r} has stages outside 0..{last}")

    # ------------------------------------------------------------------ reading
    @property
    def np(self) -> int:
        """The size of all parameter blocks together."""
        return sum(p.size for p in self.parameters)

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"{self.name} has no parameter {name!r}; it has "
                       f"{[p.name for p in self.parameters]}")

    def parameter_slice(self, name: str) -> slice:
        """Where block ``name`` sits in the parameter vector (the blocks in order)."""
        start = 0
        for p in self.parameters:
            if p.name == name:
                return slice(start, start + p.size)
            start += p.size
        raise KeyError(f"{self.name} has no parameter {name!r}; it has "
                       f"{[p.name for p in self.parameters]}")

    def parameter_vector(self, **values) -> np.ndarray:
        """The parameter vector from the blocks' values by name (a block's ``default`` where
        it is not given)."""
        unknown = set(values) - {p.name for p in self.parameters}
        if unknown:
            raise KeyError(f"{self.name} has no parameters {sorted(unknown)}; it has "
                           f"{[p.name for p in self.parameters]}")
        parts = []
        for p in self.parameters:
            value = values.get(p.name, p.default if p.default else None)
            if value is None:
                raise ValueError(f"{self.name}: the parameter {p.name!r} ({p.description}) "
                                 "must be given")
            arr = np.asarray(value, dtype=float).ravel()
            if arr.size != p.size:
                raise ValueError(f"{self.name}: the parameter {p.name!r} has {p.size} "
                                 f"entries, got {arr.size}")
            parts.append(arr)
        return np.concatenate(parts)

    def group(self, name: str) -> ConstraintGroup:
        for g in self.groups:
            if g.name == name:
                return g
        raise KeyError(f"{self.name} has no constraint group {name!r}; it has "
                       f"{[g.name for g in self.groups]}")

    def has_group(self, name: str) -> bool:
        return any(g.name == name for g in self.groups)

    def groups_of(self, kind: str) -> tuple:
        """The groups of one kind, in declaration order."""
        return tuple(g for g in self.groups if g.kind == kind)

    def describe(self) -> dict:
        """The problem in plain JSON types: sizes, parameters, groups, capabilities, data."""
        return {
            "name": self.name, "nx": self.nx, "nu": self.nu, "M": self.M, "dt": self.dt,
            "parameters": [{"name": p.name, "size": p.size, "description": p.description}
                           for p in self.parameters],
            "groups": [{"name": g.name, "kind": g.kind, "rows": g.rows(self.nu),
                        "stages": [min(g.stages), max(g.stages)] if g.stages else [],
                        "equation": g.equation, "linear": g.linear} for g in self.groups],
            "capabilities": list(self.capabilities.names()),
            "data": dict(self.data),
        }

    # ------------------------------------------------------------------ checking
    def check(self, *, seed: int = 0) -> None:
        """Check the sizes of every function and every flag that claims something, at seeded
        random points; raise ValueError naming what does not hold."""
        rng = np.random.default_rng(seed)
        x, u = rng.standard_normal(self.nx), rng.standard_normal(self.nu)
        p0 = rng.standard_normal(self.parameters[0].size) if self.parameters else []

        def size_out(fun, label, rows):
            if fun.size1_out(0) != rows or fun.size2_out(0) != 1:
                raise ValueError(f"{self.name}: {label} must return a column of {rows}, "
                                 f"returns {fun.size1_out(0)} x {fun.size2_out(0)}")

        size_out(self.dynamics, "the dynamics F(x, u, p)", self.nx)
        size_out(self.stage_cost, "the stage cost L(x, u, p)", 1)
        size_out(self.terminal_cost, "the terminal cost E(x)", 1)
        caps = self.capabilities
        if caps.eliminable_inputs:
            if self.eliminate is None:
                raise ValueError(f"{self.name}: eliminable_inputs needs eliminate(x_j, x_{{j+1}}"
                                 ", p)")
            x_next = np.asarray(self.dynamics(x, u, p0), dtype=float).ravel()
            back = np.asarray(self.eliminate(x, x_next, p0), dtype=float).ravel()
            if not np.allclose(back, u, rtol=1e-10, atol=1e-10):
                raise ValueError(f"{self.name}: eliminate(x_j, F(x_j, u_j, p), p) does not "
                                 "give u_j back: the inputs are not eliminable as claimed")
        if caps.linear_exact_dynamics and not _is_affine(self.dynamics, (x, u, p0), (0, 1)):
            raise ValueError(f"{self.name}: the dynamics are not affine in (x, u), as "
                             "linear_exact_dynamics claims")
        if caps.least_squares:
            if self.stage_residual is None or self.terminal_residual is None:
                raise ValueError(f"{self.name}: least_squares needs the residual forms")
            for fun, res, args in ((self.stage_cost, self.stage_residual, (x, u, p0)),
                                   (self.terminal_cost, self.terminal_residual, (x,))):
                value = float(fun(*args))
                r = np.asarray(res(*args), dtype=float).ravel()
                if not np.isclose(value, r @ r, rtol=1e-10, atol=1e-12):
                    raise ValueError(f"{self.name}: {fun.name()} is not the square of "
                                     f"{res.name()}, as least_squares claims")
        blocks = {}
        for prm in self.parameters:
            blocks[prm.name] = rng.standard_normal(prm.size)
        for g in self.groups:
            if g.function is None:
                continue
            ends = (x,) if g.kind == "state" else (x, rng.standard_normal(self.nx))
            args = ends + tuple(blocks[b] for b in g.parameters)
            if g.function.n_in() != len(args):
                raise ValueError(f"{self.name}: group {g.name!r}'s function takes "
                                 f"{g.function.n_in()} arguments; a {g.kind} group with "
                                 f"parameters {list(g.parameters)} passes {len(args)}")
            if g.linear and not _is_affine(g.function, args, tuple(range(len(ends)))):
                raise ValueError(f"{self.name}: group {g.name!r} is not affine in its "
                                 "variables, as linear claims")


def _is_affine(fun: ca.Function, args, which) -> bool:
    """Whether ``fun`` is affine in its arguments ``which`` (its Jacobian in them constant):
    compared at ``args`` and at a second, seeded point."""
    rng = np.random.default_rng(1)
    other = list(args)
    for i in which:
        other[i] = np.asarray(args[i], dtype=float) + rng.standard_normal(np.size(args[i]))
    symbols = [ca.SX.sym(f"a{i}", fun.size1_in(i)) for i in range(fun.n_in())]
    out = fun(*symbols)
    jac = ca.Function("affine_check", symbols, [ca.jacobian(out, ca.vertcat(*[symbols[i]
                                                                      for i in which]))])
    a = np.asarray(jac(*args), dtype=float)
    b = np.asarray(jac(*other), dtype=float)
    return bool(np.allclose(a, b, rtol=1e-10, atol=1e-12))
