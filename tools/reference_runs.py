"""Reference closed loops, recorded before a refactoring and compared after it, bit for bit.

A change that only moves code (a redesign, a new seam) must leave every number where it was.
This tool runs a fixed set of closed loops that between them drive every back-end, estimator,
path, plant and option that a refactoring can reach, and writes each run's arrays to a folder;
``compare`` runs them again and prints, per run, the largest difference of every array and any
difference in iterations, failures and metrics, and exits non-zero on any difference.

    python tools/reference_runs.py record DIR [--only R1,R15]
    python tools/reference_runs.py compare DIR [--only R1,R15]

Run both in the same environment (``.venv``) on the same machine: this compares two versions
of the code along the same path, not two machines (``tools/portability.py`` is for that). One
BLAS thread is set for both, so thread scheduling cannot move a bit. Wall times are not
compared. The folder is not committed (the arrays are ~2 MB, and they belong to a machine).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from snaketutor.currents import StepCurrent  # noqa: E402
from snaketutor.mpc import ShapeMPC  # noqa: E402
from snaketutor.paths import Circle, Line, Sinusoid  # noqa: E402
from snaketutor.simulation import simulate  # noqa: E402
from snaketutor.studies.obstacles import PAPER_FIELD  # noqa: E402

# name -> (what it covers, a function that returns a SimulationResult)
RUNS = {
    "R1": ("ipm, 15 s, known current",
           lambda: simulate(ShapeMPC(Sinusoid()), duration=15.0)),
    **{f"R{i}": (f"{solver}, {duration:g} s, known current",
                 (lambda solver=solver, duration=duration:
                  simulate(ShapeMPC(Sinusoid(), solver=solver), duration=duration)))
       for i, (solver, duration) in enumerate(
           [("ipopt", 6.0), ("fatrop", 6.0), ("sqp", 6.0), ("rti", 6.0), ("rti-hpipm", 6.0),
            ("rti-qrqp", 3.0), ("opti", 6.0), ("opti-mx", 3.0)], start=2)},
    "R10": ("ipm, stochastic estimate",
            lambda: simulate(ShapeMPC(Sinusoid()), duration=15.0, estimate="stochastic", seed=3)),
    "R11": ("ipm, unknown current",
            lambda: simulate(ShapeMPC(Sinusoid()), duration=15.0, estimate="unknown")),
    "R12": ("ipm, Kalman filter, 1 cm noise, a step in the current",
            lambda: simulate(ShapeMPC(Sinusoid()), duration=12.0, estimate="kalman",
                             measurement_noise=0.01,
                             current=StepCurrent(6.0, (0.25, -0.2)))),
    "R13": ("ipm, circle", lambda: simulate(ShapeMPC(Circle(2.0)), duration=10.0)),
    "R14": ("ipm, line", lambda: simulate(ShapeMPC(Line(0.5)), duration=10.0)),
    "R15": ("ipm, obstacles (fallbacks to ipopt happen here)",
            lambda: simulate(ShapeMPC(Sinusoid(), obstacles=PAPER_FIELD), duration=15.0)),
    "R16": ("ipopt, obstacles",
            lambda: simulate(ShapeMPC(Sinusoid(), solver="ipopt", obstacles=PAPER_FIELD),
                             duration=9.0)),
    "R17": ("ipm, the dynamic plant",
            lambda: simulate(ShapeMPC(Sinusoid()), duration=6.0, plant="dynamic")),
    "R18": ("ipm, head-only weights",
            lambda: simulate(ShapeMPC(Sinusoid(), link_weights="head"), duration=15.0)),
    "R19": ("ipm, interpreted (jit=False)",
            lambda: simulate(ShapeMPC(Sinusoid(), jit=False), duration=6.0)),
}

ARRAYS = ("t", "q", "u", "link_errors", "joint_angles", "estimates", "iterations",
          "measurements", "position_estimates", "true_currents", "covariances", "forces",
          "tracking_errors")
TIMES = ("wall_time", "avg_solve_time", "median_solve_time")


def _record(result) -> tuple[dict, dict]:
    arrays = {k: np.asarray(getattr(result, k)) for k in ARRAYS
              if getattr(result, k, None) is not None}
    meta = {"failures": result.failures,
            "metrics": {k: v for k, v in result.metrics.items() if k not in TIMES}}
    return arrays, meta


def _run(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        result = RUNS[name][1]()
    return result, time.perf_counter() - start


def record(folder: Path, names) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        result, seconds = _run(name)
        arrays, meta = _record(result)
        np.savez(folder / f"{name}.npz", **arrays)
        (folder / f"{name}.json").write_text(json.dumps(meta, default=str, sort_keys=True))
        print(f"{name:<4} {RUNS[name][0]:<55} recorded ({seconds:.1f} s)", flush=True)
    return 0


def compare(folder: Path, names) -> int:
    bad = 0
    for name in names:
        if not (folder / f"{name}.npz").is_file():
            print(f"{name:<4} not recorded in {folder}")
            bad += 1
            continue
        result, seconds = _run(name)
        arrays, meta = _record(result)
        with np.load(folder / f"{name}.npz") as old:
            old_arrays = {k: old[k] for k in old.files}
        old_meta = json.loads((folder / f"{name}.json").read_text())
        meta = json.loads(json.dumps(meta, default=str, sort_keys=True))
        problems = []
        for key in sorted(set(arrays) | set(old_arrays)):
            a, b = arrays.get(key), old_arrays.get(key)
            if a is None or b is None:
                problems.append(f"{key} {'new' if b is None else 'gone'}")
            elif a.shape != b.shape:
                problems.append(f"{key} shape {b.shape} -> {a.shape}")
            elif not np.array_equal(a, b, equal_nan=True):
                diff = np.nanmax(np.abs(a.astype(float) - b.astype(float)))
                problems.append(f"{key} max|d| = {diff:.3g}")
        for key in ("failures", "metrics"):
            if meta[key] != old_meta[key]:
                changed = ([k for k in set(meta[key]) | set(old_meta[key])
                            if meta[key].get(k) != old_meta[key].get(k)]
                           if key == "metrics" else ["the list"])
                problems.append(f"{key} differ: {', '.join(map(str, sorted(changed)))}")
        verdict = "identical" if not problems else "DIFFERENT: " + "; ".join(problems)
        print(f"{name:<4} {RUNS[name][0]:<55} {verdict} ({seconds:.1f} s)", flush=True)
        bad += bool(problems)
    print(f"\n{len(names) - bad} of {len(names)} runs bit-identical")
    return 1 if bad else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("record", "compare"))
    parser.add_argument("folder", type=Path)
    parser.add_argument("--only", help="comma-separated run names, e.g. R1,R15")
    args = parser.parse_args(argv)
    names = list(RUNS) if not args.only else args.only.split(",")
    unknown = [n for n in names if n not in RUNS]
    if unknown:
        parser.error(f"unknown runs {unknown}; there are {', '.join(RUNS)}")
    return (record if args.action == "record" else compare)(args.folder, names)


if __name__ == "__main__":
    sys.exit(main())
