"""Each of the paper's values is typed once: in :data:`snaketutor.paper.PAPER`.

Every ``def`` and every class-level field of ``snaketutor/`` is read from its syntax tree.
A parameter (or a dataclass field) named like a field of ``PAPER`` (or by the formulas'
short names ``l`` for ``half_length`` and ``n`` for ``n_links``) whose default is a literal
equal to that field's value fails, by file, line and name: the default must read ``PAPER``
(``horizon: float = PAPER.horizon``) or a constant bound to it. A literal that differs from the
paper's value (a guidance integration step ``dt=0.01``, a menu of gains) is a choice of its
own and passes. (Comparing the default objects at run time would not do: small ints and
interned floats are shared.)
"""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import pytest

from snaketutor.paper import PAPER

PACKAGE = Path(__file__).resolve().parent.parent / "snaketutor"
ALIASES = {"l": "half_length", "n": "n_links"}
VALUES = {f.name: getattr(PAPER, f.name) for f in dataclasses.fields(PAPER)}


def _value(node):
    """The literal's value (numbers, tuples of them, math.radians(number)), else None."""
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
            and node.func.attr == "radians" and len(node.args) == 1):
        inner = _value(node.args[0])
        return None if inner is None else math.radians(inner)
    try:
        value = ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return None
    return None if isinstance(value, (bool, str, bytes)) else value


def retyped(source: str, where: str = "<source>") -> list[str]:
    """The defaults in ``source`` that type one of the paper's values again."""
    found = []

    def check(name: str, default, line: int, owner: str) -> None:
        field = ALIASES.get(name, name)
        if field in VALUES and default is not None:
            value = _value(default)
            if value is not None and value == VALUES[field]:
                found.append(f"{where}:{line} {owner}({name}={ast.unparse(default)}): "
                             f"use PAPER.{field}")

    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            positional = a.posonlyargs + a.args
            pairs = [*zip(positional[len(positional) - len(a.defaults):], a.defaults,
                          strict=True),
                     *zip(a.kwonlyargs, a.kw_defaults, strict=True)]
            for arg, default in pairs:
                check(arg.arg, default, node.lineno, node.name)
        elif isinstance(node, ast.ClassDef):
            for stmt in node.body:
                if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
                    check(stmt.target.id, stmt.value, stmt.lineno, node.name)
    return found


def test_the_check_finds_a_retyped_value_and_passes_a_choice_of_its_own():
    source = '''
from dataclasses import dataclass
import math
def f(horizon=2.0, dt=0.01, l=0.2, n=6, k=(0.5, 2.7), current=(-0.2, 0.1), *, h=-1): ...
def g(horizon=PAPER.horizon, joint_limit=math.radians(25.0), duration=6.0): ...
@dataclass
class S:
    dt: float = 0.1
    w_N: float = PAPER.w_N
    n_links: int = 4
'''
    found = [line.split(" ", 1)[1] for line in retyped(source)]
    assert found == ["f(horizon=2.0): use PAPER.horizon", "f(l=0.2): use PAPER.half_length",
                     "f(n=6): use PAPER.n_links", "f(current=(-0.2, 0.1)): use PAPER.current",
                     "f(h=-1): use PAPER.h",
                     "g(joint_limit=math.radians(25.0)): use PAPER.joint_limit",
                     "S(dt=0.1): use PAPER.dt"]


def test_no_signature_types_a_paper_value_again():
    found = []
    modules = sorted(PACKAGE.rglob("*.py"))
    assert len(modules) > 30
    for path in modules:
        if path.name == "paper.py" and path.parent == PACKAGE:
            continue                                     # the one home of the values
        found += retyped(path.read_text(encoding="utf-8"),
                         str(path.relative_to(PACKAGE.parent)))
    assert found == []


def test_each_value_says_where_it_comes_from():
    for f in dataclasses.fields(PAPER):
        assert PAPER.provenance(f.name).split(":")[0] in ("paper", "ours"), f.name
    ours = [f.name for f in dataclasses.fields(PAPER)
            if PAPER.provenance(f.name).startswith("ours")]
    assert ours == ["half_length", "duration", "process_std", "obstacle_margin"]
    assert PAPER.link_weights(3) == (1.0, 1.0, 15.0)
    assert PAPER.input_weights(2) == (0.01, 0.01, 30.0 * math.pi / 180.0,
                                      30.0 * math.pi / 180.0)
    with pytest.raises(ValueError, match="name must be a field of PaperValues .* got 'l'"):
        PAPER.provenance("l")
    with pytest.raises(dataclasses.FrozenInstanceError):
        PAPER.horizon = 3.0


def test_the_sources_table_reads_the_instance_it_is_asked():
    rows = PAPER.sources()
    assert [r[0] for r in rows] == [f.name for f in dataclasses.fields(PAPER)]
    for name, value, unit, origin, note in rows:
        assert value == getattr(PAPER, name)
        assert PAPER.provenance(name) == f"{origin}: {note}" and note
        assert unit in ("", "m", "s", "rad", "rad/s", "m/s", "m/s^2"), (name, unit)
    units = {r[0]: r[2] for r in rows}
    assert (units["horizon"], units["joint_limit"], units["k"]) == ("s", "rad", "")
    variant = dataclasses.replace(PAPER, horizon=1.0, half_length=0.3)
    by_name = {r[0]: r for r in variant.sources()}
    assert by_name["horizon"][1:4] == (1.0, "s", "paper")
    assert by_name["half_length"][1:4] == (0.3, "m", "ours")
