"""The back-ends' numerical options: each back-end declares its own, and
:class:`~snaketutor.solvers.SolverOptions` is composed from them.

An :class:`~snaketutor.solvers.options.Option` is a name (the keyword of
``ShapeMPC(path, tol=...)`` and the command line's ``--tol``), a default, a check that names
the option when a value is wrong, and one line of help. :func:`compose_options` makes one
frozen dataclass of the options every back-end shares
(:data:`COMMON_OPTIONS`), each registered back-end's own (in the registry's order, each once)
and the JIT cache (:data:`TAIL_OPTIONS`). A back-end reads its options from that object by
name; none of them is stated in the paper.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from .._validation import check_int, check_limit, check_real

__all__ = ["Option", "COMMON_OPTIONS", "TAIL_OPTIONS", "compose_options", "positive_real",
           "int_at_least", "iterations", "folder_or_none"]


def positive_real(name: str, value) -> float:
    """A finite real > 0."""
    return check_real(name, value, positive=True)


def int_at_least(minimum: int) -> Callable[[str, object], int]:
    """The check of an integer >= ``minimum``."""
    def check(name: str, value) -> int:
        return check_int(name, value, minimum=minimum)
    check.__doc__ = f"An integer >= {minimum}."
    return check


def iterations(minimum: int) -> Callable[[str, object], int]:
    """The check of an iteration limit: an integer >= ``minimum`` within the limit
    ``max_solver_iterations`` (:class:`snaketutor.limits.Limits`)."""
    def check(name: str, value) -> int:
        return check_limit("max_solver_iterations", name,
                           check_int(name, value, minimum=minimum))
    check.__doc__ = f"An iteration limit >= {minimum}."
    return check


def folder_or_none(name: str, value):
    """None, or a folder's name (text or path-like), made absolute against the current folder
    (the compilation itself runs elsewhere); an empty one is refused."""
    if value is None:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name} must be None or a folder name, got {type(value).__name__}")
    folder = os.fspath(value)
    if isinstance(folder, bytes):
        raise TypeError(f"{name} must be None or a folder name (text), got bytes")
    if not folder.strip():
        raise ValueError(f"{name} must be None or a folder name, got an empty string")
    return os.path.abspath(folder)


@dataclass(frozen=True)
class Option:
    """One numerical option of the back-ends.

    Attributes
    ----------
    name : str
        The keyword (``ShapeMPC(path, name=...)``) and, with dashes, the command line's flag.
    default : object
    check : callable
        ``check(name, value) -> value``: the value validated (and normalised), or an error that
        names the option.
    help : str
        One line: what it does and its unit.
    kind : type
        What the command line parses (``float``, ``int``, ``str``).
    """

    name: str
    default: object
    check: Callable[[str, object], object]
    help: str
    kind: type = float


COMMON_OPTIONS = (
    Option("tol", 1e-8, positive_real,
           "convergence tolerance of every converged back-end: ipopt's and fatrop's tol, "
           "sqpmethod's tol_pr and tol_du, the structured interior point's KKT error; and the "
           "accuracy of the real-time iteration's QP"),
    Option("max_iter", 500, iterations(1),
           "iteration limit of the general NLP solvers (ipopt, fatrop, sqpmethod), the cold "
           "solves that the structured back-ends hand to ipopt included", int),
)
"""The options every back-end shares."""

TAIL_OPTIONS = (
    Option("jit_cache", None, folder_or_none,
           "the folder of the compiled-object cache of JIT compilation; None: "
           "$SNAKETUTOR_JIT_CACHE or ~/.cache/snaketutor/jit (snaketutor._jit). A relative name "
           "is made absolute, against the current folder; an empty one is refused", str),
)
"""The options after the back-ends' own (the JIT's)."""


def compose_options(groups: Iterable[tuple[Option, ...]], *, name: str = "SolverOptions",
                    module: str = "snaketutor.solvers") -> type:
    """One frozen dataclass of :data:`COMMON_OPTIONS`, the options of ``groups`` (each name
    once, in order) and :data:`TAIL_OPTIONS`; every field keyword-only, validated at
    construction by its option's check (an error names the field)."""
    options: dict[str, Option] = {}
    for option in (*COMMON_OPTIONS, *[o for group in groups for o in group], *TAIL_OPTIONS):
        if option.name in options and options[option.name] != option:
            raise ValueError(f"two back-ends declare the option {option.name!r} differently")
        options.setdefault(option.name, option)

    def __post_init__(self):
        for option in options.values():
            object.__setattr__(self, option.name,
                               option.check(option.name, getattr(self, option.name)))

    def field_names(cls) -> tuple[str, ...]:
        """The names of the options, in order."""
        return tuple(options)

    def declared(cls) -> tuple[Option, ...]:
        """The :class:`~snaketutor.solvers.options.Option` of every field, in order (help texts,
        command-line types)."""
        return tuple(options.values())

    doc = ["Numerical settings of the back-ends (none of them is stated in the paper: all "
           "ours).", "",
           "Every field is validated at construction; a wrong value raises an error naming the "
           "field. Give them to :class:`~snaketutor.mpc.ShapeMPC` as keywords "
           "(``ShapeMPC(path, tol=1e-10)``) or as ``solver_options=SolverOptions(...)``. Each "
           "back-end declares its own (:mod:`snaketutor.solvers.options`).", "",
           "Attributes", "----------"]
    for option in options.values():
        doc += [f"{option.name} : {option.kind.__name__}"
                + (" or None" if option.default is None else ""),
                f"    {option.help} (default {option.default!r})."]
    cls = dataclasses.make_dataclass(
        name, [(o.name, object, dataclasses.field(default=o.default, kw_only=True,
                                                   metadata={"help": o.help}))
               for o in options.values()],
        frozen=True, namespace={"__post_init__": __post_init__,
                                "field_names": classmethod(field_names),
                                "declared": classmethod(declared),
                                "__doc__": "\n".join(doc)})
    cls.__module__ = module
    return cls
