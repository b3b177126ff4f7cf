"""Print the built book as one PDF: every page of _toc.yml in reading order, through Chromium.

``python3 tasks.py pdf`` runs this inside .venv after making sure the HTML is built::

    .venv/bin/python tools/print_pdf.py --html _build/html --out _build/pdf/snaketutor.pdf

Offline, like the book itself: the built HTML is served on ``http://127.0.0.1:<free port>``
(RequireJS, which loads the widget manager, does not work from file://), each page is opened in
headless Chromium (Debian's ``chromium``, driven by Playwright) and printed with ``page.pdf()``,
and the per-page PDFs are merged with pypdf. Before a page is printed:

- MathJax has finished typesetting and its fonts are loaded, every image is loaded, and the
  widget manager has rendered every embedded widget view (the explorers print in their initial,
  static state: the figure their output shows);
- print CSS hides the navigation (header, sidebars, previous/next links, buttons), gives the
  article the page's width, opens every dropdown (the exercises' solutions, hidden inputs) and
  wraps long code lines instead of cutting them; a display equation, output or widget still
  wider than the column is scaled down to fit;
- links between pages lose their address (they would point at the temporary server); links
  out of the book keep theirs.

Pages are A4 with a running footer (the chapter's title, the page number, numbered through the
whole book); a title page comes first. The PDF has one bookmark per chapter of _toc.yml, in
reading order, each with its sections (Chromium's outline of the page's headings) below it.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
import time
from datetime import date
from html import escape
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bookpages import CHROMIUM_FLAGS, serve, toc_documents  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

SCALE = 0.8              # the screen layout at 80 %: about 77 characters of code per line
MARGIN_MM = {"top": 14, "bottom": 16, "left": 14, "right": 14}
# The printable width in CSS px at SCALE (A4 is 210 mm; 96 px per inch): the viewport the
# page is laid out in before it is measured and printed.
VIEWPORT = {"width": round((210 - MARGIN_MM["left"] - MARGIN_MM["right"]) / 25.4 * 96 / SCALE),
            "height": 1100}


PAGE_CSS = """
@page { size: A4; margin: %(top)smm %(right)smm %(bottom)smm %(left)smm;
  @bottom-left { content: "%(title)s"; font: 8pt sans-serif; color: #555; }
  @bottom-right { content: counter(page); font: 8pt sans-serif; color: #555; } }
html { counter-reset: page %(first_page)s; }
"""

PRINT_CSS = """
.bd-header, .bd-header-article, .header-article, .bd-sidebar-primary, .bd-sidebar-secondary,
.bd-footer, .bd-footer-article, .bd-footer-content, .prev-next-area, footer, #pst-back-to-top,
.skip-link, #pst-skip-link, .search-button-field, .sidebar-toggle, .headerlink,
button.copybtn, button.toggle-button, .toggle-hidden-note, .bd-search, .pst-js-only,
.header-article-items, .article-header-buttons, .dropdown-download-buttons,
summary .summary-right { display: none !important; }
html, body, .bd-container, .bd-container__inner, .bd-main, .bd-content, .bd-article-container,
.bd-article, .bd-page-width, article { max-width: none !important; width: auto !important;
  min-width: 0 !important; margin: 0 !important; padding: 0 !important;
  display: block !important; }
body { background: white !important; }
pre, .highlight pre, .output pre, code { white-space: pre-wrap !important;
  overflow-wrap: anywhere; overflow: visible !important; max-height: none !important; }
.cell_output, .output, .cell_input, div.highlight { overflow: visible !important;
  max-height: none !important; }
img, svg, figure { max-width: 100% !important; break-inside: avoid; }
h1, h2, h3, h4, .admonition-title, summary { break-after: avoid; }
a, a:visited { color: inherit !important; text-decoration: none !important; }
.admonition.toggle-hidden .admonition-title ~ * { height: auto !important;
  visibility: visible !important; opacity: 1 !important; }
"""

PREPARE = r"""async () => {
  const wait = ms => new Promise(r => setTimeout(r, ms));
  const report = {math: 'none', widgets: [0, 0], images: 0, scaled: 0, opened: 0};
  // MathJax: started and finished typesetting
  if (document.querySelector('script[src*="mathjax"]')) {
    for (let i = 0; i < 400 && !(window.MathJax && MathJax.startup && MathJax.startup.promise);
         i++) await wait(50);
    if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
      await MathJax.startup.promise; report.math = 'typeset';
    } else report.math = 'MathJax did not start';
  }
  // the widget manager: every embedded view rendered (it renders from the embedded state)
  const views = () => document.querySelectorAll(
    'script[type="application/vnd.jupyter.widget-view+json"]').length;
  const rendered = () => [...document.querySelectorAll(
    'script[type="application/vnd.jupyter.widget-view+json"]')].filter(s => {
      const area = s.previousElementSibling;
      return area && area.querySelector('.jupyter-widgets'); }).length;
  if (views()) {
    for (let i = 0; i < 300 && rendered() < views(); i++) await wait(100);
    await wait(500);
  }
  report.widgets = [rendered(), views()];
  // dropdowns open: the exercises' solutions (togglebutton) and hidden inputs/outputs
  document.querySelectorAll('.toggle-hidden').forEach(e => {
    e.classList.remove('toggle-hidden'); report.opened++; });
  document.querySelectorAll('details').forEach(d => { if (!d.open) report.opened++;
    d.open = true; });
  // images: loaded eagerly, all of them
  const imgs = [...document.images];
  imgs.forEach(i => { i.loading = 'eager'; });
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => {
    i.addEventListener('load', r); i.addEventListener('error', r); setTimeout(r, 15000); })));
  report.images = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  await document.fonts.ready;
  // links between the book's pages would point at this temporary server
  document.querySelectorAll('a[href]').forEach(a => {
    if (a.host === location.host) a.removeAttribute('href'); });
  await wait(100);
  // what is still wider than the column is scaled to fit it
  const wide = 'mjx-container[display="true"], .cell_output > *, .widget-subarea, ' +
               'table, .output_area, .math-wrapper';
  for (const el of document.querySelectorAll(wide)) {
    const outer = el.clientWidth || el.parentElement.clientWidth;
    if (el.scrollWidth > outer + 2 && outer > 0) {
      el.style.zoom = (outer / el.scrollWidth).toFixed(3); report.scaled++; }
  }
  // blocks kept on one page (the theme's break-inside: avoid) may break when they are long,
  // rather than leave most of a page empty: those taller than 0.6 of a page
  const pageHeight = (297 - %(vertical_mm)s) / 25.4 * 96 / %(scale)s;
  for (const el of document.querySelectorAll('.admonition, details, div.highlight, table, ' +
                                             '.cell, .cell_output, .cell_input')) {
    if (el.getBoundingClientRect().height > 0.6 * pageHeight) {
      el.style.breakInside = 'auto'; report.split = (report.split || 0) + 1; }
  }
  const h1 = document.querySelector('article h1, main h1, h1');
  report.title = h1 ? h1.innerText.replace(/#\s*$/, '').trim() : document.title;
  // a numbered chapter: its number is the first part of its sections' numbers (4.1. -> 4)
  const number = document.querySelector('article h2 .section-number, main h2 .section-number');
  const chapter = number ? number.textContent.trim().split('.')[0] : '';
  report.heading = report.title;
  // the sections' headings as a reader sees them, math as its Unicode text (assistive MathML)
  const textOf = el => {
    const copy = el.cloneNode(true);
    copy.querySelectorAll('.headerlink').forEach(a => a.remove());
    copy.querySelectorAll('mjx-container').forEach(m => {
      const mml = m.querySelector('mjx-assistive-mml');
      m.replaceWith(document.createTextNode(mml ? mml.textContent : m.textContent)); });
    return copy.textContent.replace(/\s+/g, ' ').trim(); };
  report.sections = [...document.querySelectorAll('h2, h3, h4')]
    .filter(h => !h.closest('.onlyprint, nav, .bd-sidebar-secondary, .admonition, aside') &&
                 h.getClientRects().length)
    .map(h => [Number(h.tagName[1]), textOf(h)]);
  if (/^[0-9]+$/.test(chapter)) report.title = chapter + '. ' + report.title;
  return report;
}"""

TITLE_PAGE = """<!doctype html><html><head><meta charset="utf-8"><style>
@page { size: A4; margin: 0; }
body { font-family: sans-serif; margin: 0; }
.page { height: 297mm; display: flex; flex-direction: column; justify-content: center;
  padding: 0 25mm; box-sizing: border-box; }
h1 { font-size: 26pt; margin: 0 0 8mm; line-height: 1.2; }
p { font-size: 12pt; margin: 2mm 0; color: #333; }
</style></head><body><div class="page"><h1>%(title)s</h1><p>%(author)s</p>
<p>%(edition)s</p><p>Printed from the built book on %(date)s.</p></div></body></html>"""


def _css_string(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"')


def print_book(html: Path, out: Path, edition: str, only: list[str] | None = None) -> dict:
    """Print every page of the TOC from ``html`` and merge them into ``out``; a summary."""
    from playwright.sync_api import sync_playwright
    from pypdf import PdfReader, PdfWriter

    config = yaml.safe_load((ROOT / "_config.yml").read_text(encoding="utf-8"))
    pages = toc_documents(ROOT / "_toc.yml")
    if only:  # a trial print of some pages
        pages = [p for p in pages if p in only or p.rsplit("/", 1)[-1] in only]
    missing = [p for p in pages if not (html / f"{p}.html").is_file()]
    if missing:
        sys.exit(f"print_pdf: {html} has no page for {', '.join(missing)}: build the book first")
    executable = shutil.which("chromium")
    if executable is None:
        sys.exit("print_pdf: Debian's chromium is missing (python3 tasks.py pdf installs it "
                 "as root with apt-get)")
    site, server = serve(html)
    work = Path(tempfile.mkdtemp(prefix="snaketutor-pdf-"))
    chapters, summary = [], {"pages": {}}
    started = time.perf_counter()
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=executable, headless=True,
                                                 args=CHROMIUM_FLAGS)
            context = browser.new_context(viewport=VIEWPORT)
            context.route("**/*", lambda route: route.continue_()
                          if route.request.url.startswith((site, "data:", "blob:"))
                          else route.abort())
            tab = context.new_page()
            tab.emulate_media(media="print")
            tab.set_content(TITLE_PAGE % {
                "title": escape(config.get("title", "snaketutor")),
                "author": escape(config.get("author", "")), "edition": escape(edition),
                "date": date.today().isoformat()})
            title_pdf = work / "000-title.pdf"
            tab.pdf(path=str(title_pdf), prefer_css_page_size=True)
            printed = len(PdfReader(title_pdf).pages)
            for i, doc in enumerate(pages, start=1):
                tab.goto(site + f"{doc}.html", wait_until="load", timeout=120_000)
                tab.add_style_tag(content=PRINT_CSS)
                report = tab.evaluate(PREPARE % {
                    "vertical_mm": MARGIN_MM["top"] + MARGIN_MM["bottom"], "scale": SCALE})
                tab.add_style_tag(content=PAGE_CSS % {
                    **MARGIN_MM, "first_page": printed,
                    "title": _css_string(report["title"])})
                tab.wait_for_timeout(200)
                target = work / f"{i:03d}-{doc.replace('/', '_')}.pdf"
                tab.pdf(path=str(target), scale=SCALE, print_background=True,
                        prefer_css_page_size=True, outline=True, tagged=True)
                count = len(PdfReader(target).pages)
                chapters.append((report["title"], report["sections"], target, printed))
                printed += count
                summary["pages"][doc] = {**report, "pdf_pages": count}
                print(f"  {doc}: {count} pages, {report['images']} images, widgets "
                      f"{report['widgets'][0]}/{report['widgets'][1]}, math {report['math']}, "
                      f"{report['opened']} dropdowns opened, {report['scaled']} scaled",
                      flush=True)
            browser.close()
        writer = PdfWriter()
        writer.append(str(title_pdf), import_outline=False)
        for title, sections, pdf, start in chapters:
            writer.append(str(pdf), import_outline=False)
            parent = writer.add_outline_item(title=title, page_number=start)
            _copy_sections(PdfReader(pdf), writer, start, parent, sections)
        writer.add_metadata({"/Title": config.get("title", "snaketutor"),
                             "/Author": config.get("author", ""), "/Subject": edition,
                             "/Creator": "tools/print_pdf.py (Chromium through Playwright)"})
        writer.page_mode = "/UseOutlines"
        out.parent.mkdir(parents=True, exist_ok=True)
        with open(out, "wb") as fh:
            writer.write(fh)
    finally:
        server.shutdown()
        server.server_close()
        shutil.rmtree(work, ignore_errors=True)
    summary.update(total_pages=printed, seconds=round(time.perf_counter() - started, 1),
                   bytes=out.stat().st_size)
    return summary


_NUMBER = re.compile(r"^\s*(\d+(?:\.\d+)*\.)\s")


def _key(title: str) -> str:
    """A heading's section number ("4.1."), or its letters when it has none."""
    match = _NUMBER.match(title)
    return match.group(1) if match else re.sub(r"[^A-Za-z]+", "", title).lower()


def _copy_sections(reader, writer, offset: int, parent, sections) -> None:
    """The page's sections as bookmarks below the chapter's, where Chromium's outline has them.

    Chromium's outline of the page (``tagged=True``) gives each heading's page and position,
    but drops the math from its titles (and doubles some); the titles come from the page
    itself (``sections``: level and text), matched to the outline by section number.
    """
    from pypdf.generic import Fit

    where = []  # (key, page, fit) of the outline's entries, in document order

    def flatten(items):
        for item in items:
            if isinstance(item, list):
                flatten(item)
            else:
                fit = Fit.xyz(left=item.left, top=item.top) if item.top is not None \
                    else Fit.fit()
                where.append((_key(item.title), reader.get_destination_page_number(item), fit))

    flatten(reader.outline)
    parents = {1: parent}  # heading level -> the bookmark its subsections go under
    at, top = 0, min((level for level, _ in sections), default=2)
    for level, title in sections:
        key = _key(title)
        found = next((i for i in range(at, len(where)) if where[i][0] == key), None)
        if found is None:
            continue  # not in Chromium's outline: no position known
        at = found + 1
        _, page, fit = where[found]
        depth = level - top + 1
        under = parents.get(depth, parent)
        parents[depth + 1] = writer.add_outline_item(title=title, page_number=offset + page,
                                                    parent=under, fit=fit)
        for deeper in [d for d in parents if d > depth + 1]:
            del parents[deeper]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--html", type=Path, default=ROOT / "_build" / "html",
                        help="the built book (a folder with index.html)")
    parser.add_argument("--out", type=Path, default=ROOT / "_build" / "pdf" / "snaketutor.pdf")
    parser.add_argument("--edition", default="The full edition, with the exercises' solutions.")
    parser.add_argument("--summary", type=Path, help="write what was printed as JSON here")
    parser.add_argument("--pages", nargs="+", help="print only these pages (a trial)")
    args = parser.parse_args(argv)
    summary = print_book(args.html.resolve(), args.out.resolve(), args.edition, args.pages)
    if args.summary:
        args.summary.write_text(json.dumps(summary, indent=1), encoding="utf-8")
    print(f"\n{summary['total_pages']} pages, {summary['bytes'] / 1e6:.1f} MB in "
          f"{summary['seconds']:.0f} s: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
