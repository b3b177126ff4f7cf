"""Benchmark the ShapeMPC back-ends and do-mpc side by side, in ONE run, interleaved.

    python3 tasks.py bench [--steps 150] [--cold-cache] [--only ipm,ipopt] [--out FILE.md]

(``tasks.py bench`` installs the benchmark's requirements, do-mpc, once and runs this file.)

Every variant runs its own 150-step closed loop at the paper's setting (T = 2 s, delta = 0.1 s,
known current, 15 s). The loops advance in lock-step -- at every sample each variant solves
once, in turn -- so that a slow period of the (noisy) machine hits all of them alike.

Printed per variant: the median, mean and 99th percentile of the solve time over the warm
solves (samples 2..150; the first, cold, solve is reported on its own), the median number of
iterations, the build time (with ``--cold-cache`` the JIT cache starts empty, so it includes
the compilation), the wall time of the whole closed loop (every ``solve`` call with its Python
overhead, and the plant's simulation), the closed-loop average link error and its deviation
from the baseline's, solves handed to the fallback, and the speed-ups of the median against the
paper-faithful baseline (``opti-mx``) and against do-mpc. Timings are never asserted in the
tests; the tests assert the optimum and the closed-loop errors.

The rows are written as JSON (``--json FILE``; by default the package's record,
``snaketutor/book/records/solvers.json``, which the appendix "the solver benchmark",
book/benchmark.md, and the chapter on real time read; ``--no-json`` writes none), in the schema
of :mod:`snaketutor.book.records`, checked before it is written.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
import time

import numpy as np

from snaketutor.book.records import RECORDS_DIR, ROW_KEYS, benchmark_results, check_targets

HERE = os.path.dirname(os.path.abspath(__file__))

#: (label, solver, jit) of every ShapeMPC variant, the default first.
VARIANTS = [
    ("ipm", "ipm", True),
    ("ipm, no JIT", "ipm", False),
    ("rti", "rti", True),
    ("rti-hpipm", "rti-hpipm", False),
    ("fatrop", "fatrop", False),
    ("fatrop, JIT", "fatrop", True),
    ("ipopt", "ipopt", False),
    ("ipopt, JIT", "ipopt", True),
    ("sqp", "sqp", False),
    ("opti", "opti", False),
    ("opti-mx", "opti-mx", False),
]
BASELINE = "opti-mx"
DOMPC = "do-mpc"
#: The ratios this script adds to the rows of snaketutor.studies.realtime.compare_controllers.
RATIOS = ("speedup_vs_baseline", "speedup_vs_dompc", "error_vs_baseline_pct")


class _DoMPCController:
    """do-mpc (benchmarks/dompc_shape.py) as a controller of snaketutor's closed loop
    (snaketutor.loop.Controller): ``solve`` returns a plan (snaketutor.loop.Plan: the first
    input, held) or raises MPCSolveError."""

    fallbacks = 0
    solver_name = DOMPC

    def __init__(self, dompc, reference):
        self._dompc, self._reference = dompc, reference
        self.settings, self.n_links = reference.settings, reference.n_links

    def reset(self):
        """do-mpc keeps its own previous solution as its warm start; nothing to forget here."""

    def link_errors(self, q):
        return self._reference.link_errors(q)

    def solve(self, q, current):
        from dompc_shape import DoMPCPlan

        from snaketutor.mpc import MPCSolveError

        u0, solve_time, iterations, ok = self._dompc.solve(q, current)
        if not ok:
            raise MPCSolveError(f"do-mpc: ipopt stopped with {self._dompc.last_status}")
        return DoMPCPlan(np.asarray(u0, dtype=float), solve_time, iterations, ok)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=150, help="closed-loop samples (default 150)")
    ap.add_argument("--cold-cache", action="store_true",
                    help="start with an empty JIT cache (build times include compiling)")
    ap.add_argument("--only", default="", help="comma-separated labels to run (default: all)")
    ap.add_argument("--out", help="also write the table (Markdown) to this file")
    ap.add_argument("--json", default=str(RECORDS_DIR / "solvers.json"),
                    help="write the rows (JSON) to this file (default: the package's record, "
                         "%(default)s)")
    ap.add_argument("--no-json", action="store_true", help="write no JSON record")
    args = ap.parse_args(argv)
    if args.steps < 2:
        ap.error("--steps must be at least 2")
    if args.cold_cache:
        os.environ["SNAKETUTOR_JIT_CACHE"] = tempfile.mkdtemp(prefix="snaketutor_bench_jit_")

    from snaketutor.mpc import ShapeMPC
    from snaketutor.scenario import PAPER_CURRENT, paper_initial_state, paper_path
    from snaketutor.studies.realtime import compare_controllers

    only = [s.strip() for s in args.only.split(",") if s.strip()]
    path = paper_path()
    controllers = []
    for label, solver, jit in VARIANTS:
        if only and label not in only:
            continue
        t0 = time.perf_counter()
        mpc = ShapeMPC(path, solver=solver, jit=jit)
        controllers.append((label, mpc, time.perf_counter() - t0))
    if not only or DOMPC in only:
        try:
            from dompc_shape import DoMPCShape
        except ImportError as err:
            print(f"do-mpc not installed ({err}); run `python3 tasks.py bench` to install it",
                  file=sys.stderr)
        else:
            reference = ShapeMPC(path, solver="ipopt")
            dompc = DoMPCShape(path, reference.settings)
            controllers.append((DOMPC, _DoMPCController(dompc, reference), dompc.build_time))
    if not controllers:
        ap.error(f"--only names no variant of {[v[0] for v in VARIANTS] + [DOMPC]}")
    keys = [k for k in ROW_KEYS if k not in RATIOS]
    rows = [{key: r[key] for key in keys}
            for r in compare_controllers(controllers, steps=args.steps, current=PAPER_CURRENT,
                                         q0=paper_initial_state())]
    by = {r["variant"]: r for r in rows}
    base_err = by[BASELINE]["avg_link_error"] if BASELINE in by else None
    for r in rows:
        r["speedup_vs_baseline"] = (by[BASELINE]["median_ms"] / r["median_ms"]
                                    if BASELINE in by else None)
        r["speedup_vs_dompc"] = by[DOMPC]["median_ms"] / r["median_ms"] if DOMPC in by else None
        r["error_vs_baseline_pct"] = (100 * (r["avg_link_error"] / base_err - 1)
                                      if base_err else None)

    def fmt(v, spec):
        return "-" if v is None else format(v, spec)

    head = ("| variant | median [ms] | mean [ms] | p99 [ms] | max [ms] | cold [ms] | iters "
            "| build [s] | loop [s] | avg link error | vs baseline | fallbacks "
            "| x opti-mx | x do-mpc |\n" + "|---" * 14 + "|")
    lines = [head] + [
        f"| {r['variant']} | {r['median_ms']:.2f} | {r['mean_ms']:.2f} | {r['p99_ms']:.2f} "
        f"| {r['max_ms']:.2f} | {r['cold_ms']:.1f} | {r['iterations']:.0f} | {r['build_s']:.2f} "
        f"| {r['loop_s']:.2f} | {r['avg_link_error']:.6f} "
        f"| {fmt(r['error_vs_baseline_pct'], '+.3f')} % | {r['fallbacks']} "
        f"| {fmt(r['speedup_vs_baseline'], '.1f')}x | {fmt(r['speedup_vs_dompc'], '.1f')}x |"
        for r in rows]
    machine = (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
               f"{platform.system()} {platform.release()}")
    when = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    cache = "empty JIT cache (build includes compiling)" if args.cold_cache else \
        "JIT cache as found (build excludes compiling when cached)"
    text = (f"Machine: {machine}; {when}; {args.steps} closed-loop samples, T = 2 s, "
            f"delta = 0.1 s, known current; {cache}.\n"
            "Times per solve over the warm solves (samples 2..N); cold = the first solve; "
            "loop = wall time of the whole closed loop.\n\n" + "\n".join(lines))
    record = {"machine": machine, "date": when, "steps": args.steps,
              "cold_cache": args.cold_cache, "rows": rows}
    text += "\n\n" + targets_table(record)
    print(text)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text + "\n")
    if args.json and not args.no_json:
        benchmark_results(record, args.json)            # the schema the book reads
        with open(args.json, "w") as fh:
            json.dump(record, fh, indent=1)
            fh.write("\n")


def targets_table(record: dict) -> str:
    """The targets beside this run's values (snaketutor.book.records.check_targets)."""
    checked = check_targets(benchmark_results(record, "this run"))
    words = {True: "yes", False: "NO", None: "not measured"}
    lines = ["Targets (never asserted in the tests; machines are noisy):", "",
             "| target | threshold | measured | met |", "|---|---|---|---|"]
    for t in checked:
        value = "-" if t["measured"] is None else f"{t['measured']:.3g} {t['unit']}"
        note = f" ({t['note']})" if t.get("note") else ""
        lines.append(f"| {t['target']} | {t['threshold']} | {value}{note} | {words[t['met']]} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
