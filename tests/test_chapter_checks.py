"""The book's safety net can fail: a wrong check in a chapter fails both the tests and the build.

A throw-away project with the repository's real ``conftest.py`` and ``_config.yml`` and one
chapter whose check is wrong: pytest (through nbval) must report the failing cell with its
chapter, number and source, and ``jupyter-book build`` with the README's flags must exit
non-zero.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CHAPTER = textwrap.dedent(
    """\
    ---
    jupytext:
      text_representation:
        extension: .md
        format_name: myst
        format_version: 0.13
    kernelspec:
      display_name: Python 3
      language: python
      name: python3
    ---

    (broken)=
    # A chapter with a wrong check

    ```{code-cell} ipython3
    import numpy as np
    ```

    ```{code-cell} ipython3
    assert np.isclose(np.sin(np.pi / 2), 0.5), "sin(pi/2) is not 1/2"
    ```
    """
)


@pytest.fixture()
def broken_project(tmp_path):
    (tmp_path / "book").mkdir()
    for support in ("_static", "_ext", "_vendor"):   # what _config.yml points at
        if (ROOT / "book" / support).is_dir():
            shutil.copytree(ROOT / "book" / support, tmp_path / "book" / support,
                            ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "book" / "broken.md").write_text(CHAPTER)
    shutil.copy(ROOT / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "pytest.ini").write_text("[pytest]\ntestpaths = book\n")
    config = (ROOT / "_config.yml").read_text()
    (tmp_path / "_config.yml").write_text(config)
    (tmp_path / "_toc.yml").write_text(
        "format: jb-book\nroot: book/broken\nchapters:\n  - file: book/bibliography\n")
    shutil.copy(ROOT / "book" / "bibliography.md", tmp_path / "book" / "bibliography.md")
    return tmp_path


def test_a_wrong_check_fails_the_chapter_tests(broken_project):
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-p", "no:xdist", "-q"],
        cwd=broken_project, capture_output=True, text=True, timeout=300,
    )
    out = run.stdout + run.stderr
    assert run.returncode == 1, out
    assert "1 failed, 1 passed" in out
    assert "broken.md::Cell 1" in out                       # the chapter and the cell
    assert "sin(pi/2) is not 1/2" in out                    # the cell's source and message


def test_a_wrong_check_fails_the_book_build(broken_project):
    jb = Path(sys.executable).with_name("jupyter-book")
    if not jb.exists():
        pytest.skip("jupyter-book is not installed beside this interpreter")
    run = subprocess.run(
        [str(jb), "build", ".", "--builder", "html", "-W", "-n", "--keep-going"],
        cwd=broken_project, capture_output=True, text=True, timeout=600,
    )
    assert run.returncode != 0, run.stdout[-3000:]
    assert "sin(pi/2) is not 1/2" in run.stdout + run.stderr
