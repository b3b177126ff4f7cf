"""The rendered book, tested as a reader sees it: every page in headless Chromium, offline.

The book is built once per test run (the full build, every chapter executed, with the flags
of ``python3 tasks.py book``: ``-W -n``; the ``built_book`` fixture of tests/conftest.py, shared
with the PDF and student-edition tests) into a temporary folder and served over
``http://127.0.0.1`` by a threaded ``http.server`` (file:// breaks RequireJS in some cases).
Every page is then opened in Debian's ``chromium`` driven by Playwright, and must show:

- no console error, no uncaught exception, no failed request (network error or HTTP >= 400);
- no request leaving 127.0.0.1 (every other address is intercepted, refused and reported);
- MathJax finished (``MathJax.startup.promise``), no math left untypeset and no TeX error;
- every image loaded (``naturalWidth > 0``);
- on pages with embedded widget state: every widget view rendered by the widget manager
  (``.jupyter-widgets`` elements, sliders included), with the initial output;
- every exercise solution dropdown and every hidden input opening when clicked.

Every page is also measured as a reader reads it (``tests/book_metrics.py``, whose definitions
these tests use) and must show, page by page:

- at a 1280 px window, no display equation wider than its column;
- no image without alt text (figures included: a figure cell's ``mystnb: image: alt:``);
- no word about how the book was made ("issue", ...);
- no serious or critical violation of axe-core's WCAG 2 A/AA audit (axe-core from the pinned
  PyPI package axe-playwright-python, read from disk);
- at a phone's 390 px, nothing cut off and nothing sticking out of the screen (what is wider
  scrolls in its own box);

and over the whole book: at most 5 % of the visible code cells (and of the printed outputs)
scroll sideways, and at most 10 % of the visible code cells are checks (``assert``).

A full-page screenshot of each page goes to ``artifacts/screenshots/`` (ignored by git).
Without a browser (no ``chromium``: ``python3 tasks.py test`` installs it as root with apt-get)
or without Playwright the browser tests are skipped, with the reason. The checks of the built
HTML itself (internal links and anchors, no external asset, a downloadable executed notebook
per chapter) need no browser and always run.

Set ``SNAKETUTOR_BUILT_BOOK=<folder with index.html>`` to reuse a finished build while
working on these tests; without it the book is built, as in CI.
"""

from __future__ import annotations

import html.parser
import importlib.util
import json
import re
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCREENSHOTS = ROOT / "artifacts" / "screenshots"


WIDGET_STATE = "application/vnd.jupyter.widget-state+json"


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: the measurements of a rendered page (what overflows, scrolls, is clipped; the axe audit)
metrics = _load("snaketutor_book_metrics", ROOT / "tests" / "book_metrics.py")
sys.path.insert(0, str(ROOT / "tools"))
from bookpages import serve, toc_documents  # noqa: E402

# Pages Sphinx and its extensions generate besides the chapters.
GENERATED_PAGES = ["index", "genindex", "search", "py-modindex", "prf-prf"]
PAGES = [f"{name}.html" for name in toc_documents() + GENERATED_PAGES]


# --------------------------------------------------------------------------------------------
# the build and the server
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def site(built_book):
    """The built book served on http://127.0.0.1:<free port>/ (a threaded http.server)."""
    url, server = serve(built_book)
    yield url
    server.shutdown()
    server.server_close()


# --------------------------------------------------------------------------------------------
# in the browser, page by page
# --------------------------------------------------------------------------------------------

MATHJAX_DONE = """async () => {
  if (!document.querySelector('script[src*="mathjax"]')) return 'no math on this page';
  for (let i = 0; i < 400; i++) {
    if (window.MathJax && MathJax.startup && MathJax.startup.promise) break;
    await new Promise(r => setTimeout(r, 50));
  }
  if (!(window.MathJax && MathJax.startup && MathJax.startup.promise)) \
return 'MathJax did not start';
  await MathJax.startup.promise;
  return 'typeset';
}"""

RAW_TEX = r"""() => {
  const skip = 'script, style, pre, code, textarea, noscript, mjx-container, .highlight';
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT, {
    acceptNode: n => (n.parentElement && !n.parentElement.closest(skip))
      ? NodeFilter.FILTER_ACCEPT : NodeFilter.FILTER_REJECT});
  const raw = [];
  while (walker.nextNode()) {
    const t = walker.currentNode.nodeValue;
    if (/\\\(|\\\[|\$\$|\$[^$\s][^$]*\$/.test(t)) raw.push(t.trim().slice(0, 100));
  }
  const untypeset = [...document.querySelectorAll('.math')]
    .filter(e => !e.querySelector('mjx-container')).map(e => e.textContent.trim().slice(0, 100));
  const errors = [...document.querySelectorAll('mjx-merror')]
    .map(e => (e.getAttribute('data-mjx-error') || e.textContent).slice(0, 100));
  return {raw, untypeset, errors};
}"""

IMAGES = """async () => {
  const imgs = [...document.images];
  imgs.forEach(i => { i.loading = 'eager'; });
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => {
    i.addEventListener('load', r); i.addEventListener('error', r); setTimeout(r, 15000); })));
  return {count: imgs.length,
          broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0))\
.map(i => i.currentSrc || i.src)};
}"""

WIDGET_VIEWS = """() => {
  const views = \
[...document.querySelectorAll('script[type="application/vnd.jupyter.widget-view+json"]')];
  const rendered = views.filter(s => {
    const area = s.previousElementSibling;
    return area && area.classList.contains('widget-subarea') && \
area.querySelector('.jupyter-widgets');
  });
  return {views: views.length, rendered: rendered.length};
}"""

WIDGET_DETAILS = """() => {
  const areas = [...document.querySelectorAll('.widget-subarea')];
  return areas.map(a => {
    const outputs = [...a.querySelectorAll('.widget-output')];
    const filled = outputs.filter(o => o.textContent.trim() || o.querySelector('img, svg, canvas'));
    return {elements: a.querySelectorAll('.jupyter-widgets').length,
            sliders: a.querySelectorAll('.widget-slider, .widget-hslider').length,
            controls: a.querySelectorAll('input, select, button, textarea, .widget-slider').length,
            outputs: outputs.length, filled: filled.length,
            images: a.querySelectorAll('img').length};
  });
}"""


def _is_local(url: str) -> bool:
    parts = urlsplit(url)
    if parts.scheme in ("data", "blob", "about", "chrome-error"):
        return True
    return parts.scheme in ("http", "https") and parts.hostname in ("127.0.0.1", "localhost")


@pytest.mark.parametrize("page", PAGES)
def test_page_in_the_browser(page, site, built_book, browser):
    if not (built_book / page).is_file():
        if page.removesuffix(".html") in GENERATED_PAGES:
            pytest.skip(f"Sphinx generated no {page} for this book")
        pytest.fail(f"{page} is in _toc.yml but was not built", pytrace=False)
    problems: list[str] = []
    external: list[str] = []
    context = browser.new_context(viewport={"width": 1280, "height": 900})

    def route(route_):
        url = route_.request.url
        if _is_local(url):
            route_.continue_()
        else:
            external.append(url)
            route_.abort()

    context.route("**/*", route)
    tab = context.new_page()
    tab.on("console", lambda msg: msg.type == "error" and problems.append(
        f"console error: {msg.text} (at {msg.location.get('url', '?')}:"
        f"{msg.location.get('lineNumber', '?')})"))
    tab.on("pageerror", lambda exc: problems.append(f"uncaught exception: {exc}"))
    tab.on("requestfailed", lambda req: _is_local(req.url) and problems.append(
        f"request failed: {req.url} ({req.failure})"))
    tab.on("response", lambda resp: resp.status >= 400 and problems.append(
        f"HTTP {resp.status}: {resp.url}"))
    try:
        tab.goto(site + page, wait_until="load", timeout=60_000)
        if page == "index.html":  # a meta refresh to the root chapter
            tab.wait_for_url(re.compile(r".*/book/.*\.html$"), timeout=15_000)
            tab.wait_for_load_state("load")
        html_text = tab.content()

        state = tab.evaluate(MATHJAX_DONE)
        if state == "MathJax did not start":
            problems.append("MathJax did not start")
        tex = tab.evaluate(RAW_TEX)
        problems += [f"raw TeX left in the text: {t!r}" for t in tex["raw"][:5]]
        problems += [f"math not typeset: {t!r}" for t in tex["untypeset"][:5]]
        problems += [f"TeX error in MathJax: {t!r}" for t in tex["errors"][:5]]

        images = tab.evaluate(IMAGES)
        problems += [f"image did not load: {src}" for src in images["broken"]]

        if WIDGET_STATE in html_text:
            _check_widgets(tab, problems)

        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        # the whole page, but for the longest ones (the API reference) the first screens:
        # a full-page screenshot of them takes minutes on a busy machine
        tall = tab.evaluate("document.documentElement.scrollHeight") > 30_000
        tab.screenshot(path=str(SCREENSHOTS
                                / (page.removesuffix(".html").replace("/", "__") + ".png")),
                       full_page=not tall, timeout=120_000)

        _check_dropdowns(tab, problems)
    finally:
        context.close()
    if external:
        problems.insert(0, f"{len(external)} request(s) left 127.0.0.1 (refused): "
                           + ", ".join(sorted(set(external))[:10]))
    assert not problems, f"{page}:\n  " + "\n  ".join(problems)


def _check_widgets(tab, problems: list[str]) -> None:
    try:
        tab.wait_for_function(
            "() => { const v = document.querySelectorAll("
            "'script[type=\"application/vnd.jupyter.widget-view+json\"]');"
            " return v.length > 0 && "
            "document.querySelectorAll('.widget-subarea .jupyter-widgets').length > 0; }",
            timeout=30_000)
        tab.wait_for_timeout(500)  # let the remaining views attach
    except Exception:  # noqa: BLE001 - reported below with the counts
        pass
    counts = tab.evaluate(WIDGET_VIEWS)
    if counts["views"] == 0 or counts["rendered"] < counts["views"]:
        problems.append(f"widgets not rendered: {counts['rendered']} of {counts['views']} widget "
                        "views have a .jupyter-widgets element (the embedded state is there, so "
                        "the widget manager did not render it)")
        return
    for i, area in enumerate(tab.evaluate(WIDGET_DETAILS)):
        if area["controls"] == 0:
            problems.append(f"widget {i + 1}: rendered without any control (slider, box, button)")
        if area["outputs"] and not area["filled"]:
            problems.append(f"widget {i + 1}: none of its {area['outputs']} outputs shows the "
                            "initial output (figure or text) from the embedded state")


def _check_dropdowns(tab, problems: list[str]) -> None:
    """Exercise solutions (sphinx-exercise + togglebutton) and hidden inputs open on a click."""
    solutions = tab.locator("div.solution.dropdown")
    for i in range(solutions.count()):
        solution = solutions.nth(i)
        body = solution.locator(":scope > :not(.admonition-title)").first
        label = solution.get_attribute("id") or f"solution {i + 1}"
        if body.count() == 0:
            problems.append(f"{label}: the solution dropdown is empty")
            continue
        if body.is_visible():
            problems.append(f"{label}: the solution shows before it is opened (the dropdown "
                            "was not set up)")
            continue
        solution.locator(":scope > .admonition-title").click()
        # open = some part of the body shows (its first part may be an empty, output-less cell)
        shown = solution.locator(":scope > :not(.admonition-title)").filter(visible=True)
        try:
            shown.first.wait_for(state="visible", timeout=5_000)
        except Exception:  # noqa: BLE001
            problems.append(f"{label}: the solution dropdown did not open when clicked")
    hidden = tab.locator("details.hide")
    for i in range(hidden.count()):
        details = hidden.nth(i)
        content = details.locator(":scope > :not(summary)").first
        details.locator(":scope > summary").click()
        try:
            content.wait_for(state="visible", timeout=5_000)
        except Exception:  # noqa: BLE001
            problems.append(f"hidden input {i + 1}: did not open when clicked")


# --------------------------------------------------------------------------------------------
# in the browser, measured: readability and accessibility (tests/book_metrics.py)
# --------------------------------------------------------------------------------------------

#: the pages measured: every page but index.html (a redirect to the first chapter)
MEASURED = [page for page in PAGES if page != "index.html"]
MAX_SCROLLING = 0.05     # share of the visible code cells (and printed outputs) that scroll
MAX_CHECKS = 0.10        # share of the visible code cells that are checks


@pytest.fixture(scope="session")
def measured(site, built_book, browser):
    """``measured(page)``: the metrics of a page (tests/book_metrics.py), measured once."""
    cache: dict[str, dict | None] = {}
    context = browser.new_context(viewport=metrics.DESKTOP)
    context.route("**/*", lambda r: r.continue_() if _is_local(r.request.url) else r.abort())
    tab = context.new_page()

    def measure(page: str):
        if page not in cache:
            if not (built_book / page).is_file():
                cache[page] = None
            else:
                cache[page] = metrics.measure_page(tab, site + page, axe=True)
        if cache[page] is None:
            if page.removesuffix(".html") in GENERATED_PAGES:
                pytest.skip(f"Sphinx generated no {page} for this book")
            pytest.fail(f"{page} is in _toc.yml but was not built", pytrace=False)
        return cache[page]

    yield measure
    context.close()


def _fail_with(page: str, what: str, items: list[str]) -> None:
    if items:
        pytest.fail(f"{page}: {len(items)} {what}:\n  " + "\n  ".join(items), pytrace=False)


@pytest.mark.parametrize("page", MEASURED)
def test_display_math_fits_its_column(page, measured):
    """(a) At 1280 px no display equation is wider than its column (less its number)."""
    _fail_with(page, "display equation(s) wider than the column at a 1280 px window (split "
               "them with aligned, one relation per line)", measured(page)["overflowing"])


@pytest.mark.parametrize("page", MEASURED)
def test_images_have_alt_text(page, measured):
    """(b) Every image says what it shows (a figure cell's ``mystnb: image: alt:``)."""
    _fail_with(page, "image(s) without alt text (none, or only the file name)",
               measured(page)["images"])


@pytest.mark.parametrize("page", MEASURED)
def test_no_words_about_how_the_book_was_made(page, measured):
    """(c) The book speaks of its subject only ("issue", "commissioned", ... never)."""
    _fail_with(page, "sentence(s) about how the book was made", measured(page)["process_words"])


@pytest.mark.parametrize("page", MEASURED)
def test_no_serious_accessibility_violation(page, measured):
    """(d) axe-core's WCAG 2 A/AA audit finds no serious or critical violation."""
    found = [f"{v['impact']} {v['id']}: {v['help']}; {v['nodes']} element(s), e.g. "
             + "; ".join(f"{t} ({s})" if s else t
                         for t, s in zip(v["targets"], v["summary"], strict=False))
             for v in measured(page)["axe"] if v["impact"] in metrics.SERIOUS]
    _fail_with(page, "serious or critical accessibility violation(s) (axe-core, WCAG 2 A/AA)",
               found)


@pytest.mark.parametrize("page", MEASURED)
def test_nothing_is_cut_off_on_a_phone(page, measured):
    """(e) At 390 px what is wider than the screen scrolls in its own box: never clipped."""
    m = measured(page)
    _fail_with(page, f"element(s) cut off or sticking out of a {m['screen']} px wide screen "
               f"(the page is {m['page_width']} px wide)", m["clipped"] + m["sticking_out"])


def _book_share(measured, key: str, total: str) -> tuple[int, int, list[str]]:
    count, of, lines = 0, 0, []
    for page in MEASURED:
        try:
            m = measured(page)
        except pytest.skip.Exception:
            continue
        items = m[key]
        count, of = count + len(items), of + m[total]
        if items:
            lines.append(f"{page}: {len(items)} of {m[total]}")
            lines += [f"    {item}" for item in items]
    return count, of, lines


def _share(count: int, of: int) -> float:
    return count / of if of else 0.0


def test_few_code_cells_scroll(measured):
    """(f) At most 5 % of the visible code cells, and of the printed outputs, scroll at 1280 px
    (the column holds about 77 characters of code)."""
    cells, visible, cell_lines = _book_share(measured, "scrolling", "visible")
    outputs, shown, output_lines = _book_share(measured, "outputs", "shown_outputs")
    problems = []
    if _share(cells, visible) > MAX_SCROLLING:
        problems.append(f"{cells} of the book's {visible} visible code cells "
                        f"({100 * _share(cells, visible):.0f} %) scroll sideways at 1280 px; at "
                        f"most {100 * MAX_SCROLLING:.0f} % may (keep code lines to 76 "
                        "characters):\n  " + "\n  ".join(cell_lines))
    if _share(outputs, shown) > MAX_SCROLLING:
        problems.append(f"{outputs} of the book's {shown} printed outputs "
                        f"({100 * _share(outputs, shown):.0f} %) scroll sideways at 1280 px; at "
                        f"most {100 * MAX_SCROLLING:.0f} % may (print lines of at most 76 "
                        "characters):\n  " + "\n  ".join(output_lines))
    assert not problems, "\n".join(problems)


def test_few_visible_code_cells_are_checks(measured):
    """(g) At most 10 % of the visible code cells are checks (an ``assert``): the checks stay,
    in cells tagged remove-input or remove-cell."""
    checks, visible, lines = _book_share(measured, "checks", "visible")
    assert _share(checks, visible) <= MAX_CHECKS, (
        f"{checks} of the book's {visible} visible code cells "
        f"({100 * _share(checks, visible):.0f} %) are checks (assert); at most "
        f"{100 * MAX_CHECKS:.0f} % may (tag the others remove-input or remove-cell):\n  "
        + "\n  ".join(lines))


def test_every_built_page_is_checked(built_book):
    built = {p.relative_to(built_book).as_posix() for p in built_book.rglob("*.html")
             if "_static" not in p.parts}
    assert built <= set(PAGES), (
        f"pages built but not opened in the browser: {sorted(built - set(PAGES))}")


# --------------------------------------------------------------------------------------------
# the built HTML, without a browser
# --------------------------------------------------------------------------------------------

LOADING = {  # (tag, attribute) pairs that make the browser load something
    ("script", "src"), ("img", "src"), ("iframe", "src"), ("source", "src"), ("video", "src"),
    ("audio", "src"), ("embed", "src"), ("object", "data"), ("input", "src"),
}
LINK_LOADS = {"stylesheet", "preload", "modulepreload", "icon", "shortcut", "manifest", "prefetch"}


class _Collector(html.parser.HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.refs: list[tuple[str, str, str]] = []   # (tag, attribute, value)
        self.loads: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name"):
            if attrs.get(key) and (key == "id" or tag == "a"):
                self.ids.add(attrs[key])
        for attribute in ("href", "src", "data"):
            value = attrs.get(attribute)
            if value is None:
                continue
            self.refs.append((tag, attribute, value))
            external = value.startswith(("http://", "https://", "//"))
            rel = set((attrs.get("rel") or "").lower().split())
            if external and ((tag, attribute) in LOADING or (tag == "link" and rel & LINK_LOADS)):
                self.loads.append(f"<{tag} {attribute}={value}>")


@pytest.fixture(scope="session")
def parsed_pages(built_book):
    pages = {}
    for path in built_book.rglob("*.html"):
        if "_static" in path.relative_to(built_book).parts:
            continue
        collector = _Collector()
        collector.feed(path.read_text(encoding="utf-8", errors="replace"))
        pages[path] = collector
    return pages


def test_internal_links_and_anchors_resolve(built_book, parsed_pages):
    broken = []
    ids_of = {path.resolve(): c.ids for path, c in parsed_pages.items()}
    for path, collector in parsed_pages.items():
        for tag, attribute, value in collector.refs:
            if value.startswith(("http://", "https://", "//", "mailto:", "javascript:", "data:",
                                 "tel:")) or tag in ("meta",):
                continue
            parts = urlsplit(value)
            target = (path.parent / unquote(parts.path)).resolve() if parts.path else path.resolve()
            where = f"{path.relative_to(built_book)}: <{tag} {attribute}={value}>"
            if parts.path and not target.exists():
                shown = (target.relative_to(built_book.resolve())
                         if target.is_relative_to(built_book.resolve()) else target)
                broken.append(f"{where} -> no file {shown}")
                continue
            if target.is_dir():
                target = target / "index.html"
            if parts.fragment and target.suffix == ".html":
                ids = ids_of.get(target)
                if ids is None:  # a page outside the parsed set (e.g. _static)
                    continue
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{where} -> no element with id {parts.fragment!r}")
    assert not broken, f"{len(broken)} broken internal link(s):\n  " + "\n  ".join(broken[:50])


def test_nothing_is_loaded_from_the_network(built_book, parsed_pages):
    loads = [f"{path.relative_to(built_book)}: {load}"
             for path, c in parsed_pages.items() for load in c.loads]
    css_urls = []
    url_in_css = re.compile(r"""(?:@import\s+(?:url\()?|url\()\s*['"]?((?:https?:)?//[^'")\s]+)""")
    for css in built_book.joinpath("_static").rglob("*.css"):
        for match in url_in_css.finditer(css.read_text(encoding="utf-8", errors="replace")):
            css_urls.append(f"{css.relative_to(built_book)}: {match.group(1)}")
    assert not loads + css_urls, (
        "assets loaded from the network:\n  " + "\n  ".join(loads + css_urls))


def test_citation_lists_hold_list_items(built_book, parsed_pages):
    """docutils' ``<div role="list" class="citation-list">`` holds entries of role
    ``doc-biblioentry``, not list items (an ARIA error); book/_ext makes them list items."""
    entry = re.compile(r'<div\b[^>]*\bclass="citation"[^>]*>')
    wrong = []
    for path in parsed_pages:
        page = path.read_text(encoding="utf-8", errors="replace")
        for tag in entry.findall(page):
            if 'role="listitem"' not in tag:
                wrong.append(f"{path.relative_to(built_book)}: {tag}")
    assert not wrong, (f"{len(wrong)} citation(s) in a role=list without role=listitem:\n  "
                       + "\n  ".join(wrong[:10]))


def test_mathjax_and_widget_scripts_are_served_from_the_build(built_book):
    assert (built_book / "_static" / "mathjax" / "tex-chtml.js").is_file()
    fonts = list((built_book / "_static" / "mathjax" / "output" / "chtml" / "fonts")
                 .rglob("*.woff"))
    assert fonts, "MathJax's CHTML fonts are missing from the build"
    for name in ("require.js", "embed-amd.js"):
        assert (built_book / "_static" / "jupyter-widgets" / name).stat().st_size > 10_000


def _notebook_chapters() -> list[str]:
    return [doc for doc in toc_documents()
            if "format_name: myst" in (ROOT / f"{doc}.md").read_text(encoding="utf-8")[:600]]


@pytest.mark.parametrize("doc", _notebook_chapters())
def test_each_chapter_offers_its_executed_notebook(doc, built_book):
    page = (built_book / f"{doc}.html").read_text(encoding="utf-8")
    link = re.search(r'href="([^"]+\.ipynb)"', page)
    assert link, f"{doc}.html has no .ipynb download link"
    notebook = json.loads((built_book / f"{doc}.html").parent.joinpath(link.group(1))
                          .resolve().read_text(encoding="utf-8"))
    code = [c for c in notebook["cells"] if c["cell_type"] == "code"]
    assert code and any(c.get("outputs") for c in code), f"{link.group(1)} has no outputs"
    assert all(c.get("execution_count") for c in code if "".join(c["source"]).strip()), (
        f"{link.group(1)} has code cells that were not executed")
    if WIDGET_STATE in page:
        state = notebook["metadata"].get("widgets", {}).get(WIDGET_STATE, {}).get("state")
        assert state, f"{link.group(1)} lost the widget state the page embeds"
