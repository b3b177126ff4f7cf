"""Bounded work: every limit of snaketutor.limits is checked before any work starts, with an
error naming the argument, its value and the limit; the limits are overridable per call, for a
block, for the process (environment variable) and on the command line."""

from __future__ import annotations

import io
import json
import time

import numpy as np
import pytest

from snaketutor.cli import main
from snaketutor.currents import RandomWalkCurrent
from snaketutor.kinematics import k_matrix
from snaketutor.limits import (
    DEFAULT_LIMITS,
    ENVIRONMENT_VARIABLE,
    Limits,
    active_limits,
    limits_from_text,
    override,
)
from snaketutor.loop import ClosedLoop
from snaketutor.mpc import ShapeMPC
from snaketutor.mpc_settings import MPCSettings
from snaketutor.obstacles import Disc, check_obstacles, load_obstacles, obstacles_from_json
from snaketutor.paths import Sinusoid
from snaketutor.simulation import simulate

#: a refusal must come before any work: well under a second, even on a loaded machine
PROMPT = 2.0


def refused(call, *words):
    """Run ``call``; it must raise a ValueError at once whose message holds every word."""
    start = time.perf_counter()
    with pytest.raises(ValueError) as info:
        call()
    elapsed = time.perf_counter() - start
    msg = str(info.value)
    for word in words:
        assert word in msg, msg
    assert "snaketutor.limits" in msg, msg
    assert elapsed < PROMPT, f"refused after {elapsed:.1f} s: {msg}"
    return msg


@pytest.fixture(scope="module")
def mpc():
    return ShapeMPC(Sinusoid(), horizon=0.3, jit=False)


def test_the_defaults_are_documented_positive_and_generous():
    assert DEFAULT_LIMITS == Limits()
    for name in Limits.field_names():
        assert getattr(DEFAULT_LIMITS, name) >= 1
    doc = open(__import__("snaketutor.limits").limits.__file__).read()
    for name in Limits.field_names():          # a docstring per field, right below it
        assert f'{name}: int = ' in doc
    # the paper's problem and the book's fields are far inside them
    assert DEFAULT_LIMITS.max_links >= 6 * 3 and DEFAULT_LIMITS.max_horizon_steps >= 25 * 4
    assert DEFAULT_LIMITS.max_samples >= 150 * 50 and DEFAULT_LIMITS.max_obstacles >= 4 * 10


@pytest.mark.parametrize("bad, exc", [(0, ValueError), (-3, ValueError), (2.5, TypeError),
                                      (True, TypeError), ("10", TypeError)])
def test_limits_are_validated_by_field(bad, exc):
    with pytest.raises(exc, match="max_links"):
        Limits(max_links=bad)
    with pytest.raises(TypeError, match=r"unknown limit\(s\) \['max_link'\]"):
        DEFAULT_LIMITS.replace(max_link=3)


def test_links_are_refused_before_anything_is_built():
    msg = refused(lambda: MPCSettings(n_links=100000), "n_links = 100000", "max_links = 20")
    assert msg.startswith("n_links")
    refused(lambda: ShapeMPC(Sinusoid(), n_links=100000), "n_links = 100000")
    refused(lambda: k_matrix(100000), "n_links: n_links x n_links matrix entries = 10000000000",
            "max_grid_points = 1000000")


def test_horizon_steps_are_refused_before_anything_is_built():
    refused(lambda: MPCSettings(dt=1e-9), "horizon", "2000000000", "max_horizon_steps = 100")
    refused(lambda: ShapeMPC(Sinusoid(), horizon=1000.0, dt=0.001), "horizon",
            "1000000", "max_horizon_steps")


def test_closed_loop_samples_are_refused_before_the_first_sample(mpc):
    refused(lambda: simulate(mpc, duration=3e7), "duration", "300000000",
            "max_samples = 10000")
    from snaketutor.estimators import KnownCurrent
    from snaketutor.plants import KinematicPlant
    loop = ClosedLoop(mpc, KinematicPlant(6, 0.1, (-0.2, 0.1)), KnownCurrent((-0.2, 0.1)),
                      np.r_[-1.0, -1.0, np.zeros(6)])
    refused(lambda: loop.run(10 ** 9), "steps = 1000000000", "max_samples")
    assert loop.k == 0                                          # nothing ran


def test_obstacles_are_refused_by_count_rows_and_file_size(tmp_path):
    many = [Disc((10.0 + i, 0.0), 0.1) for i in range(400)]
    refused(lambda: check_obstacles("obstacles", many), "obstacles", "400 obstacles",
            "max_obstacles = 50")
    refused(lambda: check_obstacles("obstacles", iter(many)), "max_obstacles")
    refused(lambda: ShapeMPC(Sinusoid(), obstacles=many), "max_obstacles")
    # 40 discs are allowed, but not with 20 links and 20 steps (16 000 rows)
    forty = many[:40]
    refused(lambda: ShapeMPC(Sinusoid(), n_links=20, obstacles=forty),
            "obstacles", "16000", "max_obstacle_rows = 6000")
    field = tmp_path / "field.json"
    field.write_text(json.dumps([d.to_dict() for d in many]))
    refused(lambda: load_obstacles(field), "max_obstacles")
    big = tmp_path / "big.json"
    big.write_text("[" + " " * 2_000_000 + "]")
    refused(lambda: load_obstacles(big), str(big), "file size [bytes] = 2000002",
            "max_obstacle_file_bytes = 1000000")
    refused(lambda: obstacles_from_json(big.read_text()), "max_obstacle_file_bytes")


def test_a_random_walk_is_refused_before_it_is_drawn():
    refused(lambda: RandomWalkCurrent(dt=1e-6, duration=1e6), "duration",
            "1000000000000", "max_random_walk_steps = 1000000")


def test_a_limit_is_raised_per_call_for_a_block_and_for_the_process(mpc, monkeypatch):
    walk = dict(dt=0.01, duration=20_000.0)                       # 2 000 000 intervals
    with pytest.raises(ValueError, match="max_random_walk_steps"):
        RandomWalkCurrent(**walk)
    more = Limits(max_random_walk_steps=3_000_000)
    assert RandomWalkCurrent(**walk, limits=more)(1.0).shape == (2,)
    with override(max_random_walk_steps=3_000_000) as inside:
        assert inside == active_limits() == more
        RandomWalkCurrent(**walk)
    assert active_limits() == DEFAULT_LIMITS                      # the block is over
    with pytest.raises(ValueError, match="max_samples = 3"):
        simulate(mpc, duration=0.4, limits=Limits(max_samples=3))
    assert len(simulate(mpc, duration=0.3, limits=Limits(max_samples=3)).u) == 3
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "max_samples=3, max_links=4")
    assert active_limits() == Limits(max_samples=3, max_links=4)
    with pytest.raises(ValueError, match="max_links = 4"):
        MPCSettings()
    with override(max_links=6):                                  # a block wins over it
        MPCSettings()
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "max_samples=lots")
    with pytest.raises(ValueError, match=f"{ENVIRONMENT_VARIABLE}: max_samples must be a "
                                         "whole number, got 'lots'"):
        active_limits()


def test_limits_from_text_names_what_it_cannot_read():
    assert limits_from_text("max_links=40") == Limits(max_links=40)
    assert limits_from_text("") == DEFAULT_LIMITS
    for text, words in (("max_links", "is not name=value"), ("links=4", "is not name=value"),
                        ("max_links=0", "max_links must be >= 1")):
        with pytest.raises(ValueError, match=words):
            limits_from_text(text, "the source")


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    return main(argv, stdout=out, stderr=err), out.getvalue(), err.getvalue()


@pytest.mark.parametrize("argv, words", [
    (["--n-links", "100000"], "argument --n-links: n_links = 100000 is beyond the limit"),
    (["--dt", "1e-9"], "horizon / dt steps = 2000000000 is beyond the limit "
                       "max_horizon_steps = 100"),
    (["--horizon", "1000", "--dt", "0.001"], "argument --horizon: horizon: horizon / dt "
                                             "steps = 1000000 is beyond the limit"),
    (["--duration", "3e7"], "argument --duration: duration: duration / dt samples = "
                            "300000000 is beyond the limit max_samples"),
    (["--limit", "max_samples"], "argument --limit: 'max_samples' is not name=value"),
])
def test_the_command_line_refuses_unbounded_work_before_the_run(argv, words):
    start = time.perf_counter()
    code, out, err = run(["simulate", "--quiet", *argv])
    assert code == 2 and words in err, err
    assert time.perf_counter() - start < 3 * PROMPT and "average link error" not in out


def test_the_command_line_raises_a_limit_with_the_limit_flag():
    code, _, err = run(["simulate", "--quiet", "--horizon", "0.3", "--duration", "0.4",
                        "--limit", "max_samples=3"])
    assert code == 2 and "max_samples = 3" in err
    code, out, err = run(["simulate", "--quiet", "--horizon", "0.3", "--duration", "0.3",
                          "--limit", "max_samples=3", "--json"])
    assert code == 0, err
    assert json.loads(out)["failures"] == 0


def test_the_guidance_explorer_bounds_the_steps_of_all_its_curves():
    """The kernel-free guidance explorer integrates every case (4 paths x 4 gains x 2
    directions x 3 starts): its steps together are bounded, before any is taken."""
    from snaketutor.book.guidance import guidance_static_explorer

    refused(lambda: guidance_static_explorer(duration=847),
            "duration: duration / dt steps x 4 paths = 338800", "max_explorer_steps = 20000")
    # the steps of curves integrated together add up, and are refused past the limit
    from snaketutor.book.guidance import StepBudget

    budget = StepBudget()
    budget.take(15_000, "steps")
    refused(lambda: budget.take(5_001, "steps of all the curves"),
            "duration: steps of all the curves = 20001", "max_explorer_steps = 20000")
    assert budget.used == 15_000
