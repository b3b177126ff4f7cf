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


# --- the plant registry: every refusal names its argument, every field reaches the plant ---

SCENARIO = dict(n_links=6, half_length=0.2, dt=0.1, current=(0.1, 0.0))


@pytest.mark.parametrize("change, error, message", [
    ({"n_links": 1}, ValueError, "n_links must be an integer >= 2, got 1"),
    ({"half_length": 0.0}, ValueError, "half_length must be > 0, got 0.0"),
    ({"dt": 0.0}, ValueError, "dt must be > 0, got 0.0"),
    ({"dt": -0.1}, ValueError, "dt must be > 0, got -0.1"),
    ({"current": "east"}, TypeError, "current must be an array of real numbers, got str"),
    ({"measurement_noise": -0.01}, ValueError, "measurement_noise must be >= 0, got -0.01"),
    ({"seed": -1}, ValueError, "seed must be an integer >= 0, got -1"),
], ids=["n_links", "half_length", "dt zero", "dt negative", "current", "noise", "seed"])
def test_building_a_plant_refuses_each_bad_scenario_value_by_name(change, error, message):
    from snaketutor.plants import PLANTS

    with pytest.raises(error, match=f"^{message}"):
        PLANTS.build("kinematic", **{**SCENARIO, **change})


def test_building_a_plant_accepts_the_edges_and_seeds_its_noise_from_0_by_default():
    from snaketutor.plants import PLANTS

    q0 = np.r_[0.0, 0.0, np.zeros(6)]
    exact = PLANTS.build("kinematic", **SCENARIO)               # no noise: zero is allowed
    exact.reset(q0)
    np.testing.assert_array_equal(exact.measure(), q0)
    measured = []
    for seed in (None, 0, 1):
        plant = PLANTS.build("kinematic", **SCENARIO, measurement_noise=0.02,
                             **({} if seed is None else {"seed": seed}))
        plant.reset(q0)
        measured.append(plant.measure())
    np.testing.assert_array_equal(measured[0], measured[1])       # the default seed is 0
    assert not np.array_equal(measured[1], measured[2])


def test_the_registry_names_a_bad_what_and_keeps_the_kinematic_flag():
    from snaketutor.plants import PLANTS, PlantRegistry

    with pytest.raises(TypeError, match=r"^what must be text \(a str\), got 3 \(int\)$"):
        PLANTS.check("kinematic", what=3)
    with pytest.raises(ValueError, match=r"^the plant must be one of \('kinematic', "
                                         r"'dynamic'\) or a Plant object, got 'wind'$"):
        PLANTS.check("wind", what="the plant")
    registry = PlantRegistry()
    assert registry.register("a", lambda **kw: None, "the first").kinematic is False
    assert registry.register("b", lambda **kw: None, "the second",
                             kinematic=True).kinematic is True
    assert PLANTS["kinematic"].kinematic is True and PLANTS["dynamic"].kinematic is False


@pytest.mark.parametrize("fields, error, message", [
    ((3, lambda **kw: None, "d", False), TypeError, r"name must be text \(a str\), got 3 "
                                                    r"\(int\)"),
    (("p", 3, "d", False), TypeError, r"factory must be a function factory\(\*, n_links, "
                                      r"half_length, dt, current, measurement_noise, seed\) "
                                      r"-> Plant, got int"),
    (("p", KinematicPlant, "d", False), TypeError, r"factory must be a function .* got type"),
    (("p", lambda **kw: None, 3, False), TypeError, r"description must be text \(a str\), "
                                                    r"got 3 \(int\)"),
    (("p", lambda **kw: None, "d", 1), TypeError, r"kinematic must be True or False, got 1 "
                                                  r"\(int\)"),
], ids=["name", "factory", "a class", "description", "kinematic"])
def test_a_plant_spec_refuses_each_bad_field_by_name(fields, error, message):
    from snaketutor.plants import PlantSpec

    with pytest.raises(error, match=f"^{message}$"):
        PlantSpec(*fields)


def test_the_dynamic_plant_of_a_scenario_has_its_links_and_refuses_what_it_cannot_model():
    from snaketutor.plants import PLANTS

    plant = PLANTS.build("dynamic", **{**SCENARIO, "half_length": 0.3, "n_links": 4})
    assert (plant.robot.half_length, plant.robot.n_links) == (0.3, 4)
    with pytest.raises(ValueError, match=r"^plant='dynamic' takes a constant current "
                                         r"\(V_cx, V_cy\); a current that changes in time "
                                         r"needs plant='kinematic'$"):
        PLANTS.build("dynamic", **{**SCENARIO, "current": StepCurrent(1.0, (0, 0), (0.1, 0))})
    with pytest.raises(ValueError, match=r"^plant='dynamic' measures its configuration "
                                         r"exactly: measurement_noise must be 0 with it$"):
        PLANTS.build("dynamic", **SCENARIO, measurement_noise=0.01)


def test_the_dynamic_plant_refuses_a_plan_whose_first_state_alone_is_misshapen():
    from snaketutor.dynamics import SnakeDynamics
    from snaketutor.plants import DynamicPlant

    plant = DynamicPlant(SnakeDynamics(), 0.1, (0.0, 0.0), control_rate=20.0)
    plant.reset(np.zeros(8))
    good = np.zeros(8)

    class OneStateShort(StatesPlan):
        def __init__(self, short, q, current):
            super().__init__(q, current)
            self.short = short

        def state_at(self, j):
            return self.q[j][:7] if j == self.short else self.q[j]

    cannot = (r"^plan must predict configurations of shape \(8,\) \(state_at\) and a "
              r"current \(V_cx, V_cy\), got shapes ")
    for plan, shapes in [(OneStateShort(0, [good, good], np.zeros(2)), r"\(7,\) and \(2,\)"),
                         (OneStateShort(1, [good, good], np.zeros(2)), r"\(7,\) and \(2,\)"),
                         (StatesPlan([good, good], np.zeros(3)), r"\(8,\) and \(3,\)")]:
        with pytest.raises(TypeError, match=cannot + shapes + "$"):
            plant.step(np.zeros(8), plan)
    assert plant.last_step is None


@pytest.mark.parametrize("change, message", [
    ({"dt": 0.0}, "dt must be > 0, got 0.0"),
    ({"measurement_noise": -0.01}, "measurement_noise must be >= 0, got -0.01"),
    ({"seed": -1}, "seed must be an integer >= 0, got -1")])
def test_a_registered_factory_is_handed_only_checked_values(change, message):
    """The registry checks the scenario before any factory sees it: a plant added by a user
    needs no checks of its own."""
    from snaketutor.plants import PlantRegistry

    calls = []
    registry = PlantRegistry()
    registry.register("recorder", lambda **kw: calls.append(kw), "records its arguments")
    registry.build("recorder", **SCENARIO)
    assert calls[0]["dt"] == 0.1 and calls[0]["measurement_noise"] == 0.0
    with pytest.raises(ValueError, match=f"^{message}$"):
        registry.build("recorder", **{**SCENARIO, **change})
    assert len(calls) == 1
