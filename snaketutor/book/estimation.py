"""Figures of the current estimated in the loop (the chapter *Estimating the current in the
loop*), drawn from recorded results; nothing here solves or filters.

- :func:`drift_figure`: what the inputs do not explain -- the measured displacement minus the
  commanded one, whose slope is the current (the intuition behind the filter);
- :func:`current_estimate_figure`: the current estimates of several runs against the truth;
- :func:`step_response_figure`: the filter's estimate after a step, for several tunings;
- :func:`nees_figure`: the normalised estimation error squared against its chi-square band;
- :func:`monte_carlo_figure`: the average link error of every seed, per estimate;
- :func:`current_estimate_svg`, :func:`estimation_static_explorer`: the kernel-free explorer.

References
----------
(3) and Section 4 of the paper.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from .._validation import as_finite_array, check_real
from ..mpc import ShapeMPC
from ..paper import PAPER
from ..paths import Sinusoid
from ..simulation import ESTIMATES, simulate
from .toolkit.arguments import checked
from .toolkit.explorer import Control, StaticView, static_explorer
from .toolkit.live import LABEL_WIDTH, column, fill, live_output, wrap
from .toolkit.svg import TICK_PX, Panel, legend_row, svg_open

__all__ = ["drift_figure", "current_estimate_figure", "step_response_figure", "nees_figure",
           "monte_carlo_figure", "current_estimate_svg", "estimation_static_explorer",
           "ESTIMATION_PROFILES", "estimation_explorer", "estimation_static_runs"]


_COMPONENTS = ("V_cx", "V_cy")


def _check(result):
    for name in ("current_estimates", "true_currents", "measurements", "u", "t"):
        if not hasattr(result, name):
            raise TypeError(f"result must be a SimulationResult, got {type(result).__name__}")
    return result


@checked()
def drift_figure(result, *, figsize=(7.0, 3.4), fontsize: float = 10):
    """The displacement that the inputs do not explain, ``d_n = z_n - z_0 - delta sum u_p``,
    per component (dots: measured; lines: the integral of the true current), and the filter's
    estimate of its slope, the current.

    Parameters
    ----------
    result : SimulationResult
        A run with its measurements (e.g. ``estimate="kalman"``, ``measurement_noise=0.01``).
    figsize : (float, float)
    fontsize : float

    Returns
    -------
    matplotlib.figure.Figure
    """
    r = _check(result)
    dt = float(r.t[1] - r.t[0])
    t = r.t[:-1]
    commanded = np.vstack([np.zeros(2), dt * np.cumsum(r.u[:-1, :2], axis=0)])
    d = r.measurements - r.measurements[0] - commanded
    drift = np.vstack([np.zeros(2), dt * np.cumsum(r.true_currents[:-1], axis=0)])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=figsize, layout="constrained")
    colors, truth = ("tab:blue", "tab:orange"), ("k", "0.45")
    for i, c in enumerate(colors):
        ax.plot(t, d[:, i], ".", ms=3, color=c)
        ax.plot(t, drift[:, i], "-", color=truth[i], lw=1.2)
        bx.plot(t, r.true_currents[:, i], "-", color=truth[i], lw=1.5)
        bx.plot(t, r.current_estimates[:, i], "-", color=c, lw=1.3)
    handles = [Line2D([], [], color=colors[0], marker=".", label="x: measured, estimated"),
               Line2D([], [], color=colors[1], marker=".", label="y: measured, estimated"),
               Line2D([], [], color=truth[0], label="x: true"),
               Line2D([], [], color=truth[1], label="y: true")]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=9)
    ax.set_xlabel("time t [s]", fontsize=fontsize)
    ax.set_ylabel("unexplained displacement [m]", fontsize=fontsize)
    ax.set_title("what the inputs do not explain", fontsize=fontsize)
    bx.set_xlabel("time t [s]", fontsize=fontsize)
    bx.set_ylabel("current [m/s]", fontsize=fontsize)
    bx.set_title("its slope, estimated", fontsize=fontsize)
    for a in (ax, bx):
        a.grid(True, alpha=0.3)
        a.tick_params(labelsize=max(fontsize - 1, 9))
    return fig


@checked()
def current_estimate_figure(results: Sequence, labels: Sequence[str], *,
                            figsize=(7.0, 4.6), fontsize: float = 10, after=None):
    """Each run's current estimate, component by component, against the true current (black).

    Parameters
    ----------
    results : sequence of SimulationResult
        Runs of the same current (the first run's truth is drawn).
    labels : sequence of str
        One per run.
    after : float, optional
        [s] a dotted line where the estimate error is measured from.

    Returns
    -------
    matplotlib.figure.Figure
    """
    results = [_check(r) for r in results]
    labels = [str(v) for v in labels]
    if not results or len(labels) != len(results):
        raise ValueError(f"one label per result: {len(results)} results, {len(labels)} labels")
    fig, axes = plt.subplots(2, 1, figsize=figsize, layout="constrained", sharex=True)
    styles = ("-", "-", "--", ":")
    for i, ax in enumerate(axes):
        r0 = results[0]
        ax.plot(r0.t[:-1], r0.true_currents[:, i], color="k", lw=2.2, label="true")
        for j, (r, lab) in enumerate(zip(results, labels, strict=True)):
            ax.plot(r.t[:-1], r.current_estimates[:, i], styles[j % len(styles)], lw=1.2,
                    color=f"C{j}", label=lab)
        if after is not None:
            ax.axvline(after, color="0.5", ls=":", lw=1)
        ax.set_ylabel(f"{_COMPONENTS[i]} [m/s]", fontsize=fontsize)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=max(fontsize - 1, 9))
    axes[-1].set_xlabel("time t [s]", fontsize=fontsize)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside upper center", fontsize=9,
               ncol=min(len(results) + 1, 4))
    return fig


def _per_sample(name: str, value, t, tail: tuple = (2,)) -> np.ndarray:
    """``value`` as a finite array of shape ``(len(t),) + tail``: one row per time of ``t``."""
    arr = as_finite_array(name, value)
    if arr.shape != (len(t),) + tail:
        raise ValueError(f"{name} must have shape {(len(t),) + tail} (one row per time of t), "
                         f"got {arr.shape}")
    return arr


@checked()
def step_response_figure(t, estimates: Mapping[str, np.ndarray], truth, *,
                         stds: Mapping[str, np.ndarray] | None = None, component: int = 0,
                         figsize=(7.0, 3.4), fontsize: float = 10):
    """The filter's estimate of one component of the current after a step, one line per
    tuning (``estimates``: label -> array (K, 2)), with its +-2 sigma band when ``stds`` are
    given, against the true current (black).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.asarray(t, dtype=float)
    truth = _per_sample("truth", truth, t)
    if component not in (0, 1):
        raise ValueError(f"component must be 0 (x) or 1 (y), got {component!r}")
    estimates = {lab: _per_sample(f"estimates[{lab!r}]", est, t)
                 for lab, est in estimates.items()}
    if stds is not None:
        stds = {lab: _per_sample(f"stds[{lab!r}]", s, t) for lab, s in stds.items()}
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    ax.plot(t, truth[:, component], color="k", lw=2.2, label="true")
    for j, (lab, est) in enumerate(estimates.items()):
        est = np.asarray(est, dtype=float)
        ax.plot(t, est[:, component], lw=1.3, color=f"C{j}", label=lab)
        if stds is not None and lab in stds:
            s = np.asarray(stds[lab])[:, component]
            ax.fill_between(t, est[:, component] - 2 * s, est[:, component] + 2 * s,
                            color=f"C{j}", alpha=0.15, lw=0)
    ax.set_xlabel("time t [s]", fontsize=fontsize)
    ax.set_ylabel(f"{_COMPONENTS[component]} [m/s]", fontsize=fontsize)
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=max(fontsize - 1, 9))
    ax.legend(fontsize=9)
    return fig


@checked()
def nees_figure(t, nees_by_label: Mapping[str, np.ndarray], bounds, *, figsize=(7.0, 3.2),
                fontsize: float = 10, dim: int = 4):
    """The NEES averaged over runs at each sample (one line per case), the state's dimension
    (dashed) and the 95 % band of a consistent filter (grey).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.asarray(t, dtype=float)
    nees_by_label = {lab: _per_sample(f"nees_by_label[{lab!r}]", eps, t, ())
                     for lab, eps in nees_by_label.items()}
    lo, hi = (float(v) for v in bounds)
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    ax.axhspan(lo, hi, color="0.85", label="95 % band")
    ax.axhline(dim, color="k", ls="--", lw=1, label=f"n = {dim}")
    for j, (lab, eps) in enumerate(nees_by_label.items()):
        ax.plot(t, np.asarray(eps, dtype=float), lw=1.2, color=f"C{j}", label=lab)
    top = max([hi] + [float(np.nanmax(v)) for v in nees_by_label.values()])
    ax.set_ylim(0.0, 1.45 * top)
    ax.set_xlabel("time t [s]", fontsize=fontsize)
    ax.set_ylabel("mean NEES over the runs", fontsize=fontsize)
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=max(fontsize - 1, 9))
    ax.legend(fontsize=9, ncol=4, loc="upper center")
    return fig


@checked()
def monte_carlo_figure(errors: Mapping[str, np.ndarray], *, figsize=(7.0, 3.0),
                       fontsize: float = 10):
    """The average link error of every seed (dots) and their mean (bar), per estimate.

    Parameters
    ----------
    errors : mapping
        ``estimate label -> array (seeds,)`` of average link errors [m].

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    rng = np.random.default_rng(0)
    for j, e in enumerate(errors.values()):
        e = np.asarray(e, dtype=float)
        ax.plot(j + rng.uniform(-0.15, 0.15, e.size), e, "o", ms=4, color=f"C{j}", alpha=0.7)
        ax.plot([j - 0.3, j + 0.3], [e.mean()] * 2, "k-", lw=2)
    ax.set_xticks(range(len(errors)), list(errors), fontsize=fontsize)
    ax.set_ylabel("average link error [m]", fontsize=fontsize)
    ax.grid(True, axis="y", alpha=0.3)
    ax.tick_params(axis="y", labelsize=max(fontsize - 1, 9))
    return fig


@checked()
def current_estimate_svg(result, *, ylim=(-0.45, 0.45), width_px: int = 680,
                         height_px: int = 230) -> str:
    """A recorded run's current estimate (colour) against the true current (black), both
    components, as a small SVG for :func:`estimation_static_explorer`."""
    r = _check(result)
    t = r.t[:-1]
    left, right, top = 52, 10, 8
    plot_w, plot_h = width_px - left - right, height_px - top - (2 * TICK_PX + 16 + 24)
    panel = Panel((float(r.t[0]), float(r.t[-1]), ylim[0], ylim[1]), left, top, plot_w,
                   plot_h)
    out = [svg_open(width_px, height_px, panel), "<defs>", panel.clip("c"), "</defs>",
           panel.axes("time t [s]", "current [m/s]"), "<g clip-path='url(#c)'>"]
    colors = ("#1f77b4", "#ff7f0e")
    for i in range(2):
        out.append(f"<polyline points='{panel.points(t, r.true_currents[:, i])}' fill='none' "
                   f"stroke='{'#222' if i == 0 else '#777'}' stroke-width='2.4'/>")
        out.append(f"<polyline class='estimate' points='"
                   f"{panel.points(t, r.current_estimates[:, i])}' fill='none' "
                   f"stroke='{colors[i]}' stroke-width='1.5'/>")
    out.append("</g>")
    out.append(legend_row(
        [(f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{colors[0]}' stroke-width='3'/>",
          "estimated V_cx"),
         (f"<line x1='-7' y1='0' x2='7' y2='0' stroke='{colors[1]}' stroke-width='3'/>",
          "estimated V_cy"),
         ("<line x1='-7' y1='0' x2='7' y2='0' stroke='#222' stroke-width='3'/>", "true")],
        left + 8, height_px - 12))
    out.append("</svg>")
    return "".join(out)


@checked(profiles="texts")
def estimation_static_explorer(runs: Mapping[tuple, object], noises: Sequence[float],
                               process_stds: Sequence[float], profiles: Sequence[str], *,
                               profile_labels: Mapping[str, str] | None = None,
                               uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.book.estimation.estimation_explorer`: the Kalman
    filter's closed loops precomputed for every (noise, process noise, current profile).

    Parameters
    ----------
    runs : mapping
        ``(noise, process_std, profile) -> SimulationResult``.
    noises, process_stds, profiles : sequences
        The controls' values (every combination must be in ``runs``).
    profile_labels : mapping, optional
        How each profile is named in the list.
    uid : str, optional

    Returns
    -------
    str
        HTML (:func:`snaketutor.book.toolkit.explorer.static_explorer`).
    """
    for name, values in (("noises", noises), ("process_stds", process_stds),
                         ("profiles", profiles)):
        if len(set(values)) != len(values):
            raise ValueError(f"{name} must be distinct values, got {list(values)}")
    labels = dict(profile_labels or {})
    controls = [
        Control("noise", "position noise σ", tuple(float(v) for v in noises),
                value_labels=tuple(f"{100 * v:g} cm" for v in noises), kind="slider"),
        Control("process", "process noise σ_a", tuple(float(v) for v in process_stds),
                unit=" m/s²", kind="slider"),
        Control("profile", "current", tuple(profiles),
                value_labels=tuple(labels.get(p, p) for p in profiles), kind="select"),
    ]
    for key in ((n, s, p) for n in noises for s in process_stds for p in profiles):
        if key not in runs:
            raise ValueError(f"runs has no run for (noise, process_std, profile) = {key}")

    def render(noise, process, profile):
        r = runs[(noise, process, profile)]
        after = 8.0 if r.t[-1] > 9.0 else round(float(r.t[-1]) / 2, 1)
        keep = r.t[:-1] >= after - 1e-9
        err = np.sqrt(np.mean(np.sum((r.current_estimates[keep]
                                      - r.true_currents[keep]) ** 2, axis=1)))
        svg = current_estimate_svg(r)
        name = labels.get(profile, profile)
        alt = (f"The Kalman filter's estimate of the two components of the current (coloured) "
               f"against the true current (black and grey) over 15 s, for the {name} current "
               f"with {100 * noise:g} cm of position noise and process noise {process:g} "
               f"m/s²; from t = {after:g} s its RMS error is {100 * err:.1f} cm/s.")
        note = (f"average link error {r.metrics['avg_link_error']:.4f} m; current "
                f"estimate's RMS error from t = {after:g} s: {100 * err:.1f} cm/s")
        return StaticView(svg, alt, note)

    return static_explorer(None, controls, render,
                           title="The filter's estimate: noise, tuning and current", uid=uid)


#: the currents of the estimation explorer: list label -> key of
#: :data:`snaketutor.studies.estimation.PROFILES`
ESTIMATION_PROFILES = {"constant (the paper's)": "constant", "step at t = 6 s": "step",
                       "rotating": "rotating"}


def estimation_figure(noise_cm, process_std, profile, estimate, seed, *, mpc=None):
    from ..kalman import KalmanCurrent
    from ..studies.estimation import PROFILES, estimate_error

    sigma = noise_cm / 100.0
    est = (KalmanCurrent(process_std=process_std, measurement_noise=sigma)
           if estimate == "kalman" else estimate)
    mpc = ShapeMPC(Sinusoid()) if mpc is None else mpc
    r = simulate(mpc, current=PROFILES[ESTIMATION_PROFILES[profile]], estimate=est,
                 seed=int(seed), measurement_noise=sigma)
    fig = current_estimate_figure([r], [f"{estimate} estimate"], figsize=(7.0, 4.2), after=8.0)
    fig.suptitle(f"average link error {r.metrics['avg_link_error']:.4f} m; estimate's RMS "
                 f"error from t = 8 s {100 * estimate_error(r, 8.0):.1f} cm/s", fontsize=10)
    plt.show()
    return r


@checked(noise_cm="nonneg", process_std="nonneg")
def estimation_explorer(*, noise_cm: float = 1.0, process_std: float = PAPER.process_std):
    """Position noise, the filter's process noise, the current and the estimate -> a fresh
    closed loop (about half a second), redrawn when a control is released
    (``continuous_update=False``): the current estimate against the truth
    (:func:`snaketutor.book.estimation.current_estimate_figure`), with the average link
    error and the estimate's error after the transient in the title. The static companion
    for the rendered book is
    :func:`snaketutor.book.estimation.estimation_static_explorer` (runs of
    :func:`estimation_static_runs`).

    Returns
    -------
    ipywidgets.VBox
        ``box.controls`` are the controls.
    """
    noise_cm = check_real("noise_cm", noise_cm, nonnegative=True)
    process_std = check_real("process_std", process_std, positive=True)
    style = {"description_width": LABEL_WIDTH}
    common = dict(continuous_update=False, style=style, layout=fill())
    mpc = ShapeMPC(Sinusoid())
    c = {
        "noise_cm": widgets.FloatSlider(value=noise_cm, min=0.0, max=5.0, step=0.5,
                                        description="noise σ [cm]", **common),
        "process_std": widgets.FloatLogSlider(value=process_std, base=10, min=-2, max=1,
                                              step=0.1, description="process σ_a [m/s²]",
                                              readout_format=".3g", **common),
        "profile": widgets.Dropdown(options=list(ESTIMATION_PROFILES),
                                    value="step at t = 6 s", description="current",
                                    style=style, layout=fill()),
        "estimate": widgets.Dropdown(options=list(ESTIMATES), value="kalman",
                                     description="estimate", style=style, layout=fill()),
        "seed": widgets.BoundedIntText(value=0, min=0, max=2**31 - 1, description="seed",
                                       style=style, layout=fill()),
    }

    def draw(**values):
        estimation_figure(**values, mpc=mpc)

    out = live_output(draw, c, alt="The two components of the current estimate (coloured) "
                      "against the true current (black) over 15 s, with the run's average "
                      "link error and the estimate's error after t = 8 s in the title.")
    box = widgets.VBox([wrap([column([c["noise_cm"], c["process_std"]]),
                               column([c["profile"], c["estimate"], c["seed"]])]), out])
    box.controls = c
    return box


@checked(profiles="texts", progress="progress")
def estimation_static_runs(noises=(0.0, 0.01, 0.03), process_stds=(0.05, 0.2, 1.0),
                           profiles=("constant", "step", "rotating"), *, progress=None) -> dict:
    """The Kalman filter's closed loops for the explorer of the static page
    (:func:`snaketutor.book.estimation.estimation_static_explorer`): one 15 s run of the paper's
    scenario for every noise sigma [m], process noise sigma_a [m/s^2] and current profile
    (:data:`snaketutor.studies.estimation.PROFILES`), seed 0. The default grid is 27 runs.

    Returns
    -------
    dict
        ``(noise, process_std, profile) -> SimulationResult``.
    """
    from ..kalman import KalmanCurrent
    from ..studies.estimation import PROFILES

    for p in profiles:
        if p not in PROFILES:
            raise ValueError(f"profiles must be among {list(PROFILES)}, got {p!r}")
    mpc = ShapeMPC(Sinusoid())
    total = len(noises) * len(process_stds) * len(profiles)
    runs = {}
    for n in noises:
        n = check_real("noises", n, nonnegative=True)
        for s in process_stds:
            s = check_real("process_stds", s, nonnegative=True)
            for p in profiles:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)   # failures: recorded
                    runs[(n, s, p)] = simulate(
                        mpc, current=PROFILES[p], measurement_noise=n,
                        estimate=KalmanCurrent(process_std=s, measurement_noise=n))
                if progress is not None:
                    progress(len(runs), total)
    return runs
