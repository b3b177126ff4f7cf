"""Tests of snaketutor.book.draw.sketches: the sketches carry the labels they promise, at fonts
of at least 9 pt, in a figure no wider than the book's column, and their geometry is the
kinematics': the ends at the half-length from the centre, the centres from (4)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from snaketutor.book.draw.sketches import chain_sketch, link_sketch  # noqa: E402
from snaketutor.kinematics import link_positions  # noqa: E402

LINK_LABELS = (
    "link $i$",
    "link $i+1$",
    r"$\theta_i$",
    r"$\theta_{i+1}$",
    r"$\phi_i = \theta_i - \theta_{i+1}$",
    "$(X_i, Y_i)$",
    "$(X_{i+1}, Y_{i+1})$",
    "tail-side end",
    "head-side end = joint $i$",
    r"$(X_i - l\cos\theta_i,\ Y_i - l\sin\theta_i)$",
    r"$(X_i + l\cos\theta_i,\ Y_i + l\sin\theta_i)$",
)

CHAIN_LABELS = (
    r"$\mathbf{p} = (p_x, p_y)$",
    "the mean of the centres",
    "$(X_1, Y_1)$",
    "$(X_N, Y_N)$",
    "link 1 (tail)",
    "(head)",
    "joints: the ends meet",
    "offsets",
    r"$\theta_1$",
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def texts_of(ax):
    """Every text artist of the axes: plain texts and annotations."""
    return [t for t in ax.texts if t.get_text()]


@pytest.mark.parametrize("sketch, labels", [(link_sketch, LINK_LABELS),
                                            (chain_sketch, CHAIN_LABELS)])
def test_the_sketch_has_its_labels_at_readable_sizes(sketch, labels):
    ax = sketch()
    texts = texts_of(ax)
    joined = "\n".join(t.get_text() for t in texts)
    for label in labels:
        assert label in joined, f"{sketch.__name__} lacks the label {label!r}"
    assert min(t.get_fontsize() for t in texts) >= 9
    width, _ = ax.figure.get_size_inches()
    assert width <= 7.0
    assert not ax.axison                          # a sketch, not a plot


def test_the_half_length_is_labelled_twice_and_the_fontsize_is_honoured():
    ax = link_sketch(fontsize=13)
    texts = texts_of(ax)
    assert [t.get_text() for t in texts].count("$l$") == 2   # both halves of the link
    assert all(t.get_fontsize() == 13 for t in texts)


def test_link_sketch_geometry_ends_at_the_half_length():
    theta_i, l = np.deg2rad(40.0), 0.7
    ax = link_sketch(theta_i=theta_i, theta_next=np.deg2rad(10.0), half_length=l)
    centres = [line for line in ax.lines if line.get_marker() == "o"
               and len(line.get_xdata()) == 2][0]
    (x_c, x_next), (y_c, y_next) = centres.get_xdata(), centres.get_ydata()
    assert (x_c, y_c) == (0.0, 0.0)
    # link i+1's centre is one half-length beyond the joint at (l cos, l sin)
    joint = l * np.array([np.cos(theta_i), np.sin(theta_i)])
    beyond = l * np.array([np.cos(np.deg2rad(10.0)), np.sin(np.deg2rad(10.0))])
    np.testing.assert_allclose([x_next, y_next], joint + beyond)


def test_chain_sketch_centres_are_the_forward_kinematics():
    theta = np.deg2rad([-30.0, 0.0, 25.0, 40.0, 10.0])
    ax = chain_sketch(theta=theta, half_length=0.5)
    X, Y = link_positions(np.r_[0.0, 0.0, theta], 0.5)
    dots = [line for line in ax.lines if line.get_marker() == "o"
            and len(line.get_xdata()) == theta.size][0]
    np.testing.assert_allclose(dots.get_xdata(), X)
    np.testing.assert_allclose(dots.get_ydata(), Y)
    offsets = ax.collections[0]                   # the arrows from p: they add up to zero
    assert abs(offsets.U.sum()) < 1e-12 and abs(offsets.V.sum()) < 1e-12
    assert "link 5 = N (head)" in [t.get_text() for t in ax.texts]


@pytest.mark.parametrize("call, error, match", [
    (lambda: link_sketch(fontsize=8), ValueError, r"^fontsize must be at least 9 pt"),
    (lambda: link_sketch(half_length=0.0), ValueError, r"^half_length must be > 0"),
    (lambda: chain_sketch(theta=[0.3]), ValueError, r"^theta must hold at least two"),
    (lambda: chain_sketch(fontsize=7.5), ValueError, r"^fontsize must be at least 9 pt"),
])
def test_bad_input_is_refused_by_name(call, error, match):
    with pytest.raises(error, match=match):
        call()
