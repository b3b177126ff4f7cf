"""The chapter *The closed loop*: the paper's Figs. 4-6, the live explorer, its runs, its static
companion.

- :mod:`~snaketutor.book.closed_loop.figures` -- Figs. 4, 5 and 6, a run at a glance, a grid
- :mod:`~snaketutor.book.closed_loop.live` -- the live explorer (ipywidgets)
- :mod:`~snaketutor.book.closed_loop.runs` -- the grid of runs the static explorer shows
- :mod:`~snaketutor.book.closed_loop.static` -- the kernel-free explorer (SVG)

Every public name of the four is importable from here, e.g.
``from snaketutor.book.closed_loop import figure4_angles_velocities, closed_loop_static_runs``.
"""

from . import figures, live, runs, static

_MODULES = (figures, live, runs, static)

__all__ = [name for module in _MODULES for name in module.__all__]

# every public name of the four parts, handed on (tests/test_api_page.py checks it)
globals().update({name: getattr(module, name) for module in _MODULES for name in module.__all__})
