"""The shape MPC with obstacle constraints (beyond the paper, its Fig. 1 in closed loop)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from snaketutor.book.obstacles import crest_field
from snaketutor.kalman import KalmanCurrent
from snaketutor.loop import ClosedLoop
from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.obstacle_motion import (
    MOTION_TOLERANCE,
    interval_clearances,
    link_end_weights,
    motion_clearance,
)
from snaketutor.obstacles import Disc, clearance
from snaketutor.paths import Sinusoid
from snaketutor.plants import KinematicPlant
from snaketutor.scenario import paper_initial_state
from snaketutor.simulation import simulate
from snaketutor.solvers import BACKENDS
from snaketutor.studies.obstacles import PAPER_FIELD, comparison_rows, run_variants

CURRENT = (-0.2, 0.1)


def plant_motion_clearance(r, field, steps=801):
    """The smallest clearance of the plant's own continuous motion, evaluated densely and
    independently of the metrics: the kinematic plant (3) with the input held and a constant
    current moves as q(t_k + tau) = q_k + tau (u_k + V_c,gen), tau in [0, delta]. Returns the
    dense minimum and how far above the true minimum it can be (half a time step times the
    fastest point's speed)."""
    dt = r.t[1] - r.t[0]
    rate = r.u + np.c_[r.true_currents, np.zeros((len(r.u), r.n_links))]
    tau = np.linspace(0.0, dt, steps)
    q = r.q[:-1, None, :] + tau[None, :, None] * rate[:, None, :]        # (K, steps, N+2)
    assert np.allclose(q[:, -1], r.q[1:], atol=1e-12)                 # the recorded samples
    l = r.info["settings"]["half_length"]
    speed = np.max(np.hypot(rate[:, 0], rate[:, 1])[:, None]
                   + np.abs(rate[:, 2:]) @ link_end_weights(r.n_links, l).T)
    return float(clearance(q, field, l).min()), speed * dt / (steps - 1) / 2


@pytest.fixture(scope="module")
def variants():
    """The chapter's three closed loops at the paper's setting (15 s)."""
    return run_variants()


def test_constrained_shape_mpc_keeps_the_margin_along_the_motion(variants):
    r = variants["shape MPC + obstacles"]
    exact = clearance(r.q, PAPER_FIELD, 0.2)
    assert r.metrics["min_sample_clearance"] == exact.min()
    assert r.metrics["min_clearance"] == motion_clearance(r.q, PAPER_FIELD, 0.2)
    # the plant's continuous motion, evaluated densely from the applied inputs: the margin
    # holds at every time, not only at the samples (where it once held alone)
    dense, slack = plant_motion_clearance(r, PAPER_FIELD)
    assert dense - slack >= 0.05 - 1e-6
    assert r.metrics["min_clearance"] - MOTION_TOLERANCE <= dense
    assert dense - slack <= r.metrics["min_clearance"] + 1e-12
    assert r.metrics["min_clearance"] < 0.05 + 0.01             # and not far above it
    assert r.metrics["collision_samples"] == r.metrics["collision_intervals"] == 0
    assert r.failures == []
    # it still travels the path: as far as the unconstrained one, nearly
    rows = {row["controller"]: row for row in comparison_rows(variants)}
    assert rows["shape MPC + obstacles"]["advance"] > 0.95 * rows["shape MPC"]["advance"]
    assert rows["shape MPC + obstacles"]["avg_link_error"] < 0.08


def test_without_the_constraints_the_field_is_hit(variants):
    for name in ("head-only", "shape MPC"):
        r = variants[name]
        exact = clearance(r.q, PAPER_FIELD, 0.2)
        assert r.metrics["min_sample_clearance"] == exact.min() < 0
        assert r.metrics["min_clearance"] <= exact.min()
        assert r.metrics["collision_samples"] == int(np.sum(exact < 0)) > 5
        assert r.metrics["collision_intervals"] >= r.metrics["collision_samples"] - 2
    # head-only following cuts the bends by more than the shape MPC does (Fig. 1)
    assert (variants["head-only"].metrics["min_clearance"]
            < variants["shape MPC"].metrics["min_clearance"])
    assert variants["head-only"].info["link_weights"] == "head"


def test_head_only_weights():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, link_weights="head")
    assert mpc.settings.Q == mpc.settings.F == (0.0,) * 5 + (15.0,)
    assert ShapeMPC.settings_for().Q == (1.0,) * 5 + (15.0,)


def test_the_margin_holds_between_samples_in_a_worst_case():
    # small discs 0.07 m beside the crest with a cross current: the body swings fastest
    # past the smallest discs, where the samples alone once let it come to 0.041 m
    field = crest_field(x=1.2, gap=0.07, radius=0.1)
    runs = {s: simulate(ShapeMPC(Sinusoid(), obstacles=field, obstacle_subdivisions=s),
                        duration=7.0, current=(0.0, 0.3)) for s in (0, 1, 2)}
    r = runs[1]
    dense, slack = plant_motion_clearance(r, field)
    assert dense - slack >= 0.05 - 1e-6
    assert r.metrics["min_clearance"] < 0.056 and r.failures == []
    assert r.q[-1, 0] > 1.6                       # it got through
    # the rows at the samples only: the samples keep the margin, the motion does not
    only = runs[0]
    dense0, slack0 = plant_motion_clearance(only, field)
    assert only.metrics["min_sample_clearance"] >= 0.05 - 1e-6
    assert dense0 < 0.045 and only.metrics["min_clearance"] <= dense0
    assert mpc_report_is_samples_only(field)
    # two pieces per interval: closer to the margin, still above it, and through too (how
    # far each gets in 7 s past these discs is a local optimum's choice, not compared: it
    # changed with the processor's SIMD path: over 0.1 m ahead with AVX2, 0.07 m behind
    # with SSE only)
    two = runs[2]
    dense2, slack2 = plant_motion_clearance(two, field)
    assert 0.05 - 1e-6 <= dense2 - slack2 and two.metrics["min_clearance"] < 0.0505
    assert two.metrics["min_clearance"] < r.metrics["min_clearance"]
    assert two.q[-1, 0] > 1.6


def mpc_report_is_samples_only(field):
    """With the rows at the samples only, a plan is not checked along its motion."""
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, obstacles=field, obstacle_subdivisions=0)
    plan = mpc.solve(paper_initial_state(), CURRENT)
    report = mpc.constraint_report(plan)
    assert mpc.functions["obstacle_constraints"].size1_out(0) == len(field) * 6
    assert mpc.obstacle_multipliers(plan, by_row=True).shape == (5, len(field), 1, 1, 6)
    return report.obstacle_motion is None and report.max_violation < 1e-6


@pytest.fixture(scope="module")
def near_disc_state():
    """A state of the constrained closed loop where a link pushes against a disc."""
    mpc = ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD)
    r = simulate(mpc, duration=6.6, current=CURRENT)
    along = interval_clearances(r.q, PAPER_FIELD, 0.2)
    k = int(np.argmin(along))
    assert along[k] < 0.05 + 0.01                 # the body passes close by there
    return r.q[k - 1], r.q[k]


@pytest.mark.parametrize("solver", [n for n in BACKENDS.names(obstacles=True) if n != "ipm"])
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
    # the plan keeps the margin along its whole motion, and some of its rows are active
    assert motion_clearance(a.q, PAPER_FIELD, 0.2) >= 0.05 - 1e-6
    report = ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD, solver="ipopt").constraint_report(a)
    assert report.max_violation < 1e-6 and report.active_obstacles
    assert report.obstacle_motion.shape == (20, 4, 6)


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


def test_the_margin_is_tightened_by_the_estimates_uncertainty():
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, obstacles=[Disc((5.0, 5.0), 0.2)])
    assert mpc.obstacle_tightening(None) == 0.0
    P2 = np.array([[4e-4, 1e-4], [1e-4, 1e-4]])
    assert mpc.obstacle_tightening(P2) == pytest.approx(3 * np.sqrt(np.linalg.eigvalsh(P2)[-1]))
    rng = np.random.default_rng(0)
    A = rng.standard_normal((4, 4)) * np.array([0.01, 0.01, 0.05, 0.05])[:, None]
    P4 = A @ A.T
    # the largest standard deviation of the error e_p + tau e_v over the interval, densely
    taus = np.linspace(0.0, 0.1, 1001)
    worst = max(np.linalg.eigvalsh(M @ P4 @ M.T)[-1]
                for M in (np.hstack([np.eye(2), tau * np.eye(2)]) for tau in taus))
    assert mpc.obstacle_tightening(P4) == pytest.approx(3 * np.sqrt(worst), rel=1e-12)
    assert ShapeMPC(Sinusoid(), horizon=0.5, obstacles=[Disc((5.0, 5.0), 0.2)],
                    obstacle_sigmas=0.0).obstacle_tightening(P4) == 0.0
    assert ShapeMPC(Sinusoid(), horizon=0.5).obstacle_tightening(P4) == 0.0
    for bad, match in [(np.eye(3), "covariance must be the"), (np.array([[1, 0.5], [0, 1]]),
                                                                 "must be symmetric"),
                       (-np.eye(2), "positive semi-definite"),
                       (np.full((2, 2), np.nan), "covariance must contain only finite")]:
        with pytest.raises(ValueError, match=match):
            mpc.obstacle_tightening(bad)
    with pytest.raises(ValueError, match="obstacle_sigmas must be >= 0"):
        ShapeMPC(Sinusoid(), horizon=0.5, obstacle_sigmas=-1.0)


def test_a_tightened_solve_keeps_the_wider_margin_along_its_plan():
    disc = Disc((0.6, 0.5), 0.25)                # above the body, which heads for y = sin x
    q0 = np.zeros(8)
    P = np.diag([0.02 ** 2] * 2)
    plans = {}
    for solver in ("ipm", "ipopt"):
        mpc = ShapeMPC(Sinusoid(), horizon=1.0, obstacles=[disc], solver=solver)
        plain = mpc.solve(q0, CURRENT)
        tight = mpc.solve(q0, CURRENT, covariance=P)   # warm: ipm's own iterations
        assert plain.obstacle_tightening == 0.0
        assert tight.obstacle_tightening == pytest.approx(0.06)
        assert 0.05 - 1e-6 <= motion_clearance(plain.q, [disc], 0.2) < 0.05 + 1e-3
        assert 0.11 - 1e-6 <= motion_clearance(tight.q, [disc], 0.2) < 0.11 + 1e-3
        assert mpc.constraint_report(tight).max_violation < 1e-6
        plans[solver] = tight
    assert plans["ipm"].status.solver == "ipm"
    assert np.abs(plans["ipm"].q - plans["ipopt"].q).max() < 1e-5


def test_the_loop_hands_the_filters_covariance_to_the_mpc():
    mpc = ShapeMPC(Sinusoid(), horizon=1.0, obstacles=PAPER_FIELD)
    plant = KinematicPlant(6, 0.1, np.array(CURRENT), measurement_noise=0.02)
    loop = ClosedLoop(mpc, plant, KalmanCurrent(measurement_noise=0.02),
                      paper_initial_state())
    assert loop.hands_covariance
    for _ in range(3):
        sample = loop.step()
        assert sample.plan.obstacle_tightening == mpc.obstacle_tightening(sample.covariance) > 0

    class Plain:                                  # a controller without the keyword
        def reset(self):
            pass

        def solve(self, q, current):
            return mpc.solve(q, current)

    loop = ClosedLoop(Plain(), plant, KalmanCurrent(measurement_noise=0.02),
                      paper_initial_state())
    assert not loop.hands_covariance
    assert loop.step().plan.obstacle_tightening == 0.0


@pytest.fixture(scope="module")
def noisy_runs():
    """The corridor's first crest with 2 cm position noise and the Kalman filter, the margin
    tightened by three standard deviations and not at all."""
    return {k: simulate(ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD, obstacle_sigmas=k),
                        duration=8.0, current=CURRENT, estimate="kalman",
                        measurement_noise=0.02, seed=0) for k in (0.0, 3.0)}


def test_with_noisy_positions_the_true_robot_never_touches(noisy_runs):
    tight, loose = noisy_runs[3.0], noisy_runs[0.0]
    assert tight.info["obstacle_sigmas"] == 3.0
    dense, slack = plant_motion_clearance(tight, PAPER_FIELD)     # the TRUE states
    assert dense - slack > 0.0                    # never touches
    assert tight.metrics["min_clearance"] >= 0.05 - 1e-6   # and keeps the margin here
    assert tight.metrics["collision_intervals"] == 0 and tight.failures == []
    # without the tightening the estimate's error eats into the margin
    assert loose.metrics["min_clearance"] < 0.05 < tight.metrics["min_clearance"]
    tightening = [ShapeMPC.obstacle_tightening(m, P) for m, P in
                  [(ShapeMPC(Sinusoid(), horizon=0.5, obstacles=PAPER_FIELD), P)
                   for P in tight.covariances[-5:]]]
    assert 0.03 < np.median(tightening) < 0.06    # 3 sigma of a filter on 2 cm noise


def test_the_raw_measurement_with_the_known_current_is_tightened_by_its_noise():
    from snaketutor.estimators import KnownCurrent
    est = KnownCurrent(CURRENT, measurement_noise=0.02)
    assert np.array_equal(est.covariance, np.diag([4e-4, 4e-4, 0.0, 0.0]))
    assert KnownCurrent(CURRENT).covariance is None
    r = simulate(ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD), duration=8.0, current=CURRENT,
                 estimate="known", measurement_noise=0.02, seed=1)
    assert np.allclose(r.covariances, np.diag([4e-4, 4e-4, 0.0, 0.0]))
    dense, slack = plant_motion_clearance(r, PAPER_FIELD)
    assert dense - slack > 0.0                    # the true robot never touches
    assert r.metrics["min_clearance"] > 0.0 and r.metrics["collision_intervals"] == 0
