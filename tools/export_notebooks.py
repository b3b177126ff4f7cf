"""Export the chapters as executed notebooks (.ipynb) for a course's hub: ``notebooks/``.

``python3 tasks.py export`` runs this inside .venv::

    .venv/bin/python tools/export_notebooks.py [CHAPTER ...] [--no-solutions] [--out DIR]

Each chapter of _toc.yml that is a notebook (or each one named: ``kinematics guidance``) is read
with jupytext, executed by nbclient in ``book/`` as the working folder (as the book build does)
and written to ``notebooks/<chapter>.ipynb`` (``--out`` for another folder), with:

- every output, and the **widget state** (nbclient's ``store_widget_state``, in the notebook
  metadata's ``widgets`` key), so that JupyterLab draws the explorers, with their initial
  figure, before the notebook is run;
- a **signature** from this machine's notebook notary (``jupyter trust``), since JupyterLab
  renders widgets only in trusted notebooks; on another machine (a hub) the notebook opens
  untrusted until *File > Trust Notebook* or ``jupyter trust notebooks/*.ipynb``, and meanwhile
- each explorer's **static state as a picture**: its output bundle gets the first figure of
  its initial output as ``image/png`` (a safe type, shown in an untrusted notebook instead of
  the widget) and a sentence as ``text/plain`` in place of ``VBox(children=...``;
- with ``--no-solutions``: the exercises' solutions (their text and code) left out after the
  whole chapter ran, so every other output is there (tools/solutions.py).

The notebooks need the package (``pip install -r requirements.txt`` and ``pip install .``) and
nothing else of the repository: a chapter that reads a file of the repository cannot run alone
(tests/test_export.py runs exported notebooks alone in an empty folder).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient
from nbformat.sign import NotebookNotary

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from bookpages import toc_documents  # noqa: E402
from solutions import without_solutions  # noqa: E402

WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
UNTRUSTED_TEXT = ("An interactive explorer (a widget). It shows once the notebook is trusted "
                  "(File > Trust Notebook) or this cell runs; shown meanwhile: its first figure.")


def toc_chapters() -> list[Path]:
    """The notebook chapters of _toc.yml, in reading order."""
    paths = [ROOT / f"{doc}.md" for doc in toc_documents(ROOT / "_toc.yml")]
    return [p for p in paths
            if p.is_file() and "format_name: myst" in p.read_text(encoding="utf-8")[:600]]


def _model_ids(value):
    if isinstance(value, str) and value.startswith("IPY_MODEL_"):
        yield value.removeprefix("IPY_MODEL_")
    elif isinstance(value, list):
        for item in value:
            yield from _model_ids(item)
    elif isinstance(value, dict):
        for item in value.values():
            yield from _model_ids(item)


def first_figure(state: dict, model_id: str) -> str | None:
    """The first ``image/png`` an Output widget below ``model_id`` shows (depth first)."""
    seen, stack = set(), [model_id]
    while stack:
        current = stack.pop(0)
        if current in seen or current not in state:
            continue
        seen.add(current)
        model = state[current].get("state", {})
        for output in model.get("outputs", []) or []:
            png = output.get("data", {}).get("image/png")
            if png:
                return png
        stack[0:0] = list(_model_ids({k: v for k, v in model.items() if k != "outputs"}))
    return None


def add_static_views(nb) -> int:
    """Give every widget view output its figure as image/png and a sentence as text/plain."""
    state = nb.metadata.get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    views = 0
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            if WIDGET_VIEW not in data:
                continue
            views += 1
            png = first_figure(state, data[WIDGET_VIEW]["model_id"])
            if png:
                data["image/png"] = png
            data["text/plain"] = UNTRUSTED_TEXT
    return views


def export(chapter: Path, out: Path, no_solutions: bool) -> Path:
    nb = jupytext.read(chapter, fmt="md:myst")
    NotebookClient(nb, timeout=600, kernel_name="python3", store_widget_state=True,
                   resources={"metadata": {"path": str(ROOT / "book")}}).execute()
    views = add_static_views(nb)
    if views and not nb.metadata.get("widgets", {}).get(WIDGET_STATE, {}).get("state"):
        sys.exit(f"export: {chapter.name} shows {views} widgets but no widget state was stored")
    if no_solutions:
        nb.cells = without_solutions(nb.cells)
    nb.metadata.pop("jupytext", None)  # a plain .ipynb, not paired with a text file
    NotebookNotary().sign(nb)
    target = out / (chapter.stem + ".ipynb")
    nbformat.write(nb, target)
    return target


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("chapters", nargs="*", help="chapter names (default: every chapter)")
    parser.add_argument("--no-solutions", action="store_true",
                        help="leave out the exercises' solutions (text and code)")
    parser.add_argument("--out", type=Path, default=ROOT / "notebooks")
    args = parser.parse_args(argv)
    chapters = toc_chapters()
    if args.chapters:
        names = {p.stem: p for p in chapters}
        missing = [w for w in args.chapters if Path(w).stem not in names]
        if missing:
            sys.exit(f"export: no chapter named {', '.join(missing)}; "
                     f"the chapters are: {', '.join(names)}")
        chapters = [names[Path(w).stem] for w in args.chapters]
    args.out.mkdir(parents=True, exist_ok=True)
    if (ROOT / "book" / "_static").is_dir():
        shutil.copytree(ROOT / "book" / "_static", args.out / "_static", dirs_exist_ok=True)
    for chapter in chapters:
        print(f"executing {chapter.relative_to(ROOT)} ...", flush=True)
        started = time.perf_counter()
        target = export(chapter, args.out, args.no_solutions)
        print(f"  -> {target} ({time.perf_counter() - started:.0f} s)", flush=True)
    print(f"\n{len(chapters)} notebooks in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
