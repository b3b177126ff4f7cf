"""snaketutor: an executable reproduction of "MPC Path Following with Macroscopic Shape
Adjustment for AIAUVs".

Modules, in the order data flows through them (nothing lower imports anything higher):

- :mod:`snaketutor.symbolic`   -- sympy derivations of K, the forward kinematics and (10)
- :mod:`snaketutor.kinematics` -- (1), (4), (5) for numpy arrays and CasADi symbols
- :mod:`snaketutor.plotting`   -- figures drawn from recorded results (never re-solves)
- :mod:`snaketutor.widgets`    -- ipywidgets explorers for instructors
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
