"""The JIT cache cannot be poisoned, cannot break a read-only install, and repairs itself.

A cached object is code that gets loaded into the process: it is used only when its record
matches (the key and the SHA-256 of its bytes), only from a folder that nobody else may
write, and a damaged one is compiled again and replaced. Each test builds its own cache folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import warnings

import numpy as np
import pytest

import snaketutor._jit as jit_mod
from snaketutor import _jitcc
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Circle, Sinusoid
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state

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
