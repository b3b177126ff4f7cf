"""Just-in-time compilation of CasADi functions with gcc, cached on disk, safely.

CasADi can compile the C code it generates for a Function (or for every function an NLP solver
needs) and load the result (``jit=True`` with the ``shell`` compiler). Compiling the MPC's
Hessian takes seconds to tens of seconds; this module makes the cost a one-off per machine:
the compiler CasADi calls is :mod:`snaketutor._jitcc`, a wrapper around gcc that keys every
object file on a hash of the generated source, the flags and the compiler's version, and reuses
it when it has seen the same source before. Where no C compiler works, :func:`jit_options`
warns once and returns no options, so callers fall back to CasADi's interpreter (slower, same
numbers).

A compiled object is code that will be loaded into the process, so the cache is guarded the way
ssh guards its keys and Python its bytecode cache:

- **Integrity.** Every object is stored with a record (``<key>.json``) of its key and the
  SHA-256 of its bytes. An object whose record is missing, names another key or does not match
  its bytes is never used: it is compiled again and replaced (with a :class:`JITCacheWarning`
  when a record existed and did not match: the cache was tampered with or damaged).
- **Trust.** A cache folder that belongs to another user, or that others may write (group- or
  world-writable), is not used at all: a private temporary cache is used instead, with a
  warning.
- **Read-only caches** (an instructor's prepared image, a read-only volume) are used for
  reading; nothing is written there, and the generated C files go to a private temporary folder.

The cache lives in ``SolverOptions.jit_cache``, ``$SNAKETUTOR_JIT_CACHE`` or
``~/.cache/snaketutor/jit``, always as an absolute path (the compilation runs in a scratch
folder, where a relative one would point elsewhere).

What the records do not protect against: anyone who can write to the user's own cache folder
can already run code as the user (through the shell's start-up files, for one), so a record is
a check against damage and against another problem's object, not a signature.

**Interrupts.** CasADi runs the compiler through the C library's ``system()``, which ignores
Ctrl-C in the calling process while the compiler runs; the compiler and its wrapper (in the
same process group, as a terminal's or Jupyter's interrupt reaches them) do receive it. The
wrapper then kills gcc and says so in its report (:mod:`snaketutor._jitcc`), and
:func:`generated_code_here` raises ``KeyboardInterrupt``: an interrupted compilation stops the
run, it is never mistaken for a compiler that does not work.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import json
import os
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

__all__ = ["JITUnavailableWarning", "JITCacheWarning", "cache_dir", "compiler_available",
           "jit_options", "generated_code_here", "resolve_cache", "clear_caches", "REPORT",
           "compilation_interrupted"]

#: gcc flags of the compiled functions (-O1: most of -O2's speed at half its compile time here).
FLAGS = ["-O1"]

#: The file in the scratch folder where the compiler wrapper notes objects it refused.
REPORT = "jitcc-report.jsonl"


class JITUnavailableWarning(RuntimeWarning):
    """JIT compilation was requested but no working C compiler was found."""


class JITCacheWarning(RuntimeWarning):
    """The JIT cache was not used as it stands: a folder that is not safe to load code from, or
    an object that did not match its record (compiled again and replaced)."""


def cache_dir() -> Path:
    """Where compiled objects are kept: ``$SNAKETUTOR_JIT_CACHE`` or ``~/.cache/snaketutor/jit``
    (absolute; an empty variable counts as unset)."""
    env = os.environ.get("SNAKETUTOR_JIT_CACHE")
    if env and env.strip():
        return Path(os.path.abspath(env))
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(os.path.abspath(base)) / "snaketutor" / "jit"


@functools.cache
def compiler_available() -> bool:
    """True if gcc exists and compiles a one-line C file to a shared object, and the compiler
    wrapper (:mod:`snaketutor._jitcc`) starts from a folder elsewhere, as it will be run."""
    cc = shutil.which("gcc")
    if cc is None:
        return False
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "probe.c")
        with open(src, "w") as fh:
            fh.write("int snaketutor_probe(int x) { return x + 1; }\n")
        try:
            done = subprocess.run([cc, "-fPIC", "-shared", src, "-o", os.path.join(tmp, "p.so")],
                                  capture_output=True, timeout=60)
            wrapper = subprocess.run([sys.executable, "-m", "snaketutor._jitcc", "--probe"],
                                     capture_output=True, timeout=60, cwd=tmp)
        except (OSError, subprocess.SubprocessError):
            return False
        return done.returncode == 0 and wrapper.returncode == 0


def untrusted_reason(folder: Path) -> str | None:
    """Why ``folder`` is not safe to load compiled code from (None when it is): it belongs to
    another user, or group or others may write to it."""
    try:
        st = folder.stat()
    except OSError as exc:
        return f"it cannot be read ({exc.strerror})"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"it belongs to another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"other users may write to it (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (tried, not inferred from its mode)."""
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".probe_")
    except OSError:
        return False
    os.close(fd)
    os.unlink(probe)
    return True


@functools.cache
def _private_folder(kind: str) -> Path:
    """A private (mode 700) temporary folder of this process, one per ``kind``."""
    return Path(tempfile.mkdtemp(prefix=f"snaketutor_jit_{kind}_"))


@functools.cache
def resolve_cache(folder: str | None = None) -> tuple[Path, bool]:
    """The cache folder to use for ``folder`` (default :func:`cache_dir`) and whether it can be
    written: created (mode 700) when missing; a folder that cannot be created or is not safe
    (:func:`untrusted_reason`) is replaced by a private temporary one, the latter with a
    :class:`JITCacheWarning`."""
    path = cache_dir() if folder is None else Path(os.path.abspath(folder))
    if not path.exists():
        try:
            path.mkdir(parents=True, mode=0o700)
        except OSError:          # a read-only home: a private cache for this process
            return _private_folder("cache"), True
    reason = untrusted_reason(path)
    if reason is not None:
        warnings.warn(f"the JIT cache {path} is not used because {reason}: compiled code could "
                      "be loaded from it that nobody checked; compiling into a private "
                      "temporary cache instead", JITCacheWarning, stacklevel=4)
        return _private_folder("cache"), True
    return path, _writable(path)


_warned = False
_counter = itertools.count()


@functools.cache
def _workdir(folder: str | None = None) -> str:
    """One scratch folder per process for the generated C files: inside the cache when it can
    be written (the folders of processes that have ended are removed here; CasADi's own
    clean-up is off: it warns on exit), a private temporary folder otherwise."""
    cache, writable = resolve_cache(folder)
    root = cache / "scratch"
    if writable:
        try:
            root.mkdir(exist_ok=True, mode=0o700)
            for old in root.iterdir():
                try:
                    pid = int(old.name.split("_")[0])
                    os.kill(pid, 0)      # raises if that process no longer exists
                except (ValueError, ProcessLookupError):
                    shutil.rmtree(old, ignore_errors=True)
                except OSError:
                    pass
            return tempfile.mkdtemp(prefix=f"{os.getpid()}_", dir=root)
        except OSError:
            pass
    return str(_private_folder("scratch"))


def jit_options(name: str, enabled: bool = True, cache: str | None = None) -> dict:
    """CasADi options that JIT-compile a Function (or an nlpsol/conic's functions) with gcc.

    Parameters
    ----------
    name : str
        The stem of the generated C file (the cache key is the source's hash, not the name).
    enabled : bool
        False returns ``{}`` (interpreted evaluation).
    cache : str, optional
        The folder of the object cache; default :func:`cache_dir`.

    Returns
    -------
    dict
        ``{}`` when disabled or when no compiler works (then a :class:`JITUnavailableWarning`
        is issued, once per process).
    """
    global _warned
    if not enabled:
        return {}
    if not compiler_available():
        if not _warned:
            warnings.warn("jit=True but no working C compiler (gcc) was found: the MPC's "
                          "functions are evaluated by CasADi's interpreter instead (same "
                          "results, slower)", JITUnavailableWarning, stacklevel=3)
            _warned = True
        return {}
    folder, writable = resolve_cache(None if cache is None else str(cache))
    workdir = _workdir(None if cache is None else str(cache))
    # exec: the shell that system() starts is replaced by the wrapper, so that system()
    # returns only once the wrapper (and its report) is done, also after Ctrl-C
    wrapper = (f"{'' if os.name == 'nt' else 'exec '}{shlex.quote(sys.executable)} -m "
               f"snaketutor._jitcc --cache {shlex.quote(str(folder))} --report "
               f"{shlex.quote(os.path.join(workdir, REPORT))}")
    if not writable:
        wrapper += " --read-only"
    return {
        "jit": True,
        "compiler": "shell",
        "jit_name": f"{name}_{next(_counter)}",   # one file per Function in this process
        "jit_temp_suffix": False,   # deterministic source: identical problems hit the cache
        "jit_cleanup": False,
        "jit_options": {"compiler": wrapper, "compiler_flags": FLAGS, "verbose": False,
                        "directory": workdir + os.sep},
    }


def clear_caches() -> None:
    """Forget the folders chosen so far in this process (the environment may have changed)."""
    resolve_cache.cache_clear()
    _workdir.cache_clear()


def _notes(options: dict) -> list[dict]:
    """The compiler wrapper's notes since the last call (read, then removed)."""
    workdir = options.get("jit_options", {}).get("directory")
    if not workdir:
        return []
    report = Path(workdir) / REPORT
    try:
        lines = report.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        return []
    report.unlink(missing_ok=True)
    notes = []
    for line in lines:
        with contextlib.suppress(ValueError):
            note = json.loads(line)
            if isinstance(note, dict):
                notes.append(note)
    return notes


def _report_refused(notes: list[dict]) -> None:
    """Warn about the cached objects the compiler wrapper refused."""
    for note in notes:
        if note.get("event", "refused") == "refused" and "object" in note:
            warnings.warn(f"the cached compiled object {note['object']} did not match its "
                          f"record ({note.get('why')}); it was compiled again"
                          + (" and replaced" if note.get("replaced") else ""),
                          JITCacheWarning, stacklevel=4)


def compilation_interrupted(notes: list[dict], failure: BaseException | None, *,
                            wrapped: bool = True) -> bool:
    """Whether a JIT build was stopped by Ctrl-C: the wrapper said so, or (when the compiler
    is the wrapper, ``wrapped``) CasADi reports a failed compilation that the wrapper never
    explained: it was stopped before it could."""
    if any(note.get("event") == "interrupted" for note in notes):
        return True
    return (wrapped and isinstance(failure, RuntimeError)
            and "Compilation failed" in str(failure)
            and not any(note.get("event") == "failed" for note in notes))


@contextlib.contextmanager
def generated_code_here(options: dict):
    """Build JIT-compiled functions inside this block.

    CasADi's solvers (``nlpsol``) write the C file of a JIT compilation into the current
    folder, whatever the compiler's ``directory`` says: inside the block the current folder is
    the scratch folder, which keeps the user's folder clean. After the block, every cached
    object that the compiler wrapper refused (a mismatch with its record) is reported as a
    :class:`JITCacheWarning`, and a compilation that Ctrl-C stopped raises
    ``KeyboardInterrupt`` (instead of CasADi's ``RuntimeError``, which callers take for a
    compiler that does not work here).
    """
    if not options.get("jit"):
        yield
        return
    _notes(options)                        # nothing left over from an earlier build
    here = os.getcwd()
    os.chdir(options["jit_options"]["directory"])
    failure = None
    try:
        yield
    except BaseException as exc:
        failure = exc
        raise
    finally:
        os.chdir(here)
        notes = _notes(options)
        _report_refused(notes)
        wrapped = "snaketutor._jitcc" in str(options["jit_options"].get("compiler", ""))
        if not isinstance(failure, KeyboardInterrupt) and compilation_interrupted(
                notes, failure, wrapped=wrapped):
            raise KeyboardInterrupt("the JIT compilation was interrupted") from None
