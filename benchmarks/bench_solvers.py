"""Benchmark the ShapeMPC back-ends side by side, in ONE run, interleaved.

    .venv/bin/python benchmarks/bench_solvers.py [--steps 150] [--repeats 1] [--out FILE.md]

Every back-end runs the same 150-step closed loop at the paper's setting (T = 2 s, delta = 0.1 s,
known current). The closed loops advance in lock-step -- at every sample each back-end solves
once, in turn -- so that a slow period of the (noisy) machine hits all of them alike. Printed:
median, mean and 99th percentile per solve, median iterations, build time, the closed loop's
total solver time, the average link error and the ratio of each median to the baseline's
(``opti-mx``, the paper-faithful formulation). Timings are never asserted in the tests.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from snaketutor.backends import BACKENDS
from snaketutor.kinematics import relative_angles
from snaketutor.model import kinematic_model, rk4_step
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.simulation import PAPER_CURRENT, closed_loop_metrics, paper_initial_state

BASELINE = "opti-mx"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=150, help="closed-loop samples (default 150)")
    ap.add_argument("--out", help="also write the table (Markdown) to this file")
    args = ap.parse_args(argv)

    names = list(BACKENDS)
    path = Sinusoid()
    mpcs, build = {}, {}
    for name in names:
        t0 = time.perf_counter()
        mpcs[name] = ShapeMPC(path, solver=name)
        build[name] = time.perf_counter() - t0
    current = np.array(PAPER_CURRENT)
    q = {name: [paper_initial_state()] for name in names}
    u = {name: [] for name in names}
    times = {name: [] for name in names}
    iters = {name: [] for name in names}
    for _ in range(args.steps):
        for name in names:              # interleaved: one solve of each back-end per sample
            plan = mpcs[name].solve(q[name][-1], current=current)
            times[name].append(plan.solve_time)
            iters[name].append(plan.iterations)
            u[name].append(plan.u[0])
            q[name].append(rk4_step(kinematic_model, q[name][-1], plan.u[0], 0.1, current))

    rows = []
    base = np.median(times[BASELINE])
    for name in names:
        qs = np.array(q[name])
        m = closed_loop_metrics(mpcs[name].link_errors(qs), relative_angles(qs[:, 2:]),
                                np.array(u[name]), np.array(times[name]),
                                joint_limit=mpcs[name].settings.joint_limit,
                                input_limits=mpcs[name].settings.input_limits)
        t = np.array(times[name]) * 1e3
        rows.append((name, np.median(t), t.mean(), np.percentile(t, 99), np.median(iters[name]),
                     build[name], t.sum() / 1e3, m["avg_link_error"], base * 1e3 / np.median(t)))
    head = ("| back-end | median [ms] | mean [ms] | p99 [ms] | iters | build [s] | loop [s] "
            "| avg link error | speed-up vs opti-mx |\n|---|---|---|---|---|---|---|---|---|")
    lines = [head] + [
        f"| {r[0]} | {r[1]:.2f} | {r[2]:.2f} | {r[3]:.2f} | {r[4]:.0f} | {r[5]:.2f} | {r[6]:.2f} "
        f"| {r[7]:.6f} | {r[8]:.1f}x |" for r in rows]
    machine = (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
               f"{platform.system()} {platform.release()}")
    text = f"Machine: {machine}; {args.steps} closed-loop samples, T = 2 s, delta = 0.1 s.\n\n" + \
        "\n".join(lines)
    print(text)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()
