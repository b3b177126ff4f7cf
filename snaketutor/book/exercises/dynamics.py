"""Self-check of the mass matrix of the rigid links in the paper's coordinates (2).

:func:`check_mass_matrix` runs a student's ``mass_matrix(q, m, J, l)`` at seeded random
configurations against :meth:`snaketutor.dynamics.SnakeDynamics.mass_matrix` (the Hessian of
the kinetic energy built from (5)) and recognises the usual slips: the full link length ``2 l``
for ``l``, a forgotten moment of inertia, the centre of mass's block without the ``N`` links,
``K`` for ``K^T``, a forgotten cosine (or sine) part, a block that should be zero.

References
----------
(2), (5) in the paper; Kelasidi et al. (2014); :mod:`snaketutor.dynamics`.
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_int, check_links
from ...dynamics import SnakeDynamics
from ...kinematics import k_matrix
from .checking import CheckPassed, ExerciseError, as_float_array, ask, check_answer, close

__all__ = ["check_mass_matrix"]


def _variants(q, m, J, l, n):
    """The right mass matrix and typical wrong ones, for one configuration."""
    K = k_matrix(n)
    S, C = np.diag(np.sin(q[2:])), np.diag(np.cos(q[2:]))

    def build(p_block, KK, length, inertia, parts=("S", "C")):
        M = np.zeros((n + 2, n + 2))
        M[:2, :2] = p_block * np.eye(2)
        theta = inertia * np.eye(n)
        if "S" in parts:
            theta = theta + m * length ** 2 * S @ KK @ S
        if "C" in parts:
            theta = theta + m * length ** 2 * C @ KK @ C
        M[2:, 2:] = theta
        return M

    right = SnakeDynamics(n, l, mass=m, inertia=J, fluid=False).mass_matrix(q)
    wrong = {
        "you used the full link length 2 l where (5) has l, the HALF length: the link terms "
        "of the theta block are 4 times too large": build(n * m, K @ K.T, 2 * l, J),
        "you forgot the links' own moment of inertia J: the theta block needs J I_N besides "
        "the m l^2 terms of the centres' velocities": build(n * m, K @ K.T, l, 0.0),
        "the centre of mass's block is m I_2, not N m I_2: every one of the N links moves "
        "with pdot (the e pdot terms of (5))": build(m, K @ K.T, l, J),
        "you used K^T K where the link velocities (5) give K K^T (Xdot = l K^T S thetadot, so "
        "sum Xdot_i^2 = l^2 thetadot^T S K K^T S thetadot)": build(n * m, K.T @ K, l, J),
        "you kept only the x-velocities' part S K K^T S: the y-velocities (5b) add "
        "C K K^T C": build(n * m, K @ K.T, l, J, parts=("S",)),
        "you kept only the y-velocities' part C K K^T C: the x-velocities (5a) add "
        "S K K^T S": build(n * m, K @ K.T, l, J, parts=("C",)),
    }
    return right, wrong


def check_mass_matrix(mass_matrix, n_links: int = 4, *, seed: int = 0) -> CheckPassed:
    """Check ``mass_matrix(q, m, J, l)``: the (N+2) x (N+2) mass matrix of N rigid links
    (mass ``m``, moment of inertia ``J`` about the centre, half length ``l``) in the
    coordinates q = (p, theta), with no fluid.

    Raises
    ------
    ExerciseError
        Saying what is wrong, in words.

    Examples
    --------
    >>> from snaketutor.dynamics import SnakeDynamics
    >>> right = lambda q, m, J, l: SnakeDynamics(
    ...     4, l, mass=m, inertia=J, fluid=False).mass_matrix(q)
    >>> check_mass_matrix(right).startswith("Correct")
    True
    """
    check_answer("mass_matrix", mass_matrix, "mass_matrix(q, m, J, l)")
    n = check_links("n_links", n_links)
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
    for trial in range(5):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi, n)]
        m, J, l = rng.uniform(0.5, 2.0), rng.uniform(0.005, 0.05), rng.uniform(0.1, 0.3)
        described = (f"mass_matrix(q, m={m:.3g}, J={J:.3g}, l={l:.3g}) with N = {n} links "
                     f"(configuration {trial + 1})")
        got = as_float_array(ask(mass_matrix, (q, m, J, l), described),
                              "your mass matrix")
        if got.shape != (n + 2, n + 2):
            raise ExerciseError(f"your mass matrix has shape {got.shape}; with N = {n} links "
                                f"it is ({n + 2}, {n + 2}), one row and column per coordinate "
                                "(p_x, p_y, theta_1..theta_N)")
        right, wrong = _variants(q, m, J, l, n)
        if close(got, right):
            continue
        for message, candidate in wrong.items():
            if close(got, candidate):
                raise ExerciseError(message)
        if not close(got, got.T):
            raise ExerciseError("your mass matrix is not symmetric: it is the Hessian of the "
                                "kinetic energy in qdot, d^2 T / dqdot_i dqdot_j")
        if not np.allclose(got[:2, 2:], 0, atol=1e-9):
            raise ExerciseError("your mass matrix couples p and theta: the links' centres "
                                "average to p (K 1 = 0), so the block M[:2, 2:] is zero")
        worst = np.unravel_index(np.argmax(np.abs(got - right)), got.shape)
        raise ExerciseError(f"your mass matrix differs at entry {worst} by "
                            f"{float(np.abs(got - right)[worst]):.3g} for {described}")
    return CheckPassed("Correct: the Hessian of the links' kinetic energy, at 5 "
                       "configurations.")
