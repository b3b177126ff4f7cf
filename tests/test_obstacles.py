"""Obstacles and the exact segment clearance (snaketutor.obstacles)."""

from __future__ import annotations

import json
import re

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
    for center in (1.0, [[0.0, 0.0]]):
        with pytest.raises(TypeError, match=r"^center must be a pair \(x, y\) of finite "
                                            r"numbers \[m\]"):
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
