"""The live explorer of the closed loop (ipywidgets): a run of the shape MPC per press of
**Run**, drawn at a glance.
"""

from __future__ import annotations

import html
import warnings

import ipywidgets as widgets
import matplotlib.pyplot as plt

from ..._validation import check_real
from ...mpc import ShapeMPC
from ...path_registry import PATHS, path_from_spec
from ...results import SimulationResult
from ...scenario import PAPER_CURRENT, PAPER_DURATION, paper_initial_state
from ...simulation import ESTIMATES, simulate
from ..toolkit.arguments import checked
from ..toolkit.live import LABEL_WIDTH, PAPER, column, fill, render_into, side_label, wrap
from .figures import closed_loop_summary

__all__ = ["closed_loop_explorer", "CLOSED_LOOP_PATHS"]


#: The closed-loop explorer's paths (label -> specification for
#: :func:`snaketutor.path_registry.path_from_spec`): every path of
#: :data:`snaketutor.path_registry.PATHS`; None reads the text box.
CLOSED_LOOP_PATHS = PATHS.menu(typed=True)


@checked(initial="result")
def closed_loop_explorer(initial=None, *, duration: float = PAPER_DURATION):
    """Horizon, weights, current, estimate and path -> a fresh closed loop, on a Run button.

    A run takes seconds (one MPC solve per 0.1 s of simulated time), so the controls do not
    re-run on every change: they are read when **Run** is pressed, a progress bar follows the
    run, and the result is drawn with
    :func:`snaketutor.book.closed_loop.figures.closed_loop_summary` (the robot at four times and
    each link's error) with the Table 1 metrics in the title. Bad input (a refused expression, a
    horizon that is not a multiple of 0.1 s) is reported in words. The static companions for the
    rendered book are :func:`snaketutor.book.closed_loop.figures.closed_loop_grid` and,
    interactive without a kernel,
    :func:`snaketutor.book.closed_loop.static.closed_loop_static_explorer` (of the runs of
    :func:`~snaketutor.book.closed_loop.runs.closed_loop_static_runs`).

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
    # beside it; each slider fills its column (fill), and the two columns of sliders wrap
    # below each other where the page is narrow (wrap).
    style = {"description_width": LABEL_WIDTH}
    tips = {"known": "the MPC plans with the true current",
            "stochastic": "the MPC plans with a noisy estimate, drawn at every sample",
            "unknown": "the MPC plans with no current"}
    common = dict(continuous_update=False, style=style, layout=fill())
    c = {
        "path": widgets.Dropdown(options=list(CLOSED_LOOP_PATHS), description="path", style=style,
                                 layout=fill("560px")),
        "expression": widgets.Text(value="y - 0.8*sin(0.8*x)", description="typed Φ(x, y) =",
                                   placeholder="e.g. y - 0.5*sin(1.5*x)", continuous_update=False,
                                   style=style, layout=fill("560px")),
        "horizon": widgets.FloatSlider(value=PAPER.horizon, min=0.2, max=3.0, step=PAPER.dt,
                                       description="horizon T [s]", **common),
        "duration": widgets.FloatSlider(value=duration, min=2.0, max=30.0, step=1.0,
                                        description="duration [s]", **common),
        "q_body": widgets.FloatLogSlider(value=PAPER.Q[0], base=10, min=-2, max=2, step=0.1,
                                         description="Q body links", readout_format=".3g",
                                         **common),
        "q_head": widgets.FloatLogSlider(value=PAPER.Q[-1], base=10, min=-2, max=3, step=0.1,
                                         description="Q head link", readout_format=".3g", **common),
        "w_N": widgets.FloatLogSlider(value=PAPER.w_N, base=10, min=-2, max=2, step=0.1,
                                      description="head weight w_N", readout_format=".3g",
                                      **common),
        "r_ang": widgets.FloatLogSlider(value=PAPER.R[-1], base=10, min=-4, max=1, step=0.1,
                                        description="R angular", readout_format=".3g", **common),
        "r_lin": widgets.FloatLogSlider(value=PAPER.R[0], base=10, min=-4, max=1, step=0.1,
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
            dt, n = PAPER.dt, PAPER.n_links
            horizon = round(v["horizon"] / dt) * dt          # a whole multiple of dt
            weights = (v["q_body"],) * (n - 1) + (v["q_head"],)
            mpc = ShapeMPC(path, horizon=horizon, Q=weights, F=weights, w_N=v["w_N"],
                           R=(v["r_lin"],) * 2 + (v["r_ang"],) * n)
        except (ValueError, TypeError) as exc:
            status.value = (f"<span style='color:#b00'><b>Cannot run:</b> "
                            f"{html.escape(str(exc))}</span>")
            return None
        status.value = "running ..."
        bar.value, bar.max = 0, max(int(round(v["duration"] / PAPER.dt)), 1)

        def progress(k, K):
            bar.max = K
            bar.value = k

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            result = simulate(mpc, paper_initial_state(PAPER.n_links), float(v["duration"]),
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

    left = column([heading("loop and current")]
                   + [c[n] for n in ("horizon", "duration", "vcx", "vcy")])
    right = column([heading("weights of the cost (13)")]
                    + [c[n] for n in ("q_body", "q_head", "w_N", "r_ang", "r_lin")])
    box.children = [widgets.VBox([c["path"], c["expression"]],
                                 layout=widgets.Layout(width="100%")),
                    wrap([left, right]),
                    wrap([side_label("current estimate"), c["estimate"], c["seed"]], "center"),
                    wrap([button, bar, status], "center"), out]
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
