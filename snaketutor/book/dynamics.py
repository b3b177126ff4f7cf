"""Figures of the dynamic closed loop: the plan against the robot that must follow it.

- :func:`velocity_step_figure`: the plan's velocity, a staircase, and the robot's velocity and
  force at the low-level controller's ticks;
- :func:`kinematic_vs_dynamic_figure`: the kinematic and the dynamic closed loop side by side
  (link errors, joint angles against the limit, tracking error, forces used);
- :func:`dynamic_gap_figure`: one setting varied at a time, where the dynamic loop departs.

Like every figure these read recorded results (:class:`snaketutor.plants.DynamicStep`,
:class:`snaketutor.results.SimulationResult`, :class:`snaketutor.studies.dynamics.GapRow`)
and never run a solver.

References
----------
Assumption 2, Section 4 and the conclusions of the paper.
"""

from __future__ import annotations

import html
import math
import warnings

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from .._validation import check_real
from ..mpc import ShapeMPC
from ..paths import Sinusoid
from ..results import SimulationResult
from ..scenario import PAPER_CURRENT, PAPER_DURATION
from ..simulation import simulate
from ..studies.dynamics import GAP_PARAMETERS, RATIO_TOLERANCE, holds
from .toolkit.arguments import checked
from .toolkit.live import LABEL_WIDTH, PAPER, column, fill, render_into, wrap

__all__ = ["velocity_step_figure", "kinematic_vs_dynamic_figure", "dynamic_gap_figure",
           "dynamic_explorer", "dynamic_static_runs"]


_NAMES = {0: ("p_x", "m/s", "N"), 1: ("p_y", "m/s", "N")}


KIN, DYN = "#1f77b4", "#d62728"


def _coordinate(i):
    if i in _NAMES:
        return _NAMES[i]
    return (f"θ_{i - 1}", "rad/s", "N m")


@checked(steps="steps")
def velocity_step_figure(steps, dt: float, *, coordinate: int = 0, limit: float | None = None,
                         figsize=(7.0, 4.4)):
    """The plan's velocity and the robot's, and the force, for one coordinate.

    Parameters
    ----------
    steps : sequence of DynamicStep
        Consecutive samples of a dynamic plant from t = 0 (``plant.last_step`` after each).
    dt : float
        delta [s].
    coordinate : int
        0 and 1 for p_x, p_y; 2.. for theta_1..theta_N.
    limit : float, optional
        The controller's limit on this coordinate's force, drawn dashed.

    Returns
    -------
    matplotlib.figure.Figure
    """
    steps = list(steps)
    if not steps:
        raise ValueError("steps must hold at least one DynamicStep")
    name, vunit, funit = _coordinate(coordinate)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=figsize, sharex=True, layout="constrained")
    for k, st in enumerate(steps):
        n_c = len(st.forces)
        t = k * dt + dt * np.arange(n_c + 1) / n_c
        top.plot(t, st.qdot_ref[:, coordinate], color=KIN, lw=2.2,
                 label="the plan: u + V̂_c (the kinematic robot)" if k == 0 else None)
        top.plot(t, st.qdot[:, coordinate], color=DYN, lw=1.6,
                 label="the dynamic robot" if k == 0 else None)
        bottom.step(t[:-1], st.forces[:, coordinate], where="post", color=DYN, lw=1.4)
    if limit is not None:
        for s in (1, -1):
            bottom.axhline(s * limit, color="0.35", ls="--", lw=1.0)
        bottom.text(0.99, 0.93, "limit", transform=bottom.transAxes, ha="right", va="top",
                    fontsize=10, color="0.3")
    top.set_ylabel(f"d{name}/dt [{vunit}]")
    top.legend(loc="best", fontsize=10)
    bottom.set_ylabel(f"force on {name} [{funit}]")
    bottom.set_xlabel("time t [s]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    return fig


@checked()
def kinematic_vs_dynamic_figure(kinematic, dynamic, *, figsize=(7.0, 6.0)):
    """The kinematic and the dynamic closed loop of the same MPC side by side.

    Four panels: the mean link error |e_p| (log scale); the largest joint angle |phi_i|
    against phi_max; the dynamic robot's tracking error at the end of each interval (the
    angles in degrees, the position in centimetres); the forces used, as the largest fraction
    of their limits over each interval (the centre of mass's two forces, the N angular ones).

    Parameters
    ----------
    kinematic, dynamic : SimulationResult
        The second with ``forces`` and ``tracking_errors`` (``plant="dynamic"``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if dynamic.forces is None or dynamic.tracking_errors is None:
        raise ValueError("dynamic must be a run of a dynamic plant (forces and tracking_errors "
                         "recorded)")
    fig, axes = plt.subplots(2, 2, figsize=figsize, layout="constrained", sharex=True)
    (a, b), (c, d) = axes
    for r, color, label in ((kinematic, KIN, "kinematic"), (dynamic, DYN, "dynamic")):
        a.semilogy(r.t, np.abs(r.link_errors).mean(axis=1) + 1e-6, color=color, label=label)
        b.plot(r.t, np.degrees(np.abs(r.joint_angles).max(axis=1)), color=color, label=label,
               lw=1.3)
    limit = math.degrees(float(dynamic.info["settings"]["joint_limit"]))
    b.axhline(limit, color="0.3", ls="--", lw=1.0)
    b.text(0.98, 0.04, f"φ_max = {limit:g}°", transform=b.transAxes, ha="right", va="bottom",
           fontsize=10)
    e = dynamic.tracking_errors
    t1 = dynamic.t[1:]
    c.semilogy(t1, np.degrees(np.abs(e[:, 2:]).max(axis=1)) + 1e-6, color=DYN,
               label="angles [deg]")
    c.semilogy(t1, 100 * np.abs(e[:, :2]).max(axis=1) + 1e-6, color="#8c564b", ls="--",
               label="position [cm]")
    m = dynamic.metrics
    F = np.abs(dynamic.forces)
    d.plot(dynamic.t[:-1], F[:, :, :2].max(axis=(1, 2)) / m["force_limit"], color="#2ca02c",
           label="on p", lw=1.3, drawstyle="steps-post")
    d.plot(dynamic.t[:-1], F[:, :, 2:].max(axis=(1, 2)) / m["torque_limit"], color="#9467bd",
           label="on θ", lw=1.3, drawstyle="steps-post")
    d.set_ylim(0, 1.08)
    a.set_ylabel("mean |e_p,i|")
    b.set_ylabel("max |φ_i| [deg]")
    c.set_ylabel("tracking error")
    d.set_ylabel("|force| / limit")
    a.legend(fontsize=10)
    c.legend(fontsize=10, loc="upper right")
    d.legend(fontsize=10, loc="upper right")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in (c, d):
        ax.set_xlabel("time t [s]")
    return fig


@checked(studies="mapping")
def dynamic_gap_figure(studies, *, figsize=(7.0, 5.6)):
    """Where the dynamic loop departs from the kinematic one, one setting per panel.

    Each panel shows, against the setting's value, the dynamic loop's average link error over
    the kinematic loop's (left axis; a dot where the plan survives by
    :func:`snaketutor.studies.dynamics.holds`, a cross where it does not, the tolerance 1.5
    dashed) and the largest excess of a joint over phi_max in degrees (right axis, grey).

    Parameters
    ----------
    studies : dict
        ``{parameter: [GapRow, ...]}`` (:func:`snaketutor.studies.dynamics.dynamic_gap`), at
        most four parameters.

    Returns
    -------
    matplotlib.figure.Figure
    """
    studies = {k: list(v) for k, v in dict(studies).items()}
    if not studies or len(studies) > 4 or not all(studies.values()):
        raise ValueError("studies must map one to four parameters to non-empty lists of rows")
    rows_n = (len(studies) + 1) // 2
    fig, axes = plt.subplots(rows_n, 2, figsize=figsize, layout="constrained", squeeze=False)
    for ax in axes.flat[len(studies):]:
        ax.set_visible(False)
    for ax, (parameter, rows) in zip(axes.flat, studies.items(), strict=False):
        x = np.array([r.value for r in rows])
        ratio = np.array([r.ratio for r in rows])
        ok = np.array([holds(r) for r in rows])
        excess = np.degrees([r.violation for r in rows])
        twin = ax.twinx()
        twin.plot(x, excess, color="0.55", ls=":", marker="s", ms=4, lw=1.2)
        twin.set_ylabel("joint excess [deg]", color="0.4")
        twin.tick_params(axis="y", colors="0.4")
        twin.set_ylim(0, max(10.0, 1.15 * excess.max()))
        ax.plot(x, ratio, color=DYN, lw=1.4, zorder=3)
        ax.plot(x[ok], ratio[ok], "o", color=DYN, ms=6, zorder=4, label="plan survives")
        ax.plot(x[~ok], ratio[~ok], "x", color="k", ms=8, mew=2, zorder=4,
                label="plan broken")
        ax.axhline(RATIO_TOLERANCE, color="0.3", ls="--", lw=1.0)
        ax.set_ylim(0, max(2.0, 1.15 * ratio.max()))
        if parameter in ("bandwidth", "added_mass_scale") and x.min() > 0 and \
                x.max() / x.min() > 8:
            ax.set_xscale("log")
        label, unit = GAP_PARAMETERS.get(parameter, (parameter, ""))
        ax.set_xlabel(f"{label} [{unit}]" if unit else label)
        ax.set_ylabel("error ratio")
        ax.grid(alpha=0.3)
        ax.set_zorder(twin.get_zorder() + 1)
        ax.patch.set_visible(False)
    axes.flat[0].legend(fontsize=9, loc="upper right")
    return fig


@checked(bandwidths="positives", force_scales="positives", progress="progress")
def dynamic_static_runs(bandwidths=(1.0, 5.0, 20.0), force_scales=(0.5, 0.75, 1.0), *,
                        duration: float = 10.0, progress=None) -> list[SimulationResult]:
    """The dynamic closed loops of a grid of low-level gains and force limits, for the static
    explorer of the chapter *Beyond kinematics*
    (:func:`snaketutor.book.closed_loop.static.closed_loop_static_explorer` with the controls
    ``("bandwidth", "force_scale")``).

    Every run is the paper's setting with :class:`snaketutor.plants.DynamicPlant`: its
    controller's bandwidth omega [rad/s] and its force and torque limits scaled by the force
    scale; the two values are stored in each run's ``info``. About 0.7 s per run here (more
    when solves fail).

    Returns
    -------
    list of SimulationResult
        In the order of the grid (bandwidth, then force scale).
    """
    from ..dynamics import ComputedTorque, SnakeDynamics
    from ..plants import DynamicPlant

    duration = check_real("duration", duration, positive=True)
    bandwidths = [check_real("bandwidths", b, positive=True) for b in bandwidths]
    force_scales = [check_real("force_scales", f, positive=True) for f in force_scales]
    mpc = ShapeMPC(Sinusoid())
    robot = SnakeDynamics(mpc.n_links, mpc.settings.half_length)
    ref = ComputedTorque(robot)
    runs, total = [], len(bandwidths) * len(force_scales)
    for bandwidth in bandwidths:
        for scale in force_scales:
            controller = ComputedTorque(robot, bandwidth=bandwidth,
                                        force_limit=scale * ref.force_limit,
                                        torque_limit=scale * ref.torque_limit)
            plant = DynamicPlant(robot, mpc.settings.dt, PAPER_CURRENT, controller=controller)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)   # failures: recorded
                run = simulate(mpc, duration=duration, plant=plant)
            run.info.update(bandwidth=bandwidth, force_scale=scale)
            runs.append(run)
            if progress is not None:
                progress(len(runs), total)
    return runs


@checked()
def dynamic_explorer(kinematic=None, dynamic=None, *, duration: float = PAPER_DURATION):
    """Low-level bandwidth, force limits, guidance gain and the true added mass -> the
    kinematic and the dynamic closed loop side by side, on a Run button.

    Each Run makes the two closed loops of the paper's setting (about a second each) with the
    values chosen: the MPC's guidance gain k; the computed-torque controller's bandwidth omega
    and its limits (the defaults times the force scale); the true robot's added mass and added
    inertia (the literature's times a factor, the controller's model keeping the
    literature's). The result is drawn with
    :func:`snaketutor.book.dynamics.kinematic_vs_dynamic_figure`. The static companions for
    the rendered book are :func:`snaketutor.book.dynamics.dynamic_gap_figure` and, without
    a kernel, :func:`~snaketutor.book.closed_loop.static.closed_loop_static_explorer` of the
    runs of :func:`dynamic_static_runs`.

    Parameters
    ----------
    kinematic, dynamic : SimulationResult, optional
        Recorded runs to show before the first Run.
    duration : float
        Initial simulated time [s] (2 to 30).

    Returns
    -------
    ipywidgets.VBox
        ``box.run()`` runs it from code; ``box.result`` holds the last pair shown
        ``(kinematic, dynamic)``, ``box.status`` the status line.
    """
    from ..dynamics import ComputedTorque, SnakeDynamics
    from ..plants import DynamicPlant

    duration = check_real("duration", duration, positive=True)
    if not 2.0 <= duration <= 30.0:
        raise ValueError(f"duration must be between 2 and 30 s in the explorer, got {duration}")
    style = {"description_width": LABEL_WIDTH}
    common = dict(continuous_update=False, style=style, layout=fill())
    c = {
        "bandwidth": widgets.FloatLogSlider(value=20.0, base=10, min=-0.5, max=1.7, step=0.1,
                                            description="bandwidth ω [rad/s]",
                                            readout_format=".3g", **common),
        "force_scale": widgets.FloatSlider(value=1.0, min=0.2, max=2.0, step=0.05,
                                           description="force limits ×", **common),
        "k": widgets.FloatSlider(value=PAPER.k, min=0.5, max=10.0, step=0.1,
                                 description="guidance gain k", **common),
        "added_mass_scale": widgets.FloatSlider(value=1.0, min=0.0, max=10.0, step=0.5,
                                                description="true added mass ×", **common),
        "duration": widgets.FloatSlider(value=duration, min=2.0, max=30.0, step=1.0,
                                        description="duration [s]", **common),
    }
    button = widgets.Button(description="Run", button_style="primary", icon="play")
    status = widgets.HTML()
    out = widgets.Output()
    box = widgets.VBox()

    def show(kin, dyn, title):
        def draw():
            fig = kinematic_vs_dynamic_figure(kin, dyn)
            fig.suptitle(title, fontsize=10)
            plt.show()

        render_into(out, draw, alt=f"The kinematic and the dynamic closed loop, {title}: the "
                    "mean link error, the largest joint angle against its limit, the dynamic "
                    "robot's tracking error and the forces it used as a fraction of their "
                    "limits, over time.")
        box.result = (kin, dyn)

    def run(_=None):
        v = {name: w.value for name, w in c.items()}
        status.value = "running ..."
        mpc = ShapeMPC(Sinusoid(), k=float(v["k"]))
        nominal = SnakeDynamics(mpc.n_links, mpc.settings.half_length)
        robot = SnakeDynamics(mpc.n_links, mpc.settings.half_length,
                              added_mass=v["added_mass_scale"] * nominal.added_mass,
                              added_inertia=v["added_mass_scale"] * nominal.added_inertia)
        ref = ComputedTorque(nominal)
        controller = ComputedTorque(nominal, bandwidth=float(v["bandwidth"]),
                                    force_limit=v["force_scale"] * ref.force_limit,
                                    torque_limit=v["force_scale"] * ref.torque_limit)
        plant = DynamicPlant(robot, mpc.settings.dt, PAPER_CURRENT, controller=controller)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            kin = simulate(mpc, duration=float(v["duration"]))
            try:
                dyn = simulate(mpc, duration=float(v["duration"]), plant=plant)
            except FloatingPointError as exc:
                status.value = (f"<span style='color:#b00'><b>The simulation diverged:</b> "
                                f"{html.escape(str(exc))}</span>")
                return None
        ratio = dyn.metrics["avg_link_error"] / kin.metrics["avg_link_error"]
        status.value = (f"error ratio {ratio:.2f}, largest joint excess "
                        f"{math.degrees(dyn.metrics['max_joint_violation']):.1f}°, "
                        f"{dyn.metrics['failures']} failed solve(s)")
        show(kin, dyn, f"ω = {v['bandwidth']:.3g} rad/s, limits × {v['force_scale']:g}, "
                       f"k = {v['k']:g}, added mass × {v['added_mass_scale']:g}")
        return kin, dyn

    button.on_click(run)
    box.children = [wrap([column([c[n] for n in ("bandwidth", "force_scale", "duration")]),
                           column([c[n] for n in ("k", "added_mass_scale")])]),
                    wrap([button, status], "center"), out]
    box.status, box.result, box.run, box.controls = status, None, run, c
    if kinematic is not None and dynamic is not None:
        status.value = "showing recorded runs; press Run"
        show(kinematic, dynamic, "recorded runs at the paper's setting")
    return box
