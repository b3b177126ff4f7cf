#!/usr/bin/env python3
"""The project's commands, with nothing but Python 3.11 and pip needed to run them.

    python3 tasks.py book    build the book (executes every chapter) into _build/html
    python3 tasks.py test    run every test: package tests, doctests, every chapter cell by cell

Both first create an isolated virtual environment in .venv from requirements.txt (pinned
exactly) and install the package into it with ``pip install -e .``; this happens once, and
again only when requirements.txt or pyproject.toml change. Extra arguments after ``test`` go to
pytest (``python3 tasks.py test -k kinematics``).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PY = BIN / ("python.exe" if os.name == "nt" else "python")
STAMP = VENV / ".installed"


def _run(*cmd, **kw) -> None:
    print("+", " ".join(str(c) for c in cmd), flush=True)
    result = subprocess.run([str(c) for c in cmd], cwd=ROOT, **kw)
    if result.returncode != 0:
        sys.exit(result.returncode)


def _fingerprint() -> str:
    h = hashlib.sha256()
    for name in ("requirements.txt", "pyproject.toml"):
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
    _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r", "requirements.txt")
    _run(PY, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-deps", "-e", ".")
    STAMP.write_text(fingerprint)


def book(args: list[str]) -> None:
    ensure_env()
    _run(BIN / "jupyter-book", "build", ".", "--builder", "html", "-W", "-n", "--keep-going", *args)
    print(f"\nThe book is built. Open: file://{ROOT / '_build' / 'html' / 'index.html'}")


def test(args: list[str]) -> None:
    ensure_env()
    _run(PY, "-m", "pytest", *args)


def clean(args: list[str]) -> None:
    import shutil

    shutil.rmtree(ROOT / "_build", ignore_errors=True)


COMMANDS = {"book": book, "test": test, "clean": clean}


def main(argv: list[str]) -> None:
    if not argv or argv[0] not in COMMANDS:
        print(__doc__)
        sys.exit(0 if not argv or argv[0] in ("-h", "--help") else 2)
    COMMANDS[argv[0]](argv[1:])


if __name__ == "__main__":
    main(sys.argv[1:])
