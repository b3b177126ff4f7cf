"""The benchmark command must not rot: a short run of benchmarks/bench_solvers.py writes the
table and the JSON record the book's appendix reads. No timing is asserted."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
KEYS = {"variant", "jit", "cold_ms", "median_ms", "mean_ms", "p99_ms", "max_ms", "iterations",
        "build_s", "loop_s", "avg_link_error", "fallbacks", "failures", "speedup_vs_baseline",
        "speedup_vs_dompc", "error_vs_baseline_pct"}


def test_a_short_benchmark_run_writes_table_and_record(tmp_path):
    out, js = tmp_path / "r.md", tmp_path / "r.json"
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_solvers.py"),
                           "--steps", "4", "--only", "ipm,rti,opti-mx", "--out", str(out),
                           "--json", str(js)], capture_output=True, text=True, timeout=600,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    record = json.loads(js.read_text())
    assert record["steps"] == 4 and "cores" in record["machine"]
    rows = {r["variant"]: r for r in record["rows"]}
    assert set(rows) == {"ipm", "rti", "opti-mx"}
    for r in rows.values():
        assert set(r) == KEYS and r["failures"] == 0
        assert r["median_ms"] <= r["max_ms"]
    assert rows["opti-mx"]["speedup_vs_baseline"] == 1.0
    assert rows["ipm"]["error_vs_baseline_pct"] == pytest.approx(0.0, abs=1e-3)   # same loop
    assert abs(rows["rti"]["error_vs_baseline_pct"]) < 2.0
    table = out.read_text()
    assert table.startswith("Machine: ") and "| ipm |" in table and "| opti-mx |" in table


def test_the_recorded_benchmark_is_complete():
    """The package's solvers record (the appendix's source) has every variant."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_solvers import VARIANTS

    from snaketutor.book.records import load_record

    record = load_record("solvers")
    labels = [r["variant"] for r in record["rows"]]
    assert labels == [v[0] for v in VARIANTS] + ["do-mpc"]
    assert record["steps"] == 150
    assert (ROOT / "benchmarks" / "RESULTS.md").read_text().startswith("Machine: ")


def test_the_run_leaves_only_its_outputs(tmp_path):
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_solvers.py"),
                           "--steps", "2", "--only", "ipm", "--json", "r.json"],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
    bad = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_solvers.py"),
                          "--steps", "1"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--steps must be at least 2" in bad.stderr


def test_the_plant_benchmark_runs_and_writes_its_table(tmp_path):
    out = tmp_path / "plants.md"
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_plants.py"),
                           "--duration", "0.5", "--repeats", "1", "--out", str(out)],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    table = out.read_text()
    assert "| kinematic |" in table and "| dynamic |" in table
