"""Tests of the closed loop's seams (snaketutor.loop, .plants, .estimators).

The loop is written once: ``simulate`` is this loop with the kinematic plant and one of the
paper's estimators; a new plant, estimator or controller is a class with the protocol's
methods. The tests plug in small ones of each kind and check what the loop does with them:
the order of the steps, the fallback input after a failure, lock-step, refusals.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from snaketutor.estimators import (
    ESTIMATORS,
    KnownCurrent,
    StochasticCurrent,
    UnknownCurrent,
    make_estimator,
)
from snaketutor.loop import (
    ClosedLoop,
    Controller,
    Estimator,
    Plant,
    Sample,
    input_after_failure,
    run_lockstep,
)
from snaketutor.model import kinematic_model, rk4_step
from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.plants import KinematicPlant
from snaketutor.scenario import PAPER_CURRENT, STOCHASTIC_STD, paper_initial_state
from snaketutor.simulation import simulate

CURRENT = np.array(PAPER_CURRENT)
Q0 = paper_initial_state()


class ListPlan:
    """A plan that is a list of inputs (the Plan protocol and no more)."""

    solve_time, iterations = 1e-3, 2

    def __init__(self, u):
        self.u = u

    @property
    def u0(self):
        return self.u[0]

    def input_at(self, k):
        return self.u[min(k, len(self.u) - 1)]


class HoldStill:
    """A controller that plans to stand still (zero input), failing on request."""

    def __init__(self, n_links=6, fail_at=()):
        self.n_links, self.fail_at, self.calls, self.resets = n_links, set(fail_at), [], 0

    def reset(self):
        self.resets += 1

    def solve(self, q, current):
        k = len(self.calls)
        self.calls.append((np.array(q), np.array(current)))
        if k in self.fail_at:
            raise MPCSolveError(f"planned failure at call {k}")
        u = np.tile(np.r_[0.1 * (k + 1), 0.0, np.zeros(self.n_links)], (3, 1))
        u[1:, 1] = [0.5, 0.7]               # later inputs of the plan differ from u[0]
        return ListPlan(u)


class RecordingEstimator:
    """An estimator that adds a known offset to the position and reports a fixed current."""

    def __init__(self):
        self.applied_inputs, self.times = [], []

    def reset(self, q0):
        self.applied_inputs, self.times = [], []

    def estimate(self, t, measurement):
        self.times.append(t)
        return measurement + np.r_[0.01, 0.0, np.zeros(measurement.size - 2)], np.r_[0.3, -0.1]

    def applied(self, u):
        self.applied_inputs.append(np.array(u))


class Drifter:
    """A plant that moves by ``u * dt`` plus a constant drift, measured with an offset."""

    dt, nu = 0.5, 8

    def reset(self, q0):
        self._q = np.array(q0, dtype=float)

    @property
    def state(self):
        return self._q

    def measure(self):
        return self._q + 1.0

    def step(self, u, plan=None):
        self.last_plan = plan
        self._q = self._q + self.dt * (np.asarray(u) + 0.2)
        return self._q


def test_the_protocols_are_met_by_the_package_and_by_small_classes():
    mpc = ShapeMPC(Sinusoid(), horizon=0.3)
    assert isinstance(mpc, Controller) and isinstance(HoldStill(), Controller)
    plant = Drifter()
    plant.reset(np.zeros(8))
    assert isinstance(KinematicPlant(6, 0.1, CURRENT), Plant) and isinstance(plant, Plant)
    for est in (KnownCurrent(CURRENT), StochasticCurrent(CURRENT), UnknownCurrent(CURRENT),
                RecordingEstimator()):
        assert isinstance(est, Estimator)


def test_one_step_measures_estimates_solves_applies_and_steps_the_plant():
    ctrl, plant, est = HoldStill(), Drifter(), RecordingEstimator()
    q0 = np.arange(8.0)
    loop = ClosedLoop(ctrl, plant, est, q0)
    assert ctrl.resets == 1 and loop.k == 0 and loop.t == 0.0
    s = loop.step()
    assert isinstance(s, Sample) and (s.k, s.t) == (0, 0.0)
    np.testing.assert_array_equal(s.q, q0)
    np.testing.assert_array_equal(s.measurement, q0 + 1.0)                # the sensors
    q_seen, v_seen = ctrl.calls[0]
    np.testing.assert_allclose(q_seen, q0 + 1.0 + np.r_[0.01, 0, np.zeros(6)])   # estimator's
    np.testing.assert_array_equal(v_seen, [0.3, -0.1])
    np.testing.assert_array_equal(s.u, s.plan.u[0])
    np.testing.assert_allclose(s.q_next, q0 + 0.5 * (s.u + 0.2))           # the plant's own law
    np.testing.assert_array_equal(loop.state, s.q_next)
    assert plant.last_plan is s.plan
    np.testing.assert_array_equal(est.applied_inputs[0], s.u)
    assert s.failure is None and s.solve_time == 1e-3 and s.iterations == 2
    assert 0 <= s.call_time <= s.wall_time
    s2 = loop.step()
    assert (s2.k, s2.t) == (1, 0.5) and est.times == [0.0, 0.5]


def test_a_failed_solve_applies_the_last_plans_next_inputs_and_is_recorded():
    ctrl = HoldStill(fail_at={1, 2, 3, 4})
    loop = ClosedLoop(ctrl, Drifter(), RecordingEstimator(), np.zeros(8))
    samples = loop.run(6)
    first = samples[0].plan
    assert [s.failure is None for s in samples] == [True, False, False, False, False, True]
    assert "planned failure at call 1" in str(samples[1].failure)
    np.testing.assert_array_equal(samples[1].u, first.u[1])        # one sample after the plan
    np.testing.assert_array_equal(samples[2].u, first.u[2])
    np.testing.assert_array_equal(samples[3].u, first.u[2])        # the plan ran out: its last
    assert np.isnan(samples[1].solve_time) and samples[1].iterations == -1
    assert loop.last_plan is samples[5].plan


def test_without_any_plan_the_input_is_zero():
    assert np.array_equal(input_after_failure(None, 3, 6), np.zeros(6))
    loop = ClosedLoop(HoldStill(fail_at={0}), Drifter(), RecordingEstimator(), np.zeros(8))
    assert np.array_equal(loop.step().u, np.zeros(8))


def test_errors_that_are_not_solve_failures_propagate_unless_listed():
    class Broken(HoldStill):
        def solve(self, q, current):
            raise KeyError("bug")

    with pytest.raises(KeyError):
        ClosedLoop(Broken(), Drifter(), RecordingEstimator(), np.zeros(8)).step()
    loop = ClosedLoop(Broken(), Drifter(), RecordingEstimator(), np.zeros(8),
                      failures=(KeyError,))
    assert isinstance(loop.step().failure, KeyError)


def test_run_calls_observers_and_progress_and_reset_starts_again():
    seen, progress = [], []
    ctrl = HoldStill()
    loop = ClosedLoop(ctrl, Drifter(), RecordingEstimator(), np.zeros(8))
    samples = loop.run(3, observers=[seen.append], progress=lambda d, t: progress.append((d, t)))
    assert seen == samples and progress == [(1, 3), (2, 3), (3, 3)]
    loop.reset(np.ones(8))
    assert loop.k == 0 and ctrl.resets == 2 and np.array_equal(loop.state, np.ones(8))


def test_simulate_is_the_loop_with_the_kinematic_plant():
    """``simulate`` and a hand-built ClosedLoop give the same states, to the last bit."""
    mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    result = simulate(mpc, duration=1.0, estimate="stochastic", seed=4)
    loop = ClosedLoop(mpc, KinematicPlant(6, 0.1, CURRENT),
                      make_estimator("stochastic", CURRENT, seed=4), Q0)
    samples = loop.run(10)
    np.testing.assert_array_equal(result.q[1:], [s.q_next for s in samples])
    np.testing.assert_array_equal(result.estimates, [s.current_estimate for s in samples])


def test_the_kinematic_plant_integrates_the_true_current():
    plant = KinematicPlant(6, 0.1, CURRENT)
    plant.reset(Q0)
    u = np.r_[0.2, -0.1, 0.05 * np.ones(6)]
    q1 = plant.step(u)
    np.testing.assert_allclose(q1, rk4_step(kinematic_model, Q0, u, 0.1, CURRENT))
    np.testing.assert_allclose(q1, Q0 + 0.1 * (u + np.r_[CURRENT, np.zeros(6)]), atol=1e-15)
    assert plant.measure() is not plant.state and np.array_equal(plant.measure(), q1)
    with pytest.raises(ValueError, match="q0 must have length n_links \\+ 2 = 8"):
        plant.reset(np.zeros(3))
    with pytest.raises(ValueError, match="current must be \\(V_cx, V_cy\\)"):
        KinematicPlant(6, 0.1, (1.0, 2.0, 3.0))


def test_the_papers_estimators():
    y = np.arange(8.0)
    assert set(ESTIMATORS) == {"known", "stochastic", "unknown", "kalman"}
    q, v = KnownCurrent(CURRENT).estimate(0.0, y)
    assert q is y and np.array_equal(v, CURRENT)
    assert np.array_equal(UnknownCurrent(CURRENT).estimate(0.0, y)[1], [0.0, 0.0])
    est = StochasticCurrent(CURRENT, seed=3)
    draws = np.array([est.estimate(0.1 * k, y)[1] for k in range(4000)])
    assert np.allclose(draws.mean(axis=0), CURRENT, atol=4 * STOCHASTIC_STD / np.sqrt(4000))
    assert np.allclose(draws.std(axis=0), STOCHASTIC_STD, rtol=0.05)
    est.reset(None)                                    # the same seed: the same draws again
    np.testing.assert_array_equal(est.estimate(0.0, y)[1], draws[0])
    with pytest.raises(ValueError, match="estimate must be one of"):
        make_estimator("kalman?", CURRENT)


def test_lockstep_interleaves_the_loops():
    order = []
    loops = [ClosedLoop(HoldStill(), Drifter(), RecordingEstimator(), np.zeros(8))
             for _ in range(2)]
    out = run_lockstep(loops, 3, observers=[lambda i, s: order.append((i, s.k))])
    assert order == [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2), (1, 2)]
    assert [len(o) for o in out] == [3, 3]
    with pytest.raises(TypeError, match="non-empty list of ClosedLoop"):
        run_lockstep([], 2)


def test_the_loop_refuses_what_is_not_a_controller_plant_or_estimator():
    with pytest.raises(TypeError, match="controller must implement the Controller protocol.*"
                                        "without reset, solve"):
        ClosedLoop(object(), Drifter(), RecordingEstimator(), np.zeros(8))
    with pytest.raises(TypeError, match="plant must implement the Plant protocol"):
        ClosedLoop(HoldStill(), object(), RecordingEstimator(), np.zeros(8))
    with pytest.raises(TypeError, match="estimator must implement the Estimator protocol"):
        ClosedLoop(HoldStill(), Drifter(), object(), np.zeros(8))
    loop = ClosedLoop(HoldStill(), Drifter(), RecordingEstimator(), np.zeros(8))
    with pytest.raises(ValueError, match="steps must be an integer >= 1"):
        loop.run(0)


def test_simulate_accepts_an_estimator_object():
    mpc = ShapeMPC(Sinusoid(), horizon=0.3)
    a = simulate(mpc, duration=0.5, estimate=UnknownCurrent())
    b = simulate(mpc, duration=0.5, estimate="unknown")
    np.testing.assert_array_equal(a.q, b.q)
    assert a.info["estimate"] == "UnknownCurrent" and b.info["estimate"] == "unknown"
    with pytest.raises(ValueError, match="estimate must be one of"):
        simulate(mpc, duration=0.5, estimate=42)


class CovarianceEstimator(RecordingEstimator):
    """A recording estimator that also reports a covariance (as a filter does), and the state
    it was reset to."""

    covariance = [[1, 0], [0, 2]]                  # integers: the loop records floats

    def reset(self, q0):
        super().reset(q0)
        self.reset_to = None if q0 is None else np.array(q0)


def test_a_sample_records_the_estimate_the_covariance_and_consistent_times():
    est = CovarianceEstimator()
    loop = ClosedLoop(HoldStill(fail_at={1}), Drifter(), est, np.arange(8.0))
    np.testing.assert_array_equal(est.reset_to, np.arange(8.0))     # the plant's start
    for _ in range(2):                                  # a successful step, then a failed one
        before = time.perf_counter()
        s = loop.step()
        elapsed = time.perf_counter() - before
        np.testing.assert_array_equal(s.current_estimate, [0.3, -0.1])
        assert 0.0 <= s.call_time <= s.wall_time <= elapsed
        assert s.covariance.dtype == float
        np.testing.assert_array_equal(s.covariance, [[1.0, 0.0], [0.0, 2.0]])
    assert s.failure is not None
    assert ClosedLoop(HoldStill(), Drifter(), RecordingEstimator(),
                      np.zeros(8)).step().covariance is None


def test_the_protocol_refusal_names_every_member_and_the_type():
    with pytest.raises(TypeError, match=r"^estimator must implement the Estimator protocol of "
                                        r"snaketutor\.loop \(reset, estimate, applied\), got "
                                        r"Drifter without estimate, applied$"):
        ClosedLoop(HoldStill(), Drifter(), Drifter(), np.zeros(8))


def test_run_and_lockstep_refuse_a_progress_that_is_not_callable_before_any_step():
    loop = ClosedLoop(HoldStill(), Drifter(), RecordingEstimator(), np.zeros(8))
    message = r"^progress must be None or a callable progress\(done, total\), got 42 \(int\)$"
    with pytest.raises(TypeError, match=message):
        loop.run(2, progress=42)
    with pytest.raises(TypeError, match=message):
        run_lockstep([loop], 2, progress=42)
    assert loop.k == 0


def test_lockstep_returns_each_loops_samples_and_reports_progress_per_round():
    loops = [ClosedLoop(HoldStill(), Drifter(), RecordingEstimator(), np.zeros(8))
             for _ in range(2)]
    seen, progress = [[], []], []
    out = run_lockstep(loops, 3, observers=[lambda i, s: seen[i].append(s)],
                       progress=lambda done, total: progress.append((done, total)))
    assert progress == [(1, 3), (2, 3), (3, 3)]
    assert out == seen and all(isinstance(s, Sample) for s in out[0] + out[1])
    assert [s.k for s in out[1]] == [0, 1, 2] and [loop.k for loop in loops] == [3, 3]
    assert len(run_lockstep(loops, 1)[0]) == 1                     # one round is allowed
    for steps, error, match in [(0, ValueError, "^steps must be an integer >= 1, got 0$"),
                                (2.0, TypeError, "^steps must be an integer, got 2.0")]:
        with pytest.raises(error, match=match):
            run_lockstep(loops, steps)
    with pytest.raises(TypeError, match="^loops must be a non-empty list of ClosedLoop "
                                        "objects$"):
        run_lockstep([loops[0], "loop"], 2)


class NoisyRecorder:
    """An estimator registered by name whose constructor takes the sensor's sigma."""

    def __init__(self, current, seed=0, measurement_noise=0.0):
        self.args = (current, seed, measurement_noise)

    def reset(self, q0):
        pass

    def estimate(self, t, measurement):
        return measurement, np.zeros(2)

    def applied(self, u):
        pass


class SeededRecorder(NoisyRecorder):
    def __init__(self, current, seed=0):
        self.args = (current, seed)


def test_make_estimator_hands_on_the_current_the_seed_and_the_sensors_sigma(monkeypatch):
    monkeypatch.setitem(ESTIMATORS, "noisy", NoisyRecorder)       # the registry's own use
    monkeypatch.setitem(ESTIMATORS, "seeded", SeededRecorder)
    assert make_estimator("noisy", CURRENT, seed=5, measurement_noise=0.02).args == (
        CURRENT, 5, 0.02)
    assert make_estimator("seeded", CURRENT, seed=7).args == (CURRENT, 7)
    assert make_estimator("seeded", CURRENT).args == (CURRENT, 0)   # the default seed
    y = np.zeros(8)
    default = make_estimator("stochastic", CURRENT)
    np.testing.assert_array_equal(default.estimate(0.0, y)[1],
                                  np.random.default_rng(0).normal(CURRENT, STOCHASTIC_STD))
    for bad, error, match in [(-0.01, ValueError, "^measurement_noise must be >= 0"),
                              ("0.1", TypeError, "^measurement_noise must be a real number")]:
        with pytest.raises(error, match=match):
            make_estimator("known", CURRENT, measurement_noise=bad)
    with pytest.raises(ValueError, match="^seed must be an integer >= 0, got -1$"):
        make_estimator("kalman", CURRENT, seed=-1)


def test_the_stochastic_estimate_is_seeded_by_default_and_follows_a_profile():
    from snaketutor.currents import StepCurrent

    y = np.zeros(8)
    est = StochasticCurrent(CURRENT)                        # seed 0 by default
    np.testing.assert_array_equal(est.estimate(0.0, y)[1],
                                  np.random.default_rng(0).normal(CURRENT, STOCHASTIC_STD))
    step = StochasticCurrent(StepCurrent(1.0, (0.25, -0.2)), std=0.0)
    np.testing.assert_array_equal(step.estimate(0.5, y)[1], CURRENT)
    np.testing.assert_array_equal(step.estimate(1.5, y)[1], [0.25, -0.2])
    for kwargs, error, match in [
            (dict(seed=-1), ValueError, "^seed must be an integer >= 0, got -1$"),
            (dict(seed=1.5), TypeError, "^seed must be an integer, got 1.5"),
            (dict(std=-0.1), ValueError, "^std must be >= 0, got -0.1$"),
            (dict(std="0.04"), TypeError, "^std must be a real number")]:
        with pytest.raises(error, match=match):
            StochasticCurrent(CURRENT, **kwargs)


@pytest.mark.parametrize("cls", [KnownCurrent, StochasticCurrent, UnknownCurrent])
def test_every_estimator_names_a_bad_current(cls):
    with pytest.raises(ValueError, match=r"^current must be \(V_cx, V_cy\) in m/s, got shape "
                                         r"\(3,\)$"):
        cls((1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match=r"^current\(t\) must return a finite pair"):
        cls(lambda t: (np.nan, 0.0))


# ---- the kinematic plant, member by member

def test_the_kinematic_plant_reads_as_built_and_starts_at_rest_at_zero():
    plant = KinematicPlant(4, 0.25, (0.1, -0.3))
    assert (plant.n_links, plant.dt, plant.measurement_noise, plant.seed) == (4, 0.25, 0.0, 0)
    np.testing.assert_array_equal(plant.current, [0.1, -0.3])
    assert plant.t == 0.0 and np.array_equal(plant.state, np.zeros(6))   # before any reset
    np.testing.assert_array_equal(plant.measure(), np.zeros(6))           # exact by default
    q0 = np.arange(6.0)
    plant.reset(q0)
    q0[0] = 99.0                                   # the plant keeps its own copy
    np.testing.assert_array_equal(plant.state, np.arange(6.0))
    for k in range(1, 4):
        plant.step(np.zeros(6))
        assert plant.t == k * 0.25
    plant.reset(np.zeros(6))
    assert plant.t == 0.0
    truth = plant.true_current()
    truth[0] = 5.0                                 # a copy, not the plant's current
    np.testing.assert_array_equal(plant.true_current(3.0), [0.1, -0.3])


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(n_links=1), ValueError, "n_links must be an integer >= 2, got 1$"),
    (dict(n_links=6.0), TypeError, "n_links must be an integer"),
    (dict(dt=0.0), ValueError, "dt must be > 0, got 0.0$"),
    (dict(dt=-0.1), ValueError, "dt must be > 0"),
    (dict(current=(1.0, 2.0, 3.0)), ValueError, r"current must be \(V_cx, V_cy\)"),
    (dict(current=lambda t: (1.0,)), ValueError, r"current\(t\) must return a pair"),
    (dict(measurement_noise=-0.01), ValueError, "measurement_noise must be >= 0"),
    (dict(measurement_noise="1cm"), TypeError, "measurement_noise must be a real number"),
    (dict(seed=-1), ValueError, "seed must be an integer >= 0, got -1$"),
    (dict(seed=0.5), TypeError, "seed must be an integer"),
])
def test_the_kinematic_plant_refuses_bad_settings_by_name(kwargs, error, match):
    with pytest.raises(error, match="^" + match):
        KinematicPlant(**{"n_links": 6, "dt": 0.1, "current": CURRENT, **kwargs})


def test_the_plants_noise_is_its_own_seeded_stream_on_p_only():
    from snaketutor.plants import NOISE_STREAM

    q0 = np.r_[0.3, -0.4, 0.1 * np.arange(6)]
    plant = KinematicPlant(6, 0.1, CURRENT, measurement_noise=0.02, seed=7)
    before = plant.measure()                       # seeded from the start, reset or not
    plant.reset(q0)
    rng = np.random.default_rng((7, NOISE_STREAM))
    for _ in range(3):
        y = plant.measure()
        np.testing.assert_array_equal(y[:2], q0[:2] + rng.normal(0.0, 0.02, 2))
        np.testing.assert_array_equal(y[2:], q0[2:])
    np.testing.assert_array_equal(before[:2], np.random.default_rng((7, NOISE_STREAM)).normal(
        0.0, 0.02, 2))
    assert plant.measure() is not plant.state


def test_a_time_varying_current_is_integrated_exactly_for_cubics():
    """q(t + delta) = q + delta u + int V_c dt, the integral by two Gauss nodes: exact for
    a current cubic in t, and the current is evaluated at the plant's own time."""
    a, b, c, d = np.array([0.1, -0.2]), np.array([0.3, 0.05]), np.array([-0.4, 0.2]), \
        np.array([0.25, -0.1])

    def cubic(t):
        return a + b * t + c * t ** 2 + d * t ** 3

    def integral(t0, t1):
        return sum(k * (t1 ** (n + 1) - t0 ** (n + 1)) / (n + 1)
                   for n, k in enumerate((a, b, c, d)))

    plant = KinematicPlant(2, 0.5, cubic)
    q = np.array([1.0, 2.0, 0.3, -0.1])
    plant.reset(q)
    u = np.array([0.2, -0.1, 0.05, 0.4])
    for k in range(3):
        t0 = 0.5 * k
        q = q + 0.5 * u + np.r_[integral(t0, t0 + 0.5), 0.0, 0.0]
        np.testing.assert_allclose(plant.step(u), q, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(plant.true_current(), cubic(t0 + 0.5), rtol=1e-15)
    np.testing.assert_allclose(plant.true_current(0.2), cubic(0.2), rtol=1e-15)
    for bad, match in [(np.zeros(3), r"^u must have length n_links \+ 2 = 4, got shape "
                                     r"\(3,\)$"),
                       ([np.nan] * 4, "^u must contain only finite")]:
        with pytest.raises(ValueError, match=match):
            plant.step(bad)


def test_the_loop_knows_only_its_protocols_and_its_failure_type():
    import ast
    import inspect as inspect_

    import snaketutor.loop as loop_module
    from snaketutor.loop import ControllerError

    assert issubclass(MPCSolveError, ControllerError)
    tree = ast.parse(inspect_.getsource(loop_module))
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert not any(m and m.lstrip(".").split(".")[0] in {"mpc", "plants", "simulation",
                                                         "estimators", "solvers"}
                   for m in imported), imported


def test_the_loop_sizes_its_inputs_by_the_plant_and_reads_plans_through_the_protocol():
    from snaketutor.loop import Plan, ReferencePlan

    class Wide(Drifter):                             # a plant whose input is not q's rate
        nu = 3

        def step(self, u, plan=None):
            assert np.shape(u) == (3,)
            self._q = self._q + self.dt * np.sum(u)
            return self._q

    class ThreeInputs(HoldStill):
        def solve(self, q, current):
            if len(self.calls) >= 1:
                self.calls.append(None)
                raise MPCSolveError("no plan")
            self.calls.append(None)
            return ListPlan(np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]))

    loop = ClosedLoop(ThreeInputs(), Wide(), RecordingEstimator(), np.zeros(5))
    samples = loop.run(3)
    np.testing.assert_array_equal([s.u for s in samples], [[1, 2, 3], [4, 5, 6], [4, 5, 6]])
    loop = ClosedLoop(HoldStill(fail_at={0}), Wide(), RecordingEstimator(), np.zeros(5))
    np.testing.assert_array_equal(loop.step().u, np.zeros(3))      # no plan: nu zeros
    assert isinstance(ListPlan(np.zeros((2, 3))), Plan)
    assert not isinstance(ListPlan(np.zeros((2, 3))), ReferencePlan)
    mpc = ShapeMPC(Sinusoid(), horizon=0.3)
    plan = mpc.solve(Q0, CURRENT)
    assert isinstance(plan, ReferencePlan)
    assert plan.u0 is not None and np.array_equal(plan.u0, plan.u[0])
    np.testing.assert_array_equal(plan.input_at(1), plan.u[1])
    np.testing.assert_array_equal(plan.input_at(99), plan.u[-1])
    np.testing.assert_array_equal(plan.state_at(1), plan.q[1])
    with pytest.raises(ValueError, match="k must be an integer >= 0"):
        plan.input_at(-1)
    with pytest.raises(TypeError, match="last_plan must be None or a Plan"):
        input_after_failure(object(), 1, 8)
    with pytest.raises(ValueError, match=r"nu = 8, but last_plan.input_at\(1\) is a ndarray "
                                         r"of shape \(3,\)"):
        input_after_failure(ListPlan(np.zeros((2, 3))), 1, 8)

    class NoPlan(HoldStill):
        def solve(self, q, current):
            return {"u": np.zeros((2, 8))}

    with pytest.raises(TypeError, match="controller.solve must return a Plan"):
        ClosedLoop(NoPlan(), Drifter(), RecordingEstimator(), np.zeros(8)).step()


def test_the_plant_registry_builds_the_named_plants_and_takes_new_ones():
    from snaketutor.plants import PLANTS, DynamicPlant, PlantRegistry

    assert tuple(PLANTS) == ("kinematic", "dynamic") and len(PLANTS) == 2
    assert PLANTS["kinematic"].kinematic and not PLANTS["dynamic"].kinematic
    scenario = {"n_links": 6, "half_length": 0.2, "dt": 0.1, "current": CURRENT}
    plant = PLANTS.build("kinematic", **scenario, measurement_noise=0.01, seed=4)
    assert isinstance(plant, KinematicPlant) and (plant.nu, plant.seed) == (8, 4)
    assert plant.measurement_noise == 0.01
    assert isinstance(PLANTS.build("dynamic", **scenario), DynamicPlant)
    with pytest.raises(ValueError, match=r"plant must be one of \('kinematic', 'dynamic'\) or "
                                         r"a Plant object, got 'rigid'"):
        PLANTS.build("rigid", **scenario)
    with pytest.raises(ValueError, match="plant='dynamic' measures its configuration exactly"):
        PLANTS.build("dynamic", **scenario, measurement_noise=0.01)
    with pytest.raises(KeyError, match="no plant named 'rigid'"):
        PLANTS["rigid"]
    mine = PlantRegistry()
    mine.register("drifter", lambda **scenario: Drifter(), "u dt plus a drift")
    assert isinstance(mine.build("drifter", **scenario), Drifter)
    with pytest.raises(ValueError, match="registered already"):
        mine.register("drifter", lambda **scenario: Drifter(), "again")
    with pytest.raises(TypeError, match="factory must be a function"):
        mine.register("other", Drifter, "a class")
    mpc = ShapeMPC(Sinusoid(), horizon=0.3)
    with pytest.raises(ValueError, match="plant must be one of"):
        simulate(mpc, duration=0.2, plant="rigid")
    wrong = KinematicPlant(5, 0.1, CURRENT)
    with pytest.raises(ValueError, match=r"plant.nu must be the controller's input size"):
        simulate(mpc, duration=0.2, plant=wrong)


def test_the_recorders_collect_what_the_samples_say():
    from snaketutor.recorders import FailureWarner, StepRecorder, TrajectoryRecorder

    loop = ClosedLoop(HoldStill(fail_at={1}), Drifter(), CovarianceEstimator(), np.arange(8.0))
    record = TrajectoryRecorder(loop.state.copy(), lambda t: (0.1 * t, -0.2))
    with pytest.warns(RuntimeWarning, match=r"t = 0.50 s: planned failure at call 1; applying "
                                            r"the previous plan's next input"):
        samples = loop.run(3, observers=[FailureWarner(), record])
    assert record.samples == 3
    np.testing.assert_array_equal(record.q, np.vstack([np.arange(8.0)]
                                                      + [s.q_next for s in samples]))
    np.testing.assert_array_equal(record.u, [s.u for s in samples])
    np.testing.assert_array_equal(record.current_estimates, np.tile([0.3, -0.1], (3, 1)))
    np.testing.assert_array_equal(record.iterations, [2, -1, 2])
    assert np.isnan(record.solve_times[1]) and record.solve_times[0] == 1e-3
    assert record.failures == [(1, "planned failure at call 1")]
    np.testing.assert_array_equal(record.measurements, [s.measurement[:2] for s in samples])
    np.testing.assert_allclose(record.position_estimates - record.measurements, [[0.01, 0]] * 3)
    np.testing.assert_allclose(record.true_currents, [[0.0, -0.2], [0.05, -0.2], [0.1, -0.2]])
    assert np.all(np.isnan(record.covariances))      # a (2, 2) covariance is not p and V_c's
    with pytest.raises(TypeError, match="plant must be a TrackingPlant"):
        StepRecorder(KinematicPlant(6, 0.1, CURRENT))
    with pytest.raises(TypeError, match="sample must be a Sample"):
        record("not a sample")


# --- refusals word for word, and the covariance handed only to a controller that asks ---

class CallableList(list):
    """An iterable that is also callable: a function by mistake, not a list of observers."""

    def __call__(self, sample):
        return None


def _loop():
    return ClosedLoop(HoldStill(), Drifter(), RecordingEstimator(), np.zeros(8))


@pytest.mark.parametrize("observers, kind", [
    ("observe", "str"), (print, "builtin_function_or_method"), (5, "int"),
    (CallableList(), "CallableList")])
def test_observers_must_be_a_list_of_callables_in_run_and_in_lockstep(observers, kind):
    loop = _loop()
    with pytest.raises(TypeError, match=r"^observers must be a list of callables "
                                        r"observe\(sample\), got " + kind + "$"):
        loop.run(1, observers=observers)
    with pytest.raises(TypeError, match=r"^observers must be a list of callables "
                                        r"observe\(i, sample\), got " + kind + "$"):
        run_lockstep([loop], 1, observers=observers)
    with pytest.raises(TypeError, match=r"^observers\[1\] must be a callable "
                                        r"observe\(sample\), taking 1 positional argument; "):
        loop.run(1, observers=[lambda s: None, lambda: None])
    with pytest.raises(TypeError, match=r"^observers\[0\] must be a callable "
                                        r"observe\(i, sample\), taking 2 positional arguments; "):
        run_lockstep([loop], 1, observers=[lambda s: None])
    assert loop.k == 0                                   # refused before any step


def test_steps_beyond_the_sample_limit_are_named_in_run_and_in_lockstep():
    import dataclasses

    from snaketutor.limits import active_limits, override

    loop = _loop()
    beyond = r"^steps = 3 is beyond the limit max_samples = 2 "
    with override(dataclasses.replace(active_limits(), max_samples=2)):
        with pytest.raises(ValueError, match=beyond):
            loop.run(3)
        with pytest.raises(ValueError, match=beyond):
            run_lockstep([loop], 3)
        assert len(loop.run(2)) == 2                     # at the limit: allowed


@pytest.mark.parametrize("loops, kind", [("ab", "str"), (5, "int")])
def test_lockstep_names_loops_that_are_not_a_list(loops, kind):
    with pytest.raises(TypeError, match=r"^loops must be a non-empty list of ClosedLoop "
                                        r"objects, got " + kind + "$"):
        run_lockstep(loops, 1)


def test_the_input_after_a_failure_refuses_bad_arguments_by_name_and_takes_the_edges():
    plan = ListPlan([np.r_[1.0], np.r_[2.0]])             # inputs of size nu = 1
    np.testing.assert_array_equal(input_after_failure(plan, 0, 1), [1.0])    # since = 0
    np.testing.assert_array_equal(input_after_failure(plan, 5, 1), [2.0])    # runs out
    np.testing.assert_array_equal(input_after_failure(None, 0, 1), [0.0])
    with pytest.raises(ValueError, match=r"^since must be an integer >= 0, got -1$"):
        input_after_failure(plan, -1, 1)
    with pytest.raises(ValueError, match=r"^nu must be an integer >= 1, got 0$"):
        input_after_failure(None, 0, 0)
    for bad, kind in [(ListPlan, "type"), (3, "int")]:
        with pytest.raises(TypeError, match=r"^last_plan must be None or a Plan \(u0, input_at, "
                                            r"solve_time, iterations; e\.g\. an MPCPlan\), got "
                                            + kind + "$"):
            input_after_failure(bad, 1, 1)


def test_the_loop_refuses_a_class_for_an_instance_and_a_solve_that_returns_no_plan():
    with pytest.raises(TypeError, match=r"^controller must be an object with the Controller "
                                        r"protocol of snaketutor\.loop, got the class "
                                        r"HoldStill itself: pass an instance, e\.g\. "
                                        r"HoldStill\(\.\.\.\)$"):
        ClosedLoop(HoldStill, Drifter(), RecordingEstimator(), np.zeros(8))

    class Returns(HoldStill):
        def __init__(self, value):
            super().__init__()
            self.value = value

        def solve(self, q, current):
            return self.value

    for value, kind in [(ListPlan, "type"), (None, "NoneType")]:
        loop = ClosedLoop(Returns(value), Drifter(), RecordingEstimator(), np.zeros(8))
        with pytest.raises(TypeError, match=r"^controller\.solve must return a Plan \(u0, "
                                            r"input_at, solve_time, iterations\) of "
                                            r"snaketutor\.loop, got " + kind + "$"):
            loop.step()


class AsksCovariance(HoldStill):
    """A controller that takes the estimator's covariance when it says so."""

    def __init__(self, uses):
        super().__init__()
        self.uses_covariance, self.covariances = uses, []

    def solve(self, q, current, *, covariance="not given"):
        self.covariances.append(covariance)
        return super().solve(q, current)


def test_the_covariance_goes_only_to_a_controller_that_uses_it_and_only_when_there_is_one():
    asks = AsksCovariance(True)
    loop = ClosedLoop(asks, Drifter(), CovarianceEstimator(), np.zeros(8))
    assert loop.hands_covariance is True
    loop.step()
    np.testing.assert_array_equal(asks.covariances[-1], [[1, 0], [0, 2]])
    quiet = AsksCovariance(False)            # has the keyword, does not ask for it
    loop = ClosedLoop(quiet, Drifter(), CovarianceEstimator(), np.zeros(8))
    assert loop.hands_covariance is False
    loop.step()
    assert quiet.covariances == ["not given"]
    no_filter = AsksCovariance(True)         # asks, but the estimator has no covariance
    ClosedLoop(no_filter, Drifter(), RecordingEstimator(), np.zeros(8)).step()
    assert no_filter.covariances == ["not given"]
    assert ClosedLoop(HoldStill(), Drifter(), CovarianceEstimator(),
                      np.zeros(8)).hands_covariance is False
