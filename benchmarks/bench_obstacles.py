"""The obstacle problem (book chapter *Threading a cluttered corridor*): the default back-end
against ipopt on the SAME states, in one run.

    .venv/bin/python benchmarks/bench_obstacles.py [--steps 150] [--json FILE | --no-json]

One closed loop at the paper's setting (sinusoid, T = 2 s, delta = 0.1 s, known current
(-0.2, 0.1) m/s, 15 s) through the chapter's obstacle field
(:data:`snaketutor.studies.obstacles.PAPER_FIELD`), driven by the default back-end ``ipm``. At
every sample ipopt (warm-started from its own previous plan) solves the OCP from the same
measured state, so both solve exactly the same problems. Printed: the median and 90th
percentile of the warm solve times, their ratio, the largest difference between the two plans
(configurations) and of the costs, the fallbacks to ipopt, and the run's clearance. Timings are
never asserted in the tests (``tests/test_obstacle_mpc.py`` asserts the agreement). The numbers
are written as JSON, by default into the package's record
``snaketutor/book/records/obstacles.json`` that the chapter reads, checked against its schema
(:mod:`snaketutor.book.records`) first.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys

from snaketutor.book.records import RECORDS_DIR, obstacle_record
from snaketutor.studies.obstacles import compare_backends


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--json", default=str(RECORDS_DIR / "obstacles.json"),
                        help="write the numbers as JSON here (default: the package's record, "
                             "%(default)s)")
    parser.add_argument("--no-json", action="store_true", help="write no JSON record")
    args = parser.parse_args(argv)
    out = compare_backends(steps=args.steps)
    out["machine"] = f"{platform.machine()}, {platform.python_implementation()} " \
                     f"{platform.python_version()}"
    for key, value in out.items():
        print(f"{key:>28}: {value}")
    if args.json and not args.no_json:
        obstacle_record(out, args.json)                 # the schema the chapter reads
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
