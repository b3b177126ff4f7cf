"""Collect the book's chapters (MyST-Markdown notebooks) as tests, one item per code cell.

nbval only collects ``.ipynb`` files; the chapters are jupytext MyST Markdown. This root
conftest reads each ``book/**/*.md`` chapter with jupytext and hands it to nbval's own
collector, so every code cell runs in a real kernel, in order, in ``book/`` as the working
folder (as the book build does), and a failure names the chapter, the cell and its source.

The chapters carry no stored outputs, so nbval has nothing to compare: the checks are the
assertions inside the cells. Cells tagged ``raises-exception`` may raise (nbval's rule);
``nbval-skip`` cells are skipped.
"""

from __future__ import annotations

import warnings
from collections import defaultdict

import jupytext
import pytest
from nbval.plugin import IPyNbCell, IPyNbFile, find_comment_markers, find_metadata_tags


def _is_chapter(path) -> bool:
    if path.suffix != ".md" or "book" not in path.parts or "_build" in path.parts:
        return False
    head = path.read_text(encoding="utf-8")[:600]
    return "format_name: myst" in head  # a jupytext MyST notebook, not plain Markdown


class MystNotebookFile(IPyNbFile):
    """A chapter ``book/<name>.md`` as an nbval notebook."""

    def collect(self):
        self.nb = jupytext.read(str(self.fspath), fmt="md:myst")
        self.compare_outputs = False
        cell_num = 0
        for cell in self.nb.cells:
            if cell.cell_type != "code":
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                options = defaultdict(bool, find_metadata_tags(cell.metadata))
                options.update(dict(find_comment_markers(cell.source)))
            options["check"] = False  # outputs are not compared: assertions are the checks
            yield IPyNbCell.from_parent(
                self, name=f"Cell {cell_num}", cell_num=cell_num, cell=cell, options=options
            )
            cell_num += 1


def pytest_collect_file(file_path, parent):
    if _is_chapter(file_path):
        return MystNotebookFile.from_parent(parent, path=file_path)
    return None


def pytest_collection_modifyitems(config, items):
    for item in items:
        if isinstance(item, IPyNbCell):
            item.add_marker(pytest.mark.chapter)


def pytest_configure(config):
    config.addinivalue_line("markers", "chapter: a code cell of a book chapter (run by nbval)")
