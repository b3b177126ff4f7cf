"""Studies built on the closed loop: Table 1 and what the paper leaves open.

- :mod:`snaketutor.studies.table1`: the paper's Table 1 cases and our closed loop for each;
- :mod:`snaketutor.studies.readings`: readings of "Avg. link error" (a grid of them, scored
  against Table 1's rows), windows of a run;
- :mod:`snaketutor.studies.sensitivity`: the unstated choices varied one at a time, and the
  unknown current's penalty against the fit;
- :mod:`snaketutor.studies.bounds`: bounds that hold for every controller;
- :mod:`snaketutor.studies.realtime`: the back-ends compared, the solve time against the horizon;
- :mod:`snaketutor.studies.sampling`: the paper's conjecture on shorter horizons, finer sampling;
- :mod:`snaketutor.studies.estimation`: the current estimated in the loop by a Kalman filter,
  beside Table 1's three estimates.
- :mod:`snaketutor.studies.dynamics`: the dynamic closed loop against the kinematic one, one
  setting varied at a time (when the kinematic assumption breaks).
- :mod:`snaketutor.studies.obstacles`: the paper's Fig. 1 in closed loop, a corridor of discs
  threaded by head-only following, the shape MPC, and the shape MPC with obstacle constraints.

Their tables (text, CSV, HTML) are in :mod:`snaketutor.tables`, their figures in
the book's modules (:mod:`snaketutor.book`).
"""
