"""The bad-input audit: every public callable of the package and every flag of the command
line, fed every kind of bad input, one argument at a time.

The public API is enumerated, not listed: every name in each module's ``__all__`` (functions,
classes and the public methods of those classes), every subcommand and flag of the argument
parser. Every parameter gets a valid example (its default, or an entry of :data:`SPECS` by
name); the other arguments keep theirs while one is replaced by a bad value of each kind that
fits it (:func:`kinds_for`). Each case runs under a time bound and a memory bound and ends in
one outcome class:

``clear``
    a TypeError or ValueError whose message names the parameter (or the flag), before any
    deep library code sees the value;
``valid``
    accepted, with a finite result, for a kind that may be valid (a negative coordinate, an
    empty batch, a huge but finite number), or listed in :data:`EXCEPTIONS` with a reason;
``deep``
    any other exception, or a TypeError/ValueError that does not name the parameter or that
    comes from deep inside (numpy's "inhomogeneous shape", CasADi's messages, ...);
``garbage``
    accepted although the kind can never be valid (a bool for a number, nan, a string for a
    number, a class for an instance, a callable of the wrong arity, ...), or a result that is
    not finite, or a numpy warning (overflow, invalid value) on the way;
``hang``
    longer than :data:`TIME_BOUND` seconds, or more than :data:`MEMORY_BOUND` bytes.

Run it as a script for the counts by class (and ``--show CLASS`` for the cases of one)::

    .venv/bin/python tests/bad_input_audit.py [--show deep] [--only MODULE_PREFIX]
"""

from __future__ import annotations

import _thread
import contextlib
import functools
import importlib
import inspect
import io
import math
import numbers
import pkgutil
import re
import resource
import threading
import time
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import snaketutor
from snaketutor.book.exercises import ExerciseError

TIME_BOUND = 60.0
"""[s] a case that runs longer is a hang. A valid case of the obstacle explorer's static runs
(closed loops for a grid of radii) took 20 s on a 2-core machine shared by four processes; the
bound is three times that, still far below any unbounded work."""

MEMORY_BOUND = 3 * 2 ** 30
"""[bytes] the address space a case may add to the process (larger: a hang, unbounded)."""

OUTCOMES = ("clear", "valid", "deep", "garbage", "hang")

#: messages that come from deep inside numpy, CasADi or Python, not from a check of ours
DEEP_TEXT = re.compile(
    r"inhomogeneous|broadcast together|could not convert|unsupported operand|object of type|"
    r"not subscriptable|has no attribute|Error in Function|only length-1 arrays|"
    r"truth value of an array|casadi/core|\.cpp:|SWIG|\(\) takes \d+ positional argument|"
    r"missing \d+ required positional|unexpected keyword|"
    r"not iterable|can't multiply|cannot be interpreted as an integer|unhashable|"
    r"invalid literal|must be real number, not|argument must be|Wrong number or type|"
    r"index \d+ is out of bounds|out of range|too many indices|not supported between|"
    r"setting an array element|zero-size array|buffer|ufunc", re.IGNORECASE)


# ----------------------------------------------------------------------------- valid examples
@dataclass(frozen=True)
class Spec:
    """A parameter's valid example and what kind of value it is.

    ``value`` makes a fresh valid value; ``category`` overrides the category read from it
    (``"real"``, ``"int"``, ``"array"``, ``"text"``, ``"callable"``, ``"object"``, ``"flag"``,
    ``"any"``); ``arity`` is the number of positional arguments a callable is called with;
    ``none_ok`` says None is accepted (then None is not fed as a bad value); ``aliases`` are
    other words a message may name the parameter by (``"expression"`` for a typed potential).
    """

    value: Callable
    category: str | None = None
    arity: int | None = None
    none_ok: bool = False
    aliases: tuple = ()


def _mod(name: str):
    """A module by its dotted name (a package may hand on a function of the same name)."""
    return importlib.import_module(name)


def _cached(make):
    return functools.cache(make)


@_cached
def _mpc():
    from snaketutor.mpc import ShapeMPC
    from snaketutor.paths import Sinusoid

    return ShapeMPC(Sinusoid(), horizon=0.3, jit=False)


@_cached
def _obstacle_mpc():
    from snaketutor.mpc import ShapeMPC
    from snaketutor.paths import Sinusoid

    return ShapeMPC(Sinusoid(), horizon=0.3, jit=False, obstacles=_field())


def _field():
    from snaketutor.obstacles import Disc

    return (Disc((1.0, 1.2), 0.2),)


@_cached
def _result():
    from snaketutor.simulation import simulate

    return simulate(_mpc(), duration=1.0)


@_cached
def _kalman_result():
    from snaketutor.simulation import simulate

    return simulate(_mpc(), duration=1.0, estimate="kalman", measurement_noise=0.01)


@_cached
def _dynamic_result():
    from snaketutor.simulation import simulate

    return simulate(_mpc(), duration=0.5, plant="dynamic")


@_cached
def _obstacle_result():
    from snaketutor.simulation import simulate

    return simulate(_obstacle_mpc(), duration=1.0)


@_cached
def _plan():
    from snaketutor.scenario import paper_initial_state

    mpc = _mpc()
    mpc.reset()
    return mpc.solve(paper_initial_state(6), (-0.2, 0.1))


def _solved_mpc():
    from snaketutor.scenario import paper_initial_state

    mpc = _mpc()
    mpc.solve(paper_initial_state(6), (-0.2, 0.1))
    return mpc


@_cached
def _obstacle_plan():
    from snaketutor.scenario import paper_initial_state

    mpc = _obstacle_mpc()
    mpc.reset()
    return mpc.solve(paper_initial_state(6), (-0.2, 0.1))


@_cached
def _table1_rows():
    from snaketutor.studies.table1 import table1

    return table1(cases=["T0.2"], duration=0.3, keep_results=True)


def _axes():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt.figure().add_subplot()


def _path():
    from snaketutor.paths import Sinusoid

    return Sinusoid()


def _q():
    return np.r_[-1.0, -1.0, np.zeros(6)]


def _progress(done, total):
    return None


SPECS: dict[str, Spec] = {
    # the robot and the path
    "q": Spec(_q),
    "q0": Spec(_q),
    "qdot": Spec(lambda: np.zeros(8)),
    "qddot": Spec(lambda: np.zeros(8)),
    "qdot0": Spec(lambda: np.zeros(8), none_ok=True),
    "u": Spec(lambda: np.zeros(8)),
    "theta": Spec(lambda: np.zeros(6)),
    "n_links": Spec(lambda: 6),
    "n": Spec(lambda: 3),
    "l": Spec(lambda: 0.2),
    "half_length": Spec(lambda: 0.2),
    "path": Spec(_path),
    "x": Spec(lambda: 0.3),
    "y": Spec(lambda: -0.2),
    "xi0": Spec(lambda: (-1.0, -1.0)),
    "k": Spec(lambda: 2.7),
    "h": Spec(lambda: -1),
    "current": Spec(lambda: (-0.2, 0.1)),
    "window": Spec(lambda: (-2.0, 2.0, -2.0, 2.0)),
    "start": Spec(lambda: (-1.0, -1.0)),
    "dt": Spec(lambda: 0.1),
    "duration": Spec(lambda: 1.0),
    "t": Spec(lambda: 0.5),
    "alpha": Spec(lambda: 0.3),
    "expr": Spec(lambda: _mod("sympy").Symbol("y", real=True)
                 - _mod("sympy").sin(_mod("sympy").Symbol("x", real=True)),
                 category="object"),
    "text": Spec(lambda: "y - sin(x)", aliases=("expression",)),
    "spec": Spec(lambda: "sinusoid", aliases=("expression", "path")),
    "slope": Spec(lambda: 0.5),
    "radius": Spec(lambda: 1.0),
    "center": Spec(lambda: (1.0, 0.5)),
    # the controller and the loop
    "mpc": Spec(_mpc),
    "settings": Spec(lambda: _mpc().settings),
    "plan": Spec(_plan, none_ok=True),
    "obstacles": Spec(_field),
    "progress": Spec(lambda: _progress, arity=2, none_ok=True),
    "result": Spec(_result),
    "ax": Spec(_axes, none_ok=True),
    "figsize": Spec(lambda: (6.0, 4.0), none_ok=True),
    "seed": Spec(lambda: 0),
    "steps": Spec(lambda: 2),
    "measurement": Spec(_q),
    "errors": Spec(lambda: np.ones((3, 4))),
    "covariances": Spec(lambda: np.tile(np.eye(4), (3, 1, 1))),
    "measurement_std": Spec(lambda: 0.01),
    "process_std": Spec(lambda: 0.2),
    "r": Spec(lambda: 1.0),
    "scalar_steady_gain.q": Spec(lambda: 1.0),
    "dim": Spec(lambda: 4),
    "filename": Spec(lambda: "no-such-file.json"),
    "name": Spec(lambda: "x"),
    "n_links_of.name": Spec(lambda: "q"),
    "title": Spec(lambda: "a title", none_ok=True),
    "label": Spec(lambda: "a label", none_ok=True),
    "times": Spec(lambda: (0.2, 0.5), none_ok=True),
    "margin": Spec(lambda: 0.05, none_ok=True),
    "uid": Spec(lambda: "uid1", none_ok=True),
    "done": Spec(lambda: 3),
    "total": Spec(lambda: 10),
    "elapsed": Spec(lambda: 1.0, none_ok=True),
    "stream": Spec(lambda: io.StringIO(), none_ok=True),
}
"""Valid examples by parameter name: one meaning per name across the package (N = 6 links,
l = 0.2 m, the paper's sinusoid); the defaults of a signature serve where they are not None."""


@_cached
def _steps():
    from snaketutor.dynamics import SnakeDynamics
    from snaketutor.plants import DynamicPlant

    plant = DynamicPlant(SnakeDynamics(), 0.1, (-0.2, 0.1))
    plant.reset(_q())
    out = []
    for _ in range(3):
        plant.step(np.r_[0.1, 0.0, np.zeros(6)])
        out.append(plant.last_step)
    return out


@_cached
def _gap_rows():
    from snaketutor.studies.dynamics import dynamic_gap

    return {"k": dynamic_gap("k", (2.7,), duration=0.5, settle=0.2)}


@_cached
def _profiles():
    from snaketutor.profiling import profile_solves

    return [profile_solves(_mpc(), steps=2)]


@_cached
def _sweep():
    from snaketutor.studies.realtime import horizon_sweep

    return horizon_sweep(("ipm",), (0.2, 0.3), steps=2)


@_cached
def _sampling_cases():
    from snaketutor.studies.sampling import sampling_study

    return sampling_study(((0.2, 0.1),), duration=0.3, jit=False)


@_cached
def _sensitivity():
    from snaketutor.studies.sensitivity import SENSITIVITY_VARIANTS, sensitivity

    return sensitivity(duration=0.3, durations=(0.4,), variants=SENSITIVITY_VARIANTS[:1],
                       transient=0.1, horizon=0.3)


@_cached
def _bench_rows():
    from snaketutor.studies.realtime import compare_backends

    return compare_backends(["ipm"], steps=2, horizon=0.3)


def _sympy_x():
    from snaketutor.expressions import x

    return x


_SVG = "<svg xmlns='http://www.w3.org/2000/svg' width='10' height='10'></svg>"


@_cached
def _measured_result():
    from snaketutor.simulation import simulate

    return simulate(_mpc(), duration=1.0, obstacles=_field())


def _reading0():
    from snaketutor.studies.readings import READING_GRID

    return READING_GRID[0]


def _right_mass_matrix(q, m, J, l):
    from snaketutor.dynamics import SnakeDynamics

    return SnakeDynamics(len(q) - 2, l, mass=m, inertia=J, fluid=False).mass_matrix(q)


def _right_lyapunov_rate(x, y, k):
    from snaketutor.guidance import lyapunov_rate

    return lyapunov_rate(_path(), x, y, k)


def _right_rk4(f, q, u, dt):
    from snaketutor.model import rk4_step

    return rk4_step(f, q, u, dt)


def _right_distance(a, b, c):
    from snaketutor.obstacles import segment_distance_squared

    (ax, ay), (bx, by), (cx, cy) = a, b, c
    length = (bx - ax) ** 2 + (by - ay) ** 2
    return math.sqrt(segment_distance_squared(ax, ay, bx, by, cx, cy, max(length, 1e-300)))


def _plans_y():
    return np.zeros((4, 4))


def _motion():
    return np.vstack([_q(), _q() + 0.05, _q() + 0.1])


SPECS.update({
    # motions between samples (obstacles)
    "qa": Spec(_q),
    "qb": Spec(lambda: _q() + 0.1),
    "interval_clearances.q": Spec(_motion),
    "motion_clearance.q": Spec(_motion),
    "obstacle_metrics.q": Spec(_motion),
    "obstacle_metrics.ticks": Spec(lambda: [np.vstack([a, 0.5 * (a + b), b]) for a, b
                                            in zip(_motion()[:-1], _motion()[1:], strict=True)],
                                   none_ok=True),
    "ShapeMPC.solve.covariance": Spec(lambda: 1e-4 * np.eye(4), none_ok=True),
    "ShapeMPC.obstacle_tightening.covariance": Spec(lambda: 1e-4 * np.eye(4), none_ok=True),
    # the OCP layer and its back-ends
    "shape_ocp.path": Spec(_path),
    "shape_ocp.settings": Spec(lambda: _mpc().settings, category="object"),
    "problem": Spec(lambda: _mpc().ocp, category="object"),
    "options": Spec(lambda: _mpc().settings.solver_options, category="object"),
    "Registry.check.problem": Spec(lambda: _mpc().ocp, category="object", none_ok=True),
    "Registry.names.converged": Spec(lambda: True, category="flag", none_ok=True),
    "Registry.names.obstacles": Spec(lambda: True, category="flag", none_ok=True),
    "Registry.names.compiles": Spec(lambda: True, category="flag", none_ok=True),
    "BandedOCP.ocp": Spec(lambda: _mpc().ocp, category="object"),
    "limit_multipliers.ocp": Spec(lambda: _mpc().backend.view, category="object"),
    "limit_multipliers.multipliers": Spec(lambda: _plan().multipliers, category="object"),
    "ipopt_succeeded.code": Spec(lambda: "Solve_Succeeded"),
    # simulation and its metrics
    "SimulationResult.load.filename": Spec(lambda: "no-such-file.npz"),
    "SimulationResult.save.filename": Spec(lambda: "/nonexistent-folder/run.npz"),
    "closed_loop_metrics.link_errors": Spec(lambda: np.zeros((3, 6))),
    "closed_loop_metrics.joint_angles": Spec(lambda: np.zeros((3, 5))),
    "closed_loop_metrics.u": Spec(lambda: np.zeros((2, 8))),
    "closed_loop_metrics.solve_times": Spec(lambda: np.full(2, 0.01)),
    "closed_loop_metrics.joint_limit": Spec(lambda: 0.4),
    "closed_loop_metrics.input_limits": Spec(lambda: np.ones(8)),
    "dynamic_metrics.forces": Spec(lambda: np.ones((2, 3, 8))),
    "dynamic_metrics.tracking_errors": Spec(lambda: np.zeros((2, 8))),
    "dynamic_metrics.max_tracking_errors": Spec(lambda: np.zeros((2, 8))),
    "dynamic_metrics.saturated": Spec(lambda: np.zeros(2)),
    "dynamic_metrics.limits": Spec(lambda: np.ones(8), none_ok=True),
    "simulate.limits": Spec(lambda: _mod("snaketutor.limits").Limits(),
                            none_ok=True),
    "simulate.estimate": Spec(lambda: "known", aliases=("estimate",)),
    "simulate.plant": Spec(lambda: "kinematic"),
    # the MPC
    "MPCSettings.Q": Spec(lambda: (1.0,) * 5 + (15.0,), none_ok=True),
    "MPCSettings.F": Spec(lambda: (1.0,) * 5 + (15.0,), none_ok=True),
    "MPCSettings.R": Spec(lambda: (0.01, 0.01) + (0.5,) * 6, none_ok=True),
    "ShapeMPC.jit": Spec(lambda: False, none_ok=True),
    "ShapeMPC.limits": Spec(lambda: _mod("snaketutor.limits").Limits(),
                            none_ok=True),
    "ShapeMPC.horizon": Spec(lambda: 0.3),
    "ShapeMPC.settings_for.settings": Spec(lambda: {}),
    "ShapeMPC.constraint_report.q0": Spec(_q, none_ok=True),
    "ShapeMPC.obstacle_multipliers.plan": Spec(_obstacle_plan),
    "ShapeMPC.cost_terms.plan": Spec(_plan),
    "ShapeMPC.constraint_report.plan": Spec(_plan),
    "ShapeMPC.initial_guess.current": Spec(lambda: np.array([-0.2, 0.1])),
    "ShapeMPC.shifted_guess.current": Spec(lambda: np.array([-0.2, 0.1])),
    # currents, estimators, the filter
    "t_step": Spec(lambda: 1.0),
    "RandomWalkCurrent.limits": Spec(lambda: _mod("snaketutor.limits").Limits(),
                                     none_ok=True),
    "load_obstacles.limits": Spec(lambda: _mod("snaketutor.limits").Limits(),
                                  none_ok=True),
    "check_current_profile.name": Spec(lambda: "current"),
    "evaluate_current.name": Spec(lambda: "current"),
    "parse_current_step.text": Spec(lambda: "6:0.25,-0.2", aliases=("current-step",)),
    "evaluate_current.current": Spec(lambda: _mod("snaketutor.currents")
                                     .StepCurrent(1.0)),
    "is_time_varying.current": Spec(lambda: (-0.2, 0.1), category="any"),
    "current_samples.t": Spec(lambda: np.linspace(0.0, 1.0, 3)),
    "check_covariance.P": Spec(lambda: np.eye(4)),
    "check_covariance.name": Spec(lambda: "P"),
    "KalmanCurrent.current": Spec(lambda: None, category="any"),
    "KalmanCurrent.measurement_std": Spec(lambda: 0.01, none_ok=True),
    "KalmanCurrent.applied.u": Spec(lambda: np.zeros(8)),
    "make_estimator.name": Spec(lambda: "known", aliases=("estimate",)),
    "UnknownCurrent.current": Spec(lambda: (-0.2, 0.1)),
    "filter_step_response.measurement_std": Spec(lambda: 0.01, none_ok=True),
    "filter_step_response.current": Spec(lambda: None, category="any"),
    # dynamics
    "mass": Spec(lambda: 1.0, none_ok=True),
    "inertia": Spec(lambda: 0.01, none_ok=True),
    "added_mass": Spec(lambda: 0.5, none_ok=True),
    "added_inertia": Spec(lambda: 0.005, none_ok=True),
    "linear_drag": Spec(lambda: (1.0, 2.0), none_ok=True),
    "quadratic_drag": Spec(lambda: (1.0, 2.0), none_ok=True),
    "rotational_drag": Spec(lambda: (0.01, 0.001), none_ok=True),
    "link_fluid_forces.theta": Spec(lambda: np.zeros(6)),
    "link_fluid_forces.link_velocity": Spec(lambda: np.zeros((2, 6))),
    "link_fluid_forces.link_acceleration": Spec(lambda: np.zeros((2, 6))),
    "link_fluid_forces.theta_dot": Spec(lambda: np.zeros(6)),
    "link_fluid_forces.added_mass": Spec(lambda: 0.5),
    "link_fluid_forces.linear_drag": Spec(lambda: (1.0, 2.0)),
    "link_fluid_forces.quadratic_drag": Spec(lambda: (1.0, 2.0)),
    "forces": Spec(lambda: np.zeros(8)),
    "model": Spec(lambda: _mod("snaketutor.dynamics").SnakeDynamics()),
    "robot": Spec(lambda: _mod("snaketutor.dynamics").SnakeDynamics()),
    "DynamicPlant.controller": Spec(lambda: None, none_ok=True, category="any"),
    "DynamicPlant.reset.qdot0": Spec(lambda: np.zeros(8), none_ok=True),
    "KinematicPlant.true_current.t": Spec(lambda: 0.5, none_ok=True),
    # the loop
    "ClosedLoop.controller": Spec(_mpc),
    "ClosedLoop.plant": Spec(lambda: _mod("snaketutor.plants")
                             .KinematicPlant(6, 0.1, (-0.2, 0.1))),
    "ClosedLoop.estimator": Spec(lambda: _mod("snaketutor.estimators")
                                 .KnownCurrent((-0.2, 0.1))),
    "ClosedLoop.failures": Spec(lambda: (_mod("snaketutor.mpc").MPCSolveError,),
                                category="any"),
    "ClosedLoop.run.observers": Spec(lambda: (lambda sample: None,), category="any"),
    "input_after_failure.last_plan": Spec(_plan, none_ok=True),
    "since": Spec(lambda: 1),
    "input_after_failure.nu": Spec(lambda: 8),
    "MPCPlan.input_at.k": Spec(lambda: 1),
    "MPCPlan.state_at.j": Spec(lambda: 1),
    "run_lockstep.loops": Spec(lambda: [_loop()]),
    "run_lockstep.observers": Spec(lambda: (), category="any"),
    # the model
    "rk4_step.f": Spec(lambda: _mod("snaketutor.model").kinematic_model, arity=2),
    "simulate_open_loop.inputs": Spec(lambda: np.zeros((3, 8))),
    # obstacles
    "segment_distance_squared.ax": Spec(lambda: 0.0),
    "ay": Spec(lambda: 0.0), "bx": Spec(lambda: 1.0), "by": Spec(lambda: 0.0),
    "cx": Spec(lambda: 0.5), "cy": Spec(lambda: 1.0), "length_squared": Spec(lambda: 1.0),
    "check_obstacles.name": Spec(lambda: "obstacles"),
    "check_start_clear.name": Spec(lambda: "q0"),
    "obstacles_from_json.text": Spec(lambda: '[{"center": [1, 1], "radius": 0.2}]',
                                     aliases=("obstacles",)),
    "KinematicPlant.step.plan": Spec(lambda: None, category="any"),
    "reset.q0": Spec(_q, none_ok=True),
    "obstacles_from_json.source": Spec(lambda: "obstacles"),
    # paths
    "Path.name": Spec(lambda: "a path", none_ok=True),
    "Path.from_expression.name": Spec(lambda: "a path", none_ok=True),
    "Path.from_expression.text": Spec(lambda: "y - sin(x)", aliases=("expression",)),
    "Circle.center": Spec(lambda: (0.0, 0.0)),
    "distance_to_path.x": Spec(lambda: 0.3),
    # studies
    "table1.cases": Spec(lambda: ["T0.2"], none_ok=True),
    "table1.duration": Spec(lambda: 0.2),
    "table1.keep_results": Spec(lambda: False),
    "check_settings.settings": Spec(lambda: {"horizon": 0.5}),
    "check_settings.forbidden": Spec(lambda: ("horizon",), category="any"),
    "sensitivity.duration": Spec(lambda: 0.2),
    "sensitivity.durations": Spec(lambda: (0.3,)),
    "sensitivity.variants": Spec(lambda: _mod("snaketutor.studies.sensitivity")
                                 .SENSITIVITY_VARIANTS[:1]),
    "sensitivity.transient": Spec(lambda: 0.1),
    "sensitivity.horizon": Spec(lambda: 0.2),
    "current_penalty.variants": Spec(lambda: _mod("snaketutor.studies.sensitivity")
                                     .PENALTY_VARIANTS[:1]),
    "current_penalty.duration": Spec(lambda: 0.2),
    "current_penalty.horizon": Spec(lambda: 0.2),
    "penalty_ratio.known_error": Spec(lambda: 0.01),
    "Variant.group": Spec(lambda: "l"), "Variant.label": Spec(lambda: "l = 0.1 m"),
    "Variant.settings": Spec(lambda: {"half_length": 0.1}, category="object"),
    "penalty_ratio.offset": Spec(lambda: 0.002),
    "estimation_runs.profiles": Spec(lambda: ("constant",)),
    "estimation_runs.noises": Spec(lambda: (0.0,)),
    "estimation_runs.estimates": Spec(lambda: ("known",)),
    "estimation_runs.duration": Spec(lambda: 0.3),
    "estimation_runs.after": Spec(lambda: 0.1),
    "estimation_runs.mpc": Spec(_mpc, none_ok=True),
    "monte_carlo.estimates": Spec(lambda: ("known",)),
    "monte_carlo.seeds": Spec(lambda: (0,)),
    "monte_carlo.duration": Spec(lambda: 0.3),
    "monte_carlo.after": Spec(lambda: 0.1),
    "monte_carlo.mpc": Spec(_mpc, none_ok=True),
    "gap_closure.unknown": Spec(lambda: 0.02), "gap_closure.known": Spec(lambda: 0.01),
    "gap_closure.estimated": Spec(lambda: 0.012),
    "estimate_error.result": Spec(_kalman_result),
    "estimate_error.after": Spec(lambda: 0.2),
    "nees_runs.results": Spec(lambda: [_kalman_result()]),
    "rise_time.t": Spec(lambda: np.linspace(0.0, 2.0, 21)),
    "rise_time.estimates": Spec(lambda: np.c_[np.linspace(-0.2, 0.25, 21), np.zeros(21)]),
    "rise_time.truth": Spec(lambda: np.c_[np.full(21, 0.25), np.zeros(21)]),
    "rise_time.t_step": Spec(lambda: 0.5),
    "random_walk_profile.seed": Spec(lambda: 0),
    "dynamic_gap.parameter": Spec(lambda: "k"),
    "dynamic_gap.values": Spec(lambda: (2.7,)),
    "dynamic_gap.duration": Spec(lambda: 0.3),
    "dynamic_gap.settle": Spec(lambda: 0.1),
    "holds.row": Spec(lambda: _gap_rows()["k"][0]),
    "late_metrics.result": Spec(_dynamic_result),
    "late_metrics.after": Spec(lambda: 0.2),
    "run_variants.field": Spec(_field),
    "run_variants.duration": Spec(lambda: 0.2),
    "run_variants.variants": Spec(lambda: {"shape MPC": {}}, none_ok=True, category="object"),
    "comparison_rows.results": Spec(lambda: {"shape MPC": _obstacle_result()}),
    "head_advance.result": Spec(_result),
    "obstacles.compare_backends.steps": Spec(lambda: 2),
    "obstacles.compare_backends.field": Spec(_field),
    "corridor_field.path": Spec(_path, none_ok=True),
    "window.t_end": Spec(lambda: 0.8, none_ok=True),
    "error_definitions.path": Spec(_path, none_ok=True),
    "error_definitions.transient": Spec(lambda: 0.2),
    "error_definitions.distance": Spec(lambda: False),
    "reading_values.distances": Spec(lambda: None, none_ok=True, category="any"),
    "reading_values.readings": Spec(lambda: _mod("snaketutor.studies.readings").READING_GRID[:2]),
    "Reading.signal": Spec(lambda: "phi"), "Reading.form": Spec(lambda: "abs"),
    "Reading.order": Spec(lambda: "pointwise"),
    "Reading.value.signal": Spec(lambda: np.ones((3, 6))),
    "Reading.value.t": Spec(lambda: np.array([0.0, 0.1, 0.2])),
    "score_readings.values": Spec(lambda: {c: {_reading0().key: 0.01 * (i + 1)} for i, c in
                                           enumerate(("T0.2", "known", "stochastic",
                                                      "unknown"))}, category="object"),
    "score_readings.readings": Spec(lambda: (_reading0(),)),
    "score_readings.paper": Spec(lambda: None, none_ok=True, category="any"),
    "realtime.compare_backends.variants": Spec(lambda: ["ipm"]),
    "realtime.compare_backends.steps": Spec(lambda: 2),
    "realtime.compare_backends.horizon": Spec(lambda: 0.2),
    "realtime.compare_backends.path": Spec(_path, none_ok=True),
    "compare_controllers.controllers": Spec(lambda: [("ipm", _mpc(), 0.0)], category="object"),
    "compare_controllers.steps": Spec(lambda: 2),
    "solve_time_stats.times_s": Spec(lambda: np.array([0.01, 0.02, 0.015])),
    "horizon_sweep.solvers": Spec(lambda: ("ipm",)),
    "horizon_sweep.horizons": Spec(lambda: (0.2,)),
    "horizon_sweep.steps": Spec(lambda: 2),
    "ladder.rows": Spec(_bench_rows), "error_spread.rows": Spec(_bench_rows),
    "error_spread.variants": Spec(lambda: None, none_ok=True, category="any"),
    "converged_variants.rows": Spec(_bench_rows),
    "build_time.jit": Spec(lambda: False, none_ok=True),
    "build_time.path": Spec(_path, none_ok=True),
    "HorizonSweep.series.variant": Spec(lambda: "ipm"),
    "on_grid.result": Spec(_result),
    "sampling_study.cases": Spec(lambda: ((0.2, 0.1),)),
    "sampling_study.duration": Spec(lambda: 0.2),
    "sampling_study.jit": Spec(lambda: False, none_ok=True),
    "link_speed_bounds.current": Spec(lambda: (-0.2, 0.1)),
    "average_error_lower_bound.path": Spec(_path, none_ok=True),
    "average_error_lower_bound.gradient_bound": Spec(lambda: 2.0, none_ok=True),
    "average_error_lower_bound.duration": Spec(lambda: 1.0),
    # tables
    "rows": Spec(_table1_rows),
    "write_table1_csv.file": Spec(lambda: "table1.csv"),
    "html_table.records": Spec(lambda: [{"a": 1.0, "b": "x"}]),
    "html_table.columns": Spec(lambda: ["a", "b"], none_ok=True, category="any"),
    "html_table.formats": Spec(lambda: {"a": "{:.2f}"}, none_ok=True, category="any"),
    # progress
    "TextProgress.stream": Spec(lambda: io.StringIO(), none_ok=True),
    # symbolic
    "LyapunovDerivation.in_xy.expr": Spec(_sympy_x, category="object"),
    # figures
    "results": Spec(lambda: [_result()]),
    "titles": Spec(lambda: ["a run"], none_ok=True),
    "label_rows.anchors": Spec(lambda: [(0.0, 0.0), (0.5, 0.0)]),
    "label_rows.widths": Spec(lambda: [1.0, 1.0]),
    "label_rows.height": Spec(lambda: 0.5),
    "velocity_step_figure.steps": Spec(_steps),
    "velocity_step_figure.limit": Spec(lambda: 50.0, none_ok=True),
    "kinematic": Spec(_result, none_ok=True), "dynamic": Spec(_dynamic_result, none_ok=True),
    "kinematic_vs_dynamic_figure.kinematic": Spec(_result),
    "kinematic_vs_dynamic_figure.dynamic": Spec(_dynamic_result),
    "dynamic_gap_figure.studies": Spec(_gap_rows),
    "current_estimate_figure.results": Spec(lambda: [_kalman_result()]),
    "current_estimate_figure.labels": Spec(lambda: ["kalman"]),
    "current_estimate_figure.after": Spec(lambda: 0.5, none_ok=True),
    "drift_figure.result": Spec(_kalman_result),
    "current_estimate_svg.result": Spec(_kalman_result),
    "step_response_figure.t": Spec(lambda: np.linspace(0.0, 1.0, 11)),
    "step_response_figure.estimates": Spec(lambda: {"a": np.zeros((11, 2))},
                                           category="object"),
    "step_response_figure.truth": Spec(lambda: np.zeros((11, 2))),
    "step_response_figure.stds": Spec(lambda: {"a": np.ones((11, 2))}, none_ok=True,
                                      category="object"),
    "nees_figure.t": Spec(lambda: np.linspace(0.0, 1.0, 11)),
    "nees_figure.nees_by_label": Spec(lambda: {"a": np.full(11, 4.0)}, category="object"),
    "nees_figure.bounds": Spec(lambda: (2.0, 6.0)),
    "monte_carlo_figure.errors": Spec(lambda: {"known": np.array([0.01, 0.02])},
                                      category="object"),
    "estimation_static_explorer.runs": Spec(lambda: {(0.0, 0.2, "constant"): _kalman_result()},
                                            category="object"),
    "estimation_static_explorer.noises": Spec(lambda: (0.0,)),
    "estimation_static_explorer.process_stds": Spec(lambda: (0.2,)),
    "estimation_static_explorer.profiles": Spec(lambda: ("constant",)),
    "estimation_static_explorer.profile_labels": Spec(lambda: {"constant": "constant"},
                                                      none_ok=True, category="object"),
    "points": Spec(lambda: np.array([[-1.0, -1.0], [1.0, 0.5]])),
    "draw_guidance_decomposition.levels": Spec(lambda: (-1.0, 1.0), none_ok=True),
    "draw_guidance_decomposition.arrow_scale": Spec(lambda: 0.3, none_ok=True),
    "draw_guidance_decomposition.annotate": Spec(lambda: 0, none_ok=True),
    "ax_plane": Spec(_axes), "ax_error": Spec(_axes), "ax_y": Spec(_axes), "ax_u": Spec(_axes),
    "ax_value": Spec(_axes), "ax_lam": Spec(_axes),
    "draw_guidance_case.duration": Spec(lambda: 0.5),
    "draw_guidance_case.dt": Spec(lambda: 0.05),
    "guidance_grid.cases": Spec(lambda: [{"path": _path(), "k": 2.7, "h": -1,
                                          "start": (-1.0, -1.0)}], none_ok=True,
                                category="object"),
    "guidance_grid.duration": Spec(lambda: 0.5),
    "guidance_grid.dt": Spec(lambda: 0.05),
    "draw_receding_horizon.plans_y": Spec(_plans_y),
    "draw_receding_horizon.plans_u": Spec(lambda: np.zeros((4, 3))),
    "draw_receding_horizon.y_target": Spec(lambda: 0.5, none_ok=True),
    "draw_receding_horizon.u_limit": Spec(lambda: 1.0, none_ok=True),
    "draw_sparsity.pattern": Spec(lambda: np.eye(4)),
    "draw_limit_multipliers.t": Spec(lambda: np.linspace(0.0, 1.0, 5)),
    "draw_limit_multipliers.value": Spec(lambda: np.zeros(5)),
    "draw_limit_multipliers.limit": Spec(lambda: 1.0),
    "draw_limit_multipliers.lam_upper": Spec(lambda: np.zeros(5)),
    "draw_limit_multipliers.lam_lower": Spec(lambda: np.zeros(5)),
    "q_plan": Spec(lambda: np.tile(_q(), (4, 1))),
    "u_plan": Spec(lambda: np.zeros((3, 8))),
    "draw_discs.margin": Spec(lambda: 0.05, none_ok=True),
    "corridor_snapshots.results": Spec(lambda: {"shape MPC": _obstacle_result()},
                                       category="object"),
    "corridor_snapshots.times": Spec(lambda: (0.2, 0.5)),
    "clearance_over_time.results": Spec(lambda: {"shape MPC": _obstacle_result()},
                                        category="object"),
    "multiplier_map.t": Spec(lambda: np.linspace(0.0, 0.2, 3)),
    "multiplier_map.multipliers": Spec(lambda: np.zeros((3, 1, 6))),
    "multiplier_map.obstacle_names": Spec(lambda: ["a disc"], none_ok=True),
    "obstacle_static_explorer.cases": Spec(lambda: [({"x": 1.3, "gap": 0.1, "radius": 0.25,
                                                      "margin": 0.02}, _obstacle_result(),
                                                     _measured_result())], category="object"),
    "draw_plan_signals.axes": Spec(lambda: [_axes(), _axes(), _axes()], category="object"),
    "draw_plan_signals.t": Spec(lambda: np.linspace(0.0, 0.3, 4)),
    "draw_plan_signals.q": Spec(lambda: np.tile(_q(), (4, 1))),
    "draw_plan_signals.u": Spec(lambda: np.zeros((3, 8))),
    "joint_limit": Spec(lambda: 0.4), "angular_rate_limit": Spec(lambda: 0.7),
    "linear_rate_limit": Spec(lambda: 1.0),
    "profile_figure.profiles": Spec(_profiles),
    "ladder_figure.recorded": Spec(lambda: _mod("snaketutor.studies.realtime")
                                   .ladder(_bench_rows())),
    "ladder_figure.live": Spec(lambda: None, none_ok=True, category="any"),
    "hessian_structure_figure.hessian": Spec(lambda: np.eye(4)),
    "hessian_structure_figure.band": Spec(lambda: np.vstack([np.ones(4), np.zeros(4)])),
    "hessian_structure_figure.kd": Spec(lambda: 1),
    "horizon_sweep_figure.sweep": Spec(_sweep),
    "horizon_sweep_figure.paper": Spec(lambda: None, none_ok=True, category="any"),
    "sampling_figure.cases": Spec(_sampling_cases),
    "sensitivity_figure.study": Spec(_sensitivity),
    "table1_figure.rows": Spec(_table1_rows),
    "wave_configuration.amplitude": Spec(lambda: 0.3),
    "robot_gallery.configurations": Spec(lambda: {"straight": _q()}, category="object"),
    "draw_corridor.centre_xy": Spec(lambda: np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.5]])),
    "draw_corridor.half_width": Spec(lambda: 0.3),
    "draw_rigid_body.centre": Spec(lambda: (0.0, 0.0)),
    "draw_rigid_body.heading": Spec(lambda: 0.3),
    "draw_rigid_body.length": Spec(lambda: 2.4),
    "Control.name": Spec(lambda: "k"), "Control.label": Spec(lambda: "gain k"),
    "Control.values": Spec(lambda: (1.0, 2.0)),
    "Control.value_labels": Spec(lambda: ("one", "two"), none_ok=True),
    "Control.default": Spec(lambda: 1.0, none_ok=True, category="any"),
    "Control.index.value": Spec(lambda: 1.0, category="any"),
    "StaticView.images": Spec(lambda: (_SVG,), category="object"),
    "StaticView.alts": Spec(lambda: ("an image",), category="object"),
    "static_explorer.cases": Spec(lambda: None, none_ok=True, category="any"),
    "static_explorer.controls": Spec(lambda: [_mod("snaketutor.book.toolkit.explorer").Control(
                                                  "k", "gain k", (1.0, 2.0))],
                                     category="object"),
    "static_explorer.render": Spec(lambda: (lambda k: (_SVG, "an image")), category="callable"),
    "xi": Spec(lambda: np.array([[-1.0, -1.0], [-0.5, -0.6], [0.0, -0.1]])),
    "guidance_error_svg.t": Spec(lambda: np.array([0.0, 0.1, 0.2])),
    "closed_loop_errors_svg.ylim": Spec(lambda: (0.0, 1.0), none_ok=True),
    "guidance_static_explorer.paths": Spec(lambda: {"sinusoid": _path()}, none_ok=True,
                                           category="object"),
    "guidance_static_explorer.k": Spec(lambda: (2.7,)),
    "guidance_static_explorer.h": Spec(lambda: (-1,)),
    "guidance_static_explorer.starts": Spec(lambda: [(-1.0, -1.0)], none_ok=True),
    "guidance_static_explorer.duration": Spec(lambda: 0.5),
    "guidance_static_explorer.dt": Spec(lambda: 0.05),
    "closed_loop_static_explorer.results": Spec(lambda: [_result()]),
    "closed_loop_static_explorer.controls": Spec(lambda: ("horizon",)),
    "kinematics_grid.amplitudes_deg": Spec(lambda: (10.0, 20.0)),
    "kinematics_static_explorer.n_links": Spec(lambda: (3, 6)),
    "guidance_window.aspect": Spec(lambda: 4 / 3, none_ok=True),
    "kinematics_static_explorer.half_length": Spec(lambda: (0.2,)),
    "fontsize": Spec(lambda: 10.0), "zorder": Spec(lambda: 1.0),
    **{name: Spec(lambda: "a label", none_ok=True) for name in (
        "y_label", "u_label", "value_label", "lam_label", "recorded_label", "live_label")},
    "draw_limit_multipliers.steps": Spec(lambda: False),
    # widgets
    "render_into.out": Spec(lambda: _mod("ipywidgets").Output()),
    "render_into.draw": Spec(lambda: (lambda: None), category="callable", arity=0),
    "render_into.alt": Spec(lambda: "a figure", none_ok=True),
    "live_output.draw": Spec(lambda: (lambda k: None), category="callable", arity=1),
    "live_output.controls": Spec(lambda: {"k": _mod("ipywidgets").FloatSlider(value=1.0)},
                                 category="object"),
    "live_output.alt": Spec(lambda: "a figure", none_ok=True),
    "closed_loop_explorer.initial": Spec(_result, none_ok=True),
    "closed_loop_explorer.duration": Spec(lambda: 5.0),
    "dynamic_explorer.duration": Spec(lambda: 5.0),
    "obstacle_explorer.duration": Spec(lambda: 6.0),
    "guidance_explorer.duration": Spec(lambda: 3.0),
    "obstacle_explorer.initial": Spec(lambda: None, none_ok=True, category="any"),
    "closed_loop_static_runs.horizons": Spec(lambda: (0.2,)),
    "closed_loop_static_runs.w_N": Spec(lambda: (1.0,)),
    "closed_loop_static_runs.estimates": Spec(lambda: ("known",)),
    "closed_loop_static_runs.duration": Spec(lambda: 0.2),
    "closed_loop_static_runs.path": Spec(_path, none_ok=True),
    "estimation_static_runs.noises": Spec(lambda: (0.0,)),
    "estimation_static_runs.process_stds": Spec(lambda: (0.2,)),
    "estimation_static_runs.profiles": Spec(lambda: ("constant",)),
    "dynamic_static_runs.bandwidths": Spec(lambda: (5.0,)),
    "dynamic_static_runs.force_scales": Spec(lambda: (1.0,)),
    "dynamic_static_runs.duration": Spec(lambda: 0.2),
    "obstacle_static_runs.x": Spec(lambda: (1.3,)),
    "obstacle_static_runs.gap": Spec(lambda: (0.1,)),
    "obstacle_static_runs.radius": Spec(lambda: (0.25,)),
    "obstacle_static_runs.margin": Spec(lambda: (0.02,)),
    "obstacle_static_runs.duration": Spec(lambda: 0.2),
    # the book's records
    "load_record.name": Spec(lambda: "solvers"),
    # exercises (a student's function is the input)
    "check_mass_matrix.mass_matrix": Spec(lambda: _right_mass_matrix, arity=4,
                                          aliases=("your function", "your mass matrix")),
    "check_scalar_gain.gain": Spec(lambda: _mod("snaketutor.kalman")
                                   .scalar_steady_gain, arity=2, aliases=("your function",)),
    "check_guidance_vector.fn": Spec(lambda: _mod("snaketutor.guidance")
                                     .guidance_vector, aliases=("your function", "your")),
    "check_lyapunov_rate.fn": Spec(lambda: _right_lyapunov_rate,
                                   aliases=("your function", "your")),
    "check_k_matrix.K_or_function": Spec(lambda: _mod("snaketutor.kinematics").k_matrix(6),
                                         category="any"),
    "check_link_positions.fn": Spec(lambda: _mod("snaketutor.kinematics")
                                    .link_positions, arity=2, aliases=("your function",)),
    "check_rk4_step.fn": Spec(lambda: _right_rk4, arity=4, aliases=("your function",)),
    "check_segment_distance.fn": Spec(lambda: _right_distance, arity=3,
                                      aliases=("your function",)),
    "check_filter_tuning.process_std": Spec(lambda: 1.0),
    # the back-ends (built from ShapeMPC's pieces)
    "functions": Spec(lambda: _mpc().functions, category="object"),
    "OptiBackend.expand": Spec(lambda: True),
    "OptiBackend.warm_start": Spec(lambda: True),
    "OptiBackend.name": Spec(lambda: "opti"),
    "Registry.build.name": Spec(lambda: "ipopt", aliases=("solver",)),
    "jit": Spec(lambda: False, none_ok=True),
    "Registry.check.name": Spec(lambda: "ipm", aliases=("solver",)),
    "PlantRegistry.check.name": Spec(lambda: "kinematic", aliases=("plant",)),
    "PlantRegistry.build.name": Spec(lambda: "kinematic", aliases=("plant",)),
    "PlantRegistry.build.current": Spec(lambda: (-0.2, 0.1)),
    "PlantSpec.factory": Spec(lambda: _mod("snaketutor.plants").PLANTS["kinematic"].factory,
                              category="any"),
    "PlantSpec.description": Spec(lambda: "a plant"),
    "PathEntry.name": Spec(lambda: "ellipse"),
    "PathEntry.factory": Spec(lambda: _mod("snaketutor.paths").Sinusoid, category="any"),
    "PathEntry.label": Spec(lambda: "an ellipse"),
    "PathEntry.spec_help": Spec(lambda: "the ellipse (ellipse:a,b)"),
    "PathEntry.arities": Spec(lambda: (0, 2)),
    "PathEntry.example": Spec(lambda: "1,1"),
    "PathRegistry.match.path": Spec(_path),
    "PlantSpec.kinematic": Spec(lambda: True),
    "StepRecorder.plant": Spec(lambda: INSTANCES.get("snaketutor.plants.DynamicPlant")(),
                               category="object"),
    "ColdIpopt.nlp": Spec(lambda: None, none_ok=True, category="any"),
    "check_result.name": Spec(lambda: "result"),
    "check_result.dynamic": Spec(lambda: False),
    # the command line
    "main.argv": Spec(lambda: ["simulate", "--help"], none_ok=True, category="any"),
    "main.stdout": Spec(lambda: io.StringIO(), none_ok=True),
    "main.stderr": Spec(lambda: io.StringIO(), none_ok=True),
    # the limits
    "override.limits": Spec(lambda: _mod("snaketutor.limits").Limits(),
                            none_ok=True),
    "using.limits": Spec(lambda: _mod("snaketutor.limits").Limits(),
                         none_ok=True),
    "limits_from_text.text": Spec(lambda: "max_links=30", aliases=("the limits",)),
    "limits_from_text.source": Spec(lambda: "the limits"),
})


# ----------------------------------------------------------------------------- the targets
@dataclass
class Target:
    """One public callable: ``call(**kwargs)``."""

    name: str
    call: Callable
    signature: inspect.Signature
    skip: str = ""

    @property
    def module(self) -> str:
        return self.name.rsplit(".", 1)[0]


def public_modules() -> list[str]:
    """Every module of the package without a private part in its name."""
    names = ["snaketutor"]
    for info in pkgutil.walk_packages(snaketutor.__path__, "snaketutor."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            names.append(info.name)
    return sorted(names)


def _public_methods(cls):
    for attr, raw in vars(cls).items():
        if attr.startswith("_") or isinstance(raw, property):
            continue
        func = raw.__func__ if isinstance(raw, (classmethod, staticmethod)) else raw
        if inspect.isfunction(func):
            yield attr, raw


def public_targets() -> list[Target]:
    """Every function and class in a module's ``__all__`` (counted in its home module) and
    the public methods of those classes."""
    out = []
    for modname in public_modules():
        module = importlib.import_module(modname)
        for attr in getattr(module, "__all__", []):
            obj = getattr(module, attr)
            if not callable(obj) or getattr(obj, "__module__", None) != modname:
                continue
            qual = f"{modname}.{attr}"
            if inspect.isclass(obj) and issubclass(obj, BaseException):
                continue
            try:
                sig = inspect.signature(obj)
            except (TypeError, ValueError):
                continue
            out.append(Target(qual, obj, sig))
            if inspect.isclass(obj):
                for mname, raw in _public_methods(obj):
                    out.append(_method_target(qual, obj, mname, raw))
    return out


def _method_target(qual, cls, mname, raw):
    func = raw.__func__ if isinstance(raw, (classmethod, staticmethod)) else raw
    sig = inspect.signature(func)
    params = list(sig.parameters.values())
    if not isinstance(raw, staticmethod):
        params = params[1:]
    sig = sig.replace(parameters=params)
    name = f"{qual}.{mname}"
    if isinstance(raw, (classmethod, staticmethod)):
        return Target(name, getattr(cls, mname), sig)

    def call(*args, **kwargs):
        maker = INSTANCES.get(name) or INSTANCES.get(qual)
        if maker is None:
            raise LookupError(f"no example instance of {qual} (add one to INSTANCES)")
        return getattr(maker(), mname)(*args, **kwargs)

    return Target(name, call, sig)


def _kalman():
    from snaketutor.kalman import KalmanCurrent

    kf = KalmanCurrent()
    kf.reset(_q())
    return kf


def _loop():
    from snaketutor.estimators import KnownCurrent
    from snaketutor.loop import ClosedLoop
    from snaketutor.plants import KinematicPlant

    return ClosedLoop(_mpc(), KinematicPlant(6, 0.1, (-0.2, 0.1)), KnownCurrent((-0.2, 0.1)),
                      _q())


def _instances():
    from snaketutor import dynamics, estimators, plants
    from snaketutor.solvers import BACKENDS

    return {
        "snaketutor.solvers.base.Registry": lambda: BACKENDS,
        "snaketutor.paper.PaperValues": lambda: _mod("snaketutor.paper").PAPER,
        "snaketutor.solvers.base.BackendSpec": lambda: BACKENDS["ipm"],
        "snaketutor.plants.PlantRegistry": lambda: plants.PLANTS,
        "snaketutor.path_registry.PathRegistry": lambda: _mod("snaketutor.path_registry").PATHS,
        "snaketutor.solvers.base.Multipliers": lambda: _plan().multipliers,
        "snaketutor.mpc_plans.ConstraintReport": lambda: _mpc().constraint_report(_plan()),
        "snaketutor.book.toolkit.explorer.Control": lambda: _mod(
            "snaketutor.book.toolkit.explorer").Control(
                "k", "gain k", (1.0, 2.0)),
        "snaketutor.studies.readings.Reading": _reading0,
        "snaketutor.studies.realtime.HorizonSweep": _sweep,
        "snaketutor.symbolic.LyapunovDerivation": _cached(
            lambda: _mod("snaketutor.symbolic").derive_lyapunov()),
        "snaketutor.dynamics.SnakeDynamics": _cached(lambda: dynamics.SnakeDynamics()),
        "snaketutor.estimators.KnownCurrent": lambda: estimators.KnownCurrent((-0.2, 0.1)),
        "snaketutor.estimators.StochasticCurrent":
            lambda: estimators.StochasticCurrent((-0.2, 0.1)),
        "snaketutor.estimators.UnknownCurrent": lambda: estimators.UnknownCurrent(),
        "snaketutor.kalman.KalmanCurrent": _kalman,
        "snaketutor.loop.ClosedLoop": _loop,
        "snaketutor.mpc.ShapeMPC": _mpc,
        "snaketutor.mpc_plans.MPCPlan": _plan,
        "snaketutor.mpc.ShapeMPC.obstacle_multipliers": _obstacle_mpc,
        "snaketutor.mpc.ShapeMPC.shifted_guess": _solved_mpc,
        "snaketutor.paths.Path": _path,
        "snaketutor.plants.KinematicPlant": lambda: plants.KinematicPlant(6, 0.1, (-0.2, 0.1)),
        "snaketutor.plants.DynamicPlant": _cached(lambda: plants.DynamicPlant(
            dynamics.SnakeDynamics(), 0.1, (-0.2, 0.1))),
    }


class _LazyInstances(dict):
    def get(self, key, default=None):
        if not self:
            self.update(_instances())
        return super().get(key, default)


INSTANCES = _LazyInstances()
"""Example instances of the classes whose methods are audited."""


# ----------------------------------------------------------------------------- exceptions
RECORD = ("skip: a record the package builds and returns (its fields are what was computed, "
          "read back by the package's own readers such as SimulationResult.load), not an entry "
          "point for input")
PLUMBING = ("skip: the back-ends' per-solve plumbing, called by ShapeMPC.solve with what it "
            "built and checked at its boundary (q and the current); a check here would cost "
            "every solver iteration's time")

EXCEPTIONS: dict[tuple[str, str, str], str] = {
    **{(name, "*", "*"): RECORD for name in (
        "snaketutor.loop.Sample", "snaketutor.mpc_plans.MPCPlan",
        "snaketutor.mpc_plans.ConstraintReport",
        "snaketutor.plants.DynamicStep", "snaketutor.profiling.SolveProfile",
        "snaketutor.results.SimulationResult", "snaketutor.dynamics.FluidParameters",
        "snaketutor.solvers.base.SolveStatus", "snaketutor.solvers.base.SolveRequest",
        "snaketutor.solvers.base.Solution", "snaketutor.solvers.base.NLPMultipliers",
        "snaketutor.solvers.base.LimitMultipliers", "snaketutor.solvers.base.TimingPart",
        "snaketutor.solvers.base.BackendSpec*",
        "snaketutor.solvers.ipm.IPMResult",
        "snaketutor.solvers.nlpsol.StagedNLP*", "snaketutor.studies.dynamics.GapRow",
        "snaketutor.studies.estimation.EstimationRow", "snaketutor.studies.readings.ReadingScore",
        "snaketutor.studies.realtime.HorizonSweep", "snaketutor.studies.sampling.SamplingCase",
        "snaketutor.studies.sensitivity.SensitivityRow",
        "snaketutor.studies.sensitivity.SensitivityStudy",
        "snaketutor.studies.sensitivity.PenaltyRow", "snaketutor.studies.table1.Table1Case",
        "snaketutor.studies.table1.Table1Row",
        "snaketutor.symbolic.ForwardKinematicsDerivation",
        "snaketutor.symbolic.VelocityDerivation", "snaketutor.symbolic.LyapunovDerivation",
        "snaketutor.symbolic.DynamicsDerivation")},
    **{(name, "*", "*"): PLUMBING for name in (
        "snaketutor.solvers.banded.BandedOCP.*", "snaketutor.solvers.base.Backend.solve",
        "snaketutor.solvers.ipm.IpmBackend.solve", "snaketutor.solvers.nlpsol.ColdIpopt.solve",
        "snaketutor.solvers.nlpsol.SQPBackend.solve", "snaketutor.solvers.opti.OptiBackend.solve",
        "snaketutor.solvers.rti.RTIBackend.solve", "snaketutor.solvers.ipm.solve_ipm",
        "snaketutor.solvers.nlpsol.call_nlpsol", "snaketutor.solvers.nlpsol.nlpsol_timings",
        "snaketutor.solvers.nlpsol.ipopt_options", "snaketutor.solvers.nlpsol.warm_ipopt_options",
        "snaketutor.solvers.nlpsol.ipopt_message",
        "snaketutor.solvers.banded.check_linear_dynamics")},
    ("snaketutor.solvers.base.Registry.register*|snaketutor.plants.PlantRegistry.register*|"
     "snaketutor.path_registry.PathRegistry.register*", "*", "*"):
        "skip: registers a back-end, a plant or a path in the process-wide registry (an "
        "extension point for a new solver, plant or path, not for input; a path's fields are "
        "checked by PathEntry, audited itself); feeding it would change every later solve, "
        "run or menu",
    ("snaketutor.loop.Controller*|snaketutor.loop.CovarianceController*|snaketutor.loop.Plan*|"
     "snaketutor.loop.ReferencePlan*|snaketutor.loop.Estimator*|snaketutor.plants.TrackingPlant*",
     "*", "*"): "skip: a protocol, not an implementation",
    ("snaketutor.ocp.problem.*", "*", "*"):
        "skip: a problem's definition (StageOCP, its groups and parameter blocks), built by "
        "shape_ocp or by a new problem's author and verified as a whole by its own checks "
        "and StageOCP.check() (tests/test_ocp.py), not argument by argument",
    ("snaketutor.ocp.transcription.*", "*", "*"):
        "skip: the back-ends' plumbing: the one walk over the horizon and the transcription "
        "of a checked StageOCP, with the per-solve packing and duals it hands on",
    ("snaketutor.solvers.banded.Kernels*", "*", "*"): PLUMBING,
    ("snaketutor.solvers.banded.BlockLayout*", "*", "*"): PLUMBING,
    ("snaketutor.solvers.base.Staged*", "*", "*"): PLUMBING,
    ("snaketutor.solvers.timing.*", "*", "*"):
        "skip: the timers the back-ends wrap their kernels with (profiling plumbing, built "
        "by the package; tested with the profiles in tests/test_backends.py)",
    ("snaketutor.solvers.options.*", "*", "*"):
        "skip: the declarations the back-ends compose SolverOptions from (Option and its "
        "checks); SolverOptions itself is audited",
    ("snaketutor.book.toolkit.explorer.StaticView", "alts", "string"):
        "a single alt text for a single image (documented: str or a sequence of them)",
    ("snaketutor.solvers.base.Backend", "*", "*"):
        "skip: an abstract base class (never instantiated); every back-end built on it is "
        "audited",
    ("snaketutor.book.draw.fields.guidance_window", "points", "nan"):
        "non-finite points are ignored (documented)",
    ("snaketutor.book.draw.fields.guidance_window", "points", "inf"):
        "non-finite points are ignored (documented)",
    ("snaketutor.book.mpc_intro.draw_sparsity", "pattern", "bool"):
        "a boolean array of the structural nonzeros (documented)",
    ("*", "obstacles", "none"):
        "None means no obstacles (check_obstacles documents it): an empty field",
    ("*", "jit_cache", "*"):
        "skip: the JIT cache's folder is checked and tested with the cache itself "
        "(tests/test_jit_cache.py)",
    ("snaketutor.results.SimulationResult.*", "*", "*"):
        "skip: result files are checked and tested with their writing and reading "
        "(tests/test_simulation.py)",
    ("snaketutor.simulation.closed_loop_metrics", "solve_times", "nan"):
        "nan is the solve time of a failed solve (documented)",
    ("snaketutor.studies.realtime.solve_time_stats", "times_s", "nan"):
        "nan is the solve time of a failed solve (documented: left out)",
    ("snaketutor.studies.realtime.solve_time_stats", "times_s", "empty"):
        "no solve succeeded: every statistic is nan (documented)",
    ("snaketutor.solvers.base.Registry.check", "what", "unknown"):
        "what is the word the message calls the value by; any text is one",
    ("cli table1 --csv", "*", "*"):
        "skip: where the output files go is checked and tested with the writing of result "
        "files (tests/test_cli.py)",
    ("cli simulate --jit-cache", "*", "*"):
        "skip: the JIT cache's folder is checked and tested with the cache itself "
        "(tests/test_jit_cache.py)",
}
"""(target pattern, parameter, kind) -> why that bad-looking input is valid or not audited
('*' matches anything; a target pattern may end in '*', and may list several patterns
separated by '|'; a reason starting with "skip:" means the case is not run)."""


def exception_for(target: str, param: str, kind: str) -> str:
    for (patterns, p, k), why in EXCEPTIONS.items():
        if any(t == "*" or t == target or (t.endswith("*") and target.startswith(t[:-1]))
               for t in patterns.split("|")) and p in ("*", param) and k in ("*", kind):
            return why
    return ""


# ----------------------------------------------------------------------------- bad values
@dataclass(frozen=True)
class Kind:
    """A kind of bad value: ``strict`` kinds can never be valid (they must be refused)."""

    name: str
    make: Callable
    strict: bool


def _ragged(valid):
    arr = np.asarray(valid, dtype=float)
    row = arr.reshape(-1).tolist() or [0.0]
    return [row, row[:-1] or [0.0, 0.0]]


def _wrong_shape(valid):
    arr = np.asarray(valid, dtype=float)
    if arr.ndim == 0:
        return [float(arr), float(arr)]
    return np.concatenate([arr, arr[..., :1]], axis=-1)


def _with_entry(valid, value):
    arr = np.array(valid, dtype=complex if isinstance(value, complex) else float)
    if arr.size == 0:
        return np.array([value])
    arr.reshape(-1)[0] = value
    return arr


def _wrong_arity(arity):
    if arity == 0:
        return lambda a, b, c, d: None
    names = ", ".join(f"a{i}" for i in range(arity + 1))
    return eval(f"lambda {names}: None")  # noqa: S307 -- a callable of arity + 1 arguments


class _Opaque:
    """An object of no type the package knows."""

    def __repr__(self):
        return "<opaque>"


def kinds_for(category: str, valid, spec: Spec | None, default) -> list[Kind]:
    """The bad values that fit a parameter of ``category`` whose valid example is ``valid``."""
    none_ok = default is None or (spec is not None and spec.none_ok)
    if category in ("flag", "any"):
        return []     # a flag takes any value with a truth value (Python's convention)
    out = []
    if not none_ok and category != "any":
        out.append(Kind("none", lambda: None, True))
    if category == "real":
        out += [Kind("bool", lambda: True, True), Kind("nan", lambda: math.nan, True),
                Kind("inf", lambda: math.inf, True), Kind("complex", lambda: 1 + 1j, True),
                Kind("string", lambda: "1.0", True), Kind("wrong type", _Opaque, True),
                Kind("wrong shape", lambda: [1.0, 2.0], False),
                Kind("negative", lambda: -abs(float(valid)) - 1.0, False),
                Kind("zero", lambda: 0.0, False), Kind("huge", lambda: 1e300, False)]
    elif category == "int":
        out += [Kind("bool", lambda: True, True), Kind("float", lambda: 1.5, True),
                Kind("nan", lambda: math.nan, True), Kind("string", lambda: "1", True),
                Kind("complex", lambda: 1 + 1j, True), Kind("wrong type", _Opaque, True),
                Kind("negative", lambda: -abs(int(valid)) - 1, False),
                Kind("zero", lambda: 0, False), Kind("huge", lambda: 10 ** 15, False)]
    elif category == "array":
        out += [Kind("ragged", lambda: _ragged(valid), True),
                Kind("string", lambda: "abc", True),
                Kind("complex", lambda: _with_entry(valid, 1 + 1j), True),
                Kind("nan", lambda: _with_entry(valid, math.nan), True),
                Kind("inf", lambda: _with_entry(valid, math.inf), True),
                Kind("bool", lambda: np.ones(np.shape(valid), dtype=bool).tolist(), True),
                Kind("wrong type", _Opaque, True),
                Kind("empty", lambda: [], False),
                Kind("wrong shape", lambda: _wrong_shape(valid), False),
                Kind("scalar", lambda: 0.5, False),
                Kind("huge", lambda: _with_entry(valid, 1e300), False)]
    elif category == "text":
        out += [Kind("number", lambda: 3, True), Kind("wrong type", _Opaque, True),
                Kind("empty", lambda: "", False), Kind("unknown", lambda: "no-such-thing", False)]
    elif category == "callable":
        out += [Kind("not callable", lambda: 3, True), Kind("wrong type", _Opaque, True)]
        if spec is not None and spec.arity is not None:
            out.append(Kind("wrong arity", lambda: _wrong_arity(spec.arity), True))
    elif category == "object":
        cls = type(valid)
        out += [Kind("number", lambda: 3, True), Kind("string", lambda: "abc", True),
                Kind("wrong type", _Opaque, True)]
        if cls.__module__.startswith("snaketutor"):
            out.append(Kind("class", lambda: cls, True))
    return out


def category_of(valid) -> str:
    if isinstance(valid, bool):
        return "flag"
    if isinstance(valid, numbers.Integral):
        return "int"
    if isinstance(valid, numbers.Real):
        return "real"
    if isinstance(valid, str):
        return "text"
    if inspect.isfunction(valid) or inspect.isbuiltin(valid) or inspect.ismethod(valid):
        return "callable"
    if isinstance(valid, (list, tuple, np.ndarray)):
        try:
            arr = np.asarray(valid)
        except ValueError:
            return "object"
        if arr.dtype.kind in "fiu" and arr.size:
            return "array"
    return "object"


# ----------------------------------------------------------------------------- one case
@dataclass
class Case:
    target: str
    param: str
    kind: str
    outcome: str = ""
    detail: str = ""


class _TimeUp(BaseException):
    pass


@contextlib.contextmanager
def bounded(seconds: float = TIME_BOUND, memory: int = MEMORY_BOUND):
    """Run a block under a time bound (a watchdog thread interrupts the main thread: raises
    :class:`_TimeUp`) and an address-space bound (MemoryError beyond it)."""
    fired, done = threading.Event(), threading.Event()

    def fire():                       # again and again: a library may swallow one interrupt
        if not done.wait(seconds):
            fired.set()
            while not done.wait(0.5):
                _thread.interrupt_main()
            return

    timer = threading.Thread(target=fire, daemon=True)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    used = _address_space()
    limit = used + memory
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    timer.start()
    try:
        try:
            yield
        finally:
            done.set()
            timer.join()
            resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
            if fired.is_set():
                with contextlib.suppress(KeyboardInterrupt):
                    time.sleep(0.01)   # the interrupt, if it is still on its way
    except KeyboardInterrupt:
        if fired.is_set():
            raise _TimeUp from None
        raise


def _address_space() -> int:
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[0])
    return pages * resource.getpagesize()


def names(message: str, names_: tuple[str, ...]) -> bool:
    return any(re.search(rf"(?<![A-Za-z0-9_]){re.escape(n)}(?![A-Za-z0-9_])", message)
               for n in names_)


def _finite(value, depth=0) -> bool:
    """Whether a result holds only finite numbers (as far as it can be seen cheaply)."""
    if depth > 3:
        return True
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, numbers.Number):
        return bool(np.all(np.isfinite(value))) if not isinstance(value, complex) else False
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.all(np.isfinite(value)))
    if isinstance(value, (list, tuple)) and len(value) < 1000:
        return all(_finite(v, depth + 1) for v in value)
    if isinstance(value, dict) and len(value) < 1000:
        return all(_finite(v, depth + 1) for v in value.values())
    return True


NUMPY_WARNING = re.compile(r"overflow|invalid value|divide by zero|ComplexWarning|"
                           r"casting complex", re.IGNORECASE)


ISOLATE = False
"""Run every case in a forked child that is killed at the time bound (the audit script's
``--isolate``): slower, but a case whose library swallows the interrupt cannot run on."""


def classify(call: Callable[[], object], param_names: tuple[str, ...], strict: bool,
             exception: str = "", judge: Callable | None = None) -> tuple[str, str]:
    """Run ``call`` bounded; its outcome class and a few words of detail (``judge`` maps a
    returned value to them instead, e.g. a command line's exit code and messages)."""
    if ISOLATE:
        return _isolated(call, param_names, strict, exception, judge)
    start = time.perf_counter()
    outcome, detail = _classify(call, param_names, strict, exception, judge)
    if time.perf_counter() - start > TIME_BOUND:
        return "hang", f"took {time.perf_counter() - start:.0f} s ({outcome}: {detail[:80]})"
    return outcome, detail


def _isolated(call, param_names, strict, exception, judge):
    import json
    import os
    import select
    import signal

    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:                                              # the child: run, report, leave
        os.close(read)
        try:
            outcome = _classify(call, param_names, strict, exception, judge)
        except BaseException as exc:  # noqa: BLE001 -- whatever escaped is the finding
            outcome = ("deep", f"{type(exc).__name__}: {exc}"[:160])
        os.write(write, json.dumps(outcome).encode())
        os._exit(0)
    os.close(write)
    ready, _, _ = select.select([read], [], [], TIME_BOUND + 5.0)
    if not ready:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        os.close(read)
        return "hang", f"longer than {TIME_BOUND:g} s (killed)"
    chunks = []
    while chunk := os.read(read, 65536):
        chunks.append(chunk)
    os.close(read)
    os.waitpid(pid, 0)
    try:
        return tuple(json.loads(b"".join(chunks)))
    except ValueError:
        return "deep", "the case's process died without a word"


def _classify(call, param_names, strict, exception="", judge=None):
    import matplotlib.pyplot as plt

    try:
        with warnings.catch_warnings(record=True) as caught, bounded():
            warnings.simplefilter("always")
            value = call()
    except _TimeUp:
        return "hang", f"longer than {TIME_BOUND:g} s"
    except MemoryError:
        return "hang", f"more than {MEMORY_BOUND / 2 ** 30:g} GiB"
    except FileNotFoundError as exc:       # the documented error of a missing file, named
        return "clear", str(exc)[:160]
    except (TypeError, ValueError, ExerciseError) as exc:   # an exercise's answer in words
        msg = str(exc)
        if names(msg, param_names) and not DEEP_TEXT.search(msg):
            return "clear", msg.splitlines()[0][:160] if msg else ""
        return "deep", f"{type(exc).__name__}: {msg.splitlines()[0][:160] if msg else ''}"
    except Exception as exc:  # noqa: BLE001 -- every other exception is a finding
        msg = str(exc).splitlines()[0][:160] if str(exc) else ""
        return "deep", f"{type(exc).__name__}: {msg}"
    finally:
        plt.close("all")
    noisy = [w for w in caught if NUMPY_WARNING.search(str(w.message))
             or issubclass(w.category, np.exceptions.ComplexWarning)]
    if exception:
        return "valid", exception
    if judge is not None:
        return judge(value)
    if strict:
        return "garbage", f"accepted, returned {_short(value)}"
    if noisy:
        return "garbage", f"numpy warned: {str(noisy[0].message)[:100]}"
    if not _finite(value):
        return "garbage", f"returned non-finite {_short(value)}"
    return "valid", "accepted"


def _short(value) -> str:
    text = repr(value)
    return text if len(text) < 80 else text[:77] + "..."


def spec_for(target: Target, param: inspect.Parameter) -> Spec | None:
    """The most specific entry of :data:`SPECS`: ``module.func.param``, ``func.param``
    (``Class.method.param``, ``method.param``, ...), then ``param``."""
    parts = target.name.split(".")
    for i in range(len(parts)):
        key = ".".join(parts[i:] + [param.name])
        if key in SPECS:
            return SPECS[key]
    return SPECS.get(param.name)


@dataclass
class Plan:
    """How to call one target: a valid example of every parameter, and what each is."""

    target: Target
    params: list
    valid: dict
    specs: dict
    given: set
    missing: list
    skip: str = ""

    def category(self, param) -> str:
        spec = self.specs[param.name]
        if spec is not None and spec.category:
            return spec.category
        maker = self.valid[param.name]
        return category_of(maker() if maker is not None else None)

    def names(self, param) -> tuple[str, ...]:
        spec = self.specs[param.name]
        return (param.name, *(spec.aliases if spec else ()))

    def call_with(self, param, make_value):
        """A call of the target with ``param`` set to ``make_value()`` and the others valid."""
        def call():
            args, kwargs = [], {}
            for q in self.params:
                if q.name != param.name and q.name not in self.given and q.kind is not \
                        q.POSITIONAL_ONLY and q.default is not q.empty:
                    continue                             # its own default, untouched
                value = make_value() if q.name == param.name else self.valid[q.name]()
                if q.kind is q.POSITIONAL_ONLY:
                    args.append(value)
                else:
                    kwargs[q.name] = value
            return self.target.call(*args, **kwargs)
        return call


def plan_for(target: Target) -> Plan:
    """The valid examples of a target's parameters (from :data:`SPECS` or their defaults)."""
    params = [p for p in target.signature.parameters.values()
              if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    whole = exception_for(target.name, "*", "*")       # an entry for every parameter and kind
    plan = Plan(target, params, {}, {}, set(), [], whole if whole.startswith("skip:") else "")
    for p in params:
        spec = spec_for(target, p)
        plan.specs[p.name] = spec
        if exception_for(target.name, p.name, "*").startswith("skip:"):
            plan.valid[p.name] = _default_maker(target, p) if p.default is not p.empty else None
        elif spec is not None:
            plan.valid[p.name] = spec.value
            plan.given.add(p.name)
        elif p.default is not p.empty and p.default is not None:
            plan.valid[p.name] = _default_maker(target, p)
        else:
            plan.missing.append(p.name)
    return plan


def target_cases(target: Target) -> list[Case]:
    """Every case of one target, run."""
    plan = plan_for(target)
    if plan.skip:
        return [Case(target.name, "*", "*", "valid", plan.skip)]
    if plan.missing:
        return [Case(target.name, m, "-", "deep",
                     "no valid example: add one to SPECS") for m in plan.missing]
    cases = []
    for p in plan.params:
        skip = exception_for(target.name, p.name, "*")
        if skip.startswith("skip:"):
            cases.append(Case(target.name, p.name, "*", "valid", skip))
            continue
        example = plan.valid[p.name]()
        for kind in kinds_for(plan.category(p), example, plan.specs[p.name], p.default):
            why = exception_for(target.name, p.name, kind.name)
            if why.startswith("skip:"):
                cases.append(Case(target.name, p.name, kind.name, "valid", why))
                continue
            outcome, detail = classify(plan.call_with(p, kind.make), plan.names(p),
                                       kind.strict, why)
            cases.append(Case(target.name, p.name, kind.name, outcome, detail))
    return cases


def _default_maker(target: Target, param: inspect.Parameter):
    """A maker of a parameter's default: a copy, or a dataclass field's factory's value."""
    default = param.default
    if type(default).__name__ == "_HAS_DEFAULT_FACTORY_CLASS":
        cls = target.call if inspect.isclass(target.call) else None
        field_ = {f.name: f for f in _mod("dataclasses").fields(cls)}[param.name]
        return field_.default_factory
    return functools.partial(_copy, default)


def _copy(value):
    try:
        return _mod("copy").deepcopy(value)
    except Exception:  # noqa: BLE001 -- an object that cannot be copied is handed on as it is
        return value


# ----------------------------------------------------------------------------- the CLI
#: the cheap run every flag's case starts from (a flag under test replaces its own entry)
CLI_BASE = {
    "simulate": {"--quiet": None, "--horizon": "0.2", "--duration": "0.2", "--jit": "off"},
    "table1": {"--quiet": None, "--cases": "T0.2", "--duration": "0.2"},
}


def cli_flags():
    """(subcommand, action) of every flag that takes a value, read from the parser itself."""
    from snaketutor.cli import build_parser

    parser = build_parser()
    for sub_name, sub in parser.subcommands.items():
        for action in sub._actions:
            if action.option_strings and action.nargs != 0:
                yield sub_name, action


def cli_kinds(action) -> list[tuple[str, list[str], bool]]:
    """(kind, the flag's value words, strict) for one flag, from its type and choices."""
    kind_of = getattr(action.type, "__name__", "")
    if action.choices is not None:
        return [("unknown choice", ["nonsense"], True), ("empty", [""], True)]
    if action.nargs == 2:
        return [("nan", ["nan", "0"], True), ("string", ["abc", "0"], True),
                ("huge", ["1e300", "0"], False), ("negative", ["-5", "5"], False)]
    if kind_of in ("_float", "float"):
        return [("nan", ["nan"], True), ("inf", ["inf"], True), ("string", ["abc"], True),
                ("empty", [""], True), ("huge", ["1e300"], False),
                ("negative", ["-1"], False), ("zero", ["0"], False)]
    if kind_of == "int":
        return [("float", ["1.5"], True), ("string", ["abc"], True), ("empty", [""], True),
                ("huge", ["1000000000000000"], False), ("negative", ["-1"], False),
                ("zero", ["0"], False)]
    if kind_of == "_floats":
        return [("string", ["1,abc"], True), ("empty", [""], True), ("nan", ["nan,1"], True),
                ("huge", ["1e300,1"], False), ("negative", ["-1"], False),
                ("wrong length", ["1,2,3,4,5,6,7,8,9"], False)]
    return [("empty", [""], True), ("unknown", ["no-such-thing"], False),
            ("number", ["-1"], False)]


def _cli_argv(sub_name, action, words):
    base = dict(CLI_BASE[sub_name])
    flag = action.option_strings[0]
    base.pop(flag, None)
    argv = [sub_name]
    for f, v in base.items():
        argv += [f] if v is None else [f, v]
    if len(words) == 1 and words[0].startswith("-") or words == [""]:
        return argv + [f"{flag}={words[0]}"]           # argparse reads -1 as a flag otherwise
    return argv + [flag, *words]


def _cli_outcome(code: int, err: str, flag: str, dest: str, strict: bool):
    """The outcome class of one run of the command line."""
    last = err.strip().splitlines()[-1] if err.strip() else ""
    if "Traceback" in err:
        return "deep", last[:160]
    if code == 2:
        if names(err, (flag, dest)) and not DEEP_TEXT.search(last):
            return "clear", last[:160]
        return "deep", f"exit 2 without naming {flag}: {last[:160]}"
    if strict:
        return "garbage", f"accepted (exit {code}): {last[:120]}"
    if code == 1 and "error:" in err:
        return "valid", f"ran, and exit 1 said why: {last[:120]}"
    if code == 0:
        return "valid", "accepted"
    return "deep", f"exit {code}: {last[:160]}"


def cli_flag_cases(sub_name: str, action) -> list[Case]:
    """One flag of one subcommand, fed the bad values of its type (in the current folder: a
    flag that is accepted writes there)."""
    from snaketutor.cli import main

    cases = []
    flag = action.option_strings[0]
    target = f"cli {sub_name} {flag}"
    for kind, words, strict in cli_kinds(action):
        why = exception_for(target, flag, kind)
        if why.startswith("skip:"):
            cases.append(Case(target, flag, kind, "valid", why))
            continue
        argv = _cli_argv(sub_name, action, words)

        def call(argv=argv):
            out, err = io.StringIO(), io.StringIO()
            return main(argv, stdout=out, stderr=err), err.getvalue()

        def judge(value, flag=flag, dest=action.dest, strict=strict):
            return _cli_outcome(value[0], value[1], flag, dest, strict)

        outcome, detail = classify(call, (), False, why, judge)
        cases.append(Case(target, flag, kind, outcome, detail))
    return cases


def cli_cases() -> list[Case]:
    """Every flag of every subcommand, fed the bad values of its type."""
    return [case for sub_name, action in cli_flags() for case in cli_flag_cases(sub_name,
                                                                                 action)]


# ----------------------------------------------------------------------------- the audit
def run_audit(only: str = "", log=None) -> list[Case]:
    """Every case of every target whose name starts with ``only`` (and of the command line),
    run in an empty folder: an accepted file name writes there."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder, contextlib.chdir(folder):
        return _run_audit(only, log)


def _run_audit(only, log):
    cases = []
    for target in public_targets():
        if only and not target.name.startswith(only):
            continue
        start = time.perf_counter()
        done = target_cases(target)
        cases.extend(done)
        if log is not None:
            bad = Counter(c.outcome for c in done if c.outcome not in ("clear", "valid"))
            print(f"{time.perf_counter() - start:6.1f} s {target.name} {dict(bad) or ''}",
                  file=log, flush=True)
    if not only or "cli" in only:
        cases.extend(cli_cases())
    return cases


def _main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="", help="targets whose name starts with this")
    parser.add_argument("--show", action="append", default=[], choices=OUTCOMES)
    parser.add_argument("--log", action="store_true", help="time of each target on stderr")
    parser.add_argument("--isolate", action="store_true",
                        help="every case in a forked process, killed at the time bound")
    args = parser.parse_args(argv)
    global ISOLATE
    ISOLATE = args.isolate
    start = time.perf_counter()
    cases = run_audit(args.only, log=_mod("sys").stderr if args.log else None)
    counts = Counter(c.outcome for c in cases)
    for case in cases:
        if case.outcome in args.show:
            print(f"{case.outcome:8s} {case.target}({case.param}) [{case.kind}] {case.detail}",
                  flush=True)
    print(f"{len(cases)} cases in {time.perf_counter() - start:.0f} s: "
          + ", ".join(f"{k} {counts.get(k, 0)}" for k in OUTCOMES))


if __name__ == "__main__":
    _main()

__all__ = ["OUTCOMES", "SPECS", "EXCEPTIONS", "Case", "Target", "Plan", "public_targets",
           "plan_for", "target_cases", "cli_flags", "cli_flag_cases", "cli_cases", "run_audit",
           "classify", "kinds_for", "bounded"]
