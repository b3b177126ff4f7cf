"""The book's kernel-free toolkit: SVG, the static explorer, the live widgets' helpers, the player.

It knows no chapter: :mod:`~snaketutor.book.toolkit.svg` (panels, ticks, legends, the robot in
SVG), :mod:`~snaketutor.book.toolkit.explorer` (:class:`~snaketutor.book.toolkit.explorer.Control`,
:class:`~snaketutor.book.toolkit.explorer.StaticView`,
:func:`~snaketutor.book.toolkit.explorer.static_explorer`), :mod:`~snaketutor.book.toolkit.live`
(ipywidgets), :mod:`~snaketutor.book.toolkit.player` (a recorded run animated),
:mod:`~snaketutor.book.toolkit.results` (what a drawing of a run reads) and
:mod:`~snaketutor.book.toolkit.arguments` (what the figures' arguments accept).
"""
