"""The book as one PDF (``python3 tasks.py pdf``, tools/print_pdf.py): all of it, readable.

The built book (``built_book`` of tests/conftest.py: ``SNAKETUTOR_BUILT_BOOK`` when set, or one
build per test run) is printed once into a temporary folder, through Debian's chromium as the
command does, and the PDF is read back with pypdf:

- one bookmark per chapter of _toc.yml, in reading order, each opening its chapter's first page;
- the text holds each chapter's title, the exercises and their solutions (this edition has them);
- the math is typeset: Greek letters and operators as glyphs, and none of the TeX source of the
  chapters' display equations, nor ``$$``, left in the text;
- the figures are there: pages with image XObjects, in every chapter that has figures;
- every widget view was rendered before printing (the explorers' static state).

Without chromium or Playwright the test is skipped, saying which is missing.
``SNAKETUTOR_BOOK_PDF=<file.pdf>`` reuses a PDF printed by ``tools/print_pdf.py --summary
<file.pdf>.json`` while working on these tests.
"""

from __future__ import annotations

import html.parser
import json
import os
import re
import subprocess
import sys
import unicodedata
from pathlib import Path

import jupytext
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from bookpages import toc_documents  # noqa: E402

PAGES = toc_documents(ROOT / "_toc.yml")


class _Title(html.parser.HTMLParser):
    """The text of a page's first <h1> (without its "#" link) and its <img> count."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.depth, self.title, self.done, self.images, self.skip = 0, "", False, 0, 0

    def handle_starttag(self, tag, attrs):
        if tag == "img" and "_static" not in (dict(attrs).get("src") or ""):
            self.images += 1
        if self.done:
            return
        if tag == "h1":
            self.depth = 1
        elif self.depth and tag == "a" and "headerlink" in (dict(attrs).get("class") or ""):
            self.skip = 1

    def handle_endtag(self, tag):
        if tag == "a" and self.skip:
            self.skip = 0
        if tag == "h1" and self.depth:
            self.depth, self.done = 0, True

    def handle_data(self, data):
        if self.depth and not self.skip:
            self.title += data


def _page(built_book: Path, doc: str) -> _Title:
    parser = _Title()
    parser.feed((built_book / f"{doc}.html").read_text(encoding="utf-8"))
    parser.title = " ".join(parser.title.split())
    return parser


@pytest.fixture(scope="module")
def book_pdf(built_book, chromium_executable, tmp_path_factory):
    reuse = os.environ.get("SNAKETUTOR_BOOK_PDF")  # a PDF printed with --summary <pdf>.json
    if reuse:
        return Path(reuse), json.loads(Path(reuse + ".json").read_text())
    out = tmp_path_factory.mktemp("pdf")
    pdf, summary = out / "snaketutor.pdf", out / "summary.json"
    result = subprocess.run([sys.executable, str(ROOT / "tools" / "print_pdf.py"),
                             "--html", str(built_book), "--out", str(pdf),
                             "--summary", str(summary)],
                            cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, f"print_pdf failed:\n{result.stdout[-3000:]}{result.stderr}"
    return pdf, json.loads(summary.read_text())


@pytest.fixture(scope="module")
def pdf_text(book_pdf):
    from pypdf import PdfReader

    reader = PdfReader(book_pdf[0])
    return reader, [page.extract_text() or "" for page in reader.pages]


def _normal(text: str) -> str:
    """Whitespace collapsed, ligatures (the PDF's "ﬁ") and curly quotes undone."""
    text = unicodedata.normalize("NFKC", text).replace("\u2019", "'")
    return re.sub(r"\s+", " ", text).strip()


def test_one_bookmark_per_chapter_in_reading_order(built_book, pdf_text):
    reader, _ = pdf_text
    top = [item for item in reader.outline if not isinstance(item, list)]
    titles = [_page(built_book, doc).title for doc in PAGES]
    assert len(top) == len(PAGES), (
        f"{len(top)} top-level bookmarks for {len(PAGES)} chapters: {[t.title for t in top]}")
    pages = [reader.get_destination_page_number(item) for item in top]
    assert pages == sorted(pages) and len(set(pages)) == len(pages), pages
    for item, title, page in zip(top, titles, pages, strict=True):
        assert item.title.endswith(title), f"bookmark {item.title!r} is not chapter {title!r}"
        assert _normal(title)[:40] in _normal(pdf_text[1][page]), (
            f"the page of bookmark {item.title!r} does not show its title")
    assert any(isinstance(item, list) for item in reader.outline), "no section bookmarks"


def test_every_chapter_title_and_the_exercises_are_in_the_text(built_book, pdf_text):
    text = _normal(" ".join(pdf_text[1]))
    for doc in PAGES:
        title = _page(built_book, doc).title
        assert _normal(title) in text, f"the title of {doc} ({title!r}) is not in the PDF"
    assert text.count("Exercise") >= 20
    assert "Solution to Exercise" in text, "this edition prints the solutions"


def _display_math(doc: str) -> list[str]:
    path = ROOT / f"{doc}.md"
    if "format_name: myst" not in path.read_text(encoding="utf-8")[:600]:
        return []
    nb = jupytext.read(path, fmt="md:myst")
    return [m.group(1).strip() for cell in nb.cells if cell.cell_type == "markdown"
            for m in re.finditer(r"\$\$(.+?)\$\$", cell.source, re.S) if "\\" in m.group(1)]


def test_the_math_is_typeset(pdf_text):
    text = " ".join(pdf_text[1])
    assert "$$" not in text, "raw $$ in the PDF: math was not typeset"
    for glyph in ("θ", "Φ", "∇", "≤"):
        assert glyph in text, f"no typeset {glyph!r} in the PDF"
    flat = re.sub(r"\s+", "", text)
    sources = [tex for doc in PAGES for tex in _display_math(doc)]
    assert len(sources) > 20
    raw = [tex for tex in sources if re.sub(r"\s+", "", tex)[:40] in flat]
    assert not raw, f"display equations printed as TeX source: {raw[:3]}"


def test_the_figures_are_in_the_pdf(built_book, book_pdf, pdf_text):
    reader, _ = pdf_text
    top = [item for item in reader.outline if not isinstance(item, list)]
    starts = [reader.get_destination_page_number(item) for item in top] + [len(reader.pages)]

    def images(page) -> int:
        xobjects = page.get("/Resources", {}).get("/XObject", {}) or {}
        return sum(1 for x in xobjects.values() if x.get_object().get("/Subtype") == "/Image")

    with_images = [i for i, page in enumerate(reader.pages) if images(page)]
    assert len(with_images) >= 20, f"only {len(with_images)} pages with images"
    for doc, start, end in zip(PAGES, starts, starts[1:], strict=False):
        if _page(built_book, doc).images:
            assert any(start <= i < end for i in with_images), f"{doc}: its figures are missing"


def test_widgets_were_rendered_before_printing(book_pdf):
    _, summary = book_pdf
    for doc, page in summary["pages"].items():
        rendered, views = page["widgets"]
        assert rendered == views, f"{doc}: {rendered} of {views} widget views rendered"
        assert page["math"] != "MathJax did not start", doc
    assert sum(page["widgets"][1] for page in summary["pages"].values()) >= 3
