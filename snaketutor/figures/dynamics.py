"""Figures of the dynamic closed loop: the plan against the robot that must follow it.

- :func:`velocity_step_figure`: the plan's velocity, a staircase, and the robot's velocity and
  force at the low-level controller's ticks;
- :func:`kinematic_vs_dynamic_figure`: the kinematic and the dynamic closed loop side by side
  (link errors, joint angles against the limit, tracking error, forces used);
- :func:`dynamic_gap_figure`: one setting varied at a time, where the dynamic loop departs.

Like every figure these read recorded results (:class:`snaketutor.plants.DynamicStep`,
:class:`snaketutor.simulation.SimulationResult`, :class:`snaketutor.studies.dynamics.GapRow`)
and never run a solver.

References
----------
Assumption 2, Section 4 and the conclusions of the paper.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from ..studies.dynamics import GAP_PARAMETERS, RATIO_TOLERANCE, holds
from ._arguments import checked

__all__ = ["velocity_step_figure", "kinematic_vs_dynamic_figure", "dynamic_gap_figure"]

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
