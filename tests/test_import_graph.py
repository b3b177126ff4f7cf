"""The package's import graph has no cycle, lazy imports (inside functions) included.

Every ``import snaketutor...`` and ``from . import ...`` of every module is read from its
syntax tree (so an import inside a function counts as much as one at the top), resolved to
the module it loads (a name imported from a package resolves to the submodule of that name
when there is one, otherwise to the package's ``__init__``), and the graph is searched for
strongly connected components. Without a cycle the modules fall into layers (a module's layer
is one more than the highest layer it imports), so every import goes down and none back up.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "snaketutor"


def _modules() -> dict[str, tuple[Path, bool]]:
    found = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = list(f.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        found[".".join(parts[:-1] if is_package else parts)] = (f, is_package)
    return found


def import_graph() -> dict[str, set[str]]:
    """module -> the package's modules it imports (at the top or inside a function)."""
    modules = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, (path, is_package) in modules.items():
        package = name if is_package else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets |= {resolve(a.name) for a in node.names
                            if a.name.split(".")[0] == "snaketutor"}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                if source.split(".")[0] != "snaketutor":
                    continue
                for alias in node.names:
                    full = f"{source}.{alias.name}"
                    targets.add(full if full in modules else resolve(source))
        graph[name] = targets - {name, None}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iteratively)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        component.append(w)
                        if w == v:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
    return found


def layers(graph: dict[str, set[str]]) -> dict[str, int]:
    """Each module's layer: 0 for one that imports none of the package, else one more than
    the highest layer it imports (the graph must be acyclic)."""
    layer: dict[str, int] = {}

    def of(name: str) -> int:
        if name not in layer:
            layer[name] = 1 + max((of(m) for m in graph[name]), default=-1)
        return layer[name]

    for name in graph:
        of(name)
    return layer


def test_the_finder_sees_cycles_and_lazy_imports():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []
    assert layers({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == {"b": 0, "a": 1, "c": 2}
    graph = import_graph()
    assert "snaketutor.mpc_settings" in graph["snaketutor.simulation"]     # absolute
    assert "snaketutor.ocp.problem" in graph["snaketutor.ocp.transcription"]  # relative
    assert "snaketutor.ocp" in graph["snaketutor.solvers.nlpsol"]          # from a package
    # an import inside a function counts as much as one at the top: the command line
    # imports the whole package only inside its functions (a quick --help)
    assert {"snaketutor.mpc", "snaketutor.limits", "snaketutor.path_registry"} <= \
        graph["snaketutor.cli"]


def test_the_package_imports_without_a_cycle_every_import_going_down():
    graph = import_graph()
    assert len(graph) > 30
    assert cycles(graph) == []
    layer = layers(graph)
    up = [(m, t) for m, targets in graph.items() for t in targets if layer[t] >= layer[m]]
    assert up == []


MAX_MODULE_LINES = 800
"""A module holds one role: past this many lines it holds two (the README's layout rule)."""


def test_every_module_is_at_most_800_lines():
    long = {name: n for name, (path, _) in _modules().items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert long == {}, f"modules over {MAX_MODULE_LINES} lines (split them by role): {long}"
