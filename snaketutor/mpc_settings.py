"""The settings of the shape-fitting MPC: the paper's values (13) and Section 4 as defaults.

- :class:`MPCSettings`: the robot (N, l), the horizon T and the sampling interval delta, the
  weights Q (12a), F (12b), R (12a) and w_N (13a), the guidance gain k and direction h (9),
  the limits phi_max (11c) and u_max (11d), and the back-ends' numerical settings
  (:class:`snaketutor.solvers.SolverOptions`); every field is validated at construction, and
  an error names the field. :meth:`MPCSettings.from_keywords` builds them from the keywords of
  :class:`snaketutor.mpc.ShapeMPC`, where the solver options may be given on their own.
- :data:`LINK_WEIGHTS`: the named diagonals of Q and F, ``"paper"`` ((13a)/(13b)) and
  ``"head"`` (the head-only baseline, beyond the paper).
- :data:`MAX_WEIGHT`: the largest weight of the cost the solvers resolve.

References
----------
(9), (11c), (11d), (12), (13) and Section 4 of the paper.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ._validation import (
    as_finite_array,
    check_length,
    check_limit,
    check_links,
    check_real,
    whole_multiple,
)
from .paper import PAPER
from .solvers import SolverOptions

__all__ = ["MPCSettings", "LINK_WEIGHTS", "MAX_WEIGHT"]


def _paper_weights(n_links: int) -> tuple[float, ...]:
    """(13a)/(13b): ones for the body links and 15 for the head (the last link)."""
    return PAPER.link_weights(n_links)


def _head_weights(n_links: int) -> tuple[float, ...]:
    """The head-only baseline (beyond the paper): the paper's head weight of (13a)/(13b), zero
    for every body link, so only the head's error and velocity are in the cost."""
    return (0.0,) * (n_links - 1) + _paper_weights(n_links)[-1:]


LINK_WEIGHTS = {"paper": _paper_weights, "head": _head_weights}
"""The named choices of ``ShapeMPC(..., link_weights=...)``: the diagonals of Q (12a) and
F (12b)."""

MAX_WEIGHT = 1e6
"""The largest weight of the cost (an entry of Q, F, R, or w_N): larger ones are refused.

The back-ends stop when the KKT error, a sum of gradient terms of the size of the weights,
falls below the tolerance (``SolverOptions.tol``, 1e-8 by default). The round-off of those
terms is about ``w eps`` (``eps`` = 2.2e-16): from ``w`` ~ 5e7 on it exceeds the tolerance,
and no solve can converge. 1e6 keeps a factor of 50 (``w eps`` ~ 2e-10). Measured on the
paper's setting (T = 1 s, 30 samples): Q and F scaled by 1e6 (head weight 1.5e7), every solve
converged; by 1e8, 13 of 30 failed; at 1e300 every solve fails ("singular KKT system")."""


@dataclass(frozen=True)
class MPCSettings:
    """Settings of :class:`~snaketutor.mpc.ShapeMPC`, with the paper's values ((13) and
    Section 4) as defaults.

    Where the paper is silent (``half_length``, the numerical ``solver_options``) the default
    is ours and the book says so. Every field is validated at construction; a wrong value raises
    an error naming the field.
    """

    n_links: int = PAPER.n_links
    """N, the number of links (the paper's Q and F have six entries)."""
    half_length: float = PAPER.half_length
    """l [m], half the length of one link (Liljebaeck's convention). Not stated in the paper."""
    horizon: float = PAPER.horizon
    """T [s], the prediction horizon T_mpc (Section 4: 2 s)."""
    dt: float = PAPER.dt
    """delta [s], the sampling interval delta_mpc (Section 4: 0.1 s); T must be a multiple of it."""
    Q: tuple | None = None
    """Diagonal of Q (12a), one weight per link, tail first. None: (13a), (1, ..., 1, 15)."""
    F: tuple | None = None
    """Diagonal of the terminal weight F (12b), one per link. None: (13b), (1, ..., 1, 15)."""
    R: tuple | None = None
    """Diagonal of R (12a), N + 2 entries. None: (13c) read as diag(0.01 I_2, 30 pi/180 I_N)."""
    w_N: float = PAPER.w_N
    """w_N, the weight of the head-velocity term (13a)."""
    k: float = PAPER.k
    """k, the guidance gain of (9) (Section 4: 2.7)."""
    h: int = PAPER.h
    """h = +-1, the direction of travel in (9); -1 travels y - sin x towards +x."""
    joint_limit: float = PAPER.joint_limit
    """phi_max [rad], the joint-angle limit of (11c) (Section 4: 25 deg)."""
    angular_rate_limit: float = PAPER.angular_rate_limit
    """[rad/s], the limit on each link-angle rate in (11d) (Section 4: 40 deg/s)."""
    linear_rate_limit: float = PAPER.linear_rate_limit
    """[m/s], the limit on each of u_px, u_py in (11d) (Section 4: 1 m/s each)."""
    solver_options: SolverOptions = field(default_factory=SolverOptions)
    """The back-ends' numerical settings (tolerance, iteration limits, warm-start barrier):
    :class:`snaketutor.solvers.SolverOptions`. Not stated in the paper."""

    def __post_init__(self):
        n = check_links("n_links", self.n_links)
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("n_links", n)
        set_("half_length", check_length("half_length", self.half_length))
        horizon = check_real("horizon", self.horizon, positive=True)
        dt = check_real("dt", self.dt, positive=True)
        check_limit("max_horizon_steps", "horizon", whole_multiple("horizon", horizon, dt),
                    what="horizon / dt steps")
        set_("horizon", horizon)
        set_("dt", dt)
        set_("Q", self._weights("Q", self.Q, n, _paper_weights(n)))
        set_("F", self._weights("F", self.F, n, _paper_weights(n)))
        set_("R", self._weights("R", self.R, n + 2, PAPER.input_weights(n)))
        set_("w_N", check_real("w_N", self.w_N, nonnegative=True, maximum=MAX_WEIGHT))
        set_("k", check_real("k", self.k, positive=True))
        if isinstance(self.h, bool) or self.h not in (1, -1):
            raise ValueError(f"h must be +1 or -1 (the direction of travel in (9)), got {self.h!r}")
        set_("h", int(self.h))
        for name in ("joint_limit", "angular_rate_limit", "linear_rate_limit"):
            set_(name, check_real(name, getattr(self, name), positive=True))
        if self.joint_limit >= math.pi:
            raise ValueError(f"joint_limit is in radians and must be < pi, got {self.joint_limit}")
        options = self.solver_options
        if isinstance(options, dict):
            options = SolverOptions(**_known("solver_options", options,
                                             SolverOptions.field_names()))
        if not isinstance(options, SolverOptions):
            raise TypeError(f"solver_options must be a SolverOptions (or a dict of its fields), "
                            f"got {type(options).__name__}")
        set_("solver_options", options)

    @staticmethod
    def _weights(name, value, size, default):
        if value is None:
            return tuple(default)
        if isinstance(value, (str, bytes)):
            raise TypeError(f"{name} must be a sequence of {size} real weights, "
                            f"got {str(value)[:60]!r}")
        arr = as_finite_array(name, value, maximum=math.inf)     # MAX_WEIGHT below says why
        if arr.ndim == 0:
            raise TypeError(f"{name} must be a sequence of {size} real weights, got the "
                            f"number {float(arr):g}")
        if arr.ndim == 2 and arr.shape == (size, size) and np.allclose(arr, np.diag(np.diag(arr))):
            arr = np.diag(arr)  # a diagonal matrix is accepted too
        if arr.ndim != 1 or arr.size != size:
            raise ValueError(
                f"{name} must have {size} entries (its diagonal), got shape {arr.shape}"
            )
        if np.any(arr < 0):
            raise ValueError(f"{name} must contain finite, non-negative weights, got "
                             f"{arr.tolist()}")
        if arr.max() > MAX_WEIGHT:
            i = int(np.argmax(arr))
            raise ValueError(f"{name}[{i}] = {arr[i]:g} is larger than {MAX_WEIGHT:g}, the "
                             f"largest weight the solvers resolve "
                             f"(snaketutor.mpc_settings.MAX_WEIGHT: the round-off of such a "
                             f"term reaches the tolerance, so every solve would fail); scale "
                             f"the weights down together")
        return tuple(float(v) for v in arr)

    @property
    def steps(self) -> int:
        """M = T / delta, the number of intervals of the horizon."""
        return round(self.horizon / self.dt)

    @property
    def input_limits(self) -> np.ndarray:
        """u_max of (11d): ``(v_max, v_max, omega_max, ..., omega_max)``, length N + 2."""
        n = self.n_links
        return np.array([self.linear_rate_limit] * 2 + [self.angular_rate_limit] * n)

    @classmethod
    def from_keywords(cls, **settings) -> MPCSettings:
        """The settings from the keywords of :class:`snaketutor.mpc.ShapeMPC`: any field of
        :class:`MPCSettings`, and any field of :class:`~snaketutor.solvers.SolverOptions` on
        its own (merged into ``solver_options``), validated, without building anything.

        Raises
        ------
        TypeError
            For a keyword that is neither, naming it and the accepted ones.

        Examples
        --------
        >>> MPCSettings.from_keywords(horizon=1.0, tol=1e-10).solver_options.tol
        1e-10
        """
        fields = [f.name for f in dataclasses.fields(cls)]
        options = SolverOptions.field_names()
        _known("setting(s)", settings, fields + list(options))
        given = {k: settings.pop(k) for k in options if k in settings}
        if given:
            base = settings.get("solver_options", SolverOptions())
            if isinstance(base, dict):
                base = SolverOptions(**_known("solver_options", base, options))
            if not isinstance(base, SolverOptions):
                raise TypeError(f"solver_options must be a SolverOptions (or a dict of its "
                                f"fields), got {type(base).__name__}")
            settings["solver_options"] = dataclasses.replace(base, **given)
        return cls(**settings)


def _known(what: str, values: dict, accepted) -> dict:
    unknown = set(values) - set(accepted)
    if unknown:
        raise TypeError(f"unknown {what} {sorted(unknown)}; accepted: {list(accepted)}")
    return values
