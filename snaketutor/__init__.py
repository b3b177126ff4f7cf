"""snaketutor: an executable reproduction of "MPC Path Following with Macroscopic Shape
Adjustment for AIAUVs".

Modules, in the order data flows through them (nothing lower imports anything higher):

- :mod:`snaketutor.limits`         -- bounds on the work one call may ask for (links, horizon
  steps, samples, obstacles, ...), overridable per call, per block or per process
- :mod:`snaketutor.symbolic`       -- sympy derivations of K, the forward kinematics (4)-(5),
  the Lyapunov argument (10) and the links' equations of motion
- :mod:`snaketutor.kinematics`     -- (1), (4), (5) for numpy arrays and CasADi symbols
- :mod:`snaketutor.expressions`    -- the safe parser of typed potentials (text to sympy, never
  evaluated)
- :mod:`snaketutor.paths`          -- paths as zero level sets of a potential, (6)-(7)
- :mod:`snaketutor.path_registry`  -- the named paths of the command line and the menus
- :mod:`snaketutor.guidance`       -- the guidance vector field (9) and (10)
- :mod:`snaketutor.model`          -- the kinematic model with currents (3) and RK4
- :mod:`snaketutor.dynamics`       -- beyond (3): the underwater snake robot's dynamics
  (Kelasidi et al.) in the coordinates (2), and the computed-torque low-level controller
- :mod:`snaketutor.shape_metrics`  -- link errors e_p and Remark 1's alternatives
- :mod:`snaketutor.obstacles`      -- obstacles (discs), their files and the exact clearance
  of the links from them at a sample (beyond the paper: its Fig. 1)
- :mod:`snaketutor.obstacle_motion` -- the clearance along the motion between two samples:
  its bound, the MPC's rows that guarantee the margin, a recorded run's clearance
- :mod:`snaketutor.solvers`        -- the back-ends of the OCP behind one protocol (nlpsol,
  Opti, the banded interior point, the real-time iteration) and their registry
- :mod:`snaketutor.loop`           -- the closed loop, once: the protocols of a controller, its
  plan, a plant and an estimator, the loop's failure type, observers
- :mod:`snaketutor.mpc_settings`   -- the MPC's settings with the paper's values (13) as
  defaults, the named link weights
- :mod:`snaketutor.mpc_plans`      -- what a solve returns: the plan and its constraint report
- :mod:`snaketutor.mpc`            -- the OCP (11)-(13): ShapeMPC and its failure, explained
- :mod:`snaketutor.scenario`       -- the paper's scenario (path, current, start, duration)
- :mod:`snaketutor.currents`       -- currents that change in time (a step, a rotating
  current, a tide, a random walk)
- :mod:`snaketutor.kalman`         -- the Kalman filter of the current from noisy positions
- :mod:`snaketutor.plants`, :mod:`snaketutor.estimators` -- the kinematic plant (3) with its
  sensors and the dynamic plant tracking the MPC's plan, in a registry; the paper's current
  estimates and the filter
- :mod:`snaketutor.results`        -- a recorded closed loop and its file (SimulationResult)
- :mod:`snaketutor.recorders`      -- observers of the loop that collect a result's arrays
- :mod:`snaketutor.simulation`     -- the closed loop of Section 4 as a scenario: any
  path-following controller run with the recorders; Table 1's metrics
- :mod:`snaketutor.studies`        -- Table 1, readings of its error, the sensitivity study,
  bounds, the solvers compared, the paper's conjecture, the obstacle corridor
- :mod:`snaketutor.profiling`      -- where a solve's time goes
- :mod:`snaketutor.tables`         -- Table 1 beside the paper's, HTML tables
- :mod:`snaketutor.progress`       -- progress bars
- :mod:`snaketutor.book`           -- the book's code, apart from the library (the ``book``
  extra): per chapter its figures, static runs and explorers, on a public SVG/explorer
  toolkit; the self-checks of the exercises (:mod:`snaketutor.book.exercises`)
- ``python -m snaketutor``         -- the command line (:mod:`snaketutor.cli`)

Private: ``snaketutor._validation`` (the shared argument checks), ``snaketutor._jit`` and
``snaketutor._jitcc`` (JIT compilation with gcc and its on-disk object cache),
``snaketutor._files`` (files written whole or not at all, files read only when they are
regular files) and ``snaketutor._npz`` (the result file's container, its checksums and caps).
"""

from importlib import import_module

__version__ = "0.1.0"

__all__ = ["__version__"]

_LAZY = {"simulate": ("snaketutor.simulation", "simulate")}


def __getattr__(name):  # lazy, so `import snaketutor` stays light and layering stays one-way
    if name in _LAZY:
        module, attr = _LAZY[name]
        return getattr(import_module(module), attr)
    raise AttributeError(f"module 'snaketutor' has no attribute {name!r}")
