"""What the book's tools and browser tests share: the pages of _toc.yml, a local server of a
built book, and the flags of headless Chromium on these machines.

Used by tools/print_pdf.py, tools/export_notebooks.py, tests/book_metrics.py,
tests/test_browser.py and tests/test_static_explorers.py (through tests/conftest.py).
"""

from __future__ import annotations

import functools
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent

# Debian's chromium headless under Playwright: without the background-networking flags it
# tries (and fails) to reach Google's hosts at start.
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run",
                  "--disable-quic"]


def toc_documents(toc_file: Path = ROOT / "_toc.yml") -> list[str]:
    """The documents of _toc.yml in reading order (``book/intro``, ``book/notation``, ...)."""
    def walk(node):
        if isinstance(node, dict):
            for key in ("root", "file"):
                if isinstance(node.get(key), str):
                    yield node[key].removesuffix(".md")
            for value in node.values():
                if isinstance(value, (dict, list)):
                    yield from walk(value)
        elif isinstance(node, list):
            for item in node:
                yield from walk(item)

    return list(walk(yaml.safe_load(Path(toc_file).read_text(encoding="utf-8"))))


class _Quiet(SimpleHTTPRequestHandler):
    def log_message(self, *args):  # keep the output clean
        pass


def serve(folder: Path):
    """Serve ``folder`` on a free port of 127.0.0.1 (a threaded http.server in a daemon
    thread); returns (base url, server). Stop it with ``server.shutdown()``."""
    server = ThreadingHTTPServer(("127.0.0.1", 0),
                                 functools.partial(_Quiet, directory=str(folder)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return f"http://127.0.0.1:{server.server_address[1]}/", server
