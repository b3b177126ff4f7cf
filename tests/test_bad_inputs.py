"""Every public function names the argument it refuses and says what it accepts: never a
broadcasting error or a cast warning from deep inside numpy, never garbage, never a hang.

Three layers: the hand-written cases below (the kinds of bad input, and the cases named when
they were found); the audit of ``tests/bad_input_audit.py``, which enumerates the public API
(every name in each module's ``__all__``, the public methods of those classes, every flag of
the command line's parser) and feeds every parameter every kind of bad input that fits it;
and a seeded generator of bad inputs (hypothesis) over the same enumeration, so that a new
public function is covered as soon as it is added.
"""

from __future__ import annotations

import functools
import importlib.util
import inspect
import io
import math
import sys
import warnings
from pathlib import Path as FilePath

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import snaketutor.guidance as G
import snaketutor.kinematics as K
import snaketutor.model as M
import snaketutor.shape_metrics as S
from snaketutor.paths import Circle, Sinusoid

PATH = Sinusoid()
Q = np.zeros(8)

#: (label, call taking the bad value, the argument's name as the message must say it)
CALLS = [
    ("link_positions", lambda v: K.link_positions(v, 0.2), "q"),
    ("link_velocities q", lambda v: K.link_velocities(v, Q, 0.2), "q"),
    ("link_velocities qdot", lambda v: K.link_velocities(Q, v, 0.2), "qdot"),
    ("relative_angles", K.relative_angles, "theta"),
    ("head_position", lambda v: K.head_position(v, 0.2), "q"),
    ("link_ends", lambda v: K.link_ends(v, 0.2), "q"),
    ("guidance_vector", lambda v: G.guidance_vector(PATH, v, 0.0, 2.7, -1), "x"),
    ("lyapunov_rate", lambda v: G.lyapunov_rate(PATH, 0.0, v, 2.7), "y"),
    ("integral_curve", lambda v: G.integral_curve(PATH, v, 2.7, -1, 1.0, 0.1), "xi0"),
    ("kinematic_model q", lambda v: M.kinematic_model(v, Q), "q"),
    ("kinematic_model u", lambda v: M.kinematic_model(Q, v), "u"),
    ("kinematic_model current", lambda v: M.kinematic_model(Q, Q, v), "current"),
    ("simulate_open_loop", lambda v: M.simulate_open_loop(Q, v, 0.1), "inputs"),
    ("link_errors", lambda v: S.link_errors(PATH, v, 0.2), "q"),
    ("link_areas", lambda v: S.link_areas(PATH, v, 0.2), "q"),
    ("chord_configuration", lambda v: S.chord_configuration(PATH, v, 6, 0.2), "start"),
    ("Path.phi", lambda v: PATH.phi(v, 0.0), "x"),
    ("Circle center", lambda v: Circle(2.0, center=v), "center"),
]

BAD = {
    "ragged": [[0.0] * 8, [0.0] * 7],
    "text": "abc",
    "nothing": None,
    "complex": np.zeros(8) + 1j,
    "nan": np.full(8, np.nan),
    "huge": np.full(8, 1e300),
}


@pytest.mark.parametrize("label, call, name", CALLS, ids=[c[0] for c in CALLS])
@pytest.mark.parametrize("kind", list(BAD))
def test_bad_input_is_refused_by_name(label, call, name, kind):
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # no ComplexWarning, no overflow warning
        with pytest.raises((TypeError, ValueError)) as info:
            call(BAD[kind])
    msg = str(info.value)
    assert msg.startswith(name) or f" {name} " in msg or f"{name}'" in msg or \
        f"({name}" in msg, f"{label} with {kind} input: the message does not name {name!r}: {msg}"
    assert "inhomogeneous" not in msg and "broadcast together" not in msg, msg


def test_a_number_just_beyond_the_limit_is_not_shown_as_the_limit():
    from snaketutor._validation import as_finite_array, check_real

    with pytest.raises(ValueError, match=r"at most 1e\+09 in magnitude, got 1000000100\.0$"):
        check_real("x", 1.0000001e9)
    with pytest.raises(ValueError, match=r"at most 1e\+09 in magnitude, got 1000000100\.0$"):
        as_finite_array("y", [0.0, -1.0000001e9])
    with pytest.raises(ValueError, match=r"at most 1e\+09 in magnitude, got -2e\+09$"):
        check_real("x", -2e9)




# ---------------------------------------------------------------------------------------------
# the cases named when they were found
# ---------------------------------------------------------------------------------------------
def test_booleans_are_not_numbers():
    from snaketutor.mpc import ShapeMPC
    from snaketutor.simulation import simulate

    mpc = ShapeMPC(PATH, horizon=0.3, jit=False)
    for current in ([True, False], (np.True_, 0.1), np.array([True, False])):
        with pytest.raises(TypeError, match=r"^current must be real numbers, got booleans"):
            simulate(mpc, duration=0.2, current=current)
    with pytest.raises(TypeError, match="duration must be a real number, got True"):
        simulate(mpc, duration=True)
    with pytest.raises(TypeError, match="q must be real numbers, got booleans"):
        K.link_positions([True] * 8, 0.2)


def test_a_covariance_must_be_symmetric_positive_definite():
    from snaketutor.kalman import nees

    x = np.ones(4)
    assert nees(x, np.eye(4)) == pytest.approx(4.0)
    with pytest.raises(ValueError, match="covariances must be positive definite .* smallest "
                                         "eigenvalue is -1"):
        nees(x, -np.eye(4))
    with pytest.raises(ValueError, match="covariances must be symmetric"):
        nees(x, np.eye(4) + np.triu(np.ones((4, 4)), 1))
    batch = np.tile(np.eye(4), (3, 1, 1))
    batch[2, 3, 3] = 0.0                                      # singular: not definite
    with pytest.raises(ValueError, match=r"covariances\[2\] must be positive definite"):
        nees(np.ones((3, 4)), batch)
    # symmetric within the stated tolerance (round-off of a filter's update) is accepted
    P = np.eye(4)
    P[0, 1] = 1e-12
    assert np.isfinite(nees(x, P))


def test_a_class_instead_of_an_instance_is_named():
    from snaketutor.kalman import KalmanCurrent
    from snaketutor.mpc import ShapeMPC
    from snaketutor.paths import Sinusoid
    from snaketutor.plants import DynamicPlant
    from snaketutor.simulation import simulate

    with pytest.raises(TypeError, match="path must be .* got the class Sinusoid itself: pass "
                                        r"an instance, e.g. Sinusoid\(\)"):
        ShapeMPC(Sinusoid)
    mpc = ShapeMPC(PATH, horizon=0.3, jit=False)
    with pytest.raises(TypeError, match="estimate must be .* got the class KalmanCurrent "
                                        "itself: pass an instance"):
        simulate(mpc, duration=0.2, estimate=KalmanCurrent)
    with pytest.raises(TypeError, match="plant must be .* got the class DynamicPlant itself"):
        simulate(mpc, duration=0.2, plant=DynamicPlant)
    with pytest.raises(TypeError, match="mpc must be a ShapeMPC, or a controller with the "
                                        "PathController protocol .* got the class ShapeMPC"):
        simulate(ShapeMPC, duration=0.2)


def test_a_progress_callable_of_the_wrong_arity_is_refused_before_the_run():
    from snaketutor.mpc import ShapeMPC
    from snaketutor.simulation import simulate

    mpc = ShapeMPC(PATH, horizon=0.3, jit=False)
    calls = []
    for bad in (lambda done: calls.append(done), lambda a, b, c: calls.append(a), print.__call__
                if False else (lambda: None)):
        with pytest.raises(TypeError, match=r"progress must be None or a callable "
                                            r"progress\(done, total\), taking 2 positional "
                                            r"arguments"):
            simulate(mpc, duration=0.3, progress=bad)
    assert calls == []                                        # refused before any sample
    ok = []
    simulate(mpc, duration=0.2, progress=lambda *args: ok.append(args))      # *args accepted
    simulate(mpc, duration=0.2, progress=lambda d, t, extra=0: ok.append((d, t)))
    assert ok == [(1, 2), (2, 2), (1, 2), (2, 2)]


def run_cli(argv):
    from snaketutor.cli import main

    out, err = io.StringIO(), io.StringIO()
    return main(argv, stdout=out, stderr=err), out.getvalue(), err.getvalue()


@pytest.mark.parametrize("flag, value, words", [
    ("--angular-rate-limit", "-1", "argument --angular-rate-limit: must be > 0 degrees, got -1"),
    ("--angular-rate-limit", "0", "argument --angular-rate-limit: must be > 0 degrees, got 0"),
    ("--joint-limit", "-5", "argument --joint-limit: must be between 0 and 180 degrees, got -5"),
    ("--current-rotate", "1e300", "argument --current-rotate: must be at most 1e+09 degrees"),
])
def test_degree_flags_report_degrees(flag, value, words):
    code, out, err = run_cli(["simulate", "--quiet", f"{flag}={value}"])
    assert code == 2 and words in err, err
    assert "rad" not in err.split("usage:")[-1].split("error:")[-1]


def test_a_weight_that_makes_the_kkt_system_singular_is_named():
    from snaketutor.mpc import ShapeMPC
    from snaketutor.mpc_settings import MAX_WEIGHT, MPCSettings

    code, out, err = run_cli(["simulate", "--quiet", "--Q", "1e300,1,1,1,1,15"])
    assert code == 2 and "argument --Q: Q[0] = 1e+300 is larger than 1e+06" in err, err
    with pytest.raises(ValueError, match=r"R\[7\] = 2e\+07 is larger than 1e\+06"):
        MPCSettings(R=(0.01, 0.01) + (0.5,) * 5 + (2e7,))
    with pytest.raises(ValueError, match="w_N must be at most 1e\\+06"):
        MPCSettings(w_N=1e7)
    MPCSettings(Q=(MAX_WEIGHT,) * 6)                          # the bound itself is accepted
    # below the bound a failure names the largest weight when it is large
    mpc = ShapeMPC(PATH, horizon=0.3, jit=False, Q=(1e5,) * 6, solver="ipopt", max_iter=1)
    from snaketutor.mpc import MPCSolveError
    with pytest.raises(MPCSolveError, match=r"largest weight of the cost, Q\[0\] = 100000"):
        mpc.solve(np.r_[-1.0, -1.0, np.zeros(6)], (-0.2, 0.1))


# ---------------------------------------------------------------------------------------------
# no combination that collapses silently
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_the_dynamic_plant_with_the_kalman_filter_is_refused_by_name(noise):
    from snaketutor.dynamics import SnakeDynamics
    from snaketutor.kalman import KalmanCurrent
    from snaketutor.mpc import ShapeMPC
    from snaketutor.plants import DynamicPlant
    from snaketutor.simulation import simulate

    mpc = ShapeMPC(PATH, horizon=0.3, jit=False)
    words = r"estimate='kalman' \(the Kalman filter\) works with the kinematic plant only"
    with pytest.raises(ValueError, match=words + r", not with plant='dynamic'"):
        simulate(mpc, duration=0.2, plant="dynamic", estimate="kalman",
                 measurement_noise=noise)
    plant = DynamicPlant(SnakeDynamics(), 0.1, (-0.2, 0.1))
    with pytest.raises(ValueError, match=r"works with the kinematic plant only, not with "
                                         r"plant='DynamicPlant'"):
        simulate(mpc, duration=0.2, plant=plant, estimate=KalmanCurrent())
    with pytest.raises(ValueError, match="not with plant='dynamic'"):
        simulate(mpc, duration=0.2, plant="dynamic", estimate=KalmanCurrent())
    # the other estimates with the dynamic plant, and the filter with the kinematic one, run
    assert len(simulate(mpc, duration=0.2, plant="dynamic", estimate="unknown").u) == 2
    assert len(simulate(mpc, duration=0.2, estimate=KalmanCurrent(),
                        measurement_noise=noise).u) == 2


def test_a_run_whose_solves_fail_for_more_than_a_quarter_warns_and_the_cli_exits_1():
    from snaketutor.mpc import ShapeMPC
    from snaketutor.simulation import FAILURE_WARNING_FRACTION, FailedSolvesWarning, simulate

    assert FAILURE_WARNING_FRACTION == 0.25
    # ipopt with 12 iterations fails the cold first solve only; the warm ones converge
    mpc = ShapeMPC(PATH, horizon=0.3, jit=False, solver="ipopt", max_iter=12)
    with pytest.warns(FailedSolvesWarning, match=r"1 of the 3 solves failed \(more than "
                                                 r"25%\)"):
        r = simulate(mpc, duration=0.3)
    assert [k for k, _ in r.failures] == [0]
    with warnings.catch_warnings():
        warnings.simplefilter("error", FailedSolvesWarning)
        r = simulate(mpc, duration=1.0)                        # 1 of 10: no warning
    assert len(r.failures) == 1
    fast = ["simulate", "--quiet", "--horizon", "0.3", "--solver", "ipopt", "--max-iter", "12"]
    code, out, err = run_cli([*fast, "--duration", "0.3"])
    assert code == 1, err
    assert "error: 1 of the 3 solves failed (more than 25%)" in err and "exit code 1" in err
    assert "average link error" in out                        # the run is still reported
    code, out, err = run_cli([*fast, "--duration", "1"])
    assert code == 0, err


# ---------------------------------------------------------------------------------------------
# the audit: every public callable and every flag, every kind of bad input
# ---------------------------------------------------------------------------------------------
def _load(name: str, path: FilePath):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


audit = _load("snaketutor_bad_input_audit", FilePath(__file__).with_name("bad_input_audit.py"))
TARGETS = audit.public_targets()
FLAGS = list(audit.cli_flags())
FAILING = ("deep", "garbage", "hang")


def _report(cases) -> str:
    return "\n".join(f"{c.outcome}: {c.target}({c.param}) [{c.kind}] {c.detail}" for c in cases)


def test_the_enumeration_reaches_the_whole_public_api():
    names = {t.name for t in TARGETS}
    for module in audit.public_modules():
        mod = importlib.import_module(module)
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if callable(obj) and getattr(obj, "__module__", None) == module and not (
                    inspect.isclass(obj) and issubclass(obj, BaseException)) and _readable(obj):
                assert f"{module}.{attr}" in names, f"{module}.{attr} is not audited"
    for expected in ("snaketutor.simulation.simulate", "snaketutor.kalman.nees",
                     "snaketutor.mpc.ShapeMPC", "snaketutor.mpc.ShapeMPC.solve",
                     "snaketutor.currents.RandomWalkCurrent", "snaketutor.limits.override"):
        assert expected in names
    assert len(TARGETS) > 300
    flags = {(sub, action.option_strings[0]) for sub, action in FLAGS}
    assert {("simulate", "--angular-rate-limit"), ("simulate", "--Q"), ("simulate", "--limit"),
            ("table1", "--duration"), ("table1", "--limit")} <= flags
    assert len(flags) > 40


def _readable(obj) -> bool:
    """Whether a callable's signature can be read (a str subclass's cannot: nothing to feed)."""
    try:
        inspect.signature(obj)
    except (TypeError, ValueError):
        return False
    return True


def test_the_documented_exceptions_each_have_a_reason():
    for key, why in audit.EXCEPTIONS.items():
        assert len(key) == 3 and len(why.removeprefix("skip:").strip()) > 20, key
    # it stays small: whole records and plumbing, a handful of edge cases
    assert len(audit.EXCEPTIONS) < 70


@pytest.mark.parametrize("target", TARGETS, ids=[t.name for t in TARGETS])
def test_every_public_callable_refuses_bad_input_by_name(target, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                 # an accepted file name writes here
    cases = audit.target_cases(target)
    failing = [c for c in cases if c.outcome in FAILING]
    assert not failing, "\n" + _report(failing)


@pytest.mark.parametrize("sub, action", FLAGS,
                         ids=[f"{sub} {a.option_strings[0]}" for sub, a in FLAGS])
def test_every_flag_refuses_bad_values_by_name(sub, action, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cases = audit.cli_flag_cases(sub, action)
    failing = [c for c in cases if c.outcome in FAILING]
    assert not failing, "\n" + _report(failing)


def test_the_audit_tells_the_outcomes_apart():
    """The classifier itself: a clear refusal, a deep error, garbage and a hang."""
    def refuses(x):
        raise ValueError("x must be > 0, got -1")

    def deep(x):
        return np.ones(2) + np.ones(3)

    assert audit.classify(lambda: refuses(-1), ("x",), True)[0] == "clear"
    assert audit.classify(lambda: refuses(-1), ("y",), True)[0] == "deep"
    assert audit.classify(lambda: deep(1), ("x",), True)[0] == "deep"
    assert audit.classify(lambda: 3.0, ("x",), True)[0] == "garbage"
    assert audit.classify(lambda: float("nan"), ("x",), False)[0] == "garbage"
    assert audit.classify(lambda: 3.0, ("x",), False)[0] == "valid"
    assert audit.classify(lambda: np.zeros(10 ** 12), ("x",), False)[0] == "hang"


# ---------------------------------------------------------------------------------------------
# a seeded generator of bad inputs over the same enumeration
# ---------------------------------------------------------------------------------------------
#: the generator leaves out the callables whose accepted inputs run closed loops or build
#: explorers (the table above feeds them every kind; a random valid value would run minutes)
SLOW = ("snaketutor.studies", "snaketutor.simulation.simulate",
        "snaketutor.book.kinematics.kinematics_explorer",
        "snaketutor.book.guidance.guidance_explorer", "snaketutor.book.closed_loop.live",
        "snaketutor.book.closed_loop.runs", "snaketutor.book.estimation.estimation_explorer",
        "snaketutor.book.estimation.estimation_static_runs", "snaketutor.book.dynamics.dynamic_",
        "snaketutor.book.obstacles.crest_field", "snaketutor.book.obstacles.obstacle_explorer",
        "snaketutor.book.obstacles.obstacle_static_runs", "snaketutor.book.toolkit.live",
        "snaketutor.profiling", "snaketutor.cli", "snaketutor.solvers",
        "snaketutor.book.toolkit.player", "snaketutor.loop", "snaketutor.mpc.ShapeMPC",
        "snaketutor.symbolic")


@functools.cache
def candidates() -> list:
    """(plan, parameter) of every parameter the generator feeds."""
    import matplotlib.pyplot as plt

    plans = [p for p in (audit.plan_for(t) for t in TARGETS if not t.name.startswith(SLOW))
             if not p.skip and not p.missing]
    out = [(plan, param) for plan in plans for param in plan.params
           if not audit.exception_for(plan.target.name, param.name, "*").startswith("skip:")
           and plan.category(param) not in ("flag", "any")]
    plt.close("all")
    return out


REALS = st.floats(allow_nan=True, allow_infinity=True)


def _bad_values(category: str, arity):
    """(value, strict): strict when no parameter of ``category`` may accept it."""
    strict_common = st.one_of(st.none(), st.booleans(), st.text(max_size=6),
                              st.complex_numbers(min_magnitude=0.5, allow_nan=False,
                                                 allow_infinity=False)
                              .filter(lambda z: z.imag != 0))
    lenient_numbers = st.one_of(st.integers(-10 ** 30, 10 ** 30),
                                st.floats(-1e300, 1e300, allow_nan=False))
    if category == "real":
        return st.one_of(strict_common.map(lambda v: (v, True)),
                         REALS.map(lambda v: (v, not math.isfinite(v))),
                         lenient_numbers.map(lambda v: (v, False)))
    if category == "int":
        return st.one_of(strict_common.map(lambda v: (v, True)),
                         REALS.map(lambda v: (v, True)),
                         st.integers(-10 ** 30, 10 ** 30).map(lambda v: (v, False)))
    if category == "array":
        rows = st.lists(REALS, max_size=5)
        ragged = st.lists(rows, min_size=2, max_size=3).filter(
            lambda r: len({len(x) for x in r}) > 1)
        return st.one_of(
            strict_common.map(lambda v: (v, True)),
            rows.map(lambda r: (r, not all(math.isfinite(x) for x in r))),
            st.lists(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=2), max_size=4)
            .map(lambda r: (r, False)),
            ragged.map(lambda r: (r, True)),
            st.lists(st.booleans(), min_size=1, max_size=4).map(lambda r: (r, True)))
    if category == "text":
        return st.one_of(st.integers().map(lambda v: (v, True)),
                         REALS.map(lambda v: (v, True)),
                         st.text(max_size=12).map(lambda v: (v, False)))
    if category == "callable":
        arities = st.integers(0, 5).map(lambda n: (eval("lambda " + ", ".join(  # noqa: S307
            f"a{i}" for i in range(n)) + ": None"), arity is not None and n != arity))
        return st.one_of(st.integers().map(lambda v: (v, True)), arities)
    return st.one_of(st.integers().map(lambda v: (v, True)),
                     st.text(max_size=6).map(lambda v: (v, True)),
                     REALS.map(lambda v: (v, True)))


@settings(derandomize=True, max_examples=500, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_generated_bad_inputs_are_refused_by_name_or_accepted_cleanly(data, tmp_path_factory):
    plan, param = data.draw(st.sampled_from(candidates()), label="parameter")
    spec = plan.specs[param.name]
    category = plan.category(param)
    none_ok = param.default is None or (spec is not None and spec.none_ok)
    value, strict = data.draw(_bad_values(category, spec.arity if spec else None),
                              label="value")
    if value is None and none_ok:
        strict = False
    why = audit.exception_for(plan.target.name, param.name, _kind_of(value))
    with _in(tmp_path_factory.mktemp("case")):
        outcome, detail = audit.classify(plan.call_with(param, lambda: value), plan.names(param),
                                         strict, why)
    assert outcome not in FAILING, (f"{outcome}: {plan.target.name}({param.name}="
                                    f"{value!r}) {detail}")


def _kind_of(value) -> str:
    """The kind of the table a generated value is an instance of (for its exceptions)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    if isinstance(value, complex):
        return "complex"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list) and any(isinstance(v, float) and math.isnan(v) for v in value):
        return "nan"
    return "generated"


def _in(folder):
    import contextlib

    return contextlib.chdir(folder)
