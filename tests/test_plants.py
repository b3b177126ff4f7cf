"""Tests of snaketutor.plants not tied to a closed loop (test_loop.py) or to the robot's
dynamics (test_dynamics.py): the kinematic plant's true current."""

from __future__ import annotations

import numpy as np
import pytest

from snaketutor.currents import StepCurrent
from snaketutor.loop import ReferencePlan
from snaketutor.plants import KinematicPlant


class StatesPlan:
    """A reference plan that is only its predicted states and current (a loop.ReferencePlan
    by its members, not an MPCPlan)."""

    solve_time, iterations = 0.0, 0

    def __init__(self, q, current):
        self.q, self._current = np.asarray(q, dtype=float), np.asarray(current, dtype=float)

    @property
    def u0(self):
        return np.zeros(self.q.shape[1])

    def input_at(self, k):
        return self.u0

    @property
    def current(self):
        return self._current

    def state_at(self, j):
        return self.q[j]


def test_the_kinematic_plant_tells_its_true_current_at_any_time_and_names_a_bad_time():
    constant = KinematicPlant(6, 0.1, (0.1, 0.2))
    now = constant.true_current()
    now[0] = 9.0                                       # a copy: the plant's is untouched
    np.testing.assert_array_equal(constant.true_current(), [0.1, 0.2])
    np.testing.assert_array_equal(constant.true_current(3.0), [0.1, 0.2])
    step = KinematicPlant(6, 0.1, StepCurrent(1.0, (0.25, -0.2)))
    np.testing.assert_array_equal(step.true_current(), [-0.2, 0.1])      # t = 0
    np.testing.assert_array_equal(step.true_current(1.5), [0.25, -0.2])
    step.reset(np.zeros(8))
    for _ in range(12):
        step.step(np.zeros(8))
    np.testing.assert_array_equal(step.true_current(), [0.25, -0.2])     # t = 1.2 s
    np.testing.assert_array_equal(step.true_current(0.5), [-0.2, 0.1])
    with pytest.raises(TypeError, match=r"^t must be a real number, got 'x' \(str\)$"):
        step.true_current("x")
    with pytest.raises(ValueError, match=r"^t must be finite, got nan$"):
        constant.true_current(float("nan"))


def test_a_dynamic_plant_never_reset_starts_at_rest_at_the_origin_without_an_estimate():
    from snaketutor.dynamics import SnakeDynamics
    from snaketutor.plants import DynamicPlant

    robot = SnakeDynamics()
    fresh = DynamicPlant(robot, 0.1, (-0.2, 0.1), control_rate=20.0)
    np.testing.assert_array_equal(fresh.velocity, np.zeros(8))
    reset = DynamicPlant(robot, 0.1, (-0.2, 0.1), control_rate=20.0)
    reset.reset(np.zeros(8))
    u = np.r_[0.1, 0.0, 0.05 * np.ones(6)]
    np.testing.assert_array_equal(fresh.step(u), reset.step(u))
    np.testing.assert_array_equal(fresh.last_step.forces, reset.last_step.forces)


def test_the_dynamic_plants_ticks_are_whole_up_to_a_relative_1e_9():
    from snaketutor.dynamics import SnakeDynamics
    from snaketutor.plants import DynamicPlant

    robot = SnakeDynamics()
    # 100 ticks off by 1e-9: within 1e-9 of the ticks' number, relative
    assert DynamicPlant(robot, 0.1, (0.0, 0.0), control_rate=1000.00000001).n_control == 100
    # one tick off by 1.5e-9: beyond 1e-9 (relative to at least one tick)
    with pytest.raises(ValueError, match=r"^control_rate must make dt \* control_rate a whole "
                                         r"number of controller ticks per sample"):
        DynamicPlant(robot, 0.1, (0.0, 0.0), control_rate=10.000000015)
    # a plan of one interval (two configurations) is a plan
    plant = DynamicPlant(robot, 0.1, (0.0, 0.0), control_rate=20.0)
    plant.reset(np.zeros(8))
    q1 = np.r_[0.01, 0.0, np.zeros(6)]
    plan = StatesPlan([np.zeros(8), q1], np.zeros(2))
    assert isinstance(plan, ReferencePlan)
    plant.step(np.zeros(8), plan)
    np.testing.assert_allclose(plant.last_step.qdot_ref[0], q1 / 0.1, rtol=1e-12)
