"""Every page of the book survives JupyterLab: read and written back by jupytext, byte for byte.

``python3 tasks.py lab`` opens each ``book/*.md`` as a notebook through jupytext, and every save
(autosave too) writes it back with jupytext's writer and the repository's ``jupytext.toml``. A
page that is not already in that canonical form changes on disk as soon as it is opened and
saved. Two checks per page:

- read with jupytext and written back (into a temporary file) with the project's configuration,
  the bytes are unchanged;
- through jupytext's contents manager (the one JupyterLab's server uses), after the edits
  JupyterLab makes to an opened and executed notebook: the kernelspec it sets on starting the
  kernel, ``language_info``, outputs and execution counts, and cell metadata (``execution``
  timings, ``collapsed``, ``scrolled``, a hidden input, a collapsed heading), the page is still
  unchanged: the metadata filters of ``jupytext.toml`` and the front matter drop all of it.

A failure prints the diff; ``tools/canonical_chapters.py <page>`` writes a page in the canonical
form.
"""

from __future__ import annotations

import difflib
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import canonical_chapters  # noqa: E402

PAGES = canonical_chapters.pages(ROOT)


def _diff(before: str, after: str, name: str) -> str:
    lines = list(difflib.unified_diff(before.splitlines(keepends=True),
                                      after.splitlines(keepends=True), name, f"{name} (saved)"))
    shown = "".join(lines[:60]) + (f"... ({len(lines) - 60} more lines)" if len(lines) > 60 else "")
    return (f"{name} is not in the form jupytext writes (JupyterLab would rewrite it); "
            f"`tools/canonical_chapters.py {name}` rewrites it:\n{shown}")


def test_jupytext_config_is_found():
    from jupytext.config import load_jupytext_config

    config = load_jupytext_config(str(ROOT / "book" / "intro.md"))
    assert config is not None, "no jupytext.toml applies to book/"
    for key in ("execution", "collapsed", "scrolled", "jupyter"):
        assert f"-{key}" in config.cell_metadata_filter.split(",")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_read_and_written_back_unchanged(page, tmp_path):
    before = page.read_bytes()
    target = tmp_path / page.name
    canonical_chapters.write_back(page, target=target)
    after = target.read_bytes()
    name = page.relative_to(ROOT).as_posix()
    assert after == before, _diff(before.decode(), after.decode(), name)


def _lab_edits(nb: dict) -> None:
    """What JupyterLab changes in a notebook it opened, ran and saves (its JSON model)."""
    metadata = nb["metadata"]
    # on starting the kernel: NotebookPanel._updateSpec sets these three keys in this order
    metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3 (ipykernel)",
                              "language": "python"}
    metadata["language_info"] = {"name": "python", "version": "3.11.2", "mimetype": "text/x-python",
                                 "file_extension": ".py", "codemirror_mode": {"name": "ipython",
                                                                              "version": 3}}
    metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] == "code":
            cell["metadata"]["execution"] = {"iopub.execute_input": "2026-01-01T00:00:00.1Z",
                                             "shell.execute_reply": "2026-01-01T00:00:00.2Z"}
            cell["metadata"]["collapsed"] = False
            cell["metadata"]["scrolled"] = i % 2 == 0
            cell["execution_count"] = i + 1
            cell["outputs"] = [{"output_type": "stream", "name": "stdout", "text": "output\n"}]
            if i % 3 == 0:
                cell["metadata"]["jupyter"] = {"source_hidden": True, "outputs_hidden": False}
        elif cell["source"].lstrip().startswith("#"):
            cell["metadata"]["jp-MarkdownHeadingCollapsed"] = True


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_saved_from_jupyterlab_unchanged(page, tmp_path):
    from jupyter_server.services.contents.largefilemanager import LargeFileManager
    from jupytext.sync_contentsmanager import build_sync_jupytext_contents_manager_class

    (tmp_path / "book").mkdir()
    shutil.copy(ROOT / "jupytext.toml", tmp_path / "jupytext.toml")
    copy = tmp_path / "book" / page.name
    shutil.copy(page, copy)
    manager = build_sync_jupytext_contents_manager_class(LargeFileManager)(root_dir=str(tmp_path))
    model = manager.get(f"book/{page.name}", content=True, type="notebook")
    _lab_edits(model["content"])
    manager.save({"type": "notebook", "content": model["content"]}, f"book/{page.name}")
    before, after = page.read_text(encoding="utf-8"), copy.read_text(encoding="utf-8")
    assert after == before, _diff(before, after, page.relative_to(ROOT).as_posix())
