"""What a solve of the shape-fitting MPC returns: the plan and its constraint report.

- :class:`MPCPlan`: one solution of the OCP (11), the predicted configurations q_0..q_M and
  the inputs u_0..u_{M-1}, with e_p (8a) and phi (11c) along them, the solve's status and the
  multipliers that warm-start the next solve; it is the closed loop's
  :class:`snaketutor.loop.ReferencePlan` (``u0``, ``input_at``, ``state_at``).
- :class:`ConstraintReport`: how a plan meets each constraint of (11), (11b)-(11e), and the
  obstacle rows beyond the paper, by step, joint, input, obstacle and link, with the
  violations in words (:meth:`ConstraintReport.describe`).

Both are records that :class:`snaketutor.mpc.ShapeMPC` builds (``solve``,
``constraint_report``); nothing here solves anything.

References
----------
(8a), (11) in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._validation import check_int, check_real
from .solvers.base import SolveStatus

__all__ = ["MPCPlan", "ConstraintReport"]


def input_names(n_links: int) -> list[str]:
    """Readable names of the N + 2 inputs: ``u_px, u_py, u_theta1, ..., u_thetaN``."""
    return ["u_px", "u_py"] + [f"u_theta{i}" for i in range(1, n_links + 1)]


@dataclass
class ConstraintReport:
    """How a plan meets the constraints of (11); all violations are >= 0 (0 = satisfied).

    Attributes
    ----------
    initial_state : float
        max |q_0 - q(t)| (11e).
    dynamics : float
        max |q_{j+1} - RK4(q_j, u_j)| (11b).
    joint : ndarray, shape (M, N-1)
        ``|phi| - phi_max`` clipped at 0, for steps j = 1..M (11c).
    inputs : ndarray, shape (M, N+2)
        ``|u| - u_max`` clipped at 0 (11d).
    active_joint : list of (step, joint)
        Joint limits within ``active_tol`` of the limit (joints numbered 1..N-1, joint i
        between links i and i+1).
    active_inputs : list of (step, input name)
    obstacles : ndarray, shape (M, n_obstacles, N), optional
        ``margin - clearance`` clipped at 0 [m], for steps j = 1..M: how far link i comes
        inside the margin of obstacle k (beyond the paper; None without obstacles). The
        margin is the solve's, with its tightening.
    obstacle_motion : ndarray, shape (M, n_obstacles, N), optional
        How far the rows that guarantee the margin along the motion of interval j = 0..M-1
        (:func:`snaketutor.obstacle_motion.motion_constraints`) are violated [m^2], clipped at 0.
    obstacle_labels : tuple of str
        The obstacles in words, for :meth:`describe`.
    active_obstacles : list of (step, obstacle, link)
        Obstacle constraints within ``active_tol`` of zero: ``(j, k, i)`` when a row of link i
        and obstacle k at step j or over the interval that ends there is (steps 1..M,
        obstacles numbered from 0, links 1..N).
    """

    initial_state: float
    dynamics: float
    joint: np.ndarray
    inputs: np.ndarray
    active_joint: list
    active_inputs: list
    dt: float
    n_links: int
    obstacles: np.ndarray | None = None
    obstacle_labels: tuple = ()
    active_obstacles: list = field(default_factory=list)
    obstacle_motion: np.ndarray | None = None

    @property
    def max_violation(self) -> float:
        obstacles = 0.0 if self.obstacles is None else self.obstacles.max(initial=0.0)
        motion = 0.0 if self.obstacle_motion is None else self.obstacle_motion.max(initial=0.0)
        return float(max(self.initial_state, self.dynamics, self.joint.max(initial=0.0),
                         self.inputs.max(initial=0.0), obstacles, motion))

    def describe(self, tol: float = 1e-6, limit: int = 6) -> list[str]:
        """Sentences naming each violated constraint (largest first), at most ``limit``."""
        tol = check_real("tol", tol, nonnegative=True)
        limit = check_int("limit", limit, minimum=1)
        items = []
        if self.initial_state > tol:
            items.append((self.initial_state,
                          f"the initial state (11e) is off by {self.initial_state:.3g}"))
        if self.dynamics > tol:
            items.append((self.dynamics, f"the dynamics (11b) are violated by {self.dynamics:.3g}"))
        for j, i in zip(*np.nonzero(self.joint > tol), strict=True):
            v = self.joint[j, i]
            items.append((v, f"joint {i + 1} (between links {i + 1} and {i + 2}) at step {j + 1} "
                             f"(t = {(j + 1) * self.dt:.2f} s) exceeds its limit by "
                             f"{math.degrees(v):.3g} deg (11c)"))
        names = input_names(self.n_links)
        for j, i in zip(*np.nonzero(self.inputs > tol), strict=True):
            v = self.inputs[j, i]
            unit = "m/s" if i < 2 else "deg/s"
            shown = v if i < 2 else math.degrees(v)
            items.append((v, f"input {names[i]} at step {j} (t = {j * self.dt:.2f} s) exceeds its "
                             f"limit by {shown:.3g} {unit} (11d)"))
        if self.obstacles is not None:
            for j, k, i in zip(*np.nonzero(self.obstacles > tol), strict=True):
                v = self.obstacles[j, k, i]
                items.append((v, f"link {i + 1} at step {j + 1} (t = {(j + 1) * self.dt:.2f} s) "
                                 f"comes {v:.3g} m inside the margin of obstacle {k} "
                                 f"({self.obstacle_labels[k]})"))
        if self.obstacle_motion is not None:
            for j, k, i in zip(*np.nonzero(self.obstacle_motion > tol), strict=True):
                v = self.obstacle_motion[j, k, i]
                items.append((v, f"the motion of link {i + 1} from step {j} to {j + 1} "
                                 f"(t = {j * self.dt:.2f}-{(j + 1) * self.dt:.2f} s) is not "
                                 f"proven clear of the margin of obstacle {k} "
                                 f"({self.obstacle_labels[k]}): its rows fall short by "
                                 f"{v:.3g} m^2"))
        items.sort(key=lambda it: -it[0])
        out = [text for _, text in items[:limit]]
        if len(items) > limit:
            out.append(f"... and {len(items) - limit} more")
        return out


@dataclass
class MPCPlan:
    """One solution of the OCP (11): the predicted configurations and the inputs.

    Attributes
    ----------
    t : ndarray, shape (M+1,)
        Times of the plan relative to the solve [s].
    q : ndarray, shape (M+1, N+2)
        Predicted configurations q_0..q_M (q_0 is the measured state).
    u : ndarray, shape (M, N+2)
        Inputs u_0..u_{M-1}, each held over one interval; u[0] is applied.
    current : ndarray, shape (2,)
        The current estimate V_c_hat used in the prediction [m/s].
    cost : float
        The optimal value of (11a).
    status : SolveStatus
        How the solve went: success, the algorithm, its return code, a sentence, iterations,
        wall time, the attempt a fallback replaced (:class:`snaketutor.solvers.SolveStatus`).
    link_errors : ndarray, shape (M+1, N)
        e_p along the plan.
    joint_angles : ndarray, shape (M+1, N-1)
        phi = D theta along the plan [rad].
    multipliers : NLPMultipliers or LimitMultipliers or None
        The solver's multipliers, handed back to warm-start the next solve.
    obstacle_tightening : float
        [m] what this solve added to the obstacle margin for the estimate's uncertainty
        (:meth:`snaketutor.mpc.ShapeMPC.obstacle_tightening`; 0 without obstacles or
        covariance).
    """

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    current: np.ndarray
    cost: float
    status: SolveStatus
    link_errors: np.ndarray
    joint_angles: np.ndarray
    multipliers: object = field(default=None, repr=False)
    obstacle_tightening: float = 0.0

    @property
    def u0(self) -> np.ndarray:
        """The input applied now, ``u[0]`` (the :class:`snaketutor.loop.Plan` protocol)."""
        return self.u[0]

    def input_at(self, k: int) -> np.ndarray:
        """The input ``k >= 0`` samples after the solve: ``u[k]``, the last one ``u[M-1]``
        beyond the horizon (what the closed loop applies while later solves fail)."""
        k = check_int("k", k, minimum=0)
        return self.u[min(k, len(self.u) - 1)]

    def state_at(self, j: int) -> np.ndarray:
        """The predicted configuration ``q[j]``, ``0 <= j <= M`` (the
        :class:`snaketutor.loop.ReferencePlan` protocol: what a tracking plant follows)."""
        j = check_int("j", j, minimum=0, maximum=len(self.q) - 1)
        return self.q[j]

    @property
    def success(self) -> bool:
        """Whether the solve succeeded (``status.success``)."""
        return self.status.success

    @property
    def iterations(self) -> int:
        """The solver's iterations (``status.iterations``)."""
        return self.status.iterations

    @property
    def solve_time(self) -> float:
        """[s] wall time of the back-end's solve (``status.solve_time``)."""
        return self.status.solve_time
