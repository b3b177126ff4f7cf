"""The OCP layer: a StageOCP's checks, the one transcription's layout, multipliers by group.

The paper's OCP (11)-(13) is one StageOCP (``ShapeMPC(...).ocp``); the transcription lays its
horizon out in the order structure-exploiting solvers need, and every back-end reads the same
groups. The optimum itself is checked elsewhere (tests/test_mpc.py, against an independent
formulation; tests/test_rockit_crosscheck.py, against rockit's).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from snaketutor.mpc import ShapeMPC
from snaketutor.ocp import (
    DYNAMICS,
    INITIAL_STATE,
    Capabilities,
    ConstraintGroup,
    Parameter,
    StageOCP,
    Transcription,
    transcribe,
)
from snaketutor.paths import Sinusoid
from snaketutor.scenario import PAPER_CURRENT, paper_initial_state
from snaketutor.solvers import BACKENDS, NLPMultipliers
from snaketutor.studies.obstacles import PAPER_FIELD

CURRENT = np.array(PAPER_CURRENT)


@pytest.fixture(scope="module")
def shape():
    return ShapeMPC(Sinusoid(), horizon=0.5, solver="ipopt", jit=False, tol=1e-10)


@pytest.fixture(scope="module")
def shape_obstacles():
    return ShapeMPC(Sinusoid(), horizon=0.5, solver="ipopt", jit=False, obstacles=PAPER_FIELD)


def test_the_shape_ocp_describes_11_to_13(shape):
    ocp = shape.ocp
    n, M = shape.n_links, shape.steps
    assert (ocp.nx, ocp.nu, ocp.M, ocp.dt) == (n + 2, n + 2, M, shape.settings.dt)
    assert [p.name for p in ocp.parameters] == ["current"]
    assert [(g.name, g.kind, g.stages[0], g.stages[-1]) for g in ocp.groups] == [
        ("joint_limits", "state", 1, M), ("rate_limits", "input", 0, M - 1)]
    assert ocp.group("joint_limits").rows(ocp.nu) == n - 1
    assert ocp.capabilities.names() == ("linear_exact_dynamics", "eliminable_inputs",
                                        "least_squares")
    d = ocp.describe()
    assert d["groups"][0]["equation"] == "(11c)" and d["data"]["path"] == "y - sin(x)"
    with pytest.raises(KeyError, match="no constraint group 'obstacles'"):
        ocp.group("obstacles")


def test_obstacles_add_a_group_and_a_parameter(shape_obstacles):
    ocp = shape_obstacles.ocp
    assert [p.name for p in ocp.parameters] == ["current", "tightening"]
    g = ocp.group("obstacles")
    assert g.kind == "interval" and g.parameters == ("tightening",) and not g.linear
    np.testing.assert_array_equal(ocp.parameter_vector(current=CURRENT), [-0.2, 0.1, 0.0])
    assert ocp.parameter_slice("tightening") == slice(2, 3)
    with pytest.raises(ValueError, match="'current'"):
        ocp.parameter_vector(tightening=0.1)
    with pytest.raises(KeyError, match="no parameters"):
        ocp.parameter_vector(current=CURRENT, wind=1.0)


def test_each_stage_lays_out_its_dynamics_first(shape_obstacles):
    """fatrop's rule, and the one order of every transcription: per stage the dynamics' rows,
    then (stage 0) the initial state, then the groups in declaration order."""
    for bounds_in_g in (False, True):
        nlp = Transcription(shape_obstacles.ocp, bounds_in_g=bounds_in_g)
        order = []
        for name, r in nlp.rows.items():
            if r.where == "g":
                order += [(int(idx[0]), name, j) for j, idx in zip(r.stages, r.index,
                                                                      strict=True)]
        order.sort()
        per_stage = {}
        for _, name, j in order:
            per_stage.setdefault(j, []).append(name)
        M = shape_obstacles.steps
        assert per_stage[0][:2] == [DYNAMICS, INITIAL_STATE]
        for j in range(1, M):
            assert per_stage[j][0] == DYNAMICS
            assert per_stage[j][1:3] == ["joint_limits", "obstacles"]
        assert per_stage[M] == ["joint_limits"]
        assert ("rate_limits" in nlp.rows and nlp.rows["rate_limits"].where
                == ("g" if bounds_in_g else "x"))
        # every row of g belongs to exactly one group
        everything = np.sort(np.concatenate([r.all for r in nlp.rows.values()
                                             if r.where == "g"]))
        np.testing.assert_array_equal(everything, np.arange(nlp.nlp["g"].shape[0]))


def test_pack_unpack_and_the_shifted_duals(shape):
    nlp = transcribe(shape.ocp)
    rng = np.random.default_rng(0)
    xs, us = rng.standard_normal((shape.steps + 1, 8)), rng.standard_normal((shape.steps, 8))
    back = nlp.unpack(nlp.pack(xs, us))
    np.testing.assert_array_equal(back[0], xs)
    np.testing.assert_array_equal(back[1], us)
    lam_g = rng.standard_normal(nlp.lbg.size)
    lam_x = rng.standard_normal(nlp.lbx.size)
    new_g, new_x = nlp.shift_dual(lam_g, lam_x)
    joint = nlp.rows["joint_limits"].index
    for a, b in zip(joint[:-1], joint[1:], strict=True):
        np.testing.assert_array_equal(new_g[a], lam_g[b])
    np.testing.assert_array_equal(new_g[joint[-1]], lam_g[joint[-1]])     # the last repeated
    init = nlp.rows[INITIAL_STATE].index[0]
    np.testing.assert_array_equal(new_g[init], lam_g[init])               # kept
    _, u_back = nlp.unpack(new_x)
    np.testing.assert_array_equal(u_back[:-1], nlp.unpack(lam_x)[1][1:])


def test_multipliers_are_read_by_group(shape):
    plan = shape.solve(paper_initial_state(), current=CURRENT)
    m = plan.multipliers
    assert isinstance(m, NLPMultipliers)
    lo, hi = m.lower("rate_limits"), m.upper("rate_limits")
    assert lo.shape == hi.shape == (shape.steps, 8) and (lo >= 0).all() and (hi >= 0).all()
    report = shape.constraint_report(plan)
    active = {(j, name) for j, name in report.active_inputs}
    names = [f"u_{x}" for x in ("px", "py")] + [f"u_theta{i}" for i in range(1, 7)]
    for j in range(shape.steps):
        for i, name in enumerate(names):
            pushed = max(lo[j, i], hi[j, i]) > 1e-6
            assert pushed <= ((j, name) in active), (j, name)     # only active limits push
    with pytest.raises(ValueError, match="^name must name a constraint group: no constraint "
                                         "group 'walls'"):
        m.lower("walls")


def test_the_structured_solvers_read_the_same_groups(shape):
    ipm = ShapeMPC(Sinusoid(), horizon=0.5, solver="ipm", jit=False, tol=1e-10)
    q0 = paper_initial_state()
    ref = shape.solve(q0, current=CURRENT)
    ipm.solve(q0, current=CURRENT)                     # the cold solve (ipopt's)
    q1 = ref.q[1]
    a, b = ipm.solve(q1, current=CURRENT), shape.solve(q1, current=CURRENT)
    assert a.status.solver == "ipm"
    for name in ("joint_limits", "rate_limits"):
        for side in ("lower", "upper"):
            np.testing.assert_allclose(getattr(a.multipliers, side)(name),
                                       getattr(b.multipliers, side)(name), atol=1e-5)


def _toy(**changes):
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 2), ca.SX.sym("p", 1)
    fields = dict(name="a toy", nx=2, nu=2, M=3, dt=0.1,
                  parameters=(Parameter("wind", 1, "[m/s]"),),
                  dynamics=ca.Function("F", [x, u, p], [x + 0.1 * u]),
                  stage_cost=ca.Function("L", [x, u, p], [ca.sumsqr(u)]),
                  terminal_cost=ca.Function("E", [x], [ca.sumsqr(x)]))
    fields.update(changes)
    return StageOCP(**fields)


def test_a_stage_ocp_checks_what_it_claims():
    x, x1, p = ca.SX.sym("x", 2), ca.SX.sym("x1", 2), ca.SX.sym("p", 1)
    _toy().check()
    with pytest.raises(ValueError, match="not affine"):
        sq = ca.Function("F", [x, ca.SX.sym("u", 2), p], [x * x])
        _toy(dynamics=sq, capabilities=Capabilities(linear_exact_dynamics=True)).check()
    with pytest.raises(ValueError, match="needs the residual forms"):
        _toy(capabilities=Capabilities(least_squares=True)).check()
    with pytest.raises(ValueError, match="unique"):
        g = ConstraintGroup("dynamics", "input", range(3), -1.0, 1.0)
        _toy(groups=(g,))
    with pytest.raises(ValueError, match="reads parameter blocks"):
        f = ca.Function("c", [x, x1, p], [ca.sumsqr(x1 - x)])
        _toy(groups=(ConstraintGroup("gap", "interval", range(3), 0.0, 1.0, f,
                                     parameters=("tide",)),))
    with pytest.raises(ValueError, match="stages outside"):
        _toy(groups=(ConstraintGroup("rates", "input", range(4), -1.0, 1.0),))
    with pytest.raises(ValueError, match="needs a function"):
        ConstraintGroup("walls", "state", range(1, 3), 0.0, 1.0)
    with pytest.raises(ValueError, match="kind must be"):
        ConstraintGroup("walls", "stage", range(1, 3), 0.0, 1.0)


def test_a_toy_problem_is_solved_by_every_backend_that_takes_it():
    """The layer is generic: a double integrator (nx = nu = 2) with an input bound, solved by
    ipopt, fatrop and sqp from its own StageOCP (no snake robot anywhere)."""
    from snaketutor.solvers import SolveRequest, SolverOptions
    ocp = _toy(groups=(ConstraintGroup("u_box", "input", range(3), -0.5, 0.5, linear=True),))
    x0 = np.array([1.0, -1.0])
    request = SolveRequest(x0, np.zeros(1), np.tile(x0, (4, 1)), np.zeros((3, 2)), None,
                           (np.tile(x0, (4, 1)), np.zeros((3, 2))))
    plans = []
    for name in ("ipopt", "fatrop", "sqp"):
        backend = BACKENDS.build(name, ocp, SolverOptions(tol=1e-10))
        sol = backend.solve(request)
        assert sol.status.success, name
        plans.append(sol.u)
        assert np.abs(sol.u).max() <= 0.5 + 1e-8
    np.testing.assert_allclose(plans[1], plans[0], atol=1e-7)
    np.testing.assert_allclose(plans[2], plans[0], atol=1e-7)
    # minimising sum |u|^2 dt + |x_3|^2 from (1, -1) drives towards zero at the bound
    assert np.all(np.abs(plans[0][0]) > 0.4)
    with pytest.raises(ValueError, match="needs eliminable_inputs"):
        BACKENDS.build("ipm", ocp, SolverOptions())
