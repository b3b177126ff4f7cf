"""Progress bars for long closed-loop runs: the text bar of a terminal, and their base.

Both are callables ``progress(done, total)``, the signature :func:`snaketutor.simulation.simulate`
and :func:`snaketutor.studies.table1.table1` call after every closed-loop sample. They redraw only
when the whole percentage changes (at most about 100 redraws per run), so they cost nothing
next to the solves.

- :class:`TextProgress` writes a one-line bar to a stream (the command line uses ``sys.stderr``,
  so the results on ``stdout`` stay clean for pipes).
- :class:`Progress` is what every bar shares (the label, the width, when to redraw); the book's
  bar in a notebook page, :class:`snaketutor.book.toolkit.progress.DisplayProgress`, is one
  too.
"""

from __future__ import annotations

import sys
import time

from ._validation import check_int, check_real, check_text

MAX_WIDTH = 1000
"""The widest bar [characters]."""

__all__ = ["Progress", "TextProgress", "bar_text"]


def bar_text(done: int, total: int, *, width: int = 30, label: str = "",
             elapsed: float | None = None) -> str:
    """``label [#########.........]  30% (3/10) 1.2 s`` for ``done`` of ``total``.

    Examples
    --------
    >>> bar_text(3, 10, width=10, label="table1")
    'table1 [###.......]  30% (3/10)'
    """
    done = check_int("done", done, minimum=0)
    total = check_int("total", total, minimum=1)
    width = check_int("width", width, minimum=1, maximum=MAX_WIDTH)
    check_text("label", label, empty=True)
    if elapsed is not None:
        elapsed = check_real("elapsed", elapsed, nonnegative=True)
    frac = min(done / total, 1.0)
    filled = int(round(frac * width))
    text = f"[{'#' * filled}{'.' * (width - filled)}] {100 * frac:3.0f}% ({done}/{total})"
    if label:
        text = f"{label} {text}"
    if elapsed is not None:
        text += f" {elapsed:.1f} s"
    return text


class Progress:
    """What every bar shares: its label, its width, and a redraw only when the whole
    percentage changes; a bar draws itself in ``_draw`` (and ends in ``_finish``)."""

    def __init__(self, label: str = "", width: int = 30):
        if not isinstance(label, str):
            raise TypeError(f"label must be a string, got {type(label).__name__}")
        self.label = label
        self.width = check_int("width", width, minimum=1, maximum=MAX_WIDTH)
        self._last = None
        self._start = time.perf_counter()
        self.finished = False

    @property
    def elapsed(self) -> float:
        """Seconds since the bar was made."""
        return time.perf_counter() - self._start

    @property
    def unfinished(self) -> bool:
        """True once the bar has been drawn and until it is complete (a text bar's line is
        then still open: a message written after it needs a new line first)."""
        return self._last is not None and not self.finished

    def __call__(self, done: int, total: int) -> None:
        percent = int(100 * min(done / max(total, 1), 1.0))
        if percent == self._last and done < total:
            return
        self._last = percent
        self._draw(done, total)
        if done >= total and not self.finished:
            self.finished = True
            self._finish(done, total)

    def _draw(self, done, total):  # pragma: no cover - overridden
        raise NotImplementedError

    def _finish(self, done, total):
        pass


class TextProgress(Progress):
    """A one-line text bar on ``stream`` (default ``sys.stderr``), redrawn with ``\\r``.

    Parameters
    ----------
    label : str
        Shown before the bar.
    stream : file-like, optional
        Where to write; default ``sys.stderr``.
    width : int
        Characters of the bar.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> bar = TextProgress("run", stream=out, width=4)
    >>> for k in range(1, 5):
    ...     bar(k, 4)
    >>> out.getvalue().splitlines()[-1].split("\\r")[-1].startswith("run [####] 100% (4/4)")
    True
    """

    def __init__(self, label: str = "", stream=None, width: int = 30):
        super().__init__(label, width)
        if stream is not None and not callable(getattr(stream, "write", None)):
            raise TypeError(f"stream must be None or a text stream with a write method, got "
                            f"{type(stream).__name__}")
        self.stream = sys.stderr if stream is None else stream

    def _draw(self, done, total):
        self.stream.write("\r" + bar_text(done, total, width=self.width, label=self.label,
                                          elapsed=self.elapsed))
        self.stream.flush()

    def _finish(self, done, total):
        self.stream.write("\n")
        self.stream.flush()
