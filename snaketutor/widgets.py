"""ipywidgets explorers for instructors.

Each explorer returns a widget that redraws a figure from :mod:`snaketutor.figures` when a
slider is released (``continuous_update=False``: one redraw per change, not one per pixel), and
has static companions in :mod:`snaketutor.figures` for the rendered book, where no kernel
recomputes anything: a grid figure, and an explorer of precomputed cases that works in the
page itself (:mod:`snaketutor.figures.static_explorer`; its closed loops are run here, by
:func:`closed_loop_static_runs`). The layouts follow the page's width: the controls fill
columns that wrap below each other, so nothing is cut off on a projector or a phone.
"""

from __future__ import annotations

import dataclasses
import html
import inspect
import json
import math
import warnings

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from ._validation import as_finite_array, check_chain, check_length, check_real
from .figures import (
    clearance_over_time,
    closed_loop_summary,
    corridor_snapshots,
    draw_guidance_case,
    draw_robot,
    robot_axes,
    wave_configuration,
)
from .figures._arguments import checked
from .guidance import check_direction, check_gain
from .kinematics import head_position, relative_angles
from .mpc import MPCSettings, ShapeMPC
from .obstacles import OBSTACLE_MARGIN, Disc
from .paths import Circle, Line, Path, Sinusoid, path_from_spec
from .results import SimulationResult
from .scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state
from .simulation import ESTIMATES, simulate

__all__ = ["JOINT_LIMIT_DEG", "render_into", "live_output", "kinematics_explorer",
           "guidance_explorer", "GUIDANCE_PATHS", "closed_loop_explorer", "CLOSED_LOOP_PATHS",
           "closed_loop_static_runs", "ESTIMATION_PROFILES", "estimation_explorer",
           "estimation_static_runs", "dynamic_explorer", "dynamic_static_runs",
           "crest_field", "obstacle_explorer", "obstacle_static_runs"]

_PAPER = MPCSettings()   # the paper's values (13) and Section 4, defined in MPCSettings

JOINT_LIMIT_DEG = math.degrees(_PAPER.joint_limit)
"""[deg] joint-angle limit of the paper's simulation study ((11c), Section 4)."""


def _check_keywords(name: str, func, keywords) -> None:
    """``func`` must take the keyword arguments ``keywords`` (checked before it is called)."""
    try:
        signature = inspect.signature(func)
    except (TypeError, ValueError):
        return
    try:
        signature.bind(**dict.fromkeys(keywords))
    except TypeError:
        raise TypeError(f"{name} must take the keyword arguments {sorted(keywords)}; "
                        f"{getattr(func, '__name__', type(func).__name__)}{signature} does "
                        f"not") from None


@checked(out="output", draw="callable", alt="alt")
def render_into(out, draw, *, alt=None, **kwargs):
    """Run ``draw(**kwargs)`` and put what it shows (figures, HTML, printed text) into ``out``.

    The outputs are captured in the kernel and written to the Output widget's state directly,
    instead of being captured by the front end (``with out:``, as ``interactive_output`` does).
    A headless executor (the book build, nbval) then routes no messages back to the kernel for
    the widget; nbclient can wait forever, now and then, when it does (seen here with both
    ipykernel 6 and 7). In JupyterLab the result is the same either way.

    Parameters
    ----------
    out : ipywidgets.Output
    draw : callable
        Called as ``draw(**kwargs)``.
    alt : str or callable, optional
        The text alternative of the images ``draw`` shows (what the figure shows, in words), or
        a function of the same ``kwargs`` that returns it; by default ``draw.alt_text`` when
        ``draw`` has one. It is stored in each image output's metadata
        (``{"image/png": {"alt": ...}}``), where the book's offline widget script reads it
        and sets it as the ``alt`` of the rendered image.

    Returns
    -------
    whatever ``draw`` returns
    """
    from IPython.utils.capture import capture_output

    _check_keywords("draw", draw, kwargs)
    if callable(alt):
        _check_keywords("alt", alt, kwargs)
    with capture_output() as captured:
        result = draw(**kwargs)
    alt = getattr(draw, "alt_text", None) if alt is None else alt
    text = alt(**kwargs) if callable(alt) else alt
    outputs = []
    if captured.stdout:
        outputs.append({"output_type": "stream", "name": "stdout", "text": captured.stdout})
    for rich in captured.outputs:
        metadata = dict(rich.metadata or {})
        if text:
            for mime in rich.data:
                if mime.startswith("image/"):
                    metadata[mime] = {**metadata.get(mime, {}), "alt": str(text)}
        outputs.append({"output_type": "display_data", "data": rich.data,
                        "metadata": metadata})
    plt.close("all")
    out.outputs = tuple(outputs)
    return result


@checked(draw="callable", controls="widget_map", alt="alt")
def live_output(draw, controls, *, alt=None):
    """An Output widget showing ``draw(**values of controls)``, redrawn when a control changes
    (what ``ipywidgets.interactive_output`` does, through :func:`render_into`; ``alt`` as
    there)."""
    _check_keywords("draw", draw, controls)
    if callable(alt):
        _check_keywords("alt", alt, controls)
    out = widgets.Output()

    def update(_=None):
        render_into(out, draw, alt=alt, **{name: w.value for name, w in controls.items()})

    for w in controls.values():
        w.observe(update, names="value")
    update()
    return out


# Layouts that follow the width of the page (a 1024 px projector, a notebook beside a side
# panel, a phone): every control fills its column (width 100 %, up to a maximum), the columns
# are at least _COLUMN wide and wrap below each other where the row is narrower than two of
# them. A slider's track is its width less the label (_LABEL) and the readout (~95 px): at
# least 150 px in a column of _COLUMN.
_LABEL = "120px"
_COLUMN = "365px"   # 120 px label + a 150 px track + the readout and margins


def _fill(max_width: str = "460px") -> widgets.Layout:
    """A control that fills its column (less its 2 px margins), up to ``max_width``."""
    return widgets.Layout(width="calc(100% - 4px)", max_width=max_width, min_width="0")


def _column(children) -> widgets.VBox:
    return widgets.VBox(children, layout=widgets.Layout(flex=f"1 1 {_COLUMN}", min_width="0",
                                                        max_width="100%"))


def _wrap(children, align: str = "flex-start") -> widgets.HBox:
    """A row whose items wrap onto the next line where it is narrow."""
    return widgets.HBox(children, layout=widgets.Layout(flex_flow="row wrap", width="100%",
                                                        align_items=align,
                                                        grid_gap="2px 6px"))


def _side_label(text: str) -> widgets.HTML:
    """A label in the labels' column, for a control whose own description would sit above it."""
    return widgets.HTML(f"<div style='text-align: right; padding-right: 8px'>{text}</div>",
                        layout=widgets.Layout(width=_LABEL, flex="0 0 auto"))

def _draw_wave_robot(n_links, l, amplitude_deg, phase_deg, phase_step_deg, heading_deg):
    """The explorer's figure: the robot of a joint-angle wave, CoM and head marked."""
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


def _wave_robot_alt(n_links, l, amplitude_deg, phase_deg, phase_step_deg, heading_deg):
    return (f"The robot of {n_links} links of half-length {l:.2f} m drawn in the plane, its "
            f"joint angles a wave of amplitude {amplitude_deg:g}°, phase {phase_deg:g}° and "
            f"phase step {phase_step_deg:g}°, heading {heading_deg:g}°; the links are red, "
            "their centres blue, the centre of mass a black cross and the head a gold star.")


_draw_wave_robot.alt_text = _wave_robot_alt


@checked(n_links="own")
def kinematics_explorer(n_links: int = 6, l: float = 0.2):
    """Number of links, link half-length and a joint-angle wave -> the drawn robot.

    The joint angles are ``phi_i = amplitude * sin(phase + (i - 1) * phase_step)`` and the
    heading is the mean link angle (:func:`snaketutor.figures.robot.wave_configuration`); the figure
    is (4) in the paper drawn with the centre of mass ``p`` (cross) and the head (star). The
    static companions for the rendered book are :func:`snaketutor.figures.robot.kinematics_grid`
    and, interactive without a kernel,
    :func:`snaketutor.figures.static_explorer.kinematics_static_explorer`.

    Parameters
    ----------
    n_links : int
        Initial number of links (2 to 20).
    l : float
        Initial half-length of a link [m] (0.05 to 0.5).

    Returns
    -------
    ipywidgets.VBox
        The sliders and the figure; display it (last line of a cell).
    """
    n_links = check_chain("n_links", n_links)
    if n_links > 20:
        raise ValueError(f"n_links must be at most 20 in the explorer, got {n_links}")
    l = check_length("l", l)
    if not 0.05 <= l <= 0.5:
        raise ValueError(f"l must be between 0.05 and 0.5 m in the explorer, got {l}")
    style = {"description_width": _LABEL}
    common = dict(continuous_update=False, style=style, layout=_fill())
    controls = {
        "n_links": widgets.IntSlider(value=n_links, min=2, max=20, description="links N",
                                     **common),
        "l": widgets.FloatSlider(value=l, min=0.05, max=0.5, step=0.01,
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
    out = live_output(_draw_wave_robot, controls)
    names = list(controls)
    return widgets.VBox([_wrap([_column([controls[k] for k in names[:3]]),
                                _column([controls[k] for k in names[3:]])]), out])


#: The explorer's ready-made paths (label -> constructor); "typed" reads the text box.
GUIDANCE_PATHS = {
    "sinusoid y = sin x (the paper's)": Sinusoid,
    "line y = 0.5 x + 0.5": lambda: Line(0.5, 0.5),
    "circle R = 2": lambda: Circle(2.0),
    "typed expression Φ(x, y) =": None,
}


def _guidance_figure(choice, expression, k, h, x0, y0, duration):
    """The explorer's figure, or a message in words when the input cannot be drawn."""
    from IPython.display import HTML, display

    maker = GUIDANCE_PATHS[choice]
    try:
        path = maker() if maker is not None else Path.from_expression(expression)
    except (ValueError, TypeError) as exc:
        display(HTML(f"<p style='color:#b00'><b>Cannot use this expression.</b> "
                     f"{html.escape(str(exc))}</p>"))
        return None
    fig, (ax_plane, ax_error) = plt.subplots(1, 2, figsize=(7.0, 3.6),
                                             gridspec_kw={"width_ratios": [1.4, 1]})
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            # the window follows the path near the start and the curve (a circle whole)
            t, xi = draw_guidance_case(ax_plane, ax_error, path, k, h, (x0, y0),
                                       duration=duration, dt=0.01, window="auto")
    except (FloatingPointError, ValueError) as exc:
        plt.close(fig)
        display(HTML(f"<p style='color:#b00'><b>The integral curve could not be computed.</b> "
                     f"{html.escape(str(exc))} (A typed potential may be undefined in part of "
                     f"the plane, e.g. log or sqrt of a negative number.)</p>"))
        return None
    ax_plane.legend(fontsize=9, loc="upper left", framealpha=0.85)
    ax_error.legend(fontsize=9, loc="lower left")
    final = abs(float(path.phi(*xi[-1])))
    ax_error.set_title(f"|Φ| at t = {t[-1]:g} s: {final:.1e}", fontsize=9)
    fig.tight_layout()
    plt.show()
    return path


def _guidance_alt(choice, expression, k, h, x0, y0, duration):
    path = f"the typed path {expression} = 0" if GUIDANCE_PATHS[choice] is None else \
        f"the path {choice}"
    return (f"Left: the integral curve of the guidance field (9) for {path}, gain k = {k:.2f}, "
            f"direction h = {h:+d}, from ({x0:g}, {y0:g}) m for {duration:g} s, drawn in red "
            "over the field's streamlines and the path in black. Right: its error |Φ| over "
            "time on a log scale, with the Lyapunov prediction dashed.")


_guidance_figure.alt_text = _guidance_alt


def check_start(start) -> np.ndarray:
    """A start point (x0, y0) [m], or a ValueError naming ``start``."""
    xy = as_finite_array("start", start)
    if xy.shape != (2,):
        raise ValueError(f"start must be a point (x0, y0) [m], got shape {xy.shape}")
    return xy


@checked()
def guidance_explorer(k: float = 2.7, h: int = -1, start=(-1.0, -1.0), duration: float = 6.0):
    """Path (ready-made or typed), gain k, direction h, start -> integral curve of (9), ``|Φ(t)|``.

    The typed potential is parsed safely (:meth:`snaketutor.paths.Path.from_expression`:
    checked against an allow-list, never evaluated); a refused or undefined expression is
    reported in words below the controls. The right panel shows ``|Φ(t)|`` on a log scale with
    the Lyapunov prediction ``|Φ(0)| exp(-k ∫ ||∇Φ||² dt)`` of (10); the plane's window follows
    the path near the start and the curve (:func:`snaketutor.figures.fields.guidance_window`).
    The static companions for the rendered book are
    :func:`snaketutor.figures.fields.guidance_grid` and, interactive without a kernel,
    :func:`snaketutor.figures.static_explorer.guidance_static_explorer`.

    Parameters
    ----------
    k : float
        Initial gain (0.1 to 10).
    h : {1, -1}
        Initial direction; ``-1`` travels the paper's sinusoid towards +x.
    start : pair of floats
        Initial point [m], each coordinate within [-4, 4].
    duration : float
        Initial length of the curve [s] (1 to 20).

    Returns
    -------
    ipywidgets.VBox
    """
    k = check_gain(k)
    if not 0.1 <= k <= 10.0:
        raise ValueError(f"k must be between 0.1 and 10 in the explorer, got {k}")
    h = int(check_direction(h))
    x0, y0 = (float(v) for v in check_start(start))
    if not (-4 <= x0 <= 4 and -4 <= y0 <= 4):
        raise ValueError(f"start must lie in [-4, 4] x [-4, 4] in the explorer, got {(x0, y0)}")
    duration = check_real("duration", duration, positive=True)
    if not 1.0 <= duration <= 20.0:
        raise ValueError(f"duration must be between 1 and 20 s in the explorer, got {duration}")
    style = {"description_width": _LABEL}
    common = dict(continuous_update=False, style=style, layout=_fill())
    controls = {
        "choice": widgets.Dropdown(options=list(GUIDANCE_PATHS), description="path",
                                   style=style, layout=_fill()),
        "expression": widgets.Text(value="y - 0.5*sin(1.5*x) - 0.2*x", description="Φ(x, y) =",
                                   placeholder="e.g. y - 0.5*sin(1.5*x)", **common),
        "k": widgets.FloatLogSlider(value=k, base=10, min=-1, max=1, step=0.05,
                                    description="gain k", readout_format=".2f", **common),
        # (its label is a widget of its own, beside it, as in the closed-loop explorer)
        "h": widgets.ToggleButtons(options=[("h = -1", -1), ("h = +1", 1)], value=h,
                                   style={"button_width": "80px"}),
        "x0": widgets.FloatSlider(value=x0, min=-4, max=4, step=0.1, description="start x [m]",
                                  **common),
        "y0": widgets.FloatSlider(value=y0, min=-4, max=4, step=0.1, description="start y [m]",
                                  **common),
        "duration": widgets.FloatSlider(value=duration, min=1, max=20, step=0.5,
                                        description="duration [s]", **common),
    }
    out = live_output(_guidance_figure, controls)
    direction = widgets.HBox([_side_label("direction"), controls["h"]],
                             layout=widgets.Layout(flex_flow="row wrap", align_items="center"))
    left = _column([controls["choice"], controls["expression"], direction])
    right = _column([controls[n] for n in ("k", "x0", "y0", "duration")])
    return widgets.VBox([_wrap([left, right]), out])


#: The closed-loop explorer's paths (label -> specification for
#: :func:`snaketutor.paths.path_from_spec`); None reads the text box.
CLOSED_LOOP_PATHS = {
    "sinusoid y = sin x (the paper's)": "sinusoid",
    "line y = 0.5 x": "line",
    "circle R = 2 m": "circle",
    "typed expression Φ(x, y) =": None,
}


@checked(initial="result")
def closed_loop_explorer(initial=None, *, duration: float = PAPER_DURATION):
    """Horizon, weights, current, estimate and path -> a fresh closed loop, on a Run button.

    A run takes seconds (one MPC solve per 0.1 s of simulated time), so the controls do not
    re-run on every change: they are read when **Run** is pressed, a progress bar follows the
    run, and the result is drawn with :func:`snaketutor.figures.closed_loop.closed_loop_summary`
    (the robot at four times and each link's error) with the Table 1 metrics in the title. Bad
    input (a refused expression, a horizon that is not a multiple of 0.1 s) is reported in words.
    The static companions for the rendered book are
    :func:`snaketutor.figures.closed_loop.closed_loop_grid` and, interactive without a kernel,
    :func:`snaketutor.figures.static_explorer.closed_loop_static_explorer` (of the runs of
    :func:`closed_loop_static_runs`).

    Parameters
    ----------
    initial : SimulationResult, optional
        A recorded run to show before the first Run (e.g. the chapter's main run), so the page
        shows a result without re-solving.
    duration : float
        Initial simulated time [s] (2 to 30).

    Returns
    -------
    ipywidgets.VBox
        The controls and the output. ``box.run()`` runs it from code; ``box.result`` holds the
        last result shown, ``box.status`` the status line.
    """
    if initial is not None and not isinstance(initial, SimulationResult):
        raise TypeError(f"initial must be None or a SimulationResult, got {type(initial).__name__}")
    duration = check_real("duration", duration, positive=True)
    if not 2.0 <= duration <= 30.0:
        raise ValueError(f"duration must be between 2 and 30 s in the explorer, got {duration}")
    # Layout: every label gets a fixed column of its own (description_width), wide enough for
    # the longest one, so a label never runs into the slider or into the readout of the control
    # beside it; each slider fills its column (_fill), and the two columns of sliders wrap
    # below each other where the page is narrow (_wrap).
    style = {"description_width": _LABEL}
    tips = {"known": "the MPC plans with the true current",
            "stochastic": "the MPC plans with a noisy estimate, drawn at every sample",
            "unknown": "the MPC plans with no current"}
    common = dict(continuous_update=False, style=style, layout=_fill())
    c = {
        "path": widgets.Dropdown(options=list(CLOSED_LOOP_PATHS), description="path", style=style,
                                 layout=_fill("560px")),
        "expression": widgets.Text(value="y - 0.8*sin(0.8*x)", description="typed Φ(x, y) =",
                                   placeholder="e.g. y - 0.5*sin(1.5*x)", continuous_update=False,
                                   style=style, layout=_fill("560px")),
        "horizon": widgets.FloatSlider(value=_PAPER.horizon, min=0.2, max=3.0, step=_PAPER.dt,
                                       description="horizon T [s]", **common),
        "duration": widgets.FloatSlider(value=duration, min=2.0, max=30.0, step=1.0,
                                        description="duration [s]", **common),
        "q_body": widgets.FloatLogSlider(value=_PAPER.Q[0], base=10, min=-2, max=2, step=0.1,
                                         description="Q body links", readout_format=".3g",
                                         **common),
        "q_head": widgets.FloatLogSlider(value=_PAPER.Q[-1], base=10, min=-2, max=3, step=0.1,
                                         description="Q head link", readout_format=".3g", **common),
        "w_N": widgets.FloatLogSlider(value=_PAPER.w_N, base=10, min=-2, max=2, step=0.1,
                                      description="head weight w_N", readout_format=".3g",
                                      **common),
        "r_ang": widgets.FloatLogSlider(value=_PAPER.R[-1], base=10, min=-4, max=1, step=0.1,
                                        description="R angular", readout_format=".3g", **common),
        "r_lin": widgets.FloatLogSlider(value=_PAPER.R[0], base=10, min=-4, max=1, step=0.1,
                                        description="R linear", readout_format=".3g", **common),
        "vcx": widgets.FloatSlider(value=PAPER_CURRENT[0], min=-0.5, max=0.5, step=0.05,
                                   description="current V_cx [m/s]", **common),
        "vcy": widgets.FloatSlider(value=PAPER_CURRENT[1], min=-0.5, max=0.5, step=0.05,
                                   description="current V_cy [m/s]", **common),
        # (its label is a widget of its own, beside it: a ToggleButtons' own description
        # puts the buttons on a line below it in the rendered book)
        "estimate": widgets.ToggleButtons(options=list(ESTIMATES), value="known",
                                          tooltips=[tips.get(e, e) for e in ESTIMATES],
                                          style={"button_width": "86px"}),
        "seed": widgets.BoundedIntText(value=0, min=0, max=2**31 - 1, description="seed",
                                       style={"description_width": "40px"},
                                       layout=widgets.Layout(width="150px")),
    }
    button = widgets.Button(description="Run", button_style="primary", icon="play")
    bar = widgets.IntProgress(value=0, min=0, max=1, description="",
                              layout=widgets.Layout(width="160px"))
    status = widgets.HTML()
    out = widgets.Output()
    box = widgets.VBox()

    def show(result, title):
        # The figure goes straight into the Output widget's state (no output capture): a
        # headless executor (the book build, nbval) then has no capture messages to route.
        def summary():
            closed_loop_summary(result, title=title, figsize=(7.5, 3.3))
            plt.show()

        render_into(out, summary, alt=f"The closed loop {title}: the robot on the path at four "
                    "times (left) and each link's error over time (right), with the run's mean "
                    "link error, active constraints and failed solves in the title.")
        box.result = result

    def run(_=None):
        v = {name: w.value for name, w in c.items()}
        spec = CLOSED_LOOP_PATHS[v["path"]]
        try:
            path = path_from_spec(v["expression"] if spec is None else spec)
            dt, n = _PAPER.dt, _PAPER.n_links
            horizon = round(v["horizon"] / dt) * dt          # a whole multiple of dt
            weights = (v["q_body"],) * (n - 1) + (v["q_head"],)
            mpc = ShapeMPC(path, horizon=horizon, Q=weights, F=weights, w_N=v["w_N"],
                           R=(v["r_lin"],) * 2 + (v["r_ang"],) * n)
        except (ValueError, TypeError) as exc:
            status.value = (f"<span style='color:#b00'><b>Cannot run:</b> "
                            f"{html.escape(str(exc))}</span>")
            return None
        status.value = "running ..."
        bar.value, bar.max = 0, max(int(round(v["duration"] / _PAPER.dt)), 1)

        def progress(k, K):
            bar.max = K
            bar.value = k

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            result = simulate(mpc, paper_initial_state(_PAPER.n_links), float(v["duration"]),
                              (v["vcx"], v["vcy"]), estimate=v["estimate"], seed=int(v["seed"]),
                              progress=progress)
        m = result.metrics
        status.value = (f"{m['wall_time']:.1f} s wall, {m['avg_solve_time'] * 1e3:.1f} ms per "
                        f"solve, {m['failures']} failed solve(s)"
                        + (f" ({len(caught)} warning(s): the previous plan's next input "
                           "was applied)" if caught else ""))
        show(result, f"{path.name}, T = {horizon:g} s, {v['estimate']} current "
                     f"({v['vcx']:g}, {v['vcy']:g}) m/s")
        return result

    button.on_click(run)

    def heading(text):
        return widgets.HTML(f"<b>{text}</b>", layout=widgets.Layout(margin="6px 0 0 4px"))

    left = _column([heading("loop and current")]
                   + [c[n] for n in ("horizon", "duration", "vcx", "vcy")])
    right = _column([heading("weights of the cost (13)")]
                    + [c[n] for n in ("q_body", "q_head", "w_N", "r_ang", "r_lin")])
    box.children = [widgets.VBox([c["path"], c["expression"]],
                                 layout=widgets.Layout(width="100%")),
                    _wrap([left, right]),
                    _wrap([_side_label("current estimate"), c["estimate"], c["seed"]], "center"),
                    _wrap([button, bar, status], "center"), out]
    box.status = status
    box.result = None
    box.run = run
    box.controls = c
    if initial is not None:
        m = initial.metrics
        status.value = (f"showing a recorded run ({m.get('wall_time', float('nan')):.1f} s wall); "
                        "press Run")
        show(initial, "recorded run: " + str(initial.info.get("path", "")))
    return box


@checked(horizons="positives", w_N="nonnegs", estimates="texts", reuse="results0", jit="flag",
         progress="progress")
def closed_loop_static_runs(horizons=(0.5, 1.0, 2.0), w_N=(0.0, 1.0, 5.0),
                            estimates=("known", "stochastic", "unknown"), *, path=None,
                            duration: float = 10.0, current=PAPER_CURRENT, reuse=(),
                            jit: bool | None = False, progress=None) -> list[SimulationResult]:
    """The closed loops of a grid, for the explorer of the static page
    (:func:`snaketutor.figures.static_explorer.closed_loop_static_explorer`).

    One run from the paper's start for every horizon ``T``, head weight ``w_N`` and current
    estimate, with the paper's other settings (13); one MPC is built per ``(T, w_N)`` and run
    once per estimate. The default grid (3 x 3 x 3 = 27 runs of 10 s) takes about 12 s here.

    Parameters
    ----------
    horizons : sequence of float
        [s] prediction horizons (whole multiples of 0.1 s).
    w_N : sequence of float
        Weights of the head-velocity term (13a).
    estimates : sequence of str
        Names of :data:`snaketutor.simulation.ESTIMATES`.
    path : Path or str, optional
        Default the paper's sinusoid (:func:`snaketutor.paths.path_from_spec`).
    duration : float
        [s] length of every run.
    current : (float, float)
        [m/s] the true current.
    reuse : iterable of SimulationResult
        Runs already made (e.g. the chapter's main run): one whose settings, path, duration,
        current, estimate and seed are those of a grid point is used instead of a new run.
    jit : bool or None
        Passed to :class:`snaketutor.mpc.ShapeMPC`; ``False`` (default) builds each MPC in a
        fraction of a second without a compiler, and solves nearly as fast here.
    progress : callable, optional
        Called as ``progress(done, total)`` after every run.

    Returns
    -------
    list of SimulationResult
        In the order of the grid (horizon, then w_N, then estimate).
    """
    path = path_from_spec("sinusoid" if path is None else path)
    duration = check_real("duration", duration, positive=True)
    for e in estimates:
        if e not in ESTIMATES:
            raise ValueError(f"estimates must be among {ESTIMATES}, got {e!r}")
    reuse = list(reuse)
    for r in reuse:
        if not isinstance(r, SimulationResult):
            raise TypeError(f"reuse must hold SimulationResults, got {type(r).__name__}")
    true_current = [float(v) for v in np.asarray(current, dtype=float).reshape(2)]
    total = len(horizons) * len(w_N) * len(estimates)
    runs = []
    for horizon in horizons:
        for w in w_N:
            settings = json.loads(json.dumps(dataclasses.asdict(
                ShapeMPC.settings_for(horizon=float(horizon), w_N=float(w)))))
            mpc = None
            for estimate in estimates:
                wanted = {"path": str(path.expr), "settings": settings,
                          "duration": duration, "current": true_current,
                          "estimate": estimate, "seed": 0}
                found = next((r for r in reuse
                              if all(r.info.get(key) == value for key, value in wanted.items())),
                             None)
                if found is None:
                    if mpc is None:
                        mpc = ShapeMPC(path, horizon=float(horizon), w_N=float(w), jit=jit)
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)   # failures: recorded
                        found = simulate(mpc, paper_initial_state(mpc.n_links), duration,
                                         true_current, estimate=estimate)
                runs.append(found)
                if progress is not None:
                    progress(len(runs), total)
    return runs


#: the currents of the estimation explorer: list label -> key of
#: :data:`snaketutor.studies.estimation.PROFILES`
ESTIMATION_PROFILES = {"constant (the paper's)": "constant", "step at t = 6 s": "step",
                       "rotating": "rotating"}


def _estimation_figure(noise_cm, process_std, profile, estimate, seed, *, mpc=None):
    from .figures import current_estimate_figure
    from .kalman import KalmanCurrent
    from .studies.estimation import PROFILES, estimate_error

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
def estimation_explorer(*, noise_cm: float = 1.0, process_std: float = 0.2):
    """Position noise, the filter's process noise, the current and the estimate -> a fresh
    closed loop (about half a second), redrawn when a control is released
    (``continuous_update=False``): the current estimate against the truth
    (:func:`snaketutor.figures.estimation.current_estimate_figure`), with the average link
    error and the estimate's error after the transient in the title. The static companion
    for the rendered book is
    :func:`snaketutor.figures.estimation.estimation_static_explorer` (runs of
    :func:`estimation_static_runs`).

    Returns
    -------
    ipywidgets.VBox
        ``box.controls`` are the controls.
    """
    noise_cm = check_real("noise_cm", noise_cm, nonnegative=True)
    process_std = check_real("process_std", process_std, positive=True)
    style = {"description_width": _LABEL}
    common = dict(continuous_update=False, style=style, layout=_fill())
    mpc = ShapeMPC(Sinusoid())
    c = {
        "noise_cm": widgets.FloatSlider(value=noise_cm, min=0.0, max=5.0, step=0.5,
                                        description="noise σ [cm]", **common),
        "process_std": widgets.FloatLogSlider(value=process_std, base=10, min=-2, max=1,
                                              step=0.1, description="process σ_a [m/s²]",
                                              readout_format=".3g", **common),
        "profile": widgets.Dropdown(options=list(ESTIMATION_PROFILES),
                                    value="step at t = 6 s", description="current",
                                    style=style, layout=_fill()),
        "estimate": widgets.Dropdown(options=list(ESTIMATES), value="kalman",
                                     description="estimate", style=style, layout=_fill()),
        "seed": widgets.BoundedIntText(value=0, min=0, max=2**31 - 1, description="seed",
                                       style=style, layout=_fill()),
    }

    def draw(**values):
        _estimation_figure(**values, mpc=mpc)

    out = live_output(draw, c, alt="The two components of the current estimate (coloured) "
                      "against the true current (black) over 15 s, with the run's average "
                      "link error and the estimate's error after t = 8 s in the title.")
    box = widgets.VBox([_wrap([_column([c["noise_cm"], c["process_std"]]),
                               _column([c["profile"], c["estimate"], c["seed"]])]), out])
    box.controls = c
    return box


@checked(profiles="texts", progress="progress")
def estimation_static_runs(noises=(0.0, 0.01, 0.03), process_stds=(0.05, 0.2, 1.0),
                           profiles=("constant", "step", "rotating"), *, progress=None) -> dict:
    """The Kalman filter's closed loops for the explorer of the static page
    (:func:`snaketutor.figures.estimation.estimation_static_explorer`): one 15 s run of the paper's
    scenario for every noise sigma [m], process noise sigma_a [m/s^2] and current profile
    (:data:`snaketutor.studies.estimation.PROFILES`), seed 0. The default grid is 27 runs.

    Returns
    -------
    dict
        ``(noise, process_std, profile) -> SimulationResult``.
    """
    from .kalman import KalmanCurrent
    from .studies.estimation import PROFILES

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


@checked(bandwidths="positives", force_scales="positives", progress="progress")
def dynamic_static_runs(bandwidths=(1.0, 5.0, 20.0), force_scales=(0.5, 0.75, 1.0), *,
                        duration: float = 10.0, progress=None) -> list[SimulationResult]:
    """The dynamic closed loops of a grid of low-level gains and force limits, for the static
    explorer of the chapter *Beyond kinematics*
    (:func:`snaketutor.figures.static_explorer.closed_loop_static_explorer` with the controls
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
    from .dynamics import ComputedTorque, SnakeDynamics
    from .plants import DynamicPlant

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
    :func:`snaketutor.figures.dynamics.kinematic_vs_dynamic_figure`. The static companions for
    the rendered book are :func:`snaketutor.figures.dynamics.dynamic_gap_figure` and, without
    a kernel, :func:`~snaketutor.figures.static_explorer.closed_loop_static_explorer` of the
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
    from .dynamics import ComputedTorque, SnakeDynamics
    from .figures.dynamics import kinematic_vs_dynamic_figure
    from .plants import DynamicPlant

    duration = check_real("duration", duration, positive=True)
    if not 2.0 <= duration <= 30.0:
        raise ValueError(f"duration must be between 2 and 30 s in the explorer, got {duration}")
    style = {"description_width": _LABEL}
    common = dict(continuous_update=False, style=style, layout=_fill())
    c = {
        "bandwidth": widgets.FloatLogSlider(value=20.0, base=10, min=-0.5, max=1.7, step=0.1,
                                            description="bandwidth ω [rad/s]",
                                            readout_format=".3g", **common),
        "force_scale": widgets.FloatSlider(value=1.0, min=0.2, max=2.0, step=0.05,
                                           description="force limits ×", **common),
        "k": widgets.FloatSlider(value=_PAPER.k, min=0.5, max=10.0, step=0.1,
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
    box.children = [_wrap([_column([c[n] for n in ("bandwidth", "force_scale", "duration")]),
                           _column([c[n] for n in ("k", "added_mass_scale")])]),
                    _wrap([button, status], "center"), out]
    box.status, box.result, box.run, box.controls = status, None, run, c
    if kinematic is not None and dynamic is not None:
        status.value = "showing recorded runs; press Run"
        show(kinematic, dynamic, "recorded runs at the paper's setting")
    return box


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
    draws both (:func:`snaketutor.figures.obstacles.corridor_snapshots`) and their clearance
    over time (:func:`snaketutor.figures.obstacles.clearance_over_time`). The static companion
    is :func:`snaketutor.figures.obstacles.obstacle_static_explorer` of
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
    style = {"description_width": _LABEL}
    common = dict(continuous_update=False, style=style, layout=_fill())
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
    box.children = [_wrap([_column([c["x"], c["gap"]]), _column([c["radius"], c["margin"]])]),
                    _wrap([button, status], "center"), out]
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
    (:func:`snaketutor.figures.obstacles.obstacle_static_explorer`): for every combination, the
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
