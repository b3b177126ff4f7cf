"""Tests of the underwater snake robot's dynamics, the computed-torque controller and the
dynamic plant (snaketutor.dynamics, snaketutor.plants.DynamicPlant).

Every identity is checked on seeded random configurations, against an independent
formulation where there is one: the kinetic energy from finite differences of (4), the
equations of motion from sympy, the fluid forces in Kelasidi et al.'s published form.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from snaketutor.dynamics import (
    ComputedTorque,
    SnakeDynamics,
    fluid_parameters,
    link_fluid_forces,
)
from snaketutor.kinematics import k_matrix, link_positions, link_velocities
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.plants import MAX_SUBSTEPS, DynamicPlant, DynamicStep
from snaketutor.results import SimulationResult
from snaketutor.scenario import PAPER_CURRENT
from snaketutor.simulation import simulate
from snaketutor.symbolic import derive_equations_of_motion

RNG_SEED = 20240
N = 6


# Built for every test (0.15 s): a robot built once would be built inside the first test
# only, and a change to the derivation would be checked by that test alone (mutation testing
# runs, for a changed function, the tests that called it).
@pytest.fixture
def robot():
    return SnakeDynamics()


@pytest.fixture
def vacuum():
    return SnakeDynamics(fluid=False)


def random_states(count, n=N, seed=RNG_SEED):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-2, 2, (count, 2)), rng.uniform(-np.pi, np.pi, (count, n))])
    qd = np.column_stack([rng.normal(0, 0.5, (count, 2)), rng.normal(0, 1.0, (count, n))])
    return q, qd


# ------------------------------------------------------------------ parameters


def test_the_published_parameters_are_reproduced():
    # Kelasidi et al. (2017)'s link, l = 0.07 m: c_t = 0.2639, c_n = 8.4, mu_n = 0.3958,
    # lambda_1 = 2.2988e-7, lambda_2 = 4.3e-4, lambda_3 = 2.2e-5, m = 0.6597 kg
    p = fluid_parameters(0.07)
    assert p.mass == pytest.approx(0.6597, abs=1e-4)
    assert p.drag == pytest.approx((0.2639, 8.4), abs=1e-4)
    assert p.added_mass == pytest.approx(0.3958, abs=1e-4)
    assert p.added_inertia == pytest.approx(2.2988e-7, rel=1e-3)
    assert p.rotational_drag == pytest.approx((4.3e-4, 2.26e-5), rel=1e-2)


def test_the_defaults_follow_the_link_and_are_readable(robot):
    assert robot.mass == pytest.approx(1000 * np.pi * 0.03 * 0.05 * 0.4)
    assert robot.inertia == pytest.approx(robot.mass * 0.2 ** 2 / 3)
    assert robot.added_mass == pytest.approx(1000 * np.pi * 0.03 ** 2 * 0.4)
    other = SnakeDynamics(n_links=4, half_length=0.1, mass=2.0, inertia=0.01, added_mass=0.5)
    assert (other.mass, other.inertia, other.added_mass) == (2.0, 0.01, 0.5)


@pytest.mark.parametrize("kwargs, name", [
    ({"n_links": 1}, "n_links"), ({"half_length": -0.2}, "half_length"),
    ({"mass": 0.0}, "mass"), ({"inertia": -1.0}, "inertia"),
    ({"added_mass": -0.1}, "added_mass"), ({"added_inertia": float("nan")}, "added_inertia"),
    ({"linear_drag": (1.0,)}, "linear_drag"), ({"quadratic_drag": (1.0, -2.0)}, "quadratic_drag"),
    ({"rotational_drag": "big"}, "rotational_drag"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises((ValueError, TypeError), match=name):
        SnakeDynamics(**kwargs)


def test_bad_states_are_named(robot):
    with pytest.raises(ValueError, match="q must have length"):
        robot.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="forces"):
        robot.accelerations(np.zeros(8), np.zeros(8), np.zeros(3))
    with pytest.raises(ValueError, match="current"):
        robot.accelerations(np.zeros(8), np.zeros(8), np.zeros(8), current=(1.0,))


# ------------------------------------------------------------------ the mass matrix


def test_mass_matrix_is_symmetric_positive_definite(robot):
    q, _ = random_states(25)
    for qi in q:
        for M in (robot.mass_matrix(qi), robot.mass_matrix(qi, include_added=False)):
            np.testing.assert_allclose(M, M.T, atol=1e-12)
            assert np.linalg.eigvalsh(M).min() > 1e-4


def test_half_qdot_M_qdot_is_the_links_kinetic_energy(robot):
    """Against the link velocities from central differences of the positions (4)."""
    q, qd = random_states(25)
    l, eps = robot.half_length, 1e-6
    for qi, qdi in zip(q, qd, strict=True):
        Xp, Yp = link_positions(qi + eps * qdi, l)
        Xm, Ym = link_positions(qi - eps * qdi, l)
        vx, vy = (Xp - Xm) / (2 * eps), (Yp - Ym) / (2 * eps)
        links = 0.5 * robot.mass * (vx ** 2 + vy ** 2).sum() + \
            0.5 * robot.inertia * (qdi[2:] ** 2).sum()
        M = robot.mass_matrix(qi, include_added=False)
        assert 0.5 * qdi @ M @ qdi == pytest.approx(links, rel=1e-7)
        assert robot.kinetic_energy(qi, qdi) == pytest.approx(links, rel=1e-7)


def test_the_centre_of_mass_block_decouples(robot):
    """K 1 = 0: the link centres average to p, so M_rb = blockdiag(N m I_2, M_theta)."""
    np.testing.assert_allclose(k_matrix(N) @ np.ones(N), 0.0, atol=1e-12)
    q, _ = random_states(10)
    for qi in q:
        M = robot.mass_matrix(qi, include_added=False)
        np.testing.assert_allclose(M[:2, :2], N * robot.mass * np.eye(2), atol=1e-12)
        np.testing.assert_allclose(M[:2, 2:], 0.0, atol=1e-12)
        # the added mass couples them: a link pushed sideways drags water along
        assert np.abs(robot.mass_matrix(qi)[:2, 2:]).max() > 1e-3


def test_the_equations_of_motion_match_the_sympy_derivation():
    n = 3
    d = derive_equations_of_motion(n)
    assert d.energy_is_quadratic_form() and d.centre_of_mass_decouples()
    rigid = SnakeDynamics(n_links=n, half_length=0.15, mass=1.3, inertia=0.02, fluid=False)
    m, J, l = d.params
    lhs = sp.lambdify([*d.q, *d.qdot, *d.qddot],
                      d.lhs.subs({m: 1.3, J: 0.02, l: 0.15}), "numpy")
    Msym = sp.lambdify([*d.q], d.M.subs({m: 1.3, J: 0.02, l: 0.15}), "numpy")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        q, qd, qdd = rng.normal(size=(3, n + 2))
        np.testing.assert_allclose(np.asarray(Msym(*q), dtype=float),
                                   rigid.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(np.asarray(lhs(*q, *qd, *qdd), dtype=float).ravel(),
                                   rigid.inverse_dynamics(q, qd, qdd), atol=1e-10)


def test_accelerations_invert_the_inverse_dynamics(robot):
    q, qd = random_states(10)
    rng = np.random.default_rng(1)
    for qi, qdi in zip(q, qd, strict=True):
        tau = rng.normal(0, 5, N + 2)
        qdd = robot.accelerations(qi, qdi, tau, current=PAPER_CURRENT)
        np.testing.assert_allclose(robot.inverse_dynamics(qi, qdi, qdd, PAPER_CURRENT), tau,
                                   atol=1e-9)


# ------------------------------------------------------------------ energy


def test_free_motion_without_fluid_conserves_energy_and_momentum(vacuum):
    q, qd = random_states(3, seed=7)
    for qi, qdi in zip(q, qd, strict=True):
        T0 = vacuum.kinetic_energy(qi, qdi)
        qs, qds = qi, qdi
        energies = []
        for _ in range(40):                                      # 2 s in steps of 0.05 s
            qs, qds = vacuum.step(qs, qds, np.zeros(N + 2), 0.05, substeps=50)
            energies.append(vacuum.kinetic_energy(qs, qds))
        drift = np.abs(np.array(energies) - T0).max() / T0
        assert drift < 1e-8
        np.testing.assert_allclose(qds[:2], qdi[:2], atol=1e-10)    # N m pdot is conserved


def test_drag_only_dissipates(robot):
    """The drag's power on the motion relative to the water is never positive."""
    q, qd = random_states(200, seed=3)
    vc = np.array(PAPER_CURRENT)
    rel = np.zeros(N + 2)
    rel[:2] = vc
    for qi, qdi in zip(q, qd, strict=True):
        assert (qdi - rel) @ robot.drag_forces(qi, qdi, vc) <= 1e-12
        assert qdi @ robot.drag_forces(qi, qdi) < 0


def test_drag_drains_the_energy_of_a_coasting_robot():
    draggy = SnakeDynamics(added_mass=0.0, added_inertia=0.0)
    q, qd = random_states(1, seed=11)
    qs, qds = q[0], qd[0]
    energies = [draggy.kinetic_energy(qs, qds)]
    for _ in range(20):
        qs, qds = draggy.step(qs, qds, np.zeros(N + 2), 0.05, substeps=10)
        energies.append(draggy.kinetic_energy(qs, qds))
    assert np.all(np.diff(energies) < 0) and energies[-1] < 0.2 * energies[0]


def test_the_fluid_forces_are_kelasidis_published_form(robot):
    """Against f_A and f_D written with S_theta, C_theta and mapped through each link's
    Jacobian (the link centres' accelerations from central differences of (5))."""
    q, qd = random_states(10, seed=5)
    rng = np.random.default_rng(6)
    vc, l, eps = np.array(PAPER_CURRENT), robot.half_length, 1e-6
    for qi, qdi in zip(q, qd, strict=True):
        qdd = rng.normal(size=N + 2)
        v = np.array(link_velocities(qi, qdi, l))
        # d/dt v(q, qdot) = v(q, qddot) + dv/dq qdot (v is linear in qdot)
        vp = np.array(link_velocities(qi + eps * qdi, qdi, l))
        vm = np.array(link_velocities(qi - eps * qdi, qdi, l))
        acc = np.array(link_velocities(qi, qdd, l)) + (vp - vm) / (2 * eps)
        f_added, f_drag = link_fluid_forces(
            qi[2:], v, acc, qdi[2:], vc, added_mass=robot.added_mass,
            linear_drag=robot.linear_drag, quadratic_drag=robot.quadratic_drag)
        f = f_added + f_drag
        Q = np.zeros(N + 2)
        for k in range(N + 2):                                   # J^T f, column by column
            Jk = np.array(link_velocities(qi, np.eye(N + 2)[k], l))
            Q[k] = (Jk * f).sum()
        lam1, (lam2, lam3) = robot.added_inertia, robot.rotational_drag
        Q[2:] += -lam1 * qdd[2:] - lam2 * qdi[2:] - lam3 * np.abs(qdi[2:]) * qdi[2:]
        np.testing.assert_allclose(robot.fluid_forces(qi, qdi, qdd, vc), Q, atol=1e-7)


# ------------------------------------------------------------------ the controller


def test_computed_torque_tracks_with_the_designed_error_dynamics(robot):
    """Model exact, no limit active: e'' + 2 w e' + w^2 e = 0, from a velocity step."""
    ctrl = ComputedTorque(robot, bandwidth=20.0, force_limit=1e6, torque_limit=1e6)
    q0 = np.r_[0.0, 0.0, 0.1, 0.0, -0.1, 0.05, 0.0, 0.1]
    v_ref = np.r_[0.3, -0.1, 0.2, 0.1, 0.0, -0.1, 0.2, 0.1]
    q, qd, dt = q0.copy(), np.zeros(N + 2), 1e-3
    for j in range(100):                                         # 0.1 s, torque every 1 ms
        t = j * dt
        tau = ctrl(q, qd, q0 + t * v_ref, v_ref, np.zeros(N + 2), np.zeros(2))
        q, qd = robot.step(q, qd, tau, dt)
    t = 0.1
    e_expected = -v_ref * t * np.exp(-20.0 * t)                  # e(0) = 0, e'(0) = -v_ref
    np.testing.assert_allclose(q - (q0 + t * v_ref), e_expected, atol=2e-4)


def test_computed_torque_respects_its_limits(robot):
    ctrl = ComputedTorque(robot, force_limit=5.0, torque_limit=0.5)
    tau = ctrl(np.zeros(N + 2), np.zeros(N + 2), np.ones(N + 2), np.ones(N + 2),
               np.zeros(N + 2), np.zeros(2))
    np.testing.assert_allclose(np.abs(tau), np.r_[5.0, 5.0, np.full(N, 0.5)])


@pytest.mark.parametrize("kwargs, name", [
    ({"bandwidth": 0.0}, "bandwidth"), ({"damping": -1.0}, "damping"),
    ({"force_limit": 0.0}, "force_limit"), ({"torque_limit": float("inf")}, "torque_limit"),
])
def test_bad_gains_are_named(robot, kwargs, name):
    with pytest.raises(ValueError, match=name):
        ComputedTorque(robot, **kwargs)


# ------------------------------------------------------------------ the dynamic plant


def test_bad_plant_settings_are_named(robot):
    with pytest.raises(ValueError, match="control_rate"):
        DynamicPlant(robot, 0.1, PAPER_CURRENT, control_rate=15.0)
    with pytest.raises(TypeError, match="robot"):
        DynamicPlant("robot", 0.1, PAPER_CURRENT)
    with pytest.raises(ValueError, match="current"):
        DynamicPlant(robot, 0.1, (1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="plant"):
        simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=0.2, plant="rigid")


def test_the_dynamic_plant_refuses_what_it_does_not_model(robot):
    """A current that changes in time and noisy measurements are the kinematic plant's:
    with plant="dynamic" each is refused by name, before any solve."""
    from snaketutor.currents import StepCurrent

    mpc = ShapeMPC(Sinusoid(), horizon=0.3)
    changing = StepCurrent(1.0, (0.25, -0.2))
    with pytest.raises(ValueError, match=r"plant='dynamic' takes a constant current"):
        simulate(mpc, duration=0.2, current=changing, plant="dynamic")
    with pytest.raises(ValueError, match=r"measurement_noise must be 0"):
        simulate(mpc, duration=0.2, measurement_noise=0.01, plant="dynamic")
    plant = DynamicPlant(robot, 0.1, PAPER_CURRENT)
    with pytest.raises(ValueError, match=r"a Plant object measures as it does itself"):
        simulate(mpc, duration=0.2, measurement_noise=0.01, plant=plant)
    with pytest.raises(ValueError, match=r"differs from current"):
        simulate(mpc, duration=0.2, current=changing, plant=plant)


def test_a_stiff_low_level_loop_makes_the_plant_kinematic(robot):
    """With a high bandwidth and generous limits the robot ends each interval where the
    plan put it: the kinematic assumption holds."""
    mpc = ShapeMPC(Sinusoid(), horizon=0.5)
    stiff = ComputedTorque(robot, bandwidth=150.0, force_limit=1e5, torque_limit=1e5)
    plant = DynamicPlant(robot, 0.1, PAPER_CURRENT, controller=stiff, control_rate=1000.0,
                         substeps=1)
    q0 = np.r_[-1.0, -1.0, np.zeros(N)]
    plant.reset(q0, qdot0=np.r_[PAPER_CURRENT, np.zeros(N)])
    plan = mpc.solve(q0, current=PAPER_CURRENT)
    plant.step(plan.u[0], plan)
    step = plant.last_step
    assert isinstance(step, DynamicStep) and step.forces.shape == (100, N + 2)
    np.testing.assert_allclose(plant.state, plan.q[1], atol=2e-3)


@pytest.fixture(scope="module")
def paper_pair():
    mpc = ShapeMPC(Sinusoid())
    return simulate(mpc), simulate(mpc, plant="dynamic")


def test_the_dynamic_loop_follows_the_path_as_the_kinematic_one(paper_pair):
    """The paper's setting: average link error within 1.5x of the kinematic loop's, the
    joint limits held up to the tracking error."""
    kin, dyn = paper_pair
    assert dyn.failures == []
    ratio = dyn.metrics["avg_link_error"] / kin.metrics["avg_link_error"]
    assert ratio <= 1.5
    # phi_i = theta_i - theta_i+1: a violation is at most twice the angles' tracking error
    assert dyn.metrics["max_joint_violation"] <= 2 * dyn.metrics["max_tracking_angle"]
    assert dyn.forces.shape == (150, 10, N + 2) and dyn.tracking_errors.shape == (150, N + 2)
    assert dyn.metrics["max_force"] <= dyn.metrics["force_limit"] + 1e-9
    assert dyn.info["plant"] == "dynamic" and kin.forces is None


def test_a_dynamic_result_saves_and_loads(paper_pair, tmp_path):
    _, dyn = paper_pair
    back = SimulationResult.load(dyn.save(tmp_path / "dyn.npz"))
    np.testing.assert_array_equal(back.forces, dyn.forces)
    np.testing.assert_array_equal(back.tracking_errors, dyn.tracking_errors)
    assert back.info == dyn.info
    bad = SimulationResult(**{**vars(dyn), "forces": dyn.forces[:, :, :3]})
    with pytest.raises(ValueError, match="'forces' must have shape"):
        SimulationResult.load(bad.save(tmp_path / "bad.npz"))


# ------------------------------------------------------------------ the study


def test_the_gap_study_compares_the_two_loops_and_names_bad_input():
    from snaketutor.studies.dynamics import dynamic_gap, holds

    rows = dynamic_gap("force_scale", (0.4, 1.0), duration=3.0)
    weak, nominal = rows
    assert nominal.kinematic is weak.kinematic                 # one kinematic run, reused
    assert nominal.failures == 0 and holds(nominal)
    # 40 % of the default limits: the start from rest saturates and the joints overshoot
    assert weak.violation > nominal.violation + np.radians(5)
    assert weak.dynamic.metrics["saturated_fraction"] > nominal.dynamic.metrics[
        "saturated_fraction"]
    assert weak.dynamic.info["force_scale"] == 0.4
    with pytest.raises(ValueError, match="parameter"):
        dynamic_gap("mass", (1.0,))
    with pytest.raises(ValueError, match="values"):
        dynamic_gap("k", (0.0,))


# ------------------------------------------------------------------ self-check and explorers


def _mass_matrix(q, m, J, l, *, length=1.0, inertia=True, n_factor=True, kt=False,
                 parts=("S", "C")):
    n = len(q) - 2
    K = k_matrix(n)
    KK = K.T @ K if kt else K @ K.T
    S, C = np.diag(np.sin(q[2:])), np.diag(np.cos(q[2:]))
    M = np.zeros((n + 2, n + 2))
    M[:2, :2] = (n * m if n_factor else m) * np.eye(2)
    M[2:, 2:] = (J if inertia else 0.0) * np.eye(n)
    for part, P in (("S", S), ("C", C)):
        if part in parts:
            M[2:, 2:] += m * (length * l) ** 2 * P @ KK @ P
    return M


@pytest.mark.parametrize("kwargs, words", [
    ({"length": 2.0}, "full link length"), ({"inertia": False}, "moment of inertia"),
    ({"n_factor": False}, "N m I_2"), ({"kt": True}, "K^T K"),
    ({"parts": ("S",)}, "C K K^T C"), ({"parts": ("C",)}, "S K K^T S"),
])
def test_the_mass_matrix_check_diagnoses_the_usual_slips(kwargs, words):
    from snaketutor.book.exercises import ExerciseError, check_mass_matrix

    assert check_mass_matrix(_mass_matrix).startswith("Correct")
    with pytest.raises(ExerciseError, match=words.replace("^", r"\^")):
        check_mass_matrix(lambda q, m, J, l: _mass_matrix(q, m, J, l, **kwargs))


def test_the_mass_matrix_check_reports_shapes_and_asymmetry():
    from snaketutor.book.exercises import ExerciseError, check_mass_matrix

    with pytest.raises(ExerciseError, match="shape"):
        check_mass_matrix(lambda q, m, J, l: np.eye(3))
    with pytest.raises(ExerciseError, match="symmetric"):
        check_mass_matrix(lambda q, m, J, l: _mass_matrix(q, m, J, l)
                          + np.triu(np.ones((len(q), len(q))), 1))


def test_the_dynamic_explorer_and_its_static_companion(paper_pair):
    from snaketutor.book.closed_loop import closed_loop_static_explorer
    from snaketutor.book.dynamics import dynamic_explorer, dynamic_static_runs

    kin, dyn = paper_pair
    box = dynamic_explorer(kin, dyn)
    assert box.result == (kin, dyn) and "recorded" in box.status.value
    runs = dynamic_static_runs((5.0, 20.0), (1.0,), duration=1.0)
    assert [r.info["bandwidth"] for r in runs] == [5.0, 20.0]
    markup = closed_loop_static_explorer(runs, ("bandwidth", "force_scale"))
    assert markup.count("<input type='range'") == 1        # one slider: the bandwidth
    assert "bandwidth ω" in markup


# ------------------------------------------------------------------ the dynamic plant, tick by tick


class _Reference:
    """A plan with what the dynamic plant reads (the ReferencePlan protocol): its first two
    configurations and the current it was made with."""

    solve_time, iterations = 0.0, 0

    def __init__(self, q, current):
        self.q, self.current = q, current

    @property
    def u0(self):
        return np.zeros(self.q.shape[1])

    def input_at(self, k):
        return self.u0

    def state_at(self, j):
        return self.q[j]


def _plan(q0, q1, current):
    """A plan whose first interval runs from ``q0`` to ``q1``, made with ``current``."""
    return _Reference(np.array([q0, q1, q1]), np.array(current))


def _ticks_by_hand(robot, ctrl, rate, substeps, q, qd, q_ref0, v_ref, vc_hat, vc, n_c):
    """The low-level loop written out with the public pieces: the computed torque at every
    tick, held while SnakeDynamics.step integrates the true robot."""
    qs, qds, forces = [q], [qd], []
    for j in range(n_c):
        tau = ctrl(q, qd, q_ref0 + (j / rate) * v_ref, v_ref, np.zeros(N + 2), vc_hat)
        q, qd = robot.step(q, qd, tau, 1.0 / rate, vc, substeps=substeps)
        qs.append(q)
        qds.append(qd)
        forces.append(tau)
    return np.array(qs), np.array(qds), np.array(forces)


def test_the_dynamic_plant_is_its_controller_and_robot_tick_by_tick(robot):
    ctrl = ComputedTorque(robot, bandwidth=15.0, force_limit=20.0, torque_limit=5.0)
    plant = DynamicPlant(robot, 0.1, PAPER_CURRENT, controller=ctrl, control_rate=50.0,
                         substeps=3)
    assert (plant.n_control, plant.n_links, plant.substeps, plant.control_rate) == (5, N, 3, 50)
    assert plant.describe() == {"robot": robot.describe(), "controller": ctrl.describe(),
                                "control_rate": 50.0, "substeps": 3}
    assert plant.last_step is None and np.array_equal(plant.state, np.zeros(N + 2))
    q0 = np.r_[0.1, -0.2, 0.05 * np.arange(N)]
    qd0 = np.r_[0.05, 0.0, 0.02 * np.ones(N)]
    plant.reset(q0, qdot0=qd0)
    np.testing.assert_array_equal(plant.velocity, qd0)
    y = plant.measure()
    np.testing.assert_array_equal(y, q0)
    assert y is not plant.state
    vc_hat = np.array([-0.1, 0.05])
    q1 = q0 + np.r_[0.03, 0.01, 0.02 * np.ones(N)]
    plant.step(np.zeros(N + 2), _plan(q0, q1, vc_hat))       # the plan's first interval
    v_ref = (q1 - q0) / 0.1
    qs, qds, forces = _ticks_by_hand(robot, ctrl, 50.0, 3, q0, qd0, q0, v_ref, vc_hat,
                                     np.array(PAPER_CURRENT), 5)
    step = plant.last_step
    np.testing.assert_allclose(step.forces, forces, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(step.q, qs, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(step.qdot, qds, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(plant.state, qs[-1], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(plant.velocity, qds[-1], rtol=1e-9, atol=1e-10)
    q_ref = q0 + np.arange(6)[:, None] * 0.02 * v_ref
    np.testing.assert_allclose(step.q_ref, q_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(step.qdot_ref, np.tile(v_ref, (6, 1)), rtol=1e-12)
    np.testing.assert_allclose(step.tracking_error, qs[-1] - q1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(step.velocity_error, qds[-1] - v_ref, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(step.max_tracking_error, np.abs(qs - q_ref).max(axis=0),
                               rtol=1e-9, atol=1e-12)
    at_limit = np.abs(forces) >= ctrl.limits * (1 - 1e-9)
    assert 0 < at_limit.mean() < 1 and step.saturated == pytest.approx(at_limit.mean())
    # without a plan (a failed solve): from where it is, u plus the last plan's current
    u = np.r_[0.2, -0.1, 0.1 * np.ones(N)]
    q, qd = plant.state.copy(), plant.velocity.copy()
    plant.step(u, None)
    v_ref = u + np.r_[vc_hat, np.zeros(N)]
    qs, _, forces = _ticks_by_hand(robot, ctrl, 50.0, 3, q, qd, q, v_ref, vc_hat,
                                   np.array(PAPER_CURRENT), 5)
    np.testing.assert_allclose(plant.last_step.forces, forces, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(plant.state, qs[-1], rtol=1e-9, atol=1e-12)
    # reset forgets the plan's current, the last step and the velocity
    plant.reset(q0)
    assert plant.last_step is None and np.array_equal(plant.velocity, np.zeros(N + 2))
    plant.step(u, None)
    qs, _, _ = _ticks_by_hand(robot, ctrl, 50.0, 3, q0, np.zeros(N + 2), q0, u,
                              np.zeros(2), np.array(PAPER_CURRENT), 5)
    np.testing.assert_allclose(plant.state, qs[-1], rtol=1e-9, atol=1e-12)
    # a plan that predicts no states (the Plan protocol only) is tracked as its input u
    plant.reset(q0)
    only_inputs = type("Inputs", (), {"u0": u, "input_at": lambda self, k: u,
                                      "solve_time": 0.0, "iterations": 0})()
    plant.step(u, only_inputs)
    np.testing.assert_allclose(plant.state, qs[-1], rtol=1e-9, atol=1e-12)
    assert plant.nu == N + 2
    with pytest.raises(TypeError, match="plan must be None or a Plan of snaketutor.loop"):
        plant.step(u, {"q": np.zeros((3, N + 2))})
    with pytest.raises(TypeError, match=r"plan must predict configurations of shape \(8,\)"):
        plant.step(u, _plan(q0[:-1], q1[:-1], vc_hat))


def test_the_dynamic_plants_default_controller_and_its_refusals(robot):
    plant = DynamicPlant(robot, 0.1, PAPER_CURRENT)
    assert isinstance(plant.controller, ComputedTorque) and plant.controller.model is robot
    assert plant.controller.describe() == ComputedTorque(robot).describe()
    assert (plant.n_control, plant.substeps, plant.dt) == (10, 2, 0.1)
    np.testing.assert_array_equal(plant.current, PAPER_CURRENT)
    assert DynamicPlant(robot, 0.1, PAPER_CURRENT, control_rate=10.0).n_control == 1
    assert DynamicPlant(robot, 0.3, PAPER_CURRENT, control_rate=10.0).n_control == 3
    for kwargs, error, match in [
            (dict(robot="robot"), TypeError,
             r"robot must be a SnakeDynamics, got 'robot' \(str\)$"),
            (dict(dt=0.0), ValueError, "dt must be > 0, got 0.0$"),
            (dict(current=(1.0,)), ValueError, r"current must be \(V_cx, V_cy\)"),
            (dict(controller="pd"), TypeError,
             r"controller must be a ComputedTorque, got 'pd' \(str\)$"),
            (dict(controller=ComputedTorque(SnakeDynamics(n_links=4))), ValueError,
             "controller must be built for 6 links, got a model of 4$"),
            (dict(control_rate=0.0), ValueError, "control_rate must be > 0"),
            (dict(control_rate=15.0), ValueError,
             r"control_rate must make dt \* control_rate a whole number of controller ticks "
             r"per sample, got 15 Hz with dt = 0\.1 s \(1\.5 ticks\)$"),
            (dict(control_rate=5.0), ValueError, r".*\(0\.5 ticks\)$"),
            (dict(control_rate=1000.0001), ValueError, r".*\(100 ticks\)$"),
            (dict(substeps=0), ValueError, "substeps must be an integer >= 1, got 0$"),
            (dict(substeps=2.0), TypeError, "substeps must be an integer"),
            (dict(substeps=MAX_SUBSTEPS + 1), ValueError,
             f"substeps must be an integer <= {MAX_SUBSTEPS}, got {MAX_SUBSTEPS + 1}$"),
            (dict(control_rate=2e7), ValueError,
             r"control_rate: dt \* control_rate ticks = 2000000 is beyond the limit "
             r"max_integration_steps = 1000000 ")]:
        with pytest.raises(error, match="^" + match):
            DynamicPlant(**{"robot": robot, "dt": 0.1, "current": PAPER_CURRENT, **kwargs})
    for args, match in [((np.zeros(3),), r"^q0 must have length n_links \+ 2 = 8"),
                        ((np.zeros(8), np.zeros(3)), r"^qdot0 must have length n_links \+ 2")]:
        with pytest.raises(ValueError, match=match):
            plant.reset(*args)
    plant.reset(np.zeros(N + 2))
    with pytest.raises(ValueError, match=r"^u must have length n_links \+ 2 = 8"):
        plant.step(np.zeros(3))


def test_a_diverging_low_level_loop_is_reported_not_carried_on(robot):
    wild = ComputedTorque(robot, bandwidth=1e4, force_limit=1e9, torque_limit=1e9)
    plant = DynamicPlant(robot, 0.1, PAPER_CURRENT, controller=wild, control_rate=10.0,
                         substeps=1)
    plant.reset(np.zeros(N + 2))
    with pytest.raises(FloatingPointError, match="^the dynamic plant's state is no longer "
                                                 r"finite \(the controller's gains are too "
                                                 r"high for its rate\?\)$"):
        with np.errstate(all="ignore"):
            for _ in range(5):
                last = plant.state.copy()
                plant.step(np.ones(N + 2))
    np.testing.assert_array_equal(plant.state, last)              # not carried on
    assert np.all(np.isfinite(plant.state))


# ------------------------------------------------------------------ the physics, term by term


def test_the_parameters_follow_kelasidis_formulas_for_any_cross_section():
    """Coefficients away from 1 and 2 (where a product and a quotient agree): (10) of
    Kelasidi et al. (2014) as FluidParameters documents it."""
    l, a, b, rho, C_f, C_D, C_A, C_M = 0.15, 0.04, 0.025, 1025.0, 0.05, 1.5, 0.6, 0.7
    p = fluid_parameters(l, a, b, density=rho, C_f=C_f, C_D=C_D, C_A=C_A, C_M=C_M)
    m = rho * np.pi * a * b * 2 * l
    assert p.mass == pytest.approx(m, rel=1e-14)
    assert p.inertia == pytest.approx(m * l ** 2 / 3, rel=1e-14)
    assert p.added_mass == pytest.approx(rho * np.pi * C_A * a ** 2 * 2 * l, rel=1e-14)
    assert p.added_inertia == pytest.approx(rho * np.pi * C_M * (a ** 2 - b ** 2) ** 2 * l ** 3
                                            / 12, rel=1e-14)
    assert p.drag == pytest.approx((rho * np.pi * C_f * (a + b) * 2 * l / 4,
                                    rho * C_D * a * 2 * l), rel=1e-14)
    assert p.rotational_drag == pytest.approx((rho * np.pi * C_f * (a + b) * l ** 3 / 6,
                                               rho * np.pi * C_f * (a + b) * l ** 4 / 8),
                                              rel=1e-14)
    still = fluid_parameters(0.2, C_f=0.0, C_D=0.0, C_A=0.0, C_M=0.0)   # zero is allowed
    assert (still.added_mass, still.added_inertia, still.drag, still.rotational_drag) == (
        0.0, 0.0, (0.0, 0.0), (0.0, 0.0))


@pytest.mark.parametrize("kwargs, error, match", [
    ({"half_length": 0.0}, ValueError, r"half_length must be > 0, got 0\.0$"),
    ({"a": 0.0}, ValueError, r"a must be > 0, got 0\.0$"),
    ({"b": -1.0}, ValueError, r"b must be > 0, got -1\.0$"),
    ({"density": 0.0}, ValueError, r"density must be > 0, got 0\.0$"),
    ({"C_f": -1.0}, ValueError, r"C_f must be >= 0, got -1\.0$"),
    ({"C_D": -1.0}, ValueError, r"C_D must be >= 0, got -1\.0$"),
    ({"C_A": -1.0}, ValueError, r"C_A must be >= 0, got -1\.0$"),
    ({"C_M": -1.0}, ValueError, r"C_M must be >= 0, got -1\.0$"),
    ({"a": "0.03"}, TypeError, r"a must be a real number"),
])
def test_bad_cross_sections_are_refused_word_for_word(kwargs, error, match):
    with pytest.raises(error, match="^" + match):
        fluid_parameters(**{"half_length": 0.2, **kwargs})


@pytest.mark.parametrize("kwargs, error, match", [
    ({"n_links": 1}, ValueError, r"n_links must be an integer >= 2, got 1$"),
    ({"half_length": -1.0}, ValueError, r"half_length must be > 0, got -1\.0$"),
    ({"fluid": 1}, TypeError, r"fluid must be True or False, got 1 \(int\)$"),
    ({"mass": 0.0}, ValueError, r"mass must be > 0, got 0\.0$"),
    ({"inertia": -1.0}, ValueError, r"inertia must be > 0, got -1\.0$"),
    ({"added_mass": -1.0}, ValueError, r"added_mass must be >= 0, got -1\.0$"),
    ({"added_inertia": -1.0}, ValueError, r"added_inertia must be >= 0, got -1\.0$"),
    ({"linear_drag": (1.0,)}, ValueError, r"linear_drag must be a pair of coefficients >= 0 "
                                          r"\(tangential, normal\), got \(1\.0,\)$"),
    ({"quadratic_drag": (1.0, -2.0)}, ValueError,
     r"quadratic_drag must be a pair of coefficients >= 0 \(tangential, normal\), got "
     r"\(1\.0, -2\.0\)$"),
    ({"rotational_drag": (-1.0, 0.0)}, ValueError, r"rotational_drag must be a pair"),
    ({"rotational_drag": "big"}, TypeError, r"rotational_drag must be an array of real "
                                            r"numbers, got str$"),
])
def test_bad_robots_are_refused_word_for_word(kwargs, error, match):
    with pytest.raises(error, match="^" + match):
        SnakeDynamics(**kwargs)


def test_the_least_robot_and_zero_coefficients_are_accepted_and_kept_in_order():
    two = SnakeDynamics(n_links=2, added_mass=0.0, added_inertia=0.0, linear_drag=(0.0, 1.5),
                        quadratic_drag=(2.5, 0.0), rotational_drag=(0.0, 0.25))
    assert two.n_links == 2 and two.mass_matrix(np.zeros(4)).shape == (4, 4)
    assert (two.added_mass, two.added_inertia) == (0.0, 0.0)
    assert (two.linear_drag, two.quadratic_drag, two.rotational_drag) == (
        (0.0, 1.5), (2.5, 0.0), (0.0, 0.25))
    assert two.describe() == {
        "n_links": 2, "half_length": 0.2, "mass": two.mass, "inertia": two.inertia,
        "added_mass": 0.0, "added_inertia": 0.0, "linear_drag": [0.0, 1.5],
        "quadratic_drag": [2.5, 0.0], "rotational_drag": [0.0, 0.25], "fluid": True}


def test_the_robot_describes_itself_and_names_its_functions(robot):
    ref = fluid_parameters(0.2)
    assert robot.describe() == {
        "n_links": 6, "half_length": 0.2, "mass": ref.mass, "inertia": ref.inertia,
        "added_mass": ref.added_mass, "added_inertia": ref.added_inertia,
        "linear_drag": list(ref.drag), "quadratic_drag": list(ref.drag),
        "rotational_drag": list(ref.rotational_drag), "fluid": True}
    assert repr(robot) == ("SnakeDynamics(n_links=6, half_length=0.2, mass=1.885, "
                           "added_mass=1.131, fluid=True)")
    assert {key: f.name() for key, f in robot.functions.items()} == {
        key: key for key in ("M", "M_rb", "bias", "qddot", "fluid", "drag", "T", "rk4")}
    assert [robot.functions[k].n_in() for k in ("M", "bias", "qddot", "fluid", "T")] == [
        1, 3, 4, 4, 2]


ARRAYS = {"q": np.zeros(8), "qdot": np.zeros(8), "qddot": np.zeros(8), "forces": np.zeros(8)}
METHODS = {
    "mass_matrix": ("q",), "accelerations": ("q", "qdot", "forces"),
    "inverse_dynamics": ("q", "qdot", "qddot"), "fluid_forces": ("q", "qdot", "qddot"),
    "drag_forces": ("q", "qdot"), "step": ("q", "qdot", "forces"),
}
ARGUMENT_CASES = [(m, a) for m, args in METHODS.items() for a in args]


def _call(robot, method, **changes):
    args = [changes.get(a, ARRAYS[a]) for a in METHODS[method]]
    extra = {"dt": changes.get("dt", 0.1)} if method == "step" else {}
    for key in ("current", "substeps"):
        if key in changes:
            extra[key] = changes[key]
    return getattr(robot, method)(*args, **extra)


@pytest.mark.parametrize("method, argument", ARGUMENT_CASES)
def test_every_state_argument_is_refused_by_its_name(robot, method, argument):
    with pytest.raises(ValueError, match="^" + argument + r" must have length N \+ 2 = 8, got "
                                                          r"shape \(3,\)$"):
        _call(robot, method, **{argument: np.zeros(3)})
    with pytest.raises(TypeError, match="^" + argument + " must be an array of real numbers"):
        _call(robot, method, **{argument: ["a"] * 8})


@pytest.mark.parametrize("method", [m for m in METHODS if m != "mass_matrix"])
def test_every_current_is_refused_by_its_name(robot, method):
    with pytest.raises(ValueError, match=r"^current must be \(V_cx, V_cy\) in m/s, got shape "
                                         r"\(1,\)$"):
        _call(robot, method, current=(1.0,))


def test_the_integrators_settings_are_refused_word_for_word(robot):
    for dt in (0.0, -0.1):
        with pytest.raises(ValueError, match=f"^dt must be > 0, got {dt}$"):
            _call(robot, "step", dt=dt)
    with pytest.raises(TypeError, match="^dt must be a real number"):
        _call(robot, "step", dt="0.1")
    with pytest.raises(ValueError, match="^substeps must be an integer >= 1, got 0$"):
        _call(robot, "step", substeps=0)
    with pytest.raises(ValueError, match=r"^substeps = 1000000000 is beyond the limit "
                                         r"max_integration_steps = 1000000 "):
        _call(robot, "step", substeps=10 ** 9)


def test_the_kinetic_energy_takes_batches_and_names_its_arguments(robot):
    q, qd = random_states(5)
    batch = robot.kinetic_energy(q, qd)
    assert batch.shape == (5,)
    singles = [robot.kinetic_energy(qi, qdi) for qi, qdi in zip(q, qd, strict=True)]
    assert all(type(s) is float for s in singles)
    np.testing.assert_allclose(batch, singles, rtol=1e-14)
    assert robot.kinetic_energy(q[:1], qd[:1]).shape == (1,)
    for args, name in (((np.zeros(3), np.zeros(8)), "q"), ((np.zeros(8), np.zeros(3)), "qdot")):
        with pytest.raises(ValueError, match=f"^{name} must have length 8 along its last axis, "
                                             r"got shape \(3,\)$"):
            robot.kinetic_energy(*args)
    for args, name in (((["a"] * 8, np.zeros(8)), "q"), ((np.zeros(8), ["a"] * 8), "qdot")):
        with pytest.raises(TypeError, match=f"^{name} must be an array of real numbers"):
            robot.kinetic_energy(*args)


def test_the_added_mass_is_the_kinetic_energy_of_the_water_moved_with_the_links(robot):
    """0.5 qdot^T M_A qdot = sum_i mu_n/2 (n_i . v_i)^2 + lambda_1/2 thetadot_i^2, with the
    link velocities (5) and the normals n_i = (-sin theta_i, cos theta_i)."""
    q, qd = random_states(20, seed=31)
    for qi, qdi in zip(q, qd, strict=True):
        Xd, Yd = link_velocities(qi, qdi, robot.half_length)
        normal = -np.sin(qi[2:]) * Xd + np.cos(qi[2:]) * Yd
        water = 0.5 * robot.added_mass * (normal ** 2).sum() + \
            0.5 * robot.added_inertia * (qdi[2:] ** 2).sum()
        M_A = robot.mass_matrix(qi) - robot.mass_matrix(qi, include_added=False)
        assert 0.5 * qdi @ M_A @ qdi == pytest.approx(water, rel=1e-10)
        np.testing.assert_allclose(M_A, M_A.T, atol=1e-13)
        assert np.linalg.eigvalsh(M_A).min() > -1e-12          # positive semidefinite


def test_the_fluid_forces_are_all_that_the_robot_in_vacuum_lacks(robot):
    """tau = M_rb qdd + c_rb(q, qdot) - Q_fluid(q, qdot, qdd, V_c): the robot in water needs
    the vacuum robot's forces minus what the water does."""
    rigid = SnakeDynamics(mass=robot.mass, inertia=robot.inertia, fluid=False)
    q, qd = random_states(10, seed=41)
    rng = np.random.default_rng(42)
    vc = np.array([0.3, -0.45])
    for qi, qdi in zip(q, qd, strict=True):
        qdd = rng.normal(size=N + 2)
        np.testing.assert_allclose(
            robot.inverse_dynamics(qi, qdi, qdd, vc),
            rigid.inverse_dynamics(qi, qdi, qdd) - robot.fluid_forces(qi, qdi, qdd, vc),
            rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(rigid.fluid_forces(qi, qdi, qdd, vc), 0.0)


def test_the_power_balance_holds_with_every_term_on(robot):
    """dT_rb/dt = qdot . (tau + Q_fluid): the rigid links' energy changes by the power of the
    actuators and of the water (added mass, added inertia, drag, rotational drag, the
    current), with qddot from the forward dynamics (central differences in time)."""
    q, qd = random_states(10, seed=51)
    rng = np.random.default_rng(52)
    vc, eps = np.array([0.25, 0.4]), 1e-6
    for qi, qdi in zip(q, qd, strict=True):
        tau = rng.normal(0, 3, N + 2)
        qdd = robot.accelerations(qi, qdi, tau, vc)
        dT = (robot.kinetic_energy(qi + eps * qdi, qdi + eps * qdd)
              - robot.kinetic_energy(qi - eps * qdi, qdi - eps * qdd)) / (2 * eps)
        power = qdi @ (tau + robot.fluid_forces(qi, qdi, qdd, vc))
        assert dT == pytest.approx(power, rel=1e-6, abs=1e-6)


def test_the_drag_opposes_the_motion_through_the_water_term_by_term():
    """A straight robot along a heading alpha, moving with velocity w along and across its
    links (relative to the water): each link feels -(c w + c2 |w| w) in each direction, and a
    turning link -lambda_2 thetadot - lambda_3 |thetadot| thetadot."""
    coeffs = dict(linear_drag=(0.7, 9.0), quadratic_drag=(1.3, 5.0), rotational_drag=(0.0, 0.0))
    robot = SnakeDynamics(**coeffs)
    alpha, vc = 0.6, np.array([0.2, -0.1])
    t, n = np.array([np.cos(alpha), np.sin(alpha)]), np.array([-np.sin(alpha), np.cos(alpha)])
    q = np.r_[0.3, -0.2, np.full(N, alpha)]
    for wt, wn in ((0.4, 0.0), (0.0, -0.3), (-0.5, 0.2)):
        qd = np.r_[vc + wt * t + wn * n, np.zeros(N)]
        f = robot.drag_forces(q, qd, vc)
        ft = -(0.7 * wt + 1.3 * abs(wt) * wt) * N
        fn = -(9.0 * wn + 5.0 * abs(wn) * wn) * N
        np.testing.assert_allclose(f[:2], ft * t + fn * n, rtol=1e-12, atol=1e-14)
    # drifting with the water: no drag at all
    np.testing.assert_allclose(robot.drag_forces(q, np.r_[vc, np.zeros(N)], vc), 0.0,
                               atol=1e-15)
    spin = SnakeDynamics(linear_drag=(0.0, 0.0), quadratic_drag=(0.0, 0.0),
                         rotational_drag=(0.3, 0.8))
    _, qd = random_states(1, seed=61)
    torques = -0.3 * qd[0, 2:] - 0.8 * np.abs(qd[0, 2:]) * qd[0, 2:]
    np.testing.assert_allclose(spin.drag_forces(q, qd[0], vc), np.r_[0.0, 0.0, torques],
                               rtol=1e-12, atol=1e-14)


def test_one_integration_step_is_classical_rk4(robot):
    """step over h with one substep against RK4 written out with accelerations()."""
    q, qd = random_states(3, seed=71)
    rng = np.random.default_rng(72)
    vc, h = np.array([0.2, 0.1]), 0.02
    for qi, qdi in zip(q, qd, strict=True):
        tau = rng.normal(0, 2, N + 2)

        def f(x, tau=tau):
            return np.r_[x[N + 2:], robot.accelerations(x[:N + 2], x[N + 2:], tau, vc)]

        x = np.r_[qi, qdi]
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        expected = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        got = np.r_[robot.step(qi, qdi, tau, h, vc)]
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)
        two = np.r_[robot.step(qi, qdi, tau, h, vc, substeps=2)]
        half = np.r_[robot.step(*robot.step(qi, qdi, tau, h / 2, vc), tau, h / 2, vc)]
        np.testing.assert_allclose(two, half, rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------ the controller's settings


def test_the_controllers_defaults_gains_and_limits(robot):
    ctrl = ComputedTorque(robot)
    assert ctrl.describe() == {"bandwidth": 20.0, "damping": 1.0, "force_limit": 100.0,
                               "torque_limit": 20.0}
    np.testing.assert_array_equal(ctrl.limits, np.r_[100.0, 100.0, np.full(N, 20.0)])
    soft = ComputedTorque(robot, bandwidth=8.0, damping=0.5)
    assert (soft.Kp, soft.Kd) == (64.0, 8.0)                  # omega^2, 2 zeta omega
    assert ctrl.function.name() == "computed_torque" and ctrl.function.n_in() == 6


@pytest.mark.parametrize("kwargs, error, match", [
    ({"model": "robot"}, TypeError, r"model must be a SnakeDynamics, got str$"),
    ({"bandwidth": 0.0}, ValueError, r"bandwidth must be > 0, got 0\.0$"),
    ({"damping": -1.0}, ValueError, r"damping must be > 0, got -1\.0$"),
    ({"force_limit": 0.0}, ValueError, r"force_limit must be > 0, got 0\.0$"),
    ({"torque_limit": 0.0}, ValueError, r"torque_limit must be > 0, got 0\.0$"),
    ({"torque_limit": -2.0}, ValueError, r"torque_limit must be > 0, got -2\.0$"),
])
def test_bad_controllers_are_refused_word_for_word(robot, kwargs, error, match):
    with pytest.raises(error, match="^" + match):
        ComputedTorque(**{"model": robot, **kwargs})


def test_the_dynamic_plant_refuses_a_plan_it_cannot_follow_and_stays_put(robot):
    from types import SimpleNamespace

    from test_plants import StatesPlan

    from snaketutor.mpc_plans import MPCPlan

    plant = DynamicPlant(robot, 0.1, PAPER_CURRENT)
    plant.reset(np.zeros(N + 2))
    not_a_plan = (r"^plan must be None or a Plan of snaketutor\.loop \(e\.g\. an MPCPlan\), "
                  r"got ")
    for plan, kind in [(MPCPlan, "type"), (3.0, "float"),
                       (SimpleNamespace(q=np.zeros((3, 8)), current=np.zeros(2)),
                        "SimpleNamespace")]:
        with pytest.raises(TypeError, match=not_a_plan + kind + "$"):
            plant.step(np.zeros(N + 2), plan)
    cannot = (r"^plan must predict configurations of shape \(8,\) \(state_at\) and a current "
              r"\(V_cx, V_cy\), got shapes ")
    for plan, shapes in [(StatesPlan(np.zeros((3, 6)), np.zeros(2)), r"\(6,\) and \(2,\)"),
                         (StatesPlan(np.zeros((3, 8)), np.zeros(3)), r"\(8,\) and \(3,\)")]:
        with pytest.raises(TypeError, match=cannot + shapes + "$"):
            plant.step(np.zeros(N + 2), plan)
    assert plant.last_step is None and np.array_equal(plant.state, np.zeros(N + 2))


_TH, _V = np.zeros(3), np.zeros((2, 3))


@pytest.mark.parametrize("changes, error, match", [
    ({"theta": ["a"] * 3}, TypeError, r"theta must be an array of real numbers"),
    ({"theta": np.zeros((2, 2))}, ValueError,
     r"theta must be the N link angles, shape \(N,\), got \(2, 2\)$"),
    ({"theta": np.zeros(0)}, ValueError, r"theta must be the N link angles, shape \(N,\), got "
                                         r"\(0,\)$"),
    ({"link_velocity": ["a"] * 3}, TypeError, r"link_velocity must be an array of real"),
    ({"link_acceleration": ["a"] * 3}, TypeError, r"link_acceleration must be an array of real"),
    ({"theta_dot": ["a"] * 3}, TypeError, r"theta_dot must be an array of real numbers"),
    ({"theta_dot": np.zeros(2)}, ValueError,
     r"theta_dot must have shape \(3,\), as theta has 3 links, got \(2,\)$"),
    ({"link_velocity": np.zeros((3, 3))}, ValueError,
     r"link_velocity must have shape \(2, 3\), as theta has 3 links, got \(3, 3\)$"),
    ({"link_acceleration": np.zeros((2, 2))}, ValueError,
     r"link_acceleration must have shape \(2, 3\), as theta has 3 links, got \(2, 2\)$"),
    ({"current": (0.0,)}, ValueError, r"current must be \(V_cx, V_cy\) in m/s, got shape "
                                      r"\(1,\)$"),
    ({"added_mass": -1.0}, ValueError, r"added_mass must be >= 0, got -1\.0$"),
    ({"linear_drag": (1.0,)}, ValueError, r"linear_drag must be a pair of coefficients"),
    ({"quadratic_drag": None}, TypeError, r"quadratic_drag must be an array of real numbers, "
                                          r"got NoneType$"),
])
def test_the_published_form_refuses_bad_input_by_name(changes, error, match):
    args = {"theta": _TH, "link_velocity": _V, "link_acceleration": _V, "theta_dot": _TH,
            "current": (0.0, 0.0), "added_mass": 1.0, "linear_drag": (1.0, 2.0),
            "quadratic_drag": (1.0, 2.0), **changes}
    with pytest.raises(error, match="^" + match):
        link_fluid_forces(**args)


def test_the_default_link_is_the_books():
    """fluid_parameters() is the link of the book's robot, l = 0.2 m (SnakeDynamics's)."""
    assert fluid_parameters() == fluid_parameters(0.2)
    assert fluid_parameters().mass == pytest.approx(SnakeDynamics().mass, rel=1e-15)
    assert fluid_parameters() != fluid_parameters(0.07)
