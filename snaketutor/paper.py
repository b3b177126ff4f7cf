"""The paper's values, once: every default of the package that is one of them reads it here.

:data:`PAPER` is one frozen :class:`PaperValues`. Each field says where its value comes from
(:meth:`PaperValues.provenance`): stated by the paper (Section 4 and (13)), or ours where the
paper is silent (the link's half length l, the duration of a run, the Kalman filter's process
noise, the obstacle margin); the book's reproduction notes list the second kind. Signatures
default to the fields (``def f(horizon=PAPER.horizon)``), and the older module constants
(``scenario.PAPER_CURRENT``, ``kalman.DEFAULT_PROCESS_STD``, ``obstacles.OBSTACLE_MARGIN``, ...)
are names bound to them, so a value is typed in one place only. ``tests/test_defaults.py``
fails where a signature types one of these values again.

Examples
--------
>>> from snaketutor.paper import PAPER
>>> PAPER.horizon, PAPER.dt, PAPER.k, PAPER.current
(2.0, 0.1, 2.7, (-0.2, 0.1))
>>> PAPER.link_weights(6)
(1.0, 1.0, 1.0, 1.0, 1.0, 15.0)
>>> PAPER.provenance("half_length")
"ours: the paper does not state the links' length"

References
----------
Section 4 and (13) of the paper.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ._validation import as_finite_array, check_length, check_links, check_real, check_sequence

__all__ = ["PaperValues", "PAPER"]


def _paper(where: str, default, unit: str = ""):
    return field(default=default, metadata={"source": f"paper: {where}", "unit": unit})


def _ours(why: str, default, unit: str = ""):
    return field(default=default, metadata={"source": f"ours: {why}", "unit": unit})


@dataclass(frozen=True)
class PaperValues:
    """The paper's scenario and MPC values, and ours where it is silent.

    Attributes
    ----------
    n_links : int
        N, the number of links (Q and F of (13) have six entries).
    half_length : float
        l [m], half the length of one link (not stated; ours).
    horizon, dt : float
        T_mpc and delta_mpc [s] (Section 4: 2 s and 0.1 s).
    body_weight, head_weight : float
        The diagonal entries of Q and F (13a)/(13b): 1 for the body links, 15 for the head.
    w_N : float
        The weight of the head-velocity term (13a).
    R_linear, R_angular : float
        The diagonal of R (13c): 0.01 for u_px, u_py and 30 pi / 180 for each link-angle rate.
    k : float
        The guidance gain of (9) (Section 4: 2.7).
    h : int
        The direction of travel in (9); -1 travels y - sin x towards +x.
    joint_limit : float
        phi_max [rad] of (11c) (25 deg).
    angular_rate_limit, linear_rate_limit : float
        The input limits of (11d): 40 deg/s on each link-angle rate, 1 m/s on u_px and u_py.
    current : tuple of float
        V_c [m/s], the ocean current (Section 4).
    start : tuple of float
        [m] the initial position of the centre of mass; all link angles start at zero.
    duration : float
        [s] a closed loop's length (not stated; the snapshots run to 13 s; ours).
    stochastic_std : float
        [m/s] the standard deviation of the stochastic estimate, V_c_hat ~ N(V_c, 0.04^2 I_2).
    snapshot_times : tuple of float
        [s] the times of Fig. 6's snapshots ("roughly at t = 3, 6, 10, 13 s").
    process_std : float
        sigma_a [m/s^2], how fast the current changes: the random-walk current's and the
        Kalman filter's default (a filter matched to the walk; beyond the paper; ours).
    obstacle_margin : float
        [m] the clearance the MPC keeps from an obstacle (beyond the paper; ours).
    """

    n_links: int = _paper("Q and F of (13) have six entries", 6)
    half_length: float = _ours("the paper does not state the links' length", 0.2, unit="m")
    horizon: float = _paper("Section 4, T_mpc = 2 s", 2.0, unit="s")
    dt: float = _paper("Section 4, delta_mpc = 0.1 s", 0.1, unit="s")
    body_weight: float = _paper("(13a)/(13b), the body links' weight", 1.0)
    head_weight: float = _paper("(13a)/(13b), the head's weight", 15.0)
    w_N: float = _paper("(13a), the head-velocity weight", 1.0)
    R_linear: float = _paper("(13c), the weight of u_px and u_py", 0.01)
    R_angular: float = _paper("(13c), the weight of each link-angle rate, read as 30 pi/180",
                              30.0 * math.pi / 180.0)
    k: float = _paper("Section 4, the guidance gain of (9)", 2.7)
    h: int = _paper("(9), the direction of travel along y - sin x", -1)
    joint_limit: float = _paper("Section 4, 25 deg in (11c)", math.radians(25.0), unit="rad")
    angular_rate_limit: float = _paper("Section 4, 40 deg/s in (11d)", math.radians(40.0),
                                       unit="rad/s")
    linear_rate_limit: float = _paper("Section 4, 1 m/s in (11d)", 1.0, unit="m/s")
    current: tuple = _paper("Section 4, V_c", (-0.2, 0.1), unit="m/s")
    start: tuple = _paper("Section 4, the start of the centre of mass", (-1.0, -1.0), unit="m")
    duration: float = _ours("the paper's snapshots run to 13 s; a run lasts 15 s", 15.0,
                            unit="s")
    stochastic_std: float = _paper("Section 4, the stochastic estimate's standard deviation",
                                   0.04, unit="m/s")
    snapshot_times: tuple = _paper("Fig. 6, roughly t = 3, 6, 10, 13 s",
                                   (3.0, 6.0, 10.0, 13.0), unit="s")
    process_std: float = _ours("how fast the current changes, for the random-walk current "
                               "and the Kalman filter (beyond the paper)", 0.2, unit="m/s^2")
    obstacle_margin: float = _ours("the clearance kept from an obstacle (beyond the paper)",
                                   0.05, unit="m")

    def __post_init__(self):
        """A variant (``dataclasses.replace(PAPER, horizon=1.0)``) is checked field by field."""
        check_links("n_links", self.n_links)
        check_length("half_length", self.half_length)
        for name in ("horizon", "dt", "head_weight", "k", "joint_limit", "angular_rate_limit",
                     "linear_rate_limit", "duration"):
            check_real(name, getattr(self, name), positive=True)
        for name in ("body_weight", "w_N", "R_linear", "R_angular", "stochastic_std",
                     "process_std", "obstacle_margin"):
            check_real(name, getattr(self, name), nonnegative=True)
        if isinstance(self.h, bool) or self.h not in (1, -1):
            raise ValueError(f"h must be +1 or -1 (the direction of travel in (9)), "
                             f"got {self.h!r}")
        for name in ("current", "start"):
            pair = as_finite_array(name, getattr(self, name))
            if pair.shape != (2,):
                raise ValueError(f"{name} must be a pair (x, y), got shape {pair.shape}")
            object.__setattr__(self, name, tuple(float(v) for v in pair))
        times = check_sequence("snapshot_times", self.snapshot_times,
                               lambda n, v: check_real(n, v, nonnegative=True), item="time")
        object.__setattr__(self, "snapshot_times", tuple(times))

    def link_weights(self, n_links: int) -> tuple[float, ...]:
        """The diagonal of Q and F, (13a)/(13b): the body weight for the N - 1 body links and
        the head weight for the head (the last link)."""
        n_links = check_links("n_links", n_links)
        return (self.body_weight,) * (n_links - 1) + (self.head_weight,)

    def input_weights(self, n_links: int) -> tuple[float, ...]:
        """The diagonal of R, (13c): ``(0.01, 0.01)`` for the position rates, then
        ``30 pi / 180`` for each of the N link-angle rates."""
        n_links = check_links("n_links", n_links)
        return (self.R_linear, self.R_linear) + (self.R_angular,) * n_links

    def provenance(self, name: str) -> str:
        """Where the field ``name``'s value comes from: ``"paper: ..."`` or ``"ours: ..."``."""
        fields = {f.name: f for f in dataclasses.fields(self)}
        if not isinstance(name, str) or name not in fields:
            raise ValueError(f"name must be a field of PaperValues ({', '.join(fields)}), "
                             f"got {name!r}")
        return fields[name].metadata["source"]

    def sources(self) -> list[tuple[str, object, str, str, str]]:
        """Every field as ``(name, value, unit, origin, note)``, in the order of the class.

        ``unit`` is SI (``""`` for a count or a weight); ``origin`` is ``"paper"`` (the paper
        states the value, ``note`` says where) or ``"ours"`` (the paper is silent, ``note``
        says what we chose it for). The table of the book's values is printed from it.

        Examples
        --------
        >>> from snaketutor.paper import PAPER
        >>> [row[0] for row in PAPER.sources() if row[3] == "ours"]
        ['half_length', 'duration', 'process_std', 'obstacle_margin']
        """
        rows = []
        for f in dataclasses.fields(self):
            origin, note = self.provenance(f.name).split(": ", 1)
            rows.append((f.name, getattr(self, f.name), f.metadata["unit"], origin, note))
        return rows


PAPER = PaperValues()
"""The paper's values (and ours where it is silent): the package's defaults."""
