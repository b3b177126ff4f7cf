"""Obstacles and the exact segment clearance (snaketutor.obstacles)."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from snaketutor.kinematics import link_ends
from snaketutor.obstacles import (
    Disc,
    check_obstacles,
    check_start_clear,
    clearance,
    clearance_constraints,
    link_clearances,
    load_obstacles,
    obstacles_from_json,
)

L = 0.2
FIELD = (Disc((0.3, 0.1), 0.15), Disc((-0.4, -0.3), 0.1), Disc((1.0, 0.8), 0.3))


def brute_force(q, obstacles, l, samples=20001):
    """Clearance by sampling every link's segment finely."""
    (ax, ay), (bx, by) = link_ends(q, l)
    t = np.linspace(0.0, 1.0, samples)
    best = np.inf
    for o in obstacles:
        px = ax[:, None] + t[None, :] * (bx - ax)[:, None]
        py = ay[:, None] + t[None, :] * (by - ay)[:, None]
        d = np.hypot(px - o.center[0], py - o.center[1]).min() - o.radius
        best = min(best, d)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_clearance_is_exact_against_sampled_segments(seed):
    rng = np.random.default_rng(seed)
    q = np.r_[rng.uniform(-0.5, 0.5, 2), rng.uniform(-1.0, 1.0, 6)]
    exact = clearance(q, FIELD, L)
    sampled = brute_force(q, FIELD, L)
    # sampling only overestimates, by at most half the sample spacing (2 l / 20000)
    assert exact <= sampled + 1e-12
    assert sampled - exact < 2 * L / 20000


def test_clearance_known_values_and_sign():
    q = np.zeros(4)                                       # links from -1 to 0 and 0 to 1
    assert clearance(q, [Disc((0.5, 1.0), 0.5)], 0.5) == pytest.approx(0.5, abs=1e-15)
    # beyond the end: the distance to the end point
    assert clearance(q, [Disc((3.0, 0.0), 1.0)], 0.5) == pytest.approx(1.0, abs=1e-15)
    # overlapping: negative, by how far the segment goes inside
    assert clearance(q, [Disc((0.2, 0.1), 0.3)], 0.5) == pytest.approx(-0.2, abs=1e-15)
    assert clearance(q, [], 0.5) == np.inf


def test_link_clearances_batch_shapes_and_link_order():
    rng = np.random.default_rng(1)
    q = np.r_[[0.0, 0.0], rng.uniform(-0.3, 0.3, 6)]
    batch = np.broadcast_to(q, (3, 4, 8)).copy()
    d = link_clearances(batch, FIELD, L)
    assert d.shape == (3, 4, 3, 6)
    # a batch and a single configuration take different code paths in numpy (SIMD widths):
    # equal to a few ulp, not bit for bit
    np.testing.assert_allclose(d[2, 1], link_clearances(q, FIELD, L), rtol=4e-16, atol=4e-16)
    assert clearance(batch, FIELD, L).shape == (3, 4)
    # a disc at the head's end point: the head (last link) touches it, the tail does not
    (_, _), (bx, by) = link_ends(q, L)
    th = q[-1]
    d = link_clearances(q, [Disc((bx[-1] + 0.05 * np.cos(th), by[-1] + 0.05 * np.sin(th)),
                                  0.05)], L)
    assert abs(d[0, -1]) < 1e-12 and d[0, 0] > 0.5


def test_casadi_agrees_with_numpy():
    qs = ca.SX.sym("q", 8)
    f_d = ca.Function("d", [qs], [link_clearances(qs, FIELD, L)])
    f_c = ca.Function("c", [qs], [clearance_constraints(qs, FIELD, L, margin=0.05)])
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = np.r_[rng.uniform(-0.5, 0.5, 2), rng.uniform(-1.0, 1.0, 6)]
        want_d = link_clearances(q, FIELD, L)
        want_c = clearance_constraints(q, FIELD, L, margin=0.05)
        assert np.allclose(np.asarray(f_d(q)).ravel(), want_d.ravel(), atol=1e-13)
        assert np.allclose(np.asarray(f_c(q)).ravel(), want_c.ravel(), atol=1e-13)
        # the smooth form is zero exactly at clearance = margin
        assert np.allclose(want_c, (want_d + np.array([o.radius for o in FIELD])[:, None]) ** 2
                           - (np.array([o.radius for o in FIELD])[:, None] + 0.05) ** 2)


def test_constraint_gradient_matches_finite_differences():
    qs = ca.SX.sym("q", 8)
    c = clearance_constraints(qs, FIELD, L, margin=0.02)
    jac = ca.Function("j", [qs], [ca.jacobian(c, qs)])
    q = np.r_[0.0, 0.0, 0.2, -0.1, 0.3, 0.0, -0.2, 0.1]
    J = np.asarray(jac(q))
    eps = 1e-6
    fd = np.column_stack([(clearance_constraints(q + eps * e, FIELD, L, 0.02)
                           - clearance_constraints(q - eps * e, FIELD, L, 0.02)).ravel()
                          / (2 * eps) for e in np.eye(8)])
    assert np.allclose(J, fd, atol=1e-6)


@pytest.mark.parametrize("kwargs, match", [
    (dict(center=(0.0, 0.0), radius=0.0), "radius must be > 0"),
    (dict(center=(0.0, 0.0), radius=-1.0), "radius must be > 0"),
    (dict(center=(0.0, 0.0), radius=float("inf")), "radius must be finite"),
    (dict(center=(np.nan, 0.0), radius=1.0), "center must contain only finite"),
    (dict(center=(0.0, 0.0, 1.0), radius=1.0), "center must be a pair"),
    (dict(center="ab", radius=1.0), "center must be a pair"),
])
def test_disc_refuses_bad_input(kwargs, match):
    with pytest.raises((TypeError, ValueError), match=match):
        Disc(**kwargs)


def test_obstacle_lists_are_checked():
    assert check_obstacles("obstacles", [{"center": [1, 2], "radius": 0.5}]) == (
        Disc((1.0, 2.0), 0.5),)
    with pytest.raises(TypeError, match="obstacles must be a list of obstacles.*single Disc"):
        check_obstacles("obstacles", Disc((0, 0), 1.0))
    with pytest.raises(TypeError, match=r"obstacles\[1\] must be an obstacle"):
        check_obstacles("obstacles", [Disc((0, 0), 1.0), 3.0])
    with pytest.raises(TypeError, match="obstacles must be a list"):
        check_obstacles("obstacles", 3.0)
    with pytest.raises(ValueError, match=r"obstacles\[0\]: radius must be > 0"):
        check_obstacles("obstacles", [{"center": [0, 0], "radius": 0}])


def test_start_overlap_names_the_link():
    q = np.zeros(8)
    (ax, ay), _ = link_ends(q, L)
    with pytest.raises(ValueError, match=r"q0 overlaps obstacle 1 .*link 2 is"):
        check_start_clear("q0", q, [Disc((5.0, 5.0), 0.1), Disc((ax[1] + 0.1, 0.05), 0.1)], L)
    check_start_clear("q0", q, [Disc((5.0, 5.0), 0.1)], L)


def test_obstacle_files(tmp_path):
    f = tmp_path / "field.json"
    f.write_text(json.dumps([d.to_dict() for d in FIELD]))
    assert load_obstacles(f) == FIELD
    for text, match in [("{", "not valid JSON"), ('{"center": [0, 0]}', "JSON list of discs"),
                        ("[1]", "entry 0 must be an object"),
                        ('[{"center": [0, 0], "radius": "1"}]', "entry 0: radius must be"),
                        ('[{"center": [0, 0], "radius": -1}]', "radius must be > 0"),
                        ('[{"centre": [0, 0], "radius": 1}]', "exactly the keys")]:
        with pytest.raises(ValueError, match=match):
            obstacles_from_json(text, "field.json")
    with pytest.raises(FileNotFoundError):
        load_obstacles(tmp_path / "missing.json")


def test_segment_distance_self_check_recognises_the_usual_slips():
    from snaketutor.exercises import ExerciseError, check_segment_distance

    def right(a, b, c):
        t = np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        return float(np.linalg.norm(c - (a + t * (b - a))))

    def line(a, b, c):
        t = (c - a) @ (b - a) / ((b - a) @ (b - a))
        return float(np.linalg.norm(c - (a + t * (b - a))))

    assert check_segment_distance(right).startswith("Correct")
    for wrong, words in [(line, "infinite line"),
                         (lambda a, b, c: min(np.linalg.norm(c - a), np.linalg.norm(c - b)),
                          "nearer end point"),
                         (lambda a, b, c: np.linalg.norm(c - (a + b) / 2), "midpoint"),
                         (lambda a, b, c: right(a, b, c) ** 2, "squared distance"),
                         (lambda a, b, c: 1.0, "the exact distance is")]:
        with pytest.raises(ExerciseError, match=words):
            check_segment_distance(wrong)
