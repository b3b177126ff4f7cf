"""Tests of the closed-loop figures (the paper's Figs. 4-6), the animations and the explorer.

They read a recorded (short) run and check what is drawn: the data of the curves, the limit
lines, the snapshot times, the frame caps; nothing is re-solved by the plots.
"""

from __future__ import annotations

import json
import math
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from snaketutor.book.closed_loop import (
    closed_loop_grid,
    closed_loop_summary,
    figure4_angles_velocities,
    figure5_link_errors,
    figure6_snapshots,
    snapshot_indices,
)
from snaketutor.book.table1 import sensitivity_figure, table1_figure
from snaketutor.book.toolkit.player import closed_loop_animation, closed_loop_player_html
from snaketutor.kinematics import link_ends  # noqa: E402
from snaketutor.model import kinematic_model  # noqa: E402
from snaketutor.mpc import ShapeMPC  # noqa: E402
from snaketutor.paths import Circle, Path, Sinusoid  # noqa: E402
from snaketutor.results import SimulationResult  # noqa: E402
from snaketutor.simulation import simulate  # noqa: E402


@pytest.fixture(scope="module")
def run():
    return simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=4.0)


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_figure4_draws_the_angles_velocities_and_limits(run):
    fig = figure4_angles_velocities(run)
    ax_phi, ax_lin, ax_ang = fig.axes
    phi_lines = [ln for ln in ax_phi.lines if ln.get_label().startswith("$\\phi")]
    assert len(phi_lines) == 5
    np.testing.assert_allclose(phi_lines[0].get_ydata(), np.rad2deg(run.joint_angles[:, 0]))
    levels = sorted({round(float(ln.get_ydata()[0]), 9) for ln in ax_phi.lines
                     if ln.get_linestyle() == "--"})
    assert levels == [-25.0, 25.0]
    # right: qdot = u + V_c,gen (3), as the paper plots; its linear part is not u
    qdot = kinematic_model(run.q[:-1], run.u, run.info["current"])
    px = ax_lin.lines[0]
    np.testing.assert_allclose(px.get_ydata()[:-1], qdot[:, 0])
    assert not np.allclose(px.get_ydata()[:-1], run.u[:, 0])
    ang_levels = sorted({round(float(ln.get_ydata()[0]), 9) for ln in ax_ang.lines
                         if ln.get_linestyle() == "--"})
    assert ang_levels == [-40.0, 40.0]
    np.testing.assert_allclose(ax_ang.lines[0].get_ydata()[:-1], np.rad2deg(run.u[:, 2]))
    assert "[deg]" in ax_phi.get_ylabel() and "[m/s]" in ax_lin.get_ylabel()
    assert "[deg/s]" in ax_ang.get_ylabel()


def test_figure5_draws_each_links_error(run):
    fig = figure5_link_errors(run, zoom_after=1.0)
    assert len(fig.axes) == 2
    lines = [ln for ln in fig.axes[0].lines if ln.get_label().startswith("link")]
    assert len(lines) == 6 and lines[0].get_label() == "link 1 (tail)"
    for i, ln in enumerate(lines):
        np.testing.assert_array_equal(ln.get_ydata(), run.link_errors[:, i])
    assert fig.axes[1].get_xlim() == pytest.approx((1.0, 4.0))
    assert "[m]" in fig.axes[0].get_ylabel()                 # Phi = y - sin x is in metres
    assert len(figure5_link_errors(run, zoom_after=10.0).axes) == 1   # nothing to zoom into


def test_figure6_draws_the_robot_at_the_snapshot_times(run):
    assert snapshot_indices(run, (1, 2, 3, 13)) == [10, 20, 30]
    ax = figure6_snapshots(run, (1.0, 3.0))
    texts = [t.get_text() for t in ax.texts]
    assert texts == ["t = 1 s", "t = 3 s"]
    # each snapshot: N link segments drawn from the link ends (4)
    (xt, yt), (xh, yh) = link_ends(run.q[30], 0.2)
    segments = [ln for ln in ax.lines if len(ln.get_xdata()) == 2]
    assert any(np.allclose(ln.get_xdata(), [xt[0], xh[0]]) and np.allclose(ln.get_ydata(),
               [yt[0], yh[0]]) for ln in segments)
    assert len(segments) == 2 * 6
    with pytest.raises(ValueError, match="none of"):
        figure6_snapshots(run, (20.0,))


def test_plots_refuse_what_is_not_a_result():
    for plot in (figure4_angles_velocities, figure5_link_errors, figure6_snapshots,
                 closed_loop_summary, closed_loop_player_html):
        with pytest.raises(TypeError, match="SimulationResult"):
            plot({"q": []})


def test_animation_is_capped_in_frames(run):
    anim = closed_loop_animation(run, max_frames=5, dpi=30)
    assert list(anim.frame_indices) == [0, 10, 20, 30, 40]     # spread evenly, ends included
    markup = anim.to_jshtml()                      # render it (5 frames, embedded as PNG)
    assert markup.count("data:image/png;base64") == 5
    plt.close(anim._fig)
    with pytest.raises(ValueError, match="max_frames"):
        closed_loop_animation(run, max_frames=0)


def test_player_embeds_the_link_ends_and_is_small(run):
    markup = closed_loop_player_html(run, max_frames=21, uid="p1")
    data = json.loads(re.search(r'<script type="application/json">(.*?)</script>', markup).group(1))
    assert len(data["ends"]) == 21 and data["index"] == list(range(0, 41, 2))
    (xt, yt), (xh, yh) = link_ends(run.q[20], 0.2)
    ends = np.array(data["ends"][10]).reshape(-1, 2)
    np.testing.assert_allclose(ends[:-1], np.c_[xt, -yt], atol=5e-4)   # SVG y points down
    np.testing.assert_allclose(ends[-1], [xh[-1], -yh[-1]], atol=5e-4)
    assert 'id="p1"' in markup
    full = closed_loop_player_html(run)
    assert len(json.loads(re.search(r'application/json">(.*?)</script>', full).group(1))["t"]) == 41
    assert len(full) < 60_000                      # bytes: a few tens of kB for a whole run


def test_summary_grid_and_table_figures(run):
    fig = closed_loop_summary(run, title="x")
    assert len(fig.axes) == 2
    fig = closed_loop_grid([run, run], ["a", "b"], ncols=3)
    assert [ax.get_title().split(":")[0] for ax in fig.axes[:2]] == ["a", "b"]
    assert not fig.axes[2].axison
    with pytest.raises(ValueError, match="one entry per result"):
        closed_loop_grid([run], ["a", "b"])


def test_table1_and_sensitivity_figures():
    from snaketutor.studies.sensitivity import SensitivityRow, SensitivityStudy
    from snaketutor.studies.table1 import PAPER_TABLE1, Table1Row

    rows = [Table1Row(c, {"avg_link_error": 0.1 / (1 + c.horizon), "avg_solve_time": 0.001,
                          "active_constraints": 3}) for c in PAPER_TABLE1]
    fig = table1_figure(rows)
    ours = fig.axes[0].lines[0]
    assert list(ours.get_xdata()) == [0.2, 0.5, 1.0, 1.5, 2.0, 2.5]     # known-current rows
    assert fig.axes[0].lines[1].get_ydata()[0] == 0.00703
    m = {"avg_link_error": 0.05, "active_constraints": 1, "avg_solve_time": 0.01}
    e = {"mean_abs_steady": 0.04, "mean_sq_steady": 0.002}
    study = SensitivityStudy(None, None, [SensitivityRow("g", "v", False, m, e)] * 2, {}, 0.0)
    fig = sensitivity_figure(study)
    assert len(fig.axes[0].patches) == 4
    with pytest.raises(TypeError, match="Table1Row"):
        table1_figure([{"case": 1}])
    with pytest.raises(TypeError, match="SensitivityStudy"):
        sensitivity_figure(rows)


def test_explorer_runs_and_reports_bad_input(run):
    from snaketutor.book.closed_loop import CLOSED_LOOP_PATHS, closed_loop_explorer

    box = closed_loop_explorer(run)
    assert box.result is run
    c = box.controls
    assert all(w.continuous_update is False for w in c.values() if hasattr(w, "continuous_update"))
    c["horizon"].value, c["duration"].value = 0.3, 2.0
    c["path"].value = [k for k, v in CLOSED_LOOP_PATHS.items() if v == "circle"][0]
    result = box.run()
    assert isinstance(result, SimulationResult) and box.result is result
    assert result.info["settings"]["horizon"] == pytest.approx(0.3)
    assert (Path.from_expression(result.info["path"]).expr - Circle(2.0).expr).simplify() == 0
    c["path"].value = [k for k, v in CLOSED_LOOP_PATHS.items() if v is None][0]
    c["expression"].value = "abs(x) - y"
    assert box.run() is None
    status = box.status.value
    assert "Cannot run" in status and "kink" in status
    with pytest.raises(TypeError, match="initial"):
        closed_loop_explorer("run")
    with pytest.raises(ValueError, match="duration"):
        closed_loop_explorer(duration=100.0)
    assert math.isfinite(result.metrics["avg_link_error"])
