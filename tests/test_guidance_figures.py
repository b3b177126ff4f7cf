"""Tests of the guidance chapter's intuition figure, draw_guidance_decomposition.

The arrows it draws are read back from the quiver objects: the blue ones must be the
tangential part h R(pi/2) grad Phi of (9), the orange ones the normal part -k e grad Phi,
the black ones the guidance vector itself (snaketutor.guidance.guidance_vector), all at the
given points, and the two parts must add up to the whole. Every text is >= 9 pt.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from matplotlib.quiver import Quiver  # noqa: E402
from matplotlib.text import Text  # noqa: E402

from snaketutor.book.guidance import draw_guidance_decomposition  # noqa: E402
from snaketutor.guidance import guidance_vector  # noqa: E402
from snaketutor.paths import Circle, Line, Path, Sinusoid  # noqa: E402

PATHS = {
    "line": Line(0.5, intercept=0.5),
    "sinusoid": Sinusoid(),
    "circle": Circle(2.0),
    "typed": Path.from_expression("y - 0.5*sin(1.5*x) - 0.2*x"),
}
POINTS = np.array([[-2.6, 0.3], [-1.0, -1.6], [0.9, 1.6], [2.3, -0.2], [0.0, 0.0]])


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _drawn(quiver: Quiver):
    """The points and vectors a quiver draws, read back from the artist."""
    offsets = np.asarray(quiver.get_offsets(), dtype=float)
    return offsets, np.asarray(quiver.U, dtype=float), np.asarray(quiver.V, dtype=float)


@pytest.mark.parametrize("name", PATHS)
@pytest.mark.parametrize("h", [1, -1])
def test_the_arrows_are_the_two_parts_of_the_field_and_add_up(name, h):
    path, k = PATHS[name], 2.7
    art = draw_guidance_decomposition(None, path, POINTS, k, h)
    (pt, ut, vt), (pn, un, vn), (pc, uc, vc) = (
        _drawn(art[part]) for part in ("tangential", "normal", "field"))
    for offsets in (pt, pn, pc):                               # every arrow starts at a point
        np.testing.assert_array_equal(offsets, POINTS)
    phi, gx, gy = path.phi_and_grad(POINTS[:, 0], POINTS[:, 1])
    np.testing.assert_allclose(ut, -h * gy, rtol=0, atol=1e-12)      # h R(pi/2) grad Phi
    np.testing.assert_allclose(vt, h * gx, rtol=0, atol=1e-12)
    np.testing.assert_allclose(un, -k * phi * gx, rtol=0, atol=1e-12)  # -k e grad Phi
    np.testing.assert_allclose(vn, -k * phi * gy, rtol=0, atol=1e-12)
    chi_x, chi_y = guidance_vector(path, POINTS[:, 0], POINTS[:, 1], k, h)
    np.testing.assert_allclose(uc, chi_x, rtol=1e-13, atol=1e-13)      # chi, (9)
    np.testing.assert_allclose(vc, chi_y, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ut + un, uc, rtol=1e-13, atol=1e-13)    # the parts add up
    np.testing.assert_allclose(vt + vn, vc, rtol=1e-13, atol=1e-13)
    # the tangential part runs along the level set: orthogonal to grad Phi
    np.testing.assert_allclose(ut * gx + vt * gy, 0, atol=1e-12)


coord = st.floats(-3.5, 3.5, allow_nan=False, allow_infinity=False)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=6),
       st.floats(0.1, 8.0), st.sampled_from([1, -1]))
def test_the_parts_add_up_at_any_points(points, k, h):
    path = PATHS["sinusoid"]
    art = draw_guidance_decomposition(None, path, points, k, h, annotate=None)
    _, ut, vt = _drawn(art["tangential"])
    _, un, vn = _drawn(art["normal"])
    _, uc, vc = _drawn(art["field"])
    np.testing.assert_allclose(ut + un, uc, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(vt + vn, vc, rtol=1e-12, atol=1e-12)
    plt.close("all")


def test_the_arrows_share_one_scale():
    art = draw_guidance_decomposition(None, Sinusoid(), POINTS, 2.7, -1, arrow_scale=0.4)
    scales = {art[part].scale for part in ("tangential", "normal", "field")}
    assert scales == {1 / 0.4}
    assert all(art[part].scale_units == "xy" and art[part].angles == "xy"
               for part in ("tangential", "normal", "field"))


def test_it_draws_the_path_and_labelled_level_sets():
    levels = [-1.0, -0.5, 0.5, 1.0]
    art = draw_guidance_decomposition(None, Sinusoid(), POINTS, 2.7, -1, levels=levels)
    ax = art["ax"]
    contour_levels = sorted(float(v) for cs in ax.collections
                            if hasattr(cs, "levels") for v in cs.levels)
    assert contour_levels == [-1.0, -0.5, 0.0, 0.5, 1.0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("tangential" in t for t in legend) and any("normal" in t for t in legend)
    assert any("(9)" in t for t in legend)
    labels = {t.get_text() for t in ax.texts}
    assert {"tangential", "normal", r"$\chi$"} <= labels       # the annotated point
    assert {"-1", "-0.5", "0.5", "1"} <= labels               # the level sets' values


def test_its_own_figure_fits_the_column_and_every_font_is_at_least_9_pt():
    art = draw_guidance_decomposition(None, Sinusoid(), POINTS, 2.7, -1,
                                      window=(-4, 4, -2.2, 2.2))
    fig = art["ax"].figure
    assert fig.get_size_inches()[0] <= 7.0
    fig.canvas.draw()
    sizes = [t.get_fontsize() for t in fig.findobj(Text) if t.get_text().strip()]
    assert sizes and min(sizes) >= 9.0


def test_it_draws_into_a_given_axes_and_refuses_bad_input_by_name():
    fig, ax = plt.subplots()
    art = draw_guidance_decomposition(ax, Circle(2.0), [[1.0, 0.5]], 1.0, 1)
    assert art["ax"] is ax and len(fig.axes) == 1
    with pytest.raises(ValueError, match="k must be"):
        draw_guidance_decomposition(None, Sinusoid(), POINTS, 0.0, -1)
    with pytest.raises(ValueError, match="h must be 1 or -1"):
        draw_guidance_decomposition(None, Sinusoid(), POINTS, 2.7, 0.5)
    with pytest.raises(ValueError, match="points"):
        draw_guidance_decomposition(None, Sinusoid(), [[0.0, 0.0, 1.0]], 2.7, -1)
    with pytest.raises(TypeError, match="path must be"):
        draw_guidance_decomposition(None, "y - sin(x)", POINTS, 2.7, -1)
