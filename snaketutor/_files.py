"""Files written whole or not at all, and files opened for reading only when they are files.

Every file the package and the command line write (results, CSV tables, figures, JSON, the
JIT cache's objects and records) goes through :func:`atomic_write` or a :class:`FileBatch`:
the bytes go to a temporary file in the target's own folder, which is flushed to the disk
(``fsync``) and then renamed onto the target (``os.replace``, atomic on POSIX and Windows).
Whatever goes wrong before the rename -- an exception, Ctrl-C (``KeyboardInterrupt``), a full
disk -- the temporary file is removed and the target is left as it was: a reader sees the old
file or the new one, never half of one.

:func:`open_regular` opens a file for reading only after checking that it is a regular file
(not a FIFO, which would block, a device, which never ends, or a folder) of a bounded size;
:func:`parse_json` reads JSON from such a file with its nesting bounded before it is parsed.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import signal
import stat
import tempfile
import threading
import weakref
from pathlib import Path

__all__ = ["atomic_write", "write_bytes", "write_text", "FileBatch", "interrupts_deferred",
           "interrupts_reraised",
           "open_regular", "unwritable_reason", "parse_json"]


def _fsync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (where the system allows opening a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _temporary(target: Path) -> tuple[int, Path]:
    """A new temporary file beside ``target`` (same folder, same suffix, hidden name)."""
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}.",
                                suffix=f".part{target.suffix}")
    return fd, Path(name)


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb", *, encoding: str | None = None,
                 newline: str | None = None):
    """Open ``path`` for writing so that it is replaced whole, or not at all.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write; its folder must exist.
    mode : {"wb", "w"}
        Binary or text.
    encoding, newline : str, optional
        As for :func:`open`, in text mode (``encoding`` defaults to UTF-8 there).

    Yields
    ------
    file object
        A temporary file in the same folder. When the block ends normally it is flushed,
        synced and renamed onto ``path``; when it raises (``KeyboardInterrupt`` included),
        it is removed and ``path`` is untouched.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with atomic_write(os.path.join(folder, "a.txt"), "w") as fh:
    ...     _ = fh.write("whole")
    >>> open(os.path.join(folder, "a.txt")).read(), os.listdir(folder)
    ('whole', ['a.txt'])
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}")
    target = Path(path)
    fd = tmp = fh = None
    try:
        with interrupts_deferred():     # a Ctrl-C between creating the file and owning it
            fd, tmp = _temporary(target)
            if mode == "w":
                fh = os.fdopen(fd, "w", encoding=encoding or "utf-8", newline=newline)
            else:
                fh = os.fdopen(fd, "wb")
    except BaseException:
        if fh is not None:
            fh.close()
        elif fd is not None:
            os.close(fd)
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        raise
    try:
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(target.parent)


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`atomic_write`)."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)


def write_text(path, text: str, *, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_write`)."""
    with atomic_write(path, "w", encoding=encoding) as fh:
        fh.write(text)


@contextlib.contextmanager
def interrupts_deferred():
    """Hold Ctrl-C (SIGINT) off for the duration of the block, then deliver it.

    Only the main thread receives signals in Python; elsewhere the block runs as it is.
    A SIGINT received inside the block raises ``KeyboardInterrupt`` (or runs the handler
    that was installed) when the block ends.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is None:            # installed outside Python: leave it alone
        yield
        return
    received = []
    signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            if callable(previous):
                previous(signal.SIGINT, None)
            elif previous == signal.SIG_DFL:
                raise KeyboardInterrupt


@contextlib.contextmanager
def interrupts_reraised():
    """Deliver a Ctrl-C (SIGINT) received inside the block as ``KeyboardInterrupt``, even
    where a C library catches it.

    CasADi's solvers check for Ctrl-C between iterations; when the handler raises, they
    catch the exception, stop, print a warning and return a failed solve (ipopt's status
    ``NonIpopt_Exception_Thrown`` or ``User_Requested_Stop``), so the interrupt would be
    taken for one more failed solve and the closed loop would go on. Inside this block
    the installed handler still runs (the solve stops at once); when it raised, the block
    raises ``KeyboardInterrupt`` on its way out, whatever the library did with it. Only the
    main thread receives signals in Python; elsewhere the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is None or previous == signal.SIG_IGN:   # not Python's, or ignored
        yield
        return
    raised = []

    def handler(signum, frame):
        try:
            if callable(previous):
                previous(signum, frame)
            else:                    # SIG_DFL: stop, as the default would, but gently
                raise KeyboardInterrupt
        except BaseException:
            raised.append(signum)
            raise

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if raised:
        raise KeyboardInterrupt


def _discard(staged: list, created: list) -> None:
    """Remove a batch's staged files and the folders it created (when empty); forget them."""
    for tmp, _ in staged:
        tmp.unlink(missing_ok=True)
    staged.clear()
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()
    created.clear()


class FileBatch:
    """Several output files written together: all of them, or none.

    Each target is first written under a temporary name in its own folder
    (:meth:`stage` returns it; write it by any means); :meth:`commit` syncs them and renames
    every one onto its target with Ctrl-C held off (:func:`interrupts_deferred`), so an
    interrupt or an error before the commit leaves none of the targets changed, and one
    during it is delivered after all are in place. Used as a context manager, the batch is
    committed when the block ends normally and discarded (temporary files and the folders
    it created removed) when it raises.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with FileBatch() as batch:
    ...     for name in ("a.txt", "sub/b.txt"):
    ...         _ = batch.stage(os.path.join(folder, name)).write_text(name)
    >>> sorted(os.listdir(folder)), batch.written[-1].name
    (['a.txt', 'sub'], 'b.txt')
    """

    def __init__(self):
        self._staged: list[tuple[Path, Path]] = []
        self._created: list[Path] = []
        self.written: list[Path] = []
        """The targets renamed into place so far (all of them once :meth:`commit` returns)."""
        # A Ctrl-C can land where no code of the batch runs (on entering __exit__, before
        # its first line): a batch that disappears uncommitted is discarded when it is
        # collected, or at the latest when the interpreter exits. The finalizer is detached
        # once the batch is committed or discarded (a Ctrl-C landing in a running finalizer
        # would be swallowed).
        self._finalizer = weakref.finalize(self, _discard, self._staged, self._created)

    def stage(self, target) -> Path:
        """A new empty temporary file that :meth:`commit` will rename onto ``target`` (its
        folder is created when missing, and removed again if the batch is discarded)."""
        target = Path(target)
        missing = []
        folder = target.parent
        while not folder.exists():
            missing.append(folder)
            folder = folder.parent
        # a Ctrl-C between creating a folder or a file and noting it for discard() is held
        # until the batch knows of it
        with interrupts_deferred():
            for folder in reversed(missing):
                folder.mkdir()
                self._created.append(folder)
            fd, tmp = _temporary(target)
            os.close(fd)
            self._staged.append((tmp, target))
        return tmp

    def commit(self) -> None:
        """Sync every staged file, then rename each onto its target."""
        for tmp, _ in self._staged:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        with interrupts_deferred():
            for tmp, target in self._staged:
                os.replace(tmp, target)
                self.written.append(target)
            self._staged.clear()
            self._created.clear()
            self._finalizer.detach()
        for folder in {target.parent for target in self.written}:
            _fsync_folder(folder)

    def discard(self) -> None:
        """Remove the staged files and the folders :meth:`stage` created (when empty)."""
        _discard(self._staged, self._created)
        self._finalizer.detach()

    def __enter__(self) -> FileBatch:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            try:
                self.commit()
            except BaseException:
                self.discard()
                raise
        else:
            self.discard()


def unwritable_reason(target, *, folder: bool = False) -> str:
    """Why ``target`` cannot be written (empty when it can): a file to be replaced whole, or
    with ``folder`` a folder to write files into (created when missing). Checked by trying
    (a temporary file made and removed in the nearest existing folder), not inferred from
    modes; nothing is left behind."""
    target = Path(target)
    if not folder and target.exists() and not target.is_file():
        kind = "a folder" if target.is_dir() else "not a regular file"
        return f"{target} exists and is {kind}"
    if folder and target.exists() and not target.is_dir():
        return f"{target} exists and is not a folder"
    existing = target if folder else target.parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a folder"
    with interrupts_deferred():         # the probe never outlives a Ctrl-C
        try:
            fd, probe = tempfile.mkstemp(dir=existing, prefix=".probe.")
        except OSError as exc:
            return f"{existing} is not writable ({exc.strerror})"
        os.close(fd)
        os.unlink(probe)
    return ""


def open_regular(path, *, max_bytes: int):
    """Open ``path`` for reading in binary, after checking that it is a regular file of at
    most ``max_bytes`` bytes.

    A FIFO, a device (``/dev/zero``, also through a symbolic link), a socket or a folder is
    refused before it is opened, so reading never blocks or runs forever; the file is
    opened without blocking and checked again (the same file, still regular) once open.

    Returns
    -------
    (file object, int)
        The open file and its size in bytes.

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        When it is not a regular file, is larger than ``max_bytes`` or cannot be opened; the
        message says which.
    """
    try:
        before = os.stat(path)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise ValueError(f"it cannot be read ({exc.strerror})") from None
    _check_regular(before, max_bytes)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise ValueError(f"it cannot be opened ({exc.strerror})") from None
    try:
        now = os.fstat(fd)
        _check_regular(now, max_bytes)
        if (now.st_dev, now.st_ino) != (before.st_dev, before.st_ino):
            raise ValueError("it was replaced while being opened")
        return os.fdopen(fd, "rb"), now.st_size
    except BaseException:
        os.close(fd)
        raise


def _check_regular(st: os.stat_result, max_bytes: int) -> None:
    mode = st.st_mode
    if not stat.S_ISREG(mode):
        kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "a special file")
        raise ValueError(f"it is {kind}, not a regular file")
    if st.st_size > max_bytes:
        raise ValueError(f"it has {st.st_size} bytes, more than the {max_bytes} a file of "
                         "this kind may have")


def parse_json(text: str, *, max_depth: int):
    """``json.loads(text)`` for text from a file that may be hostile: nesting deeper than
    ``max_depth`` is refused before the parser recurses, and so are NaN, Infinity and numbers
    beyond the range of a float (which no strict JSON writer produces).

    Raises
    ------
    ValueError
        Saying what is wrong: not JSON, nested too deeply, a non-finite number.

    Examples
    --------
    >>> parse_json('{"a": [1, 2.5, null]}', max_depth=4)
    {'a': [1, 2.5, None]}
    >>> parse_json("[[[[[0]]]]]", max_depth=4)
    Traceback (most recent call last):
    ...
    ValueError: it is nested 5 levels deep, more than the 4 allowed
    """
    depth = _nesting_depth(text) if text.count("[") + text.count("{") > max_depth else 0
    if depth > max_depth:
        raise ValueError(f"it is nested {depth} levels deep, more than the {max_depth} allowed")

    def constant(name):
        raise ValueError(f"it holds {name}, which strict JSON does not have")

    def finite(literal):
        value = float(literal)
        if not math.isfinite(value):
            raise ValueError(f"it holds the number {literal[:30]}, beyond the range of a float")
        return value

    try:
        return json.loads(text, parse_constant=constant, parse_float=finite)
    except RecursionError:           # not reached after the depth check; kept as a guard
        raise ValueError("it is nested too deeply to be read") from None
    except ValueError as exc:
        raise ValueError(f"it is not valid JSON ({str(exc).splitlines()[0][:120]})") from None


def _nesting_depth(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` in JSON text, outside strings, in linear time
    and memory (escapes removed, then strings, then a running sum in chunks)."""
    # numpy imported here: the JIT's compiler wrapper imports this module and starts fast
    import numpy as np

    bare = re.sub(r'"[^"]*"', "", re.sub(r"\\.", "", text, flags=re.DOTALL))
    codes = np.frombuffer(bare.encode("utf-8", "surrogatepass"), dtype=np.uint8)
    depth = peak = 0
    chunk = 1 << 20
    for start in range(0, codes.size, chunk):
        c = codes[start:start + chunk]
        step = ((c == 0x5B).astype(np.int64) + (c == 0x7B) - (c == 0x5D) - (c == 0x7D))
        running = np.cumsum(step) + depth
        peak = max(peak, int(running.max()))
        depth = int(running[-1])
    return peak
