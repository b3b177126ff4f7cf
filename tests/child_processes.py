"""Child processes in a session of their own, interrupted as a terminal interrupts them.

Used by tests/test_interrupts.py and tests/test_jit_cache.py: :func:`session_child` starts a
command in a new session (so a signal to its process group reaches the command and whatever
it started, gcc included, and never the test runner) and kills that whole group when the
block ends with the child still running, whatever the test did; :func:`ctrl_c` sends SIGINT to
the group, as Ctrl-C in a terminal does.

The child starts with SIGINT at its default action, as under a terminal, whatever the test
runner inherited: a runner started in the background by a shell without job control
(``nohup``, ``&`` in a script) has SIGINT ignored, a child inherits that, and Python then
installs no KeyboardInterrupt handler at all, so every Ctrl-C test would see the work run to
its end.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess


def _default_sigint() -> None:
    """In the child, before exec: SIGINT back to its default action (see the module)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextlib.contextmanager
def session_child(cmd, **popen):
    """``subprocess.Popen(cmd, start_new_session=True, **popen)``; on leaving the block, a
    child still running is killed with its process group (SIGKILL) and reaped."""
    proc = subprocess.Popen(cmd, start_new_session=True, preexec_fn=_default_sigint, **popen)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def ctrl_c(proc) -> None:
    """SIGINT to ``proc``'s process group (a child that has already ended is left alone)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGINT)
