"""Every figure function of snaketutor.book is readable at the size the book shows it.

The book shows a figure as the inline backend saves it (``bbox_inches="tight"``, 0.1 in of
padding, at the figure's dpi: 100 unless a function sets its own) and scales a wider image
down to the 752 px column. A font of ``s`` pt is therefore read at
``s * min(1, 752 / width_px) * dpi / 100`` pt (``width_px`` the saved image's width), and every
text of a figure (titles, labels, tick labels, legends, annotations, colour bars) must be read
at >= 9 pt. Subplot titles must not overlap one another (nor the figure's suptitle).

The figures are drawn with small synthetic inputs (a 4 s closed loop of the closed-loop figure
tests, made-up benchmark rows as in tests/test_studies_realtime.py); the functions that draw
into a given axes (``draw_*``) are drawn into a figure of the column's width (7 in). The
live explorers' figures, which the book shows in the widgets' state, are
measured too.
"""

from __future__ import annotations

import functools
import importlib
import math
import pkgutil
import types

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.text import Text  # noqa: E402

import snaketutor.book  # noqa: E402
from snaketutor.book import estimation as book_estimation  # noqa: E402
from snaketutor.book import guidance as book_guidance  # noqa: E402
from snaketutor.book import kinematics as book_kinematics  # noqa: E402
from snaketutor.mpc import ShapeMPC  # noqa: E402
from snaketutor.obstacles import Disc  # noqa: E402
from snaketutor.paths import Sinusoid  # noqa: E402
from snaketutor.profiling import SolveProfile  # noqa: E402
from snaketutor.simulation import simulate  # noqa: E402
from snaketutor.studies.dynamics import GapRow  # noqa: E402
from snaketutor.studies.realtime import HorizonSweep, ladder  # noqa: E402
from snaketutor.studies.sampling import SamplingCase  # noqa: E402
from snaketutor.studies.sensitivity import SensitivityRow, SensitivityStudy  # noqa: E402
from snaketutor.studies.table1 import PAPER_TABLE1, Table1Row  # noqa: E402

#: every public name (``__all__``) of the book's modules, the self-checks aside
BOOK_MODULES = [importlib.import_module(info.name) for info in
                pkgutil.walk_packages(snaketutor.book.__path__, "snaketutor.book.")
                if ".exercises" not in info.name]
book = types.SimpleNamespace(**{name: getattr(module, name) for module in BOOK_MODULES
                                for name in getattr(module, "__all__", ())})
book.__all__ = sorted(vars(book))

COLUMN_PX = 752          # the book's content column at a 1280 px window
MIN_PT = 9.0             # the smallest font a reader should have to read
PAD_IN = 0.1             # savefig's pad_inches with bbox_inches="tight"
L = 0.2                  # [m] half a link's length, the paper's


@pytest.fixture(scope="module")
def run():
    return simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=4.0)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _column_axes(nrows=1, ncols=1, height=4.0):
    """Axes in a figure of the column's width, for the functions that draw into an axes."""
    _, axes = plt.subplots(nrows, ncols, figsize=(7.0, height), layout="constrained")
    return axes


def _wave(n=6, amp=0.4, x=0.0):
    return book.wave_configuration(n, amp, np.pi / 2, np.pi / 3, 0.0, p=(x, np.sin(x)))


def _plan(M=10, n=6):
    """A made-up plan: the robot sliding along the sine, its joint wave advancing."""
    t = 0.1 * np.arange(M + 1)
    q = np.array([_wave(n, 0.4, -1.0 + 0.1 * j) for j in range(M + 1)])
    u = np.diff(q, axis=0) / 0.1
    return t, q, u


def _bench_rows():
    """Rows of a solver comparison with made-up numbers (as tests/conftest.py's bench_row)."""
    return [{"variant": v, "jit": False, "cold_ms": 10.0, "median_ms": ms, "mean_ms": ms,
             "p99_ms": 2 * ms, "max_ms": 3 * ms, "iterations": 3.0, "build_s": 0.2,
             "loop_s": 0.05, "avg_link_error": 0.065, "fallbacks": 0, "failures": 0}
            for v, ms in (("opti-mx", 24.0), ("ipopt", 6.0), ("ipm", 1.2), ("rti", 0.6))]


def _profile(solver="ipm"):
    parts = {"residuals and Jacobians": 0.20, "Hessian of the Lagrangian": 0.15,
             "banded Cholesky (LAPACK)": 0.10, "line search": 0.05, "guess and plan": 0.08}
    kinds = {"residuals and Jacobians": "function evaluation",
             "Hessian of the Lagrangian": "function evaluation",
             "banded Cholesky (LAPACK)": "solver and linear algebra",
             "line search": "Python and numpy", "guess and plan": "Python and numpy"}
    return SolveProfile(solver, True, 20, parts, kinds, 0.58, 0.5, 4.0)


def _sampling_cases(run):
    return [SamplingCase(0.5, 0.1, 5, 0.1, 0.01, 0.01, 1.0 * k, 1.0 * k, 1.5 * k, 2.0 * k, 0.2, 0,
                         run) for k in (1, 2)]


def _sensitivity_study():
    m = {"avg_link_error": 0.05, "active_constraints": 1, "avg_solve_time": 0.01}
    e = {"mean_abs_steady": 0.04, "mean_sq_steady": 0.002}
    rows = [SensitivityRow(group, value, False, m, e)
            for group, value in (("horizon", "1 s"), ("horizon", "2 s"), ("current", "known"),
                                 ("current", "estimated"), ("weights", "paper's"))]
    return SensitivityStudy(None, None, rows, {}, 0.0)


def _table1_rows():
    return [Table1Row(c, {"avg_link_error": 0.01 / (1 + c.horizon), "avg_solve_time": 0.001,
                          "active_constraints": 3}) for c in PAPER_TABLE1]


@functools.cache
def _dynamic_run():
    """A short dynamic closed loop and the plant's steps (1 s, T = 0.5 s)."""
    from snaketutor.dynamics import SnakeDynamics
    from snaketutor.estimators import KnownCurrent
    from snaketutor.loop import ClosedLoop
    from snaketutor.plants import DynamicPlant
    from snaketutor.scenario import PAPER_CURRENT, paper_initial_state

    mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    plant = DynamicPlant(SnakeDynamics(), 0.1, PAPER_CURRENT)
    loop = ClosedLoop(mpc, plant, KnownCurrent(PAPER_CURRENT), paper_initial_state())
    steps = []
    loop.run(5, observers=[lambda s: steps.append(plant.last_step)])
    return simulate(mpc, duration=1.0, plant="dynamic"), steps


def _gap_studies(run):
    dyn, _ = _dynamic_run()
    rows = {p: [GapRow(p, v, run, dyn, r, math.radians(d), r, 0.0, f)
                for v, r, d, f in ((0.5, 1.9, 2.0, 0), (2.0, 1.0, 0.5, 0), (20.0, 1.0, 9.0, 3))]
            for p in ("bandwidth", "force_scale", "k", "added_mass_scale")}
    return rows


def _animation_figure(run):
    anim = book.closed_loop_animation(run, max_frames=3)
    anim.to_jshtml()                             # rendered, as the chapters do
    anim._func(int(anim.frame_indices[-1]))      # the last frame, with its title
    return anim._fig


def _draw_into(draw, **kw):
    def figure(run):
        ax = _column_axes(**kw)
        draw(ax, run)
        return np.ravel(ax)[0].figure
    return figure


def _signals(axes, run):
    t, q, u = _plan()
    book.draw_plan_signals(axes, t, q, u, joint_limit=np.deg2rad(25),
                              angular_rate_limit=np.deg2rad(40), linear_rate_limit=0.3)


#: every figure function of snaketutor.book, drawn with small inputs: name -> run -> Figure
FIGURES = {
    "robot_axes": lambda run: book.robot_axes(title="a robot").figure,
    "draw_robot": _draw_into(lambda ax, run: book.draw_robot(book.robot_axes(ax),
                                                                 _wave(), L)),
    "robot_gallery": lambda run: book.robot_gallery(
        {"straight": _wave(6, 0.0), "a gentle wave": _wave(6, 0.3), "a strong wave": _wave(6, 0.6),
         "a coil": _wave(6, 0.9)}, L),
    "kinematics_grid": lambda run: book.kinematics_grid(),
    "draw_link_velocities": _draw_into(lambda ax, run: book.draw_link_velocities(
        book.robot_axes(ax), _wave(), 0.1 * np.ones(8), L, label="velocities (5)")),
    "draw_offsets": _draw_into(lambda ax, run: book.draw_offsets(book.robot_axes(ax),
                                                                     _wave(), L)),
    "draw_corridor": _draw_into(lambda ax, run: (
        book.draw_corridor(ax, np.c_[np.linspace(0, 6, 50), np.sin(np.linspace(0, 6, 50))],
                              0.3), ax.legend())),
    "draw_rigid_body": _draw_into(lambda ax, run: (
        book.draw_rigid_body(book.robot_axes(ax), (3.0, 0.0), 0.0, 2.4), ax.legend())),
    "scheme_diagram": lambda run: book.scheme_diagram().figure,
    "path_axes": lambda run: book.path_axes(title="a window").figure,
    "draw_potential": _draw_into(lambda ax, run: book.draw_potential(ax, Sinusoid())),
    "draw_guidance_field": _draw_into(lambda ax, run: book.draw_guidance_field(
        ax, Sinusoid(), 2.7, -1, resolution=21)),
    "draw_guidance_case": _draw_into(lambda axes, run: book.draw_guidance_case(
        axes[0], axes[1], Sinusoid(), 2.7, -1, (-1.0, -1.0), duration=2.0, dt=0.05),
        ncols=2, height=3.5),
    "guidance_grid": lambda run: book.guidance_grid(duration=2.0, dt=0.05),
    "draw_path": _draw_into(lambda ax, run: (book.draw_path(ax, Sinusoid(), (-4, 4, -3, 3)),
                                             ax.legend())),
    "draw_link_ends": _draw_into(lambda ax, run: book.draw_link_ends(
        book.robot_axes(ax), _wave(), L, label="link ends")),
    "draw_prediction": _draw_into(lambda ax, run: (book.draw_prediction(
        ax, Sinusoid(), _plan()[1], L, k=2.7, h=-1, every=5), ax.legend())),
    "draw_plan_signals": _draw_into(_signals, nrows=3, height=7.0),
    "figure4_angles_velocities": lambda run: book.figure4_angles_velocities(run),
    "figure5_link_errors": lambda run: book.figure5_link_errors(run, zoom_after=1.0),
    "figure6_snapshots": lambda run: book.figure6_snapshots(run, (1.0, 2.0, 3.0)).figure,
    "closed_loop_summary": lambda run: book.closed_loop_summary(run, title="one run"),
    "closed_loop_grid": lambda run: book.closed_loop_grid(
        [run] * 5, ["paper's run", "circle R = 2 m", "longer horizon", "no current", "N = 10"]),
    "closed_loop_animation": _animation_figure,
    "table1_figure": lambda run: book.table1_figure(_table1_rows()),
    "sensitivity_figure": lambda run: book.sensitivity_figure(_sensitivity_study()),
    "profile_figure": lambda run: book.profile_figure([_profile("ipm"), _profile("ipopt")]),
    "ladder_figure": lambda run: book.ladder_figure(ladder(_bench_rows()),
                                                       ladder(_bench_rows()[1:3])),
    "hessian_structure_figure": lambda run: book.hessian_structure_figure(
        np.eye(12) + np.eye(12, k=1) + np.eye(12, k=-1),
        np.vstack([np.ones(12), np.r_[np.ones(11), 0.0]]), 1),
    "horizon_sweep_figure": lambda run: book.horizon_sweep_figure(
        HorizonSweep([{"variant": v, "horizon": T, "median_ms": m * T}
                      for v, m in (("ipm", 1.0), ("ipopt", 3.0)) for T in (0.5, 1.0, 2.0)],
                     (0.5, 1.0, 2.0), ("ipm", "ipopt"), 0.1, 0.0),
        {0.5: 0.05, 1.0: 0.12, 2.0: 0.3}),
    "sampling_figure": lambda run: book.sampling_figure(_sampling_cases(run)),
    "velocity_step_figure": lambda run: book.velocity_step_figure(
        _dynamic_run()[1], 0.1, coordinate=2, limit=20.0),
    "kinematic_vs_dynamic_figure": lambda run: book.kinematic_vs_dynamic_figure(
        run, _dynamic_run()[0]),
    "dynamic_gap_figure": lambda run: book.dynamic_gap_figure(_gap_studies(run)),
    "link_sketch": lambda run: book.link_sketch().figure,
    "chain_sketch": lambda run: book.chain_sketch().figure,
    "draw_guidance_decomposition": _draw_into(lambda ax, run: book.draw_guidance_decomposition(
        ax, Sinusoid(), [(-1.0, -1.0), (1.0, 1.5)], 2.7, -1), height=4.5),
    "draw_receding_horizon": lambda run: _two_axes(lambda a, b: book.draw_receding_horizon(
        a, b, 0.1, *_random_plans(), every=3, y_target=1.0, u_limit=2.0)),
    "draw_sparsity": _draw_into(lambda ax, run: book.draw_sparsity(
        ax, np.eye(8) + np.eye(8, k=1), title="Jacobian")),
    "draw_limit_multipliers": lambda run: _two_axes(lambda a, b: book.draw_limit_multipliers(
        a, b, np.array([0.0, 0.1, 0.2, 0.3]), np.array([1.0, 0.3, -1.0, 1.0 - 1e-9]), 1.0,
        np.array([0.5, 0.0, 0.0, 0.2]), np.array([0.0, 0.0, 0.4, 0.0]), steps=True)),
    "draw_shape_tradeoff": _draw_into(lambda ax, run: book.draw_shape_tradeoff(
        ax, Sinusoid(), *_snake_plan(), L, k=2.7, h=-1), height=4.0),
    "drift_figure": lambda run: book.drift_figure(run),
    "current_estimate_figure": lambda run: book.current_estimate_figure(
        [run, run], ["known", "another"], after=2.0),
    "step_response_figure": lambda run: book.step_response_figure(
        run.t[:-1], {"σ_a = 0.2": run.current_estimates, "σ_a = 1": run.current_estimates},
        run.true_currents, stds={"σ_a = 0.2": 0.01 + 0 * run.current_estimates}),
    "nees_figure": lambda run: book.nees_figure(
        run.t[:-1], {"constant": 2 + np.sin(run.t[:-1]), "random walk": 4 + 0 * run.t[:-1]},
        (2.4, 5.9)),
    "monte_carlo_figure": lambda run: book.monte_carlo_figure(
        {"known": np.full(20, 0.067), "stochastic": np.full(20, 0.068),
         "unknown": np.full(20, 0.098), "kalman": np.linspace(0.068, 0.07, 20)}),
    "draw_discs": _draw_into(lambda ax, run: (book.draw_discs(
        book.robot_axes(ax), [Disc((0.0, 0.0), 0.3)], margin=0.05), ax.legend())),
    "corridor_snapshots": lambda run: book.corridor_snapshots(
        _obstacle_runs()[0], _obstacle_runs()[1], times=(0.5, 1.5), margin=0.05,
        window=(-2.5, 0.5, -1.5, 0.5)),
    "clearance_over_time": lambda run: book.clearance_over_time(
        _obstacle_runs()[0], margin=0.05).figure,
    "multiplier_map": lambda run: book.multiplier_map(
        np.arange(6) * 0.1, np.random.default_rng(0).uniform(0, 1, (6, 2, 6))).figure,
    "obstacle_static_explorer_views": lambda run: _static_view_figure(),
}


@functools.cache
def _obstacle_runs():
    """A short run measured in a field of two discs, and its head-only twin."""
    field = (Disc((-0.2, -0.5), 0.1), Disc((0.3, -0.2), 0.1))
    return {name: simulate(ShapeMPC(Sinusoid(), horizon=0.5, **kw), duration=2.0,
                           obstacles=field)
            for name, kw in (("shape MPC", {}), ("head-only", {"link_weights": "head"}))}, field


def _random_plans(n_s=7, M=4):
    rng = np.random.default_rng(0)
    return rng.normal(size=(n_s, M + 1)), rng.normal(size=(n_s, M))


def _two_axes(draw):
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.0, 5.0), layout="constrained")
    draw(a, b)
    return fig


def _snake_plan(M=5, n=6):
    """A plan of the model (3): the robot's inputs held one interval each."""
    rng = np.random.default_rng(1)
    q = np.zeros((M + 1, n + 2))
    q[0] = np.r_[-1.0, -1.0, rng.uniform(-0.3, 0.3, n)]
    u = rng.uniform(-0.5, 0.5, (M, n + 2))
    current = np.array([-0.2, 0.1])
    for j in range(M):
        q[j + 1] = q[j] + 0.1 * (u[j] + np.r_[current, np.zeros(n)])
    return q, u, current

def _explorer(draw, **values):
    """The figure a live explorer draws (it calls plt.show(): Agg keeps it)."""
    def figure(run):
        draw(**values)
        return plt.gcf()
    return figure


#: the live explorers' own figures, shown in the book in the widgets' state
EXPLORERS = {
    "kinematics_explorer": _explorer(book_kinematics.draw_wave_robot, n_links=6, half_length=0.2,
                                     amplitude_deg=20.0, phase_deg=90.0, phase_step_deg=60.0,
                                     heading_deg=0.0),
    "guidance_explorer": _explorer(book_guidance.guidance_figure,
                                   choice="sinusoid y = sin x (the paper's)", expression="",
                                   k=2.7, h=-1, x0=-1.0, y0=-1.0, duration=2.0),
    "estimation_explorer": _explorer(book_estimation.estimation_figure, noise_cm=1.0,
                                     process_std=0.2, profile="step at t = 6 s",
                                     estimate="kalman", seed=0),
}
FIGURES.update(EXPLORERS)   # closed_loop_explorer draws closed_loop_summary (measured above)
#: figures measured that are not functions of snaketutor.book themselves
EXTRA = {"obstacle_static_explorer_views"}


def _static_view_figure():
    """The obstacle static explorer's snapshot panel at its own size, shown at 100 % (its PNG
    of 6.4 in at 100 dpi fits the explorer's 680 px): the fonts as the figure at dpi 100."""
    runs, field = _obstacle_runs()
    fig = book.corridor_snapshots(runs, field, times=(0.5, 1.5), margin=0.05,
                                     figsize=(6.4, 4.6), window=(-2.5, 0.5, -1.5, 0.5))
    fig.set_dpi(100)
    return fig

#: the functions of snaketutor.book that draw no matplotlib figure of their own: the SVG
#: player draws in the browser (its text styled by the page), closed_loop_animation_html is
#: closed_loop_animation's frames (measured above), and two compute (a configuration, indices)
NOT_MATPLOTLIB = {"closed_loop_player_html", "closed_loop_animation_html", "wave_configuration",
                  "snapshot_indices", "label_rows", "guidance_window",
                  # the static explorers: SVG drawn and styled for the page (13 px text), and
                  # their parts; tests/test_static_explorers.py measures them
                  "Control", "StaticView", "static_explorer", "robot_svg", "guidance_plane_svg",
                  "guidance_error_svg", "closed_loop_plane_svg", "closed_loop_errors_svg",
                  "kinematics_static_explorer", "guidance_static_explorer",
                  "closed_loop_static_explorer", "current_estimate_svg",
                  "estimation_static_explorer",
                  # PNG images of corridor_snapshots and clearance_over_time (measured above
                  # at the explorer's sizes and dpi: obstacle_static_explorer_views)
                  "obstacle_static_explorer",
                  # the live explorers (ipywidgets; their figures are in EXPLORERS) and
                  # the runs they and the static explorers show
                  "render_into", "live_output", "kinematics_explorer", "guidance_explorer",
                  "closed_loop_explorer", "closed_loop_static_runs", "estimation_explorer",
                  "estimation_static_runs", "dynamic_explorer", "dynamic_static_runs",
                  "crest_field", "obstacle_explorer", "obstacle_static_runs",
                  # a notebook's progress bar (HTML) and the records the chapters read
                  "DisplayProgress", "load_record", "load_benchmark"}


def test_every_figure_function_is_measured():
    functions = {name for name in book.__all__ if callable(getattr(book, name))}
    assert functions - NOT_MATPLOTLIB == set(FIGURES) - set(EXPLORERS) - EXTRA, (
        "figure functions without a font test here: "
        f"{sorted(functions - NOT_MATPLOTLIB - set(FIGURES))}; "
        "tested but no longer in snaketutor.book: "
        f"{sorted(set(FIGURES) - set(EXPLORERS) - EXTRA - functions)}")


def displayed_scale(fig) -> tuple[float, float]:
    """(scale, saved width in px): how much of its nominal size a font is read at."""
    renderer = fig.canvas.get_renderer()
    width_in = fig.get_tightbbox(renderer).width + 2 * PAD_IN
    width_px = width_in * fig.dpi
    return min(1.0, COLUMN_PX / width_px) * fig.dpi / 100.0, width_px


def _texts(fig):
    for text in fig.findobj(Text):
        if text.get_visible() and text.get_text().strip() and text.figure is fig:
            axes = text.axes
            if axes is not None and not axes.get_visible():
                continue
            yield text


def _titles(fig, renderer):
    out = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for title in (ax.title, ax._left_title, ax._right_title):
            if title.get_visible() and title.get_text().strip():
                out.append(title)
    if fig._suptitle is not None and fig._suptitle.get_text().strip():
        out.append(fig._suptitle)
    return [(t, t.get_window_extent(renderer)) for t in out]


def small_fonts(fig) -> list[str]:
    """The texts of ``fig`` read below MIN_PT at the displayed size, described in words."""
    fig.canvas.draw()
    scale, width_px = displayed_scale(fig)
    seen, out = set(), []
    for text in _texts(fig):
        size = text.get_fontsize()
        if size * scale < MIN_PT - 1e-9:
            words = " ".join(text.get_text().split())[:40]
            key = (words, size)
            if key not in seen:
                seen.add(key)
                out.append(f"{words!r} at {size:g} pt is read at {size * scale:.1f} pt")
    if out:
        out.insert(0, f"saved {width_px:.0f} px wide at {fig.dpi:g} dpi, shown at "
                      f"{100 * scale:.0f} % of its nominal size:")
    return out


def overlapping_titles(fig) -> list[str]:
    fig.canvas.draw()
    titles = _titles(fig, fig.canvas.get_renderer())
    out = []
    for i, (a, box_a) in enumerate(titles):
        for b, box_b in titles[i + 1:]:
            if box_a.overlaps(box_b):
                out.append(f"{a.get_text()!r} overlaps {b.get_text()!r}")
    return out


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_fonts_are_readable_at_the_displayed_size(name, run):
    fig = FIGURES[name](run)
    problems = small_fonts(fig) + overlapping_titles(fig)
    assert not problems, f"{name}: " + "\n  ".join(problems)
