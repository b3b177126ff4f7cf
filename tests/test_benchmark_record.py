"""Tests of the benchmark's record (snaketutor.book.records): read, checked against its schema and
its targets with the right arithmetic; the recorded closed loops agree."""

from __future__ import annotations

import json

import pytest

from snaketutor.book.records import (
    OBSTACLE_KEYS,
    TARGETS,
    BenchmarkResults,
    check_targets,
    load_benchmark,
    load_record,
    record_file,
)
from snaketutor.studies.realtime import converged_variants, error_spread


@pytest.fixture()
def record(tmp_path, bench_row):
    rows = [bench_row("ipm", 1.0, p99=6.0, loop=0.05, speed=20.0, dompc=5.0),
            bench_row("rti", 0.4, error=0.065 * 1.01),
            bench_row("opti-mx", 20.0), bench_row("do-mpc", 5.0)]
    file = tmp_path / "results.json"
    file.write_text(json.dumps({"machine": "test machine", "date": "2026-01-01 00:00", "steps": 20,
                                "cold_cache": False, "rows": rows}))
    return file


def test_load_benchmark_reads_the_record(record):
    bench = load_benchmark(record)
    assert isinstance(bench, BenchmarkResults)
    assert (bench.machine, bench.steps, bench.cold_cache) == ("test machine", 20, False)
    assert bench.variants == ["ipm", "rti", "opti-mx", "do-mpc"]
    assert bench.row("rti")["median_ms"] == 0.4 and bench.has("do-mpc") and not bench.has("x")
    assert bench.source == str(record)
    with pytest.raises(ValueError, match="variant must be one of"):
        bench.row("fatrop")


def test_check_targets_computes_met_from_the_record(record):
    rows = {t["target"]: t for t in check_targets(load_benchmark(record))}
    assert len(rows) == len(TARGETS)
    by_key = {t.key: rows[t.description] for t in TARGETS}
    assert by_key["default-median"]["met"] is True                  # 1.0 <= 1.5 ms
    assert by_key["default-p99"]["met"] is False                    # 6.0 > 5 ms
    assert by_key["rti-median"]["met"] is True                      # 0.4 <= 0.5 ms
    assert by_key["rti-error"]["measured"] == pytest.approx(1.0)    # 1 % from ipm's
    assert by_key["rti-error"]["met"] is True
    assert by_key["loop"]["measured"] == pytest.approx(0.05 * 150 / 20)
    assert by_key["loop"]["met"] is True and "scaled from 20 samples" in by_key["loop"]["note"]
    assert by_key["vs-baseline"]["met"] is True and by_key["vs-dompc"]["met"] is False
    assert by_key["vs-baseline"]["threshold"] == ">= 15 x"
    assert by_key["default-median"]["threshold"] == "<= 1.5 ms"


def test_check_targets_without_a_variant_says_not_measured(record):
    bench = load_benchmark(record)
    bench.rows = [r for r in bench.rows if r["variant"] != "rti"]
    rti = [t for t in check_targets(bench) if t["target"].startswith(("real-time", "rti"))]
    assert len(rti) == 2 and all(t["met"] is None and t["measured"] is None for t in rti)
    with pytest.raises(TypeError, match="results must be BenchmarkResults"):
        check_targets({"rows": []})


def test_load_benchmark_refuses_bad_records(tmp_path, bench_row):
    with pytest.raises(FileNotFoundError, match="bench_solvers.py --json"):
        load_benchmark(tmp_path / "none.json")
    with pytest.raises(TypeError, match="path must be a file name"):
        load_benchmark(3)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"machine": "m", "date": "d", "steps": 2,
                               "rows": [bench_row("ipm", 1)]}))
    with pytest.raises(ValueError, match=r"lacks the key\(s\) \['cold_cache'\]"):
        load_benchmark(bad)
    row = bench_row("ipm", 1)
    del row["p99_ms"]
    bad.write_text(json.dumps({"machine": "m", "date": "d", "steps": 2, "cold_cache": True,
                               "rows": [row]}))
    with pytest.raises(ValueError, match=r"row 0 \('ipm'\) lacks \['p99_ms'\]"):
        load_benchmark(bad)
    bad.write_text(json.dumps({"machine": "m", "date": "d", "steps": 2, "cold_cache": True,
                               "rows": []}))
    with pytest.raises(ValueError, match="non-empty list"):
        load_benchmark(bad)
    bad.write_text(json.dumps({"machine": "m", "date": "d", "steps": 0, "cold_cache": True,
                               "rows": [bench_row("ipm", 1)]}))
    with pytest.raises(ValueError, match="'steps' must be a positive integer"):
        load_benchmark(bad)


def test_the_recorded_benchmark_agrees_on_the_closed_loop():
    bench = load_benchmark()
    assert bench.has("ipm")
    assert error_spread(bench, converged_variants(bench)) < 1.0
    rti = [v for v in bench.variants if v not in converged_variants(bench)]
    assert rti and error_spread(bench, rti) < 2.0
    assert all(r["failures"] == 0 for r in bench.rows)


def test_the_package_ships_its_records_read_through_importlib_resources():
    """Both records are package data (read wherever the package is installed), and checked
    against their schemas when read."""
    assert record_file("solvers").is_file() and record_file("obstacles").is_file()
    solvers = load_record("solvers")
    assert solvers["steps"] == 150 and load_benchmark().rows == solvers["rows"]
    obstacles = load_record("obstacles")
    assert set(OBSTACLE_KEYS) <= set(obstacles) and obstacles["collision_samples"] == 0
    with pytest.raises(ValueError, match="name must be one of"):
        load_record("results")
    with pytest.raises(TypeError, match="name must be text"):
        load_record(3)


def test_the_obstacle_schema_names_what_is_missing():
    from snaketutor.book.records import obstacle_record

    data = dict(load_record("obstacles"))
    del data["speed_ratio"]
    with pytest.raises(ValueError, match="speed_ratio"):
        obstacle_record(data, "a run")
