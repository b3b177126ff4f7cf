"""The named paths, one registry for the command line and the book's menus.

:data:`PATHS` maps a name (``"sinusoid"``, ``"line"``, ``"circle"``) to a :class:`PathEntry`:
the factory that builds the path of :mod:`snaketutor.paths` from the numbers of a
specification (``"circle:3"``, ``"sinusoid:0.5,1.5"``), its label in a menu and its help on
the command line. :func:`path_from_spec` reads a specification through it (anything that is
not a name is a typed potential, :meth:`snaketutor.paths.Path.from_expression`),
:data:`PATH_SPECS` is the command line's help, :meth:`PathRegistry.menu` builds a menu
``label -> spec`` and :meth:`PathRegistry.match` finds a named path again. A new named path is
one :meth:`PathRegistry.register` line.

Examples
--------
>>> from snaketutor.path_registry import PATHS, path_from_spec
>>> tuple(PATHS)
('sinusoid', 'line', 'circle')
>>> path_from_spec("circle:3")
Circle(radius=3.0, center=(0.0, 0.0))

References
----------
(6) in the paper: every entry is a path as the zero level set of a potential.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from ._validation import check_flag, check_text
from .paths import Circle, Line, Path, Sinusoid, check_path

__all__ = ["PathEntry", "PathRegistry", "PATHS", "PATH_SPECS", "path_from_spec"]


@dataclass(frozen=True)
class PathEntry:
    """One named path of :data:`PATHS`.

    Attributes
    ----------
    name : str
        What a specification starts with: ``"circle"`` or ``"circle:3"`` (a lower-case word).
    factory : callable
        ``factory(*numbers) -> Path``, called with the numbers after ``':'`` (none for the
        default path).
    label : str
        The default path (no numbers) in a menu, e.g. ``"circle R = 2"``.
    spec_help : str
        What the name gives and which numbers it takes, for ``--help`` and errors
        (:data:`PATH_SPECS`).
    arities : tuple of int
        How many numbers may follow ``':'`` (0 is the default path).
    example : str
        Numbers shown in the error for text after ``':'`` that is not numbers.
    """

    name: str
    factory: Callable[..., Path]
    label: str
    spec_help: str
    arities: tuple[int, ...]
    example: str

    def __post_init__(self):
        if not isinstance(self.name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", self.name):
            raise ValueError(f"name must be a lower-case word (letters, digits, '_'), got "
                             f"{self.name!r}")
        if not callable(self.factory):
            raise TypeError(f"factory must be callable as factory(*numbers) -> Path, got "
                            f"{type(self.factory).__name__}")
        check_text("label", self.label)
        check_text("spec_help", self.spec_help)
        arities = self.arities
        if not isinstance(arities, tuple) or not arities or len(set(arities)) != len(arities) \
                or not all(isinstance(a, int) and not isinstance(a, bool) and 0 <= a <= 16
                           for a in arities):
            raise ValueError(f"arities must be a non-empty tuple of distinct counts of "
                             f"numbers from 0 to 16, got {arities!r}")
        check_text("example", self.example)


class PathRegistry(Mapping):
    """The named paths: ``name -> PathEntry``. One :meth:`register` line adds one.

    A read-only mapping (``"line" in PATHS``, ``tuple(PATHS)``, ``PATHS["circle"]``) with
    :meth:`parse`, the rules of a specification (:func:`path_from_spec`), :meth:`spec_help`
    (:data:`PATH_SPECS`, the command line's help), :meth:`menu` (the book's menus, label ->
    specification) and :meth:`match` (the registered path a potential is).
    """

    #: the menu entry that reads a typed potential (its specification is None)
    TYPED_LABEL = "typed expression Φ(x, y) ="

    def __init__(self):
        self._entries: dict[str, PathEntry] = {}

    def register(self, name: str, factory: Callable[..., Path], label: str, spec_help: str,
                 *, arities: tuple[int, ...], example: str = "1,1") -> PathEntry:
        """Add a named path (see :class:`PathEntry` for the fields); a name is registered
        once."""
        entry = PathEntry(name, factory, label, spec_help, arities, example)
        if entry.name in self._entries:
            raise ValueError(f"name {name!r} is registered already (a path of its own needs "
                             f"a name of its own)")
        self._entries[entry.name] = entry
        return entry

    def __getitem__(self, name: str) -> PathEntry:
        if not isinstance(name, str):
            raise TypeError(f"name must be the name of a path (a str), got "
                            f"{type(name).__name__}")
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(f"name {name!r} is not a registered path; the paths are "
                           f"{tuple(self._entries)}") from None

    def __iter__(self):
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def spec_help(self) -> dict[str, str]:
        """``name -> what it gives``, in the order registered."""
        return {name: e.spec_help for name, e in self._entries.items()}

    def parse(self, spec) -> Path:
        """The path of a specification: see :func:`path_from_spec`."""
        if isinstance(spec, Path):
            return spec
        if not isinstance(spec, str):
            raise TypeError(f"path must be a string ({', '.join(self._entries)} or an "
                            f"expression in x and y) or a Path, got {type(spec).__name__}")
        text = spec.strip()
        name, _, args = text.partition(":")
        name = name.strip().lower()
        entry = self._entries.get(name)
        if entry is None:
            return Path.from_expression(text)
        try:
            values = [float(a) for a in args.split(",")] if args.strip() else []
        except ValueError:
            raise ValueError(f"path {spec!r}: the numbers after ':' must be comma-separated "
                             f"reals, e.g. {name}:{entry.example}") from None
        if len(values) not in entry.arities:
            raise ValueError(f"path {spec!r}: {name} takes "
                             f"{' or '.join(map(str, entry.arities))} numbers after ':' "
                             f"({entry.spec_help})")
        return entry.factory(*values)

    def label(self, spec: str) -> str:
        """A menu's label of ``spec``: the entry's own for a bare name, else the path's
        name (``"circle:3"`` -> ``"circle R = 3"``)."""
        check_text("spec", spec)
        name = spec.strip().lower()
        return self._entries[name].label if name in self._entries else self.parse(spec).name

    def menu(self, *specs: str, typed: bool = False) -> dict[str, str | None]:
        """A menu, ``label -> specification`` (for :func:`path_from_spec`).

        Parameters
        ----------
        *specs : str
            The menu's paths in order, as specifications (``"circle"``, ``"line:0.5,0.5"``);
            none: every registered name.
        typed : bool
            Add the entry :attr:`TYPED_LABEL` ``-> None``: the menu's text box.

        Raises
        ------
        ValueError
            For a specification that is not a path, or two with the same label.
        """
        check_flag("typed", typed)
        out: dict[str, str | None] = {}
        for spec in specs or tuple(self._entries):
            label = self.label(spec)
            if label in out:
                raise ValueError(f"specs: {spec!r} has the label {label!r} of "
                                 f"{out[label]!r}; each path of a menu needs its own")
            out[label] = spec
        if typed:
            out[self.TYPED_LABEL] = None
        return out

    def match(self, path) -> Path | None:
        """The registered default path whose potential is ``path``'s (by its expression),
        else None: a recorded potential read back as the path it was."""
        check_path(path)
        for entry in self._entries.values():
            known = entry.factory()
            if known.expr == path.expr:
                return known
        return None


def _line(*values: float) -> Line:
    return Line(*values) if values else Line(0.5)


def _circle(*values: float) -> Circle:
    if not values:
        return Circle(2.0)
    return Circle(values[0], center=tuple(values[1:3])) if len(values) == 3 \
        else Circle(values[0])


PATHS = PathRegistry()
"""The named paths of :func:`path_from_spec`, the command line's ``--path`` and the book's
menus."""
PATHS.register("sinusoid", Sinusoid, "sinusoid y = sin x (the paper's)",
               "the paper's y = sin x (sinusoid:A,w for y = A sin(w x))", arities=(0, 2))
PATHS.register("line", _line, "line y = 0.5 x",
               "the line y = 0.5 x (line:a,b for y = a x + b)", arities=(0, 1, 2))
PATHS.register("circle", _circle, "circle R = 2",
               "the circle of radius 2 m about the origin (circle:R or circle:R,cx,cy)",
               arities=(0, 1, 3), example="2")


PATH_SPECS = PATHS.spec_help()
"""Named paths accepted by :func:`path_from_spec`; anything else is read as a potential
(``name -> what it gives``, from :data:`PATHS`)."""


def path_from_spec(spec) -> Path:
    """A path from a short specification, for the command line and the explorer.

    Parameters
    ----------
    spec : str or Path
        ``"sinusoid"`` (the paper's ``y - sin x``; ``"sinusoid:A,w"`` for ``y - A sin(w x)``),
        ``"line"`` (``y = 0.5 x``; ``"line:a,b"`` for ``y = a x + b``), ``"circle"`` (radius
        2 m about the origin; ``"circle:R"`` or ``"circle:R,cx,cy"``), any other name of
        :data:`PATHS`, or any potential ``Phi(x, y)`` in Python syntax, e.g.
        ``"y - 0.5*sin(1.5*x)"`` (:meth:`snaketutor.paths.Path.from_expression`). A Path is
        returned as it is.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        For a malformed specification or a refused expression; the message says what is
        accepted.

    Examples
    --------
    >>> path_from_spec("sinusoid").expr
    y - sin(x)
    >>> path_from_spec("line:1,2").expr
    -x + y - 2
    >>> path_from_spec("x**2/4 + y**2 - 1").expr
    x**2/4 + y**2 - 1
    """
    return PATHS.parse(spec)
