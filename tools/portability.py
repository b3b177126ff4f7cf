"""Run the tests as other machines would: other SIMD paths, other BLAS kernels and threads.

CI may run on any x86-64 processor (AVX2-only or AVX-512) with any number of BLAS threads. A
test that compares, bit for bit, floats computed along two different code paths (a batched
and a single evaluation, numpy against CasADi, a vectorised loop against its scalar tail)
passes on one machine and fails on another. This script reruns the tests with the code paths
of other machines forced on this one, one profile after the other:

    native         this machine as it is
    blas-1-thread  OpenBLAS (numpy's, scipy's) on one thread
    blas-3-threads OpenBLAS on more threads than cores
    sse-only       numpy's AVX, AVX2, FMA3 and AVX-512 loops disabled (only its SSE ones
                   run) and OpenBLAS's Prescott (SSE3) kernels: the oldest x86-64 paths
    sandybridge    numpy without AVX2/FMA3, OpenBLAS's Sandybridge (AVX) kernels

A machine with AVX-512 takes numpy's AVX-512 loops where this one takes AVX2 ones; no switch
turns on what the processor lacks, so a profile cannot imitate it, but a test that survives
every path here has no bit-identity between paths left to break there.

Usage (inside the project's environment; ``python3 tasks.py portability`` sets it up):

    python tools/portability.py [--profile NAME ...] [PYTEST ARGS ...]

The default pytest arguments are the package's tests and doctests without the chapters and
the browser (``tests snaketutor -m "not chapter" --deselect tests/test_browser.py``...): the
chapters take minutes under each profile; name them (``book/model.md``) to include them.
Exits non-zero when any profile fails, after printing a table of the profiles.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_NO_AVX2 = "AVX2 FMA3 AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"
PROFILES = {
    "native": {},
    "blas-1-thread": {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
    "blas-3-threads": {"OPENBLAS_NUM_THREADS": "3", "OMP_NUM_THREADS": "3"},
    "sse-only": {"NPY_DISABLE_CPU_FEATURES": f"AVX F16C {_NO_AVX2}",
                 "OPENBLAS_CORETYPE": "Prescott"},
    "sandybridge": {"NPY_DISABLE_CPU_FEATURES": _NO_AVX2, "OPENBLAS_CORETYPE": "Sandybridge"},
}
"""Each profile's environment variables (numpy's ``NPY_DISABLE_CPU_FEATURES``, OpenBLAS's
``OPENBLAS_CORETYPE`` and ``OPENBLAS_NUM_THREADS``)."""

DEFAULT_ARGS = ["tests", "snaketutor", "-m", "not chapter", "-p", "no:cacheprovider",
                "--ignore=tests/test_browser.py", "--ignore=tests/test_pdf.py",
                "--ignore=tests/test_student_edition.py", "--ignore=tests/test_export.py",
                "--ignore=tests/test_static_explorers.py", "--ignore=tests/test_roundtrip.py",
                "-q", "-n", "2", "--dist", "loadfile"]
"""The tests run by default: every numerical test, without those that build or drive the
book (they compare pages, not floats, and take minutes each)."""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", action="append", choices=sorted(PROFILES),
                        help="a profile to run (repeatable); default: every profile")
    args, pytest_args = parser.parse_known_args(argv)
    profiles = args.profile or list(PROFILES)
    pytest_args = pytest_args or DEFAULT_ARGS
    rows = []
    for name in profiles:
        env = {**os.environ, **PROFILES[name]}
        print(f"\n=== profile {name}: "
              f"{' '.join(f'{k}={v}' for k, v in PROFILES[name].items()) or '(as is)'}",
              flush=True)
        start = time.perf_counter()
        code = subprocess.call([sys.executable, "-m", "pytest", *pytest_args], cwd=ROOT, env=env)
        rows.append((name, code, time.perf_counter() - start))
    print("\nprofile          result   time")
    for name, code, seconds in rows:
        print(f"{name:<16} {'passed' if code == 0 else f'FAILED ({code})':<8} {seconds:6.0f} s")
    return 0 if all(code == 0 for _, code, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
