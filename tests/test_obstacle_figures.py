"""The obstacle study's figures, explorers and the structured solver's obstacle rows."""

from __future__ import annotations

import math

import casadi as ca
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from snaketutor.book.obstacles import (  # noqa: E402
    clearance_over_time,
    corridor_snapshots,
    crest_field,
    multiplier_map,
    obstacle_explorer,
    obstacle_static_explorer,
)
from snaketutor.book.toolkit.player import closed_loop_player_html
from snaketutor.mpc import ShapeMPC  # noqa: E402
from snaketutor.obstacles import Disc, clearance, link_clearances  # noqa: E402
from snaketutor.paths import Sinusoid  # noqa: E402
from snaketutor.simulation import simulate  # noqa: E402
from snaketutor.solvers.banded import BandedOCP  # noqa: E402
from snaketutor.studies.obstacles import (  # noqa: E402
    PAPER_FIELD,
    compare_backends,
    corridor_field,
)

FIELD = crest_field(x=math.pi / 2, gap=0.1, radius=0.25)


@pytest.fixture(scope="module")
def pair():
    """A short constrained run and the unconstrained one through the crest field."""
    constrained = simulate(ShapeMPC(Sinusoid(), obstacles=FIELD), duration=7.5,
                           obstacles=FIELD)
    free = simulate(ShapeMPC(Sinusoid()), duration=7.5, obstacles=FIELD)
    return constrained, free


def test_fields_are_where_they_are_said_to_be():
    inner, outer = crest_field(x=1.2, gap=0.1, radius=0.2)
    assert inner.center == pytest.approx((1.2, math.sin(1.2) - 0.3))
    assert outer.center == pytest.approx((1.2, math.sin(1.2) + 0.3))
    discs = corridor_field(gap=0.15, path=Sinusoid(2.0, 0.5))
    assert len(discs) == 4
    assert discs[0].center == pytest.approx((math.pi, 2.0 - 0.4))     # inside the crest
    assert discs[3].center == pytest.approx((3 * math.pi, -2.0 - 0.35))
    assert PAPER_FIELD == corridor_field()
    with pytest.raises(ValueError, match="bends must be 1 or 2"):
        corridor_field(bends=3)


def test_snapshots_mark_the_overlapping_links(pair):
    constrained, free = pair
    fig = corridor_snapshots({"c": constrained, "b": free}, FIELD, times=(6.6, 7.0))
    ax_c, ax_b = fig.axes

    def black(ax):                               # the thick black overlapping links
        return [ln for ln in ax.lines if ln.get_color() == "k" and ln.get_linewidth() == 4.5]

    overlapping = int(sum((link_clearances(free.q[k], FIELD, 0.2).min(axis=0) < 0).sum()
                          for k in (66, 70)))
    assert overlapping > 0
    assert len(black(ax_b)) == overlapping and len(black(ax_c)) == 0
    assert "0 samples overlapping" in ax_c.get_title()
    plt.close(fig)


def test_clearance_curves_follow_the_motion_between_the_samples(pair):
    ax = clearance_over_time({"c": pair[0], "b": pair[1]}, margin=0.05)
    for line, r in zip(ax.lines[:2], pair, strict=True):
        t, y = line.get_xdata(), line.get_ydata()
        assert len(t) == 10 * (len(r.t) - 1) + 1
        # at the samples the exact clearance, in between that of the straight motion
        assert np.allclose(y[::10], clearance(r.q, FIELD, 0.2))
        k = 33
        mid = 0.5 * (r.q[k] + r.q[k + 1])
        assert t[10 * k + 5] == pytest.approx(0.5 * (r.t[k] + r.t[k + 1]))
        assert y[10 * k + 5] == pytest.approx(clearance(mid, FIELD, 0.2))
        assert y.min() >= r.metrics["min_clearance"] - 1e-12
    plt.close(ax.figure)
    ax = clearance_over_time({"c": pair[0]}, mark_samples=True, per_interval=4)
    line, dots = ax.lines[:2]
    assert len(line.get_xdata()) == 4 * (len(pair[0].t) - 1) + 1
    assert np.array_equal(dots.get_xdata(), pair[0].t)
    assert np.allclose(dots.get_ydata(), clearance(pair[0].q, FIELD, 0.2))
    plt.close(ax.figure)
    with pytest.raises(ValueError, match="per_interval must be an integer >= 1"):
        clearance_over_time({"c": pair[0]}, per_interval=0)


def test_multiplier_map_shows_the_largest_over_discs():
    z = np.zeros((5, 2, 6))
    z[2, 1, 0] = 0.7
    z[2, 0, 0] = 0.2
    ax = multiplier_map(np.arange(5) * 0.1, z)
    image = ax.images[0].get_array()
    assert image.shape == (6, 5) and image[0, 2] == 0.7 and image.sum() == pytest.approx(0.7)
    plt.close(ax.figure)


def test_static_explorer_and_live_explorer(pair):
    constrained, free = pair
    case = {"x": 1.57, "gap": 0.1, "radius": 0.25, "margin": 0.05}
    html = obstacle_static_explorer([(case, constrained, free)])
    assert html.count("data:image/png;base64,") >= 2 and "disc radius" in html
    box = obstacle_explorer(initial=(constrained, free))
    assert box.results == (constrained, free)
    assert set(box.controls) == {"x", "gap", "radius", "margin"}
    with pytest.raises(ValueError, match="duration must be between 5 and 15 s"):
        obstacle_explorer(duration=30.0)
    with pytest.raises(TypeError, match="pair of SimulationResults"):
        obstacle_explorer(initial=(constrained,))
    with pytest.raises(ValueError, match="at least one"):
        obstacle_static_explorer([])


def test_player_draws_the_discs(pair):
    html = closed_loop_player_html(pair[0], max_frames=5, obstacles=FIELD)
    plain = closed_loop_player_html(pair[0], max_frames=5)
    assert html.count('fill="#bbb"') == 2 and 'fill="#bbb"' not in plain
    assert f'r="{FIELD[0].radius:.3f}"' in html


def test_banded_obstacle_rows_match_casadi_and_fill_the_band():
    mpc = ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD, horizon=0.5, solver="ipopt")
    ocp = BandedOCP(mpc.ocp)
    M, nq, mo = ocp.M, ocp.nq, ocp.m_nonlinear
    assert mo == len(PAPER_FIELD) * 2 * 6              # per disc: sample and motion rows
    rng = np.random.default_rng(0)
    x = np.tile(np.r_[1.2, 0.6, rng.uniform(-0.3, 0.3, 6)], M) + 0.05 * rng.standard_normal(
        M * nq)
    q0 = x[:nq] - 0.05
    z = rng.uniform(0.0, 1.0, M * mo)
    c, J, Hlow = ocp.nonlinear_terms(x, z, q0, [0.01])
    f = mpc.functions["obstacle_constraints"]
    qa, qb = ca.SX.sym("qa", nq), ca.SX.sym("qb", nq)
    ab = ca.vertcat(qa, qb)
    jac = ca.Function("J", [qa, qb], [ca.jacobian(f(qa, qb, 0.01), ab)])
    zs = ca.SX.sym("z", mo)
    hess = ca.Function("H", [qa, qb, zs], [ca.hessian(ca.dot(zs, f(qa, qb, 0.01)), ab)[0]])
    Q = np.vstack([q0, x.reshape(M, nq)])
    dense = np.zeros((M * nq, M * nq))
    Jfull = np.zeros((M * mo, M * nq))
    sigma = rng.uniform(0.5, 2.0, M * mo)
    for j in range(M):
        rows = slice(j * mo, (j + 1) * mo)
        assert np.allclose(c[rows], np.asarray(f(Q[j], Q[j + 1], 0.01)).ravel(), atol=1e-13)
        assert np.allclose(J[j], np.asarray(jac(Q[j], Q[j + 1])), atol=1e-12)
        H = np.asarray(hess(Q[j], Q[j + 1], z[rows]))
        assert np.allclose(Hlow[j], H[np.tril_indices(2 * nq)], atol=1e-12)
        # the interval's block in x = (q_1..q_M): q_0 is data, its columns drop out
        block = J[j].T @ np.diag(sigma[rows]) @ J[j] - H
        lo = (j - 1) * nq
        keep = slice(nq if j == 0 else 0, 2 * nq)
        cols = slice(max(lo, 0), (j + 1) * nq)
        dense[cols, cols] += block[keep, keep]
        Jfull[rows, cols] = J[j][:, keep]
    assert np.abs(dense[:nq, 2 * nq:]).max() == 0.0     # two stages apart: nothing
    v = rng.standard_normal(M * nq)
    band = ocp.nonlinear_band(J, sigma, Hlow)
    assert np.allclose(ocp.band_matvec(band, v), dense @ v, atol=1e-10)
    assert np.allclose(ocp.nonlinear_matvec(J, v), Jfull @ v, atol=1e-13)
    w = rng.standard_normal(M * mo)
    assert np.allclose(ocp.nonlinear_rmatvec(J, w), Jfull.T @ w, atol=1e-13)


def test_compare_backends_on_the_same_states():
    out = compare_backends(steps=3, field=(Disc((5.0, 5.0), 0.1),))
    assert out["steps"] == 3 and out["reference"] == "ipopt"
    assert out["max_plan_difference"] < 1e-5 and out["collision_samples"] == 0
    assert out["speed_ratio"] > 0
