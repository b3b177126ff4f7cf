"""A caching, verifying front end to gcc for CasADi's shell JIT compiler (see
:mod:`snaketutor._jit`).

CasADi calls ``<compiler> <flags> -fPIC -c SOURCE.c -o OBJECT.o`` (and, to link,
``<compiler> ... -shared OBJECT.o -o LIB.so``), the compiler being
``python -m snaketutor._jitcc --cache DIR [--report FILE] [--read-only]``.

For a compilation, the wrapper hashes the source file's bytes together with the flags and the
compiler's version: the key. The cache holds ``<key>.o`` and its record ``<key>.json`` (the key
and the SHA-256 of the object's bytes). A cached object is used only when its record exists,
names this key and matches the object's bytes; otherwise the source is compiled afresh, and
(unless the cache is read-only) the object and a new record replace what was there. A record
that existed and did not match is noted in the report file, for the parent process to warn
about. Stores are atomic (:func:`snaketutor._files.atomic_write`: a temporary name, synced,
then a rename), so concurrent processes never see half a file. Anything else (linking) is
handed to gcc unchanged.

The report file also tells the parent why a compilation did not produce an object: a line
``{"event": "failed", ...}`` when gcc (or this wrapper) failed, ``{"event": "interrupted"}``
when Ctrl-C reached it (gcc is then killed, and the exit code is 130). A compilation that
failed without either line was stopped before it could say anything: the parent treats it as
interrupted too, never as a reason to fall back to the interpreter. ``--probe`` only checks
that the wrapper starts.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

from snaketutor._files import write_bytes, write_text


def _compiler_version(cc: str) -> bytes:
    try:
        return subprocess.run([cc, "--version"], capture_output=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return b""


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _options(argv: list[str]):
    """Split our own options (``--cache``, ``--report``, ``--read-only``) off the compiler's."""
    cache = report = None
    read_only = False
    rest = []
    it = iter(argv)
    for arg in it:
        if arg == "--cache":
            cache = Path(next(it))
        elif arg == "--report":
            report = Path(next(it))
        elif arg == "--read-only":
            read_only = True
        else:
            rest.append(arg)
    return cache, report, read_only, rest


def _verified(obj: Path, record: Path, key: str) -> tuple[bool, str]:
    """Whether the cached object may be used, and if not, why (empty when no record exists)."""
    if not record.exists():
        return False, ""
    try:
        data = json.loads(record.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False, "its record cannot be read"
    if data.get("key") != key:
        return False, "its record belongs to another source"
    if data.get("object_sha256") != _sha256(obj):
        return False, "its bytes differ from those recorded when it was compiled"
    return True, ""


def _store(cache: Path, out: str, obj: Path, record: Path, key: str) -> bool:
    try:
        cache.mkdir(parents=True, exist_ok=True)
        data = Path(out).read_bytes()
        write_bytes(obj, data)
        write_text(record, json.dumps({"key": key,
                                       "object_sha256": hashlib.sha256(data).hexdigest()}))
        return True
    except OSError:
        return False   # a cache that cannot be written costs speed, never correctness


def _note(report: Path | None, note: dict) -> None:
    """Append one line to the report file for the parent process (when there is one)."""
    if report is not None:
        with open(report, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(note) + "\n")


def _gcc(cc: str, argv: list[str], report: Path | None) -> int:
    """Run gcc (killed and reaped if this process is interrupted); note a failure in the
    report."""
    # Ctrl-C is held back until gcc runs under the try below: one that arrived while Popen
    # was still starting gcc would otherwise leave it running (and holding the terminal's
    # pipes) after this wrapper has gone. gcc itself starts with the mask it had before.
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        proc = subprocess.Popen([cc, *argv],
                                preexec_fn=lambda: signal.pthread_sigmask(signal.SIG_SETMASK,
                                                                          mask))
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        raise
    try:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)    # a held Ctrl-C is raised here
        code = proc.wait()
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    if code == -signal.SIGINT:
        raise KeyboardInterrupt
    if code != 0:
        _note(report, {"event": "failed", "code": code})
    return code


def main(argv: list[str]) -> int:
    if argv == ["--probe"]:
        return 0
    cache, report, read_only, argv = _options(argv)
    try:
        return _compile(cache, report, read_only, argv)
    except KeyboardInterrupt:
        _note(report, {"event": "interrupted"})
        return 130
    except Exception as exc:
        _note(report, {"event": "failed", "error": f"{type(exc).__name__}: {exc}"[:300]})
        raise


def _compile(cache: Path | None, report: Path | None, read_only: bool, argv: list[str]) -> int:
    from snaketutor._jit import cache_dir

    cc = shutil.which("gcc") or "gcc"
    cache = cache_dir() if cache is None else cache
    try:
        out = argv[argv.index("-o") + 1]
        sources = [a for a in argv if a.endswith(".c")]
        flags = [a for a in argv if a.startswith("-") and a != "-o"]
    except (ValueError, IndexError):
        return _gcc(cc, argv, report)
    if len(sources) != 1 or "-c" not in argv:
        return _gcc(cc, argv, report)
    with open(sources[0], "rb") as fh:
        digest = hashlib.sha256(fh.read())
    digest.update(" ".join(flags).encode())
    digest.update(_compiler_version(cc))
    key = digest.hexdigest()
    obj, record = cache / f"{key}.o", cache / f"{key}.json"
    why = ""
    if obj.exists():
        ok, why = _verified(obj, record, key)
        if ok:
            shutil.copyfile(obj, out)
            return 0
    code = _gcc(cc, argv, report)
    if code != 0:
        return code
    replaced = False if read_only else _store(cache, out, obj, record, key)
    if why:
        _note(report, {"event": "refused", "object": obj.name, "why": why, "replaced": replaced})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
