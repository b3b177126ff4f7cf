"""Tests of the current estimator in the loop: time-varying currents, noisy measurements, the
Kalman filter on (p, V_c) (snaketutor.currents, .plants, .kalman, .simulation)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from snaketutor.currents import (
    RandomWalkCurrent,
    RotatingCurrent,
    StepCurrent,
    TidalCurrent,
    check_current_profile,
    current_samples,
    is_time_varying,
    parse_current_step,
)
from snaketutor.estimators import ESTIMATORS, StochasticCurrent, make_estimator
from snaketutor.kalman import (
    MIN_MEASUREMENT_STD,
    KalmanCurrent,
    alpha_beta_gains,
    nees,
    nees_bounds,
    scalar_steady_gain,
    transition_matrices,
)
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.plants import KinematicPlant
from snaketutor.results import SimulationResult
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state
from snaketutor.simulation import simulate

STEP = StepCurrent(6.0, (0.25, -0.2))


@pytest.fixture(scope="module")
def mpc():
    return ShapeMPC(Sinusoid())


# --- the current profiles ---------------------------------------------------------------

def test_profiles_values():
    assert np.array_equal(STEP(5.999), PAPER_CURRENT)
    assert np.array_equal(STEP(6.0), [0.25, -0.2])
    r = RotatingCurrent()
    assert np.allclose(r(0.0), PAPER_CURRENT)
    assert np.isclose(np.linalg.norm(r(7.3)), math.hypot(*PAPER_CURRENT))
    ang = math.atan2(r(15.0)[1], r(15.0)[0]) - math.atan2(r(0.0)[1], r(0.0)[0])
    assert np.isclose(ang % (2 * math.pi), math.pi / 2)       # a quarter turn in 15 s
    tide = TidalCurrent(period=20.0)
    assert np.allclose(tide(5.0), np.add(PAPER_CURRENT, (0.15, 0.0)))
    assert np.allclose(current_samples(tide, [0.0, 10.0]), [PAPER_CURRENT, PAPER_CURRENT])
    assert parse_current_step("6:0.25,-0.2") == STEP


def test_random_walk_is_the_filters_model():
    w = RandomWalkCurrent(process_std=0.3, dt=0.1, duration=2.0, seed=4)
    v = current_samples(w, 0.1 * np.arange(21))
    a = np.diff(v, axis=0) / 0.1
    assert np.allclose(w(0.05), 0.5 * (v[0] + v[1]))          # linear inside an interval
    assert 0.1 < a.std() < 0.6
    assert np.array_equal(current_samples(RandomWalkCurrent(0.3, 0.1, 2.0, seed=4), [1.3]),
                          [w(1.3)])                          # seeded


@pytest.mark.parametrize("bad, match", [
    (lambda t: (1.0, 2.0, 3.0), r"current\(t\) must return a pair"),
    (lambda t: (math.nan, 0.0), r"current\(t\) must return a finite pair"),
    (lambda t: "east", r"current\(t\) must return a finite pair"),
    (lambda t: 1 / 0, r"current\(t\) failed at t = 0"),
])
def test_bad_current_functions_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        check_current_profile("current", bad)


def test_bad_current_function_later_in_the_run(mpc):
    with pytest.raises(ValueError, match=r"current\(t\) must return a pair .* t = 0.0"):
        simulate(mpc, duration=0.5, current=lambda t: (0.1, 0.0) if t == 0 else (0.1,))


def test_bad_inputs_name_the_argument(mpc):
    with pytest.raises(ValueError, match="measurement_noise must be >= 0"):
        simulate(mpc, duration=0.5, measurement_noise=-0.01)
    with pytest.raises(ValueError, match="estimate must be one of .*kalman"):
        simulate(mpc, duration=0.5, estimate="kalmann")
    with pytest.raises(ValueError, match=r"current\(t\) must return a pair"):
        simulate(mpc, duration=0.5, current=lambda t: np.zeros(3))
    with pytest.raises(ValueError, match="current must be"):
        simulate(mpc, duration=0.5, current=(0.1, 0.2, 0.3))
    with pytest.raises(ValueError, match="process_std must be >= 0"):
        KalmanCurrent(process_std=-1.0)
    with pytest.raises(ValueError, match="t_step must be >= 0"):
        StepCurrent(-1.0, (0.0, 0.0))
    with pytest.raises(ValueError, match="current-step must be T:VX,VY"):
        parse_current_step("6;0.25")


def test_random_walk_is_drawn_over_its_duration_then_held():
    w = RandomWalkCurrent(process_std=0.3, dt=0.1, duration=2.0, seed=4)
    np.testing.assert_array_equal(w(0.0), PAPER_CURRENT)      # it starts at `start`
    end = w(2.0)
    for t in (2.05, 2.1, 7.0, 1e6):                           # held from the duration on
        np.testing.assert_array_equal(w(t), end)
    assert np.abs(w(1.95) - end).max() > 1e-3                 # moving in the last interval
    np.testing.assert_allclose(w(2.0 - 1e-9), end, atol=1e-8)  # continuously
    short = RandomWalkCurrent(process_std=0.3, dt=0.1, duration=1.95, seed=4)
    np.testing.assert_array_equal(short(2.0), short(5.0))     # the last interval reaches past
    np.testing.assert_array_equal(short(1.9), w(1.9))         # the same draws
    assert np.abs(short(1.96) - short(2.0)).max() > 1e-4
    still = RandomWalkCurrent(process_std=0.0, dt=0.1, duration=1.0, start=(0.1, 0.2))
    np.testing.assert_array_equal(current_samples(still, [0.0, 0.55, 3.0]),
                                  np.tile([0.1, 0.2], (3, 1)))


def test_profiles_store_floats_and_describe_themselves():
    assert repr(StepCurrent(1, [1, 2], (3, 4))) == (
        "StepCurrent(t_step=1.0, after=(1.0, 2.0), before=(3.0, 4.0))")
    assert repr(RotatingCurrent(1, 0, 0)) == "RotatingCurrent(speed=1.0, rate=0.0, angle0=0.0)"
    assert repr(TidalCurrent((0, 0), [1, 1], 2)) == (
        "TidalCurrent(mean=(0.0, 0.0), amplitude=(1.0, 1.0), period=2.0)")
    assert repr(RandomWalkCurrent()) == ("RandomWalkCurrent(process_std=0.2, dt=0.1, "
                                         "duration=15, start=(-0.2, 0.1), seed=0)")
    assert STEP.describe() == "a step from (-0.2, 0.1) to (0.25, -0.2) m/s at t = 6 s"
    assert RotatingCurrent().describe() == "a current of 0.224 m/s turning at 6 deg/s"
    assert TidalCurrent().describe() == "a tide (-0.2, 0.1) + (0.15, 0.0) sin(2 pi t / 20 s) m/s"
    assert RandomWalkCurrent().describe() == ("a random walk from (-0.2, 0.1) m/s, its rate of "
                                              "change N(0, 0.2^2) m/s^2 held over 0.1 s")
    assert np.array_equal(RotatingCurrent(speed=0.0)(3.0), [0.0, 0.0])
    assert np.array_equal(parse_current_step("2:0.1,0", before=(0.3, 0.4))(1.0), [0.3, 0.4])


@pytest.mark.parametrize("make, error, match", [
    (lambda: StepCurrent(1.0, (1, 2, 3)), ValueError, r"after must be \(V_cx, V_cy\)"),
    (lambda: StepCurrent(1.0, (1, 2), (1, 2, 3)), ValueError, r"before must be \(V_cx"),
    (lambda: StepCurrent("1", (1, 2)), TypeError, "t_step must be a real number"),
    (lambda: RotatingCurrent(speed=-0.1), ValueError, "speed must be >= 0, got -0.1$"),
    (lambda: RotatingCurrent(rate="fast"), TypeError, "rate must be a real number"),
    (lambda: RotatingCurrent(angle0=math.inf), ValueError, "angle0 must be finite"),
    (lambda: TidalCurrent(mean=(1, 2, 3)), ValueError, r"mean must be \(V_cx"),
    (lambda: TidalCurrent(amplitude=(1,)), ValueError, r"amplitude must be \(V_cx"),
    (lambda: TidalCurrent(period=0.0), ValueError, "period must be > 0, got 0.0$"),
    (lambda: TidalCurrent(period=-20.0), ValueError, "period must be > 0, got -20.0$"),
    (lambda: RandomWalkCurrent(process_std=-0.1), ValueError, "process_std must be >= 0"),
    (lambda: RandomWalkCurrent(dt=0.0), ValueError, "dt must be > 0, got 0.0$"),
    (lambda: RandomWalkCurrent(dt=-0.1), ValueError, "dt must be > 0, got -0.1$"),
    (lambda: RandomWalkCurrent(duration=0.0), ValueError, "duration must be > 0, got 0.0$"),
    (lambda: RandomWalkCurrent(duration=-1.0), ValueError, "duration must be > 0"),
    (lambda: RandomWalkCurrent(start=(1, 2, 3)), ValueError, r"start must be \(V_cx"),
    (lambda: RandomWalkCurrent(seed=-1), ValueError, "seed must be an integer >= 0, got -1$"),
    (lambda: RandomWalkCurrent(seed=0.5), TypeError, "seed must be an integer, got 0.5"),
    (lambda: current_samples((1, 2, 3), [0.0]), ValueError, r"current must be \(V_cx"),
])
def test_profile_parameters_are_refused_by_name(make, error, match):
    with pytest.raises(error, match="^" + match):
        make()


def test_current_functions_and_samples():
    assert is_time_varying(STEP) and is_time_varying(lambda t: (0.0, 0.0))
    assert not is_time_varying((0.1, 0.2)) and not is_time_varying(np.zeros(2))
    np.testing.assert_array_equal(current_samples((0.1, 0.2), [0, 1, 2]),
                                  np.tile([0.1, 0.2], (3, 1)))
    assert current_samples((0.1, 0.2), 4.0).shape == (1, 2)
    np.testing.assert_array_equal(current_samples(STEP, [5, 6]), [PAPER_CURRENT, (0.25, -0.2)])
    for bad, message in [
            (lambda t: 1 / 0, "wind(t) failed at t = 0 s: ZeroDivisionError: division by zero"),
            (lambda t: (math.nan, 0.0), "wind(t) must return a finite pair (V_cx, V_cy) [m/s]; "
                                        "at t = 0 s: wind(t) must contain only finite values"),
            (lambda t: (1.0, 2.0, 3.0), "wind(t) must return a pair (V_cx, V_cy) [m/s], shape "
                                        "(2,); at t = 0 s it returned shape (3,)")]:
        with pytest.raises(ValueError, match="^" + re.escape(message)):
            check_current_profile("wind", bad)


# --- the plant's sensors --------------------------------------------------------------

def test_noisy_measurement_p_only_and_seeded():
    plant = KinematicPlant(6, 0.1, PAPER_CURRENT, measurement_noise=0.01, seed=3)
    plant.reset(paper_initial_state())
    ys = np.array([plant.measure() for _ in range(4000)])
    assert np.array_equal(ys[:, 2:], np.zeros((4000, 6)))      # the angles exactly
    err = ys[:, :2] - plant.state[:2]
    assert np.allclose(err.mean(axis=0), 0.0, atol=4 * 0.01 / math.sqrt(4000))
    assert np.allclose(err.std(axis=0), 0.01, rtol=0.05)
    assert abs(np.corrcoef(err.T)[0, 1]) < 0.1
    plant.reset(paper_initial_state())
    assert np.array_equal(plant.measure(), ys[0])             # restarted by reset
    exact = KinematicPlant(6, 0.1, PAPER_CURRENT)
    exact.reset(paper_initial_state())
    assert np.array_equal(exact.measure(), paper_initial_state())


def test_time_varying_plant_integrates_the_current():
    plant = KinematicPlant(2, 0.1, STEP)
    plant.reset(np.zeros(4))
    for _ in range(100):
        plant.step(np.zeros(4))
    expected = 6.0 * np.array(PAPER_CURRENT) + 4.0 * np.array([0.25, -0.2])
    assert np.allclose(plant.state[:2], expected, atol=1e-12)   # the step between intervals
    tide = TidalCurrent(amplitude=(0.1, 0.05), period=3.0)
    plant = KinematicPlant(2, 0.1, tide)
    plant.reset(np.zeros(4))
    for _ in range(30):
        plant.step(np.zeros(4))
    assert np.allclose(plant.state[:2], 3.0 * np.array(PAPER_CURRENT), atol=1e-6)


def test_a_constant_function_matches_the_constant_pair(mpc):
    a = simulate(mpc, duration=1.0)
    b = simulate(mpc, duration=1.0, current=lambda t: PAPER_CURRENT)
    assert np.allclose(a.q, b.q, atol=1e-9)
    assert np.array_equal(a.true_currents, b.true_currents)


def test_noise_stream_is_independent_of_the_stochastic_draws(mpc):
    clean = simulate(mpc, duration=1.0, estimate="stochastic", seed=5)
    noisy = simulate(mpc, duration=1.0, estimate="stochastic", seed=5,
                     measurement_noise=0.01)
    assert np.array_equal(clean.estimates, noisy.estimates)   # the same draws
    assert not np.array_equal(clean.measurements, noisy.measurements)
    # the paper's estimates hand the MPC the raw measurement
    assert np.array_equal(noisy.position_estimates, noisy.measurements)
    assert 0.003 < np.std(noisy.measurements - noisy.q[:-1, :2]) < 0.02


# --- the filter -----------------------------------------------------------------------

@pytest.mark.parametrize("sa, sr", [(0.2, 0.01), (1.0, 0.01), (0.05, 0.001), (0.5, 0.05)])
def test_steady_gain_is_kalatas_closed_form(sa, sr):
    kf = KalmanCurrent(process_std=sa, measurement_std=sr)
    kf.reset(None)
    for k in range(2000):
        kf.estimate(0.1 * k, np.zeros(8))
        kf.applied(np.zeros(8))
    alpha, beta_dt = alpha_beta_gains(0.1, sa, sr)
    K = kf.filter.K
    assert np.allclose(K[[0, 1], [0, 1]], alpha, rtol=1e-8)
    assert np.allclose(K[[2, 3], [0, 1]], beta_dt, rtol=1e-8)
    assert np.allclose(K[[0, 2], [1, 1]], 0.0) and np.allclose(K[[1, 3], [0, 0]], 0.0)


def test_scalar_gain_closed_form():
    for q, r in [(1.0, 1.0), (1e-4, 1e-2), (0.3, 2.0)]:
        kf = KalmanFilter(dim_x=1, dim_z=1)
        kf.F[:], kf.H[:], kf.Q[:], kf.R[:], kf.P[:] = 1.0, 1.0, q, r, 10.0
        for _ in range(3000):
            kf.predict()
            kf.update(np.array([[0.0]]))
        assert np.isclose(kf.K[0, 0], scalar_steady_gain(q, r), rtol=1e-9)
    assert np.isclose(scalar_steady_gain(1.0, 1.0), (math.sqrt(5) - 1) / 2)


def test_transition_matrices_are_model_3():
    F, B, H, Q = transition_matrices(0.1, 0.2)
    x, u = np.array([1.0, 2.0, -0.2, 0.1]), np.array([0.3, 0.4])
    assert np.allclose(F @ x + B @ u, [1.0 + 0.1 * 0.1, 2.0 + 0.1 * 0.5, -0.2, 0.1])
    assert np.allclose(Q[2:, 2:], (0.2 * 0.1) ** 2 * np.eye(2))
    assert np.allclose(Q[0, 2], 0.2 ** 2 * 0.1 ** 3 / 2) and np.allclose(Q[0, 1], 0.0)
    assert np.array_equal(H, np.hstack([np.eye(2), np.zeros((2, 2))]))


def _open_loop_errors(make_current, seeds, sigma=0.01, steps=150, **kw):
    """The filter fed by the plant with a fixed sinusoidal input (no MPC): errors, P."""
    errs, covs = [], []
    for seed in seeds:
        cur = make_current(seed)
        plant = KinematicPlant(2, 0.1, cur, measurement_noise=sigma, seed=seed)
        plant.reset(np.zeros(4))
        kf = KalmanCurrent(measurement_std=sigma, **kw)
        kf.reset(None)
        e, P = [], []
        for k in range(steps):
            t = 0.1 * k
            q_hat, v_hat = kf.estimate(t, plant.measure())
            e.append(np.r_[plant.state[:2] - q_hat[:2], plant.true_current(t) - v_hat])
            P.append(kf.covariance)
            u = np.array([0.3 * math.sin(t), 0.2, 0.0, 0.0])
            kf.applied(u)
            plant.step(u)
        errs.append(e)
        covs.append(P)
    return np.array(errs), np.array(covs)


def test_filter_is_consistent_on_its_own_model():
    """NEES averaged over 50 runs inside its 95 % chi-square band at >= 85 % of the samples,
    its overall mean near 4 (= the state's dimension)."""
    runs = 50
    e, P = _open_loop_errors(lambda s: RandomWalkCurrent(0.2, 0.1, 15.0, seed=100 + s),
                             range(runs))
    eps = nees(e, P)
    lo, hi = nees_bounds(4, runs)
    inside = np.mean((eps.mean(axis=0) >= lo) & (eps.mean(axis=0) <= hi))
    assert inside >= 0.85
    assert 3.6 < eps.mean() < 4.4


def test_constant_current_is_learnt_and_the_filter_conservative():
    e, P = _open_loop_errors(lambda s: PAPER_CURRENT, range(20))
    late = e[:, 80:, 2:]                                  # from t = 8 s on
    assert np.sqrt(np.mean(late ** 2)) < 0.02             # within 2 cm/s
    assert nees(e, P)[:, 80:].mean() < 4.0                # pessimistic: V_c does not move


def test_nees_and_bounds():
    P = np.array([[4.0, 0.0], [0.0, 1.0]])
    assert np.isclose(nees([2.0, 1.0], P), 2.0)
    lo, hi = nees_bounds(4, 20)
    assert lo < 4.0 < hi and np.isclose(hi, 5.2, atol=0.3)
    with pytest.raises(ValueError, match="covariances must have shape"):
        nees([1.0, 2.0], np.eye(3))


def test_kalman_is_built_with_the_sensors_sigma():
    kf = make_estimator("kalman", PAPER_CURRENT, measurement_noise=0.02)
    assert isinstance(kf, KalmanCurrent) and kf.measurement_std == 0.02
    assert make_estimator("kalman", PAPER_CURRENT).measurement_std == MIN_MEASUREMENT_STD
    assert ESTIMATORS["kalman"] is KalmanCurrent
    assert isinstance(make_estimator("stochastic", STEP), StochasticCurrent)


def test_the_filter_is_the_kalman_recursion_on_irregular_samples():
    """Against the recursion written out in numpy (predict with F, B, Q of the interval,
    update with the measured p): the matrices follow an irregular sampling, the first
    interval is predicted with no input, the angles are handed on as measured."""
    sr, sa, s0, v0 = 0.02, 0.3, 0.25, np.array([0.1, -0.05])
    kf = KalmanCurrent(measurement_std=sr, process_std=sa, initial_current=v0,
                       initial_current_std=s0)
    assert kf.covariance is None and kf.history == []
    rng = np.random.default_rng(8)
    R, u, x, P, t_prev = sr ** 2 * np.eye(2), np.zeros(2), None, None, None
    for k, t in enumerate([0.0, 0.1, 0.2, 0.45, 0.5, 1.7, 1.8, 1.8 + 1e-6]):
        y = np.r_[rng.normal(0.0, 1.0, 2), rng.uniform(-1.0, 1.0, 6)]
        q_hat, v_hat = kf.estimate(t, y)
        if k == 0:
            x, P = np.r_[y[:2], v0], np.diag([sr ** 2, sr ** 2, s0 ** 2, s0 ** 2])
            K, innovation = np.zeros((4, 2)), np.zeros(2)
        else:
            F, B, H, Q = transition_matrices(t - t_prev, sa)
            x, P = F @ x + B @ u, F @ P @ F.T + Q
            innovation = y[:2] - H @ x
            K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
            x, P = x + K @ innovation, (np.eye(4) - K @ H) @ P
        t_prev = t
        np.testing.assert_allclose(q_hat[:2], x[:2], rtol=1e-10, atol=1e-13)
        np.testing.assert_array_equal(q_hat[2:], y[2:])
        np.testing.assert_allclose(v_hat, x[2:], rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(kf.covariance, P, rtol=1e-9, atol=1e-15)
        h = kf.history[-1]
        assert set(h) == {"t", "x", "P", "K", "innovation"} and h["t"] == t
        np.testing.assert_allclose(h["x"], x, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(h["P"], P, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(h["K"], K, rtol=1e-9, atol=1e-13)
        np.testing.assert_allclose(h["innovation"], innovation, rtol=1e-10, atol=1e-13)
        if k > 0:                         # the first interval: no input was applied
            u = rng.normal(0.0, 0.3, 8)
            kf.applied(u)
            u = u[:2]
    assert len(kf.history) == 8
    covariance = kf.covariance
    covariance[:] = 0.0                   # a copy: the filter's own is untouched
    assert kf.covariance[0, 0] > 0
    with pytest.raises(ValueError, match=r"^t must increase between estimates, got 1\.8 "
                                         r"after 1\.800001$"):
        kf.estimate(1.8, np.zeros(8))
    with pytest.raises(ValueError, match=r"^t must increase between estimates, got 1\.800001 "
                                         r"after 1\.800001$"):
        kf.estimate(1.8 + 1e-6, np.zeros(8))          # the same time twice
    kf.reset(None)
    assert kf.covariance is None and kf.history == []
    np.testing.assert_array_equal(kf.estimate(5.0, np.ones(8))[1], v0)   # it starts again


def test_the_filter_assumes_the_sensors_sigma_and_never_less_than_a_millimetre():
    assert KalmanCurrent().measurement_std == MIN_MEASUREMENT_STD
    assert KalmanCurrent(measurement_noise=0.02).measurement_std == 0.02
    assert KalmanCurrent(measurement_std=0.05, measurement_noise=0.02).measurement_std == 0.05
    assert KalmanCurrent(measurement_std=0.0).measurement_std == MIN_MEASUREMENT_STD
    assert repr(KalmanCurrent(measurement_std=0.05, process_std=0.4)) == (
        "KalmanCurrent(measurement_std=0.05, process_std=0.4)")
    kf = KalmanCurrent(initial_current_std=0.3)
    kf.estimate(0.0, np.zeros(8))
    np.testing.assert_allclose(kf.covariance, np.diag([1e-6, 1e-6, 0.09, 0.09]), rtol=1e-12)


@pytest.mark.parametrize("make, error, match", [
    (lambda: KalmanCurrent(seed=-1), ValueError, "seed must be an integer >= 0, got -1$"),
    (lambda: KalmanCurrent(seed=0.5), TypeError, "seed must be an integer"),
    (lambda: KalmanCurrent(measurement_noise=-0.01), ValueError,
     "measurement_noise must be >= 0"),
    (lambda: KalmanCurrent(measurement_std=-0.01), ValueError, "measurement_std must be >= 0"),
    (lambda: KalmanCurrent(measurement_std="1cm"), TypeError,
     "measurement_std must be a real number"),
    (lambda: KalmanCurrent(process_std=-1.0), ValueError, "process_std must be >= 0"),
    (lambda: KalmanCurrent(initial_current=(1, 2, 3)), ValueError,
     r"initial_current must be \(V_cx, V_cy\)"),
    (lambda: KalmanCurrent(initial_current_std=0.0), ValueError,
     "initial_current_std must be > 0, got 0.0$"),
    (lambda: KalmanCurrent().estimate(0.0, [np.nan] * 8), ValueError,
     "measurement must contain only finite"),
    (lambda: KalmanCurrent().applied([np.inf] * 8), ValueError, "u must contain only finite"),
    (lambda: transition_matrices(0.0, 0.2), ValueError, "dt must be > 0, got 0.0$"),
    (lambda: transition_matrices(-0.1, 0.2), ValueError, "dt must be > 0"),
    (lambda: transition_matrices(0.1, -0.2), ValueError, "process_std must be >= 0"),
    (lambda: scalar_steady_gain(-1.0, 1.0), ValueError, "q must be >= 0, got -1.0$"),
    (lambda: scalar_steady_gain(1.0, 0.0), ValueError, "r must be > 0, got 0.0$"),
    (lambda: scalar_steady_gain(1.0, -1.0), ValueError, "r must be > 0"),
    (lambda: alpha_beta_gains(0.0, 0.2, 0.01), ValueError, "dt must be > 0"),
    (lambda: alpha_beta_gains(-0.1, 0.2, 0.01), ValueError, "dt must be > 0"),
    (lambda: alpha_beta_gains(0.1, -0.2, 0.01), ValueError, "process_std must be >= 0"),
    (lambda: alpha_beta_gains(0.1, 0.2, 0.0), ValueError, "measurement_std must be > 0"),
    (lambda: alpha_beta_gains(0.1, 0.2, -0.01), ValueError, "measurement_std must be > 0"),
    (lambda: nees([np.nan, 0.0], np.eye(2)), ValueError, "errors must contain only finite"),
    (lambda: nees([0.0, 0.0], np.full((2, 2), np.inf)), ValueError,
     "covariances must contain only finite"),
    (lambda: nees([1.0, 2.0], np.eye(3)), ValueError,
     r"covariances must have shape \(2, 2\) for errors of shape \(2,\), got \(3, 3\)$"),
    (lambda: nees(np.zeros((5, 2)), np.eye(2)), ValueError,
     r"covariances must have shape \(5, 2, 2\) for errors of shape \(5, 2\), got \(2, 2\)$"),
    (lambda: nees_bounds(0), ValueError, "dim must be an integer >= 1, got 0$"),
    (lambda: nees_bounds(4, runs=0), ValueError, "runs must be an integer >= 1, got 0$"),
    (lambda: nees_bounds(4, runs=2.0), TypeError, "runs must be an integer"),
    (lambda: nees_bounds(4, confidence=0.0), ValueError, "confidence must be > 0"),
    (lambda: nees_bounds(4, confidence=-0.5), ValueError, "confidence must be > 0"),
    (lambda: nees_bounds(4, confidence=1.0), ValueError,
     r"confidence must be in \(0, 1\), got 1\.0$"),
    (lambda: nees_bounds(4, confidence=1.5), ValueError, r"confidence must be in \(0, 1\)"),
])
def test_the_filters_functions_refuse_bad_input_by_name(make, error, match):
    with pytest.raises(error, match="^" + match):
        make()


def test_nees_bounds_are_the_chi_square_quantiles():
    from scipy import stats

    for dim, runs, confidence in [(1, 1, 0.95), (4, 1, 0.9), (4, 50, 0.99), (2, 3, 0.5)]:
        want = stats.chi2.ppf([(1 - confidence) / 2, (1 + confidence) / 2], dim * runs) / runs
        np.testing.assert_allclose(nees_bounds(dim, runs, confidence), want, rtol=1e-12)
    assert nees_bounds(4) == nees_bounds(4, 1, 0.95)
    assert scalar_steady_gain(0.0, 1.0) == 0.0             # nothing to follow: no gain


# --- the closed loop ------------------------------------------------------------------

@pytest.mark.parametrize("sigma", [0.0, 0.01])
def test_kalman_closes_the_gap_at_a_step(mpc, sigma):
    runs = {e: simulate(mpc, current=STEP, estimate=e, measurement_noise=sigma)
            for e in ("known", "unknown", "kalman")}
    err = {e: r.metrics["avg_link_error"] for e, r in runs.items()}
    closure = (err["unknown"] - err["kalman"]) / (err["unknown"] - err["known"])
    assert closure >= 0.8
    r = runs["kalman"]
    late = r.t[:-1] >= 8.0                                   # 2 s after the step
    rms = np.sqrt(np.mean((r.current_estimates - r.true_currents)[late] ** 2))
    assert rms < 0.03                                        # a few cm/s
    assert np.allclose(r.true_currents[r.t[:-1] >= 6.0], [0.25, -0.2])
    assert np.all(np.isfinite(r.covariances))
    if sigma == 0:
        assert np.all(np.isnan(runs["known"].covariances))
    else:                     # the raw measurement handed on, its covariance with it
        assert np.array_equal(runs["known"].covariances[7], np.diag([sigma ** 2] * 2 + [0, 0]))


def test_offset_free_with_a_constant_current(mpc):
    """With the current estimated, the prediction of p is unbiased: the one-step prediction
    error p_{k+1} - (p_k + delta (u_p + V_c_hat)) vanishes once the filter has converged."""
    r = simulate(mpc, duration=6.0, estimate="kalman")
    pred = r.q[1:, :2] - (r.q[:-1, :2] + 0.1 * (r.u[:, :2] + r.current_estimates))
    assert np.abs(pred[20:]).max() < 1e-3
    unknown = simulate(mpc, duration=6.0, estimate="unknown")
    pred_u = unknown.q[1:, :2] - (unknown.q[:-1, :2] + 0.1 * unknown.u[:, :2])
    assert np.allclose(pred_u, 0.1 * np.array(PAPER_CURRENT), atol=1e-12)   # the bias


def test_save_load_round_trip_with_the_new_fields(mpc, tmp_path):
    r = simulate(mpc, duration=1.0, current=STEP, estimate=KalmanCurrent(process_std=0.5),
                 measurement_noise=0.01, seed=2)
    loaded = SimulationResult.load(r.save(tmp_path / "kf.npz"))
    for name in (*SimulationResult._ARRAYS, *SimulationResult._ARRAYS_2):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(r, name))
    assert loaded.info == r.info and loaded.info["measurement_noise"] == 0.01
    assert "a step from" in loaded.info["current_profile"]
    np.testing.assert_array_equal(loaded.current_estimates, r.estimates)
    json.loads(r.to_json())


def _rewrite(path, out, **changes):
    """A format-2 copy (no checksums) of a saved result, with some entries changed."""
    data = dict(np.load(path))
    data.pop("checksums")
    meta = json.loads(str(data.pop("meta")))
    meta["format"] = 2
    for key, value in changes.items():
        if key == "meta_format":
            meta["format"] = value
        elif value is None:
            data.pop(key)
        else:
            data[key] = value
    np.savez(out, meta=np.array(json.dumps(meta)), **data)
    return out


def test_older_formats_are_filled_and_new_fields_checked(mpc, tmp_path):
    r = simulate(mpc, duration=0.5)
    path = r.save(tmp_path / "r.npz")
    old = _rewrite(path, tmp_path / "old.npz", meta_format=1, measurements=None,
                   position_estimates=None, true_currents=None, covariances=None)
    loaded = SimulationResult.load(old)
    np.testing.assert_array_equal(loaded.measurements, r.q[:-1, :2])
    np.testing.assert_array_equal(loaded.true_currents, np.tile(PAPER_CURRENT, (5, 1)))
    assert np.all(np.isnan(loaded.covariances))
    with pytest.raises(ValueError, match="format-2 result needs the fields covariances"):
        SimulationResult.load(_rewrite(path, tmp_path / "a.npz", covariances=None))
    with pytest.raises(ValueError, match="field 'measurements' must have shape"):
        SimulationResult.load(_rewrite(path, tmp_path / "b.npz", measurements=np.zeros(3)))
    with pytest.raises(ValueError, match="field 'true_currents' must contain only finite"):
        SimulationResult.load(_rewrite(path, tmp_path / "c.npz",
                                       true_currents=np.full((5, 2), np.inf)))
    bad = np.full((5, 4, 4), np.nan)
    bad[0] = np.eye(4)
    bad[0, 0, 1] = 1.0
    with pytest.raises(ValueError, match="field 'covariances' must be symmetric"):
        SimulationResult.load(_rewrite(path, tmp_path / "d.npz", covariances=bad))
    bad[0, 0, 1], bad[1, 0, 0] = 0.0, 1.0
    with pytest.raises(ValueError, match="finite matrix or only nan"):
        SimulationResult.load(_rewrite(path, tmp_path / "e.npz", covariances=bad))


# --- the exercises' checks --------------------------------------------------------------

def test_scalar_gain_check_names_the_slips():
    from snaketutor.book.exercises import ExerciseError, check_scalar_gain

    assert check_scalar_gain(scalar_steady_gain).startswith("Correct")

    def predicted(q, r):
        return 0.5 * (q + math.sqrt(q * q + 4 * q * r))

    cases = [
        (predicted, "the predicted variance"),
        (lambda q, r: r / (predicted(q, r) + r), "1 - K"),
        (lambda q, r: predicted(q, r) / r, "divided by r"),
        (lambda q, r: 0.0, "no q in it"),
        (lambda q, r: q / (q + r), "solve P = P r / \\(P \\+ r\\) \\+ q"),
        (lambda q, r: 2.0, "between 0 and 1"),
        (lambda q, r: 1 / 0, "raised ZeroDivisionError"),
    ]
    for wrong, message in cases:
        with pytest.raises(ExerciseError, match=message):
            check_scalar_gain(wrong)


def test_tuning_check():
    from snaketutor.book.exercises import ExerciseError, check_filter_tuning

    assert check_filter_tuning(0.5).startswith("Tuned")
    with pytest.raises(ExerciseError, match="too slow"):
        check_filter_tuning(0.2)
    with pytest.raises(ExerciseError, match="too noisy"):
        check_filter_tuning(2.0)
    with pytest.raises(ExerciseError, match="process_std must be a number > 0"):
        check_filter_tuning(-1.0)


def test_steady_noise_std_matches_a_long_run():
    from snaketutor.kalman import steady_noise_std
    from snaketutor.studies.estimation import filter_step_response

    t, est, truth, _ = filter_step_response(0.5, 0.01, t_step=1e3, duration=200.0, seed=2)
    spread = (est[200:] - truth[200:]).std(axis=0)
    assert np.allclose(spread, steady_noise_std(0.1, 0.5, 0.01), rtol=0.1)


def test_estimation_study_and_gap_closure(mpc):
    from snaketutor.studies.estimation import estimation_runs, gap_closure, monte_carlo

    rows = estimation_runs(["constant"], [0.0], ["unknown", "kalman"], duration=3.0,
                           after=2.0, mpc=mpc)
    assert [r.estimate for r in rows] == ["unknown", "kalman"]
    assert rows[1].metrics["estimate_rms"] < 1e-3 < rows[0].metrics["estimate_rms"]
    mc = monte_carlo("step", 0.01, ["kalman"], seeds=range(3), duration=1.0, after=0.5,
                     mpc=mpc)
    assert mc["kalman"]["avg_link_error"].shape == (3,)
    assert len(set(mc["kalman"]["avg_link_error"])) == 3      # the seeds differ
    assert gap_closure(0.1, 0.06, 0.065) == pytest.approx(0.875)
    with pytest.raises(ValueError, match="unknown-current error must exceed"):
        gap_closure(0.05, 0.06, 0.055)
    with pytest.raises(ValueError, match="profile must be one of"):
        estimation_runs(["storm"])
