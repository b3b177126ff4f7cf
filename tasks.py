#!/usr/bin/env python3
"""The project's commands, with nothing but Python 3.11 and pip needed to run them.

    python3 tasks.py book    build the book (executes every chapter) into _build/html
    python3 tasks.py test    ruff, then every test: package, doctests, every chapter cell by cell
    python3 tasks.py lab     open JupyterLab on the chapters (book/), which open as notebooks
    python3 tasks.py export  execute every chapter and write it as a notebook into notebooks/
    python3 tasks.py bench   run the solver benchmark, benchmarks/bench_solvers.py
    python3 tasks.py mutate  mutation testing (mutmut) of the paper-concept modules

Each first creates an isolated virtual environment in .venv from requirements.txt (pinned
exactly) and installs the package into it with ``pip install -e .``; this happens once, and
again only when requirements.txt or pyproject.toml change. Extra arguments after ``test`` go to
pytest (``python3 tasks.py test -k kinematics``), after ``lab`` to JupyterLab
(``python3 tasks.py lab --no-browser``); ``export`` takes chapter names
(``python3 tasks.py export kinematics guidance``) and ``--no-solutions`` (leave out the code and
text of the exercises' solutions, for homework); ``bench`` passes them on to the benchmark
(``python3 tasks.py bench --steps 50``).

``bench`` also installs the benchmark's own requirements (benchmarks/requirements.txt: do-mpc,
which neither the package nor the book needs) into .venv, constrained by requirements.txt so
that no pinned version changes; once, and again when either file changes.

``mutate`` installs mutmut (tools/requirements-mutate.txt, pinned; a developer's tool, not in
CI: it takes tens of minutes a module) into .venv the same way, then mutates each named module
(``python3 tasks.py mutate paths shape_metrics``; by default every paper-concept module, see
MUTATION_TESTS) against the tests that exercise it, one module after the other, and prints a
table of mutants killed and survived per module. ``--max-children N`` sets the parallel workers
(default: the cores), ``--fresh`` forgets earlier results (by default killed mutants are kept and
only the others are tested again), ``--survivors`` prints the diff of every surviving mutant.
Results and caches stay in mutants/ (ignored by git, pytest and ruff).

``test`` also installs Debian's ``chromium`` for the browser test (tests/test_browser.py) when
it is missing and this is a root shell with apt-get (once); otherwise that test is skipped and
says why.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PY = BIN / ("python.exe" if os.name == "nt" else "python")
STAMP = VENV / ".installed"
BENCH_STAMP = VENV / ".installed-bench"
MUTATE_STAMP = VENV / ".installed-mutate"
MUTATE_REQUIREMENTS = "tools/requirements-mutate.txt"


def _run(*cmd, **kw) -> None:
    print("+", " ".join(str(c) for c in cmd), flush=True)
    result = subprocess.run([str(c) for c in cmd], cwd=ROOT, **kw)
    if result.returncode != 0:
        sys.exit(result.returncode)


def _fingerprint(names=("requirements.txt", "pyproject.toml")) -> str:
    h = hashlib.sha256()
    for name in names:
        h.update((ROOT / name).read_bytes())
    h.update(sys.version.encode())
    return h.hexdigest()


def ensure_env() -> None:
    """Create .venv and install the pinned requirements and the package, once."""
    fingerprint = _fingerprint()
    if STAMP.exists() and STAMP.read_text() == fingerprint and PY.exists():
        return
    if sys.version_info < (3, 11):
        sys.exit(f"snaketutor needs Python >= 3.11, this is {sys.version.split()[0]}")
    print(f"Setting up the environment in {VENV} (once) ...", flush=True)
    if not PY.exists():
        venv.EnvBuilder(with_pip=True).create(VENV)
    _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         "-r", "requirements.txt")
    _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         "--no-deps", "-e", ".")
    STAMP.write_text(fingerprint)


# Every Sphinx warning is fatal, unresolved references included (tests/test_browser.py builds
# with the same flags).
BOOK_FLAGS = ("--builder", "html", "-W", "-n", "--keep-going")


def book(args: list[str]) -> None:
    ensure_env()
    _run(BIN / "jupyter-book", "build", ".", *BOOK_FLAGS, *args)
    print(f"\nThe book is built. Open: file://{ROOT / '_build' / 'html' / 'index.html'}")


def bench(args: list[str]) -> None:
    ensure_env()
    fingerprint = _fingerprint(("requirements.txt", "benchmarks/requirements.txt"))
    if not (BENCH_STAMP.exists() and BENCH_STAMP.read_text() == fingerprint):
        print("Installing the benchmark's requirements into .venv (once) ...", flush=True)
        _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
             "-r", "benchmarks/requirements.txt", "-c", "requirements.txt")
        BENCH_STAMP.write_text(fingerprint)
    _run(PY, "benchmarks/bench_solvers.py", *args)


# --------------------------------------------------------------------------------------------
# Mutation testing
# --------------------------------------------------------------------------------------------

# The paper-concept modules, each with the test files that exercise it (its doctests are added).
# mutmut runs, for every mutant, only those of these tests that call the mutated function.
MUTATION_TESTS = {
    "kinematics": ["tests/test_kinematics.py", "tests/test_kinematics_figures.py",
                   "tests/test_symbolic.py"],
    "symbolic": ["tests/test_symbolic.py", "tests/test_kinematics.py", "tests/test_guidance.py"],
    "paths": ["tests/test_paths.py", "tests/test_guidance.py"],
    "expressions": ["tests/test_paths.py", "tests/test_guidance.py"],
    "guidance": ["tests/test_guidance.py"],
    "model": ["tests/test_model.py"],
    "shape_metrics": ["tests/test_shape_metrics.py"],
    # slow to test (every test builds and solves MPC problems): only when named
    "mpc": ["tests/test_mpc.py"],
    "simulation": ["tests/test_simulation.py"],
    "loop": ["tests/test_loop.py"],
}
MUTATE_DEFAULT = ("kinematics", "symbolic", "paths", "expressions", "guidance", "model",
                  "shape_metrics")
MUTANTS = ROOT / "mutants"


def mutate(args: list[str]) -> None:
    ensure_env()
    fingerprint = _fingerprint(("requirements.txt", MUTATE_REQUIREMENTS))
    if not (MUTATE_STAMP.exists() and MUTATE_STAMP.read_text() == fingerprint):
        print("Installing mutmut into .venv (once) ...", flush=True)
        _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
             "-r", MUTATE_REQUIREMENTS, "-c", "requirements.txt")
        MUTATE_STAMP.write_text(fingerprint)
    _run(PY, Path(__file__).resolve(), "_mutate", *args)


def _mutate(args: list[str]) -> None:
    """(Runs inside .venv.) mutmut over each named module, one after the other; the table."""
    import argparse
    import time

    parser = argparse.ArgumentParser(prog="python3 tasks.py mutate",
                                     description="Mutation testing (mutmut) of the modules.")
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help=f"default: {' '.join(MUTATE_DEFAULT)}; "
                             f"known: {' '.join(MUTATION_TESTS)}")
    parser.add_argument("--max-children", type=int, default=os.cpu_count() or 2, metavar="N",
                        help="parallel workers (default: the number of cores)")
    parser.add_argument("--fresh", action="store_true",
                        help="forget earlier results and test every mutant again")
    parser.add_argument("--survivors", action="store_true",
                        help="print the diff of every surviving mutant")
    opts = parser.parse_args(args)
    unknown = [m for m in opts.modules if m not in MUTATION_TESTS]
    if unknown:
        sys.exit(f"mutate: no module {', '.join(unknown)}; known: {', '.join(MUTATION_TESTS)}")
    if opts.max_children < 1:
        sys.exit("mutate: --max-children must be at least 1")
    rows = []
    for module in opts.modules or MUTATE_DEFAULT:
        started = time.monotonic()
        work = _prepare_mutation_run(module, fresh=opts.fresh)
        print(f"\n== mutmut: snaketutor/{module}.py against "
              f"{' '.join(MUTATION_TESTS[module])} (+ its doctests) ==", flush=True)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # the mutants must win
        mutmut = Path(sys.executable).parent / "mutmut"
        subprocess.run([str(mutmut), "run", "--max-children", str(opts.max_children)],
                       cwd=work, env=env, check=False)
        counts, survivors = _mutation_counts(work, module)
        counts["minutes"] = (time.monotonic() - started) / 60
        rows.append((module, counts))
        if opts.survivors:
            for name in survivors:
                subprocess.run([str(mutmut), "show", name], cwd=work, env=env, check=False)
        elif survivors:
            print(f"{len(survivors)} survivors; see each with: cd {work.relative_to(ROOT)} && "
                  f"{mutmut} show NAME (or rerun with --survivors):")
            print("  " + "\n  ".join(survivors))
    _print_mutation_table(rows)


def _prepare_mutation_run(module: str, *, fresh: bool) -> Path:
    """mutants/<module>/: the source and tests (links) and a pyproject.toml with [tool.mutmut].

    mutmut copies the source into mutants/<module>/mutants/ once; the other modules' copies
    are refreshed here when they changed. Killed mutants keep their verdict; every other one
    is tested again (tests may have been added since)."""
    import json

    work = MUTANTS / module
    if fresh:
        shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True, exist_ok=True)
    for name in ("snaketutor", "tests"):
        link = work / name
        if not link.exists():
            link.symlink_to(ROOT / name, target_is_directory=True)
    target = f"snaketutor/{module}.py"
    doctests = _doctest_ids(target)
    selection = [*MUTATION_TESTS[module], *doctests]
    config = (
        "\n\n# Written by tasks.py mutate for this run only.\n[tool.mutmut]\n"
        'source_paths = ["snaketutor"]\n'
        f'only_mutate = ["{target}"]\n'
        f"pytest_add_cli_args_test_selection = {json.dumps(selection)}\n"
        # reproducible examples (hypothesis), no cache folder
        'pytest_add_cli_args = ["--hypothesis-seed=0", "-p", "no:cacheprovider"]\n'
        "use_git_change_detection = false\n"
        'on_dependency_change = "ignore"\n'
    )
    text = (ROOT / "pyproject.toml").read_text() + config
    if not (work / "pyproject.toml").exists() or (work / "pyproject.toml").read_text() != text:
        (work / "pyproject.toml").write_text(text)
    copy = work / "mutants"
    for source in (ROOT / "snaketutor").rglob("*"):
        rel = source.relative_to(ROOT)
        if "__pycache__" in rel.parts or not source.is_file() or rel.as_posix() == target:
            continue
        dest = copy / rel
        if dest.exists() and dest.read_bytes() != source.read_bytes():
            shutil.copy2(source, dest)      # a changed module that is not being mutated
    meta = copy / (target + ".meta")
    if meta.exists():
        data = json.loads(meta.read_text())
        data["exit_code_by_key"] = {k: (v if v in (1, 3) else None)
                                    for k, v in data["exit_code_by_key"].items()}
        meta.write_text(json.dumps(data, indent=4))
    return work


def _doctest_ids(target: str) -> list[str]:
    """The pytest ids of the doctests of one source file (collected from the real tree)."""
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                          "-p", "no:cacheprovider", target],
                         cwd=ROOT, capture_output=True, text=True, check=False).stdout
    return [line.strip() for line in out.splitlines() if line.startswith(target + "::")]


def _mutation_counts(work: Path, module: str):
    """({status: count}, [surviving mutant names]) from mutmut's record of one module."""
    import json

    from mutmut.stats import status_by_exit_code

    meta = work / "mutants" / "snaketutor" / f"{module}.py.meta"
    codes = json.loads(meta.read_text())["exit_code_by_key"] if meta.exists() else {}
    counts = {"mutants": len(codes), "killed": 0, "survived": 0, "timeout": 0, "other": 0}
    survivors = []
    for name, code in sorted(codes.items()):
        status = status_by_exit_code[code]
        if status in ("killed", "caught by type check"):
            counts["killed"] += 1
        elif status == "timeout":
            counts["timeout"] += 1
        elif status == "survived":
            counts["survived"] += 1
            survivors.append(name)
        else:                               # no tests, not checked, suspicious, segfault
            counts["other"] += 1
            survivors.append(name)
    return counts, survivors


def _print_mutation_table(rows) -> None:
    print("\nmodule         mutants  killed  survived  timeout  other  score   minutes")
    for module, c in rows:
        checked = c["killed"] + c["survived"] + c["timeout"] + c["other"]
        score = 100 * (c["killed"] + c["timeout"]) / checked if checked else float("nan")
        print(f"{module:<14} {c['mutants']:>7}  {c['killed']:>6}  {c['survived']:>8}  "
              f"{c['timeout']:>7}  {c['other']:>5}  {score:5.1f} %  {c['minutes']:7.1f}")
    print("score = (killed + timeout) / mutants; other = no test reached it, or not checked")


def ensure_chromium() -> None:
    """Install Debian's chromium for the browser test when missing, if this is root with apt."""
    if shutil.which("chromium"):
        return
    is_root = hasattr(os, "geteuid") and os.geteuid() == 0
    if not (is_root and shutil.which("apt-get")):
        print("chromium is missing and cannot be installed here (needs root and apt-get): "
              "the browser test will be skipped.", flush=True)
        return
    print("Installing Debian's chromium for the browser test (once) ...", flush=True)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update", "-qq"],
                ["apt-get", "install", "-y", "-qq", "--no-install-recommends", "chromium"]):
        result = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        if result.returncode != 0:
            print(f"'{' '.join(cmd)}' failed (the browser test will be skipped):\n"
                  f"{result.stderr.strip()[-2000:]}", flush=True)
            return


def test(args: list[str]) -> None:
    ensure_env()
    _run(BIN / "ruff", "check", ".")       # the linter first (configured in pyproject.toml)
    ensure_chromium()
    # Two workers (the machine's cores); each chapter and each test file stays on one worker,
    # so a chapter's cells run in order in one kernel and the book is built once.
    parallel = [] if any(a.startswith(("-n", "--numprocesses", "-p")) for a in args) \
        else ["-n", "2", "--dist", "loadfile"]
    _run(PY, "-m", "pytest", *parallel, *args)


def lab(args: list[str]) -> None:
    ensure_env()
    _lab_settings()
    extra = []
    if hasattr(os, "geteuid") and os.geteuid() == 0 and "--allow-root" not in args:
        extra.append("--allow-root")  # JupyterLab refuses to start as root without it
    _run(BIN / "jupyter-lab", f"--ServerApp.root_dir={ROOT / 'book'}", *extra, *args)


def _lab_settings() -> None:
    """Make JupyterLab open the chapters (.md) as notebooks on a double click (jupytext)."""
    settings = VENV / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    text = (
        '{\n  "@jupyterlab/docmanager-extension:plugin": {\n    "defaultViewers": {\n'
        '      "markdown": "Jupytext Notebook",\n      "myst": "Jupytext Notebook"\n'
        "    }\n  }\n}\n"
    )
    if not settings.exists() or settings.read_text() != text:
        settings.parent.mkdir(parents=True, exist_ok=True)
        settings.write_text(text)


def export(args: list[str]) -> None:
    ensure_env()
    _run(PY, Path(__file__).resolve(), "_export", *args)


def _export(args: list[str]) -> None:
    """(Runs inside .venv.) Execute the chapters in book/ and write them to notebooks/."""
    import jupytext
    import nbformat
    import yaml
    from nbclient import NotebookClient

    no_solutions = "--no-solutions" in args
    wanted = [a for a in args if a != "--no-solutions"]
    unknown = [a for a in wanted if a.startswith("-")]
    if unknown:
        sys.exit(f"export: unknown option {unknown[0]} (known: --no-solutions)")
    chapters = [path for path in _toc_files(yaml.safe_load((ROOT / "_toc.yml").read_text()))
                if _is_notebook(path)]
    if wanted:
        names = {Path(path).stem: path for path in chapters}
        missing = [w for w in wanted if Path(w).stem not in names]
        if missing:
            sys.exit(f"export: no chapter named {', '.join(missing)}; "
                     f"the chapters are: {', '.join(names)}")
        chapters = [names[Path(w).stem] for w in wanted]
    out = ROOT / "notebooks"
    out.mkdir(exist_ok=True)
    if (ROOT / "book" / "_static").is_dir():
        shutil.copytree(ROOT / "book" / "_static", out / "_static", dirs_exist_ok=True)
    for path in chapters:
        print(f"executing {path} ...", flush=True)
        nb = jupytext.read(path, fmt="md:myst")
        NotebookClient(nb, timeout=600, kernel_name="python3",
                       resources={"metadata": {"path": str(ROOT / "book")}}).execute()
        if no_solutions:
            nb.cells = _without_solutions(nb.cells)
        nb.metadata.pop("jupytext", None)  # a plain .ipynb, not paired with a text file
        target = out / (path.stem + ".ipynb")
        nbformat.write(nb, target)
        print(f"  -> {target.relative_to(ROOT)}", flush=True)
    print(f"\n{len(chapters)} notebooks in {out}")


def _toc_files(node) -> list[Path]:
    """The files of _toc.yml in reading order (root first)."""
    files = []
    if isinstance(node, dict):
        for key in ("root", "file"):
            if isinstance(node.get(key), str):
                files.append(ROOT / (node[key] + ("" if node[key].endswith(".md") else ".md")))
        for value in node.values():
            if isinstance(value, (list, dict)):
                files.extend(_toc_files(value))
    elif isinstance(node, list):
        for item in node:
            files.extend(_toc_files(item))
    return files


def _is_notebook(path: Path) -> bool:
    return path.exists() and "format_name: myst" in path.read_text(encoding="utf-8")[:600]


def _without_solutions(cells) -> list:
    """Drop everything between ```{solution-start} and ```{solution-end} (both included)."""
    start = re.compile(r"^\s*(`{3,}|:{3,})\{solution-start\}")
    end = re.compile(r"^\s*(`{3,}|:{3,})\{solution-end\}")
    kept, inside, close = [], False, None
    for cell in cells:
        if cell.cell_type != "markdown":
            if not inside:
                kept.append(cell)
            continue
        lines = []
        for line in cell.source.splitlines():
            if close is not None:          # the closing fence of solution-start/-end
                if line.strip() == close:
                    close = None
                continue
            if not inside and (m := start.match(line)):
                inside, close = True, m.group(1)
                continue
            if inside and (m := end.match(line)):
                inside, close = False, m.group(1)
                continue
            if not inside:
                lines.append(line)
        cell.source = "\n".join(lines).strip("\n")
        if cell.source:
            kept.append(cell)
    return kept


def clean(args: list[str]) -> None:
    import shutil

    shutil.rmtree(ROOT / "_build", ignore_errors=True)


COMMANDS = {"book": book, "test": test, "lab": lab, "export": export, "bench": bench,
            "mutate": mutate, "clean": clean, "_export": _export, "_mutate": _mutate}


def main(argv: list[str]) -> None:
    if not argv or argv[0] not in COMMANDS:
        print(__doc__)
        sys.exit(0 if not argv or argv[0] in ("-h", "--help") else 2)
    COMMANDS[argv[0]](argv[1:])


if __name__ == "__main__":
    main(sys.argv[1:])
