"""Tests of snaketutor.plants not tied to a closed loop (test_loop.py) or to the robot's
dynamics (test_dynamics.py): the kinematic plant's true current."""

from __future__ import annotations

import numpy as np
import pytest

from snaketutor.currents import StepCurrent
from snaketutor.plants import KinematicPlant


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
