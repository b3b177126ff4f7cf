"""The progress bar of a notebook page: a bar in a Jupyter output, updated in place.

The executed notebook keeps the final state, so the rendered book shows the finished bar
with the elapsed time, without any JavaScript. It is a ``progress(done, total)`` callable like
:class:`snaketutor.progress.TextProgress`, the terminal's bar.
"""

from __future__ import annotations

import html

from ...progress import Progress, bar_text

__all__ = ["DisplayProgress"]


class DisplayProgress(Progress):
    """A bar in a Jupyter output, updated in place; the final state stays in the notebook.

    The bar is an HTML ``<progress>`` element with a text fallback (``text/plain``), shown
    through an IPython display handle, so it needs no widget JavaScript in the rendered book.
    """

    def __init__(self, label: str = "", width: int = 30):
        super().__init__(label, width)
        from IPython.display import display

        self._handle = display(self._bundle(0, 1), raw=True, display_id=True)

    def _bundle(self, done, total):
        text = bar_text(done, total, width=self.width, label=self.label, elapsed=self.elapsed)
        label = html.escape(self.label)
        tail = html.escape(text.split("]", 1)[1].strip())
        markup = (f'<div class="snaketutor-progress" style="font-family: monospace">{label} '
                  f'<progress value="{done}" max="{total}" style="width: 16em"></progress> '
                  f"{tail}</div>")
        return {"text/plain": text, "text/html": markup}

    def _draw(self, done, total):
        if self._handle is not None:
            self._handle.update(self._bundle(done, total), raw=True)
