"""The book's code, apart from the library: per chapter its figures and explorers.

Nothing here solves anything the core does not: every module draws configurations and
recorded results, or runs the core's closed loop for an explorer. The core (the mathematics,
the MPC, the solvers, the loop, the studies) never imports this package, which needs the
``book`` extra (``pip install snaketutor[book]``: matplotlib, ipywidgets, IPython).

- :mod:`snaketutor.book.toolkit` -- the public kernel-free toolkit, without chapter knowledge:
  the SVG kit (:mod:`~snaketutor.book.toolkit.svg`), the static explorer
  (:mod:`~snaketutor.book.toolkit.explorer`, its script ``explorer.js``), the live widgets'
  helpers (:mod:`~snaketutor.book.toolkit.live`), the player of a recorded run
  (:mod:`~snaketutor.book.toolkit.player`), what a drawing of a run reads
  (:mod:`~snaketutor.book.toolkit.results`) and what every figure's arguments accept
  (:mod:`~snaketutor.book.toolkit.arguments`)
- :mod:`snaketutor.book.draw` -- matplotlib drawings several chapters share: the robot
  (:mod:`~snaketutor.book.draw.robot`), paths and fields (:mod:`~snaketutor.book.draw.fields`),
  labelled sketches (:mod:`~snaketutor.book.draw.sketches`)
- one module per chapter, holding that chapter's figures, its static runs, its kernel-free
  explorer and its live explorer: :mod:`~snaketutor.book.intro`,
  :mod:`~snaketutor.book.kinematics`, :mod:`~snaketutor.book.guidance`,
  :mod:`~snaketutor.book.mpc_intro`, :mod:`~snaketutor.book.mpc`,
  :mod:`~snaketutor.book.closed_loop` (a subpackage: figures, live, runs, static),
  :mod:`~snaketutor.book.table1`, :mod:`~snaketutor.book.realtime`,
  :mod:`~snaketutor.book.estimation`, :mod:`~snaketutor.book.dynamics`,
  :mod:`~snaketutor.book.obstacles`
- :mod:`snaketutor.book.exercises` -- the self-checks of the exercises

A chapter imports from its own module, the shared drawings and the core, e.g.
``from snaketutor.book.closed_loop import figure4_angles_velocities``. All lengths are in
metres; axes are labelled with units.
"""
