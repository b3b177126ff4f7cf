"""The benchmark records the chapters read: package data, their schemas and the speed targets.

Two records ship with the package, in ``snaketutor/book/records/``, and are read through
``importlib.resources``, so a chapter exported as a notebook finds them wherever the
package is installed:

- ``solvers.json``, the solver benchmark (the appendix *the solver benchmark* and the chapter
  *Making it real-time*), written by ``benchmarks/bench_solvers.py`` (``python3 tasks.py
  bench``) and read as ``BenchmarkResults`` by :func:`load_benchmark`;
- ``obstacles.json``, the obstacle back-ends side by side (the chapter *Threading a cluttered
  corridor*), written by ``benchmarks/bench_obstacles.py``.

:func:`load_record` reads either by name, checked against its schema. The benchmark scripts
write into :data:`RECORDS_DIR` by default and check what they write with the functions here:
the benchmarks import the package, never the reverse.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from .._validation import check_text

__all__ = ["RECORD_NAMES", "RECORDS_DIR", "ROW_KEYS", "OBSTACLE_KEYS", "load_record",
           "load_benchmark"]

RECORD_NAMES = {"solvers": "benchmarks/bench_solvers.py",
                "obstacles": "benchmarks/bench_obstacles.py"}
"""The records the package ships, and the script that writes each."""

RECORDS_DIR = Path(__file__).resolve().parent / "records"
"""Where the benchmark scripts write the records by default (the package's data folder)."""

_TOP_KEYS = ("machine", "date", "steps", "cold_cache", "rows")
ROW_KEYS = ("variant", "jit", "cold_ms", "median_ms", "mean_ms", "p99_ms", "max_ms",
            "iterations", "build_s", "loop_s", "avg_link_error", "fallbacks", "failures",
            "speedup_vs_baseline", "speedup_vs_dompc", "error_vs_baseline_pct")
"""The keys of a row of the solver benchmark's record."""

OBSTACLE_KEYS = ("steps", "reference", "ipm_median_ms", "ipm_p90_ms", "ref_median_ms",
                 "ref_p90_ms", "speed_ratio", "max_plan_difference", "max_cost_difference",
                 "ipm_fallbacks", "ref_failures", "min_clearance", "min_sample_clearance",
                 "collision_samples", "collision_intervals", "machine")
"""The keys of the obstacle record (what ``bench_obstacles.py`` writes)."""


def record_file(name: str):
    """The package's record ``name`` (a key of :data:`RECORD_NAMES`), as a resource of
    ``importlib.resources``."""
    check_text("name", name)
    if name not in RECORD_NAMES:
        raise ValueError(f"name must be one of {sorted(RECORD_NAMES)}, got {name!r}")
    return files("snaketutor.book").joinpath("records", f"{name}.json")


def load_record(name: str) -> dict:
    """The package's record ``name``, read and checked against its schema.

    Parameters
    ----------
    name : {"solvers", "obstacles"}

    Returns
    -------
    dict
        The record's JSON: for ``"solvers"`` the keys ``machine``, ``date``, ``steps``,
        ``cold_cache`` and ``rows`` (see :data:`ROW_KEYS`); for ``"obstacles"`` those of
        :data:`OBSTACLE_KEYS`.

    Raises
    ------
    FileNotFoundError
        With the command that writes the record.
    ValueError
        When a key of the schema is missing; the message names it.

    Examples
    --------
    >>> load_record("solvers")["steps"]
    150
    """
    resource = record_file(name)
    if not resource.is_file():
        raise FileNotFoundError(f"the package has no {name} record; write one with "
                                f"`python {RECORD_NAMES[name]}`")
    data = json.loads(resource.read_text(encoding="utf-8"))
    source = f"the package's {name} record"
    if name == "solvers":
        benchmark_results(data, source)
    else:
        obstacle_record(data, source)
    return data


def obstacle_record(data, source: str = "") -> dict:
    """The obstacle record from its JSON data (what :func:`load_record` reads, or what
    ``bench_obstacles.py`` is about to write), checked against :data:`OBSTACLE_KEYS`.

    Raises
    ------
    ValueError
        When a key is missing; the message names it.
    """
    path = source or "the record"
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the record must be a JSON object with keys "
                         f"{list(OBSTACLE_KEYS)}")
    missing = [k for k in OBSTACLE_KEYS if k not in data]
    if missing:
        raise ValueError(f"{path}: the record lacks the key(s) {missing}")
    return data


@dataclass
class BenchmarkResults:
    """The recorded solver benchmark (:func:`load_benchmark`).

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
    """Read the solver benchmark's record (``bench_solvers.py --json``).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        A record written elsewhere; default the package's own (:func:`load_record`).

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
    if path is None:
        return benchmark_results(load_record("solvers"), "the package's solvers record")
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
