"""Benchmark the closed loop's plants: the kinematic model (3) and the dynamic robot.

    .venv/bin/python benchmarks/bench_plants.py [--duration 15] [--repeats 3] [--out FILE.md]

Each plant runs the paper's closed loop (T = 2 s, delta = 0.1 s, known current) for
``--duration`` seconds, ``--repeats`` times; printed are the best and the median wall time of
the whole loop, the part of it spent in the plant (the loop's wall time less the MPC's
``solve`` calls) and the closed-loop average link error. The dynamic plant
(:class:`snaketutor.plants.DynamicPlant`) runs its computed-torque controller at 100 Hz and
two RK4 steps per tick: 3000 steps of the dynamics per 15 s. Timings are never asserted in the
tests.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys

from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.simulation import simulate


def run(plant: str, duration: float, repeats: int) -> dict:
    mpc = ShapeMPC(Sinusoid())
    simulate(mpc, duration=0.2, plant=plant)          # build and warm up once
    walls, plants, error = [], [], None
    for _ in range(repeats):
        r = simulate(mpc, duration=duration, plant=plant)
        wall = r.metrics["wall_time"]
        walls.append(wall)
        # the wall time spent outside the solver's own time: plant, estimator, overhead
        plants.append(wall - float(sum(t for t in r.solve_times if t == t)))
        error = r.metrics["avg_link_error"]
    return {"plant": plant, "best_s": min(walls), "median_s": statistics.median(walls),
            "outside_solver_s": min(plants), "avg_link_error": error}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=15.0, help="[s] of closed loop (15)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per plant (3)")
    ap.add_argument("--out", help="also write the table (Markdown) to this file")
    args = ap.parse_args(argv)
    rows = [run(p, args.duration, args.repeats) for p in ("kinematic", "dynamic")]
    lines = [f"Machine: {platform.machine()}, Python {platform.python_version()}; "
             f"{args.duration:g} s closed loop, {args.repeats} runs per plant.", "",
             "| plant | best [s] | median [s] | outside the solver [s] | avg link error |",
             "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['plant']} | {r['best_s']:.2f} | {r['median_s']:.2f} | "
                     f"{r['outside_solver_s']:.2f} | {r['avg_link_error']:.6f} |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
