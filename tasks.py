#!/usr/bin/env python3
"""The project's commands, with nothing but Python 3.11 and pip needed to run them.

    python3 tasks.py book            build the book (executes every chapter) into _build/html
    python3 tasks.py test            ruff, then every test: package, doctests, every chapter
    python3 tasks.py lab             JupyterLab on the repository, opening in book/: the
                                     chapters open as notebooks, their MyST rendered
    python3 tasks.py pdf             the whole book as one PDF: _build/pdf/snaketutor.pdf
    python3 tasks.py book --student  the student edition, without the exercises' solutions,
                                     into _build/student/html (pdf --student: its PDF)
    python3 tasks.py export          execute every chapter, write it as a notebook into notebooks/
    python3 tasks.py bench           run the solver benchmark, benchmarks/bench_solvers.py
    python3 tasks.py mutate          mutation testing (mutmut) of the paper-concept modules
    python3 tasks.py portability     the numerical tests again as other processors and BLAS
                                     set-ups would run them (tools/portability.py)

Each first creates an isolated virtual environment in .venv from requirements.txt (pinned
exactly) and installs the package into it with ``pip install -e .``; this happens once, and
again only when requirements.txt or pyproject.toml change. Extra arguments after ``test`` go to
pytest (``python3 tasks.py test -k kinematics``), after ``lab`` to JupyterLab
(``python3 tasks.py lab --no-browser``), after ``book`` to jupyter-book; ``export`` takes
chapter names (``python3 tasks.py export kinematics guidance``) and ``--no-solutions`` (leave out
the code and text of the exercises' solutions, for homework); ``bench`` passes them on to the
benchmark (``python3 tasks.py bench --steps 50``). What runs inside .venv lives in tools/
(print_pdf.py, student_edition.py, export_notebooks.py, mutate.py), each with its own docstring.

``pdf`` and ``book --student`` reuse the HTML and the executed notebooks of the last successful
``book`` when it is newer than every source (book/, snaketutor/, _config.yml, _toc.yml,
requirements.txt), and build the book first otherwise; the student edition is made from those
executed notebooks without running the chapters again.

``mutate`` installs mutmut (tools/requirements-mutate.txt, pinned; a developer's tool, not in
CI: it takes tens of minutes a module) into .venv the same way, then runs tools/mutate.py with
its arguments: it mutates each named module (``python3 tasks.py mutate paths shape_metrics``,
``solvers/ipm`` for a subpackage's module; by default the modules of MUTATE_DEFAULT, see
MUTATION_TESTS there) against the tests that exercise it, one module after the other, and
prints a table of mutants killed and survived per module; its docstring lists the options
(``--max-children N``, ``--fresh``, ``--survivors``, ``--sample N [--seed S]``). Results and
caches stay in mutants/ (ignored by git, pytest and ruff).

``test`` and ``pdf`` also install Debian's ``chromium`` (the browser test, tests/test_browser.py,
and the PDF's printer) when it is missing and this is a root shell with apt-get (once);
otherwise the browser tests are skipped and say why, and ``pdf`` stops.
"""

from __future__ import annotations

import hashlib
import json
import os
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
         "--no-deps", "-e", ".[book]")
    STAMP.write_text(fingerprint)


# Every Sphinx warning is fatal, unresolved references included (tests/test_browser.py builds
# with the same flags).
BOOK_FLAGS = ("--builder", "html", "-W", "-n", "--keep-going")


BUILD = ROOT / "_build"
BUILT_STAMP = BUILD / "html" / ".snaketutor-built"   # written after a successful `book`
STUDENT_STAMP = BUILD / "student" / "html" / ".snaketutor-built"   # ... and `book --student`
# What the built HTML is made of: the chapters execute the package, so it counts too.
BOOK_SOURCES = ("book", "snaketutor", "_config.yml", "_toc.yml", "requirements.txt")


def book(args: list[str]) -> None:
    """Build the book (every chapter executed) into _build/html; ``--student``: the edition
    without the exercises' solutions into _build/student/html, from the full build's outputs."""
    ensure_env()
    if "--student" in args:
        args = [a for a in args if a != "--student"]
        _ensure_built()
        STUDENT_STAMP.unlink(missing_ok=True)
        _run(PY, "tools/student_edition.py", "--from", BUILD,
             "--out", BUILD / "student" / "html", *BOOK_FLAGS, *args)
        STUDENT_STAMP.write_text("the last `python3 tasks.py book --student` succeeded\n")
        return
    BUILT_STAMP.unlink(missing_ok=True)
    _run(BIN / "jupyter-book", "build", ".", *BOOK_FLAGS, *args)
    BUILT_STAMP.write_text("the last `python3 tasks.py book` succeeded\n")
    print(f"\nThe book is built. Open: file://{BUILD / 'html' / 'index.html'}")


def _newest_source() -> float:
    newest = 0.0
    for name in BOOK_SOURCES:
        path = ROOT / name
        files = [path] if path.is_file() else path.rglob("*")
        for f in files:
            if f.is_file() and not {"__pycache__", ".ipynb_checkpoints"} & set(f.parts):
                newest = max(newest, f.stat().st_mtime)
    return newest


def _ensure_built() -> None:
    """Build the book unless the last successful build is newer than every source."""
    if BUILT_STAMP.is_file() and BUILT_STAMP.stat().st_mtime > _newest_source():
        print(f"Reusing the book built in {BUILD / 'html'} (newer than every source).",
              flush=True)
        return
    book([])


def pdf(args: list[str]) -> None:
    """The whole book as one PDF in _build/pdf/ (``--student``: the student edition)."""
    ensure_env()
    student = "--student" in args
    args = [a for a in args if a != "--student"]
    if student:
        _ensure_built()
        if STUDENT_STAMP.is_file() and STUDENT_STAMP.stat().st_mtime > BUILT_STAMP.stat().st_mtime:
            print(f"Reusing the student edition in {BUILD / 'student' / 'html'}.", flush=True)
        else:
            book(["--student"])
        html, out = BUILD / "student" / "html", BUILD / "pdf" / "snaketutor-student.pdf"
        edition = "The student edition, without the exercises' solutions."
    else:
        _ensure_built()
        html, out = BUILD / "html", BUILD / "pdf" / "snaketutor.pdf"
        edition = "The full edition, with the exercises' solutions."
    ensure_chromium()
    if not shutil.which("chromium"):
        sys.exit("pdf: Chromium is needed to print the book (Debian's chromium).")
    _run(PY, "tools/print_pdf.py", "--html", html, "--out", out, "--edition", edition, *args)


def portability(args: list[str]) -> None:
    """The tests under other SIMD paths, BLAS kernels and thread counts (tools/portability.py:
    ``--profile NAME`` to pick profiles; other arguments go to pytest)."""
    ensure_env()
    _run(PY, "tools/portability.py", *args)


def bench(args: list[str]) -> None:
    ensure_env()
    _run(PY, "benchmarks/bench_solvers.py", *args)


# --------------------------------------------------------------------------------------------
# Mutation testing: the harness (the modules, their tests, the table) is tools/mutate.py
# --------------------------------------------------------------------------------------------

def mutate(args: list[str]) -> None:
    ensure_env()
    fingerprint = _fingerprint(("requirements.txt", MUTATE_REQUIREMENTS))
    if not (MUTATE_STAMP.exists() and MUTATE_STAMP.read_text() == fingerprint):
        print("Installing mutmut into .venv (once) ...", flush=True)
        _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
             "-r", MUTATE_REQUIREMENTS, "-c", "requirements.txt")
        MUTATE_STAMP.write_text(fingerprint)
    _run(PY, "tools/mutate.py", *args)


def ensure_chromium() -> None:
    """Install Debian's chromium (the browser test, the PDF) when missing, as root with apt."""
    if shutil.which("chromium"):
        return
    is_root = hasattr(os, "geteuid") and os.geteuid() == 0
    if not (is_root and shutil.which("apt-get")):
        print("chromium is missing and cannot be installed here (needs root and apt-get): "
              "the browser test is skipped and no PDF can be printed.", flush=True)
        return
    print("Installing Debian's chromium for the browser test and the PDF (once) ...", flush=True)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update", "-qq"],
                ["apt-get", "install", "-y", "-qq", "--no-install-recommends", "chromium"]):
        result = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        if result.returncode != 0:
            print(f"'{' '.join(cmd)}' failed (no browser test, no PDF):\n"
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
    """JupyterLab on the repository: the chapters (book/) and the exported notebooks (notebooks/).

    The file browser opens in book/; the chapters open as notebooks on a double click
    (jupytext, with the repository's jupytext.toml), MyST roles and directives render in them
    (jupyterlab-myst), and saving one leaves it byte-identical (tests/test_roundtrip.py).
    """
    ensure_env()
    _lab_settings()
    extra = []
    if hasattr(os, "geteuid") and os.geteuid() == 0 and "--allow-root" not in args:
        extra.append("--allow-root")  # JupyterLab refuses to start as root without it
    if not any(a.startswith(("--ServerApp.default_url", "--LabApp.default_url")) for a in args):
        extra.append("--ServerApp.default_url=/lab/tree/book")
    _run(BIN / "jupyter-lab", f"--ServerApp.root_dir={ROOT}", *extra, *args)


def _lab_settings() -> None:
    """The chapters (.md) open as notebooks on a double click (jupytext); MyST renders in them.

    JupyterLab reads these settings from .venv (share/jupyter/lab/settings/overrides.json), so
    nothing of the user's own JupyterLab set-up changes. jupyterlab-myst (pinned in
    requirements.txt) renders the MyST of the chapters' Markdown cells: cross-reference targets,
    {cite}, {ref}, admonitions, math. It is on once installed; a `jupyter labextension disable`
    of it in .venv is undone here.
    """
    settings = VENV / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    text = (
        '{\n  "@jupyterlab/docmanager-extension:plugin": {\n    "defaultViewers": {\n'
        '      "markdown": "Jupytext Notebook",\n      "myst": "Jupytext Notebook"\n'
        "    }\n  }\n}\n"
    )
    if not settings.exists() or settings.read_text() != text:
        settings.parent.mkdir(parents=True, exist_ok=True)
        settings.write_text(text)
    if not (VENV / "share" / "jupyter" / "labextensions" / "jupyterlab-myst").is_dir():
        print("jupyterlab-myst is not installed in .venv: MyST will show as raw text in the "
              "notebooks (pip install -r requirements.txt).", flush=True)
    page_config = VENV / "etc" / "jupyter" / "labconfig" / "page_config.json"
    if page_config.is_file():
        config = json.loads(page_config.read_text() or "{}")
        disabled = config.get("disabledExtensions") or {}
        if disabled.get("jupyterlab-myst"):
            disabled.pop("jupyterlab-myst")
            page_config.write_text(json.dumps(config, indent=2) + "\n")
            print("enabled jupyterlab-myst again (it was disabled in .venv)", flush=True)


def export(args: list[str]) -> None:
    """Execute the chapters and write them as self-contained notebooks into notebooks/."""
    ensure_env()
    _run(PY, "tools/export_notebooks.py", *args)


def clean(args: list[str]) -> None:
    import shutil

    shutil.rmtree(ROOT / "_build", ignore_errors=True)


COMMANDS = {"book": book, "test": test, "lab": lab, "export": export, "pdf": pdf,
            "bench": bench, "mutate": mutate, "portability": portability, "clean": clean}


def main(argv: list[str]) -> None:
    if not argv or argv[0] not in COMMANDS:
        print(__doc__)
        sys.exit(0 if not argv or argv[0] in ("-h", "--help") else 2)
    COMMANDS[argv[0]](argv[1:])


if __name__ == "__main__":
    main(sys.argv[1:])
