"""When the kinematic assumption breaks: the dynamic closed loop against the kinematic one,
one setting varied at a time.

The paper's MPC plans with the kinematic model (3); a real robot follows the plan only as well
as its low-level controller can make it (Assumption 2 and the paper's conclusions). Here the
closed loop is run twice for each value of one setting, once with the kinematic plant and
once with :class:`snaketutor.plants.DynamicPlant`, and compared:

- ``"bandwidth"``: omega [rad/s] of the computed-torque controller's error dynamics;
- ``"force_scale"``: the controller's force and torque limits, as multiples of the defaults;
- ``"k"``: the guidance gain of (9), how fast the head is asked to go;
- ``"added_mass_scale"``: the TRUE robot's added mass and added inertia as multiples of the
  literature's, while the controller's model keeps the literature's (a model error).

References
----------
Assumption 2, (9), Section 4 and the conclusions of the paper; Kelasidi et al. (2014).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .._validation import (
    check_current,
    check_instance,
    check_progress,
    check_real,
    check_sequence,
)
from ..dynamics import ComputedTorque, SnakeDynamics
from ..mpc import ShapeMPC
from ..plants import DynamicPlant
from ..results import SimulationResult, check_result
from ..scenario import PAPER_CURRENT, PAPER_DURATION, paper_path
from ..simulation import simulate

__all__ = ["GAP_PARAMETERS", "GapRow", "dynamic_gap", "holds", "late_metrics",
           "RATIO_TOLERANCE"]

GAP_PARAMETERS = {
    "bandwidth": ("bandwidth ω", "rad/s"),
    "force_scale": ("force limits ×", ""),
    "k": ("guidance gain k", ""),
    "added_mass_scale": ("true added mass ×", ""),
}
"""The settings :func:`dynamic_gap` varies: name -> (label, unit)."""

RATIO_TOLERANCE = 1.5
"""The dynamic loop's average link error may be this multiple of the kinematic loop's."""



def late_metrics(result: SimulationResult, after: float) -> dict:
    """The average link error and the largest joint-limit excess [rad] from ``after`` [s] on
    (the start from rest left out)."""
    check_result("result", result)
    after = check_real("after", after, nonnegative=True)
    if after > result.t[-1]:
        raise ValueError(f"after = {after:g} s is beyond the run ({result.t[-1]:g} s)")
    keep = result.t >= after - 1e-9
    limit = float(result.info["settings"]["joint_limit"])
    excess = np.abs(result.joint_angles[keep]) - limit
    return {"avg_link_error": float(np.abs(result.link_errors[keep]).mean()),
            "max_joint_violation": float(np.clip(excess, 0, None).max(initial=0.0))}


@dataclass
class GapRow:
    """One value of one setting: the kinematic and the dynamic closed loop compared.

    Attributes
    ----------
    parameter : str
        A key of :data:`GAP_PARAMETERS`.
    value : float
    kinematic, dynamic : SimulationResult
        The two runs.
    ratio : float
        The dynamic run's average link error over the kinematic run's.
    violation : float
        [rad] the dynamic run's largest excess of a joint angle over phi_max.
    late_ratio, late_violation : float
        The same from ``settle`` seconds on.
    failures : int
        Failed MPC solves in the dynamic run.
    """

    parameter: str
    value: float
    kinematic: SimulationResult = field(repr=False)
    dynamic: SimulationResult = field(repr=False)
    ratio: float
    violation: float
    late_ratio: float
    late_violation: float
    failures: int

    @property
    def holds(self) -> bool:
        """:func:`holds` of this row."""
        return holds(self)


def holds(row: GapRow) -> bool:
    """Whether the plan survives the robot (our criterion): every MPC solve succeeded and the
    average link error is within :data:`RATIO_TOLERANCE` times the kinematic loop's.

    A solve fails when the measured joint angles are so far past phi_max that the rate limits
    cannot bring them back within one interval, as (11c) demands at its first step: the
    plan's own constraints are then broken by the robot."""
    check_instance("row", row, GapRow, "a GapRow (from dynamic_gap)")
    return row.failures == 0 and row.ratio <= RATIO_TOLERANCE


def _plant(parameter, value, n_links, half_length, dt, current):
    nominal = SnakeDynamics(n_links, half_length)
    robot, controller = nominal, {}
    if parameter == "bandwidth":
        controller = {"bandwidth": value}
    elif parameter == "force_scale":
        ref = ComputedTorque(nominal)
        controller = {"force_limit": value * ref.force_limit,
                      "torque_limit": value * ref.torque_limit}
    elif parameter == "added_mass_scale":
        robot = SnakeDynamics(n_links, half_length, added_mass=value * nominal.added_mass,
                              added_inertia=value * nominal.added_inertia)
    return DynamicPlant(robot, dt, current, controller=ComputedTorque(nominal, **controller))


def dynamic_gap(parameter: str, values, *, duration: float = PAPER_DURATION,
                current=PAPER_CURRENT, settle: float = 1.0, progress=None) -> list[GapRow]:
    """The kinematic and the dynamic closed loop at the paper's setting, ``parameter`` set to
    each of ``values`` in turn (everything else the defaults).

    Parameters
    ----------
    parameter : str
        One of :data:`GAP_PARAMETERS`.
    values : sequence of float
        Each > 0.
    duration : float
        [s] of every run.
    current : (float, float)
        [m/s] the true current (known to the MPC).
    settle : float
        [s] the late metrics start here (the start from rest left out).
    progress : callable, optional
        ``progress(done, total)`` after each value.

    Returns
    -------
    list of GapRow

    Notes
    -----
    The kinematic run depends only on the MPC: it is made once unless ``parameter`` is
    ``"k"``. Failed solves are survived as in :func:`~snaketutor.simulation.simulate` (their
    warnings silenced here; they are counted in ``failures``).
    """
    if not isinstance(parameter, str) or parameter not in GAP_PARAMETERS:
        raise ValueError(f"parameter must be one of {tuple(GAP_PARAMETERS)}, got {parameter!r}")
    values = check_sequence("values", values,
                            lambda name, v: check_real(name, v, positive=True))
    current = check_current("current", current)
    duration = check_real("duration", duration, positive=True)
    settle = check_real("settle", settle, nonnegative=True)
    check_progress(progress)
    rows, kinematic = [], None
    for i, value in enumerate(values):
        mpc = ShapeMPC(paper_path(), k=value) if parameter == "k" else ShapeMPC(paper_path())
        if kinematic is None or parameter == "k":
            kinematic = simulate(mpc, duration=duration, current=current)
        s = mpc.settings
        plant = _plant(parameter, value, s.n_links, s.half_length, s.dt, current)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            dynamic = simulate(mpc, duration=duration, current=current, plant=plant)
        dynamic.info[parameter] = value
        late_k, late_d = late_metrics(kinematic, settle), late_metrics(dynamic, settle)
        rows.append(GapRow(
            parameter, value, kinematic, dynamic,
            ratio=dynamic.metrics["avg_link_error"] / kinematic.metrics["avg_link_error"],
            violation=dynamic.metrics["max_joint_violation"],
            late_ratio=late_d["avg_link_error"] / late_k["avg_link_error"],
            late_violation=late_d["max_joint_violation"],
            failures=int(dynamic.metrics["failures"])))
        if progress is not None:
            progress(i + 1, len(values))
    return rows
