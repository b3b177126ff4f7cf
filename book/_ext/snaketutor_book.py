"""A small local Sphinx extension: the book reads offline and offers executed notebooks.

Loaded through ``sphinx: local_extensions`` in ``_config.yml``. It does three things:

1. **Vendored assets, served from the build.** The folder ``book/_vendor/`` (the widget
   scripts: RequireJS and ``@jupyter-widgets/html-manager``'s ``embed-amd.js``) is added to
   ``html_static_path`` *after* Jupyter Book has scanned the static folders (on
   ``config-inited``), so its ``*.js`` files are copied into ``_static/`` but not added to every
   page; myst-nb loads them only on pages with widgets (``nb_ipywidgets_js`` in ``_config.yml``).
   MathJax 3 comes from the pinned PyPI package ``sphinx-mathjax-offline`` (loaded from here, so
   that an environment installed before it was pinned still builds, with MathJax from the CDN
   and a message saying so; the browser test then fails on the external request).
2. **A guard against the network.** Any script or stylesheet of a page whose address starts with
   ``http://``, ``https://`` or ``//`` is reported as a build warning (fatal under ``-W``), so a
   CDN asset cannot slip back in unnoticed.
3. **The executed notebook as a download.** sphinx-book-theme offers the executed ``.ipynb`` in
   a page's download menu only when a launch provider (Binder, JupyterHub, Colab...) is
   configured. This copies myst-nb's executed notebook ``jupyter_execute/<page>.ipynb`` to
   ``_sources/<page>.ipynb`` and sets ``ipynb_source`` before the theme builds its buttons, so
   every chapter page offers ``.ipynb`` (with outputs) without a launch button pointing at a
   server that does not exist.
4. **Plain-text docstrings rendered as written** (the API reference, ``book/api.md``). The
   package's docstrings are numpydoc with plain-text math. Two rST/napoleon readings would
   mangle them, so they are switched off here: ``|x|`` (an absolute value) is escaped rather
   than read as an rST substitution reference, and the docstring of an attribute or a module
   constant (``horizon: float = 2.0`` and its docstring
   "T [s], the prediction horizon (Section 4: 2 s).")
   is kept as prose instead of being split at its first colon into a "type" and a description
   (napoleon's inline-attribute convention, which this package does not use). Private base
   classes are left out of a class's "Bases:" line, and "Bases: object" altogether.
5. **No thebe.** Jupyter Book always loads sphinx-thebe, whose inline script is written twice
   into every page (a JavaScript error); without a live-code button it is unhooked.
6. **Readable and accessible pages.** The book's stylesheet ``book/_static/snaketutor.css``
   (served beside the vendored assets, added to every page) gives the links in the tinted boxes
   and the widgets' primary button colours of at least 4.5:1 contrast, and lets wide math,
   tables and code scroll in their own box on a phone. The citations of the bibliography
   (docutils writes ``<div role="list" class="citation-list">`` around entries of role
   ``doc-biblioentry``, which is not a list item: an ARIA error, "required children" of a
   list) are written as list items (``role="listitem"``) on every page.
"""

from __future__ import annotations

import gzip
import re
import shutil
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)

VENDOR = Path(__file__).resolve().parent.parent / "_vendor"
#: the book's own static files (its stylesheet); only the *.css files of it are served
BOOK_STATIC = Path(__file__).resolve().parent.parent / "_static"
STYLESHEET = "snaketutor.css"
EXTERNAL_PREFIXES = ("http://", "https://", "//")


def _add_vendor_static_path(app, config) -> None:
    """Serve book/_vendor as static files; ``*.gz`` files there are unpacked first.

    The widget manager bundle (3.6 MB) is kept gzipped in the repository (0.9 MB) and unpacked
    into the build folder here, so the repository holds no large generated-looking file.
    """
    if not VENDOR.is_dir():
        logger.warning(f"snaketutor_book: the vendored assets folder {VENDOR} is missing")
        return
    target = Path(app.outdir).parent / "vendor_static"
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(VENDOR, target, ignore=shutil.ignore_patterns("*.gz", "SOURCES.txt"))
    for packed in VENDOR.rglob("*.gz"):
        unpacked = target / packed.relative_to(VENDOR).with_suffix("")
        unpacked.parent.mkdir(parents=True, exist_ok=True)
        with gzip.open(packed, "rb") as src, open(unpacked, "wb") as dst:
            shutil.copyfileobj(src, dst)
    for css in BOOK_STATIC.glob("*.css"):  # the book's stylesheet (not references.bib)
        shutil.copy2(css, target / css.name)
    if str(target) not in config.html_static_path:
        config.html_static_path.append(str(target))


def _asset_url(asset) -> str:
    # Sphinx 7 keeps JavaScript/Stylesheet objects with a .filename; older ones plain strings.
    return str(getattr(asset, "filename", asset) or "")


def _load_mathjax_offline(app) -> None:
    try:
        app.setup_extension("sphinx-mathjax-offline")  # its module name has hyphens
    except Exception as exc:  # noqa: BLE001 - ExtensionError, with the ImportError inside
        app._snaketutor_mathjax_cdn = True
        logger.warning(
            "snaketutor_book: sphinx-mathjax-offline is not installed (%s); MathJax will load "
            "from its CDN. Install the pinned requirements: pip install -r requirements.txt", exc)


def _check_offline(app, pagename, templatename, context, doctree) -> None:
    mathjax_cdn = getattr(app, "_snaketutor_mathjax_cdn", False)
    for key in ("script_files", "css_files"):
        for asset in context.get(key, ()):
            url = _asset_url(asset)
            if mathjax_cdn and url == app.config.mathjax_path:
                continue  # reported once above
            if url.startswith(EXTERNAL_PREFIXES):
                logger.warning(
                    f"page {pagename!r} loads {url} from the network; the book must read "
                    "offline: serve it from the build (see book/_ext/snaketutor_book.py)",
                    location=pagename,
                )


def _offer_executed_notebook(app, pagename, templatename, context, doctree) -> None:
    if context.get("ipynb_source"):
        return  # the theme already did it (a launch provider is configured)
    sourcename = context.get("sourcename") or ""
    if not sourcename.endswith((".md", ".md.txt")):
        return
    executed = Path(app.outdir).parent / "jupyter_execute" / f"{pagename}.ipynb"
    if not executed.is_file():
        return  # a plain Markdown page, not a notebook
    target = Path(app.outdir) / "_sources" / f"{pagename}.ipynb"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(executed, target)
    context["ipynb_source"] = f"{pagename}.ipynb"


_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")
_BARS = re.compile(r"(?<![\\|])\|(?=\S)([^|`]*?\S)\|(?!\|)")
_PROSE = ("attribute", "data", "property")


def _escape_bars(line: str) -> str:
    """Escape ``|x|`` outside inline literals, so rST does not read it as a substitution."""
    parts = _LITERAL.split(line)
    for i in range(0, len(parts), 2):  # even indices: outside literals
        parts[i] = _BARS.sub(r"\\|\1\\|", parts[i])
    return "".join(parts)


def _keep_prose_before(app, what, name, obj, options, lines) -> None:
    if what in _PROSE:
        app.env.temp_data.setdefault("snaketutor_prose", {})[name] = list(lines)


def _plain_text_after(app, what, name, obj, options, lines) -> None:
    if what in _PROSE:
        saved = app.env.temp_data.get("snaketutor_prose", {}).pop(name, None)
        if saved is not None:
            lines[:] = saved
    lines[:] = [_escape_bars(line) for line in lines]


def _public_bases(app, name, obj, options, bases) -> None:
    """Show a private base class (``_Progress``, not documented) as its own public bases."""
    public = []
    for base in bases:
        private = getattr(base, "__name__", "").startswith("_")
        for b in (base.__bases__ if private else (base,)):
            if b not in public:
                public.append(b)
    bases[:] = public


def _drop_bases_object(app, doctree) -> None:
    """Leave out the uninformative "Bases: object" line of the API reference's classes."""
    from docutils import nodes
    from sphinx import addnodes

    for content in doctree.findall(addnodes.desc_content):
        for child in list(content.children)[:1]:
            if isinstance(child, nodes.paragraph) and child.astext().strip() == "Bases: object":
                content.remove(child)


_CITATION_ENTRY = re.compile(r'(<div\b[^>]*\bclass="citation"[^>]*\brole=)"doc-biblioentry"')


def _citations_as_list_items(app, pagename, templatename, context, doctree) -> None:
    """The entries of a ``citation-list`` (``role="list"``) get ``role="listitem"``.

    docutils' HTML writer gives each citation ``role="doc-biblioentry"``, a role that DPUB-ARIA
    1.1 deprecates and that is not a list item, so the list's required children are missing
    (axe-core: aria-required-children, critical). The page's body is rewritten here, on every
    page (the bibliography and any page with a citation directive).
    """
    body = context.get("body")
    if isinstance(body, str) and 'class="citation-list"' in body:
        context["body"] = _CITATION_ENTRY.sub(r'\1"listitem"', body)


def _without_thebe(app) -> None:
    """Unhook sphinx-thebe when no launch button asks for it (Jupyter Book loads it always).

    Jupyter Book 1 with sphinx-thebe 0.3.1 writes the inline script ``const THEBE_JS_URL = ...``
    twice into every page, which the browser rejects ("Identifier 'THEBE_JS_URL' has already
    been declared"); thebe is not used by this book (no live-code button), so its scripts and
    per-page configuration are not added at all.
    """
    launch = app.config.html_theme_options.get("launch_buttons", {}) or {}
    if launch.get("thebe"):
        return
    for event in ("env-before-read-docs", "doctree-resolved"):
        for listener in list(app.events.listeners.get(event, [])):
            if getattr(listener.handler, "__module__", "").startswith("sphinx_thebe"):
                app.disconnect(listener.id)


def setup(app):
    _load_mathjax_offline(app)
    app.setup_extension("sphinx.ext.napoleon")
    app.connect("builder-inited", _without_thebe)
    app.connect("autodoc-process-bases", _public_bases)
    app.connect("doctree-read", _drop_bases_object)
    # around napoleon's own autodoc-process-docstring handler (priority 500)
    app.connect("autodoc-process-docstring", _keep_prose_before, priority=400)
    app.connect("autodoc-process-docstring", _plain_text_after, priority=600)
    app.connect("config-inited", _add_vendor_static_path)
    # priority < 501: before sphinx-book-theme's add_header_buttons reads ipynb_source
    app.connect("html-page-context", _offer_executed_notebook, priority=400)
    app.connect("html-page-context", _check_offline, priority=900)
    app.connect("html-page-context", _citations_as_list_items)
    app.add_css_file(STYLESHEET)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
