"""The paper's OCP (11)-(13) as a :class:`~snaketutor.ocp.problem.StageOCP`.

The state is the configuration ``q = (p_x, p_y, theta_1..theta_N)`` (2), the input its rate
``u`` (3), the model's parameter the current estimate ``V_c_hat``. The pieces:

- the dynamics (11b): one RK4 step of ``qdot = u + V_c,gen`` (3), which is exact and linear,
  so the inputs are eliminable, ``u_j = (q_{j+1} - q_j) / delta - V_c,gen``;
- the stage cost (12a) ``e_p^T Q e_p + u^T R u + w_N ||pdot_N - v_g,N||^2`` with ``e_p`` the
  path potential at the link centres (4), (8a), the head's velocity (5) and the guidance
  vector (9) at the head; the terminal cost (12b) ``e_p^T F e_p``; both also as sums of
  squares (Gauss-Newton);
- the groups ``"joint_limits"`` ``|D theta_j| <= phi_max`` at j = 1..M (11c),
  ``"rate_limits"`` ``|u_j| <= u_max`` at j = 0..M-1 (11d) and, beyond the paper,
  ``"obstacles"``: every link clears every disc by the margin at q_{j+1} and along the motion
  from q_j (:func:`snaketutor.obstacle_motion.motion_constraints`), the margin tightened by the
  parameter ``"tightening"`` [m].

References
----------
(2)-(5), (8a), (9), (11)-(13) in the paper.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import casadi as ca
import numpy as np

from .._validation import check_instance, check_int, check_real
from ..guidance import guidance_vector
from ..kinematics import head_position, head_velocity, relative_angles
from ..model import kinematic_model, rk4_step
from ..obstacle_motion import MAX_SUBDIVISIONS, OBSTACLE_SUBDIVISIONS, motion_constraints
from ..obstacles import OBSTACLE_MARGIN, check_obstacles, clearance_constraints
from ..paths import check_path
from ..shape_metrics import link_errors
from .problem import Capabilities, ConstraintGroup, Parameter, StageOCP

__all__ = ["ShapeSettings", "shape_ocp"]


@runtime_checkable
class ShapeSettings(Protocol):
    """What :func:`shape_ocp` reads of its settings
    (:class:`snaketutor.mpc_settings.MPCSettings`)."""

    n_links: int
    half_length: float
    dt: float
    Q: tuple
    F: tuple
    R: tuple
    w_N: float
    k: float
    h: int
    joint_limit: float

    @property
    def steps(self) -> int: ...

    @property
    def input_limits(self) -> np.ndarray: ...


def shape_ocp(path, settings: ShapeSettings, *, obstacles=(),
              obstacle_margin: float = OBSTACLE_MARGIN,
              obstacle_subdivisions: int = OBSTACLE_SUBDIVISIONS) -> StageOCP:
    """The OCP (11)-(13) for ``path`` with ``settings`` (beyond the paper: obstacle rows).

    Parameters
    ----------
    path : snaketutor.paths.Path
        Its potential Phi gives the link errors (8a) and the guidance field (9).
    settings : ShapeSettings
        N, l, delta, M, the weights (13), k and h of (9), the limits of (11c)-(11d).
    obstacles : sequence of snaketutor.obstacles.Disc
        Discs every link must clear by ``obstacle_margin`` [m] (>= 0).
    obstacle_subdivisions : int
        The pieces of each interval in the rows along the motion (0: rows at the samples
        only, without the guarantee between them).

    Returns
    -------
    StageOCP
        Its ``functions`` are ``stage_cost``, ``stage_terms``, ``terminal_cost``,
        ``stage_residual``, ``terminal_residual``, ``dynamics``, ``link_errors``,
        ``joint_angles`` and, with obstacles, ``obstacle_constraints``.
    """
    check_path(path)
    s = check_instance("settings", settings, ShapeSettings,
                       "the settings of the OCP (snaketutor.mpc_settings.MPCSettings)")
    obstacles = check_obstacles("obstacles", obstacles)
    obstacle_margin = check_real("obstacle_margin", obstacle_margin, nonnegative=True)
    obstacle_subdivisions = check_int("obstacle_subdivisions", obstacle_subdivisions,
                                      minimum=0, maximum=MAX_SUBDIVISIONS)
    n, l = s.n_links, s.half_length
    q = ca.SX.sym("q", n + 2)
    u = ca.SX.sym("u", n + 2)
    vc = ca.SX.sym("vc", 2)
    e_p = link_errors(path, q, l)                     # (8a) at every link centre (4)
    qdot = kinematic_model(q, u, vc)                  # (3) with the estimate V_c_hat
    xd, yd = head_velocity(q, qdot, l)                # (5), last entries
    xN, yN = head_position(q, l)                      # (4), last entries
    chi_x, chi_y = guidance_vector(path, xN, yN, s.k, s.h)    # (9) at the head
    Q, F, R = (ca.DM(np.asarray(w)) for w in (s.Q, s.F, s.R))
    link_term = ca.dot(Q * e_p, e_p)                  # e_p^T Q e_p
    input_term = ca.dot(R * u, u)                     # u^T R u
    head_term = s.w_N * ((xd - chi_x) ** 2 + (yd - chi_y) ** 2)   # w_N ||pdot_N - v_g,N||^2
    terminal = ca.dot(F * e_p, e_p)                   # (12b)
    # the same cost as sums of squares, for Gauss-Newton: L = ||r_L||^2, E = ||r_E||^2
    stage_residual = ca.vertcat(ca.sqrt(Q) * e_p, ca.sqrt(R) * u,
                                math.sqrt(s.w_N) * ca.vertcat(xd - chi_x, yd - chi_y))
    terminal_residual = ca.sqrt(F) * e_p
    q_next = rk4_step(kinematic_model, q, u, s.dt, vc)    # (11b), one RK4 step
    phi = relative_angles(q[2:])                      # D theta (11c)
    f = {
        "stage_cost": ca.Function("L", [q, u, vc], [link_term + input_term + head_term],
                                  ["q", "u", "vc"], ["L"]),
        "stage_terms": ca.Function("L_terms", [q, u, vc], [link_term, input_term, head_term],
                                   ["q", "u", "vc"], ["link", "input", "head"]),
        "terminal_cost": ca.Function("E", [q], [terminal], ["q"], ["E"]),
        "stage_residual": ca.Function("r_L", [q, u, vc], [stage_residual],
                                      ["q", "u", "vc"], ["r_L"]),
        "terminal_residual": ca.Function("r_E", [q], [terminal_residual], ["q"], ["r_E"]),
        "dynamics": ca.Function("F_rk4", [q, u, vc], [q_next], ["q", "u", "vc"], ["q_next"]),
        "link_errors": ca.Function("e_p", [q], [e_p], ["q"], ["e_p"]),
        "joint_angles": ca.Function("phi", [q], [phi], ["q"], ["phi"]),
    }
    M, phi_max, u_max = s.steps, s.joint_limit, s.input_limits
    parameters = [Parameter("current", 2, "V_c_hat [m/s], the current estimate of (11b), "
                            "held over the horizon", symbol="vc")]
    groups = [ConstraintGroup("joint_limits", "state", range(1, M + 1), -phi_max, phi_max,
                              f["joint_angles"], linear=True, equation="(11c)",
                              words="the joint-angle limits")]
    if obstacles:                        # beyond the paper: c(q_j, q_{j+1}, tightening) >= 0
        qb, tight = ca.SX.sym("q_next", n + 2), ca.SX.sym("tightening")
        margin = obstacle_margin + tight
        if obstacle_subdivisions:
            c = motion_constraints(q, qb, obstacles, l, margin,
                                   subdivisions=obstacle_subdivisions)
        else:                                        # the samples only
            c = clearance_constraints(qb, obstacles, l, margin)
        f["obstacle_constraints"] = ca.Function(
            "c_obs", [q, qb, tight], [c], ["q", "q_next", "tightening"], ["c"])
        parameters.append(Parameter("tightening", 1, "[m] added to the obstacle margin in "
                                    "a solve (the estimate's uncertainty)", default=(0.0,)))
        groups.append(ConstraintGroup("obstacles", "interval", range(M), 0.0, np.inf,
                                      f["obstacle_constraints"], parameters=("tightening",),
                                      equation="beyond the paper",
                                      words="obstacle constraints"))
    groups.append(ConstraintGroup("rate_limits", "input", range(M), -u_max, u_max,
                                  linear=True, equation="(11d)",
                                  words="the configuration-rate limits"))
    qa, qz = ca.SX.sym("qa", n + 2), ca.SX.sym("qb", n + 2)
    cbar = ca.vertcat(vc, ca.SX.zeros(n))             # V_c,gen of (3)
    eliminate = ca.Function("u_of_q", [qa, qz, vc], [(qz - qa) / s.dt - cbar],
                            ["q", "q_next", "vc"], ["u"])     # (11b) solved for u_j
    ocp = StageOCP(
        name="the shape OCP (11)-(13)", nx=n + 2, nu=n + 2, M=M, dt=s.dt,
        parameters=tuple(parameters), dynamics=f["dynamics"], stage_cost=f["stage_cost"],
        terminal_cost=f["terminal_cost"], groups=tuple(groups),
        capabilities=Capabilities(linear_exact_dynamics=True, eliminable_inputs=True,
                                  least_squares=True),
        stage_residual=f["stage_residual"], terminal_residual=f["terminal_residual"],
        eliminate=eliminate, functions=f, x_symbol="q", u_symbol="u",
        data={"path": str(path.expr), "n_links": n, "half_length": l, "k": s.k, "h": s.h,
              "obstacles": [o.to_dict() for o in obstacles],
              "obstacle_margin": obstacle_margin if obstacles else None},
    )
    ocp.check()
    return ocp
