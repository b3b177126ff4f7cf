"""Tests of the shape-fit metrics of Remark 1 (snaketutor.shape_metrics).

Values are computed by hand for straight robots on straight paths (the distance is linear
along a link, so every area is a rectangle or two triangles) and for robots whose joints lie
on a circle (chords: the end errors vanish, the centre errors and areas have closed forms).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from snaketutor.kinematics import link_ends, link_positions
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Circle, Line, Path, Sinusoid
from snaketutor.shape_metrics import (
    link_areas,
    link_distances,
    link_end_errors,
    link_errors,
    normalized_link_errors,
)

N = 6
L_HALF = 0.2


def straight(n, heading, p=(0.0, 0.0)):
    return np.r_[p[0], p[1], np.full(n, heading)]


def chord_robot(radius, n, l, start_angle=0.0):
    """A robot whose joints and ends all lie on the circle |xi| = radius (a regular polygon)."""
    beta = math.asin(l / radius)                 # half the angle a chord of length 2 l subtends
    angles = start_angle + 2 * beta * np.arange(n)
    centres = radius * math.cos(beta) * np.c_[np.cos(angles), np.sin(angles)]
    q = np.r_[centres.mean(axis=0), angles + np.pi / 2]
    return q, beta


def area_linear(d_a, d_b, l):
    """integral over a link of length 2 l of |d| for d linear from d_a to d_b (by hand)."""
    if d_a * d_b >= 0:
        return l * (abs(d_a) + abs(d_b))          # a trapezoid
    return l * (d_a**2 + d_b**2) / (abs(d_a) + abs(d_b))   # two triangles


# ------------------------------------------------------------------ the link errors e_p
def test_link_errors_match_the_mpc_and_the_formula():
    rng = np.random.default_rng(0)
    path = Sinusoid()
    mpc = ShapeMPC(path, horizon=0.1)
    for _ in range(5):
        q = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-0.5, 0.5, N)]
        X, Y = link_positions(q, L_HALF)
        expected = Y - np.sin(X)                            # (8a) for Phi = y - sin x
        np.testing.assert_allclose(link_errors(path, q, L_HALF), expected, atol=1e-14)
        np.testing.assert_allclose(mpc.link_errors(q), expected, atol=1e-14)
        np.testing.assert_allclose(np.asarray(mpc.functions["link_errors"](q)).ravel(),
                                   expected, atol=1e-14)


def test_closed_form_metrics_are_the_same_for_numpy_and_casadi():
    rng = np.random.default_rng(1)
    path = Sinusoid(0.8, 1.3)
    qs = ca.SX.sym("q", N + 2)
    funcs = {
        "e_p": (link_errors, ca.Function("e", [qs], [link_errors(path, qs, L_HALF)])),
        "normalized": (normalized_link_errors,
                       ca.Function("n", [qs], [normalized_link_errors(path, qs, L_HALF)])),
        "ends": (lambda p, q, l: np.concatenate(link_end_errors(p, q, l)),
                 ca.Function("b", [qs], [ca.vertcat(*link_end_errors(path, qs, L_HALF))])),
    }
    for _ in range(5):
        q = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-1, 1, N)]
        for name, (numeric, symbolic) in funcs.items():
            np.testing.assert_allclose(np.asarray(symbolic(q)).ravel(), numeric(path, q, L_HALF),
                                       atol=1e-13, err_msg=name)


# ------------------------------------------------------------------ straight robot, straight path
@pytest.mark.parametrize("slope, intercept", [(0.0, 0.0), (0.5, -0.3), (-2.0, 1.0)])
def test_parallel_robot_on_a_line(slope, intercept):
    """A straight robot parallel to the line at signed distance d: every metric is d-ish."""
    d = 0.15
    path = Line(slope, intercept)
    alpha = math.atan(slope)
    normal = np.array([-math.sin(alpha), math.cos(alpha)])   # grad Phi / ||grad Phi||
    p = np.array([0.4, 0.4 * slope + intercept]) + d * normal
    q = straight(N, alpha, p)
    np.testing.assert_allclose(link_errors(path, q, L_HALF), d * math.hypot(1, slope), atol=1e-12)
    np.testing.assert_allclose(normalized_link_errors(path, q, L_HALF), d, atol=1e-12)
    np.testing.assert_allclose(link_distances(path, q, L_HALF), d, atol=1e-12)
    tail, head = link_end_errors(path, q, L_HALF)
    np.testing.assert_allclose(tail, d * math.hypot(1, slope), atol=1e-12)
    np.testing.assert_allclose(head, d * math.hypot(1, slope), atol=1e-12)
    np.testing.assert_allclose(link_areas(path, q, L_HALF), 2 * L_HALF * d, atol=1e-12)


def test_straight_robot_across_a_line_by_hand():
    """The x-axis (Phi = y), a straight robot at 40 deg whose body crosses it inside link 3."""
    path = Line(0.0)
    alpha = math.radians(40.0)
    shift = 0.13                                   # move the robot along its own axis [m]
    p = shift * np.array([math.cos(alpha), math.sin(alpha)])
    q = straight(N, alpha, p)
    (xt, yt), (xh, yh) = link_ends(q, L_HALF)
    X, Y = link_positions(q, L_HALF)
    # on Phi = y the signed distance is y; along the body it is linear
    expected = np.array([area_linear(a, b, L_HALF) for a, b in zip(yt, yh, strict=True)])
    crossing = int(np.nonzero(yt * yh < 0)[0][0])
    assert crossing == 2                              # link 3 crosses, at an interior point
    np.testing.assert_allclose(link_areas(path, q, L_HALF), expected, atol=1e-13)
    # the crossing link's area by the triangle formula, fully by hand
    s0 = -Y[crossing] / math.sin(alpha)             # arc length of the crossing from the centre
    a, b = L_HALF + s0, L_HALF - s0
    assert link_areas(path, q, L_HALF)[crossing] == pytest.approx(
        0.5 * math.sin(alpha) * (a**2 + b**2), abs=1e-13)
    np.testing.assert_allclose(link_errors(path, q, L_HALF), Y, atol=1e-14)
    np.testing.assert_allclose(link_distances(path, q, L_HALF), Y, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    slope=st.floats(-3, 3), intercept=st.floats(-1, 1),
    heading=st.floats(-math.pi, math.pi), px=st.floats(-1, 1), py=st.floats(-1, 1),
    n=st.integers(2, 7), l=st.floats(0.05, 0.5),
)
def test_areas_of_straight_robots_on_lines(slope, intercept, heading, px, py, n, l):
    path = Line(slope, intercept)
    q = straight(n, heading, (px, py))
    (xt, yt), (xh, yh) = link_ends(q, l)
    g = math.hypot(1.0, slope)
    d_t = (yt - slope * xt - intercept) / g          # signed distances of the ends
    d_h = (yh - slope * xh - intercept) / g
    expected = np.array([area_linear(a, b, l) for a, b in zip(d_t, d_h, strict=True)])
    np.testing.assert_allclose(link_areas(path, q, l), expected, rtol=1e-9, atol=1e-12)
    # on a line Phi / ||grad Phi|| is the exact signed distance
    np.testing.assert_allclose(normalized_link_errors(path, q, l), link_distances(path, q, l),
                               atol=1e-9)


def test_a_vertical_link_centred_on_the_x_axis_has_area_l_squared():
    """Phi = y through the centre of a vertical link, which is an interior scan point (s = 0):
    the distance |s| has its kink there, and the area is exactly l^2 (two triangles)."""
    l = 0.5
    q = np.array([0.0, l, math.pi / 2, math.pi / 2])      # link 1 centred on the origin
    np.testing.assert_allclose(link_positions(q, l)[1], [0.0, 2 * l], rtol=0, atol=0)
    areas = link_areas(Line(0.0), q, l)
    assert areas[0] == pytest.approx(l**2, rel=1e-14)      # integral_{-l}^{l} |s| ds
    assert areas[1] == pytest.approx(4 * l**2, rel=1e-14)  # a rectangle: 2 l times 2 l


@pytest.mark.parametrize("where", ["scan", "near_end"])
def test_crossings_at_scan_points_and_near_the_ends_of_a_link(where):
    """A vertical link and a horizontal line y = b crossing it exactly at a scan point (the first
    and last interior ones, the middle one) or inside the first or last scan interval: the kink
    of the distance is found exactly, so the area is the two triangles' to rounding."""
    l, scan = 0.5, 65            # dyadic numbers throughout, so that Phi is exactly 0 there
    q = np.array([0.3, -0.25, math.pi / 2, math.pi / 2])
    (_, yt), (_, yh) = link_ends(q, l)
    s = np.linspace(-l, l, scan)
    Yc = link_positions(q, l)[1][0]
    if where == "scan":
        offsets = [s[1], s[2], s[scan // 2 + 1], s[-3], s[-2]]
    else:
        step = s[1] - s[0]
        offsets = [-l + 0.01 * step, -l + 0.37 * step, l - 0.41 * step, l - 0.02 * step]
    for offset in offsets:
        b = Yc + offset                                      # y = b crosses link 1 at s = offset
        path = Line(0.0, intercept=b)
        if where == "scan":
            assert path.phi(0.3, Yc + offset) == 0.0         # an exact zero of Phi at a scan point
        expected = [area_linear(ya - b, yb - b, l) for ya, yb in zip(yt, yh, strict=True)]
        np.testing.assert_allclose(link_areas(path, q, l, scan=scan), expected,
                                   rtol=1e-13, atol=1e-15, err_msg=f"crossing at s = {offset}")


def test_zigzag_with_every_centre_on_the_path():
    """theta_i = +-alpha alternately: all link centres lie on y = 0, every link crosses it.

    e_p is exactly zero although the robot is a zigzag; the end errors are -+ l sin(alpha)
    and each link's area is two triangles, l^2 sin(alpha).
    """
    alpha = math.radians(12.5)
    theta = alpha * (-1.0) ** np.arange(N)
    q = np.r_[0.3, 0.0, theta]
    path = Line(0.0)
    np.testing.assert_allclose(link_errors(path, q, L_HALF), 0.0, atol=1e-15)
    tail, head = link_end_errors(path, q, L_HALF)
    np.testing.assert_allclose(np.abs(tail), L_HALF * math.sin(alpha), atol=1e-15)
    np.testing.assert_allclose(head, -tail, atol=1e-15)
    np.testing.assert_allclose(link_areas(path, q, L_HALF), L_HALF**2 * math.sin(alpha),
                               atol=1e-14)


# ------------------------------------------------------------------ chords of a circle
@pytest.mark.parametrize("radius", [0.5, 1.0, 3.0])
def test_robot_on_the_chords_of_a_circle(radius):
    q, beta = chord_robot(radius, N, L_HALF, start_angle=0.4)
    path = Circle(radius)
    h = radius * math.cos(beta)                      # distance of a chord's midpoint from 0
    tail, head = link_end_errors(path, q, L_HALF)
    np.testing.assert_allclose(tail, 0.0, atol=1e-13)      # every joint is on the circle
    np.testing.assert_allclose(head, 0.0, atol=1e-13)
    np.testing.assert_allclose(link_errors(path, q, L_HALF), h**2 - radius**2, atol=1e-13)
    np.testing.assert_allclose(link_errors(path, q, L_HALF), -L_HALF**2, atol=1e-13)
    np.testing.assert_allclose(link_distances(path, q, L_HALF), h - radius, atol=1e-12)
    np.testing.assert_allclose(normalized_link_errors(path, q, L_HALF),
                               (h**2 - radius**2) / (2 * h), atol=1e-13)
    # area: integral_{-l}^{l} (R - sqrt(h^2 + s^2)) ds, by hand
    exact = L_HALF * radius - h**2 * math.log((L_HALF + radius) / h)
    np.testing.assert_allclose(link_areas(path, q, L_HALF), exact, rtol=1e-12, atol=1e-15)


def test_area_quadrature_converges_on_a_curved_path():
    rng = np.random.default_rng(2)
    path = Sinusoid()
    q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-0.6, 0.6, N)]
    coarse = link_areas(path, q, L_HALF, samples=8)
    fine = link_areas(path, q, L_HALF, samples=32, scan=257)
    np.testing.assert_allclose(coarse, fine, atol=1e-10)


def test_potential_bounds_the_distance_on_the_sinusoid():
    """For Phi = y - sin x, |Phi| is the vertical distance to the path: never below the distance."""
    rng = np.random.default_rng(3)
    path = Sinusoid()
    for _ in range(5):
        q = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-1, 1, N)]
        e = link_errors(path, q, L_HALF)
        d = link_distances(path, q, L_HALF)
        assert np.all(np.abs(d) <= np.abs(e) + 1e-12)
        assert np.all(np.sign(d) == np.sign(e))
        # and the area is at most the integral of |Phi| along the link
        s, w = np.polynomial.legendre.leggauss(64)
        X, Y = link_positions(q, L_HALF)
        th = q[2:]
        pts_x = X[:, None] + L_HALF * s * np.cos(th)[:, None]
        pts_y = Y[:, None] + L_HALF * s * np.sin(th)[:, None]
        upper = L_HALF * (np.abs(path.phi(pts_x, pts_y)) * w).sum(axis=1)
        assert np.all(link_areas(path, q, L_HALF) <= upper + 1e-6)


def test_far_from_the_path_the_window_grows():
    q = straight(N, 0.0, (10.0, 0.0))                # robot along x, 10 m from a unit circle
    X, _ = link_positions(q, L_HALF)
    np.testing.assert_allclose(link_distances(Circle(1.0), q, L_HALF), X - 1.0, atol=1e-9)
    np.testing.assert_allclose(
        link_distances(Circle(1.0), q, L_HALF, window=(-12, 12, -12, 12)), X - 1.0, atol=1e-9)


def test_batches_equal_one_by_one():
    rng = np.random.default_rng(4)
    path = Sinusoid()
    qs = np.c_[rng.uniform(-1, 1, (3, 2)), rng.uniform(-0.5, 0.5, (3, N))]
    for f in (link_errors, normalized_link_errors, link_distances, link_areas):
        batch = f(path, qs, L_HALF)
        assert batch.shape == (3, N)
        for i in range(3):
            np.testing.assert_allclose(batch[i], f(path, qs[i], L_HALF), atol=1e-12)
    tail, head = link_end_errors(path, qs, L_HALF)
    assert tail.shape == head.shape == (3, N)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("func", [link_errors, link_end_errors, normalized_link_errors,
                                  link_distances, link_areas])
def test_bad_input_is_refused_by_name(func):
    q = straight(N, 0.0)
    with pytest.raises(TypeError, match="path must be"):
        func("y - sin(x)", q, L_HALF)
    with pytest.raises(ValueError, match="half_length must be > 0"):
        func(Sinusoid(), q, 0.0)
    with pytest.raises(ValueError, match="q must have length"):
        func(Sinusoid(), np.zeros(3), L_HALF)
    with pytest.raises(ValueError, match="q must contain only finite"):
        func(Sinusoid(), np.r_[np.nan, q[1:]], L_HALF)
    with pytest.raises(ValueError, match="n_links"):
        func(Sinusoid(), q, L_HALF, n_links=5)


def test_bad_options_of_the_numerical_metrics():
    q = straight(N, 0.0)
    with pytest.raises(ValueError, match="samples"):
        link_areas(Sinusoid(), q, L_HALF, samples=0)
    with pytest.raises(ValueError, match="scan"):
        link_areas(Sinusoid(), q, L_HALF, scan=1)
    with pytest.raises(ValueError, match="window"):
        link_areas(Sinusoid(), q, L_HALF, window=(1, 0, 0, 1))
    with pytest.raises(ValueError, match="window"):
        link_distances(Sinusoid(), q, L_HALF, window=(0, 1))
    with pytest.raises(ValueError, match="resolution"):
        link_distances(Sinusoid(), q, L_HALF, resolution=3)
    with pytest.raises(TypeError, match="no closed form"):
        link_areas(Sinusoid(), ca.SX.sym("q", N + 2), L_HALF)
    with pytest.raises(ValueError, match="grad Phi vanishes"):
        normalized_link_errors(Circle(1.0), np.r_[0.5, 0.0, 0.0, 0.0], 0.5)
    with pytest.raises(ValueError, match="the path has no point within"):
        link_distances(Path.from_expression("x**2 + y**2 + 1"), q, L_HALF)


# ------------------------------------------------------------------ the chord configuration
@pytest.mark.parametrize("path, start", [(Sinusoid(), (-1.2, math.sin(-1.2))),
                                         (Circle(1.5), (1.5, 0.0)),
                                         (Line(-0.7, 0.2), (0.3, 0.0))])
@pytest.mark.parametrize("h", [1, -1])
def test_chord_configuration_puts_every_joint_on_the_path(path, start, h):
    from snaketutor.shape_metrics import chord_configuration

    q = chord_configuration(path, start, N, L_HALF, h=h)
    tail, head = link_end_errors(path, q, L_HALF)
    np.testing.assert_allclose(tail, 0.0, atol=1e-12)
    np.testing.assert_allclose(head, 0.0, atol=1e-12)
    (xt, yt), (xh, yh) = link_ends(q, L_HALF)
    np.testing.assert_allclose(xh[:-1], xt[1:], atol=1e-12)       # a connected chain
    np.testing.assert_allclose(yh[:-1], yt[1:], atol=1e-12)
    # the tail end is the start's projection; the body travels in the direction h
    _, gx, gy = path.phi_and_grad(xt[0], yt[0])
    tangent = h * np.array([-float(gy), float(gx)])
    assert np.dot(tangent, [math.cos(q[2]), math.sin(q[2])]) > 0


def test_chord_configuration_travels_in_direction_minus_one_by_default():
    """The default h is -1, which on the paper's sinusoid is +x: the head is ahead in x."""
    from snaketutor.shape_metrics import chord_configuration

    path, start = Sinusoid(), (0.0, 0.0)
    q = chord_configuration(path, start, N, L_HALF)
    np.testing.assert_array_equal(q, chord_configuration(path, start, N, L_HALF, h=-1))
    assert not np.allclose(q, chord_configuration(path, start, N, L_HALF, h=1))
    X, _ = link_positions(q, L_HALF)
    assert np.all(np.diff(X) > 0)                       # tail to head along +x
    assert np.all(np.cos(q[2:]) > 0)
    # the first link leaves the origin along the tangent h R(pi/2) grad Phi = -(-1, -1)
    assert q[2] == pytest.approx(math.pi / 4, abs=0.2)


def test_chord_configuration_on_a_circle_is_the_regular_polygon():
    from snaketutor.shape_metrics import chord_configuration

    q = chord_configuration(Circle(1.0), (1.0, 0.0), N, L_HALF, h=1)
    beta = math.asin(L_HALF)
    # h = +1 on x^2 + y^2 - 1 runs counter-clockwise from (1, 0); each chord turns by 2 beta
    np.testing.assert_allclose(np.diff(q[2:]), 2 * beta, atol=1e-12)
    assert q[2] == pytest.approx(math.pi / 2 + beta, abs=1e-12)


def test_chord_configuration_refuses_impossible_requests():
    from snaketutor.shape_metrics import chord_configuration

    with pytest.raises(ValueError, match="no point of the path at distance"):
        chord_configuration(Circle(0.1), (0.1, 0.0), N, L_HALF)      # diameter < a link
    with pytest.raises(ValueError, match="start must be a point"):
        chord_configuration(Sinusoid(), (0.0, 0.0, 0.0), N, L_HALF)
    with pytest.raises(ValueError, match="h must be"):
        chord_configuration(Sinusoid(), (0.0, 0.0), N, L_HALF, h=0)
    with pytest.raises(ValueError, match="n_links"):
        chord_configuration(Sinusoid(), (0.0, 0.0), 1, L_HALF)


def _roots_around(path, joint, l, centre):
    """Every link angle psi in centre +- 90 deg at which Phi(joint + 2 l (cos, sin)(psi)) = 0,
    by a dense brute-force scan (to about 1e-5 rad)."""
    psi = centre + np.linspace(-np.pi / 2, np.pi / 2, 200_001)
    f = path.phi(joint[0] + 2 * l * np.cos(psi), joint[1] + 2 * l * np.sin(psi))
    k = np.nonzero(f[:-1] * f[1:] <= 0.0)[0]
    return 0.5 * (psi[k] + psi[k + 1])


@pytest.mark.parametrize("path, start, h", [
    (Sinusoid(0.05, 20.0), (0.0, 0.0), -1),              # many candidate joints per link
    (Path.from_expression("y - 0.5*x - 0.05*sin(20*x)"), (0.0, 0.0), 1),
    (Sinusoid(), (math.pi / 2 - 0.01, math.sin(math.pi / 2 - 0.01)), -1),   # at a crest
])
def test_chord_configuration_takes_the_root_closest_to_the_previous_angle(path, start, h):
    """Each joint is the path point 2 l ahead whose angle is closest to the previous link's
    (the first link's: the tangent h R(pi/2) grad Phi), among all within +- 90 deg."""
    from snaketutor.shape_metrics import chord_configuration

    n, l = 4, 0.2
    q = chord_configuration(path, start, n, l, h=h)
    (xt, yt), _ = link_ends(q, l)
    _, gx, gy = path.phi_and_grad(xt[0], yt[0])
    previous = math.atan2(h * float(gx), -h * float(gy))
    for i in range(n):
        roots = _roots_around(path, (xt[i], yt[i]), l, previous)
        assert len(roots) >= 1
        nearest = roots[np.argmin(np.abs(roots - previous))]
        assert q[2 + i] == pytest.approx(nearest, abs=1e-4), f"link {i + 1}"
        previous = q[2 + i]


@pytest.mark.parametrize("h", [1, -1])
def test_chord_configuration_follows_a_turn_of_70_degrees_per_link(h):
    """A circle on which consecutive chords turn by 2 beta = 70 deg: within the +- 90 deg that
    each joint searches, so every link is found."""
    from snaketutor.shape_metrics import chord_configuration

    beta = math.radians(35.0)
    radius = L_HALF / math.sin(beta)
    q = chord_configuration(Circle(radius), (radius, 0.0), N, L_HALF, h=h)
    np.testing.assert_allclose(np.diff(q[2:]), h * 2 * beta, atol=1e-12)


def test_chord_configuration_projects_the_start_onto_the_path():
    """The tail end is the start itself when it is on the path, the radial projection on a
    circle, and some point of the path (Newton steps) on the sinusoid."""
    from snaketutor.shape_metrics import chord_configuration

    for path, start, tail in [(Line(0.0), (0.5, 0.0), (0.5, 0.0)),
                              (Circle(1.0), (2.0, 0.0), (1.0, 0.0)),
                              (Circle(1.0), (0.0, -0.25), (0.0, -1.0))]:
        q = chord_configuration(path, start, 2, L_HALF)
        (xt, yt), _ = link_ends(q, L_HALF)
        assert (xt[0], yt[0]) == pytest.approx(tail, abs=1e-12)
    q = chord_configuration(Sinusoid(), (0.5, 0.2), 3, L_HALF)
    (xt, yt), _ = link_ends(q, L_HALF)
    assert abs(float(Sinusoid().phi(xt[0], yt[0]))) <= 1e-12
    assert math.hypot(xt[0] - 0.5, yt[0] - 0.2) < 0.3


def test_chord_configuration_options_at_their_limits():
    from snaketutor.shape_metrics import chord_configuration

    line = Line(0.0)
    q2 = chord_configuration(line, (0.5, 0.0), 2, L_HALF)             # N = 2 is allowed
    np.testing.assert_allclose(q2, [0.5 + 2 * L_HALF, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(chord_configuration(line, (0.5, 0.0), 2, L_HALF, scan=3), q2,
                               atol=1e-12)                            # scan = 3 is allowed


@pytest.mark.parametrize("args, kwargs, error, message", [
    ((Sinusoid(), (0.0, 0.0), 1, L_HALF), {}, ValueError, r"^n_links must be an integer >= 2"),
    ((Sinusoid(), (0.0, 0.0), N, 0.0), {}, ValueError, r"^half_length must be > 0, got 0.0"),
    ((Sinusoid(), (0.0, 0.0), N, -0.2), {}, ValueError, r"^half_length must be > 0"),
    ((Sinusoid(), (0.0, np.nan), N, L_HALF), {}, ValueError, r"^start must contain only finite"),
    ((Sinusoid(), (0.0, 0.0), N, L_HALF), {"scan": 2}, ValueError,
     r"^scan must be an integer >= 3, got 2"),
    ((Circle(1.0), (0.0, 0.0), N, L_HALF), {}, ValueError,
     r"^grad Phi vanishes at \(.*0\.0\), .*0\.0\)\): cannot project start onto the path$"),
    ((Path.from_expression("x**2 + y**2 + 1"), (1.0, 1.0), N, L_HALF), {}, ValueError,
     r"^start \(.*1\.0\), .*1\.0\)\) could not be projected onto the path$"),
    ((Circle(0.123456), (0.123456, 0.0), N, L_HALF), {}, ValueError,
     r"^no point of the path at distance 2 l = 0\.4 m ahead of joint 0 "
     r"\(at \(.*0\.1235\), .*0\.0\)\)\): the path ends or turns too sharply there$"),
])
def test_chord_configuration_refusals_say_what_and_where(args, kwargs, error, message):
    from snaketutor.shape_metrics import chord_configuration

    with pytest.raises(error, match=message):
        chord_configuration(*args, **kwargs)


def test_scan_decides_whether_two_close_crossings_are_found():
    """A link that crosses a small circle twice: scanned at 65 points both kinks are found and
    the area is exact; scanned at its two ends only (scan = 2, allowed) neither is."""
    from scipy.integrate import quad

    q = np.array([0.05, 0.0, math.pi / 2, math.pi / 2, math.pi / 2])   # link 2 through x = 0.05
    l = 0.25
    c = math.sqrt(0.1**2 - 0.05**2)                                     # the crossings, s = +-c
    exact = quad(lambda s: abs(0.1 - math.hypot(0.05, s)), -l, l, points=[-c, c],
                 epsabs=1e-15, epsrel=1e-14)[0]
    assert link_areas(Circle(0.1), q, l)[1] == pytest.approx(exact, abs=1e-10)
    assert abs(link_areas(Circle(0.1), q, l, scan=2)[1] - exact) > 1e-5
    # one node per piece (samples = 1) is exact for a straight path
    q_line = straight(3, 0.3, (0.1, 0.05))
    np.testing.assert_allclose(link_areas(Line(0.0), q_line, L_HALF, samples=1),
                               link_areas(Line(0.0), q_line, L_HALF), rtol=1e-13)


def test_the_window_limits_the_path_points_that_count():
    """Only path points inside the window count: the x-axis seen through x in [5, 6] is the
    segment from (5, 0) to (6, 0), whose nearest point to a link centre is (5, 0)."""
    q = straight(2, 0.0, (0.0, 1.0))
    X, Y = link_positions(q, L_HALF)
    window = (5.0, 6.0, -1.0, 2.0)
    np.testing.assert_allclose(link_distances(Line(0.0), q, L_HALF, window=window),
                               np.hypot(5.0 - X, Y), rtol=1e-9)
    np.testing.assert_allclose(link_distances(Line(0.0), q, L_HALF), Y, atol=1e-12)
    # resolution = 10, the smallest allowed grid, still gives the exact distance
    np.testing.assert_allclose(link_distances(Line(0.0), q, L_HALF, resolution=10), Y,
                               atol=1e-12)
    areas = link_areas(Line(0.0), q, L_HALF, window=window)
    assert np.all(areas > 2 * L_HALF * 4.0)                  # every node is over 4 m away


def test_metrics_take_a_casadi_dm_as_numbers():
    q = straight(3, 0.4, (0.2, -0.1))
    np.testing.assert_array_equal(link_errors(Line(0.5), ca.DM(q), L_HALF),
                                  link_errors(Line(0.5), q, L_HALF))


def test_casadi_normalized_errors_on_a_circle():
    """Phi / ||grad Phi|| through CasADi where grad Phi has both components (on the sinusoid
    dPhi/dy = 1 hides a wrong square)."""
    q = np.array([0.3, 1.2, 0.4, -0.3, 0.2])
    qs = ca.SX.sym("q", 5)
    f = ca.Function("f", [qs], [normalized_link_errors(Circle(1.0), qs, L_HALF)])
    np.testing.assert_allclose(np.asarray(f(q)).ravel(),
                               normalized_link_errors(Circle(1.0), q, L_HALF), rtol=1e-13)


@pytest.mark.parametrize("call, error, message", [
    (lambda: link_distances(Line(0.0), ca.SX.sym("q", 4), L_HALF), TypeError,
     r"^q must be a numpy configuration here: this metric has no closed form, so it cannot be "
     r"a CasADi expression \(Remark 1 in the paper\)$"),
    (lambda: link_errors(Line(0.0), 3.0, L_HALF), ValueError,
     r"^q must be a configuration \(p_x, p_y, theta_1\.\.theta_N\), got a scalar$"),
    (lambda: link_errors(Line(0.0), ca.SX.sym("q", 5), L_HALF, 2), ValueError,
     r"^q must have length n_links \+ 2 = 4"),
    (lambda: link_distances(Line(0.0), np.zeros(5), L_HALF, 2), ValueError,
     r"^q must have length n_links \+ 2 = 4"),
    (lambda: link_areas(Line(0.0), np.zeros(5), L_HALF, 2), ValueError,
     r"^q must have length n_links \+ 2 = 4"),
    (lambda: link_distances(Line(0.0), np.zeros(4), L_HALF, window="abcd"), ValueError,
     r"^window must be None or \(x_min, x_max, y_min, y_max\) in metres, got 'abcd'$"),
    (lambda: link_distances(Line(0.0), np.zeros(4), L_HALF, window=(0, 1, 0, np.inf)),
     ValueError, r"^window must be None or four finite numbers \(x_min, x_max, y_min, y_max\), "),
    (lambda: link_distances(Line(0.0), np.zeros(4), L_HALF, window=(0, 0, 0, 1)), ValueError,
     r"^window must have x_min < x_max and y_min < y_max, got \(0, 0, 0, 1\)$"),
    (lambda: link_distances(Line(0.0), np.zeros(4), L_HALF, window=(0, 1, 1, 1)), ValueError,
     r"^window must have x_min < x_max"),
    (lambda: link_distances(Line(0.0), np.zeros(4), L_HALF, window=(1, 0, 0, 1)), ValueError,
     r"^window must have x_min < x_max"),
    (lambda: link_distances(Line(0.0), np.zeros(4), L_HALF, resolution=9), ValueError,
     r"^resolution must be an integer >= 10, got 9$"),
    (lambda: normalized_link_errors(Circle(1.0), np.r_[0.5, 0.0, 0.0, 0.0], 0.5), ValueError,
     r"^grad Phi vanishes at a link centre: Phi / \|\|grad Phi\|\| is undefined there$"),
    (lambda: link_distances(Path.from_expression("x**2 + y**2 + 1"),
                            np.r_[3.0, 0.0, np.zeros(6)], 0.2), ValueError,
     r"^the path has no point within 256 m of the robot \(searched a window grown 8 times\); "
     r"pass window=\(x_min, x_max, y_min, y_max\) to say where to look$"),
    (lambda: link_areas(Line(0.0), np.zeros(4), L_HALF, samples=0), ValueError,
     r"^samples must be an integer >= 1, got 0$"),
    (lambda: link_areas(Line(0.0), np.zeros(4), L_HALF, scan=1), ValueError,
     r"^scan must be an integer >= 2, got 1$"),
    (lambda: link_areas(Line(0.0), np.zeros(4), 0.0), ValueError,
     r"^half_length must be > 0, got 0.0$"),
])
def test_refusals_of_the_metrics_say_what_they_got(call, error, message):
    with pytest.raises(error, match=message):
        call()


def test_distances_grow_the_window_until_the_path_is_inside(monkeypatch):
    """With window=None the search window is the link centres' bounding box grown by a margin
    of max(1 m, the box's extent), doubled until the path is inside and no farther than the
    window's edge; a given window and the resolution are handed to distance_to_path as they
    are."""
    from snaketutor import shape_metrics
    from snaketutor.paths import distance_to_path

    calls = []

    def spy(path, x, y, *, window, resolution=400, newton_steps=30):
        calls.append((tuple(float(w) for w in window), resolution))
        return distance_to_path(path, x, y, window=window, resolution=resolution,
                                newton_steps=newton_steps)

    monkeypatch.setattr(shape_metrics, "distance_to_path", spy)
    q = np.r_[3.0, -1.0, 0.0, 0.0, 0.0]           # centres (2.5, 3, 3.5) at y = -1: extent 1 m
    far = Line(0.0, intercept=9.0)
    np.testing.assert_allclose(link_distances(far, q, 0.25, resolution=50), -10.0, atol=1e-9)
    assert [c[1] for c in calls] == [50] * 5
    np.testing.assert_allclose([c[0] for c in calls],
                               [(2.5 - m, 3.5 + m, -1.0 - m, -1.0 + m) for m in (1, 2, 4, 8, 16)])
    calls.clear()
    np.testing.assert_allclose(link_areas(far, q, 0.25, window=(0, 5, 0, 10), resolution=30),
                               0.5 * 10.0, atol=1e-9)
    assert set(calls) == {((0.0, 5.0, 0.0, 10.0), 30)}
    calls.clear()
    q_wide = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # centres -2..2 at y = 0: extent 4 m
    np.testing.assert_allclose(link_distances(far, q_wide, 0.5), -9.0, atol=1e-9)
    np.testing.assert_allclose([c[0] for c in calls],
                               [(-2.0 - m, 2.0 + m, -m, m) for m in (4, 8, 16)])
    assert [c[1] for c in calls] == [400] * 3


def test_resolution_must_be_an_integer():
    with pytest.raises(ValueError) as err:
        link_distances(Line(0.0), np.zeros(4), L_HALF, resolution=20.0)
    assert str(err.value) == "resolution must be an integer >= 10, got 20.0"
    with pytest.raises(ValueError) as err:
        link_areas(Line(0.0), np.zeros(4), L_HALF, resolution=True)
    assert str(err.value) == "resolution must be an integer >= 10, got True"


def test_chord_configuration_takes_the_nearest_of_two_roots_on_two_lines():
    """Two parallel lines 0.27 m apart: from a joint on the first, the circle of radius 2 l
    meets the second line 0.735 rad below the first one's direction too; the chord stays on the
    first line (the root nearest the previous angle, not the smallest or the first found)."""
    from snaketutor.shape_metrics import chord_configuration

    path = Path.from_expression("(y - 0.5*x)*(y - 0.5*x + 0.3)")
    l = 0.2
    q = chord_configuration(path, (0.0, 0.0), 4, l)
    np.testing.assert_allclose(q[2:], math.atan(0.5), atol=1e-12)
    (xt, yt), _ = link_ends(q, l)
    for i in range(4):   # the other root is really there, ahead within +-90 degrees
        roots = _roots_around(path, (xt[i], yt[i]), l, q[2 + i])
        np.testing.assert_allclose(roots[[0, -1]], [math.atan(0.5) - math.asin(0.3 / 1.25**0.5
                                                     / (2 * l)), math.atan(0.5)], atol=1e-4)


def test_link_areas_documented_defaults():
    """samples = 16, scan = 65 and resolution = 400 unless said otherwise (bit for bit)."""
    q = np.r_[0.3, 0.2, 0.4, -0.3, 0.9, 0.1]
    default = link_areas(Sinusoid(), q, 0.5)
    assert np.array_equal(default, link_areas(Sinusoid(), q, 0.5, samples=16, scan=65,
                                              resolution=400))
    assert not np.array_equal(default, link_areas(Sinusoid(), q, 0.5, samples=17))
