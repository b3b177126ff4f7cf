"""Figures of the obstacle study (beyond the paper: its Fig. 1 in closed loop).

- :func:`draw_discs`: obstacles (and their margins) on an axes;
- :func:`corridor_snapshots`: one panel per controller, the robot at a few times in the field,
  the links that overlap a disc drawn black;
- :func:`clearance_over_time`: each run's exact clearance (:func:`snaketutor.obstacles.clearance`)
  against time, along the motion between the samples too, the overlaps shaded;
- :func:`multiplier_map`: the obstacle constraints' multipliers per link over time;
- :func:`obstacle_static_explorer`: the static companion of
  :func:`snaketutor.book.obstacles.obstacle_explorer`, interactive without a kernel.

Like every figure they read recorded results and never solve an MPC.

References
----------
Fig. 1 of the paper.
"""

from __future__ import annotations

import html
import io
import math
import warnings

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle as CirclePatch

from .._validation import (
    check_int,
    check_real,
    check_sequence,
)
from ..kinematics import head_position, link_ends
from ..mpc import ShapeMPC
from ..obstacles import OBSTACLE_MARGIN, Disc, check_obstacles, link_clearances
from ..paths import Sinusoid
from ..results import SimulationResult, check_result
from ..simulation import simulate
from .draw.robot import draw_robot, robot_axes
from .toolkit.arguments import KINDS, checked
from .toolkit.explorer import Control, StaticView, static_explorer
from .toolkit.live import LABEL_WIDTH, column, fill, render_into, wrap
from .toolkit.results import checked_result

__all__ = ["draw_discs", "corridor_snapshots", "clearance_over_time", "multiplier_map",
           "obstacle_static_explorer", "crest_field", "obstacle_explorer", "obstacle_static_runs"]


_DISC, _MARGIN = "0.55", "0.8"


@checked()
def draw_discs(ax, obstacles, *, margin: float | None = None, color=_DISC, label="obstacle"):
    """Fill every disc; with ``margin``, its margin as a dashed ring. Returns ``ax``."""
    for i, o in enumerate(check_obstacles("obstacles", obstacles)):
        ax.add_patch(CirclePatch(o.center, o.radius, color=color, zorder=1,
                                 label=label if i == 0 else None))
        if margin:
            ax.add_patch(CirclePatch(o.center, o.radius + margin, fill=False, ls="--",
                                     color=_MARGIN, lw=1.0, zorder=1))
    return ax


def _draw_path(ax, path, x0, x1):
    xs = np.linspace(x0, x1, 400)
    if isinstance(path, Sinusoid):
        ax.plot(xs, path.amplitude * np.sin(path.frequency * xs), "k--", lw=1.0, label="path")


_times = KINDS["times"]


@checked(results="result_map", times="own")
def corridor_snapshots(results: dict, obstacles, times=(6.0, 7.0, 8.0), *, window=None,
                       margin: float | None = None, figsize=(7.0, 6.6), path=None):
    """One panel per run (``results``: name -> SimulationResult): the path, the discs and the
    robot at ``times`` [s] (one sequence for all runs, or a dict name -> sequence); links that
    overlap a disc are drawn black and thick.

    Returns
    -------
    matplotlib Figure
    """
    obstacles = check_obstacles("obstacles", obstacles)
    if not obstacles:
        raise ValueError("obstacles must hold at least one obstacle (a Disc) to draw")
    if isinstance(times, dict):
        missing = [name for name in results if name not in times]
        if missing:
            raise ValueError(f"times must give the times of every run, missing {missing}")
        for name, ts in times.items():
            _times(f"times[{name!r}]", ts)
    else:
        _times("times", times)
    path = Sinusoid() if path is None else path
    window = (0.3, 3.0, -0.2, 1.5) if window is None else window
    fig, axes = plt.subplots(len(results), 1, figsize=figsize, layout="constrained",
                             sharex=True, squeeze=False)
    for ax, (name, r) in zip(axes[:, 0], results.items(), strict=True):
        r = checked_result(r)
        l = r.info["settings"]["half_length"]
        robot_axes(ax)
        _draw_path(ax, path, window[0] - 1, window[1] + 1)
        draw_discs(ax, obstacles, margin=margin)
        these = times[name] if isinstance(times, dict) else times
        shades = np.linspace(0.35, 1.0, len(these))
        for t, alpha in zip(these, shades, strict=True):
            k = int(np.argmin(np.abs(r.t - t)))
            draw_robot(ax, r.q[k], l, alpha=alpha, mark_com=False, linewidth=2.5)
            d = link_clearances(r.q[k], obstacles, l).min(axis=0)
            (xt, yt), (xh, yh) = link_ends(r.q[k], l)
            for i in np.nonzero(d < 0)[0]:
                ax.plot([xt[i], xh[i]], [yt[i], yh[i]], "k-", lw=4.5, zorder=5)
            hx, hy = head_position(r.q[k], l)
            ax.annotate(f"{r.t[k]:g} s", (hx, hy), xytext=(4, 4), textcoords="offset points",
                        fontsize=9)
        m = r.metrics
        ax.set_title(f"{name}: min clearance {m['min_clearance']:+.3f} m, "
                     f"{m['collision_samples']} samples overlapping", fontsize=10)
        ax.set_xlim(window[0], window[1])
        ax.set_ylim(window[2], window[3])
    return fig


@checked(results="result_map", per_interval="count", mark_samples="flag")
def clearance_over_time(results: dict, *, ax=None, margin: float | None = None,
                        per_interval: int = 10, mark_samples: bool = False):
    """Each run's exact clearance (the smallest over links and discs) against time, along the
    motion: at the samples and at ``per_interval - 1`` times between each two, where the
    configuration moves on the straight line of the kinematic plant (3); with
    ``mark_samples`` the samples are dots. Below zero a link overlaps a disc. Returns
    ``ax``."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 3.2), layout="constrained")
    per_interval = check_int("per_interval", per_interval, minimum=1)
    field = None
    s = np.arange(per_interval)[:, None] / per_interval
    for name, r in results.items():
        r = checked_result(r)
        field = check_obstacles("obstacles", r.info["obstacles"])
        t = np.r_[(r.t[:-1] + s * np.diff(r.t)).T.ravel(), r.t[-1]]
        q = np.vstack([(r.q[:-1, None] + s[None] * np.diff(r.q, axis=0)[:, None])
                       .reshape(-1, r.q.shape[1]), r.q[-1:]])
        c = link_clearances(q, field, r.info["settings"]["half_length"]).min(axis=(-2, -1))
        line, = ax.plot(t, c, lw=1.8, label=name)
        if mark_samples:
            ax.plot(r.t, c[::per_interval], "o", ms=3.5, color=line.get_color())
    ax.axhspan(-10, 0, color="tab:red", alpha=0.08, lw=0)
    ax.axhline(0.0, color="tab:red", lw=1.0)
    if margin:
        ax.axhline(margin, color="0.4", lw=0.8, ls="--", label=f"margin {margin:g} m")
    lo = min(float(np.min(line.get_ydata())) for line in ax.lines if len(line.get_ydata()) > 2)
    ax.set_ylim(min(lo * 1.1, -0.05), 1.0)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("clearance [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9, loc="upper right")
    return ax


@checked()
def multiplier_map(t, multipliers, *, ax=None, obstacle_names=None):
    """The obstacle constraints' multipliers of the first planned step, per link (rows) over
    time (columns): where the body pushes against a disc.

    Parameters
    ----------
    t : ndarray, shape (K,)
    multipliers : ndarray, shape (K, n_obstacles, N)
        Per sample, the multipliers of step 1
        (:meth:`snaketutor.mpc.ShapeMPC.obstacle_multipliers`).

    Returns
    -------
    ax
    """
    multipliers = np.asarray(multipliers, dtype=float)
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 2.8), layout="constrained")
    per_link = multipliers.max(axis=1).T                 # (N, K): the largest over discs
    n = per_link.shape[0]
    im = ax.imshow(per_link, aspect="auto", origin="lower", cmap="Purples", vmin=0.0,
                   extent=(t[0], t[-1], 0.5, n + 0.5), interpolation="nearest")
    ax.set_yticks(range(1, n + 1))
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("link (1 = tail)")
    ax.figure.colorbar(im, ax=ax, label=r"multiplier [1/m$^2$]")
    return ax


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)    # 9 pt text at >= 12 px
    plt.close(fig)
    return buf.getvalue()


@checked(cases="own")
def obstacle_static_explorer(cases, *, uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.book.obstacles.obstacle_explorer`: precomputed runs
    chosen by sliders, without a kernel.

    Parameters
    ----------
    cases : sequence of (dict, SimulationResult, SimulationResult)
        ``({"x": .., "gap": .., "radius": .., "margin": ..}, constrained run, the same field's
        unconstrained run)`` (:func:`snaketutor.book.obstacles.obstacle_static_runs`).

    Returns
    -------
    str
        HTML (:func:`snaketutor.book.toolkit.explorer.static_explorer`).
    """
    cases = check_sequence("cases", cases)
    for i, c in enumerate(cases):
        if not (isinstance(c, tuple) and len(c) == 3 and isinstance(c[0], dict)):
            raise TypeError(f"cases[{i}] must be a triple (case dict, constrained run, free "
                            f"run)")
        for j, r in enumerate(c[1:]):
            check_result(f"cases[{i}][{j + 1}]", r)
            if "min_clearance" not in r.metrics:
                raise ValueError(f"cases[{i}][{j + 1}] must be a run measured against the "
                                 f"obstacles (its metrics have no min_clearance)")
    names = ("x", "gap", "radius", "margin")
    labels = {"x": ("disc position x", " m"), "gap": ("gap to the path", " m"),
              "radius": ("disc radius", " m"), "margin": ("margin", " m")}
    ctrls = [Control(n, labels[n][0], tuple(sorted({c[0][n] for c in cases})), unit=labels[n][1])
             for n in names]
    by_case = {tuple(c[0][n] for n in names): c for c in cases}

    def render(**case):
        _, constrained, free = by_case[tuple(case[n] for n in names)]
        field = check_obstacles("obstacles", constrained.info["obstacles"])
        runs = {"shape MPC + obstacles": constrained, "shape MPC": free}
        fig = corridor_snapshots(runs, field, times=(5.5, 6.5, 7.5), margin=case["margin"],
                                 figsize=(6.4, 4.6), window=(0.2, 3.0, -0.3, 1.6))
        plane = _png(fig)
        fig, ax = plt.subplots(figsize=(6.4, 2.4), layout="constrained")
        clearance_over_time(runs, ax=ax, margin=case["margin"])
        clear = _png(fig)
        mc, mf = constrained.metrics, free.metrics
        what = ", ".join(f"{labels[n][0]} {case[n]:g} m" for n in names)
        alt_plane = (f"Two panels, the robot at 5.5, 6.5 and 7.5 s at the sinusoid's crest "
                     f"between grey discs ({what}): above with the obstacle constraints "
                     f"(clearance at least {mc['min_clearance']:.3f} m), below without them "
                     f"({mf['collision_samples']} samples overlapping).")
        alt_clear = (f"The clearance of both runs over time: with the constraints it stays at "
                     f"or above {mc['min_clearance']:.3f} m, without them its minimum is "
                     f"{mf['min_clearance']:.3f} m.")
        note = (f"{what}: with constraints min clearance {mc['min_clearance']:+.3f} m, "
                f"{mc['failures']} failed solve(s); without {mf['min_clearance']:+.3f} m, "
                f"{mf['collision_samples']} overlapping samples.")
        return StaticView((plane, clear), (alt_plane, alt_clear), note)

    return static_explorer([dict(zip(names, k, strict=True)) for k in by_case], ctrls, render,
                           uid=uid, max_width_px=680,
                           title="Obstacles at the first crest, precomputed runs")


@checked(x="real", radius="positive")
def crest_field(x: float = math.pi / 2, gap: float = 0.15, radius: float = 0.25):
    """Two discs at the paper's sinusoid near its first crest, for the obstacle explorers: one
    inside the bend at ``x`` [m] whose edge is ``gap`` [m] below the path there, and one of the
    same radius as far above it."""
    x = check_real("x", x)
    gap = check_real("gap", gap, positive=True)
    radius = check_real("radius", radius, positive=True)
    y = math.sin(x)
    return (Disc((x, y - gap - radius), radius), Disc((x, y + gap + radius), radius))


def _obstacle_runs(x, gap, radius, margin, duration):
    """The constrained shape MPC and the paper's (unconstrained) one through one crest field."""
    field = crest_field(x, gap, radius)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)       # failures are recorded
        constrained = simulate(ShapeMPC(Sinusoid(), obstacles=field, obstacle_margin=margin),
                               duration=duration, obstacles=field)
        free = simulate(ShapeMPC(Sinusoid()), duration=duration, obstacles=field)
    return constrained, free


@checked(initial="own")
def obstacle_explorer(initial=None, *, duration: float = 9.0):
    """Obstacle position, gap, radius and margin -> the constrained and the paper's shape MPC
    through the field, on a Run button (beyond the paper: its Fig. 1 in closed loop).

    Two discs at the first crest of the paper's sinusoid (:func:`crest_field`); **Run** runs
    the shape MPC with the discs as constraints and without them for ``duration`` seconds and
    draws both (:func:`snaketutor.book.obstacles.corridor_snapshots`) and their clearance
    over time (:func:`snaketutor.book.obstacles.clearance_over_time`). The static companion
    is :func:`snaketutor.book.obstacles.obstacle_static_explorer` of
    :func:`obstacle_static_runs`.

    Parameters
    ----------
    initial : (SimulationResult, SimulationResult), optional
        A constrained and an unconstrained run to show before the first Run.
    duration : float
        [s] 5 to 15.

    Returns
    -------
    ipywidgets.VBox
        ``box.run()`` runs it from code; ``box.results`` holds the runs shown.
    """
    duration = check_real("duration", duration, positive=True)
    if not 5.0 <= duration <= 15.0:
        raise ValueError(f"duration must be between 5 and 15 s in the explorer, got {duration}")
    if initial is not None and (len(initial) != 2 or not all(
            isinstance(r, SimulationResult) for r in initial)):
        raise TypeError("initial must be None or a pair of SimulationResults")
    style = {"description_width": LABEL_WIDTH}
    common = dict(continuous_update=False, style=style, layout=fill())
    c = {
        "x": widgets.FloatSlider(value=round(math.pi / 2, 2), min=0.8, max=2.4, step=0.05,
                                 description="disc position x [m]", **common),
        "gap": widgets.FloatSlider(value=0.15, min=0.06, max=0.5, step=0.01,
                                   description="gap to path [m]", **common),
        "radius": widgets.FloatSlider(value=0.25, min=0.05, max=0.5, step=0.05,
                                      description="disc radius [m]", **common),
        "margin": widgets.FloatSlider(value=OBSTACLE_MARGIN, min=0.0, max=0.15, step=0.01,
                                      description="margin [m]", **common),
    }
    button = widgets.Button(description="Run", button_style="primary", icon="play")
    status = widgets.HTML()
    out = widgets.Output()
    box = widgets.VBox()

    def show(constrained, free, margin):
        runs = {"shape MPC + obstacles": constrained, "shape MPC": free}
        field = constrained.info["obstacles"]

        def draw():
            fig = corridor_snapshots(runs, field, times=(5.5, 6.5, 7.5), margin=margin,
                                     figsize=(7.0, 4.8), window=(0.2, 3.0, -0.3, 1.6))
            plt.show()
            fig, ax = plt.subplots(figsize=(7.0, 2.6), layout="constrained")
            clearance_over_time(runs, ax=ax, margin=margin)
            plt.show()

        mc, mf = constrained.metrics, free.metrics
        render_into(out, draw, alt=(
            f"Above, the robot at the crest between two grey discs with the obstacle "
            f"constraints (min clearance {mc['min_clearance']:.3f} m) and without them "
            f"({mf['collision_samples']} samples overlapping); below, both clearances over "
            f"time."))
        box.results = (constrained, free)

    def run(_=None):
        v = {name: w.value for name, w in c.items()}
        status.value = "running ..."
        try:
            constrained, free = _obstacle_runs(v["x"], v["gap"], v["radius"], v["margin"],
                                               duration)
        except (ValueError, TypeError) as exc:
            status.value = (f"<span style='color:#b00'><b>Cannot run:</b> "
                            f"{html.escape(str(exc))}</span>")
            return None
        m = constrained.metrics
        status.value = (f"with constraints: {m['failures']} failed solve(s), "
                        f"{1e3 * m['median_solve_time']:.1f} ms median solve")
        show(constrained, free, v["margin"])
        return constrained, free

    button.on_click(run)
    box.children = [wrap([column([c["x"], c["gap"]]), column([c["radius"], c["margin"]])]),
                    wrap([button, status], "center"), out]
    box.results = None
    box.run = run
    box.controls = c
    if initial is not None:
        status.value = "showing recorded runs; press Run"
        show(*initial, initial[0].info.get("obstacle_margin") or OBSTACLE_MARGIN)
    return box


@checked(x="reals", gap="positives", radius="positives", margin="nonnegs", progress="progress")
def obstacle_static_runs(x=(1.3, 1.57), gap=(0.1, 0.2), radius=(0.25,),
                         margin=(0.02, 0.08), *, duration: float = 9.0, progress=None):
    """The grid of :func:`obstacle_explorer`'s runs for its static companion
    (:func:`snaketutor.book.obstacles.obstacle_static_explorer`): for every combination, the
    constrained and the unconstrained shape MPC through :func:`crest_field`.

    Returns
    -------
    list of (dict, SimulationResult, SimulationResult)
    """
    duration = check_real("duration", duration, positive=True)
    combos = [(a, b, c_, d) for a in x for b in gap for c_ in radius for d in margin]
    out, free_runs = [], {}
    for i, (a, b, c_, d) in enumerate(combos):
        field = crest_field(a, b, c_)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            constrained = simulate(ShapeMPC(Sinusoid(), obstacles=field, obstacle_margin=d),
                                   duration=duration, obstacles=field)
            if (a, b, c_) not in free_runs:          # the margin does not change it
                free_runs[(a, b, c_)] = simulate(ShapeMPC(Sinusoid()), duration=duration,
                                                 obstacles=field)
        out.append(({"x": float(a), "gap": float(b), "radius": float(c_), "margin": float(d)},
                    constrained, free_runs[(a, b, c_)]))
        if progress is not None:
            progress(i + 1, len(combos))
    return out
