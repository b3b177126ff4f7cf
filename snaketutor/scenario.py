"""The paper's simulation scenario (Section 4), defined once: the path, the current, the start,
the duration and the snapshot times of Fig. 6.

The values are :data:`snaketutor.paper.PAPER`'s (these names are bound to its fields); the
MPC's own values (13) are the defaults of :class:`snaketutor.mpc_settings.MPCSettings`, read
from the same object. What the paper does not state (the duration, l) is ours, and the book
says so in its reproduction notes.

References
----------
Section 4 and Figs. 4-6 of the paper.
"""

from __future__ import annotations

import numpy as np

from ._validation import check_chain
from .paper import PAPER
from .paths import Sinusoid

__all__ = ["PAPER_CURRENT", "PAPER_START", "PAPER_DURATION", "STOCHASTIC_STD",
           "SNAPSHOT_TIMES", "paper_path", "paper_initial_state"]

PAPER_CURRENT = PAPER.current
"""[m/s] the paper's ocean current V_c (Section 4)."""

PAPER_START = PAPER.start
"""[m] the paper's initial position of the centre of mass; all link angles start at zero."""

PAPER_DURATION = PAPER.duration
"""[s] the length of a closed loop (not stated in the paper, whose snapshots run to 13 s)."""

STOCHASTIC_STD = PAPER.stochastic_std
"""[m/s] standard deviation of the stochastic estimate, V_c_hat ~ N(V_c, 0.04^2 I_2)."""

SNAPSHOT_TIMES = PAPER.snapshot_times
"""[s] the times of the paper's Fig. 6 snapshots ("roughly at t = 3, 6, 10, 13 s")."""


def paper_path() -> Sinusoid:
    """The paper's path, Phi(x, y) = y - sin(x) (Section 4)."""
    return Sinusoid()


def paper_initial_state(n_links: int = PAPER.n_links) -> np.ndarray:
    """The paper's start: p = (-1, -1) m and all link angles zero (Section 4)."""
    n = check_chain("n_links", n_links)
    return np.r_[PAPER_START, np.zeros(n)]
