"""Tests of the figure and widget helpers of the foundation chapters.

snaketutor.book.draw.robot: wave_configuration, draw_link_velocities, draw_offsets;
snaketutor.book.kinematics: robot_gallery, kinematics_grid, kinematics_explorer;
snaketutor.book.intro: draw_corridor, draw_rigid_body, scheme_diagram. The figures are checked
for what they draw (values), not only that they run.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import ipywidgets as widgets  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from snaketutor.book.draw.robot import draw_link_velocities, draw_offsets, wave_configuration
from snaketutor.book.intro import draw_corridor, draw_rigid_body, scheme_diagram
from snaketutor.book.kinematics import (
    draw_wave_robot,
    kinematics_explorer,
    kinematics_grid,
    robot_gallery,
)
from snaketutor.book.toolkit.live import JOINT_LIMIT_DEG, render_into
from snaketutor.kinematics import link_positions, link_velocities, relative_angles  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


finite = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=50, deadline=None)
@given(st.integers(2, 40), finite, finite, finite, finite, finite, finite)
def test_wave_configuration_has_the_wave_as_joint_angles(n, amp, phase, step, heading, px, py):
    q = wave_configuration(n, amp, phase, step, heading, p=(px, py))
    assert q.shape == (n + 2,)
    assert tuple(q[:2]) == (px, py)
    phi = amp * np.sin(phase + step * np.arange(n - 1))
    np.testing.assert_allclose(relative_angles(q[2:]), phi, rtol=0, atol=1e-12 * n)
    assert q[2:].mean() == pytest.approx(heading, abs=1e-12 * n)


def test_wave_configuration_rejects_bad_input_by_name():
    with pytest.raises(ValueError, match=r"^n_links must be an integer >= 2"):
        wave_configuration(1, 0.1)
    with pytest.raises(ValueError, match=r"^amplitude must be finite"):
        wave_configuration(4, np.nan)
    with pytest.raises(TypeError, match=r"^heading must be a real number"):
        wave_configuration(4, 0.1, heading="north")


def test_robot_gallery_draws_one_panel_per_configuration():
    shapes = {"a": wave_configuration(4, 0.2), "b": wave_configuration(4, 0.0),
              "c": wave_configuration(4, -0.3)}
    fig = robot_gallery(shapes, 0.2, ncols=2)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in visible] == ["a", "b", "c"]
    assert len(fig.axes) == 4 and not fig.axes[3].get_visible()
    # each panel: 4 links + centres + CoM + head (+ legend proxies in the first)
    X, _ = link_positions(shapes["b"], 0.2)
    centres = visible[1].lines[4]
    np.testing.assert_allclose(centres.get_xdata(), X)
    for ax in visible:
        assert ax.get_xlabel() in ("x [m]", "") and ax.get_ylabel() in ("y [m]", "")
    with pytest.raises(ValueError, match=r"^configurations must hold at least one"):
        robot_gallery({}, 0.2)


def test_kinematics_grid_has_rows_of_amplitudes_and_columns_of_phase_steps():
    fig = kinematics_grid(n_links=5, half_length=0.1, amplitudes_deg=(5, 20),
                          phase_steps_deg=(0, 90, 180))
    assert len(fig.axes) == 6
    assert fig.axes[4].get_title() == "amplitude 20°, phase step 90°"


def test_velocity_and_offset_arrows_are_the_kinematics():
    rng = np.random.default_rng(3)
    q, qdot, l = np.r_[0.5, -0.2, rng.uniform(-1, 1, 5)], rng.uniform(-1, 1, 7), 0.2
    fig, ax = plt.subplots()
    draw_link_velocities(ax, q, qdot, l, scale=2.0)
    draw_link_velocities(ax, q, qdot, l, head_only=True)
    draw_offsets(ax, q, l)
    quiv_all, quiv_head, quiv_off = ax.collections
    X, Y = link_positions(q, l)
    Xd, Yd = link_velocities(q, qdot, l)
    np.testing.assert_allclose(quiv_all.U, 2.0 * Xd)
    np.testing.assert_allclose(quiv_all.V, 2.0 * Yd)
    np.testing.assert_allclose(quiv_all.get_offsets(), np.c_[X, Y])
    np.testing.assert_allclose([quiv_head.U[0], quiv_head.V[0]], [Xd[-1], Yd[-1]])
    np.testing.assert_allclose(quiv_off.U, X - q[0])
    assert abs(quiv_off.U.sum()) < 1e-12 and abs(quiv_off.V.sum()) < 1e-12   # K e = 0


def test_corridor_walls_are_half_width_from_the_centre_line():
    x = np.linspace(0, 2 * np.pi, 400)
    centre = np.c_[x, np.zeros_like(x)]                 # a straight corridor along x
    fig, ax = plt.subplots()
    draw_corridor(ax, centre, 0.3)
    upper, lower = ax.patches[0].get_xy(), ax.patches[1].get_xy()
    np.testing.assert_allclose(upper[:400, 1], 0.3)
    np.testing.assert_allclose(lower[:400, 1], -0.3)
    assert ax.get_xlim() == pytest.approx((0.3, 2 * np.pi - 0.3))
    with pytest.raises(ValueError, match=r"^half_width must be > 0"):
        draw_corridor(ax, centre, 0.0)
    with pytest.raises(ValueError, match=r"^centre_xy must have shape \(M, 2\)"):
        draw_corridor(ax, x, 0.3)


def test_rigid_body_is_centred_and_of_the_given_length():
    fig, ax = plt.subplots()
    draw_rigid_body(ax, (1.0, 2.0), np.pi / 6, 2.4)
    xs, ys = ax.lines[0].get_xdata(), ax.lines[0].get_ydata()
    assert np.hypot(xs[1] - xs[0], ys[1] - ys[0]) == pytest.approx(2.4)
    assert (np.mean(xs), np.mean(ys)) == pytest.approx((1.0, 2.0))
    assert np.arctan2(ys[1] - ys[0], xs[1] - xs[0]) == pytest.approx(np.pi / 6)
    with pytest.raises(ValueError, match=r"^length must be > 0"):
        draw_rigid_body(ax, (0, 0), 0.0, -1.0)


def test_scheme_diagram_names_the_modules_and_signals_of_fig_3():
    ax = scheme_diagram()
    texts = " ".join(t.get_text() for t in ax.texts)
    for word in ("Guidance", "MPC", "Low-level", "AIAUV", "Forward kinematics (4)",
                 r"\mathbf{v}_{g,N}", r"\mathbf{e}_p", r"\mathbf{p}_N"):
        assert word in texts


def test_kinematics_explorer_sliders_and_figure():
    box = kinematics_explorer(n_links=7, half_length=0.3)
    assert isinstance(box, widgets.VBox)
    controls, out = box.children
    sliders = [w for column in controls.children for w in column.children]
    assert len(sliders) == 6
    assert all(s.continuous_update is False for s in sliders)
    assert sliders[0].value == 7 and sliders[1].value == pytest.approx(0.3)
    sliders[2].value = 40.0                         # moving a slider redraws without error
    q = draw_wave_robot(6, 0.2, 20.0, 90.0, 0.0, 30.0)
    np.testing.assert_allclose(np.rad2deg(relative_angles(q[2:])), 20.0)
    assert np.rad2deg(q[2:].mean()) == pytest.approx(30.0)
    assert JOINT_LIMIT_DEG == 25.0


def test_explorer_figures_carry_their_alt_text(monkeypatch):
    """render_into stores what the figure shows beside the image (the book's offline widget
    script sets it as the image's alt); an explicit alt wins over the draw function's own."""
    import contextlib
    from types import SimpleNamespace

    import IPython.utils.capture

    @contextlib.contextmanager
    def shown(*args, **kwargs):    # what a kernel captures of a drawn figure (no kernel here)
        yield SimpleNamespace(stdout="", outputs=[SimpleNamespace(
            data={"image/png": "iVBORw0KGgo=", "text/plain": "<Figure size 700x380>"},
            metadata={"image/png": {"width": 700}})])

    monkeypatch.setattr(IPython.utils.capture, "capture_output", shown)
    kw = dict(n_links=7, half_length=0.3, amplitude_deg=10.0, phase_deg=0.0, phase_step_deg=60.0,
              heading_deg=0.0)
    out = widgets.Output()
    render_into(out, draw_wave_robot, **kw)
    meta = out.outputs[0]["metadata"]["image/png"]
    assert meta["width"] == 700 and meta["alt"].startswith(
        "The robot of 7 links of half-length 0.30 m") and "gold star" in meta["alt"]
    render_into(out, draw_wave_robot, alt=lambda **k: f"{k['n_links']} links", **kw)
    assert out.outputs[0]["metadata"]["image/png"]["alt"] == "7 links"
    render_into(out, lambda: None)                    # no alt known: none stored
    assert "alt" not in out.outputs[0]["metadata"]["image/png"]


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(n_links=1), ValueError, r"^n_links must be an integer >= 2"),
    (dict(n_links=21), ValueError, r"^n_links must be at most 20"),
    (dict(n_links=3.0), TypeError, r"^n_links must be an integer"),
    (dict(half_length=0.0), ValueError, r"^half_length must be > 0"),
    (dict(half_length=0.9), ValueError, r"^half_length must be between 0.05 and 0.5"),
])
def test_kinematics_explorer_rejects_bad_input_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        kinematics_explorer(**kwargs)
