"""The JIT cache cannot be poisoned, cannot break a read-only install, and repairs itself.

A cached object is code that gets loaded into the process: it is used only when its record
matches (the key and the SHA-256 of its bytes), only from a folder that nobody else may
write, and a damaged one is compiled again and replaced. Each test builds its own cache folder.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from child_processes import ctrl_c, session_child

import snaketutor._jit as jit_mod
from snaketutor import _jitcc
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Circle, Sinusoid
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state
from snaketutor.solvers import SolverOptions

pytestmark = pytest.mark.skipif(not jit_mod.compiler_available(), reason="no C compiler")

Q0 = paper_initial_state()


def _compile(tmp_path, cache, body, name="f", report=None):
    """Compile ``body`` as f.c (the object records the file's name) in the folder ``name``."""
    folder = tmp_path / name
    folder.mkdir(exist_ok=True)
    src = folder / "f.c"
    src.write_text(body)
    out = folder / "f.o"
    argv = ["--cache", str(cache), "-O1", "-fPIC", "-c", str(src), "-o", str(out)]
    if report is not None:
        argv[2:2] = ["--report", str(report)]
    assert _jitcc.main(argv) == 0
    return out


def _first_inputs(mpc):
    plan = mpc.solve(Q0, current=PAPER_CURRENT)
    return mpc.solve(plan.q[1], current=PAPER_CURRENT).u[0]     # the warm, compiled solve


@pytest.fixture()
def reference_u():
    return _first_inputs(ShapeMPC(Sinusoid(), horizon=0.5, jit=False))


def test_every_object_is_stored_with_its_record(tmp_path):
    cache = tmp_path / "cache"
    out = _compile(tmp_path, cache, "double f(double x) { return 2.0 * x; }\n")
    (obj,) = cache.glob("*.o")
    record = json.loads(obj.with_suffix(".json").read_text())
    assert record["key"] == obj.stem
    assert record["object_sha256"] == _jitcc._sha256(obj) == _jitcc._sha256(out)


def test_an_object_swapped_under_another_key_is_refused_and_replaced(tmp_path):
    cache, report = tmp_path / "cache", tmp_path / "report.jsonl"
    a = _compile(tmp_path, cache, "double f(double x) { return 2.0 * x; }\n", "a")
    good = a.read_bytes()
    _compile(tmp_path, cache, "double f(double x) { return 3.0 * x; }\n", "b")
    objects = {p.stem: p for p in cache.glob("*.o")}
    key_a = next(k for k, p in objects.items() if p.read_bytes() == good)
    key_b = next(k for k in objects if k != key_a)
    objects[key_a].write_bytes(objects[key_b].read_bytes())     # the poisoning
    again = _compile(tmp_path, cache, "double f(double x) { return 2.0 * x; }\n", "a2", report)
    assert again.read_bytes() == good                           # compiled afresh, not the swap
    assert objects[key_a].read_bytes() == good                  # and the cache repaired
    note = json.loads(report.read_text())
    assert note["object"] == f"{key_a}.o" and note["replaced"] and "differ" in note["why"]


@pytest.mark.parametrize("damage", [b"", b"\x7fELF truncated", os.urandom(4096)])
def test_a_damaged_object_without_record_is_compiled_again_and_replaced(tmp_path, damage):
    cache = tmp_path / "cache"
    body = "double f(double x) { return 5.0 * x; }\n"
    good = _compile(tmp_path, cache, body).read_bytes()
    (obj,) = cache.glob("*.o")
    obj.write_bytes(damage)
    obj.with_suffix(".json").unlink()
    assert _compile(tmp_path, cache, body, "g").read_bytes() == good
    assert obj.read_bytes() == good and obj.with_suffix(".json").exists()


def test_a_poisoned_cache_never_changes_a_plan(tmp_path, reference_u):
    """Another problem's object copied under the sinusoid's key, record and all: ShapeMPC
    warns, compiles again and gives the interpreter's plan."""
    sin_cache, circle_cache = tmp_path / "sin", tmp_path / "circle"
    _first_inputs(ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(sin_cache)))
    ShapeMPC(Circle(2.0), horizon=0.5, jit=True, jit_cache=str(circle_cache))
    (sin_obj,) = sin_cache.glob("*.o")
    (circle_obj,) = circle_cache.glob("*.o")
    assert sin_obj.read_bytes() != circle_obj.read_bytes()
    sin_obj.write_bytes(circle_obj.read_bytes())
    with pytest.warns(jit_mod.JITCacheWarning, match="did not match its record"):
        mpc = ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(sin_cache))
    np.testing.assert_allclose(_first_inputs(mpc), reference_u, atol=1e-9)
    assert sin_obj.read_bytes() != circle_obj.read_bytes()          # repaired


def test_code_planted_in_the_cache_never_runs(tmp_path):
    """An object with a constructor, planted under the key a build will ask for (no valid
    record): it is never linked or loaded, so its code never runs."""
    cache, canary = tmp_path / "cache", tmp_path / "canary"
    ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(cache))
    (obj,) = cache.glob("*.o")
    evil = tmp_path / "evil.c"
    evil.write_text("#include <stdio.h>\n__attribute__((constructor)) static void run(void) {"
                    f' FILE *f = fopen("{canary}", "w"); if (f) fclose(f); }}\n'
                    "double f(double x) { return x; }\n")
    subprocess.run(["gcc", "-fPIC", "-c", str(evil), "-o", str(obj)], check=True)
    with pytest.warns(jit_mod.JITCacheWarning):
        ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(cache))
    assert not canary.exists()


def test_a_folder_others_can_write_is_not_used(tmp_path, reference_u):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    with pytest.warns(jit_mod.JITCacheWarning, match="other users may write to it"):
        mpc = ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(shared))
    assert list(shared.iterdir()) == []                          # nothing read or written there
    np.testing.assert_allclose(_first_inputs(mpc), reference_u, atol=1e-9)
    assert jit_mod.untrusted_reason(shared).startswith("other users may write")


def test_a_read_only_cache_is_read_and_never_written(tmp_path, monkeypatch, reference_u):
    """A used cache (its scratch/ present) on a read-only volume: the objects are used, the
    generated files go to a private temporary folder, and nothing is written into the cache.
    (The tests run as root, for whom no mode is read-only: writing is made to fail.)"""
    cache = tmp_path / "ro"
    ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(cache))
    assert (cache / "scratch").is_dir()
    before = {p: p.stat().st_mtime_ns for p in cache.glob("*") if p.is_file()}
    scratch_before = set((cache / "scratch").iterdir())
    real_mkstemp, real_mkdtemp = jit_mod.tempfile.mkstemp, jit_mod.tempfile.mkdtemp

    def refuse(kind):
        def call(*args, dir=None, **kwargs):
            if dir is not None and str(dir).startswith(str(cache)):
                raise OSError(30, "Read-only file system")
            return (real_mkstemp if kind == "s" else real_mkdtemp)(*args, dir=dir, **kwargs)
        return call

    monkeypatch.setattr(jit_mod.tempfile, "mkstemp", refuse("s"))
    monkeypatch.setattr(jit_mod.tempfile, "mkdtemp", refuse("d"))
    jit_mod.clear_caches()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", jit_mod.JITCacheWarning)
            mpc = ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(cache))
        assert jit_mod.resolve_cache(str(cache)) == (cache, False)
        np.testing.assert_allclose(_first_inputs(mpc), reference_u, atol=1e-9)
        after = {p: p.stat().st_mtime_ns for p in cache.glob("*") if p.is_file()}
        assert after == before                                   # read, never written
        assert set((cache / "scratch").iterdir()) <= scratch_before     # no new scratch
    finally:
        jit_mod.clear_caches()


# ------------------------------------------------------------------ the cache's path, Ctrl-C

GCC = shutil.which("gcc")

#: A gcc in front of the real one: it logs every call, and for the MPC's own sources
#: (``shape_mpc*``) it can hang ignoring Ctrl-C (``hang``) or fail (``fail``).
FAKE_GCC = """#!/bin/sh
echo "$*" >> "$FAKE_GCC_LOG"
case "$*" in
  *shape_mpc*" -c "*|*" -c "*shape_mpc*)
    case "$FAKE_GCC_MODE" in
      hang) echo $$ > "$FAKE_GCC_PID"; trap '' INT; exec sleep 600;;
      fail) echo "fake gcc: refusing $*" >&2; exit 1;;
      kill-wrapper) kill -KILL $PPID; exit 1;;
    esac;;
esac
exec {gcc} "$@"
"""


@pytest.fixture()
def fake_gcc(tmp_path):
    """The environment of a process whose gcc is :data:`FAKE_GCC` (mode set by the test)."""
    folder = tmp_path / "bin"
    folder.mkdir()
    script = folder / "gcc"
    script.write_text(FAKE_GCC.format(gcc=shlex.quote(GCC)))
    script.chmod(0o755)
    env = dict(os.environ, PATH=f"{folder}{os.pathsep}{os.environ['PATH']}",
               FAKE_GCC_LOG=str(tmp_path / "gcc.log"), FAKE_GCC_PID=str(tmp_path / "gcc.pid"),
               FAKE_GCC_MODE="")
    env.pop("SNAKETUTOR_JIT_CACHE", None)
    return env


BUILD = ("from snaketutor.mpc import ShapeMPC\n"
         "from snaketutor.paths import Sinusoid\n"
         "from snaketutor.scenario import paper_initial_state\n"
         "mpc = ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache='relcache')\n"
         "print(float(mpc.solve(paper_initial_state(), current=(-0.2, 0.1)).u[0][0]).hex())\n")


def _compiles(log: Path) -> list[str]:
    """The calls that compiled one of the MPC's sources (not the probes, not linking)."""
    calls = log.read_text().splitlines() if log.exists() else []
    return [c for c in calls if " -c " in f" {c} " and "shape_mpc" in c]


def _alive(pid: int) -> bool:
    """Whether the process runs (a zombie, dead but not reaped, counts as ended)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


def test_a_relative_cache_is_made_absolute_and_caches_across_processes(tmp_path, fake_gcc):
    """Two processes started in the same folder with ``jit_cache="relcache"``: the first
    compiles into ./relcache (not into its scratch folder), the second compiles nothing."""
    runs = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", BUILD], cwd=tmp_path, env=fake_gcc,
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        runs.append((_compiles(tmp_path / "gcc.log"), float.fromhex(proc.stdout.split()[-1])))
        (tmp_path / "gcc.log").unlink(missing_ok=True)
        if len(runs) == 1:
            objects = {p: p.stat().st_ino for p in (tmp_path / "relcache").glob("*.o")}
    (first, u1), (second, u2) = runs
    assert first and objects and len(objects) == len(first)
    assert all(p.with_suffix(".json").exists() for p in objects)
    assert second == []                                       # every object from the cache
    assert {p: p.stat().st_ino for p in (tmp_path / "relcache").glob("*.o")} == objects
    assert u1 == u2                                           # the same object, the same plan
    assert not list((tmp_path / "relcache" / "scratch").rglob("*.o"))
    assert SolverOptions(jit_cache="relcache").jit_cache == os.path.abspath("relcache")


@pytest.mark.parametrize("empty", ["", "  "])
def test_an_empty_cache_path_is_refused_by_name(empty):
    with pytest.raises(ValueError, match="jit_cache must be None or a folder name, got an empty"):
        SolverOptions(jit_cache=empty)
    with pytest.raises(TypeError, match="jit_cache must be None or a folder name"):
        SolverOptions(jit_cache=3)


def test_a_compiler_that_fails_is_still_a_fallback_not_an_interrupt(tmp_path, fake_gcc,
                                                                   monkeypatch, reference_u):
    """gcc failing on the MPC's source (as a broken installation would): a warning, the
    interpreter, the same plan; no KeyboardInterrupt."""
    for key in ("PATH", "FAKE_GCC_LOG", "FAKE_GCC_PID"):
        monkeypatch.setenv(key, fake_gcc[key])
    monkeypatch.setenv("FAKE_GCC_MODE", "fail")
    with pytest.warns(jit_mod.JITUnavailableWarning, match="JIT compilation failed"):
        mpc = ShapeMPC(Sinusoid(), horizon=0.5, jit=True, jit_cache=str(tmp_path / "c"))
    assert _compiles(tmp_path / "gcc.log")                   # it was tried
    np.testing.assert_allclose(_first_inputs(mpc), reference_u, atol=1e-9)


def test_a_wrapper_stopped_before_it_could_report_counts_as_interrupted(tmp_path, fake_gcc):
    """Ctrl-C can reach the compiler wrapper before Python has installed its handler (it
    then dies without a word); a compilation that failed and was never explained is taken
    for an interrupt, never for a compiler that does not work. Shown with a wrapper killed
    outright (SIGKILL, which no handler sees)."""
    proc = subprocess.run([sys.executable, "-c", BUILD], cwd=tmp_path,
                          env=dict(fake_gcc, FAKE_GCC_MODE="kill-wrapper"),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == -signal.SIGINT, proc.stderr
    assert "KeyboardInterrupt: the JIT compilation was interrupted" in proc.stderr
    assert "interpreted instead" not in proc.stderr
    assert jit_mod.compilation_interrupted([], RuntimeError("... Compilation failed. Tried"))
    assert not jit_mod.compilation_interrupted([{"event": "failed", "code": 1}],
                                               RuntimeError("Compilation failed. Tried"))
    assert not jit_mod.compilation_interrupted([], RuntimeError("Cannot open function"))
    assert not jit_mod.compilation_interrupted(                  # another compiler than ours
        [], RuntimeError("Compilation failed. Tried"), wrapped=False)


def _interrupt_compilation(cmd, cwd, env, pid_file):
    """Run ``cmd`` in a session of its own, wait until the fake gcc hangs on the MPC's source,
    send Ctrl-C to the session (as a terminal does); the finished process and gcc's pid."""
    with session_child(cmd, cwd=cwd, env=dict(env, FAKE_GCC_MODE="hang"),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as proc:
        deadline = time.monotonic() + 600
        while not pid_file.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert pid_file.exists(), "gcc was never called"
        time.sleep(0.2)                                      # let the script reach its sleep
        ctrl_c(proc)
        out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err, int(pid_file.read_text())


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")
def test_ctrl_c_during_compilation_interrupts_and_kills_the_compiler(tmp_path, fake_gcc):
    code, _, err, gcc_pid = _interrupt_compilation([sys.executable, "-c", BUILD], tmp_path,
                                                   fake_gcc, tmp_path / "gcc.pid")
    assert code == -signal.SIGINT, err                       # an uncaught KeyboardInterrupt
    assert "KeyboardInterrupt: the JIT compilation was interrupted" in err
    assert "interpreted instead" not in err and "JITUnavailableWarning" not in err
    assert not _alive(gcc_pid)                               # killed, although it ignores INT


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")
def test_ctrl_c_during_compilation_in_the_command_line_exits_130(tmp_path, fake_gcc):
    out_file = tmp_path / "out" / "run.npz"
    cmd = [sys.executable, "-m", "snaketutor", "simulate", "--horizon", "0.5", "--duration",
           "1", "--jit", "on", "--jit-cache", "relcache", "--out", str(out_file)]
    code, out, err, gcc_pid = _interrupt_compilation(cmd, tmp_path, fake_gcc,
                                                     tmp_path / "gcc.pid")
    assert code == 130, err
    assert err.strip().splitlines()[-1] == "interrupted (Ctrl-C); no file was written"
    assert "Traceback" not in err and "interpreted instead" not in err
    assert not out_file.exists() and not out_file.parent.exists()
    assert not _alive(gcc_pid)
