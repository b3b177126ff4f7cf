"""Tests of snaketutor.studies.realtime and snaketutor.studies.sampling: the lock-step
comparisons and the sweep give the converged optimum's closed loop (the same numbers as
``simulate``); the sampling study compares on the grid it says; rows are ranked into the ladder
with the right arithmetic; bad arguments are refused by name; and their figures. No timing is
asserted: only the deterministic closed-loop errors, iteration counts and identities.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from snaketutor.book.realtime import (
    hessian_structure_figure,
    horizon_sweep_figure,
    ladder_figure,
    profile_figure,
    sampling_figure,
)
from snaketutor.mpc import ShapeMPC  # noqa: E402
from snaketutor.paths import Sinusoid  # noqa: E402
from snaketutor.profiling import SolveProfile  # noqa: E402
from snaketutor.simulation import simulate  # noqa: E402
from snaketutor.solvers.banded import BandedOCP  # noqa: E402
from snaketutor.studies import realtime  # noqa: E402
from snaketutor.studies.realtime import (  # noqa: E402
    LADDER,
    HorizonSweep,
    banded_ocp,
    build_time,
    compare_backends,
    converged_variants,
    error_spread,
    horizon_sweep,
    ladder,
    paper_solve_times,
)
from snaketutor.studies.sampling import on_grid, sampling_study  # noqa: E402
from snaketutor.studies.table1 import PAPER_TABLE1  # noqa: E402

PATH = Sinusoid()


@pytest.fixture(scope="module")
def short_rows():
    return compare_backends(["ipm", "ipopt", ("ipm, no JIT", "ipm", False), "rti"], steps=8,
                            horizon=0.5)


def test_compare_backends_rows(short_rows):
    keys = {"variant", "solver", "jit", "horizon", "dt", "M", "steps", "cold_ms", "median_ms",
            "mean_ms", "p99_ms", "max_ms", "iterations", "build_s", "loop_s", "avg_link_error",
            "fallbacks", "failures"}
    assert [r["variant"] for r in short_rows] == ["ipm", "ipopt", "ipm, no JIT", "rti"]
    for r in short_rows:
        assert set(r) == keys
        assert (r["horizon"], r["dt"], r["M"], r["steps"]) == (0.5, 0.1, 5, 8)
        assert r["failures"] == 0 and r["cold_ms"] > 0
        assert r["median_ms"] <= r["max_ms"] and r["p99_ms"] <= r["max_ms"]
    by = {r["variant"]: r for r in short_rows}
    assert by["ipm, no JIT"]["jit"] is False and by["ipopt"]["jit"] is False


def test_converged_backends_give_the_same_closed_loop(short_rows):
    assert converged_variants(short_rows) == ["ipm", "ipopt", "ipm, no JIT"]
    assert error_spread(short_rows, converged_variants(short_rows)) < 1e-3     # [%]
    assert error_spread(short_rows, ["rti"]) < 2.0


def test_compare_backends_is_the_closed_loop_of_simulate():
    row, = compare_backends(["ipopt"], steps=6, horizon=0.5)
    result = simulate(ShapeMPC(PATH, horizon=0.5, solver="ipopt"), duration=0.6)
    assert np.isclose(row["avg_link_error"], result.metrics["avg_link_error"], rtol=1e-12)
    assert row["iterations"] == np.median(result.iterations[1:])


def test_compare_backends_reports_progress():
    calls = []
    compare_backends("ipm", steps=3, horizon=0.3, progress=lambda d, t: calls.append((d, t)))
    assert calls == [(1, 3), (2, 3), (3, 3)]


@pytest.mark.parametrize("variants, error, match", [
    (["nope"], ValueError, "solver must be one of"),
    ([("a", "ipm", "yes")], TypeError, "jit must be True, False or None"),
    ([("x", "ipm", None), ("x", "ipopt", None)], ValueError, "labels must be distinct"),
    ([], ValueError, "at least one back-end"),
    (42, TypeError, "variants must be a list"),
    ([("only two", "ipm")], TypeError, "a variant must be a solver name"),
])
def test_compare_backends_refuses_bad_variants(variants, error, match):
    with pytest.raises(error, match=match):
        compare_backends(variants, steps=2, horizon=0.3)


def test_compare_backends_refuses_bad_settings():
    with pytest.raises(ValueError, match="whole multiple of dt"):
        compare_backends(["ipm"], steps=2, horizon=0.25, dt=0.1)
    with pytest.raises(ValueError, match="steps must be an integer >= 2"):
        compare_backends(["ipm"], steps=1)
    with pytest.raises(TypeError, match="progress must be None or a callable"):
        compare_backends(["ipm"], steps=2, horizon=0.3, progress="bar")


# ------------------------------------------------------------------------ horizon sweep


def test_paper_solve_times_are_table1s():
    times = paper_solve_times()
    assert list(times) == sorted(times) == [0.2, 0.5, 1.0, 1.5, 2.0, 2.5]
    for case in PAPER_TABLE1:
        if case.estimate == "known":
            assert times[case.horizon] == case.paper_solve_time


def test_horizon_sweep_runs_every_pair_and_agrees():
    calls = []
    sweep = horizon_sweep(("ipm", "ipopt"), (0.5, 0.3), steps=4,
                          progress=lambda d, t: calls.append((d, t)))
    assert isinstance(sweep, HorizonSweep)
    assert sweep.horizons == (0.5, 0.3) and sweep.variants == ("ipm", "ipopt")
    assert len(sweep.rows) == 4 and sweep.wall_time > 0
    T, M = sweep.series("ipm", "M")
    assert T.tolist() == [0.3, 0.5] and M.tolist() == [3, 5]          # sorted by horizon
    for h in sweep.horizons:
        rows = [r for r in sweep.rows if r["horizon"] == h]
        assert error_spread(rows, reference="ipm") < 1e-3
    assert calls[-1] == (8, 8) and [d for d, _ in calls] == sorted(d for d, _ in calls)
    with pytest.raises(ValueError, match="variant must be one of"):
        sweep.series("fatrop")
    with pytest.raises(ValueError, match="key must be one of"):
        sweep.series("ipm", "speed")


def test_horizon_sweep_refuses_bad_horizons():
    with pytest.raises(ValueError, match="at least one horizon"):
        horizon_sweep(("ipm",), ())
    with pytest.raises(ValueError, match="whole multiple of dt"):
        horizon_sweep(("ipm",), (0.25,), dt=0.1)
    with pytest.raises(TypeError, match="horizons must be a sequence"):
        horizon_sweep(("ipm",), ("long",))


def test_sweep_accepts_a_single_labelled_variant():
    sweep = horizon_sweep(("plain ipm", "ipm", False), (0.3,), steps=2)
    assert sweep.variants == ("plain ipm",) and sweep.rows[0]["jit"] is False


# ------------------------------------------------------------------ the sampling study


@pytest.fixture(scope="module")
def sampling_cases():
    return sampling_study(((0.5, 0.1), (0.5, 0.05)), duration=1.0, grid=0.1)


def test_sampling_study_compares_on_the_grid(sampling_cases):
    coarse, fine = sampling_cases
    assert (coarse.M, fine.M) == (5, 10)
    assert coarse.grid_error == pytest.approx(coarse.own_error, rel=1e-12)
    assert fine.grid_error == pytest.approx(np.abs(fine.result.link_errors[::2]).mean(), rel=1e-12)
    assert fine.own_error == pytest.approx(np.abs(fine.result.link_errors).mean(), rel=1e-12)
    for c in sampling_cases:
        assert c.solves_per_second == pytest.approx(1 / c.dt)
        assert c.load == pytest.approx(c.median_ms / (1e3 * c.dt))
        assert c.load_max >= c.load
        rec = c.record()
        assert rec["load_pct"] == pytest.approx(100 * c.load) and rec["fallbacks"] == c.fallbacks
        assert len(c.result.t) == round(1.0 / c.dt) + 1


def test_sampling_study_refuses_bad_cases():
    with pytest.raises(TypeError, match="cases must be a sequence"):
        sampling_study((0.5, 0.1))
    with pytest.raises(ValueError, match="at least one"):
        sampling_study(())
    with pytest.raises(ValueError, match="whole multiple of every case's delta"):
        sampling_study(((0.6, 0.03),), duration=1.2)
    with pytest.raises(ValueError, match="duration must be a positive whole multiple of grid"):
        sampling_study(((0.5, 0.1),), duration=1.05)
    with pytest.raises(ValueError, match="solver must be one of"):
        sampling_study(solver="fast")


def test_on_grid_picks_the_grid_samples(sampling_cases):
    fine = sampling_cases[1]
    t, e = on_grid(fine.result, 0.2)
    assert (np.allclose(t, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
            and np.array_equal(e, fine.result.link_errors[::4]))
    with pytest.raises(ValueError, match="whole multiple of the run's dt"):
        on_grid(fine.result, 0.075)
    with pytest.raises(TypeError, match="result must be a SimulationResult"):
        on_grid({"t": []})


def test_ladder_arithmetic(bench_row):
    rows = [bench_row("opti-mx", 24.0, error=0.065), bench_row("ipopt", 6.0), bench_row("ipm", 1.2),
            bench_row("rti", 0.6, error=0.065 * 1.002)]
    steps = ladder(rows)
    assert [s["variant"] for s in steps] == [v for v, _ in LADDER if v in
                                             {"opti-mx", "ipopt", "ipm", "rti"}]
    by = {s["variant"]: s for s in steps}
    assert by["opti-mx"]["speedup_vs_baseline"] == 1.0 and by["opti-mx"]["gain"] == 1.0
    assert by["ipopt"]["gain"] == pytest.approx(4.0) and by["ipm"]["gain"] == pytest.approx(5.0)
    assert by["rti"]["speedup_vs_baseline"] == pytest.approx(40.0)
    assert by["rti"]["error_vs_baseline_pct"] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="none of the steps"):
        ladder([bench_row("do-mpc", 3.0)])


def test_error_spread_and_its_refusals(bench_row):
    rows = [bench_row("ipm", 1.0, error=0.1), bench_row("ipopt", 2.0, error=0.1001),
            bench_row("rti", 0.5, error=0.098)]
    assert error_spread(rows, ["ipopt"]) == pytest.approx(0.1)
    assert error_spread(rows, []) == 0.0
    assert error_spread(rows) == pytest.approx(2.0)
    assert error_spread(rows, ["rti"], reference="ipopt") == pytest.approx(
        100 * (1 - 0.098 / 0.1001))
    with pytest.raises(ValueError, match="reference must be one of"):
        error_spread(rows, reference="fatrop")
    with pytest.raises(ValueError, match="are not in the rows"):
        error_spread(rows, ["fatrop"])
    with pytest.raises(TypeError, match="rows must be a list of rows"):
        error_spread([1, 2])


def test_banded_ocp_is_the_backends_own_or_a_new_one():
    mpc = ShapeMPC(PATH, horizon=0.3)
    assert banded_ocp(mpc) is mpc.backend.view
    other = banded_ocp(ShapeMPC(PATH, horizon=0.3, solver="ipopt", n_links=4))
    assert isinstance(other, BandedOCP)
    assert (other.kd, other.nx) == (2 * (4 + 2) - 1, 3 * (4 + 2))
    with pytest.raises(TypeError, match="mpc must be a ShapeMPC"):
        banded_ocp(None)


def test_build_time_with_an_empty_cache_uses_a_temporary_folder(monkeypatch):
    """An empty cache is a temporary folder handed to the solver options (removed afterwards);
    the environment is never touched."""
    import os

    seen = []

    class Recorder:
        def __init__(self, *args, **kwargs):
            seen.append(kwargs.get("jit_cache"))

    monkeypatch.setattr(realtime, "ShapeMPC", Recorder)
    monkeypatch.setenv("SNAKETUTOR_JIT_CACHE", "/some/cache")
    assert build_time("ipm", cold_cache=True) >= 0
    assert seen[-1] is not None and not os.path.exists(seen[-1])     # a temporary, removed
    assert os.environ["SNAKETUTOR_JIT_CACHE"] == "/some/cache"
    build_time("ipm")
    assert seen[-1] is None


def test_an_empty_cache_compiles_afresh(tmp_path):
    """``jit_cache`` reaches the compiler: a build with a new cache folder fills it."""
    from snaketutor._jit import compiler_available

    if not compiler_available():
        pytest.skip("no C compiler")
    ShapeMPC(PATH, horizon=0.3, jit=True, jit_cache=str(tmp_path / "c"))
    assert list((tmp_path / "c").glob("*.o"))


def test_build_time_refuses_bad_arguments():
    with pytest.raises(ValueError, match="solver must be one of"):
        build_time("fast")
    with pytest.raises(TypeError, match="cold_cache must be True or False"):
        build_time("ipm", cold_cache="yes")


def test_profile_figure_labels_every_part():
    p = SolveProfile("ipm", True, 5, {"a": 1.0, "b": 3.0}, {"a": "function evaluation",
                                                             "b": "Python and numpy"},
                     4.0, 3.5, 3.0)
    fig = profile_figure([p, p])
    axes = [ax for ax in fig.axes if ax.get_yticklabels()]
    assert len(axes) == 2
    ax = axes[0]
    at = {t.get_text(): y for t, y in zip(ax.get_yticklabels(), ax.get_yticks(), strict=True)}
    assert at["a"] > at["b"]                                            # the first part on top
    assert sorted(round(b.get_width(), 9) for b in ax.patches) == [1.0, 3.0]
    assert "ms" in ax.get_xlabel() and "ipm" in ax.get_title()
    assert any("75 %" in t.get_text() for t in ax.texts)
    plt.close(fig)
    with pytest.raises(TypeError, match="SolveProfile"):
        profile_figure([{"parts": {}}])


def test_ladder_figure_draws_the_record_and_the_live_run(bench_row):
    rows = [bench_row("opti-mx", 24.0), bench_row("ipm", 1.2)]
    fig = ladder_figure(ladder(rows), ladder(rows[:1]))
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and "[ms]" in ax.get_xlabel()
    widths = [b.get_width() for b in ax.patches]
    assert widths[:2] == [24.0, 1.2] and widths[2] == 24.0 and np.isnan(widths[3])
    plt.close(fig)
    with pytest.raises(TypeError, match="rows of snaketutor.studies.realtime.ladder"):
        ladder_figure([1])


def test_hessian_structure_figure_checks_its_input():
    H = np.diag([1.0, 2.0, 3.0]) + np.diag([0.5, 0.5], -1) + np.diag([0.5, 0.5], 1)
    band = np.array([[1.0, 2.0, 3.0], [0.5, 0.5, 0.0]])
    fig = hessian_structure_figure(H, band, 1)
    assert len(fig.axes) == 3 and "row i" in fig.axes[0].get_ylabel()     # two panels, colourbar
    plt.close(fig)
    with pytest.raises(ValueError, match="band must have shape"):
        hessian_structure_figure(H, band, 2)
    with pytest.raises(ValueError, match="square"):
        hessian_structure_figure(np.zeros((2, 3)), band, 1)


def test_horizon_sweep_figure_draws_each_variant_and_the_paper():
    rows = [{"variant": v, "horizon": T, "median_ms": m * T} for v, m in (("a", 1.0), ("b", 3.0))
            for T in (0.5, 1.0)]
    sweep = HorizonSweep(rows, (0.5, 1.0), ("a", "b"), 0.1, 0.0)
    fig = horizon_sweep_figure(sweep, {0.5: 0.05, 1.0: 0.12})
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert np.allclose(lines["b"].get_ydata(), [1.5, 3.0])
    paper = next(ln for label, ln in lines.items() if label.startswith("paper"))
    assert np.allclose(paper.get_ydata(), [50.0, 120.0])                  # s -> ms
    assert ax.get_yscale() == "log" and "[ms]" in ax.get_ylabel() and "[s]" in ax.get_xlabel()
    plt.close(fig)
    with pytest.raises(TypeError, match="HorizonSweep"):
        horizon_sweep_figure(rows)


def test_sampling_figure_reads_the_cases(sampling_cases):
    fig = sampling_figure(sampling_cases)
    a1, a2, a3 = fig.axes
    coarse = sampling_cases[0]
    _, e = on_grid(coarse.result, 0.1)
    assert np.allclose(a1.get_lines()[0].get_ydata(), np.abs(e).mean(axis=1))
    assert [b.get_height() for b in a2.patches] == [c.median_ms for c in sampling_cases]
    assert [b.get_height() for b in a3.patches] == pytest.approx(
        [100 * c.load for c in sampling_cases])
    assert "[s]" in a1.get_xlabel() and "[ms]" in a2.get_ylabel() and "[%]" in a3.get_ylabel()
    plt.close(fig)
    with pytest.raises(TypeError, match="SamplingCase"):
        sampling_figure([])
