"""The exported notebooks (``python3 tasks.py export``, tools/export_notebooks.py) stand alone.

A chapter with an explorer (kinematics) is exported into a temporary folder, as the command does,
and read back:

- the widget state is stored (the notebook metadata's ``widgets`` key holds every model a widget
  view shows), so JupyterLab draws the explorer before the notebook is run;
- the notebook is signed by this machine's notary (JupyterLab trusts it here), and each widget
  view also carries its first figure as ``image/png`` with a sentence as ``text/plain``, which an
  untrusted copy (on a hub) shows instead of ``VBox(children=...``;
- copied alone into an empty folder, it runs top to bottom in a fresh kernel (nbclient).

Every chapter is also read for what would tie its notebook to the repository: a code cell that
opens a path outside the notebook's own folder (``../``). ``SNAKETUTOR_EXPORT_ALL=1`` exports
every chapter and runs each alone (several minutes).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import export_notebooks  # noqa: E402

CHAPTERS = export_notebooks.toc_chapters()
QUICK = ["kinematics", "benchmark"]  # an explorer; a page that shows a record the package ships
ALL = os.environ.get("SNAKETUTOR_EXPORT_ALL") == "1"
WIDGET_STATE, WIDGET_VIEW = export_notebooks.WIDGET_STATE, export_notebooks.WIDGET_VIEW


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("notebooks")
    names = [c.stem for c in CHAPTERS] if ALL else QUICK
    result = subprocess.run([sys.executable, str(ROOT / "tools" / "export_notebooks.py"),
                             *names, "--out", str(out)],
                            cwd=ROOT, capture_output=True, text=True, timeout=3600)
    assert result.returncode == 0, f"export failed:\n{result.stdout[-3000:]}{result.stderr}"
    return out


def _views(nb) -> list[dict]:
    return [output["data"] for cell in nb.cells for output in cell.get("outputs", [])
            if WIDGET_VIEW in output.get("data", {})]


def _model_ids(state: dict, model_id: str) -> set[str]:
    found, stack = set(), [model_id]
    while stack:
        current = stack.pop()
        if current in found:
            continue
        found.add(current)
        stack.extend(export_notebooks._model_ids(state.get(current, {}).get("state", {})))
    return found


def test_the_widget_state_is_stored(exported):
    nb = nbformat.read(exported / "kinematics.ipynb", as_version=4)
    views = _views(nb)
    assert views, "the kinematics chapter shows its explorer"
    state = nb.metadata["widgets"][WIDGET_STATE]["state"]
    for view in views:
        needed = _model_ids(state, view[WIDGET_VIEW]["model_id"])
        assert needed <= set(state), f"models missing from the state: {needed - set(state)}"
        assert len(needed) > 5, "the explorer's controls and output are in the state"
    assert "jupytext" not in nb.metadata


def test_trusted_here_and_a_figure_where_untrusted(exported):
    from nbformat.sign import NotebookNotary

    nb = nbformat.read(exported / "kinematics.ipynb", as_version=4)
    assert NotebookNotary().check_signature(nb), "the export is not signed (trusted) here"
    for view in _views(nb):
        assert view.get("image/png"), "no figure for an untrusted notebook to show"
        assert not view["text/plain"].startswith(("VBox(", "HBox(")), view["text/plain"]


@pytest.mark.parametrize("name", [c.stem for c in CHAPTERS] if ALL else QUICK)
def test_an_exported_notebook_runs_alone(name, exported, tmp_path):
    from nbclient import NotebookClient

    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy(exported / f"{name}.ipynb", alone)
    nb = nbformat.read(alone / f"{name}.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(alone)}}).execute()


LEAVES_ITS_FOLDER = re.compile(r"""["'](\.\./[^"']*)["']""")


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_no_chapter_reads_files_of_the_repository(chapter):
    """A page reads nothing outside its folder: the benchmark records it shows are the
    package's data (snaketutor.book.records), found wherever the package is installed."""
    nb = jupytext.read(chapter, fmt="md:myst")
    paths = [(i, m.group(1)) for i, cell in enumerate(nb.cells) if cell.cell_type == "code"
             for m in LEAVES_ITS_FOLDER.finditer(cell.source)]
    assert not paths, (
        f"{chapter.name} reads {', '.join(p for _, p in paths)} (cells "
        f"{', '.join(str(i) for i, _ in paths)}): its exported notebook cannot run alone on a "
        "hub; compute it in the chapter or ship it with the package")
