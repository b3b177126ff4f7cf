"""The shape MPC with obstacle constraints (beyond the paper, its Fig. 1 in closed loop)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.obstacles import Disc, clearance, link_clearances
from snaketutor.paths import Sinusoid
from snaketutor.simulation import simulate
from snaketutor.studies.obstacles import PAPER_FIELD, comparison_rows, run_variants

CURRENT = (-0.2, 0.1)


@pytest.fixture(scope="module")
def variants():
    """The chapter's three closed loops at the paper's setting (15 s)."""
    return run_variants()


def test_constrained_shape_mpc_never_overlaps_and_travels(variants):
    r = variants["shape MPC + obstacles"]
    exact = clearance(r.q, PAPER_FIELD, 0.2)
    assert r.metrics["min_clearance"] == exact.min()
    assert exact.min() >= 0.05 - 1e-6            # the margin, at every sample
    assert r.metrics["collision_samples"] == 0 and r.failures == []
    # it still travels the path: as far as the unconstrained one, nearly
    rows = {row["controller"]: row for row in comparison_rows(variants)}
    assert rows["shape MPC + obstacles"]["advance"] > 0.95 * rows["shape MPC"]["advance"]
    assert rows["shape MPC + obstacles"]["avg_link_error"] < 0.08


def test_without_the_constraints_the_field_is_hit(variants):
    for name in ("head-only", "shape MPC"):
        r = variants[name]
        exact = clearance(r.q, PAPER_FIELD, 0.2)
        assert r.metrics["min_clearance"] == exact.min() < 0
        assert r.metrics["collision_samples"] == int(np.sum(exact < 0)) > 5
    # head-only following cuts the bends by more than the shape MPC does (Fig. 1)
    assert (variants["head-only"].metrics["min_clearance"]
            < variants["shape MPC"].metrics["min_clearance"])
    assert variants["head-only"].info["link_weights"] == "head"


def test_head_only_weights():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, link_weights="head")
    assert mpc.settings.Q == mpc.settings.F == (0.0,) * 5 + (15.0,)
    assert ShapeMPC.settings_for().Q == (1.0,) * 5 + (15.0,)


@pytest.fixture(scope="module")
def near_disc_state():
    """A state of the constrained closed loop where a link pushes against a disc."""
    mpc = ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD)
    r = simulate(mpc, duration=6.6, current=CURRENT)
    d = clearance(r.q, PAPER_FIELD, 0.2)
    k = int(np.argmin(d))
    assert d[k] < 0.0501                          # the constraint is active there
    return r.q[k - 1], r.q[k]


@pytest.mark.parametrize("solver", ["ipopt", "fatrop", "sqp"])
def test_backends_agree_with_the_default_on_the_obstacle_problem(near_disc_state, solver):
    q_before, q = near_disc_state
    plans = {}
    for name in ("ipm", solver):
        mpc = ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD, solver=name)
        mpc.solve(q_before, CURRENT)               # cold (ipopt for ipm and sqp)
        plans[name] = mpc.solve(q, CURRENT)        # warm: the back-end's own method
        assert plans[name].success
    a, b = plans["ipm"], plans[solver]
    assert plans["ipm"].status.solver == "ipm"
    assert np.abs(a.q - b.q).max() < 1e-5
    assert a.cost == pytest.approx(b.cost, rel=1e-6)
    # the plan keeps the margin at every predicted step, and some step touches it
    d = link_clearances(a.q[1:], PAPER_FIELD, 0.2)
    assert d.min() >= 0.05 - 1e-6 and d.min() < 0.05 + 1e-4
    report = ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD, solver="ipopt").constraint_report(a)
    assert report.max_violation < 1e-6 and report.active_obstacles


def test_failure_explained_by_obstacle_link_and_step():
    # a current of 3 m/s (the robot makes at most 1 m/s against it) carries the straight
    # robot head first into a large disc: no plan avoids it (the head, at x = 1.2 m, is
    # past the margin 1.45 m after 0.2 s whatever it does)
    disc = Disc((3.5, 0.0), 2.0)
    mpc = ShapeMPC(Sinusoid(), obstacles=[disc], horizon=1.0, solver="ipopt")
    with pytest.raises(MPCSolveError) as info:
        mpc.solve(np.zeros(8), current=(3.0, 0.0))
    text = str(info.value)
    assert "ipopt found the constraints locally infeasible" in text
    assert ("link 6 would come" in text and "inside the margin of obstacle 0 (disc at "
            "(3.50, 0.00) m of radius 2.00 m) at step 2 (t = 0.20 s)" in text)
    assert info.value.report.obstacles.shape == (10, 1, 6)


def test_failure_names_a_measured_link_inside_the_margin():
    q0 = np.zeros(8)
    mpc = ShapeMPC(Sinusoid(), obstacles=[Disc((1.28, 0.0), 0.05)], horizon=1.0,
                   solver="ipopt", max_iter=1)
    with pytest.raises(MPCSolveError, match=r"The measured link 6 is 0.03 m from it, inside "
                                            r"the margin 0.05 m: obstacle 0"):
        mpc.solve(q0, current=(0.0, 0.0))


def test_loop_continues_and_counts_failures():
    mpc = ShapeMPC(Sinusoid(), obstacles=[Disc((3.5, 0.0), 2.0)], horizon=1.0,
                   solver="ipopt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = simulate(mpc, q0=np.zeros(8), duration=0.3, current=(3.0, 0.0))
    assert r.metrics["failures"] == len(r.failures) == 3
    assert "obstacle 0" in r.failures[0][1]
    assert r.metrics["min_clearance"] == clearance(r.q, mpc.obstacles, 0.2).min()


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(obstacles=Disc((0, 0), 1.0)), TypeError, "obstacles must be a list of obstacles"),
    (dict(obstacles=[(0, 0, 1)]), TypeError, r"obstacles\[0\] must be an obstacle"),
    (dict(obstacles=[{"center": (0, 0), "radius": 0}]), ValueError, "radius must be > 0"),
    (dict(obstacle_margin=-0.1), ValueError, "obstacle_margin must be >= 0"),
    (dict(link_weights="tail"), ValueError, "link_weights must be one of"),
    (dict(link_weights="head", Q=(1,) * 6), ValueError, "do not give Q"),
    (dict(obstacles=PAPER_FIELD, solver="rti"), ValueError, "'rti' does not handle obstacle"),
])
def test_bad_mpc_input(kwargs, error, match):
    with pytest.raises(error, match=match):
        ShapeMPC(Sinusoid(), horizon=0.5, **kwargs)


def test_start_inside_an_obstacle_is_refused():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    with pytest.raises(ValueError, match=r"q0 overlaps obstacle 0 .*link 1 is"):
        simulate(mpc, duration=0.1, obstacles=[Disc((-2.0, -1.0), 0.1)])
    with pytest.raises(TypeError, match="obstacles must be a list"):
        simulate(mpc, duration=0.1, obstacles="discs.json")
