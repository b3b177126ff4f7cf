"""Tests of the explorers for the static page (snaketutor.book.toolkit.explorer and its users).

What is embedded: one image per case and nothing from the network; each case's images are
exactly what the drawing functions produce for its parameters, and what they draw is the
package's kinematics (4), integral curves of (9) and recorded closed loops. What the reader
gets, in headless Chromium: the script runs without an error, moving a slider (with the
keyboard) or choosing in a list shows another case's image and alt text, every control has
a visible label and an accessible name, and nothing is cut off at 1280 px or on a 390 px
phone.
"""

from __future__ import annotations

import html
import itertools
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from snaketutor.book.closed_loop import (
    closed_loop_errors_svg,
    closed_loop_plane_svg,
    closed_loop_static_explorer,
    closed_loop_static_runs,
)
from snaketutor.book.draw.fields import guidance_window
from snaketutor.book.draw.robot import wave_configuration
from snaketutor.book.guidance import (
    guidance_curves,
    guidance_error_svg,
    guidance_plane_svg,
    guidance_static_explorer,
)
from snaketutor.book.kinematics import kinematics_static_explorer
from snaketutor.book.toolkit.explorer import Control, StaticView, explorer_script, static_explorer
from snaketutor.book.toolkit.svg import robot_svg
from snaketutor.guidance import integral_curve
from snaketutor.kinematics import link_ends, link_positions
from snaketutor.paths import Circle, Path, Sinusoid

SVG_NS = "http://www.w3.org/2000/svg"


# --------------------------------------------------------------------------------------------
# reading an explorer's HTML back
# --------------------------------------------------------------------------------------------

def payload(markup: str) -> dict:
    m = re.search(r"<script type='application/json'>(.*?)</script>", markup, flags=re.S)
    assert m, "no JSON payload"
    return json.loads(m.group(1).replace("<\\/", "</"))


def case_images(markup: str) -> list[list[str]]:
    """Every case's images as full SVG text: ``[case][slot]``."""
    data = payload(markup)
    n = len(data["notes"])
    return [[s["pre"] + s["mid"][i] + s["post"] for s in data["slots"]] for i in range(n)]


def case_of(markup: str, controls, **values) -> int:
    """The index of the case with the given control values."""
    key = ",".join(str(c.index(values[c.name])) for c in controls)
    return payload(markup)["cases"][key]


def svg_window(svg: str):
    return tuple(float(v) for v in re.search(r"data-window='([^']*)'", svg).group(1).split())


def numbers(text: str) -> np.ndarray:
    return np.array([float(v) for v in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", text)])


def assert_self_contained(markup: str):
    assert "http" not in markup.replace(SVG_NS, ""), "a URL other than the SVG namespace"
    assert "src='data:image/" in markup
    for tag in re.findall(r"<(?:script|link|img|iframe)[^>]*>", markup):
        assert not re.search(r"(?:src|href)=['\"](?!data:)", tag), tag


# --------------------------------------------------------------------------------------------
# the generic explorer
# --------------------------------------------------------------------------------------------

def _square(side, colour):
    svg = (f"<svg xmlns='{SVG_NS}' width='60' height='60'><rect width='{side}' "
           f"height='{side}' fill='{colour}'/></svg>")
    return StaticView(svg, f"a {colour} square of side {side} px", f"side {side}")


SQUARE_CONTROLS = [Control("side", "side [px]", (10, 20, 30), default=20, unit=" px"),
                   Control("colour", "colour", ("red", "blue"))]


def test_the_generic_explorer_embeds_one_image_per_case_and_nothing_from_outside():
    markup = static_explorer(None, SQUARE_CONTROLS, _square, title="squares", uid="sq")
    assert_self_contained(markup)
    data = payload(markup)
    assert len(data["notes"]) == 6 and len(data["slots"]) == 1
    assert len(data["slots"][0]["mid"]) == len(data["slots"][0]["alt"]) == 6
    images = case_images(markup)
    for side, colour in itertools.product((10, 20, 30), ("red", "blue")):
        i = case_of(markup, SQUARE_CONTROLS, side=side, colour=colour)
        view = _square(side, colour)
        assert images[i] == [view.images[0]]
        assert data["slots"][0]["alt"][i] == view.alts[0] and data["notes"][i] == view.note
    # the default case is the one in the page before any script runs
    first = case_of(markup, SQUARE_CONTROLS, side=20, colour="red")
    assert f"data-case='{first}'" in markup
    assert "alt='a red square of side 20 px'" in markup
    # the controls: a slider over the indices, a list; labels, accessible names, readout
    assert "<label for='sq-side'>side [px]</label>" in markup
    assert ("<input type='range' id='sq-side' data-control='0' min='0' max='2' step='1' "
            "value='1' aria-label='side [px]' aria-valuetext='20 px'>") in markup
    assert "<output for='sq-side'>20 px</output>" in markup
    assert "<label for='sq-colour'>colour</label>" in markup
    assert "<select id='sq-colour' data-control='1' aria-label='colour'>" in markup
    assert data["labels"] == [["10 px", "20 px", "30 px"], ["red", "blue"]]


def test_the_shared_parts_of_the_images_are_stored_once():
    markup = static_explorer(None, SQUARE_CONTROLS, _square)
    slot = payload(markup)["slots"][0]
    assert slot["pre"].startswith("<svg") and slot["post"].endswith("</svg>")
    assert all(len(m) <= len("30' height='30' fill='blue") for m in slot["mid"])


def test_sparse_cases_png_images_and_refused_input():
    png = (b"\x89PNG\r\n\x1a\n" + b"\x00\x00\x00\rIHDR" + (3).to_bytes(4, "big")
           + (2).to_bytes(4, "big") + b"\x08\x02\x00\x00\x00")
    controls = [Control("a", "a", (1, 2)), Control("b", "b", ("x", "y"))]
    cases = [dict(a=1, b="x"), dict(a=2, b="y")]
    markup = static_explorer(cases, controls, lambda a, b: (png + bytes([a]), f"{a}{b}"))
    data = payload(markup)
    assert data["cases"] == {"0,0": 0, "1,1": 1}
    assert data["slots"][0]["type"] == "png"
    assert "width='3' height='2'" in markup and "class='ste-missing' hidden" in markup
    with pytest.raises(ValueError, match="same values"):
        static_explorer(cases + cases[:1], controls, lambda a, b: (png, "x"))
    with pytest.raises(ValueError, match="exactly the controls"):
        static_explorer([dict(a=1)], controls, lambda a, b: (png, "x"))
    with pytest.raises(ValueError, match="not a value"):
        static_explorer([dict(a=3, b="x")], controls, lambda a, b: (png, "x"))
    with pytest.raises(ValueError, match="alt text"):
        StaticView("<svg width='1' height='1'/>", " ")
    with pytest.raises(ValueError, match="one alt text per image"):
        StaticView(("<svg/>", "<svg/>"), "one")
    with pytest.raises(ValueError, match="identifier"):
        Control("a b", "a", (1,))


@pytest.mark.skipif(shutil.which("node") is None, reason="node is not installed")
def test_the_script_parses(tmp_path):
    script = tmp_path / "explorer.js"
    script.write_text(explorer_script() % {"uid": "some-id"})
    result = subprocess.run(["node", "--check", str(script)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


# --------------------------------------------------------------------------------------------
# the three explorers: what each case shows is the package's result for its parameters
# --------------------------------------------------------------------------------------------

KIN_GRID = dict(n_links=(3, 6), half_length=(0.1, 0.2), amplitude_deg=(0.0, 30.0),
                phase_deg=(90.0,), phase_step_deg=(60.0, 120.0), heading_deg=(0.0, 45.0))
KIN_WINDOW = (-1.5, 1.5, -1.0, 1.0)


@pytest.fixture(scope="module")
def kinematics_markup():
    return kinematics_static_explorer(**KIN_GRID, window=KIN_WINDOW, uid="kin")


def _kin_controls():
    return [Control(name, name, values) for name, values in KIN_GRID.items()]


def test_kinematics_explorer_draws_the_link_positions_of_each_case(kinematics_markup):
    assert_self_contained(kinematics_markup)
    images = case_images(kinematics_markup)
    data = payload(kinematics_markup)
    assert len(images) == 2 ** 5 and all(len(im) == 1 for im in images)
    for values in itertools.product(*KIN_GRID.values()):
        case = dict(zip(KIN_GRID, values, strict=True))
        n, l, a, ph, st, hd = values
        q = wave_configuration(n, np.radians(a), np.radians(ph), np.radians(st), np.radians(hd))
        svg = images[case_of(kinematics_markup, _kin_controls(), **case)][0]
        assert svg == robot_svg(q, l, window=KIN_WINDOW)
        (xt, yt), (xh, yh) = link_ends(q, l)
        ends = numbers(re.search(r"class='links' points='([^']*)'", svg).group(1))
        np.testing.assert_allclose(ends[0::2], np.r_[xt, xh[-1]], atol=6e-4)
        np.testing.assert_allclose(ends[1::2], np.r_[yt, yh[-1]], atol=6e-4)
        X, Y = link_positions(q, l)
        centres = numbers(re.search(r"class='centres' d='([^']*)'", svg).group(1))
        centres = centres.reshape(-1, 3)[:, :2]              # "M x y h0" for every centre
        np.testing.assert_allclose(centres[:, 0], X, atol=6e-4)
        np.testing.assert_allclose(centres[:, 1], Y, atol=6e-4)
        i = case_of(kinematics_markup, _kin_controls(), **case)
        alt = data["slots"][0]["alt"][i]
        hx, hy = (round(float(v), 2) + 0.0 for v in (X[-1], Y[-1]))
        assert f"{n} links" in alt and f"{a:g}°" in alt and f"({hx:.2f}, {hy:.2f})" in alt
    # a joint beyond the 25° limit (11c) is said so in the note, one within it too
    notes = data["notes"]
    assert any("beyond the 25° joint limit" in s for s in notes)
    assert any("within the 25° joint limit" in s for s in notes)


def test_kinematics_explorer_default_grid_is_small_and_starts_at_the_explorers_defaults():
    markup = kinematics_static_explorer()
    assert len(markup.encode()) < 1_000_000
    data = payload(markup)
    assert len(data["notes"]) == 3 * 3 * 5 * 4 * 4 * 2
    for name, value in (("n_links", "6"), ("half_length", "0.2 m"), ("amplitude_deg", "20°"),
                        ("phase_deg", "90°"), ("phase_step_deg", "60°"), ("heading_deg", "0°")):
        assert re.search(rf"id='[^']*-{name}'[^>]*aria-valuetext='{value}'", markup), name
    # every robot of the grid fits the one window
    svg = case_images(markup)[0][0]
    x0, x1, y0, y1 = svg_window(svg)
    assert x1 >= 10 * 0.3 and y1 >= 10 * 0.3 * np.sin(np.radians(45))


GUI_PATHS = {"sinusoid": Sinusoid(), "circle R = 3": Circle(3.0)}
GUI_K = (0.5, 2.7)
GUI_STARTS = ((-1.0, -1.0), (2.0, 2.5))


@pytest.fixture(scope="module")
def guidance_markup():
    return guidance_static_explorer(GUI_PATHS, k=GUI_K, h=(-1, 1), starts=GUI_STARTS,
                                    duration=3.0, uid="gui")


def test_batched_integral_curves_are_those_of_integral_curve():
    cases = list(itertools.product(GUI_K, (-1, 1), GUI_STARTS))
    curves = guidance_curves(Sinusoid(), cases, 3.0, 0.01)
    for k, h, start in cases:
        t, xi = integral_curve(Sinusoid(), start, k, h, 3.0, 0.01)
        np.testing.assert_array_equal(curves[k, h, start][0], t)
        np.testing.assert_allclose(curves[k, h, start][1], xi, rtol=0, atol=1e-12)


def test_a_batched_case_that_diverges_is_retried_alone_at_shorter_steps():
    """A case whose curve leaves the finite numbers in the batch (the circle's field is stiff
    far from it: k = 6 from (0, 10) at 0.2 s steps) is integrated again, alone, at shorter
    steps, as a case that merely grows is; the batch's other cases are unaffected. A case
    that diverges at every step tried is refused, saying so."""
    from snaketutor.guidance import DivergedError

    circle = Circle(2.0)
    stiff, calm = (6.0, -1, (0.0, 10.0)), (0.5, -1, (-1.0, -1.0))
    with pytest.raises(DivergedError):                  # the batch's step is too long for it
        integral_curve(circle, stiff[2], stiff[0], stiff[1], 3.0, 0.2)
    curves = guidance_curves(circle, [stiff, calm], 3.0, 0.2)
    t, xi = curves[stiff]
    assert np.all(np.isfinite(xi)) and len(t) > 16       # a shorter step than the batch's
    np.testing.assert_allclose(xi, integral_curve(circle, stiff[2], stiff[0], stiff[1], 3.0,
                                                  t[1] - t[0])[1], rtol=0, atol=1e-12)
    e0, e1 = (abs(circle.phi(*xi[j])) for j in (0, -1))
    assert e0 == 96.0 and e1 < 1e-6
    t, xi = curves[calm]
    np.testing.assert_array_equal(t, np.linspace(0.0, 3.0, 16))
    np.testing.assert_allclose(xi, integral_curve(circle, calm[2], calm[0], calm[1], 3.0,
                                                  0.2)[1], rtol=0, atol=1e-12)
    # and so does the explorer that integrates them
    markup = guidance_static_explorer({"circle R = 2": circle}, k=(6.0,), h=(-1,),
                                      starts=[(0.0, 10.0)], duration=3.0, dt=0.2, uid="stiff")
    assert "|Φ| falls from 96 to" in payload(markup)["notes"][0]
    with pytest.raises(DivergedError, match=r"^the integral curve of \(9\) for k = 20, "
                                            r"h = -1 from \(0, 10\) m diverged at every "
                                            r"step from 0.05 s down to 0.000781 s"):
        guidance_curves(circle, [(20.0, -1, (0.0, 10.0)), calm], 3.0, 0.1)


def test_guidance_explorer_draws_the_integral_curve_of_each_case(guidance_markup):
    assert_self_contained(guidance_markup)
    images = case_images(guidance_markup)
    assert len(images) == 2 * 2 * 2 * 2 and all(len(im) == 2 for im in images)
    controls = [Control("path", "path", tuple(GUI_PATHS)), Control("k", "k", GUI_K),
                Control("h", "h", (-1, 1)), Control("start", "start", GUI_STARTS)]
    data = payload(guidance_markup)
    for (label, path), k, h, start in itertools.product(GUI_PATHS.items(), GUI_K, (-1, 1),
                                                        GUI_STARTS):
        i = case_of(guidance_markup, controls, path=label, k=k, h=h, start=start)
        plane, error = images[i]
        window = svg_window(plane)
        t, xi = integral_curve(path, start, k, h, 3.0, 0.01)
        if np.all(np.isfinite(xi)) and abs(path.phi(*xi[-1])) <= abs(path.phi(*xi[0])):
            assert plane == guidance_plane_svg(path, k, h, xi, window=window)
            assert error == guidance_error_svg(path, k, t, xi)
        # the window holds the curve, and the whole circle
        assert window[0] <= xi[:, 0].min() and xi[:, 0].max() <= window[1]
        assert window[2] <= xi[:, 1].min() and xi[:, 1].max() <= window[3]
        if isinstance(path, Circle):
            assert window[0] < -3 and window[1] > 3 and window[2] < -3 and window[3] > 3
        # the drawn curve runs through the curve's points (mapped to pixels)
        pts = numbers(re.search(r"class='curve' points='([^']*)'", plane).group(1))
        width = float(re.search(r"width='(\d+)'", plane).group(1))
        sx = (width - 46 - 8) / (window[1] - window[0])
        x_px = 46 + (xi[:, 0] - window[0]) * sx
        assert np.isclose(pts[0], x_px[0], atol=0.06) and np.isclose(pts[-2], x_px[-1], atol=0.06)
        alt = data["slots"][0]["alt"][i]
        assert path.name in alt and f"k = {k:g}" in alt and f"h = {h:+d}" in alt


def test_guidance_window_follows_the_path_and_the_curve():
    t, xi = integral_curve(Circle(3.0), (-1.0, -1.0), 2.7, -1, 6.0, 0.01)
    x0, x1, y0, y1 = guidance_window(Circle(3.0), xi)
    assert x0 < -3 and x1 > 3 and y0 < -3 and y1 > 3
    assert (x1 - x0) / (y1 - y0) == pytest.approx(4 / 3, rel=1e-3)
    typed = Path.from_expression("x**2 + y**2 - 9")
    assert guidance_window(typed, xi) == (x0, x1, y0, y1)
    t, xi = integral_curve(Sinusoid(), (-1.0, -1.0), 2.7, -1, 6.0, 0.01)
    x0, x1, y0, y1 = guidance_window(Sinusoid(), xi)
    assert x0 < xi[:, 0].min() and x1 > xi[:, 0].max() and y0 < -1 and y1 > 1
    with pytest.raises(ValueError, match="finite point"):
        guidance_window(Sinusoid(), [[np.nan, 0.0]])


@pytest.fixture(scope="module")
def runs():
    return closed_loop_static_runs(horizons=(0.5, 1.0), w_N=(1.0,),
                                   estimates=("known", "unknown"), duration=2.0)


def test_closed_loop_runs_cover_the_grid_and_reuse_a_given_run(runs):
    assert [(r.info["settings"]["horizon"], r.info["estimate"]) for r in runs] == [
        (0.5, "known"), (0.5, "unknown"), (1.0, "known"), (1.0, "unknown")]
    assert all(r.info["duration"] == 2.0 and r.failures == [] for r in runs)
    again = closed_loop_static_runs(horizons=(0.5,), w_N=(1.0,), estimates=("known",),
                                    duration=2.0, reuse=runs)
    assert again[0] is runs[0]
    with pytest.raises(ValueError, match="estimates"):
        closed_loop_static_runs(estimates=("psychic",))


def test_closed_loop_explorer_draws_each_recorded_run(runs):
    markup = closed_loop_static_explorer(runs, ("horizon", "estimate"), uid="cl")
    assert_self_contained(markup)
    images = case_images(markup)
    assert len(images) == 4 and all(len(im) == 2 for im in images)
    controls = [Control("horizon", "T", (0.5, 1.0)),
                Control("estimate", "e", ("known", "unknown"))]
    data = payload(markup)
    span = max(float(np.abs(r.link_errors).max()) for r in runs) * 1.05
    for r in runs:
        i = case_of(markup, controls, horizon=r.info["settings"]["horizon"],
                    estimate=r.info["estimate"])
        plane, errors = images[i]
        assert plane == closed_loop_plane_svg(r, window=svg_window(plane), path=Sinusoid())
        assert errors == closed_loop_errors_svg(r, ylim=(-span, span))
        # one robot per snapshot (20 %, 45 %, 70 %, 90 % of a 2 s run), at the recorded q
        found = re.findall(r"class='links' points='([^']*)'", plane)
        assert len(found) == 4
        for text, k in zip(found, (4, 9, 14, 18), strict=True):
            (xt, yt), (xh, yh) = link_ends(r.q[k], 0.2)
            np.testing.assert_allclose(numbers(text)[0::2], np.r_[xt, xh[-1]], atol=6e-4)
        assert f"{r.metrics['avg_link_error']:.4f}" in data["notes"][i]
        assert r.info["estimate"] in data["slots"][1]["alt"][i]
    # the paper's setting (T = 2 s, known) would be the first shown; here the first horizon
    assert "aria-valuetext='0.5 s'" in markup and "<option value='0' selected>known" in markup
    with pytest.raises(ValueError, match="same"):
        closed_loop_static_explorer(runs + runs[:1], ("horizon", "estimate"))


def test_snapshot_labels_of_robots_close_together_go_on_separate_rows(runs):
    svg = closed_loop_plane_svg(runs[0], times=(0.5, 0.6, 0.7))
    labels = re.findall(r"<text class='time' x='([^']*)' y='([^']*)'[^>]*>([^<]*)</text>", svg)
    assert [lab[2] for lab in labels] == ["t = 0.5 s", "t = 0.6 s", "t = 0.7 s"]
    boxes = [(float(x) - 3.8 * len(s), float(x) + 3.8 * len(s), float(y)) for x, y, s in labels]
    for a, b in itertools.combinations(boxes, 2):
        assert a[2] != b[2] or a[1] < b[0] or b[1] < a[0], "two labels overlap"


# --------------------------------------------------------------------------------------------
# in the browser
# --------------------------------------------------------------------------------------------



def _open(browser, tmp_path, markup, width):
    page_file = tmp_path / f"explorer-{width}.html"
    page_file.write_text("<!doctype html><html lang='en'><head><meta charset='utf-8'>"
                         "<meta name='viewport' content='width=device-width, initial-scale=1'>"
                         "<title>explorer</title></head><body style='margin:8px'><main>"
                         f"{markup}</main></body></html>", encoding="utf-8")
    page = browser.new_page(viewport={"width": width, "height": 900})
    problems = []
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.route("**/*", lambda route: route.continue_() if route.request.url.startswith(
        ("file:", "data:")) else (problems.append(route.request.url), route.abort()))
    page.goto(page_file.as_uri())
    return page, problems


def test_moving_a_slider_or_choosing_in_a_list_shows_another_case(browser, tmp_path,
                                                                 kinematics_markup):
    page, problems = _open(browser, tmp_path, kinematics_markup, 1280)
    try:
        img = page.locator("#kin img")
        src, alt = img.get_attribute("src"), img.get_attribute("alt")
        slider = page.get_by_label("links N")            # found by its label: for= works
        slider.focus()
        assert slider.input_value() == "1"                # 6 links, the default
        page.keyboard.press("ArrowLeft")                 # keyboard operable
        assert slider.input_value() == "0"
        assert slider.get_attribute("aria-valuetext") == "3"
        assert page.locator("output[for='kin-n_links']").text_content() == "3"
        assert img.get_attribute("src") != src and img.get_attribute("alt") != alt
        assert "3 links" in img.get_attribute("alt")
        # the image shown is the case's SVG
        uri = img.get_attribute("src")
        assert uri.startswith("data:image/svg+xml;charset=utf-8,")
        case = int(page.locator("#kin").get_attribute("data-case"))
        from urllib.parse import unquote
        assert unquote(uri.split(",", 1)[1]) == case_images(kinematics_markup)[case][0]
        note = page.locator("#kin .ste-note").text_content()
        assert note == payload(kinematics_markup)["notes"][case]
        assert page.evaluate("() => document.querySelector('#kin img').naturalWidth") > 0
        assert problems == []
    finally:
        page.close()


def test_the_guidance_lists_switch_cases(browser, tmp_path, guidance_markup):
    page, problems = _open(browser, tmp_path, guidance_markup, 1280)
    try:
        imgs = page.locator("#gui img")
        assert imgs.count() == 2
        before = [imgs.nth(s).get_attribute("alt") for s in range(2)]
        page.get_by_label("path").select_option(index=1)
        after = [imgs.nth(s).get_attribute("alt") for s in range(2)]
        assert after[0] != before[0] and "circle R = 3" in after[0]
        page.get_by_label("direction h").focus()
        page.keyboard.press("ArrowDown")
        assert "h = +1" in imgs.nth(0).get_attribute("alt")
        assert problems == []
    finally:
        page.close()


@pytest.mark.parametrize("width", [1280, 390])
def test_nothing_is_cut_off_and_the_controls_are_usable(browser, tmp_path, guidance_markup,
                                                        kinematics_markup, width):
    for markup, uid in ((kinematics_markup, "kin"), (guidance_markup, "gui")):
        page, problems = _open(browser, tmp_path, markup, width)
        try:
            m = page.evaluate("""uid => {
              const root = document.getElementById(uid), r = root.getBoundingClientRect();
              const ctl = [...root.querySelectorAll('input, select, img, label, output')]
                .map(e => e.getBoundingClientRect());
              return {right: r.right, doc: document.documentElement.scrollWidth,
                      view: window.innerWidth, out: ctl.filter(c => c.right > r.right + 1
                        || c.left < r.left - 1).length,
                      sliders: [...root.querySelectorAll('input[type=range]')]
                        .map(e => e.getBoundingClientRect().width),
                      labels: [...root.querySelectorAll('input, select')].map(e =>
                        e.labels.length && e.labels[0].textContent.trim().length > 0
                        && e.getAttribute('aria-label') === e.labels[0].textContent),
                      font: Math.min(...[...root.querySelectorAll('label, output, select, p')]
                        .map(e => parseFloat(getComputedStyle(e).fontSize)))}
            }""", uid)
            assert m["doc"] <= m["view"], f"{uid} at {width} px: the page scrolls sideways"
            assert m["out"] == 0, f"{uid} at {width} px: a control sticks out"
            assert all(w >= 150 for w in m["sliders"]), (uid, width, m["sliders"])
            assert all(m["labels"]), f"{uid}: a control without its visible label/name"
            assert m["font"] >= 12
            if width == 1280:   # images at their own size: the SVG's fonts (13 px) stay >= 9 pt
                for s in range(page.locator(f"#{uid} img").count()):
                    img = page.locator(f"#{uid} img").nth(s)
                    shown = img.evaluate("e => e.getBoundingClientRect().width")
                    assert shown == pytest.approx(int(img.get_attribute("width")), abs=1)
            assert problems == []
        finally:
            page.close()


def test_alt_texts_are_escaped_in_the_page():
    view = StaticView("<svg xmlns='http://www.w3.org/2000/svg' width='5' height='5'/>",
                      "a 'quoted' <tag> & more")
    markup = static_explorer([{"a": 1}], [Control("a", "a", (1,))], lambda a: view)
    assert "alt='" + html.escape("a 'quoted' <tag> & more") + "'" in markup


@pytest.fixture(scope="module")
def estimation_runs():
    from snaketutor.kalman import KalmanCurrent
    from snaketutor.mpc import ShapeMPC
    from snaketutor.simulation import simulate
    from snaketutor.studies.estimation import PROFILES

    mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    return {(n, s, p): simulate(mpc, duration=2.0, measurement_noise=n, current=PROFILES[p],
                                estimate=KalmanCurrent(process_std=s, measurement_noise=n))
            for n in (0.0, 0.01) for s in (0.2, 1.0) for p in ("constant", "step")}


def test_the_estimation_explorer_embeds_every_case(estimation_runs):
    from snaketutor.book.estimation import current_estimate_svg, estimation_static_explorer

    runs = {k: v for k, v in estimation_runs.items() if k[2] == "constant"}
    markup = estimation_static_explorer(runs, (0.0, 0.01), (0.2, 1.0), ("constant",),
                                        profile_labels={"constant": "constant"})
    assert_self_contained(markup)
    images = case_images(markup)
    assert len(images) == 4 and len({im[0] for im in images}) == 4
    assert images[0][0] == current_estimate_svg(runs[(0.0, 0.2, "constant")])
    alts = payload(markup)["slots"][0]["alt"]
    assert all("Kalman filter's estimate" in a for a in alts)
    with pytest.raises(ValueError, match="runs has no run"):
        estimation_static_explorer(runs, (0.0, 0.03), (0.2,), ("constant",))


def test_the_estimation_explorer_in_the_browser(browser, tmp_path, estimation_runs):
    from snaketutor.book.estimation import estimation_static_explorer

    markup = estimation_static_explorer(estimation_runs, (0.0, 0.01), (0.2, 1.0),
                                        ("constant", "step"), uid="est",
                                        profile_labels={"step": "step at 6 s"})
    page, problems = _open(browser, tmp_path, markup, 1280)
    try:
        img = page.locator("#est img")
        alt = img.get_attribute("alt")
        assert "constant current with 0 cm" in alt
        page.get_by_label("current", exact=True).select_option(label="step at 6 s")
        assert "step at 6 s current" in img.get_attribute("alt")
        slider = page.get_by_label("position noise σ", exact=True)
        slider.focus()
        page.keyboard.press("ArrowRight")
        assert "with 1 cm of position noise" in img.get_attribute("alt")
        case = int(page.locator("#est").get_attribute("data-case"))
        assert page.locator("#est .ste-note").text_content() == payload(markup)["notes"][case]
        assert problems == []
    finally:
        page.close()
