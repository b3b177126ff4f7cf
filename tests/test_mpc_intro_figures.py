"""Tests of snaketutor.book.mpc_intro: the receding-horizon figure, the sparsity pattern, the
limits with their multipliers, and the snake's trade-off. The figures are checked for what they
draw (the data of their lines, bars and images), not only that they run.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from snaketutor.book.mpc_intro import (
    draw_limit_multipliers,
    draw_receding_horizon,
    draw_shape_tradeoff,
    draw_sparsity,
)
from snaketutor.guidance import guidance_vector  # noqa: E402
from snaketutor.kinematics import head_position, head_velocity  # noqa: E402
from snaketutor.model import current_vector  # noqa: E402
from snaketutor.paths import Sinusoid  # noqa: E402
from snaketutor.shape_metrics import link_errors  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _plans(n_s=7, M=4, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_s, M + 1)), rng.normal(size=(n_s, M))


def _line_with_label(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


def test_receding_horizon_draws_the_closed_loop_from_the_first_pieces():
    plans_y, plans_u = _plans()
    fig, (ax_y, ax_u) = plt.subplots(2, 1)
    drawn = draw_receding_horizon(ax_y, ax_u, 0.1, plans_y, plans_u, every=3, y_target=1.0,
                                  u_limit=2.0)
    assert drawn == [0, 3, 6]
    measured = _line_with_label(ax_y, "closed loop (measured)")
    np.testing.assert_allclose(measured.get_xdata(), 0.1 * np.arange(7))
    np.testing.assert_allclose(measured.get_ydata(), plans_y[:, 0])
    applied = _line_with_label(ax_u, "closed loop (applied)")
    np.testing.assert_allclose(applied.get_ydata()[:-1], plans_u[:, 0])
    # every drawn plan starts at its own sample and covers M intervals
    starts = sorted({round(float(ln.get_xdata()[0]), 9) for ln in ax_y.get_lines()
                     if len(ln.get_xdata()) == 5})
    assert starts == [0.0, 0.3, 0.6]
    # one legend, on the output's axes, naming what both axes show
    assert ax_u.get_legend() is None
    texts = [t.get_text() for t in ax_y.get_legend().get_texts()]
    assert "closed loop (applied)" in texts and "input limit" in texts
    assert len(texts) == len(set(texts))
    assert all(t.get_fontsize() >= 9 for t in ax_y.get_legend().get_texts())


def test_receding_horizon_rejects_plans_of_mismatched_shapes():
    plans_y, plans_u = _plans()
    fig, (ax_y, ax_u) = plt.subplots(2, 1)
    with pytest.raises(ValueError, match="one column more"):
        draw_receding_horizon(ax_y, ax_u, 0.1, plans_y[:, :-1], plans_u)
    with pytest.raises(ValueError, match="as many rows"):
        draw_receding_horizon(ax_y, ax_u, 0.1, plans_y[:-1], plans_u)
    with pytest.raises(ValueError, match="dt must be > 0"):
        draw_receding_horizon(ax_y, ax_u, 0.0, plans_y, plans_u)


def test_sparsity_draws_exactly_the_nonzeros():
    pattern = np.array([[1.0, 0.0, 0.0], [2.0, 3.0, 0.0]])
    fig, ax = plt.subplots()
    assert draw_sparsity(ax, pattern, title="J") == 3
    (image,) = ax.get_images()
    np.testing.assert_array_equal(np.asarray(image.get_array()), pattern != 0)
    assert ax.get_title() == "J"
    with pytest.raises(ValueError, match="2-D"):
        draw_sparsity(ax, np.ones(3))


def test_limit_multipliers_mark_the_active_limits_and_draw_both_sides():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    value = np.array([1.0, 0.3, -1.0, 1.0 - 1e-9])
    upper, lower = np.array([0.5, 0.0, 0.0, 0.2]), np.array([0.0, 0.0, 0.4, 0.0])
    fig, (ax_v, ax_l) = plt.subplots(2, 1)
    active = draw_limit_multipliers(ax_v, ax_l, t, value, 1.0, upper, lower, steps=True)
    assert active.tolist() == [True, False, True, True]
    heights = [p.get_height() for p in ax_l.patches]
    np.testing.assert_allclose(heights, np.r_[upper, -lower])
    rings = _line_with_label(ax_v, "limit active")
    np.testing.assert_allclose(rings.get_xdata(), t[active] + 0.05)   # mid-interval
    with pytest.raises(ValueError, match="same length"):
        draw_limit_multipliers(ax_v, ax_l, t, value[:-1], 1.0, upper, lower)
    with pytest.raises(ValueError, match="limit must be > 0"):
        draw_limit_multipliers(ax_v, ax_l, t, value, -1.0, upper, lower)


def _snake_plan(M=5, n=6, seed=1):
    rng = np.random.default_rng(seed)
    q = np.zeros((M + 1, n + 2))
    q[0] = np.r_[-1.0, -1.0, rng.uniform(-0.3, 0.3, n)]
    u = rng.uniform(-0.5, 0.5, (M, n + 2))
    current = np.array([-0.2, 0.1])
    for j in range(M):                      # the model (3), one exact step
        q[j + 1] = q[j] + 0.1 * (u[j] + current_vector(n, current))
    return q, u, current


@pytest.mark.parametrize("step", [0, 3])
def test_shape_tradeoff_draws_the_plans_velocities_and_errors(step):
    path, l, k, h = Sinusoid(), 0.2, 2.7, -1
    q, u, current = _snake_plan()
    fig, ax = plt.subplots()
    drawn = draw_shape_tradeoff(ax, path, q, u, current, l, k=k, h=h, step=step)
    qdot = u[step] + current_vector(6, current)
    np.testing.assert_allclose(drawn["head_velocity"], head_velocity(q[step], qdot, l))
    x_n, y_n = head_position(q[step], l)
    np.testing.assert_allclose(drawn["guidance"], guidance_vector(path, x_n, y_n, k, h))
    np.testing.assert_allclose(drawn["errors"], link_errors(path, q[step], l))
    # for Phi = y - sin x the error segments end on the path
    segments = [ln for ln in ax.get_lines() if ln.get_color() == "tab:purple"]
    assert len(segments) == 6
    for seg in segments:
        (x0, x1), (_, y1) = seg.get_xdata(), seg.get_ydata()
        assert x0 == x1
        assert abs(float(path.phi(x1, y1))) < 1e-12
    # the arrows of the head velocity and the guidance start at the head
    arrows = ax.collections[-2:]
    for arrow, vec in zip(arrows, (drawn["head_velocity"], drawn["guidance"]), strict=True):
        np.testing.assert_allclose(arrow.get_offsets()[0], [x_n, y_n])
        np.testing.assert_allclose([arrow.U[0], arrow.V[0]], 0.4 * vec)


def test_shape_tradeoff_rejects_a_step_without_an_input():
    q, u, current = _snake_plan()
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="step must be < M = 5"):
        draw_shape_tradeoff(ax, Sinusoid(), q, u, current, 0.2, k=2.7, h=-1, step=5)
    with pytest.raises(ValueError, match="one row more"):
        draw_shape_tradeoff(ax, Sinusoid(), q[:-1], u, current, 0.2, k=2.7, h=-1)
