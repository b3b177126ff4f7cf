"""The real-time chapter's figures: where a solve's time goes, and how it grows.

- :data:`PROFILE_COLORS`, :func:`profile_figure`: the parts of a warm solve, per back-end
  (:func:`snaketutor.profiling.profile_solves`).
- :func:`ladder_figure`: the median solve time of each step from the paper's formulation to
  the default (:func:`snaketutor.studies.realtime.ladder`).
- :func:`hessian_structure_figure`: the nonzeros of the eliminated OCP's Hessian and its band
  storage.
- :func:`horizon_sweep_figure`: the solve time against the horizon, the paper's Table 1 column
  beside it.
- :func:`sampling_figure`: the sampling study (the paper's conjecture of Section 5): the link
  error, the solve time and the load.

They read the measurements of :mod:`snaketutor.profiling` and :mod:`snaketutor.studies`; nothing
is timed here.

References
----------
Table 1 (solution times against the horizon) and Section 5 of the paper.
"""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np

from .._validation import check_int
from ..profiling import SolveProfile
from ..studies.realtime import HorizonSweep
from ..studies.sampling import SamplingCase, on_grid
from .toolkit.arguments import checked

__all__ = ["PROFILE_COLORS", "profile_figure", "ladder_figure", "hessian_structure_figure",
           "horizon_sweep_figure", "sampling_figure"]


#: colours of the kinds of work in :func:`profile_figure`
PROFILE_COLORS = {"function evaluation": "tab:blue", "solver and linear algebra": "tab:orange",
                  "Python and numpy": "tab:gray"}


@checked()
def profile_figure(profiles, *, figsize=None):
    """Where the time of a warm solve goes: one panel of labelled bars per back-end.

    Parameters
    ----------
    profiles : list of snaketutor.profiling.SolveProfile
        From :func:`snaketutor.profiling.profile_solves`.

    Returns
    -------
    matplotlib Figure
    """

    profiles = list(profiles)
    if not profiles or not all(isinstance(p, SolveProfile) for p in profiles):
        raise TypeError("profiles must be a non-empty list of SolveProfile objects "
                        "(from snaketutor.profiling.profile_solves())")
    n_parts = max(len(p.parts) for p in profiles)
    figsize = figsize or (7.0, 1.2 + 0.34 * n_parts * len(profiles))
    heights = [len(p.parts) for p in profiles]
    fig, axes = plt.subplots(len(profiles), 1, figsize=figsize, layout="constrained",
                             gridspec_kw={"height_ratios": heights}, squeeze=False)
    for ax, p in zip(axes[:, 0], profiles, strict=True):
        labels = list(p.parts)
        ms = np.array([p.parts[k] for k in labels])
        y = np.arange(len(labels))[::-1]
        ax.barh(y, ms, color=[PROFILE_COLORS.get(p.kinds[k], "tab:green") for k in labels])
        for yi, v in zip(y, ms, strict=True):
            ax.text(v, yi, f" {v:.3f} ms ({100 * v / p.call_ms:.0f} %)", va="center", fontsize=9)
        # the part's name without its parenthesis (the details are in the docs), wrapped
        ax.set_yticks(y, [textwrap.fill(k.split(" (")[0], 30) for k in labels], fontsize=9)
        ax.set_xlim(0, 1.6 * ms.max())
        ax.set_xlabel("mean time per warm solve [ms]", fontsize=9)
        ax.tick_params(axis="x", labelsize=9)
        jit = ", compiled" if p.jit else ", interpreted"
        ax.set_title(f"{p.solver}{jit}: {p.call_ms:.2f} ms per call, "
                     f"{p.iterations:.1f} iterations", fontsize=10)
        ax.grid(True, axis="x", alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in PROFILE_COLORS.values()]
    fig.legend(handles, list(PROFILE_COLORS), loc="outside lower center", ncol=3, fontsize=9)
    return fig


@checked(recorded="own", live="own")
def ladder_figure(recorded, live=None, *, recorded_label="recorded", live_label="live",
                  figsize=(7.0, 4.4)):
    """From the baseline to the default: the median solve time of each step (log scale).

    Parameters
    ----------
    recorded : list of dict
        :func:`snaketutor.studies.realtime.ladder` of the benchmark's record.
    live : list of dict, optional
        The same of a short live run, drawn beside it (steps missing there are left empty).
    recorded_label, live_label : str
        Legend entries.

    Returns
    -------
    matplotlib Figure
    """
    for name, rows in (("recorded", recorded), ("live", live)):
        if (rows is not None or name == "recorded") and (isinstance(
                rows, (str, bytes, dict)) or not hasattr(rows, "__iter__")):
            raise TypeError(f"{name} must be rows of snaketutor.studies.realtime.ladder(), got "
                            f"{type(rows).__name__}")
    recorded = list(recorded)
    if not recorded or not all(isinstance(r, dict) and "median_ms" in r for r in recorded):
        raise TypeError("recorded must be rows of snaketutor.studies.realtime.ladder()")
    if live is not None and not all(isinstance(r, dict) and "median_ms" in r for r in live):
        raise TypeError("live must be rows of snaketutor.studies.realtime.ladder()")
    live_by = {r["variant"]: r for r in (live or [])}
    names = [r["variant"] for r in recorded]
    y = np.arange(len(names))[::-1]
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    h = 0.38 if live else 0.7
    med = np.array([r["median_ms"] for r in recorded])
    ax.barh(y + (h / 2 if live else 0), med, height=h, color="tab:blue", label=recorded_label)
    ax.plot([r["p99_ms"] for r in recorded], y + (h / 2 if live else 0), "|", color="k",
            ms=10, label=f"{recorded_label}: 99th percentile")
    for yi, r in zip(y, recorded, strict=True):  # the label right of the bar and of its p99 tick
        ax.text(1.05 * max(r["median_ms"], r["p99_ms"]), yi + (h / 2 if live else 0),
                f" {r['median_ms']:.2f} ms, {r['speedup_vs_baseline']:.1f}x", va="center",
                fontsize=9)
    if live:
        vals = [live_by[n]["median_ms"] if n in live_by else np.nan for n in names]
        ax.barh(y - h / 2, vals, height=h, color="tab:orange", label=live_label)
    ax.set_yticks(y, names)
    ax.set_xscale("log")
    smallest = min([med.min()] + [r["median_ms"] for r in live_by.values()])
    largest = max([med.max()] + [r["p99_ms"] for r in recorded])
    ax.set_xlim(0.5 * smallest, 8 * largest)
    ax.set_xlabel("median solve time per sample [ms] (log scale)")
    ax.set_title("From the paper's formulation (top), one idea per step", fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=9, loc="outside lower center", ncol=2)
    return fig


@checked()
def hessian_structure_figure(hessian, band, kd: int, *, figsize=(7.0, 3.4)):
    """The Hessian of the eliminated OCP: its nonzeros and its band storage.

    Parameters
    ----------
    hessian : ndarray, shape (n, n)
        The dense Hessian (e.g. from CasADi).
    band : ndarray, shape (kd + 1, n)
        Its lower band in LAPACK's storage, ``band[i - j, j] = H[i, j]`` for ``0 <= i - j <= kd``.
    kd : int
        The half-bandwidth.

    Returns
    -------
    matplotlib Figure
    """
    H = np.asarray(hessian, dtype=float)
    B = np.asarray(band, dtype=float)
    kd = check_int("kd", kd, minimum=0)
    if H.ndim != 2 or H.shape[0] != H.shape[1]:
        raise ValueError(f"hessian must be a square matrix, got shape {H.shape}")
    if B.shape != (kd + 1, H.shape[0]):
        raise ValueError(f"band must have shape (kd + 1, n) = {(kd + 1, H.shape[0])} (n the "
                         f"size of hessian), got {B.shape}")
    n = H.shape[0]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=figsize, layout="constrained",
                                 gridspec_kw={"width_ratios": [1.0, 1.6]})
    a1.spy(H, markersize=1.0, color="tab:blue")
    a1.tick_params(top=False, labeltop=False, bottom=True, labelbottom=True)
    i = np.arange(n)
    a1.plot(i, np.clip(i + kd, 0, n - 1), "--", color="tab:red", lw=0.8,
            label=f"|i - j| = {kd}")
    a1.plot(i, np.clip(i - kd, 0, n - 1), "--", color="tab:red", lw=0.8)
    for axis in (a1.xaxis, a1.yaxis):
        axis.set_major_locator(plt.MaxNLocator(4, integer=True))
    a1.set_xlabel("column j")
    a1.set_ylabel("row i")
    a1.set_title(f"Hessian nonzeros, {n} x {n}", fontsize=10)
    a1.legend(fontsize=9, loc="upper right")
    with np.errstate(divide="ignore"):
        img = np.log10(np.abs(B))
    im = a2.imshow(np.where(np.isfinite(img), img, np.nan), aspect="auto", cmap="viridis",
                   interpolation="nearest")
    a2.set_xlabel("column j")
    a2.set_ylabel("i - j (diagonal 0 at the top)")
    a2.set_title(f"band storage, {kd + 1} x {n}", fontsize=10)
    fig.colorbar(im, ax=a2, label="log10 |H_ij| (white: zero)")
    return fig


@checked()
def horizon_sweep_figure(sweep, paper=None, *, figsize=(7.0, 4.8)):
    """Solve time against the horizon for each back-end, with the paper's Table 1 column.

    Parameters
    ----------
    sweep : snaketutor.studies.realtime.HorizonSweep
    paper : dict of float to float, optional
        The paper's times [s] by horizon [s]
        (:func:`snaketutor.studies.realtime.paper_solve_times`).

    Returns
    -------
    matplotlib Figure
    """

    if not isinstance(sweep, HorizonSweep):
        raise TypeError(f"sweep must be a HorizonSweep "
                        f"(from snaketutor.studies.realtime.horizon_sweep()), "
                        f"got {type(sweep).__name__}")
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    markers = "os^vDP*X<>"
    for i, v in enumerate(sweep.variants):
        T, ms = sweep.series(v)
        ax.plot(T, ms, marker=markers[i % len(markers)], label=v)
    if paper:
        T = sorted(paper)
        ax.plot(T, [1e3 * paper[t] for t in T], "s--", color="k", mfc="w",
                label="paper, Table 1 (average; its machine)")
    ax.axhline(1e3 * sweep.dt, color="tab:red", lw=1.0, ls=":",
               label=f"the sampling interval δ = {1e3 * sweep.dt:g} ms")
    ax.set_yscale("log")
    ax.set_xlabel("horizon T [s]")
    ax.set_ylabel("solve time per sample [ms] (ours: median)")
    ax.set_title(f"Solve time against the horizon, δ = {sweep.dt:g} s", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=9, loc="outside lower center", ncol=2)
    return fig


@checked(cases="own")
def sampling_figure(cases, *, figsize=(7.0, 6.0)):
    """The sampling study: the link error on the common grid, the solve time and the load.

    Parameters
    ----------
    cases : list of snaketutor.studies.sampling.SamplingCase

    Returns
    -------
    matplotlib Figure
    """

    if isinstance(cases, (str, bytes, dict)) or not hasattr(cases, "__iter__"):
        raise TypeError(f"cases must be a non-empty list of SamplingCase objects, got "
                        f"{type(cases).__name__}")
    cases = list(cases)
    if not cases or not all(isinstance(c, SamplingCase) for c in cases):
        raise TypeError("cases must be a non-empty list of SamplingCase objects "
                        "(from snaketutor.studies.sampling.sampling_study())")
    fig = plt.figure(figsize=figsize, layout="constrained")   # the error on top, 2 panels below
    axes = fig.subplot_mosaic([["error", "error"], ["time", "load"]],
                              height_ratios=[1.3, 1])
    a1, a2, a3 = axes["error"], axes["time"], axes["load"]
    names = [f"T = {c.horizon:g} s, δ = {c.dt:g} s" for c in cases]
    for c, name in zip(cases, names, strict=True):
        t, e = on_grid(c.result, c.grid)
        a1.plot(t, np.abs(e).mean(axis=1), lw=1.2, label=f"{name} (M = {c.M})")
    a1.set_yscale("log")
    a1.set_xlabel("time t [s]")
    a1.set_ylabel("mean |e_p| over the links [unit of Φ: m]")
    a1.set_title(f"link error, sampled every {cases[0].grid:g} s", fontsize=10)
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=9)
    x = np.arange(len(cases))
    a2.bar(x, [c.median_ms for c in cases], color="tab:blue", label="median")
    a2.plot(x, [c.max_ms for c in cases], "_", color="k", ms=18, mew=2, label="largest")
    a2.set_xticks(x, [f"T={c.horizon:g}\nδ={c.dt:g}" for c in cases], fontsize=9)
    a2.set_ylabel("solve time [ms]")
    a2.set_title("time per solve", fontsize=10)
    a2.grid(True, axis="y", alpha=0.3)
    a2.legend(fontsize=9)
    a3.bar(x, [100 * c.load for c in cases], color="tab:orange", label="median")
    a3.plot(x, [100 * c.load_max for c in cases], "_", color="k", ms=18, mew=2, label="largest")
    a3.set_xticks(x, [f"T={c.horizon:g}\nδ={c.dt:g}" for c in cases], fontsize=9)
    a3.set_ylabel("load: solve time / δ [%]")
    a3.set_title("computational load", fontsize=10)
    a3.grid(True, axis="y", alpha=0.3)
    a3.legend(fontsize=9)
    return fig
