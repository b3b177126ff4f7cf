"""Every line of chapter code fits the rendered column (about 77 characters of 14 px code).

The browser test measures what scrolls among the cells a reader sees unfolded; this one checks
the source of every code cell, hidden ones too (unfolding a cell shows it). A cell's options
(its figure caption and alt text) are not code: the page wraps them as prose.
"""

from __future__ import annotations

from pathlib import Path

import jupytext
import pytest

ROOT = Path(__file__).resolve().parent.parent
MAX_CODE_LINE = 76
CHAPTERS = [p for p in sorted((ROOT / "book").glob("*.md"))
            if "format_name: myst" in p.read_text(encoding="utf-8")[:600]]


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_every_code_line_fits_the_column(chapter):
    nb = jupytext.read(chapter, fmt="md:myst")
    long = [(i, len(line), line) for i, cell in enumerate(nb.cells) if cell.cell_type == "code"
            for line in cell.source.splitlines() if len(line) > MAX_CODE_LINE]
    assert not long, f"{chapter.name}: code lines over {MAX_CODE_LINE} characters: " + "; ".join(
        f"cell {i} ({n}): {line.strip()[:60]!r}" for i, n, line in long)
