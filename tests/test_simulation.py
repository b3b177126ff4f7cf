"""Tests of the closed loop (Section 4): constraints, reproducibility, other paths, saving,
the metrics of Table 1 and what happens when a solve fails.

Short horizons and durations are used wherever the property does not need the paper's
setting; the constraint test runs the paper's setting itself (T = 2 s, 15 s).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import zipfile

import numpy as np
import pytest

import snaketutor
from snaketutor.kinematics import link_positions
from snaketutor.model import kinematic_model, rk4_step
from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.paths import Circle, Line, Sinusoid
from snaketutor.results import SimulationResult
from snaketutor.scenario import PAPER_CURRENT, STOCHASTIC_STD, paper_initial_state
from snaketutor.simulation import ACTIVE_TOLERANCE, closed_loop_metrics, simulate

# ipopt relaxes every bound by bound_relax_factor * max(1, |bound|) = 1e-8 (its default) and
# stops at tol = 1e-8 (SolverOptions.tol): a "satisfied" limit may be exceeded by ~1e-8.
SOLVER_SLACK = 2e-8

ARRAYS = ("t", "q", "u", "link_errors", "joint_angles", "estimates", "iterations")


@pytest.fixture(scope="module")
def paper_run():
    """The paper's main closed loop: T = 2 s, delta = 0.1 s, known current, 15 s."""
    return simulate(ShapeMPC(Sinusoid()))


@pytest.fixture(scope="module")
def short_run():
    return simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=2.0)


# ------------------------------------------------------------------------ constraints


def test_constraints_hold_over_the_paper_closed_loop(paper_run):
    r, s = paper_run, paper_run.info["settings"]
    assert r.failures == []
    assert r.metrics["max_joint_violation"] <= SOLVER_SLACK
    assert r.metrics["max_input_violation"] <= SOLVER_SLACK
    # the constraints are exercised, not vacuous: the joint limit is active at some samples
    # and the link-angle rates saturate at some samples (Section 4: "active, but not violated")
    assert r.metrics["active_constraints"] > 0
    assert np.abs(r.u[:, 2:]).max() == pytest.approx(s["angular_rate_limit"], abs=1e-6)
    assert np.all(np.abs(r.joint_angles) <= s["joint_limit"] + SOLVER_SLACK)
    assert np.all(np.abs(r.u[:, :2]) <= s["linear_rate_limit"] + SOLVER_SLACK)


def test_joint_limits_hold_with_the_current_unknown():
    # The current enters p only (3): the angles evolve exactly as the MPC predicts even when
    # its estimate is wrong, so (11c) holds in closed loop whatever the estimate.
    r = simulate(ShapeMPC(Sinusoid(), horizon=1.0), duration=6.0, estimate="unknown")
    s = r.info["settings"]
    assert np.all(np.abs(r.joint_angles) <= s["joint_limit"] + SOLVER_SLACK)
    assert np.array_equal(r.estimates, np.zeros_like(r.estimates))


def test_plant_is_rk4_of_the_true_current(short_run):
    r = short_run
    current = np.asarray(r.info["current"])
    for k in range(len(r.u)):
        np.testing.assert_array_equal(r.q[k + 1], rk4_step(kinematic_model, r.q[k], r.u[k],
                                                           0.1, current))
    # for (3) with the input held, RK4 is exact: q_{k+1} = q_k + delta (u_k + V_c,gen)
    qdot = kinematic_model(r.q[:-1], r.u, current)
    np.testing.assert_allclose(np.diff(r.q, axis=0), 0.1 * qdot, atol=1e-14)


def test_known_estimate_is_the_true_current(short_run):
    assert np.array_equal(short_run.estimates, np.tile(PAPER_CURRENT, (20, 1)))


# ------------------------------------------------------------------------ reproducibility


def test_stochastic_run_is_reproducible_bit_for_bit():
    def run(seed):
        return simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=2.0,
                        estimate="stochastic", seed=seed)

    a, b, c = run(3), run(3), run(4)
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.metrics["avg_link_error"] == b.metrics["avg_link_error"]
    assert not np.array_equal(a.estimates, c.estimates)
    assert not np.array_equal(a.q, c.q)
    # the estimate is drawn afresh at every step from default_rng(seed): V_c + N(0, 0.04^2 I)
    expected = np.random.default_rng(3).normal(PAPER_CURRENT, STOCHASTIC_STD, size=(20, 2))
    np.testing.assert_array_equal(a.estimates, expected)


def test_a_shorter_run_is_the_start_of_a_longer_one():
    long = simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=3.0)
    short = simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=1.5)
    np.testing.assert_array_equal(long.q[:16], short.q)
    np.testing.assert_array_equal(long.u[:15], short.u)


# ------------------------------------------------------------------------ other paths


def test_a_line_is_converged_to():
    r = simulate(ShapeMPC(Line(0.5), horizon=1.0), duration=10.0)
    e = np.abs(r.link_errors)
    assert r.failures == []
    assert e[0].mean() > 0.4                     # starts far from the line (0.5 on average)
    # Phi / sqrt(1 + a^2) is the distance to the line: every link centre within 2 cm at the end
    assert e[-10:].max() / math.sqrt(1.25) < 0.02
    assert e[-1].mean() < 0.02 * e[0].mean()


def test_a_circle_is_converged_to():
    path = Circle(2.0)
    r = simulate(ShapeMPC(path, horizon=1.0), duration=10.0)
    X, Y = link_positions(r.q, 0.2)
    distance = np.abs(np.hypot(X, Y) - path.radius)    # exact distance to the circle
    assert r.failures == []
    assert distance[0].mean() > 0.5
    assert distance[-20:].mean() < 0.06                 # the last 2 s: a few cm on average
    assert distance[-20:].max() < 0.12
    speed = np.hypot(*np.diff(r.q[-20:, :2], axis=0).T).mean() / 0.1
    assert speed > 0.5                                   # and it travels the circle


# ------------------------------------------------------------------------ saving


def test_save_load_round_trip(short_run, tmp_path):
    file = short_run.save(tmp_path / "run.npz")
    loaded = SimulationResult.load(file)
    for name in SimulationResult._ARRAYS:
        assert np.array_equal(getattr(loaded, name), getattr(short_run, name), equal_nan=True), name
        assert getattr(loaded, name).dtype == getattr(short_run, name).dtype
    assert loaded.failures == short_run.failures
    assert loaded.metrics == short_run.metrics
    assert loaded.info == short_run.info
    with pytest.raises(ValueError, match="filename must end in .npz"):
        short_run.save(tmp_path / "run.txt")


def test_to_json_is_strict_json_with_every_field(short_run):
    data = json.loads(short_run.to_json())
    assert set(data) == (set(SimulationResult._ARRAYS) | set(SimulationResult._ARRAYS_2)
                         | {"failures", "metrics", "info"})
    np.testing.assert_array_equal(np.array(data["q"]), short_run.q)
    assert data["metrics"]["avg_link_error"] == short_run.metrics["avg_link_error"]
    assert data["info"]["settings"]["horizon"] == 0.5


def test_to_json_writes_nan_as_null(short_run):
    r = SimulationResult(**{k: getattr(short_run, k).copy() for k in SimulationResult._ARRAYS},
                         failures=[(3, "forced")], metrics=dict(short_run.metrics),
                         info=short_run.info)
    r.solve_times[3] = np.nan
    text = r.to_json()
    assert "NaN" not in text
    data = json.loads(text)
    assert data["solve_times"][3] is None and data["failures"] == [[3, "forced"]]


# ------------------------------------------------------------------------ metrics


def test_metric_definitions_on_a_hand_made_example():
    lim = math.radians(25.0)
    e = np.array([[0.1, -0.2], [0.3, 0.0], [-0.4, 0.2]])           # 3 samples, N = 2
    phi = np.array([[lim - math.radians(0.05)],                     # within 0.1 deg: active
                    [lim - math.radians(0.2)],                      # not active
                    [-(lim + 0.01)]])                               # active, violated by 0.01
    u = np.array([[1.5, 0.0, 0.0, 0.1], [0.0, -1.0, 0.3, 0.0]])
    times = np.array([0.2, np.nan])
    m = closed_loop_metrics(e, phi, u, times, joint_limit=lim,
                            input_limits=np.array([1.0, 1.0, 0.5, 0.5]))
    assert m["avg_link_error"] == pytest.approx(1.2 / 6)            # mean |e| over 6 numbers
    assert m["rms_link_error"] == pytest.approx(math.sqrt(0.34 / 6))
    assert m["avg_solve_time"] == pytest.approx(0.2)                # failed solve (nan) left out
    assert m["active_constraints"] == 2
    assert m["max_joint_violation"] == pytest.approx(0.01)
    assert m["max_input_violation"] == pytest.approx(0.5)
    assert ACTIVE_TOLERANCE == pytest.approx(math.radians(0.1))


def test_run_metrics_follow_the_definitions(short_run):
    r = short_run
    assert r.link_errors.shape == (21, 6)                           # k = 0..K, t = 0 included
    assert r.t[0] == 0.0 and r.t[-1] == pytest.approx(2.0)
    np.testing.assert_allclose(r.link_errors, Sinusoid().phi(*link_positions(r.q, 0.2)),
                               atol=1e-14)                          # e_p = Phi(X, Y), (8a)
    assert r.metrics["avg_link_error"] == pytest.approx(np.abs(r.link_errors).mean(), rel=1e-14)
    assert r.metrics["avg_solve_time"] == pytest.approx(r.solve_times.mean(), rel=1e-14)
    band = math.radians(25.0) - ACTIVE_TOLERANCE
    assert r.metrics["active_constraints"] == int(np.sum(np.any(np.abs(r.joint_angles) >= band,
                                                                axis=1)))


# ------------------------------------------------------------------------ failures


def _failing(mpc, fail_at):
    """Wrap mpc.solve so that the solves at the samples in ``fail_at`` raise MPCSolveError."""
    plans, calls = {}, [0]
    solve = mpc.solve

    def wrapped(q, current=(0.0, 0.0)):
        k = calls[0]
        calls[0] += 1
        if k in fail_at:
            raise MPCSolveError(f"forced failure at sample {k}")
        plans[k] = solve(q, current=current)
        return plans[k]

    return wrapped, plans


def test_a_failed_solve_applies_the_previous_plans_next_input(monkeypatch):
    mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    wrapped, plans = _failing(mpc, {3, 4})
    monkeypatch.setattr(mpc, "solve", wrapped)
    with pytest.warns(RuntimeWarning, match="previous plan's next input") as record:
        r = simulate(mpc, duration=1.0)
    assert len(record) == 2
    assert "t = 0.30 s" in str(record[0].message) and "forced failure" in str(record[0].message)
    assert len(r.t) == 11 and len(r.u) == 10                     # the run went on to the end
    assert [k for k, _ in r.failures] == [3, 4] and r.metrics["failures"] == 2
    assert "forced failure at sample 3" in r.failures[0][1]
    np.testing.assert_array_equal(r.u[3], plans[2].u[1])         # the shifted previous plan
    np.testing.assert_array_equal(r.u[4], plans[2].u[2])
    np.testing.assert_array_equal(r.u[5], plans[5].u[0])         # then a fresh plan again
    assert np.isnan(r.solve_times[3]) and np.isnan(r.solve_times[4])
    assert r.iterations[3] == -1 and r.iterations[5] > 0
    assert r.metrics["avg_solve_time"] == pytest.approx(np.nanmean(r.solve_times))


def test_a_failed_plan_past_its_end_repeats_its_last_input(monkeypatch):
    mpc = ShapeMPC(Sinusoid(), horizon=0.2)                      # plans of two inputs
    wrapped, plans = _failing(mpc, {1, 2, 3})
    monkeypatch.setattr(mpc, "solve", wrapped)
    with pytest.warns(RuntimeWarning):
        r = simulate(mpc, duration=0.5)
    np.testing.assert_array_equal(r.u[1], plans[0].u[1])
    np.testing.assert_array_equal(r.u[2], plans[0].u[1])
    np.testing.assert_array_equal(r.u[3], plans[0].u[1])


def test_real_failures_before_any_plan_let_the_robot_drift():
    # With an iteration limit of 2 no solve converges: there is never a plan to fall back on,
    # so the input is zero and the robot drifts with the current, q_k = q_0 + k delta V_c,gen.
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, max_iter=2)
    with pytest.warns(RuntimeWarning, match="iteration limit"):
        r = simulate(mpc, duration=0.3)
    assert len(r.failures) == 3 and all("iteration limit" in msg for _, msg in r.failures)
    assert np.array_equal(r.u, np.zeros_like(r.u))
    drift = np.r_[PAPER_CURRENT, np.zeros(6)]
    np.testing.assert_allclose(r.q, paper_initial_state() + 0.1 * np.arange(4)[:, None] * drift,
                               atol=1e-14)
    assert math.isnan(r.metrics["avg_solve_time"])
    assert json.loads(r.to_json())["metrics"]["avg_solve_time"] is None


# ------------------------------------------------------------------------ arguments


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(mpc="not an mpc"), TypeError, "mpc must be a ShapeMPC"),
        (dict(q0=np.zeros(5)), ValueError, "q0 must have length"),
        (dict(q0=[np.nan] * 8), ValueError, "q0 must contain only finite"),
        (dict(duration=-1.0), ValueError, "duration must be > 0"),
        (dict(duration=0.25), ValueError, "duration must be a positive whole multiple of dt"),
        (dict(duration="15"), TypeError, "duration must be a real number"),
        (dict(current=(1.0, 2.0, 3.0)), ValueError, "current must be"),
        (dict(estimate="perfect"), ValueError, "estimate must be one of"),
        (dict(seed=1.5), TypeError, "seed must be an integer"),
        (dict(progress=3), TypeError, "progress must be None or a callable"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, error, match):
    args = dict(mpc=ShapeMPC(Sinusoid(), horizon=0.2), duration=0.2)
    args.update(kwargs)
    with pytest.raises(error, match=match):
        simulate(**args)


def test_progress_is_called_after_every_sample():
    calls = []
    simulate(ShapeMPC(Sinusoid(), horizon=0.2), duration=0.5,
             progress=lambda k, K: calls.append((k, K)))
    assert calls == [(k, 5) for k in range(1, 6)]


def test_simulate_is_exported_lazily():
    assert snaketutor.simulate is simulate
    with pytest.raises(AttributeError, match="no attribute"):
        snaketutor.not_a_name  # noqa: B018


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    r = simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=0.5)
    path = tmp_path_factory.mktemp("saved") / "run.npz"
    r.save(path)
    return r, path


def _resave(path, out, **changes):
    """A copy of the saved file at ``out`` with some of its entries replaced, its checksums
    written again as the format documents them (so that the field checks are reached)."""
    with np.load(path, allow_pickle=False) as data:
        entries = {k: data[k] for k in data.files if k != "checksums"}
    meta = json.loads(str(entries["meta"]))
    for key, value in changes.items():
        if key.startswith("meta_"):
            meta[key[5:]] = value
        elif value is None:
            del entries[key]
        else:
            entries[key] = value
    entries["meta"] = np.array(json.dumps(meta))
    members = {}
    for name, value in entries.items():
        buf = io.BytesIO()
        np.lib.format.write_array(buf, np.asanyarray(value))
        members[f"{name}.npy"] = buf.getvalue()
    digests = {name: hashlib.sha256(data).hexdigest() for name, data in members.items()}
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.array(json.dumps({"sha256": digests})))
    members["checksums.npy"] = buf.getvalue()
    with zipfile.ZipFile(out, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return out


@pytest.mark.parametrize("changes, match", [
    (dict(q=np.zeros((3, 8))), "field 'q' must have shape"),
    (dict(u=np.zeros((5, 7))), "field 'u' must have shape \\(5, 8\\)"),
    (dict(link_errors=np.full((6, 6), np.nan)), "field 'link_errors' must contain only finite"),
    (dict(estimates=np.array([["a", "b"]] * 5)), "field 'estimates' must be numbers"),
    (dict(solve_times=np.full(5, np.inf)), "field 'solve_times' must be >= 0"),
    (dict(t=None), "not a saved SimulationResult \\(no t\\)"),
    (dict(meta_failures="oops"), "field 'failures' must be a list"),
    (dict(meta_failures=[[99, "late"]]), "field 'failures' must be a list"),
    (dict(meta_metrics=[1, 2]), "field 'metrics' must be a JSON object"),
    (dict(meta_format=7), "written in format 7"),
])
def test_load_checks_every_field(saved, tmp_path, changes, match):
    _, path = saved
    with pytest.raises(ValueError, match=match):
        SimulationResult.load(_resave(path, tmp_path / "bad.npz", **changes))


def test_load_reads_what_save_wrote_and_refuses_what_is_not_a_result(saved, tmp_path):
    r, path = saved
    back = SimulationResult.load(path)
    for k in SimulationResult._ARRAYS:
        np.testing.assert_array_equal(getattr(back, k), getattr(r, k))
    assert back.info == r.info and back.failures == r.failures
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="junk.npz: it is not a zip archive"):
        SimulationResult.load(junk)
    with pytest.raises(FileNotFoundError):
        SimulationResult.load(tmp_path / "missing.npz")


def test_a_solver_error_is_a_recorded_failed_solve(monkeypatch):
    """A back-end raising something other than MPCSolveError (a bug, a library error) is an
    explained failed solve, its cause kept, and the loop goes on."""
    mpc = ShapeMPC(Sinusoid(), horizon=0.3)
    real = mpc.backend.solve
    calls = [0]

    def broken(request):
        calls[0] += 1
        if calls[0] == 3:
            raise RuntimeError("library internal error")
        return real(request)

    monkeypatch.setattr(mpc.backend, "solve", broken)
    with pytest.warns(RuntimeWarning, match="raised RuntimeError: library internal error"):
        result = simulate(mpc, duration=0.5)
    assert [k for k, _ in result.failures] == [2] and len(result.t) == 6
    with pytest.raises(MPCSolveError) as info:
        monkeypatch.setattr(mpc.backend, "solve", lambda request: 1 / 0)
        mpc.solve(paper_initial_state(), current=(0.0, 0.0))
    assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_bad_seeds_and_starts_are_named():
    from snaketutor.book.guidance import check_start

    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=0.2, seed=-1)
    with pytest.raises(ValueError, match="start must be a point"):
        check_start((1.0, 2.0, 3.0))
    with pytest.raises(TypeError, match="start must be an array of real numbers"):
        check_start(["a", "b"])


def test_a_result_saved_before_the_clearance_between_samples_loads_with_it(tmp_path):
    import dataclasses

    from snaketutor.obstacle_motion import motion_clearance
    from snaketutor.obstacles import Disc, clearance
    field = [Disc((0.2, -0.5), 0.15)]
    r = simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=1.0, obstacles=field)
    assert r.metrics["min_clearance"] == motion_clearance(r.q, field, 0.2)
    assert r.metrics["min_sample_clearance"] == clearance(r.q, field, 0.2).min()
    assert r.metrics["min_clearance"] < r.metrics["min_sample_clearance"] - 1e-3
    # before, "min_clearance" was the samples' and the rest did not exist
    old = {k: v for k, v in r.metrics.items()
           if k not in ("min_sample_clearance", "collision_intervals")}
    old["min_clearance"] = r.metrics["min_sample_clearance"]
    path = dataclasses.replace(r, metrics=old).save(tmp_path / "old.npz")
    back = SimulationResult.load(path)
    assert back.metrics == r.metrics
    # a result without obstacles is read as it was saved
    plain = simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=0.3)
    assert SimulationResult.load(plain.save(tmp_path / "p.npz")).metrics == plain.metrics


def test_obstacle_metrics_follow_the_ticks_of_a_plant_that_has_them():
    from snaketutor.obstacle_motion import interval_clearances, obstacle_metrics
    from snaketutor.obstacles import Disc
    disc = [Disc((1.3, 0.0), 0.2)]
    q = np.array([[0.0, -0.3, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]])
    straight = obstacle_metrics(q, disc, 0.5)
    assert straight["min_clearance"] == pytest.approx(0.1, abs=1e-9)
    assert straight["min_sample_clearance"] == pytest.approx(np.sqrt(0.18) - 0.2)
    assert straight["collision_samples"] == straight["collision_intervals"] == 0
    # ticks that swing the robot towards the disc half-way: the metric follows them
    ticks = [np.array([q[0], [0.15, 0.0, 0.0, 0.0], q[1]])]
    swung = obstacle_metrics(q, disc, 0.5, ticks=ticks)
    assert swung["min_clearance"] == pytest.approx(interval_clearances(ticks[0], disc,
                                                                       0.5).min())
    assert swung["min_clearance"] == pytest.approx(-0.05, abs=1e-9)
    assert swung["collision_intervals"] == 1 and swung["collision_samples"] == 0


class _HeldInput:
    """A plan of one input, held (the loop's Plan protocol and no more)."""

    solve_time, iterations = 0.0, 0

    def __init__(self, u):
        self.u0 = u

    def input_at(self, k):
        return self.u0


class LinkErrorP:
    """A proportional controller on the link errors, no MPC: the centre of mass moves at a
    fixed speed along x against the estimated current, each link turns against its own error
    e_p,i, the inputs clipped to the limits. It fails (a ControllerError) on request."""

    def __init__(self, path, gain=0.8, speed=0.3, fail_at=()):
        from snaketutor.mpc_settings import MPCSettings

        self.path, self.settings, self.obstacles = path, MPCSettings(), ()
        self.gain, self.speed, self.fail_at = gain, speed, set(fail_at)

    def describe(self):
        return {"controller": "link-error P", "gain": self.gain}

    def reset(self):
        self.calls = 0

    def law(self, q, current):
        from snaketutor.shape_metrics import link_errors

        s = self.settings
        e = np.asarray(link_errors(self.path, q, s.half_length, s.n_links), dtype=float)
        u = np.r_[self.speed - current[0], -current[1], -self.gain * e]
        return np.clip(u, -s.input_limits, s.input_limits)

    def solve(self, q, current):
        from snaketutor.loop import ControllerError

        self.calls += 1
        if self.calls - 1 in self.fail_at:
            raise ControllerError(f"planned failure at solve {self.calls - 1}")
        return _HeldInput(self.law(q, current))


def test_simulate_runs_a_controller_that_is_not_a_shape_mpc():
    from snaketutor.shape_metrics import link_errors

    ctrl = LinkErrorP(Sinusoid(), fail_at={4})
    with pytest.warns(RuntimeWarning, match="planned failure at solve 4"):
        r = simulate(ctrl, duration=2.0)
    current = np.array(PAPER_CURRENT)
    assert r.q.shape == (21, 8) and r.u.shape == (20, 8)
    for k in range(20):                        # the law at every state, the plant (3) after it
        u = r.u[k - 1] if k == 4 else ctrl.law(r.q[k], current)    # the held input on failure
        np.testing.assert_array_equal(r.u[k], u)
        np.testing.assert_array_equal(r.q[k + 1], rk4_step(kinematic_model, r.q[k], u, 0.1,
                                                           current))
    assert r.failures == [(4, "planned failure at solve 4")] and r.iterations[4] == -1
    np.testing.assert_array_equal(r.link_errors, np.asarray(
        link_errors(Sinusoid(), r.q, 0.2, 6), dtype=float))
    assert r.metrics["avg_link_error"] == pytest.approx(np.abs(r.link_errors).mean())
    assert r.info["controller"] == "link-error P" and "solver" not in r.info
    assert r.info["settings"]["half_length"] == 0.2
    assert np.all(r.solve_times[np.arange(20) != 4] == 0.0)
    # the dynamic plant tracks a plan without a prediction as its input
    d = simulate(LinkErrorP(Sinusoid()), duration=0.3, plant="dynamic")
    assert d.forces.shape[:2] == (3, 10) and d.info["plant"] == "dynamic"
    np.testing.assert_array_equal(d.u[0], ctrl.law(d.q[0], current))


def test_simulate_names_what_a_controller_lacks():
    class Bare:
        def reset(self):
            pass

        def solve(self, q, current):
            return None

    with pytest.raises(TypeError, match=r"mpc must be a ShapeMPC, or a controller with the "
                                        r"PathController protocol .* got Bare without path, "
                                        r"settings, obstacles, describe"):
        simulate(Bare(), duration=0.2)
    ctrl = LinkErrorP(Sinusoid())
    ctrl.settings = {"dt": 0.1}
    with pytest.raises(TypeError, match="mpc.settings must be an MPCSettings"):
        simulate(ctrl, duration=0.2)
    ctrl = LinkErrorP(Sinusoid())
    ctrl.describe = lambda: {"seed": 3}
    with pytest.raises(TypeError, match=r"mpc.describe\(\) must return a dict of the "
                                        r"controller's own settings"):
        simulate(ctrl, duration=0.2)
