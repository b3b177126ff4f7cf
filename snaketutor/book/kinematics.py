"""The chapter *Kinematics*: the robot's shapes, their static companion and the live explorer.

- :func:`robot_gallery`, :func:`kinematics_grid`: shapes of the robot (4) side by side;
- :func:`kinematics_static_explorer`: the kernel-free explorer of the shapes (SVG);
- :func:`kinematics_explorer`, ``draw_wave_robot``: the live explorer (ipywidgets) and its
  drawing.

References
----------
Equations (1), (2) and (4) of the paper.
"""

from __future__ import annotations

import itertools
import math

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from .._validation import (
    check_chain,
    check_int,
    check_length,
    check_sequence,
    renamed,
)
from ..kinematics import (
    head_position,
    link_ends,
    link_positions,
    relative_angles,
)
from ..paper import PAPER
from .draw.robot import draw_robot, robot_axes, wave_configuration
from .toolkit.arguments import checked
from .toolkit.explorer import Control, StaticView, static_explorer
from .toolkit.live import JOINT_LIMIT_DEG, LABEL_WIDTH, column, fill, live_output, wrap
from .toolkit.svg import robot_svg

__all__ = ["robot_gallery", "kinematics_grid", "kinematics_static_explorer", "kinematics_explorer"]


@renamed(l="half_length")
@checked()
def robot_gallery(configurations, half_length, *, ncols: int = 2, panel_size=(3.5, 2.4),
                  legend=True):
    """One panel per configuration, on shared axes, CoM (cross) and head (star) marked.

    Parameters
    ----------
    configurations : dict
        ``{title: q}``, each ``q`` of shape (N+2,).
    half_length : float
        l [m], half the length of one link.
    ncols : int
        Panels per row.
    panel_size : (float, float)
        [in] width and height of one panel (two panels fill the book's 7 in column).

    Returns
    -------
    fig : matplotlib Figure
    """
    l = half_length
    items = list(configurations.items())
    if not items:
        raise ValueError("configurations must hold at least one {title: q} entry")
    ncols = check_int("ncols", ncols, minimum=1)
    rows = -(-len(items) // ncols)
    fig, axes = plt.subplots(rows, ncols, figsize=(panel_size[0] * ncols, panel_size[1] * rows),
                             sharex=True, sharey=True, squeeze=False, layout="constrained")
    reach = max((np.asarray(q).size - 2) * l for _, q in items) * 1.05
    for k, ax in enumerate(axes.flat):
        if k >= len(items):
            ax.set_visible(False)
            continue
        title, q = items[k]
        robot_axes(ax, title=title)
        ax.title.set_fontsize(10)
        draw_robot(ax, q, l, linewidth=2.5)
        cx, cy = np.asarray(q, dtype=float)[:2]
        ax.set_xlim(cx - reach, cx + reach)
        ax.set_ylim(cy - 0.6 * reach, cy + 0.6 * reach)
        if k // ncols < rows - 1:
            ax.set_xlabel("")
        if k % ncols:
            ax.set_ylabel("")
    if legend:
        ax0 = axes.flat[0]
        ax0.plot([], [], "kx", mew=2, label="centre of mass p")
        ax0.plot([], [], "*", color="gold", mec="k", ms=10, label="head")
        ax0.legend(loc="upper left", fontsize=9)
    return fig


@renamed(n="n_links", l="half_length")
@checked(amplitudes_deg="reals", phase_steps_deg="reals", phase_deg="real", heading_deg="real")
def kinematics_grid(n_links: int = PAPER.n_links, half_length: float = PAPER.half_length,
                    amplitudes_deg=(10.0, 25.0),
                    phase_steps_deg=(0.0, 60.0, 120.0), phase_deg: float = 90.0,
                    heading_deg: float = 0.0):
    """Static companion of :func:`snaketutor.book.kinematics.kinematics_explorer`: a grid of shapes.

    One panel per (amplitude, phase step) pair of
    :func:`~snaketutor.book.draw.robot.wave_configuration` (rows: amplitudes, columns: phase
    steps), each with the centre of mass (cross) and the head (star) marked.

    Parameters
    ----------
    n_links : int
        N, the number of links.
    half_length : float
        l [m], half the length of one link.
    amplitudes_deg, phase_steps_deg : sequence of float
        [deg] the rows' amplitudes and the columns' phase steps.
    phase_deg, heading_deg : float
        [deg] the wave's phase at the first joint and the mean link angle, for every panel.

    Returns
    -------
    fig : matplotlib Figure
    """
    n, l = n_links, half_length
    configurations = {
        f"amplitude {amp:g}°, phase step {step:g}°": wave_configuration(
            n, np.deg2rad(amp), np.deg2rad(phase_deg), np.deg2rad(step), np.deg2rad(heading_deg))
        for amp in amplitudes_deg for step in phase_steps_deg
    }
    fig = robot_gallery(configurations, l, ncols=len(phase_steps_deg),
                        panel_size=(7.0 / len(phase_steps_deg), 2.2), legend=False)
    for ax in fig.axes:
        ax.title.set_fontsize(9)
    fig.suptitle(f"Joint-angle waves, N = {n} links, l = {l:g} m, phase {phase_deg:g}° "
                 "(cross: centre of mass p, star: head)", fontsize=10)
    return fig


# --------------------------------------------------------------------------------------------
# the three explorers of the book
# --------------------------------------------------------------------------------------------

def _wave_q(n_links, amplitude_deg, phase_deg, phase_step_deg, heading_deg):
    return wave_configuration(n_links, math.radians(amplitude_deg), math.radians(phase_deg),
                              math.radians(phase_step_deg), math.radians(heading_deg))


@renamed(l="half_length")
@checked(n_links="own", half_length="positives", amplitude_deg="reals", phase_deg="reals",
         phase_step_deg="reals", heading_deg="reals")
def kinematics_static_explorer(n_links=(3, 6, 10), half_length=(0.1, 0.2, 0.3),
                               amplitude_deg=(0.0, 10.0, 20.0, 30.0, 40.0),
                               phase_deg=(-90.0, 0.0, 90.0, 180.0),
                               phase_step_deg=(0.0, 60.0, 120.0, 180.0),
                               heading_deg=(0.0, 45.0), *, window=None, width_px: int = 640,
                               uid: str | None = None) -> str:
    """Static companion of :func:`snaketutor.book.kinematics.kinematics_explorer`, interactive.

    Every combination of the values given is drawn with
    :func:`~snaketutor.book.toolkit.svg.robot_svg` (one fixed window for all, so that sizes
    compare): the robot of ``n_links`` links of half-length ``half_length`` whose joint
    angles follow the wave ``φ_i = a sin(ψ + (i - 1) δ)`` (amplitude, phase, phase step;
    :func:`snaketutor.book.draw.robot.wave_configuration`) with the mean link angle ``heading``.
    The note gives the head's position and the largest joint angle, flagged beyond the 25° limit
    (11c). The default grid has 1440 cases (about 1 MB of HTML).

    Parameters
    ----------
    n_links, half_length, amplitude_deg, phase_deg, phase_step_deg, heading_deg : sequence
        The values of each slider ([m] for ``half_length``, [deg] for the angles); the explorer's
        defaults (6 links, 0.2 m, 20°, 90°, 60°, 0°) are shown first where present.
    window : (x_min, x_max, y_min, y_max), optional
        [m] one window for every case; default centred on the centre of mass (the origin) and
        large enough for the largest robot of the grid.
    width_px : int
        Width of the image [px].
    uid : str, optional
        The HTML element's id.

    Returns
    -------
    str
        HTML (:func:`~snaketutor.book.toolkit.explorer.static_explorer`).
    """
    def control(name, label, values, preferred, unit="°", kind=float):
        values = tuple(kind(v) for v in values)
        return Control(name, label, values, unit=unit,
                       default=preferred if preferred in values else None)

    controls = [
        control("n_links", "links N", check_sequence("n_links", n_links, check_chain), 6,
                "", int),
        control("half_length", "half-length l",
                [check_length("half_length", v) for v in half_length], 0.2, " m"),
        control("amplitude_deg", "amplitude a", amplitude_deg, 20.0),
        control("phase_deg", "phase ψ", phase_deg, 90.0),
        control("phase_step_deg", "phase step δ", phase_step_deg, 60.0),
        control("heading_deg", "heading", heading_deg, 0.0),
    ]
    if window is None:     # one window for every case: the extent of the grid's robots
        reach_x, reach_y = 0.0, 0.0
        for n, ll, a, ph, st, hd in itertools.product(*(c.values for c in controls)):
            (xt, yt), (xh, yh) = link_ends(_wave_q(n, a, ph, st, hd), ll)
            reach_x = max(reach_x, np.abs(xt).max(), np.abs(xh).max())
            reach_y = max(reach_y, np.abs(yt).max(), np.abs(yh).max())
        X = math.ceil((reach_x + 0.15) * 10) / 10
        Y = max(math.ceil((reach_y + 0.15) * 10) / 10, 0.35 * X)
        window = (-X, X, -Y, Y)

    def render(n_links, half_length, amplitude_deg, phase_deg, phase_step_deg, heading_deg):
        l = half_length
        q = _wave_q(n_links, amplitude_deg, phase_deg, phase_step_deg, heading_deg)
        phi_max = float(np.degrees(np.abs(relative_angles(q[2:])).max()))
        hx, hy = (round(float(v[-1]), 2) + 0.0 for v in link_positions(q, l))
        over = phi_max > JOINT_LIMIT_DEG + 1e-9
        limit = (f"beyond the {JOINT_LIMIT_DEG:g}° joint limit (11c)" if over
                 else f"within the {JOINT_LIMIT_DEG:g}° joint limit (11c)")
        wave = f"φ_i = {amplitude_deg:g}° sin({phase_deg:g}° + (i − 1)·{phase_step_deg:g}°)"
        alt = (f"The robot of {n_links} links of {2 * l:.2g} m for {wave}, heading "
               f"{heading_deg:g}°: centre of mass at the origin, head at ({hx:.2f}, {hy:.2f}) m,"
               f" largest joint angle {phi_max:.1f}°.")
        note = (f"Head at ({hx:.2f}, {hy:.2f}) m; largest |φ_i| = {phi_max:.1f}°, {limit}.")
        return StaticView(robot_svg(q, l, window=window, width_px=width_px), alt, note)

    return static_explorer(None, controls, render, uid=uid, max_width_px=max(width_px, 760),
                           title="The robot of a joint-angle wave (4), precomputed")


@renamed(l="half_length")
def draw_wave_robot(n_links, half_length, amplitude_deg, phase_deg, phase_step_deg,
                    heading_deg):
    """The explorer's figure: the robot of a joint-angle wave, CoM and head marked."""
    l = half_length
    q = wave_configuration(n_links, np.deg2rad(amplitude_deg), np.deg2rad(phase_deg),
                           np.deg2rad(phase_step_deg), np.deg2rad(heading_deg))
    phi_max = np.rad2deg(np.abs(relative_angles(q[2:])).max())  # [deg]
    fig, ax = plt.subplots(figsize=(7, 3.8))
    robot_axes(ax, title=f"N = {n_links} links, l = {l:.2f} m (links {2 * l:.2f} m long)")
    draw_robot(ax, q, l)
    hx, hy = head_position(q, l)
    ax.plot([], [], "kx", mew=2, label="centre of mass p")
    ax.plot([], [], "*", color="gold", mec="k", ms=12, label="head link centre")
    ax.legend(loc="upper left", fontsize=9)
    reach = n_links * l * 1.05
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-0.7 * reach, 0.7 * reach)
    over = phi_max > JOINT_LIMIT_DEG + 1e-9
    note = f"  > {JOINT_LIMIT_DEG:g}° joint limit (11c)" if over else ""
    ax.text(0.99, 0.02, f"max |φ| = {phi_max:.1f}°" + note,
            transform=ax.transAxes, ha="right", va="bottom", fontsize=9,
            color="tab:red" if over else "k")
    hx, hy = (round(float(v), 2) + 0.0 for v in (hx, hy))  # + 0.0: no "-0.00"
    ax.text(0.99, 0.95, f"head at ({hx:.2f}, {hy:.2f}) m", transform=ax.transAxes, ha="right",
            va="top", fontsize=9)
    plt.show()
    return q


def _wave_robot_alt(n_links, half_length, amplitude_deg, phase_deg, phase_step_deg,
                    heading_deg):
    return (f"The robot of {n_links} links of half-length {half_length:.2f} m drawn in the "
            f"plane, its joint angles a wave of amplitude {amplitude_deg:g}°, phase "
            f"{phase_deg:g}° and phase step {phase_step_deg:g}°, heading {heading_deg:g}°; "
            "the links are red, their centres blue, the centre of mass a black cross and the "
            "head a gold star.")


draw_wave_robot.alt_text = _wave_robot_alt


@renamed(l="half_length")
@checked(n_links="own")
def kinematics_explorer(n_links: int = PAPER.n_links, half_length: float = PAPER.half_length):
    """Number of links, link half-length and a joint-angle wave -> the drawn robot.

    The joint angles are ``phi_i = amplitude * sin(phase + (i - 1) * phase_step)`` and the
    heading is the mean link angle (:func:`snaketutor.book.draw.robot.wave_configuration`); the
    figure is (4) in the paper drawn with the centre of mass ``p`` (cross) and the head (star).
    The static companions for the rendered book are
    :func:`snaketutor.book.kinematics.kinematics_grid` and, interactive without a kernel,
    :func:`snaketutor.book.kinematics.kinematics_static_explorer`.

    Parameters
    ----------
    n_links : int
        Initial number of links (2 to 20).
    half_length : float
        Initial half-length l of a link [m] (0.05 to 0.5).

    Returns
    -------
    ipywidgets.VBox
        The sliders and the figure; display it (last line of a cell).
    """
    n_links = check_chain("n_links", n_links)
    if n_links > 20:
        raise ValueError(f"n_links must be at most 20 in the explorer, got {n_links}")
    l = check_length("half_length", half_length)
    if not 0.05 <= l <= 0.5:
        raise ValueError(f"half_length must be between 0.05 and 0.5 m in the explorer, got {l}")
    style = {"description_width": LABEL_WIDTH}
    common = dict(continuous_update=False, style=style, layout=fill())
    controls = {
        "n_links": widgets.IntSlider(value=n_links, min=2, max=20, description="links N",
                                     **common),
        "half_length": widgets.FloatSlider(value=l, min=0.05, max=0.5, step=0.01,
                                 description="half-length l [m]", **common),
        "amplitude_deg": widgets.FloatSlider(value=20.0, min=0.0, max=45.0, step=1.0,
                                             description="amplitude [°]", **common),
        "phase_deg": widgets.FloatSlider(value=90.0, min=-180.0, max=180.0, step=5.0,
                                         description="phase [°]", **common),
        "phase_step_deg": widgets.FloatSlider(value=60.0, min=0.0, max=180.0, step=5.0,
                                              description="phase step [°]", **common),
        "heading_deg": widgets.FloatSlider(value=0.0, min=-180.0, max=180.0, step=5.0,
                                           description="heading [°]", **common),
    }
    out = live_output(draw_wave_robot, controls)
    names = list(controls)
    return widgets.VBox([wrap([column([controls[k] for k in names[:3]]),
                                column([controls[k] for k in names[3:]])]), out])
