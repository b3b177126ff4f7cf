"""Obstacles and the exact segment clearance (snaketutor.obstacles)."""

from __future__ import annotations

import json
import os
import re

import casadi as ca
import numpy as np
import pytest

from snaketutor.kinematics import link_ends
from snaketutor.limits import Limits, override
from snaketutor.obstacle_motion import (
    MOTION_TOLERANCE,
    interval_clearance_bound,
    interval_clearances,
    link_end_weights,
    motion_clearance,
    motion_constraints,
    rotation_bound,
)
from snaketutor.obstacles import (
    Disc,
    check_margin,
    check_obstacles,
    check_start_clear,
    clearance,
    clearance_constraints,
    link_clearances,
    link_distances_squared,
    load_obstacles,
    obstacles_from_json,
    segment_distance_squared,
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
    # the batch and the single configuration take different numpy loops (SIMD for the batch,
    # scalar for the single one, by the processor): equal to a few ulp, not bit for bit
    np.testing.assert_allclose(d[2, 1], link_clearances(q, FIELD, L), rtol=0,
                               atol=8 * np.finfo(float).eps)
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
    from snaketutor.book.exercises import ExerciseError, check_segment_distance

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


# --- between the samples: the motion q(t) = q_a + t (q_b - q_a) --------------------------

def along(qa, qb, steps=401):
    """The configurations of the straight motion at ``steps`` times, t = 0..1."""
    t = np.linspace(0.0, 1.0, steps)[:, None]
    return qa + t * (qb - qa)


def dense_clearance(qa, qb, obstacles, steps=401):
    """Per disc and link, the smallest exact segment clearance over ``steps`` times of the
    motion: an independent evaluation (it can only be above the true minimum)."""
    return link_clearances(along(qa, qb, steps), obstacles, L).min(axis=0)


def random_motion(rng, step=0.08, turn=0.1):
    qa = np.r_[rng.uniform(-1.0, 1.0, 2), rng.uniform(-0.5, 0.5, 6)]
    return qa, qa + np.r_[rng.normal(0.0, step, 2), rng.normal(0.0, turn, 6)]


def test_rotation_bound_holds_for_every_point_and_is_tight():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 201)[1:-1, None]
    worst = 0.0
    for _ in range(40):
        qa, qb = random_motion(rng, step=0.1, turn=0.4)
        delta = rotation_bound(qa, qb, L)
        (ax, ay), (bx, by) = link_ends(along(qa, qb, 201)[1:-1], L)
        (a0x, a0y), (b0x, b0y) = link_ends(qa, L)
        (a1x, a1y), (b1x, b1y) = link_ends(qb, L)
        for lam in np.linspace(0.0, 1.0, 9):           # points along each link
            px, py = (1 - lam) * ax + lam * bx, (1 - lam) * ay + lam * by
            cx = (1 - t) * ((1 - lam) * a0x + lam * b0x) + t * ((1 - lam) * a1x + lam * b1x)
            cy = (1 - t) * ((1 - lam) * a0y + lam * b0y) + t * ((1 - lam) * a1y + lam * b1y)
            ratio = np.hypot(px - cx, py - cy) / (4 * t * (1 - t) * delta)
            worst = max(worst, float(ratio.max()))
    # never exceeded, and reached within a few per cent (a point whose turns all align)
    assert 0.9 < worst <= 1.0 + 1e-9


def test_link_end_weights_bound_the_forward_kinematics():
    gamma = link_end_weights(6, L)
    assert gamma.shape == (6, 6) and np.all(gamma > 0)
    # when only theta_k turns, link i's faster end moves by gamma[i, k] |d theta_k|
    rng = np.random.default_rng(4)
    q = np.r_[0.0, 0.0, rng.uniform(-0.5, 0.5, 6)]
    for k in range(6):
        dq = np.zeros(8)
        dq[2 + k] = 1e-6
        (ax, ay), (bx, by) = link_ends(q + dq, L)
        (ax0, ay0), (bx0, by0) = link_ends(q, L)
        moved = np.maximum(np.hypot(ax - ax0, ay - ay0), np.hypot(bx - bx0, by - by0)) / 1e-6
        # one angle alone moves each end by |c| d theta: the larger end's is gamma
        assert np.allclose(moved, gamma[:, k], rtol=1e-5)


@pytest.mark.parametrize("subdivisions", [1, 2])
def test_motion_rows_guarantee_the_margin_between_the_samples(subdivisions):
    rng = np.random.default_rng(5)
    margin, seen, tightest = 0.05, 0, np.inf
    for _ in range(600):
        qa, qb = random_motion(rng)
        if np.any(clearance_constraints(qa, FIELD, L, margin) < 0):
            continue                                       # the start must clear the margin
        step = qb - qa

        def rows(s, qa=qa, step=step):
            return motion_constraints(qa, qa + s * step, FIELD, L, margin,
                                      subdivisions=subdivisions).min(axis=(-3, -2))

        if np.all(rows(1.0) >= 0):
            s = 1.0
        else:          # the longest step along this direction that the rows allow: tight
            lo, hi = 0.0, 1.0
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if np.all(rows(mid) >= 0) else (lo, mid)
            s = lo
        d = dense_clearance(qa, qa + s * step, FIELD)
        assert d.min() >= margin - 1e-12
        seen += 1
        tightest = min(tightest, float(d.min() - margin))
    assert seen > 200
    assert tightest < 2e-3                               # the rows are not loose


def test_from_inside_the_margin_the_motion_comes_no_closer_than_its_start():
    rng = np.random.default_rng(6)
    seen = 0
    for _ in range(3000):
        qa, qb = random_motion(rng)
        start = link_clearances(qa, FIELD, L)
        ok = np.all(motion_constraints(qa, qb, FIELD, L, 0.05) >= 0, axis=(-3, -2))
        inside = ok & (start < 0.05) & (start > 0)
        if inside.any():
            seen += 1
            d = dense_clearance(qa, qb, FIELD)
            assert np.all(d[inside] >= start[inside] - 1e-12)
    assert seen > 5


def test_motion_rows_casadi_agree_with_numpy_and_their_derivatives():
    qa_s, qb_s, m_s = ca.SX.sym("qa", 8), ca.SX.sym("qb", 8), ca.SX.sym("m")
    c = motion_constraints(qa_s, qb_s, FIELD, L, 0.05 + m_s, subdivisions=2)
    f = ca.Function("c", [qa_s, qb_s, m_s], [c, ca.jacobian(c, ca.vertcat(qa_s, qb_s))])
    rng = np.random.default_rng(7)
    for _ in range(5):
        qa, qb = random_motion(rng)
        want = motion_constraints(qa, qb, FIELD, L, 0.06, subdivisions=2)
        assert want.shape == (3, 2, 2, 6)
        got, jac = f(qa, qb, 0.01)
        assert np.allclose(np.asarray(got).ravel(), want.ravel(), atol=1e-13)
        eps, z = 1e-6, np.r_[qa, qb]
        fd = np.column_stack([(motion_constraints(*np.split(z + eps * e, 2), FIELD, L, 0.06,
                                                  subdivisions=2)
                               - motion_constraints(*np.split(z - eps * e, 2), FIELD, L, 0.06,
                                                    subdivisions=2)).ravel() / (2 * eps)
                              for e in np.eye(16)])
        assert np.allclose(np.asarray(jac), fd, atol=1e-6)
    # the first row of a piece is the sample row at its end
    qa, qb = random_motion(rng)
    rows = motion_constraints(qa, qb, FIELD, L, 0.05)
    assert np.allclose(rows[:, 0, 0], clearance_constraints(qb, FIELD, L, 0.05), atol=1e-15)
    with pytest.raises(ValueError, match="subdivisions must be an integer >= 1"):
        motion_constraints(qa, qb, FIELD, L, 0.05, subdivisions=0)
    with pytest.raises(TypeError, match="margin may be a CasADi expression only"):
        motion_constraints(qa, qb, FIELD, L, m_s)


def test_the_interval_bound_is_below_the_motion_and_closes_in_as_it_is_cut():
    rng = np.random.default_rng(8)
    gaps = []
    for _ in range(200):
        qa, qb = random_motion(rng)
        d = dense_clearance(qa, qb, FIELD, 2001)
        bound = interval_clearance_bound(qa, qb, FIELD, L)
        assert np.all(bound <= d + 1e-12)
        half = np.minimum(interval_clearance_bound(qa, (qa + qb) / 2, FIELD, L),
                          interval_clearance_bound((qa + qb) / 2, qb, FIELD, L))
        assert np.all(half <= d + 1e-12)
        gaps.append((float((d - bound).max()), float((d - half).max())))
    whole, halves = np.array(gaps).T
    # halving the motion shrinks the gap about fourfold (it goes with a piece's length^2)
    assert np.median(halves / whole) < 0.35


def lipschitz(q):
    """An upper bound of how fast any point of the robot moves along the motion through q
    (per unit of t in each interval): the clearance changes no faster."""
    dq = np.diff(q, axis=0)
    return float(np.max(np.hypot(dq[:, 0], dq[:, 1])[:, None]
                        + np.abs(dq[:, 2:]) @ link_end_weights(6, L).T))


@pytest.mark.parametrize("seed", range(4))
def test_interval_clearances_are_the_minimum_along_the_motion(seed):
    rng = np.random.default_rng(seed)
    q = np.cumsum(np.r_[[np.r_[rng.uniform(-0.5, 0.0, 2), rng.uniform(-0.5, 0.5, 6)]],
                        np.c_[rng.normal(0.05, 0.05, (12, 2)), rng.normal(0, 0.08, (12, 6))]],
                  axis=0)
    got = interval_clearances(q, FIELD, L)
    steps = 4001
    dense = np.array([clearance(along(q[k], q[k + 1], steps), FIELD, L).min()
                      for k in range(len(q) - 1)])
    # dense sampling is above the minimum by at most half a time step times the speed
    slack = lipschitz(q) / (steps - 1) / 2
    assert np.all(got <= dense + 1e-12)
    assert np.all(dense - got <= slack + MOTION_TOLERANCE + 1e-12)
    assert motion_clearance(q, FIELD, L) == got.min()
    assert motion_clearance(q[:1], FIELD, L) == clearance(q[0], FIELD, L)


def test_a_pass_between_the_samples_is_found():
    # sideways past a disc ahead of the head: the samples see 0.224 m, the motion 0.1 m
    q = np.array([[0.0, -0.3, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]])
    disc = [Disc((1.3, 0.0), 0.2)]
    assert clearance(q, disc, 0.5).min() == pytest.approx(np.sqrt(0.18) - 0.2)
    assert interval_clearances(q, disc, 0.5)[0] == pytest.approx(0.1, abs=MOTION_TOLERANCE)
    assert interval_clearances(q, disc, 0.5)[0] <= 0.1 + 1e-15
    assert interval_clearances(q, [], 0.5)[0] == np.inf
    with pytest.raises(ValueError, match="K >= 1 intervals"):
        interval_clearances(q[0], disc, 0.5)
    with pytest.raises(ValueError, match="tol must be > 0"):
        interval_clearances(q, disc, 0.5, tol=0.0)


def test_motion_functions_refuse_bad_input_by_name():
    qa = np.zeros(8)
    for call, error, match in [
            (lambda: rotation_bound(np.zeros((3, 8)), np.zeros((2, 8)), L), ValueError,
             "qa and qb must have shapes that broadcast"),
            (lambda: motion_constraints(qa, np.zeros(6), FIELD, L), ValueError,
             "qb must have length 8"),
            (lambda: interval_clearance_bound(qa, qa, FIELD, -1.0), ValueError,
             "half_length must be > 0"),
            (lambda: motion_constraints(qa, qa, FIELD, L, margin=-0.1), ValueError,
             "margin must be >= 0"),
            (lambda: link_end_weights(1, L), ValueError, "n_links must be an integer >= 2"),
            (lambda: interval_clearances(np.zeros((3, 3)), FIELD, L), ValueError,
             "q must have length N \\+ 2 with N >= 2"),
            (lambda: motion_clearance(np.zeros((2, 8)), Disc((0, 0), 1.0), L), TypeError,
             "obstacles must be a list")]:
        with pytest.raises(error, match=match):
            call()


def test_the_interval_bound_is_exact_without_turning():
    rng = np.random.default_rng(9)
    steps = 20001
    for _ in range(100):
        qa = np.r_[rng.uniform(-1.0, 1.0, 2), rng.uniform(-0.5, 0.5, 6)]
        qb = qa + np.r_[rng.normal(0.0, 0.3, 2), np.zeros(6)]     # translation only
        d = dense_clearance(qa, qb, FIELD, steps)
        bound = interval_clearance_bound(qa, qb, FIELD, L)
        speed = np.hypot(*(qb - qa)[:2])
        assert np.all(bound <= d + 1e-12)
        assert np.all(d - bound <= speed / (steps - 1) / 2 + 1e-12)
    # sliding along itself past a disc: constant clearance, found without any cutting
    q = np.zeros((151, 8))
    q[:, 0] = np.linspace(-1.0, 1.0, 151)
    got = interval_clearances(q, [Disc((0.0, 0.6), 0.3)], L)
    assert np.allclose(got[60:90], 0.3, atol=1e-15)


# ---- the public boundary, value by value (written from the survivors of mutation testing)

def test_an_empty_field_keeps_the_batch_and_link_axes():
    batch = np.zeros((3, 4, 8))
    assert link_clearances(np.zeros(8), [], L).shape == (0, 6)
    assert link_clearances(batch, [], L).shape == (3, 4, 0, 6)
    assert clearance_constraints(batch, [], L).shape == (3, 4, 0, 6)
    far = clearance(batch, [], L)
    assert far.shape == (3, 4) and np.all(far == np.inf)
    qs = ca.SX.sym("q", 8)                       # no rows at all, as a CasADi column
    assert link_clearances(qs, [], L).shape == (0, 1)
    assert clearance_constraints(qs, [], L, margin=0.1).shape == (0, 1)


def test_clearance_is_a_float_for_one_configuration_and_an_array_for_a_batch():
    q = np.r_[0.0, 0.0, 0.1, -0.2, 0.3, 0.0, -0.1, 0.2]
    one = clearance(q, FIELD, L)
    assert type(one) is float
    batch = clearance(np.tile(q, (5, 1)), FIELD, L)
    assert isinstance(batch, np.ndarray) and batch.shape == (5,)
    np.testing.assert_allclose(batch, one, rtol=4e-16, atol=4e-16)
    with pytest.raises(TypeError, match=r"^clearance is the numpy minimum; for CasADi use "
                                        r"link_clearances \(one smooth row per link and "
                                        r"obstacle\)$"):
        clearance(ca.SX.sym("q", 8), FIELD, L)


def test_a_single_disc_in_casadi_gives_one_row_per_link():
    qs = ca.SX.sym("q", 8)
    disc = [FIELD[0]]
    f = ca.Function("f", [qs], [link_clearances(qs, disc, L),
                                clearance_constraints(qs, disc, L, margin=0.05)])
    q = np.r_[0.1, -0.1, 0.2, 0.0, -0.3, 0.1, 0.0, 0.2]
    d, c = (np.asarray(v).ravel() for v in f(q))
    np.testing.assert_allclose(d, link_clearances(q, disc, L).ravel(), atol=1e-13)
    np.testing.assert_allclose(c, clearance_constraints(q, disc, L, 0.05).ravel(), atol=1e-13)


def test_the_default_margin_is_zero():
    q = np.r_[0.0, 0.0, 0.1, -0.2, 0.3, 0.0, -0.1, 0.2]
    d = link_clearances(q, FIELD, L)
    r = np.array([o.radius for o in FIELD])[:, None]
    np.testing.assert_allclose(clearance_constraints(q, FIELD, L), (d + r) ** 2 - r ** 2,
                               atol=1e-13)


@pytest.mark.parametrize("f", [link_clearances, clearance_constraints, clearance])
def test_n_links_is_checked_against_q(f):
    q = np.zeros(8)
    with pytest.raises(ValueError, match=r"q must have length n_links \+ 2 = 7"):
        f(q, FIELD, L, n_links=5)
    np.testing.assert_array_equal(f(q, FIELD, L, n_links=6), f(q, FIELD, L))


@pytest.mark.parametrize("f", [link_clearances, clearance_constraints, clearance])
@pytest.mark.parametrize("half_length, error, match", [
    (0.0, ValueError, "half_length must be > 0, got 0.0"),
    (-0.2, ValueError, "half_length must be > 0, got -0.2"),
    (np.inf, ValueError, "half_length must be finite"),
    ("0.2", TypeError, "half_length must be a real number"),
])
def test_a_bad_half_length_is_named(f, half_length, error, match):
    with pytest.raises(error, match="^" + match):
        f(np.zeros(8), FIELD, half_length)


@pytest.mark.parametrize("f", [link_clearances, clearance_constraints, clearance,
                               lambda q, obs, l: check_start_clear("q0", q, obs, l)])
def test_bad_obstacles_are_named_obstacles(f):
    with pytest.raises(TypeError, match=r"^obstacles must be a list of obstacles \(Disc\), "
                                        r"got float$"):
        f(np.zeros(8), 3.0, L)


def test_a_negative_margin_is_refused_by_name():
    for margin in (-0.01, -1.0):
        with pytest.raises(ValueError, match=f"^margin must be >= 0, got {margin}"):
            clearance_constraints(np.zeros(8), FIELD, L, margin=margin)
    with pytest.raises(TypeError, match="^margin must be a real number"):
        clearance_constraints(np.zeros(8), FIELD, L, margin="0.1")


def test_obstacle_list_messages_name_the_entry_and_its_type():
    with pytest.raises(TypeError, match=r"^obstacles\[1\] must be an obstacle \(Disc\), got "
                                        r"float$"):
        check_obstacles("obstacles", [Disc((0, 0), 1.0), 3.0])
    with pytest.raises(TypeError, match=r"^field must be a list of obstacles \(Disc\), got "
                                        r"int$"):
        check_obstacles("field", 3)
    for entry in ({"center": [0, 0]}, {"radius": 1.0}, {"center": [0, 0], "radius": 1.0,
                                                          "colour": "red"}):
        with pytest.raises(ValueError, match=r"^obstacles\[0\] must have exactly the keys "
                                             r"'center' and 'radius', got \["):
            check_obstacles("obstacles", [entry])


def test_a_disc_is_stored_as_floats_and_refuses_a_scalar_centre():
    d = Disc((1, 2), 1)
    assert type(d.radius) is float and all(type(c) is float for c in d.center)
    assert d.to_dict() == {"center": [1.0, 2.0], "radius": 1.0}
    assert repr(d) == "Disc(center=(1.0, 2.0), radius=1.0)"
    assert d.describe() == "disc at (1.00, 2.00) m of radius 1.00 m"
    with pytest.raises(TypeError, match=r"^center must be a pair \(x, y\) of finite "
                                        r"numbers \[m\]"):
        Disc("ab", 1.0)
    for center, shape in ((1.0, r"\(\)"), ([[0.0, 0.0]], r"\(1, 2\)")):
        with pytest.raises(ValueError, match=r"^center must be a pair \(x, y\) \[m\], got "
                                             r"shape " + shape):
            Disc(center, 1.0)


def test_a_start_that_touches_a_disc_is_clear_one_inside_is_refused_with_the_depth():
    q = np.zeros(4)                         # two links of length 1: x from -1 to 1
    l = 0.5
    assert clearance(q, [Disc((0.5, 0.5), 0.5)], l) == 0.0    # touching, exactly
    check_start_clear("q0", q, [Disc((0.5, 0.5), 0.5)], l)    # touching is not overlapping
    check_start_clear("q0", q, [Disc((0.5, 1.0), 0.5)], l)    # 0.5 m clear
    with pytest.raises(ValueError, match=r"^q0 overlaps obstacle 0 \(disc at \(0\.50, 0\.40\) "
                                         r"m of radius 0\.50 m\): link 2 is 0\.1 m inside it; "
                                         r"start the robot clear of every obstacle$"):
        check_start_clear("q0", q, [Disc((0.5, 0.4), 0.5)], l)
    check_start_clear("q0", q, [], l)
    with pytest.raises(TypeError, match="^obstacles must be a list"):
        check_start_clear("q0", q, Disc((0.5, 0.4), 0.5), l)


def test_obstacle_file_messages_name_the_file_and_the_value(tmp_path):
    f = tmp_path / "field.json"
    f.write_text("{")
    with pytest.raises(ValueError, match="^" + re.escape(str(f)) + ": not valid JSON"):
        load_obstacles(f)
    with pytest.raises(ValueError, match="^obstacles: not valid JSON"):
        obstacles_from_json("{")
    for text, match in [
            ('{"center": [0, 0]}', r"field\.json: must be a JSON list of discs .*, got a dict$"),
            ('[{"center": [0, 0], "radius": "1"}]',
             r"field\.json: entry 0: radius must be a number, got '1'$"),
            ('[{"center": [0, 0], "radius": true}]',
             r"field\.json: entry 0: radius must be a number, got True$"),
            ('[{"centre": [0, 0], "radius": 1}]',
             r"field\.json\[0\] must have exactly the keys 'center' and 'radius', got "
             r"\['centre', 'radius'\]$"),
            ('[{"center": "ab", "radius": 1}]', r"field\.json\[0\]: center must be a pair"),
            ('[{"center": [0, 0], "radius": 1}, 2]', r"field\.json: entry 1 must be an object")]:
        with pytest.raises(ValueError, match="^" + match):
            obstacles_from_json(text, "field.json")


@pytest.mark.parametrize("point", [(0.6, 0.9), (2.0, 0.0), (-1.0, -1.0)])
def test_segment_distance_takes_a_casadi_symbol_in_any_end_coordinate(point):
    ends = [0.1, -0.2, 1.3, 0.4]             # ax, ay, bx, by
    length_squared = 1.2 ** 2 + 0.6 ** 2
    want = float(segment_distance_squared(*ends, *point, length_squared))
    for i in range(4):
        s = ca.SX.sym("s")
        args = list(ends)
        args[i] = s
        expr = segment_distance_squared(*args, *point, length_squared)
        assert isinstance(expr, ca.SX)
        value = float(ca.Function("f", [s], [expr])(ends[i]))
        assert value == pytest.approx(want, rel=1e-13)


# ------------------------------------------------------------------ refusals, word for word

PASS = np.array([[0.0, -0.3, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]])    # two links, l = 0.5
WORDS = [["a", "b", "c", "d"]] * 2
SHORT = r"q must have length n_links \+ 2 = 5 \(p_x, p_y and 3 link angles\), got length 4$"


@pytest.mark.parametrize("call, error, match", [
    (lambda: interval_clearances(PASS, [Disc((1.3, 0.0), 0.2)], -0.5), ValueError,
     r"half_length must be > 0, got -0\.5$"),
    (lambda: interval_clearances(PASS, [Disc((1.3, 0.0), 0.2)], 0.5, max_pieces=1),
     ValueError, r"max_pieces must be an integer >= 2, got 1$"),
    (lambda: interval_clearances(PASS, [Disc((1.3, 0.0), 0.2)], 0.5, max_pieces=2.0),
     TypeError, r"max_pieces must be an integer, got 2\.0"),
    (lambda: interval_clearances(WORDS, [Disc((1.3, 0.0), 0.2)], 0.5), TypeError,
     r"q must be an array of real numbers, got \[\['a'"),
    (lambda: interval_clearances(PASS, [Disc((1.3, 0.0), 0.2)], 0.5, n_links=3), ValueError,
     SHORT),
    (lambda: motion_clearance(WORDS, [Disc((1.3, 0.0), 0.2)], 0.5), TypeError,
     r"q must be an array of real numbers, got \[\['a'"),
    (lambda: motion_clearance(PASS[:1], [Disc((1.3, 0.0), 0.2)], 0.5, n_links=3), ValueError,
     SHORT),
    (lambda: motion_clearance(PASS, [Disc((1.3, 0.0), 0.2)], 0.5, n_links=3), ValueError,
     SHORT),
    (lambda: motion_clearance(PASS, [Disc((1.3, 0.0), 0.2)], 0.5, tol=0.0), ValueError,
     r"tol must be > 0, got 0\.0$"),
    (lambda: check_start_clear(3, PASS[0], [Disc((1.3, 0.0), 0.2)], 0.5), TypeError,
     r"name must be text \(a str\), got 3 \(int\)$"),
])
def test_the_motion_clearances_refuse_bad_input_word_for_word(call, error, match):
    with pytest.raises(error, match="^" + match):
        call()


def test_two_pieces_an_interval_are_enough_to_bound_it():
    """max_pieces = 2 (the least) still gives a lower bound of the motion's minimum."""
    got = interval_clearances(PASS, [Disc((1.3, 0.0), 0.2)], 0.5, max_pieces=2)
    assert got[0] <= 0.1 + 1e-15 and got[0] > 0.0


def test_obstacle_text_refusals_name_the_argument_and_the_source():
    with pytest.raises(TypeError, match=r"^text must be text \(a str\), got 3 \(int\)$"):
        obstacles_from_json(3)
    with pytest.raises(TypeError, match=r"^source must be text \(a str\), got 3 \(int\)$"):
        obstacles_from_json("[]", 3)
    # empty text is JSON's business, not a refusal of the argument
    with pytest.raises(ValueError, match=r"^obstacles: not valid JSON \(Expecting value"):
        obstacles_from_json("")
    with override(max_obstacle_file_bytes=10):
        with pytest.raises(ValueError, match=r"^f\.json: text size \[characters\] = 22 is "
                                             r"beyond the limit max_obstacle_file_bytes = 10 "):
            obstacles_from_json("[" + " " * 20 + "]", "f.json")
        assert obstacles_from_json("[" + " " * 8 + "]", "f.json") == ()
    deep = "[" * 100_000 + "]" * 100_000
    with pytest.raises(ValueError, match=r"^obstacles: not an obstacle list \(JSON nested too "
                                         r"deeply\)$"):
        obstacles_from_json(deep)


def test_obstacle_file_refusals_name_the_file_and_the_limit(tmp_path):
    with pytest.raises(TypeError, match=r"^filename must be a file name \(str or path\), got "
                                        r"int$"):
        load_obstacles(3)
    with pytest.raises(ValueError, match="^filename must not be empty$"):
        load_obstacles("")
    with pytest.raises(ValueError, match="^" + re.escape(f"{tmp_path}: not a regular file (an "
                                                         "obstacle file is a JSON list of "
                                                         "discs)") + "$"):
        load_obstacles(tmp_path)
    big = tmp_path / "big.json"
    big.write_text("[" + " " * 20 + "]")
    small = Limits(max_obstacle_file_bytes=10)
    with pytest.raises(ValueError, match="^" + re.escape(f"{big}: file size [bytes] = 22 is "
                                                         "beyond the limit "
                                                         "max_obstacle_file_bytes = 10 ")):
        load_obstacles(big, limits=small)
    assert load_obstacles(str(big)) == ()                         # the limit was for one call
    bad = tmp_path / "bad.json"
    bad.write_bytes(b"[\xff]")
    with pytest.raises(ValueError, match="^" + re.escape(f"{bad}: not UTF-8 text (invalid "
                                                         "start byte at byte 1)") + "$"):
        load_obstacles(bad)


@pytest.mark.skipif(not os.path.isfile("/proc/self/status"), reason="needs Linux's /proc")
def test_a_file_larger_than_its_size_says_is_read_no_further_than_the_limit():
    """/proc files are regular and report size 0: the read stops at the limit + 1 bytes and
    the count of what was read is refused."""
    with pytest.raises(ValueError, match=r"^/proc/self/status: file size \[bytes\] = 11 is "
                                         r"beyond the limit max_obstacle_file_bytes = 10 "):
        load_obstacles("/proc/self/status", limits=Limits(max_obstacle_file_bytes=10))


@pytest.mark.parametrize("call, error, match", [
    (lambda: motion_constraints(["a"] * 8, np.zeros(8), FIELD, L), TypeError,
     r"qa must be an array of real numbers, got \['a'"),
    (lambda: rotation_bound(["a"] * 8, np.zeros(8), L), TypeError,
     r"qa must be an array of real numbers, got \['a'"),
    (lambda: motion_constraints(np.zeros(8), np.zeros(8), FIELD, -1.0), ValueError,
     r"half_length must be > 0, got -1\.0$"),
    (lambda: motion_constraints(ca.SX.sym("qa", 8), ca.SX.sym("qb", 6), FIELD, L), ValueError,
     r"qb must have length n_links \+ 2 = 8 \(p_x, p_y and 6 link angles\), got length 6$"),
    (lambda: clearance_constraints(np.zeros(8), FIELD, L, margin=ca.SX.sym("m")), TypeError,
     r"margin may be a CasADi expression only with a CasADi q$"),
])
def test_the_motion_rows_refuse_bad_input_word_for_word(call, error, match):
    with pytest.raises(error, match="^" + match):
        call()


def test_link_distances_squared_are_the_clearances_plus_the_radius_squared_in_numpy_and_casadi():
    rng = np.random.default_rng(7)
    q = np.c_[rng.uniform(-0.5, 0.5, (5, 2)), rng.uniform(-1.0, 1.0, (5, 4))]
    d2 = link_distances_squared(q, FIELD, L)
    assert d2.shape == (5, len(FIELD), 4)
    radius = np.array([o.radius for o in FIELD])[:, None]
    d = link_clearances(q, FIELD, L)
    # sqrt(d2) - r is the clearance: the same numbers up to one rounding of the square root
    np.testing.assert_allclose(np.sqrt(d2) - radius, d, rtol=0, atol=1e-15)
    np.testing.assert_allclose(d2 - radius ** 2, clearance_constraints(q, FIELD, L),
                               rtol=0, atol=1e-15)
    x = ca.SX.sym("q", 6)
    column = ca.Function("d2", [x], [link_distances_squared(x, FIELD, L)])
    for row in q:
        np.testing.assert_allclose(np.asarray(column(row)).ravel(),
                                   link_distances_squared(row, FIELD, L).ravel(),
                                   rtol=1e-14, atol=1e-15)
    assert link_distances_squared(q, (), L).shape == (5, 0, 4)
    with pytest.raises(ValueError, match="half_length"):
        link_distances_squared(q, FIELD, -1.0)
    with pytest.raises(TypeError, match="obstacles must be a list of obstacles"):
        link_distances_squared(q, FIELD[0], L)


def test_check_margin_takes_a_nonnegative_number_or_a_casadi_scalar():
    assert check_margin(0.05) == 0.05 and isinstance(check_margin(1), float)
    m = ca.SX.sym("m")
    assert check_margin(m) is m
    with pytest.raises(ValueError, match="margin must be a scalar, got a CasADi expression "
                                         "of shape \\(2, 1\\)"):
        check_margin(ca.SX.sym("m", 2))
    for bad in (-0.1, float("nan"), "0.1", None):
        with pytest.raises((TypeError, ValueError), match="margin"):
            check_margin(bad)


def test_a_field_beyond_the_obstacle_limit_is_refused_by_name_list_or_stream():
    from snaketutor.obstacles import check_obstacles

    disc = Disc((0.0, 0.0), 0.1)
    beyond = (r" = 3 is beyond the limit max_obstacles = 2 \(snaketutor\.limits\.Limits\); "
              r"if you mean it, raise the limit: limits=Limits\(max_obstacles=\.\.\.\)")
    with override(Limits(max_obstacles=2)):
        assert check_obstacles("field", [disc, disc]) == (disc, disc)       # at the limit
        with pytest.raises(ValueError, match=r"^field: 3 obstacles, at least" + beyond):
            check_obstacles("field", [disc] * 3)
        with pytest.raises(ValueError, match=r"^field: more than 2 obstacles, at least"
                                             + beyond):
            check_obstacles("field", (d for d in [disc] * 3))           # no len()


def test_the_segment_distance_names_each_bad_argument_and_follows_any_symbolic_one():
    args = dict(ax=0.0, ay=0.0, bx=1.0, by=0.0, cx=0.5, cy=0.5, length_squared=1.0)
    for name in ("ax", "ay", "bx", "by", "cx", "cy"):
        with pytest.raises(TypeError, match=f"^{name} must be an array of real numbers, "
                                            "got str$"):
            segment_distance_squared(**{**args, name: "x"})
    assert segment_distance_squared(**args) == pytest.approx(0.25, rel=1e-15)
    for name in ("ax", "ay", "bx", "by"):                  # a symbol in any end of the link
        sym = ca.SX.sym(name)
        d = segment_distance_squared(**{**args, name: sym})
        assert isinstance(d, ca.SX)
        assert float(ca.Function("d", [sym], [d])(args[name])) == pytest.approx(0.25,
                                                                               rel=1e-15)


def test_the_metrics_read_a_dynamic_plants_ticks_and_refuse_malformed_ones_by_name():
    from snaketutor.obstacle_motion import obstacle_metrics

    q = np.zeros((3, 8))
    q[:, 0] = [0.0, 0.1, 0.2]
    disc = [Disc((0.0, 2.0), 0.1)]
    ticks = [np.linspace(q[k], q[k + 1], 4) for k in range(2)]
    along = obstacle_metrics(q, disc, 0.2, ticks=ticks)
    plain = obstacle_metrics(q, disc, 0.2)
    assert along["min_clearance"] == pytest.approx(plain["min_sample_clearance"], abs=1e-12)
    shape = r"must have shape \(n_c \+ 1, 8\) with n_c >= 1 and as many columns as q, got "
    for bad, message in [
            ("ab", r"^ticks must be a sequence of 2 arrays \(one per interval, each of shape "
                   r"\(n_c \+ 1, 8\)\), got str$"),
            (ticks[:1], r"^ticks must be a sequence of 2 arrays .* got list$"),
            ([ticks[0], np.zeros(8)], r"^ticks\[1\] " + shape + r"\(8,\)$"),
            ([ticks[0], np.zeros((1, 8))], r"^ticks\[1\] " + shape + r"\(1, 8\)$"),
            ([ticks[0], np.zeros((3, 7))], r"^ticks\[1\] " + shape + r"\(3, 7\)$"),
            ([ticks[0], np.full((2, 8), np.nan)],
             r"^ticks\[1\] must contain only finite values")]:
        with pytest.raises(ValueError, match=message):
            obstacle_metrics(q, disc, 0.2, ticks=bad)


def test_the_link_end_weights_and_the_interval_bound_refuse_by_name():
    with pytest.raises(ValueError, match=r"^n_links must be an integer >= 2, got 1$"):
        link_end_weights(1, 0.2)
    with override(Limits(max_links=3)):
        with pytest.raises(ValueError, match=r"^n_links = 4 is beyond the limit max_links = 3 "):
            link_end_weights(4, 0.2)
    with pytest.raises(TypeError, match=r"^interval_clearance_bound is numpy only; the MPC's "
                                        r"smooth rows are motion_constraints"):
        interval_clearance_bound(ca.SX.sym("q", 8), np.zeros(8), [Disc((0.0, 2.0), 0.1)], 0.2)


def test_the_motion_rows_check_a_given_number_of_links_numeric_or_symbolic():
    disc = [Disc((0.0, 2.0), 0.1)]
    wrong = (r"^qa must have length n_links \+ 2 = 7 \(p_x, p_y and 5 link angles\), got "
             r"length 8$")
    for qa, qb in [(np.zeros(8), np.zeros(8)), (ca.SX.sym("qa", 8), ca.SX.sym("qb", 8))]:
        with pytest.raises(ValueError, match=wrong):
            motion_constraints(qa, qb, disc, 0.2, n_links=5)
        rows = motion_constraints(qa, qb, disc, 0.2, n_links=6)
        assert rows.shape == motion_constraints(qa, qb, disc, 0.2).shape
