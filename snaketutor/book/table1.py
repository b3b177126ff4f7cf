"""Table 1 and the sensitivity study drawn, ours beside the paper's.

- :func:`table1_figure`: Table 1's trends with the horizon (link error, solve time, active
  constraints), ours beside the paper's, with the current known.
- :func:`sensitivity_figure`: the runs of the sensitivity study as bars, the average link error
  in Table 1's reading and in the steady-state one.

They read the results of :mod:`snaketutor.studies`; nothing is solved.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..studies.sensitivity import SensitivityStudy
from ..studies.table1 import Table1Row
from .toolkit.arguments import checked

__all__ = ["table1_figure", "sensitivity_figure"]


@checked()
def table1_figure(rows, *, figsize=(6.4, 6.6)):
    """Table 1's trends with the horizon, ours beside the paper's (known current).

    Three panels stacked against T_mpc (a shared axis): the average link error, the average
    solve time and the number of active joint-angle constraints, ours (circles) and the
    paper's (squares), each on its own scale (log for the first two, so that the shapes of the
    trends can be compared although the values differ by an order of magnitude).

    Parameters
    ----------
    rows : list of snaketutor.studies.table1.Table1Row
        Only the rows with the current known are drawn.
    figsize : (float, float)
        [in] the figure's size; the default fits a book's column (7 in).

    Returns
    -------
    matplotlib Figure
    """

    rows = list(rows)
    if not all(isinstance(r, Table1Row) for r in rows):
        raise TypeError("rows must be Table1Row objects (from snaketutor.studies.table1.table1())")
    known = sorted((r for r in rows if r.case.estimate == "known"), key=lambda r: r.case.horizon)
    if not known:
        raise ValueError("rows must contain at least one case with the current known")
    T = [r.case.horizon for r in known]
    fig, axes = plt.subplots(3, 1, figsize=figsize, sharex=True, layout="constrained")
    panels = (("average link error", "avg_link_error", "paper_error", True, "[m]"),
              ("average solve time", "avg_solve_time", "paper_solve_time", True, "[s]"),
              ("active joint-angle constraints", "active_constraints", "paper_active", False,
               "[samples]"))
    for ax, (name, ours, paper, log, unit) in zip(axes, panels, strict=True):
        ax.plot(T, [r.metrics[ours] for r in known], "o-", label="ours")
        ax.plot(T, [getattr(r.case, paper) for r in known], "s--", label="paper")
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(unit)
        ax.set_title(name + " (current known)", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=9, loc="center left", bbox_to_anchor=(1.01, 0.5),
                  borderaxespad=0.0)
    axes[-1].set_xlabel(r"horizon $T_{mpc}$ [s]")
    return fig


@checked()
def sensitivity_figure(study, *, paper_value: float = 0.00299, figsize=(7.0, 5.4)):
    """The sensitivity study as bars: each run's average link error in two readings.

    Bars: Table 1's reading (mean |e|, t = 0 included) and the steady-state reading (mean |e|
    after the transient), on a log scale, with the paper's "Known current" value as a line.

    Parameters
    ----------
    study : snaketutor.studies.sensitivity.SensitivityStudy
    paper_value : float
        The paper's number to draw as a reference (Table 1, known current).
    figsize : (float, float)
        [in] the figure's size; the default fits a book's column (7 in).

    Returns
    -------
    matplotlib Figure
    """

    if not isinstance(study, SensitivityStudy):
        raise TypeError(f"study must be a SensitivityStudy (from snaketutor.studies.sensitivity."
                        f"sensitivity()), got {type(study).__name__}")
    recs = study.records()
    labels = [r["value"] for r in recs]              # each names what it changed
    y = np.arange(len(recs))[::-1]
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    ax.barh(y + 0.2, [r["avg_link_error"] for r in recs], height=0.4,
            label="mean |e|, all samples (Table 1, ours)")
    ax.barh(y - 0.2, [r["mean_abs_steady"] for r in recs], height=0.4,
            label="mean |e|, transient left out")
    ax.axvline(paper_value, color="k", ls="--", lw=1.2,
               label=f"paper, known current: {paper_value:g}")
    ax.set_yticks(y, labels, fontsize=9)
    ax.set_xscale("log")
    ax.set_xlabel("average link error (unit of Φ: m)")
    ax.set_title("one choice changed at a time\n(the rest: our 'Known current' run)",
                 fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=9, loc="outside lower center")
    return fig
