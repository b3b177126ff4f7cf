"""The benchmark's record (``benchmarks/results.json``): its schema, and the speed targets the
benchmark prints beside its results.

``bench_solvers.py --json FILE`` writes the record; :func:`load_benchmark` reads and checks it.
The book's appendix "the solver benchmark" (book/benchmark.md) reads the JSON itself.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

__all__ = ["BenchmarkResults", "load_benchmark", "benchmark_results", "Target", "TARGETS",
           "check_targets", "DEFAULT_RESULTS", "ROW_KEYS"]

DEFAULT_RESULTS = Path(__file__).resolve().parent / "results.json"
"""The record in this repository."""

_TOP_KEYS = ("machine", "date", "steps", "cold_cache", "rows")
ROW_KEYS = ("variant", "jit", "cold_ms", "median_ms", "mean_ms", "p99_ms", "max_ms",
            "iterations", "build_s", "loop_s", "avg_link_error", "fallbacks", "failures",
            "speedup_vs_baseline", "speedup_vs_dompc", "error_vs_baseline_pct")
"""The keys of a row of the record."""


@dataclass
class BenchmarkResults:
    """The recorded benchmark, ``benchmarks/results.json`` (:func:`load_benchmark`).

    Attributes
    ----------
    machine : str
        The machine line the benchmark printed.
    date : str
    steps : int
        Closed-loop samples of every variant.
    cold_cache : bool
        Whether the JIT cache started empty (then the build times include compiling).
    rows : list of dict
        One per variant, with the keys of the file's schema.
    source : str
        Where it was read from.
    """

    machine: str
    date: str
    steps: int
    cold_cache: bool
    rows: list
    source: str = ""

    @property
    def variants(self) -> list:
        """The variants' labels, in the file's order."""
        return [r["variant"] for r in self.rows]

    def has(self, variant: str) -> bool:
        """Whether the record holds ``variant``."""
        return variant in self.variants

    def row(self, variant: str) -> dict:
        """The row of one variant."""
        for r in self.rows:
            if r["variant"] == variant:
                return r
        raise ValueError(f"variant must be one of {self.variants}, got {variant!r}")


def load_benchmark(path=None) -> BenchmarkResults:
    """Read the benchmark's JSON record (``bench_solvers.py --json``).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Default :data:`DEFAULT_RESULTS`, this repository's ``benchmarks/results.json``.

    Returns
    -------
    BenchmarkResults

    Raises
    ------
    FileNotFoundError
        With the command that writes the file.
    ValueError
        When a key of the schema is missing; the message names it.
    """
    path = DEFAULT_RESULTS if path is None else path
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a file name, got {type(path).__name__}")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"no benchmark record at {path}; write one with `python benchmarks/bench_solvers.py "
            f"--json {path}` (or `python3 tasks.py bench`)")
    return benchmark_results(json.loads(path.read_text(encoding="utf-8")), str(path))


def benchmark_results(data, source: str = "") -> BenchmarkResults:
    """The benchmark's record from its JSON data (what :func:`load_benchmark` reads, or what
    ``bench_solvers.py`` is about to write), checked against the schema.

    Raises
    ------
    ValueError
        When a key of the schema is missing; the message names it.
    """
    path = source or "the record"
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the record must be a JSON object with keys {list(_TOP_KEYS)}")
    missing = [k for k in _TOP_KEYS if k not in data]
    if missing:
        raise ValueError(f"{path}: the record lacks the key(s) {missing}")
    if isinstance(data["steps"], bool) or not isinstance(data["steps"], int) or data["steps"] < 1:
        raise ValueError(f"{path}: 'steps' must be a positive integer, got {data['steps']!r}")
    rows = data["rows"]
    if not isinstance(rows, list) or not rows:
        raise ValueError(f"{path}: 'rows' must be a non-empty list of variants")
    for i, row in enumerate(rows):
        lacking = [k for k in ROW_KEYS if k not in row]
        if lacking:
            raise ValueError(f"{path}: row {i} ({row.get('variant', '?')!r}) lacks {lacking}")
    return BenchmarkResults(str(data["machine"]), str(data["date"]), int(data["steps"]),
                            bool(data["cold_cache"]), rows, source)


@dataclass(frozen=True)
class Target:
    """One speed target of the benchmark.

    Attributes
    ----------
    key : str
    description : str
    variant : str
        The benchmark row it is read from.
    quantity : str
        A key of the row, or ``"loop_150_s"`` (the closed loop's wall time scaled to 150
        samples, 15 s) or ``"error_vs_default_pct"`` (|error / the default's error - 1| in %).
    threshold : float
    unit : str
    at_most : bool
        True: met when the measured value is <= the threshold; False: when >=.
    """

    key: str
    description: str
    variant: str
    quantity: str
    threshold: float
    unit: str
    at_most: bool = True


TARGETS = (
    Target("default-median", "converged default (ipm): median solve time", "ipm", "median_ms",
           1.5, "ms"),
    Target("default-p99", "converged default (ipm): 99th percentile of the solve time", "ipm",
           "p99_ms", 5.0, "ms"),
    Target("rti-median", "real-time iteration (rti): median solve time", "rti", "median_ms",
           0.5, "ms"),
    Target("rti-error", "rti: closed-loop error, deviation from the converged default's", "rti",
           "error_vs_default_pct", 2.0, "%"),
    Target("loop", "15 s closed loop (150 samples) with the default: wall time", "ipm",
           "loop_150_s", 0.4, "s"),
    Target("vs-baseline", "default's median solve time: speed-up over opti-mx", "ipm",
           "speedup_vs_baseline", 15.0, "x", at_most=False),
    Target("vs-dompc", "default's median solve time: speed-up over do-mpc", "ipm",
           "speedup_vs_dompc", 8.0, "x", at_most=False),
)
"""The speed targets the benchmark is held to, as read from its record."""


def check_targets(results: BenchmarkResults, targets=TARGETS) -> list[dict]:
    """The targets beside the measured values, and whether each is met.

    Parameters
    ----------
    results : BenchmarkResults
    targets : sequence of Target
        Default :data:`TARGETS`.

    Returns
    -------
    list of dict
        Per target: ``target`` (description), ``threshold`` (e.g. ``"<= 1.5 ms"``),
        ``measured`` (float, or None when the record lacks the variant), ``unit``, ``met``
        (True, False, or None when not measured) and ``note`` (e.g. when the loop time is
        scaled from fewer samples).
    """
    if not isinstance(results, BenchmarkResults):
        raise TypeError(f"results must be BenchmarkResults (from load_benchmark()), "
                        f"got {type(results).__name__}")
    out = []
    for t in targets:
        if not isinstance(t, Target):
            raise TypeError(f"targets must be Target objects, got {type(t).__name__}")
        note, value = "", None
        if results.has(t.variant):
            row = results.row(t.variant)
            if t.quantity == "loop_150_s":
                value = row["loop_s"] * 150 / results.steps
                if results.steps != 150:
                    note = f"scaled from {results.steps} samples"
            elif t.quantity == "error_vs_default_pct":
                if results.has("ipm"):
                    value = 100 * abs(row["avg_link_error"] / results.row("ipm")["avg_link_error"]
                                      - 1)
            else:
                value = row[t.quantity]
        met = None if value is None else (value <= t.threshold if t.at_most
                                          else value >= t.threshold)
        sign = "<=" if t.at_most else ">="
        out.append({"target": t.description, "threshold": f"{sign} {t.threshold:g} {t.unit}",
                    "measured": None if value is None else float(value), "unit": t.unit,
                    "met": met, "note": note})
    return out
