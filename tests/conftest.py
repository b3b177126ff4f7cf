"""Shared test fixtures (the chapters are collected by the root conftest.py)."""

from __future__ import annotations

import fcntl
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _bench_row(variant, median, p99=None, error=0.065, loop=0.05, speed=None, dompc=None):
    """One row of a solver comparison or of the benchmark's record, with made-up numbers."""
    return {"variant": variant, "jit": False, "cold_ms": 10.0, "median_ms": median,
            "mean_ms": median, "p99_ms": p99 if p99 is not None else 2 * median,
            "max_ms": 3 * median, "iterations": 3.0, "build_s": 0.2, "loop_s": loop,
            "avg_link_error": error, "fallbacks": 0, "failures": 0,
            "speedup_vs_baseline": speed, "speedup_vs_dompc": dompc,
            "error_vs_baseline_pct": 0.0}


@pytest.fixture()
def bench_row():
    """``bench_row(variant, median_ms, ...)``: a row of a comparison, made up for a test."""
    return _bench_row


# --------------------------------------------------------------------------------------------
# the built book, once per test run (tests/test_browser.py, test_pdf.py, test_student_edition.py)
# --------------------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parent.parent
BUILD_TIMEOUT = 2400  # [s] for the full build inside the tests (about 10 min on an idle 2-core
# machine, 15 and more when it is shared: a stuck kernel, not a slow machine, should fail it)


def _tasks_module():
    spec = importlib.util.spec_from_file_location("snaketutor_tasks", ROOT / "tasks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _build_book(out: Path) -> dict:
    """Build the book with the flags of ``tasks.py book`` under ``out``; the outcome."""
    cmd = [str(Path(sys.executable).parent / "jupyter-book"), "build", str(ROOT),
           "--path-output", str(out), *_tasks_module().BOOK_FLAGS]
    start = time.perf_counter()
    try:  # the whole build takes a few minutes; a stuck kernel must fail the tests, not CI's clock
        result = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True,
                                timeout=BUILD_TIMEOUT)
        log, code = result.stdout + result.stderr, result.returncode
    except subprocess.TimeoutExpired as exc:
        log = (exc.stdout or b"").decode(errors="replace") if isinstance(exc.stdout, bytes) \
            else (exc.stdout or "")
        code = f"timeout after {BUILD_TIMEOUT} s (a cell or the kernel is stuck)"
    (out / "build.log").write_text(log)
    return {"cmd": " ".join(cmd), "returncode": code, "log_tail": log[-6000:],
            "seconds": round(time.perf_counter() - start)}


@pytest.fixture(scope="session")
def built_book(tmp_path_factory) -> Path:
    """The book built with the flags of ``tasks.py book``: its html folder (``jupyter_execute``
    beside it).

    ``SNAKETUTOR_BUILT_BOOK=<folder with index.html>`` reuses a finished build. Otherwise the book
    is built once per test run: under pytest-xdist the first worker to ask builds it into the
    run's shared temporary folder while the others wait on a lock, and all use that build.
    """
    reuse = os.environ.get("SNAKETUTOR_BUILT_BOOK")
    if reuse:
        html_dir = Path(reuse)
        assert (html_dir / "index.html").is_file(), (
            f"SNAKETUTOR_BUILT_BOOK={reuse} has no index.html")
        return html_dir
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    out, outcome_file = shared / "book-build", shared / "book-build.json"
    with open(shared / "book-build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not outcome_file.is_file():
            out.mkdir(exist_ok=True)
            outcome_file.write_text(json.dumps(_build_book(out)))
        fcntl.flock(lock, fcntl.LOCK_UN)
    outcome = json.loads(outcome_file.read_text())
    if outcome["returncode"] != 0:
        pytest.fail(f"the book build failed ({outcome['returncode']}, {outcome['seconds']} s): "
                    f"{outcome['cmd']}\n...\n{outcome['log_tail']}", pytrace=False)
    return out / "_build" / "html"


@pytest.fixture(scope="session")
def chromium_executable() -> str:
    """Debian's chromium (with Playwright to drive it), or a skip that says which is missing."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.skip("Playwright is not installed (it is pinned in requirements.txt)")
    executable = shutil.which("chromium")
    if executable is None:
        pytest.skip("Debian's chromium is not installed: `python3 tasks.py test` installs it "
                    "(apt-get install chromium) when run as root with apt-get")
    return executable


@pytest.fixture(scope="session")
def browser(chromium_executable):
    """Headless Debian chromium, driven by Playwright (a fresh temporary profile for the
    session); a browser that does not start is a skip with its reason."""
    from playwright.sync_api import sync_playwright

    if str(ROOT / "tools") not in sys.path:
        sys.path.insert(0, str(ROOT / "tools"))
    from bookpages import CHROMIUM_FLAGS

    manager = sync_playwright().start()
    try:
        # Playwright gives every launch a fresh temporary --user-data-dir and adds --headless.
        chromium = manager.chromium.launch(executable_path=chromium_executable, headless=True,
                                           args=CHROMIUM_FLAGS)
    except Exception as exc:
        manager.stop()
        pytest.skip(f"chromium at {chromium_executable} did not start under Playwright: {exc}")
    yield chromium
    chromium.close()
    manager.stop()
