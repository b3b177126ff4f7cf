"""Tests of the studies (snaketutor.studies: Table 1's cases, the sensitivity study, the
readings of the error, the controller-independent lower bound), the tables (snaketutor.tables)
and path specifications (snaketutor.path_registry.path_from_spec).

The runs are short (1-3 s, short horizons): these tests check the machinery, the chapter
runs the paper's setting.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

from snaketutor.kinematics import link_positions, link_velocities
from snaketutor.model import kinematic_model
from snaketutor.mpc import ShapeMPC
from snaketutor.path_registry import path_from_spec
from snaketutor.paths import Circle, Line, Path, Sinusoid
from snaketutor.scenario import paper_initial_state
from snaketutor.simulation import simulate
from snaketutor.studies.bounds import average_error_lower_bound, link_speed_bounds
from snaketutor.studies.readings import (
    ERROR_DEFINITIONS,
    RATIO_ROWS,
    READING_GRID,
    Reading,
    error_definitions,
    link_distances,
    reading_grid,
    reading_values,
    score_readings,
    window,
)
from snaketutor.studies.sensitivity import (
    PENALTY_VARIANTS,
    SENSITIVITY_VARIANTS,
    Variant,
    current_penalty,
    penalty_ratio,
    sensitivity,
)
from snaketutor.studies.table1 import CASE_KEYS, PAPER_TABLE1, Table1Row, table1
from snaketutor.tables import (
    format_table1,
    html_table,
    table1_html,
    table1_records,
    write_table1_csv,
)


def test_paper_table1_holds_the_papers_numbers():
    expected = {
        "T0.2": (0.2, "known", 0.00703, 0.0193, 51), "T0.5": (0.5, "known", 0.00336, 0.0536, 35),
        "T1": (1.0, "known", 0.00294, 0.1237, 20), "T1.5": (1.5, "known", 0.00296, 0.1872, 14),
        "T2.5": (2.5, "known", 0.00302, 0.3489, 12), "known": (2.0, "known", 0.00299, 0.2779, 12),
        "stochastic": (2.0, "stochastic", 0.00359, 0.2516, 13),
        "unknown": (2.0, "unknown", 0.01928, 0.2754, 14),
    }
    assert CASE_KEYS == tuple(expected)
    for c in PAPER_TABLE1:
        assert (c.horizon, c.estimate, c.paper_error, c.paper_solve_time, c.paper_active) \
            == expected[c.key]


@pytest.fixture(scope="module")
def two_rows():
    calls = []
    rows = table1(lambda d, t: calls.append((d, t)), cases=["T0.2", "unknown"], duration=1.0)
    return rows, calls


def test_table1_runs_the_cases_as_simulate_does(two_rows):
    rows, calls = two_rows
    assert [r.case.key for r in rows] == ["T0.2", "unknown"]
    direct = simulate(ShapeMPC(Sinusoid(), horizon=2.0), duration=1.0, estimate="unknown")
    np.testing.assert_array_equal(rows[1].result.q, direct.q)
    assert rows[1].avg_link_error == direct.metrics["avg_link_error"]
    assert rows[0].result.info["settings"]["horizon"] == 0.2
    assert rows[1].active_constraints == direct.metrics["active_constraints"]
    # progress: over all samples of all cases, increasing, ending at the total
    assert calls[-1] == (20, 20) and [d for d, _ in calls] == list(range(1, 21))


def test_table1_text_csv_and_html(two_rows, tmp_path):
    rows, _ = two_rows
    text = format_table1(rows)
    assert "T_mpc = 0.2 s" in text and "Unknown current" in text
    assert "0.00703" in text and "0.01928" in text and "0.2754" in text
    assert f"{rows[0].avg_link_error:.5f}" in text
    write_table1_csv(rows, tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as fh:
        read = list(csv.DictReader(fh))
    assert [r["key"] for r in read] == ["T0.2", "unknown"]
    assert float(read[1]["avg_link_error"]) == pytest.approx(rows[1].avg_link_error, rel=1e-12)
    assert float(read[1]["paper_avg_link_error"]) == 0.01928
    buffer = io.StringIO()
    write_table1_csv(rows, buffer)
    assert buffer.getvalue().splitlines()[0].startswith("key,case,horizon_s")
    markup = table1_html(rows)
    assert markup.count("<tr>") == 2 + 2 and "0.01928" in markup
    records = table1_records(rows)
    assert records[0]["paper_active_constraints"] == 51


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(cases=["T3"]), ValueError, "unknown case 'T3'"),
        (dict(cases=[]), ValueError, "at least one case"),
        (dict(cases=5), TypeError, "cases must be"),
        (dict(duration=0.25), ValueError, "duration must be a positive whole multiple"),
        (dict(duration=-1.0), ValueError, "duration must be > 0"),
        (dict(horizon=1.0), ValueError, "horizon is set by each case"),
        (dict(half_lenght=0.1), TypeError, "unknown setting 'half_lenght'"),
        (dict(half_length=-0.1), ValueError, "half_length must be > 0"),
        (dict(seed="0"), TypeError, "seed must be an integer"),
        (dict(progress=1), TypeError, "progress must be None or a callable"),
        (dict(keep_results=1), TypeError, "keep_results"),
    ],
)
def test_table1_refuses_bad_arguments_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        table1(**kwargs)


def test_table1_helpers_refuse_other_rows():
    with pytest.raises(TypeError, match="Table1Row"):
        format_table1([{"avg_link_error": 1}])
    with pytest.raises(TypeError, match="Table1Row"):
        table1_records([None])


# -------------------------------------------------------------------------- windows, readings


@pytest.fixture(scope="module")
def run3():
    return simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=3.0)


def test_window_is_the_shorter_run(run3):
    short = simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=1.5)
    w = window(run3, 1.5)
    for name in ("t", "q", "u", "link_errors", "joint_angles", "estimates"):
        np.testing.assert_array_equal(getattr(w, name), getattr(short, name))
    for key in ("avg_link_error", "rms_link_error", "active_constraints",
                "max_joint_violation", "max_input_violation"):
        assert w.metrics[key] == short.metrics[key], key
    late = window(run3, t_start=1.0)
    assert late.t[0] == pytest.approx(1.0) and len(late.t) == 21 and len(late.u) == 20
    with pytest.raises(ValueError, match="t_start < t_end"):
        window(run3, 1.0, t_start=2.0)
    with pytest.raises(ValueError, match="t_start < t_end"):
        window(run3, 5.0)
    with pytest.raises(TypeError, match="SimulationResult"):
        window("run", 1.0)


def test_error_definitions_by_hand(run3):
    d = error_definitions(run3, transient=1.0)
    assert set(d) == set(ERROR_DEFINITIONS)
    e = run3.link_errors
    assert d["mean_abs"] == pytest.approx(run3.metrics["avg_link_error"], rel=1e-14)
    assert d["mean_abs_after_t0"] == pytest.approx(np.abs(e[1:]).mean())
    assert d["mean_abs_steady"] == pytest.approx(np.abs(e[10:]).mean())   # t >= 1.0 s
    assert d["mean_sq"] == pytest.approx(np.mean(e ** 2))
    assert d["rms"] == pytest.approx(math.sqrt(d["mean_sq"]))
    assert d["mean_sq_steady"] == pytest.approx(np.mean(e[10:] ** 2))
    assert d["head_mean_abs"] == pytest.approx(np.abs(e[:, -1]).mean())
    # for Phi = y - sin x, |Phi| (a vertical offset) is never below the distance to the path
    assert 0 < d["mean_distance"] <= d["mean_abs"] + 1e-9
    assert "mean_distance" not in error_definitions(run3, 1.0, distance=False)
    with pytest.raises(ValueError, match="leaves no sample"):
        error_definitions(run3, transient=10.0)


def test_reading_grid_is_every_distinct_cell():
    keys = [r.key for r in READING_GRID]
    assert len(keys) == len(set(keys)) == 68 == 4 * (7 + 7 + 3)
    assert {r.start for r in READING_GRID} == {0.0, 3.0, 5.0, 8.0}
    assert Reading("phi", "square", "links_first", 5.0) in READING_GRID
    assert Reading("phi", "signed", "links_first") not in READING_GRID     # = pointwise
    assert Reading("head", "abs", "samples_first") not in READING_GRID
    assert len(reading_grid([0.0])) == 17
    with pytest.raises(ValueError, match="order"):
        Reading("phi", "abs", "rows_first")
    with pytest.raises(ValueError, match="signal"):
        Reading("psi", "abs", "pointwise")
    with pytest.raises(ValueError, match="starts"):
        reading_grid([])


def test_readings_by_hand(run3):
    e, t = run3.link_errors, run3.t
    late = e[10:]                                                    # t >= 1 s
    value = lambda *a: Reading(*a).value(e, t)                       # noqa: E731
    assert value("phi", "square", "links_first", 1.0) == pytest.approx(
        np.mean(late.mean(axis=1) ** 2))
    assert value("phi", "abs", "samples_first", 1.0) == pytest.approx(
        np.mean(np.abs(late.mean(axis=0))))
    assert value("head", "square", "pointwise", 1.0) == pytest.approx(np.mean(late[:, -1] ** 2))
    signed = value("phi", "signed", "pointwise", 1.0)
    for order in ("links_first", "samples_first"):     # the means commute when signed
        assert value("phi", "signed", order, 1.0) == pytest.approx(signed, abs=1e-15)
    # Jensen: the square of a mean never exceeds the mean of the squares
    assert value("phi", "square", "links_first", 0.0) <= value("phi", "square", "pointwise", 0)
    assert value("phi", "abs", "samples_first", 0) <= value("phi", "abs", "pointwise", 0)
    with pytest.raises(ValueError, match="leaves no sample"):
        value("phi", "abs", "pointwise", 10.0)
    with pytest.raises(ValueError, match="shape"):
        Reading("phi", "abs", "pointwise").value(e, t[:-1])


def test_the_old_definitions_are_cells_of_the_grid(run3):
    d = error_definitions(run3, transient=1.0)
    dist = link_distances(run3)
    grid = reading_values(run3, reading_grid([0.0, 1.0]), distances=dist)
    assert d["mean_abs"] == pytest.approx(grid["phi abs pointwise 0s"], rel=1e-14)
    assert d["mean_abs_steady"] == pytest.approx(grid["phi abs pointwise 1s"], rel=1e-14)
    assert d["mean_sq_steady"] == pytest.approx(grid["phi square pointwise 1s"], rel=1e-14)
    assert d["head_mean_abs"] == pytest.approx(grid["head abs pointwise 0s"], rel=1e-14)
    assert d["mean_distance"] == pytest.approx(grid["distance abs pointwise 0s"], rel=1e-12)
    # the distance carries Phi's sign and, for y - sin x, is never larger than |Phi|
    assert np.all(np.sign(dist) == np.sign(run3.link_errors))
    assert np.all(np.abs(dist) <= np.abs(run3.link_errors) + 1e-9)
    with pytest.raises(ValueError, match="distances"):
        reading_values(run3, distances=dist[1:])
    with pytest.raises(ValueError, match="Reading"):
        reading_values(run3, ["phi abs"])


def test_score_is_scale_free_and_sorted():
    paper = {c.key: c.paper_error for c in PAPER_TABLE1}
    rng = np.random.default_rng(0)
    exact, noisy = Reading("phi", "abs", "pointwise"), Reading("phi", "square", "pointwise")
    zero = Reading("phi", "signed", "pointwise")
    values = {k: {exact.key: 20.0 * p, noisy.key: p * rng.uniform(0.5, 2.0), zero.key: 0.0}
              for k, p in paper.items()}
    scores = score_readings(values, readings=[noisy, zero, exact])
    assert [s.reading for s in scores] == [exact, noisy, zero]
    best = scores[0]
    assert best.spread == pytest.approx(0.0, abs=1e-12) and best.worst == pytest.approx(1.0)
    assert best.scale == pytest.approx(20.0)
    for name, (a, b) in RATIO_ROWS.items():
        assert best.ratios[name] == pytest.approx(paper[a] / paper[b])
        assert best.paper_ratios[name] == pytest.approx(paper[a] / paper[b])
    assert scores[1].spread > 0.05 and scores[1].worst >= math.exp(scores[1].spread) * 0.99
    assert scores[2].spread == math.inf
    del values["unknown"]
    with pytest.raises(ValueError, match="unknown"):
        score_readings(values, readings=[exact])


def test_penalty_ratio():
    assert penalty_ratio(0.00299, 0.01928 - 0.00299) == pytest.approx(0.01928 / 0.00299)
    np.testing.assert_allclose(penalty_ratio([0.01, 0.02], 0.02), [3.0, 2.0])
    with pytest.raises(ValueError, match="known_error"):
        penalty_ratio(0.0, 0.01)
    with pytest.raises(ValueError, match="offset"):
        penalty_ratio(0.01, -0.01)


def test_current_penalty_runs_or_reuses_each_pair():
    variants = [Variant("fit", "ours", {}), Variant("fit", "w_N = 0.1", {"w_N": 0.1}, True)]
    known = simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=1.0)
    calls = []
    rows = current_penalty(lambda d, t: calls.append((d, t)), variants=variants,
                           duration=1.0, horizon=0.5, reuse=[known])
    assert rows[0].known is known and rows[0].reused == (True, False)
    assert rows[1].reused == (False, False) and rows[1].stated
    assert calls[-1] == (30, 30)                          # three runs of 10 samples
    unknown = simulate(ShapeMPC(Sinusoid(), horizon=0.5, w_N=0.1), duration=1.0,
                       estimate="unknown")
    np.testing.assert_array_equal(rows[1].unknown.q, unknown.q)
    r = rows[1]
    assert r.ratio == pytest.approx(r.unknown_error / r.known_error)
    assert r.offset == pytest.approx(r.unknown_error - r.known_error)
    assert penalty_ratio(r.known_error, max(r.offset, 0.0)) == pytest.approx(max(r.ratio, 1))
    # a run of another duration is not reused
    assert current_penalty(variants=variants[:1], duration=0.5, horizon=0.5,
                           reuse=[known])[0].reused == (False, False)
    with pytest.raises(TypeError, match="Variant"):
        current_penalty(variants=[1])
    with pytest.raises(TypeError, match="SimulationResult"):
        current_penalty(reuse=["run"])
    assert PENALTY_VARIANTS[0].settings == {}


# ---------------------------------------------------------------------------- sensitivity


def test_sensitivity_rows_are_the_runs_they_claim():
    calls = []
    variants = [Variant("l", "l = 0.1 m", {"half_length": 0.1}),
                Variant("diagnostic", "w_N = 0.1", {"w_N": 0.1}, stated=True)]
    study = sensitivity(lambda d, t: calls.append((d, t)), duration=1.0, durations=(2.0,),
                        variants=variants, transient=0.5, horizon=0.5)
    assert [r.group for r in study.rows] == ["baseline", "duration", "l", "diagnostic"]
    base = simulate(ShapeMPC(Sinusoid(), horizon=0.5), duration=1.0)
    np.testing.assert_array_equal(study.baseline.q, base.q)
    assert study.rows[0].metrics["avg_link_error"] == base.metrics["avg_link_error"]
    np.testing.assert_array_equal(study.rows[1].result.q, study.long.q)     # 2 s = the long run
    l01 = simulate(ShapeMPC(Sinusoid(), horizon=0.5, half_length=0.1), duration=1.0)
    assert study.rows[2].metrics["avg_link_error"] == l01.metrics["avg_link_error"]
    assert study.rows[3].stated and not study.rows[2].stated
    assert calls[-1] == (40, 40)                     # 20 + 10 + 10 samples
    assert study.definitions["mean_abs"] == study.rows[0].errors["mean_abs"]
    rec = study.records()
    assert rec[2]["value"] == "l = 0.1 m" and set(rec[0]) >= {"avg_link_error", "mean_sq_steady"}
    assert study.wall_time > 0


def test_default_variants_change_one_unstated_choice_each():
    groups = {v.group for v in SENSITIVITY_VARIANTS}
    assert groups == {"l", "N", "R", "diagnostic"}
    for v in SENSITIVITY_VARIANTS:
        assert len(v.settings) == 1
        if "only" in v.label:             # (13c)'s I_4 read with N = 6: four rates weighted
            assert sum(w > 0 for w in v.settings["R"][2:]) == 4
        ShapeMPC(Sinusoid(), horizon=0.2, **v.settings)     # every variant is a valid setting
    assert all(v.stated for v in SENSITIVITY_VARIANTS if v.group == "diagnostic")


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(variants=[1]), TypeError, "Variant"),
        (dict(variants=[Variant("x", "x", {"horizon": 1.0})]), ValueError, "horizon"),
        (dict(transient=20.0), ValueError, "transient"),
        (dict(durations="ab"), TypeError, "durations"),
        (dict(progress="bar"), TypeError, "progress"),
    ],
)
def test_sensitivity_refuses_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        sensitivity(**kwargs)


# ----------------------------------------------------------------------------- lower bound


def test_link_speed_bounds_hold_along_a_run(run3):
    s = link_speed_bounds(6, 0.2)
    current = np.asarray(run3.info["current"])
    qdot = kinematic_model(run3.q[:-1], run3.u, current)
    Xd, Yd = link_velocities(run3.q[:-1], qdot, 0.2)
    assert np.all(np.hypot(Xd, Yd) <= s[None, :] + 1e-7)
    # the bound is attained in the limit: u at its corner, all link rates aligned
    assert np.hypot(Xd, Yd).max() > 0.6 * s.min()


@pytest.mark.parametrize("settings", [{}, {"R": (0.01, 0.01) + (0.005,) * 6},
                                      {"half_length": 0.1}])
def test_average_error_lower_bound_holds(settings):
    mpc = ShapeMPC(Sinusoid(), horizon=0.5, **settings)
    r = simulate(mpc, duration=3.0)
    l = mpc.settings.half_length
    for power in (1, 2):
        bound = average_error_lower_bound(half_length=l, duration=3.0, power=power)
        assert 0 < bound <= np.mean(np.abs(r.link_errors) ** power)


def test_average_error_lower_bound_values():
    # the paper's setting: l = 0.2 m, 15 s, known current -> above the paper's 0.00299
    assert average_error_lower_bound() == pytest.approx(0.0037727, abs=1e-6)
    assert average_error_lower_bound() > 0.00299
    # it scales like 1/(K + 1) with the duration once the start-up is over
    b15, b30 = average_error_lower_bound(duration=15.0), average_error_lower_bound(duration=30.0)
    assert b30 == pytest.approx(b15 * 151 / 301, rel=1e-12)
    # a robot that starts on the path is forced to nothing: all centres on y = x
    q_on = np.r_[0.0, 0.0, np.full(6, np.pi / 4)]
    X, Y = link_positions(q_on, 0.2)
    np.testing.assert_allclose(Line(1.0).phi(X, Y), 0.0, atol=1e-15)
    assert average_error_lower_bound(Line(1.0), q_on) == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ValueError, match="gradient_bound"):
        average_error_lower_bound(Circle(2.0))
    with pytest.raises(ValueError, match="power"):
        average_error_lower_bound(power=3)


# ------------------------------------------------------------------------------------ paths


@pytest.mark.parametrize(
    "spec, expected",
    [
        ("sinusoid", Sinusoid()), ("sinusoid:0.5,2", Sinusoid(0.5, 2.0)), ("line", Line(0.5)),
        ("line:1", Line(1.0)), ("line:1,2", Line(1.0, 2.0)), ("circle", Circle(2.0)),
        ("circle:3", Circle(3.0)), ("circle:3,1,-1", Circle(3.0, (1.0, -1.0))),
        ("  Circle ", Circle(2.0)),
        ("y - 0.5*sin(1.5*x)", Path.from_expression("y-0.5*sin(1.5*x)")),
    ],
)
def test_path_from_spec(spec, expected):
    path = path_from_spec(spec)
    assert isinstance(path, Path)
    assert (path.expr - expected.expr).simplify() == 0


@pytest.mark.parametrize(
    "spec, error, match",
    [
        ("line:a", ValueError, "comma-separated"), ("circle:1,2", ValueError, "circle takes"),
        ("sinusoid:1", ValueError, "sinusoid takes"), ("abs(x)", ValueError, "kink"),
        ("__import__('os')", ValueError, "refused"), (3, TypeError, "path must be a string"),
        ("circle:-1", ValueError, "radius must be > 0"),
    ],
)
def test_path_from_spec_refuses(spec, error, match):
    with pytest.raises(error, match=match):
        path_from_spec(spec)


def test_html_table():
    markup = html_table([{"a": 1.23456, "b": "x<y"}], [("a", "A"), ("b", "B")], {"a": ".2f"})
    assert "<th>A</th>" in markup and "<td>1.23</td>" in markup and "x&lt;y" in markup
    with pytest.raises(ValueError, match="at least one row"):
        html_table([])


def test_table1_row_properties():
    row = Table1Row(PAPER_TABLE1[0], {"avg_link_error": 1.0, "avg_solve_time": 2.0,
                                      "active_constraints": 3})
    assert (row.avg_link_error, row.avg_solve_time, row.active_constraints) == (1.0, 2.0, 3)
    assert paper_initial_state().shape == (8,)
