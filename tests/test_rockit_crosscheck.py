"""An independent formulation of the OCP (11)-(13): rockit's, from the same stage functions.

rockit (rockit-meco, the KU Leuven group's OCP layer on CasADi) writes a stage-wise optimal
control problem into CasADi's Opti by its own transcription: its own variable and row order,
its own handling of the bounds (in g), its own multiple shooting. Built here from ShapeMPC's
stage functions (the RK4 step of (3) as rockit's discrete ``set_next``, the stage cost (12a)
summed with delta, the terminal cost (12b), (11c) on steps 1..M, (11d) on steps 0..M-1,
(11e) at t0), its optimum must be ShapeMPC's.

Tolerance: both sides are solved to a KKT error of 1e-10 (ipopt here; ipopt or fatrop in
rockit). An interior point places an active limit only to about its tolerance over the
multiplier, so the plans agree to 1e-8, not to the last bit (measured with T = 1 s: 2e-12 in
u without active joint limits, 1.1e-9 with fatrop where 2 joint and 42 rate limits are active).
Why rockit does not serve as a back-end is in the README (section "Solvers and benchmarks").
"""

from __future__ import annotations

import numpy as np
import pytest
from rockit import MultipleShooting, Ocp

from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Circle, Sinusoid
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state

TOL = 1e-10
ATOL = 1e-8        # see the module's docstring


def rockit_plan(mpc, q0, current, *, solver="ipopt"):
    """The plan of ``mpc``'s OCP solved by rockit (its transcription, ipopt or fatrop)."""
    s, f = mpc.settings, mpc.functions
    nq = s.n_links + 2
    ocp = Ocp(T=s.horizon)
    q, u = ocp.state(nq), ocp.control(nq)
    vc, q_meas = ocp.parameter(2), ocp.parameter(nq)
    ocp.set_next(q, f["dynamics"](q, u, vc))                            # (11b)
    ocp.add_objective(ocp.sum(s.dt * f["stage_cost"](q, u, vc)))        # (11a), (12a)
    ocp.add_objective(ocp.at_tf(f["terminal_cost"](q)))                 # (12b)
    ocp.subject_to(ocp.at_t0(q) == q_meas)                              # (11e)
    ocp.subject_to(-s.joint_limit <= (f["joint_angles"](q) <= s.joint_limit),
                   include_first=False)                                 # (11c), j = 1..M
    ocp.subject_to(-s.input_limits <= (u <= s.input_limits), include_last=False)   # (11d)
    options = {"expand": True, "print_time": False}
    if solver == "ipopt":
        options.update({"ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": TOL})
    else:
        options.update({"structure_detection": "auto", "fatrop.print_level": 0,
                        "fatrop.tol": TOL})
    ocp.solver(solver, options)
    ocp.method(MultipleShooting(N=s.steps))
    ocp.set_value(vc, current)
    ocp.set_value(q_meas, q0)
    ocp.set_initial(q, q0)
    sol = ocp.solve()
    _, qs = sol.sample(q, grid="control")
    _, us = sol.sample(u, grid="control")
    return qs, us[:-1]                  # rockit samples u on the M + 1 grid points


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_rockit_finds_the_same_optimum_at_the_papers_start(solver):
    mpc = ShapeMPC(Sinusoid(), horizon=1.0, solver="ipopt", jit=False, tol=TOL)
    q0, current = paper_initial_state(), np.array(PAPER_CURRENT)
    plan = mpc.solve(q0, current=current)
    qs, us = rockit_plan(mpc, q0, current, solver=solver)
    assert qs.shape == plan.q.shape and us.shape == plan.u.shape
    np.testing.assert_allclose(qs, plan.q, rtol=0, atol=ATOL)
    np.testing.assert_allclose(us, plan.u, rtol=0, atol=ATOL)


def test_rockit_agrees_where_the_limits_are_active():
    """A tight circle from a straight start: joint limits (11c) and rate limits (11d) active."""
    mpc = ShapeMPC(Circle(1.0), horizon=1.0, solver="ipopt", jit=False, tol=TOL)
    q0 = paper_initial_state()
    plan = mpc.solve(q0, current=np.array(PAPER_CURRENT))
    report = mpc.constraint_report(plan, q0)
    assert report.active_joint and report.active_inputs      # the case this test is for
    qs, us = rockit_plan(mpc, q0, np.array(PAPER_CURRENT), solver="fatrop")
    np.testing.assert_allclose(qs, plan.q, rtol=0, atol=ATOL)
    np.testing.assert_allclose(us, plan.u, rtol=0, atol=ATOL)
