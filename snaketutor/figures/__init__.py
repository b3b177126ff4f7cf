"""Figures for the book, drawn from configurations and recorded results; nothing here solves.

- :mod:`snaketutor.figures.robot`       -- the robot, its shapes and velocities, the corridor
  (Figs. 1 and 6)
- :mod:`snaketutor.figures.diagrams`    -- the block diagram of the scheme (Fig. 3)
- :mod:`snaketutor.figures.sketches`    -- labelled sketches: one link and its joint, the
  chain that the forward kinematics (4) solves for
- :mod:`snaketutor.figures.fields`      -- paths, the potential (6) and the guidance field (9)
- :mod:`snaketutor.figures.plans`       -- one MPC plan: the predicted robots, its signals
- :mod:`snaketutor.figures.closed_loop` -- a recorded closed loop: Figs. 4, 5 and 6
- :mod:`snaketutor.figures.player`      -- a recorded closed loop animated (matplotlib, HTML)
- :mod:`snaketutor.figures.static_explorer` -- explorers for the static page: precomputed
  cases switched by sliders in plain JavaScript (SVG)
- :mod:`snaketutor.figures.studies`     -- Table 1 and the sensitivity study
- :mod:`snaketutor.figures.estimation`  -- the current estimated in the loop: the drift the
  inputs do not explain, estimates against the truth, NEES, the Monte Carlo, its explorer
- :mod:`snaketutor.figures.realtime`    -- solve-time profiles, the ladder, the horizon sweep
- :mod:`snaketutor.figures.mpc_intro`   -- the receding horizon, a transcription's sparsity,
  the multipliers of the limits, what the snake's MPC trades off
- :mod:`snaketutor.figures.dynamics`    -- the dynamic closed loop: the plan against the robot,
  the two loops side by side, where the kinematic assumption breaks
- :mod:`snaketutor.figures.obstacles`   -- the obstacle study: discs, the robots in the field,
  clearance over time, the constraints' multipliers, its static explorer

Every public name of these modules is importable from here, e.g.
``from snaketutor.figures import draw_robot, figure4_angles_velocities``. All lengths are in
metres; axes are labelled with units.
"""

from . import (
    closed_loop,
    diagrams,
    dynamics,
    estimation,
    fields,
    mpc_intro,
    obstacles,
    plans,
    player,
    realtime,
    robot,
    sketches,
    static_explorer,
    studies,
)

_MODULES = (robot, diagrams, sketches, fields, plans, mpc_intro, closed_loop, player,
            static_explorer, studies, estimation, realtime, dynamics, obstacles)

__all__ = [name for module in _MODULES for name in module.__all__]

# every public name of the modules, handed on (tests/test_api_page.py checks it)
globals().update({name: getattr(module, name) for module in _MODULES for name in module.__all__})
