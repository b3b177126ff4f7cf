"""The layers of the package: the core runs without the book's stack, and no private name
crosses a module.

The core is every module of ``snaketutor`` outside :mod:`snaketutor.book` (the mathematics,
the OCP, the solvers, the MPC, the loop, the plants, the estimators, the studies, the tables
and the progress bars) and the command line, whose ``--plot`` alone imports the book, inside
the function that draws. ``pip install snaketutor`` installs the core's dependencies only;
``pip install snaketutor[book]`` adds matplotlib, ipywidgets and IPython. Two checks:

- in a subprocess whose import system refuses matplotlib, ipywidgets and IPython (as if they
  were not installed), every core module imports and a short closed loop runs: the refusal
  also catches the imports made lazily on the way, which a look at ``sys.modules`` after
  importing would miss;
- an AST walk of every module's source, lazy imports included: no core module imports
  ``snaketutor.book`` or the book's stack (the command line's one lazy import of the book's
  figures aside), and no module of the package, the tests, the tools or the benchmarks
  imports a private name (``_x``: a function, a class, a constant) of another module. (A
  private module, ``snaketutor._jit`` say, is private to its package; the tests of it
  import it, which this walk does not count.)
"""

from __future__ import annotations

import ast
import pkgutil
import subprocess
import sys
from pathlib import Path

import snaketutor

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "snaketutor"

#: what ``pip install snaketutor`` does not install (the ``book`` extra)
BOOK_STACK = ("matplotlib", "ipywidgets", "IPython")

#: the one place outside the book that imports it and its stack: the command line's
#: ``--plot``, inside the function that loads the figures, so that the rest of the command
#: line runs without them (module, function)
CLI_PLOT = ("snaketutor.cli", "_plotting")


def lines_of(path: Path, function: str) -> set[int]:
    """The line numbers of the top-level function ``function`` of ``path``."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.FunctionDef) and node.name == function:
            return set(range(node.lineno, node.end_lineno + 1))
    raise LookupError(f"{path} has no function {function}")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def package_files() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def is_core(module: str) -> bool:
    return not (module == "snaketutor.book" or module.startswith("snaketutor.book."))


def imports(path: Path):
    """(line, imported module, names) of every import in ``path``, at any depth, relative
    imports resolved."""
    module = module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield node.lineno, target, tuple(alias.name for alias in node.names)


def core_modules() -> list[str]:
    names = [info.name for info in pkgutil.walk_packages(snaketutor.__path__, "snaketutor.")]
    return sorted(name for name in names if is_core(name) and name != "snaketutor.__main__")


SCRIPT = """
import importlib, sys

class Refuse:          # as if `pip install snaketutor` had not installed the book's stack
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {stack!r}:
            raise ImportError(f"{{name}} is not installed (refused by the test)")
        return None

sys.meta_path.insert(0, Refuse())
for name in {modules!r}:
    importlib.import_module(name)
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.simulation import simulate
result = simulate(ShapeMPC(Sinusoid(), horizon=0.3, jit=False), duration=0.5)
assert result.metrics["failures"] == 0, result.metrics
assert len(result.solve_times) == 5, len(result.solve_times)
try:
    import matplotlib  # noqa: F401
except ImportError:
    pass
else:
    raise AssertionError("the refusal did not hold")
print("core ok:", len({modules!r}), "modules")
"""


def test_the_core_imports_and_runs_without_the_book_stack():
    modules = core_modules()
    assert "snaketutor.mpc" in modules and "snaketutor.cli" in modules
    assert not any(name.startswith("snaketutor.book") for name in modules)
    done = subprocess.run([sys.executable, "-c", SCRIPT.format(stack=BOOK_STACK,
                                                                modules=modules)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"core ok: {len(modules)} modules" in done.stdout


def test_no_core_module_imports_the_book_or_its_stack():
    found = []
    plotting = lines_of(PACKAGE / "cli.py", CLI_PLOT[1])
    for path in package_files():
        module = module_name(path)
        if not is_core(module):
            continue
        for line, target, _ in imports(path):
            top = target.split(".")[0]
            book = target == "snaketutor.book" or target.startswith("snaketutor.book.")
            if module == CLI_PLOT[0] and line in plotting:
                continue
            if book or top in BOOK_STACK:
                found.append(f"{path.relative_to(ROOT)}:{line}: {target}")
    assert not found, "the core imports the book or its stack: " + "; ".join(found)


def test_the_command_line_imports_the_book_only_to_plot():
    tree = ast.parse((PACKAGE / "cli.py").read_text(encoding="utf-8"))
    top_level = [node for node in tree.body if isinstance(node, (ast.Import, ast.ImportFrom))]
    assert not any("book" in (getattr(node, "module", None) or "") for node in top_level)


def checked_files() -> list[Path]:
    files = package_files()
    for folder in ("tests", "tools", "benchmarks"):
        files += sorted((ROOT / folder).rglob("*.py"))
    return files + [ROOT / "conftest.py", ROOT / "tasks.py"]


def is_module(target: str, name: str) -> bool:
    """Whether ``from target import name`` imports a module (a file or a package of ROOT)."""
    base = ROOT.joinpath(*target.split("."), name)
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def test_no_module_imports_a_private_name_of_another():
    found = []
    for path in checked_files():
        if not path.exists():
            continue
        for line, target, names in imports(path):
            for name in names:
                if name.startswith("_") and not name.startswith("__") and \
                        not is_module(target, name):
                    found.append(f"{path.relative_to(ROOT)}:{line}: from {target} import {name}")
    assert not found, "private names imported across modules: " + "; ".join(found)


def test_the_walk_sees_lazy_relative_and_private_imports():
    """The checks above read what they claim: imports inside a function and relative ones
    are found and resolved, and a private name is told from a private module."""
    cli = {target for _, target, _ in imports(PACKAGE / "cli.py")}
    assert {"snaketutor.book.closed_loop", "matplotlib"} <= cli     # both inside _plotting
    progress = [names for _, target, names in imports(PACKAGE / "progress.py")
                if target == "snaketutor._validation"]
    assert progress and "check_int" in progress[0]
    assert is_module("snaketutor", "_jitcc") and not is_module("snaketutor.progress", "_x")
