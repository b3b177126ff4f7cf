"""Write the book's pages in the canonical form jupytext writes, so JupyterLab's saves keep them.

JupyterLab (``python3 tasks.py lab``) opens every ``book/*.md`` as a notebook through jupytext and
writes it back with jupytext's writer and the repository's ``jupytext.toml`` on every save,
autosave included. A page that is not already in that form is rewritten the first time it is
opened: the YAML of its cell options re-dumped (figure captions re-wrapped at 80 columns and
quoted), its front matter re-ordered. This script writes pages in that form once, so that
opening, running and saving a chapter in JupyterLab leaves ``git status`` clean
(``tests/test_roundtrip.py`` checks that every page is in it)::

    .venv/bin/python tools/canonical_chapters.py --check              # list what would change
    .venv/bin/python tools/canonical_chapters.py book/kinematics.md   # rewrite it in place
    .venv/bin/python tools/canonical_chapters.py                      # every page of book/

Besides jupytext's own writing, one normalisation of the content: the trailing newline of a
figure caption (``caption: |`` blocks) is dropped, since jupytext would write it as a quoted
string that ends in an empty line; the caption renders the same.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

import jupytext
from jupytext.config import load_jupytext_config

ROOT = Path(__file__).resolve().parent.parent


def pages(root: Path = ROOT) -> list[Path]:
    """Every Markdown page of the book (JupyterLab opens each as a notebook)."""
    return sorted((root / "book").glob("*.md"))


def text_format(text: str) -> str:
    """The jupytext format a page is read in: MyST notebooks by their header, else Markdown."""
    head = text[: text.find("\n---\n", 4)] if text.startswith("---\n") else ""
    return "md:myst" if "format_name: myst" in head else "md"


def write_back(path: Path, nb=None, target: Path | None = None) -> str:
    """Read ``path`` with jupytext (or take ``nb``, read from it) and write it as JupyterLab would.

    Uses the ``jupytext.toml`` that applies to ``path``; writes to ``target`` when given and
    returns the text written.
    """
    config = load_jupytext_config(str(path.resolve()))
    fmt = text_format(path.read_text(encoding="utf-8"))
    if nb is None:
        nb = jupytext.read(path, fmt=fmt, config=config)
    text = jupytext.writes(nb, fmt=fmt, config=config)
    if target is not None:
        target.write_text(text, encoding="utf-8")
    return text


def canonical(path: Path) -> str:
    """The canonical text of a page (captions without their trailing newline)."""
    config = load_jupytext_config(str(path.resolve()))
    nb = jupytext.read(path, fmt=text_format(path.read_text(encoding="utf-8")), config=config)
    for cell in nb.cells:
        figure = cell.metadata.get("mystnb", {}).get("figure", {})
        if isinstance(figure.get("caption"), str):
            figure["caption"] = figure["caption"].rstrip()
    return write_back(path, nb)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", type=Path, help="pages (default: every book/*.md)")
    parser.add_argument("--check", action="store_true",
                        help="change nothing; print a diff of each page not in canonical form")
    args = parser.parse_args(argv)
    changed = 0
    for path in args.paths or pages():
        before = path.read_text(encoding="utf-8")
        after = canonical(path)
        if after == before:
            continue
        changed += 1
        if args.check:
            sys.stdout.writelines(difflib.unified_diff(
                before.splitlines(keepends=True), after.splitlines(keepends=True),
                str(path), f"{path} (canonical)"))
        else:
            path.write_text(after, encoding="utf-8")
            print(f"rewrote {path}")
    if args.check:
        print(f"{changed} page(s) not in canonical form" if changed else "every page canonical")
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
