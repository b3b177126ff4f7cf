"""The student edition (``python3 tasks.py book --student``): every solution gone, no exercise.

The edition is built by tools/student_edition.py from the full build's executed notebooks
(``built_book`` of tests/conftest.py, or ``SNAKETUTOR_BUILT_BOOK``), with the flags of
``tasks.py book``; ``SNAKETUTOR_STUDENT_BOOK=<html folder>`` reuses a finished one. Then, for
the known exercises of the chapters (their statement's first words and, from their solution,
its text and a line of its code):

- no page, no downloadable notebook (``_sources/**/*.ipynb``) and no source holds any of a
  solution's text or code, nor the search index;
- every exercise statement is still on its page, and the full edition has the solutions.

The removal itself (tools/solutions.py) is checked on every chapter: each solution's markers
and content go, the exercises stay.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import jupytext
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from solutions import START, solution_count, without_solutions  # noqa: E402

PAGES = [p for p in sorted((ROOT / "book").glob("*.md"))
         if "format_name: myst" in p.read_text(encoding="utf-8")[:600]]
# Executed pages without exercises, on purpose: every other one must have solutions.
WITHOUT_EXERCISES = {"benchmark", "glossary"}   # appendices: the benchmark record, the values
CHAPTERS = [p for p in PAGES if p.stem not in WITHOUT_EXERCISES]


def test_the_pages_without_exercises_are_the_known_ones():
    without = {p.stem for p in PAGES
               if solution_count(jupytext.read(p, fmt="md:myst").cells) == 0}
    assert without == WITHOUT_EXERCISES


def _solutions(chapter: Path) -> list[dict]:
    """Each solution of a chapter: its exercise label, its text and its code lines."""
    nb = jupytext.read(chapter, fmt="md:myst")
    found, current = [], None
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if m := START.match(line):
                    current = {"label": line[m.end():].strip(), "text": [], "code": []}
                    found.append(current)
                elif "{solution-end}" in line:
                    current = None
                elif current is not None and len(line) > 40 and not line.startswith(":"):
                    current["text"].append(line.strip())
        elif current is not None:
            current["code"] += [ln.strip() for ln in cell.source.splitlines()
                                if len(ln.strip()) > 25 and not ln.strip().startswith("#")]
    # only what is the solutions' own: not a line that the rest of the chapter has too
    rest = "\n".join(c.source for c in without_solutions(nb.cells))
    for solution in found:
        solution["text"] = [t for t in solution["text"] if t not in rest]
        solution["code"] = [c for c in solution["code"] if c not in rest]
    return found


def _exercise_statement(chapter: Path, label: str) -> str:
    """A run of plain words (no math, code or roles) from the exercise ``label``'s statement."""
    text = chapter.read_text(encoding="utf-8")
    m = re.search(r"\{exercise(?:-start)?\}[^\n]*\n(?::[^\n]*\n)*?:label: " + re.escape(label)
                  + r"\n(?:[:`][^\n]*\n)*\n*((?:[^`\n][^\n]*\n)+)", text)
    assert m, f"no exercise {label} in {chapter.name}"
    runs = re.split(r"\$[^$]*\$|`[^`]*`|\{[^}]*\}|[*_()\[\]\u2605\u2606]", m.group(1))
    longest = max((run.split() for run in runs), key=len)
    return " ".join(longest[:10])


@pytest.fixture(scope="module")
def student_book(built_book, tmp_path_factory) -> Path:
    reuse = os.environ.get("SNAKETUTOR_STUDENT_BOOK")
    if reuse:
        return Path(reuse)
    out = tmp_path_factory.mktemp("student")
    result = subprocess.run([sys.executable, str(ROOT / "tools" / "student_edition.py"),
                             "--from", str(built_book.parent), "--out", str(out / "html"),
                             "--source", str(out / "source")],
                            cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, (
        f"the student edition did not build:\n{result.stdout[-5000:]}{result.stderr[-2000:]}")
    return out / "html"


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_without_solutions_removes_each_solution_and_keeps_the_exercises(chapter):
    nb = jupytext.read(chapter, fmt="md:myst")
    before = solution_count(nb.cells)
    exercises = sum(c.source.count("{exercise") for c in nb.cells if c.cell_type == "markdown")
    kept = without_solutions(nb.cells)
    text = "\n".join(c.source for c in kept)
    assert before > 0 and solution_count(kept) == 0
    assert "{solution-end}" not in text
    assert sum(c.source.count("{exercise") for c in kept if c.cell_type == "markdown") \
        == exercises
    for solution in _solutions(chapter):
        for line in solution["text"] + solution["code"]:
            assert line not in text, f"{chapter.name}: left of {solution['label']}: {line!r}"


def _student_files(student_book: Path):
    for path in student_book.rglob("*"):
        if path.suffix in (".html", ".ipynb", ".md", ".txt", ".js") and path.is_file() \
                and "_static" not in path.relative_to(student_book).parts[:1]:
            yield path
    yield student_book / "searchindex.js"


@pytest.fixture(scope="module")
def student_texts(student_book) -> dict[str, str]:
    return {p.relative_to(student_book).as_posix(): p.read_text(encoding="utf-8", errors="replace")
            for p in _student_files(student_book) if p.is_file()}


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_no_solution_in_the_student_edition(chapter, student_book, student_texts, built_book):
    solutions = _solutions(chapter)
    assert solutions, f"{chapter.name} has no solution to look for"
    page = student_texts[f"book/{chapter.stem}.html"]
    notebook = student_texts.get(f"_sources/book/{chapter.stem}.ipynb")
    assert notebook, f"the student edition offers no notebook of {chapter.stem}"
    full = (built_book / "book" / f"{chapter.stem}.html").read_text(encoding="utf-8")
    assert 'class="solution' in full, f"the full edition of {chapter.stem} has no solution"
    assert 'class="solution' not in page and "Solution to" not in _text(page)
    for solution in solutions:
        probes = solution["code"][:3] + solution["text"][:1]
        assert probes, f"{solution['label']}: nothing to look for"
        for probe in probes:
            needle = probe[:60]
            where = [name for name, text in student_texts.items()
                     if needle in text or _html_escaped(needle) in text
                     or _json_escaped(needle) in text]
            assert not where, f"{solution['label']}: {needle!r} is in {where}"
        statement = _exercise_statement(chapter, solution["label"])
        assert len(statement.split()) >= 2 and statement in _text(page), (
            f"the statement of {solution['label']} ({statement!r}) is missing from the page")


def _html_escaped(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;") \
        .replace('"', "&quot;").replace("'", "&#39;")


def _json_escaped(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"')


def _text(page: str) -> str:
    """A page's text: tags out, entities read, whitespace collapsed."""
    import html

    text = html.unescape(re.sub(r"<[^>]+>", " ", page))
    for curly, straight in (("\u2019", "'"), ("\u2018", "'"), ("\u201c", '"'), ("\u201d", '"')):
        text = text.replace(curly, straight)
    return re.sub(r"\s+", " ", text)
