"""The exercises' solutions, found and left out of a notebook (the student edition, exports).

A solution in this book is a sphinx-exercise gated block: a fence ```` ```{solution-start} ````
(or ``:::``) and its closing fence, everything after it, code cells included, and a fence
```` ```{solution-end} ```` with its closing fence, all in the chapters' MyST Markdown.
:func:`without_solutions` drops all of it from a list of notebook cells (jupytext's or
myst-nb's executed notebook: both keep the Markdown cells' source as written), so that nothing
of a solution is left: not its text, its code or the code's output.
"""

from __future__ import annotations

import re

START = re.compile(r"^\s*(`{3,}|:{3,})\{solution-start\}")
END = re.compile(r"^\s*(`{3,}|:{3,})\{solution-end\}")


def without_solutions(cells) -> list:
    """The cells without the solutions (both markers and everything between them)."""
    kept, inside, close = [], False, None
    for cell in cells:
        if cell["cell_type"] != "markdown":
            if not inside:
                kept.append(cell)
            continue
        lines = []
        for line in cell["source"].splitlines():
            if close is not None:          # the closing fence of solution-start/-end
                if line.strip() == close:
                    close = None
                continue
            if not inside and (m := START.match(line)):
                inside, close = True, m.group(1)
                continue
            if inside and (m := END.match(line)):
                inside, close = False, m.group(1)
                continue
            if not inside:
                lines.append(line)
        cell["source"] = "\n".join(lines).strip("\n")
        if cell["source"]:
            kept.append(cell)
    if inside:
        raise ValueError("a {solution-start} without its {solution-end}")
    return kept


def solution_count(cells) -> int:
    """How many solutions the cells hold (their ``{solution-start}`` fences)."""
    return sum(1 for cell in cells if cell["cell_type"] == "markdown"
               for line in cell["source"].splitlines() if START.match(line))
