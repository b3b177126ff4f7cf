"""Ctrl-C and a full disk leave complete outputs or none.

Each test runs the work in a child process and interrupts it (SIGINT to its process group,
as a terminal sends it) at several points chosen without timing assumptions: whenever the
signal lands, the outputs must be either absent (or the previous version) or complete and
loadable, and no temporary file may be left behind. (Ctrl-C during JIT compilation is in
tests/test_jit_cache.py.)
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from child_processes import ctrl_c, session_child

from snaketutor.cli import FIGURE_FILES
from snaketutor.results import SimulationResult

pytestmark = pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX signals")

#: A child that saves ever newer versions of a large result (some 40 MB) to run.npz,
#: announcing each ("saving k", "saved k"); with an argument, it first limits the size of
#: any file it writes (RLIMIT_FSIZE) to that many bytes: a disk that is full.
SAVER = """
import resource, sys
import numpy as np
from snaketutor.results import SimulationResult

def result(k, n):
    rng = np.random.default_rng(k)
    q = rng.standard_normal((n + 1, 8))
    return SimulationResult(
        t=0.1 * np.arange(n + 1), q=q, u=rng.standard_normal((n, 8)),
        link_errors=rng.standard_normal((n + 1, 6)), joint_angles=rng.standard_normal((n + 1, 5)),
        estimates=rng.standard_normal((n, 2)), solve_times=rng.random(n),
        iterations=rng.integers(0, 20, n), metrics={"avg_link_error": 0.1},
        info={"version": k, "current": [0.1, 0.0]})

result(1, 1000).save("run.npz")
print("saved 1", flush=True)
if len(sys.argv) > 1:
    limit = int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
for k in range(2, 12):
    big = result(k, 100_000)
    print(f"saving {k}", flush=True)
    try:
        big.save("run.npz")
    except OSError as exc:
        print(f"refused {exc.errno}", flush=True)
        break
    print(f"saved {k}", flush=True)
"""


def _leftovers(folder: Path) -> list[str]:
    """Temporary files (hidden names) anywhere below ``folder``."""
    return [str(p) for p in folder.rglob(".*")]


def _lines_until(proc, text: str, timeout: float = 300) -> list[str]:
    """Read the child's stdout lines until one equals ``text``."""
    seen = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        seen.append(line.strip())
        if seen[-1] == text:
            return seen
    raise AssertionError(f"the child never said {text!r}: {seen}")


@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.6, 0.9])
def test_ctrl_c_during_a_save_leaves_the_old_file_or_the_new(tmp_path, fraction):
    """The first big save is timed; a second child is interrupted that fraction of the way
    into its first big save (wherever it lands: in the compression, the fsync, the rename)."""
    with session_child([sys.executable, "-c", SAVER], cwd=tmp_path, text=True,
                       stdout=subprocess.PIPE) as timing:
        _lines_until(timing, "saving 2")
        start = time.monotonic()
        _lines_until(timing, "saved 2")
        duration = time.monotonic() - start
    (tmp_path / "run.npz").unlink()
    with session_child([sys.executable, "-c", SAVER], cwd=tmp_path, text=True,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE) as child:
        _lines_until(child, "saving 2")
        time.sleep(fraction * duration)
        ctrl_c(child)
        _, err = child.communicate(timeout=120)
    assert child.returncode == -signal.SIGINT and "KeyboardInterrupt" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"], _leftovers(tmp_path)
    back = SimulationResult.load(tmp_path / "run.npz")      # complete: version 1, 2 or 3
    assert back.info["version"] in (1, 2, 3)
    assert back.t.size == (1001 if back.info["version"] == 1 else 100_001)


def test_a_full_disk_leaves_the_old_file(tmp_path):
    proc = subprocess.run([sys.executable, "-c", SAVER, str(1 << 20)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[-2:] == ["refused", str(27)]   # EFBIG: file too large
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]
    assert SimulationResult.load(tmp_path / "run.npz").info["version"] == 1


# ------------------------------------------------------------------ the command line

@contextlib.contextmanager
def _cli(tmp_path, *extra):
    """The command line's simulate in a session of its own: the process, the output folder,
    its stderr as it grows and the thread that reads it."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "snaketutor", "simulate", "--horizon", "0.5",
           "--duration", "3", "--out", str(out / "run.npz"), "--plot", str(out / "figs"),
           *extra]
    with session_child(cmd, cwd=tmp_path, stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE) as proc:
        err = bytearray()

        def read():
            for chunk in iter(lambda: proc.stderr.read1(4096), b""):
                err.extend(chunk)

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        yield proc, out, err, reader


def _wait_for(err: bytearray, text: bytes, proc, timeout: float = 300) -> None:
    deadline = time.monotonic() + timeout
    while text not in err and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert text in err, bytes(err).decode(errors="replace")


def _complete_png(path: Path) -> bool:
    data = path.read_bytes()
    return data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")


@pytest.mark.parametrize("when", ["first sample", "end of run +0.0 s", "end of run +0.5 s",
                                  "end of run +2.0 s", "end of run +4.0 s"])
def test_ctrl_c_in_the_command_line_leaves_all_outputs_or_none(tmp_path, when):
    """Interrupted during the run, or at several moments while the result is saved and the
    three figures are drawn: exit 130 and one line saying what was written (or 0 if the work
    was done first), and either no output at all or every one of them complete."""
    with _cli(tmp_path) as (proc, out, err, reader):
        if when == "first sample":
            _wait_for(err, b"(1/30)", proc)
        else:
            _wait_for(err, b"100% (30/30)", proc)
            time.sleep(float(when.split("+")[1].split()[0]))
        ctrl_c(proc)                                          # it may have ended by now
        proc.wait(timeout=120)
        reader.join(timeout=30)
    stdout = proc.stdout.read().decode()
    last = bytes(err).decode().strip().splitlines()[-1]
    assert proc.returncode in (0, 130), bytes(err).decode()
    # no KeyboardInterrupt escaped as a traceback (a library's destructor may still complain
    # about an object that an interrupted import left half made: "Exception ignored in";
    # CasADi's ipopt, stopped by the interrupt, warns WARNING("KeyboardInterruptException"))
    assert "KeyboardInterrupt" not in "\n".join(
        line for line in bytes(err).decode().splitlines()
        if 'WARNING("KeyboardInterruptException")' not in line)
    assert not _leftovers(tmp_path)
    outputs = [out / "run.npz", *(out / "figs" / name for name in FIGURE_FILES)]
    if not (out / "run.npz").exists():
        assert not out.exists() or not any(out.rglob("*")), list(out.rglob("*"))
        assert proc.returncode == 130 and last == "interrupted (Ctrl-C); no file was written"
        assert "wrote" not in stdout
    else:
        assert all(p.exists() for p in outputs)
        assert SimulationResult.load(out / "run.npz").t.size == 31
        assert all(_complete_png(p) for p in outputs[1:])
        if proc.returncode == 130:
            assert last.startswith("interrupted (Ctrl-C); the files written are complete: ")
            assert all(str(p) in last for p in outputs)
    if when == "first sample":
        assert proc.returncode == 130 and not out.exists()


# ------------------------------------------------------------------ inside a solver

#: A child that checks Ctrl-C inside a solve. First the guard alone: a block that catches
#: the KeyboardInterrupt (as CasADi's solvers do) still raises one on its way out. Then a
#: ShapeMPC: one cold ipopt solve is timed ("solving <seconds>"), the MPC is reset and the
#: parent interrupts the same solve a third of the way in. The sleep after the solve catches
#: a signal that came late (the solve ended first), so the child always says one word.
SOLVER_CHILD = """
import os, signal, sys, time
from snaketutor._files import interrupts_reraised
from snaketutor.mpc import MPCSolveError, ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.scenario import paper_initial_state

try:
    with interrupts_reraised():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        except KeyboardInterrupt:
            print("caught inside", flush=True)
    print("guard: swallowed", flush=True)
except KeyboardInterrupt:
    print("guard: raised", flush=True)

mpc = ShapeMPC(Sinusoid(), horizon=10.0, dt=0.1, solver="ipopt")
q = paper_initial_state(6)
start = time.perf_counter()
mpc.solve(q, (-0.2, 0.1))
print(f"solving {time.perf_counter() - start:.4f}", flush=True)
mpc.reset()
try:
    mpc.solve(q, (-0.2, 0.1))
    time.sleep(30)
    print("solved", flush=True)
except MPCSolveError as exc:
    print("swallowed:", str(exc).splitlines()[0], flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def test_ctrl_c_inside_a_solver_stops_the_run_and_is_not_a_failed_solve(tmp_path):
    """CasADi's ipopt catches the KeyboardInterrupt of a Ctrl-C and returns a failed solve
    (NonIpopt_Exception_Thrown): the closed loop would take it for one more failure and
    carry on. ShapeMPC.solve delivers it as KeyboardInterrupt."""
    with session_child([sys.executable, "-c", SOLVER_CHILD], cwd=tmp_path, text=True,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE) as child:
        seen = _lines_until(child, "guard: raised")
        assert seen == ["caught inside", "guard: raised"]
        line = child.stdout.readline().split()
        assert line[0] == "solving", line
        time.sleep(float(line[1]) / 3)
        ctrl_c(child)
        out, err = child.communicate(timeout=120)
    assert out.split("\n")[0] == "interrupted", out + err
