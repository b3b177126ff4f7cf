"""A Kalman filter that estimates the ocean current from noisy positions, for the closed loop.

The model (3) moves the centre of mass by the input and the current, ``pdot = u_p + V_c``,
and the link angles by the input alone: the current is observable from the positions and the
inputs, and the angles say nothing about it. Sampled at ``delta`` with the input held, and
with the current a random walk, the filter's model of one axis pair is

    x_k = (p_k, V_c,k),     p_{k+1} = p_k + delta (u_{p,k} + V_c,k) + w_p,
                            V_c,k+1 = V_c,k + w_v,          z_k = p_k + v_k,

a constant-velocity model whose "velocity" is the current and whose known input is the
commanded velocity ``u_p`` (the first two entries of the input of (3)). The process noise
``(w_p, w_v)`` is Labbe's discrete white-noise model: the current's rate of change is
constant over each interval with standard deviation ``process_std`` [m/s^2], so that
``Q = sigma_a^2 [[delta^4/4, delta^3/2], [delta^3/2, delta^2]]`` per axis
(``filterpy.common.Q_discrete_white_noise``). The measurement noise ``v_k`` has standard
deviation ``measurement_std`` [m].

:class:`KalmanCurrent` is an estimator of the closed loop (:mod:`snaketutor.loop`), built on
filterpy's ``filterpy.kalman.KalmanFilter``; it hands the MPC the filtered position, the
measured angles and the estimated current. Beside it: the steady-state gains in closed form
(:func:`scalar_steady_gain`, :func:`alpha_beta_gains`) and the filter's consistency check,
the normalised estimation error squared (:func:`nees`, :func:`nees_bounds`).

References
----------
(3) and Section 4 of the paper ("including an estimator in the loop is a viable strategy");
R. Labbe, *Kalman and Bayesian Filters in Python* (the filter, Q, NEES); P. R. Kalata, "The
tracking index", IEEE T-AES 20(2), 1984 (the alpha-beta gains); Y. Bar-Shalom, X. R. Li and
T. Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001 (NEES);
G. Pannocchia and J. B. Rawlings, "Disturbance models for offset-free model-predictive
control", AIChE J. 49(2), 2003 (the current as an estimated disturbance).
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter
from scipy import stats

from ._validation import as_finite_array, check_current, check_int, check_real, check_text
from .paper import PAPER

__all__ = ["KalmanCurrent", "DEFAULT_PROCESS_STD", "MIN_MEASUREMENT_STD",
           "DEFAULT_INITIAL_CURRENT_STD", "transition_matrices", "scalar_steady_gain",
           "alpha_beta_gains", "steady_noise_std", "nees", "nees_bounds", "check_covariance",
           "SYMMETRY_TOLERANCE"]

DEFAULT_PROCESS_STD = PAPER.process_std
"""[m/s^2] the filter's default sigma_a: how fast it believes the current may change."""

MIN_MEASUREMENT_STD = 1e-3
"""[m] the least measurement noise the filter assumes (1 mm), also when the sensor is exact:
a filter that believed a perfect sensor would divide by zero."""

DEFAULT_INITIAL_CURRENT_STD = 0.3
"""[m/s] the filter's initial uncertainty of the current (about the paper's speed)."""


def transition_matrices(dt: float, process_std: float):
    """``F, B, H, Q`` of the filter's model for the state ``(p_x, p_y, V_cx, V_cy)``.

    ``x_{k+1} = F x_k + B u_p + w``, ``z_k = H x_k + v``, ``w ~ N(0, Q)``: (3) sampled at
    ``dt`` with the input held, the current a discrete white-noise random walk.

    Examples
    --------
    >>> F, B, H, Q = transition_matrices(0.1, 1.0)
    >>> float(F[0, 2]), float(B[0, 0]), H.shape, float(Q[2, 2])
    (0.1, 0.1, (2, 4), 0.010000000000000002)
    """
    dt = check_real("dt", dt, positive=True)
    sa = check_real("process_std", process_std, nonnegative=True)
    eye, zero = np.eye(2), np.zeros((2, 2))
    F = np.block([[eye, dt * eye], [zero, eye]])
    B = np.vstack([dt * eye, zero])
    H = np.hstack([eye, zero])
    Q = Q_discrete_white_noise(dim=2, dt=dt, var=sa ** 2, block_size=2, order_by_dim=False)
    return F, B, H, Q


def scalar_steady_gain(q: float, r: float) -> float:
    """The steady-state gain of the scalar filter ``x_{k+1} = x_k + w``, ``z_k = x_k + v``,
    ``w ~ N(0, q)``, ``v ~ N(0, r)``.

    The predicted variance solves the scalar Riccati equation ``P = P r / (P + r) + q``, i.e.
    ``P^2 - q P - q r = 0``, so ``P = (q + sqrt(q^2 + 4 q r)) / 2`` and ``K = P / (P + r)``.

    Examples
    --------
    >>> round(scalar_steady_gain(1.0, 1.0), 6)      # (sqrt(5) - 1) / 2
    0.618034
    """
    q = check_real("q", q, nonnegative=True)
    r = check_real("r", r, positive=True)
    p = 0.5 * (q + math.sqrt(q * q + 4 * q * r))
    return p / (p + r)


def alpha_beta_gains(dt: float, process_std: float, measurement_std: float):
    """The steady-state gain of :class:`KalmanCurrent` along one axis, ``(alpha, beta/dt)``:
    the weights of the innovation in the position and in the current.

    Kalata's closed form with the tracking index ``lam = sigma_a dt^2 / sigma_r``:
    ``alpha = -(lam^2 + 8 lam - (lam + 4) sqrt(lam^2 + 8 lam)) / 8`` and
    ``beta = (lam^2 + 4 lam - lam sqrt(lam^2 + 8 lam)) / 4``.

    Examples
    --------
    >>> a, b = alpha_beta_gains(0.1, 0.2, 0.01)
    >>> round(a, 4), round(b, 4)
    (0.4673, 1.4597)
    """
    dt = check_real("dt", dt, positive=True)
    sa = check_real("process_std", process_std, nonnegative=True)
    sr = check_real("measurement_std", measurement_std, positive=True)
    lam = sa * dt ** 2 / sr
    root = math.sqrt(lam ** 2 + 8 * lam)
    alpha = -(lam ** 2 + 8 * lam - (lam + 4) * root) / 8
    beta = (lam ** 2 + 4 * lam - lam * root) / 4
    return alpha, beta / dt


def steady_noise_std(dt: float, process_std: float, measurement_std: float) -> float:
    """[m/s] the standard deviation, in each component, of the steady-state filter's current
    estimate when the current is constant and the positions carry white noise of
    ``measurement_std``: the filter is then the linear system
    ``e_{k+1} = A e_k - K v_{k+1}``, ``A = (I - K H) F``, with the gain of
    :func:`alpha_beta_gains`, and the error's covariance solves the Lyapunov equation
    ``S = A S A^T + K r K^T``.

    It is smaller than the filter's own ``sqrt(P_vv)``, which also counts the changes of the
    current the filter is prepared for.

    Examples
    --------
    >>> round(steady_noise_std(0.1, 0.2, 0.01), 4)
    0.0177
    """
    from scipy.linalg import solve_discrete_lyapunov

    if check_real("process_std", process_std, nonnegative=True) == 0:
        raise ValueError("process_std must be > 0 here: with sigma_a = 0 the steady-state "
                         "filter stops updating and its error has no steady state")
    alpha, beta_dt = alpha_beta_gains(dt, process_std, measurement_std)
    F = np.array([[1.0, dt], [0.0, 1.0]])
    K = np.array([[alpha], [beta_dt]])
    A = (np.eye(2) - K @ np.array([[1.0, 0.0]])) @ F
    S = solve_discrete_lyapunov(A, measurement_std ** 2 * (K @ K.T))
    return float(math.sqrt(S[1, 1]))


def nees(errors, covariances) -> np.ndarray:
    """The normalised estimation error squared ``e_k^T P_k^-1 e_k`` of each row.

    Parameters
    ----------
    errors : array_like, shape (..., n)
        True state minus estimate.
    covariances : array_like, shape (..., n, n)
        The filter's covariances of those estimates.
    """
    e = as_finite_array("errors", errors)
    P = as_finite_array("covariances", covariances)
    if e.ndim == 0 or e.shape[-1] == 0:
        raise ValueError(f"errors must have shape (..., n) with n >= 1, got {e.shape}")
    if P.shape != e.shape + e.shape[-1:]:
        raise ValueError(f"covariances must have shape {e.shape + e.shape[-1:]} for errors "
                         f"of shape {e.shape}, got {P.shape}")
    check_covariance("covariances", P)
    return np.einsum("...i,...i->...", e, np.linalg.solve(P, e[..., None])[..., 0])


SYMMETRY_TOLERANCE = 1e-9
"""A covariance counts as symmetric when ``|P - P^T| <= 1e-9 max|P|`` entry by entry: far
above the round-off of a filter's update (a few ulp of ``max|P|``), far below any asymmetry
that would be a mistake."""


def _index(P, i: int) -> str:
    """``[i, j]``: where the ``i``-th matrix of the flattened batch of ``P`` sits."""
    batch = P.shape[:-2]
    return "" if not batch else str([int(j) for j in np.unravel_index(i, batch)]).replace(" ", "")


def check_covariance(name: str, P) -> np.ndarray:
    """``P`` (shape (..., n, n)) when every matrix is symmetric (within
    :data:`SYMMETRY_TOLERANCE`) and positive definite (it has a Cholesky factor); otherwise a
    ValueError naming ``name`` and the first matrix that is not."""
    check_text("name", name)
    P = as_finite_array(name, P)
    if P.ndim < 2 or P.shape[-1] != P.shape[-2]:
        raise ValueError(f"{name} must be square matrices (..., n, n), got shape {P.shape}")
    flat = P.reshape((-1,) + P.shape[-2:])
    scale = np.abs(flat).max(axis=(1, 2), initial=0.0)
    asymmetry = np.abs(flat - flat.transpose(0, 2, 1)).max(axis=(1, 2), initial=0.0)
    bad = np.nonzero(asymmetry > SYMMETRY_TOLERANCE * scale)[0]
    if bad.size:
        i = bad[0]
        raise ValueError(f"{name}{_index(P, i)} must be symmetric (a covariance), got an "
                         f"asymmetry of {asymmetry[i]:.3g}")
    try:
        np.linalg.cholesky(flat)
    except np.linalg.LinAlgError:
        smallest = np.linalg.eigvalsh(flat).min(axis=1)
        i = int(np.argmax(smallest <= 0)) if np.any(smallest <= 0) else int(np.argmin(smallest))
        raise ValueError(f"{name}{_index(P, i)} must be positive definite (a covariance): its "
                         f"smallest eigenvalue is {smallest[i]:.3g}") from None
    return P


def nees_bounds(dim: int, runs: int = 1, confidence: float = 0.95):
    """The two-sided ``confidence`` interval of the NEES averaged over ``runs`` independent
    runs of a consistent filter of state dimension ``dim``: ``chi2(dim runs) / runs``."""
    dim = check_int("dim", dim, minimum=1)
    runs = check_int("runs", runs, minimum=1)
    confidence = check_real("confidence", confidence, positive=True)
    if confidence >= 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    lo, hi = stats.chi2.ppf([(1 - confidence) / 2, (1 + confidence) / 2], dim * runs)
    return float(lo / runs), float(hi / runs)


class KalmanCurrent:
    """The closed loop's estimator of the current: a Kalman filter on ``(p, V_c)``.

    At every sample it predicts with the model (3) and the input applied over the last
    interval, updates with the measured centre of mass, and hands the MPC the filtered
    position (with the measured link angles) and the estimated current ``V_c_hat``. The first
    measurement starts the filter: ``p_hat = z_0``, ``V_c_hat = initial_current``.

    Parameters
    ----------
    current : ignored
        Accepted so that it is built like every estimator (``cls(current, seed=...)``); the
        filter does not know the true current.
    seed : int
        Unused (the filter is deterministic given its measurements).
    measurement_std : float, optional
        sigma_r [m], the position noise the filter assumes; default the sensor's
        ``measurement_noise`` when built by :func:`snaketutor.simulation.simulate`, and never
        less than :data:`snaketutor.kalman.MIN_MEASUREMENT_STD`.
    process_std : float
        sigma_a [m/s^2] (:data:`snaketutor.kalman.DEFAULT_PROCESS_STD`): larger follows a
        changing current faster, and passes more of the measurement noise into the estimate.
    initial_current : (float, float)
        [m/s] the estimate before any measurement; default (0, 0), the "unknown current".
    initial_current_std : float
        [m/s] its standard deviation.
    measurement_noise : float
        sigma [m] of the sensor, used when ``measurement_std`` is not given.

    After a run you may read ``history`` (one dict per sample: ``t``, ``x``, ``P``, ``K``,
    ``innovation``), and at any time ``covariance`` (the last posterior covariance of
    ``(p_x, p_y, V_cx, V_cy)``) and ``filter`` (the filterpy object).

    Examples
    --------
    >>> kf = KalmanCurrent(process_std=0.2)
    >>> kf.reset(None)
    >>> q_hat, v_hat = kf.estimate(0.0, np.zeros(8))
    >>> v_hat
    array([0., 0.])
    """

    name = "kalman"
    """The filter's name in :data:`snaketutor.estimators.ESTIMATORS`."""

    def __init__(self, current=None, seed: int = 0, *, measurement_std: float | None = None,
                 process_std: float = DEFAULT_PROCESS_STD, initial_current=(0.0, 0.0),
                 initial_current_std: float = DEFAULT_INITIAL_CURRENT_STD,
                 measurement_noise: float = 0.0):
        check_int("seed", seed, minimum=0)
        noise = check_real("measurement_noise", measurement_noise, nonnegative=True)
        if measurement_std is None:
            measurement_std = noise
        self.measurement_std = max(check_real("measurement_std", measurement_std,
                                              nonnegative=True), MIN_MEASUREMENT_STD)
        self.process_std = check_real("process_std", process_std, nonnegative=True)
        self.initial_current = check_current("initial_current", initial_current)
        self.initial_current_std = check_real("initial_current_std", initial_current_std,
                                              positive=True)
        self.reset(None)

    def __repr__(self) -> str:
        return (f"KalmanCurrent(measurement_std={self.measurement_std:g}, "
                f"process_std={self.process_std:g})")

    def reset(self, q0) -> None:
        """Forget everything: the next measurement starts the filter (``q0``, the start, is
        not needed: None or a finite configuration)."""
        if q0 is not None:
            as_finite_array("q0", q0)
        self.filter = None
        self.history = []
        self._u = np.zeros(2)
        self._t = None

    @property
    def covariance(self):
        """The posterior covariance (4, 4) of ``(p_x, p_y, V_cx, V_cy)``; None before the
        first measurement."""
        return None if self.filter is None else self.filter.P.copy()

    def _start(self, z):
        kf = KalmanFilter(dim_x=4, dim_z=2, dim_u=2)
        kf.x = np.r_[z, self.initial_current].reshape(4, 1)
        r2 = self.measurement_std ** 2
        kf.P = np.diag([r2, r2, self.initial_current_std ** 2, self.initial_current_std ** 2])
        kf.R = r2 * np.eye(2)
        kf.H = np.hstack([np.eye(2), np.zeros((2, 2))])
        self.filter = kf
        self._dt = None

    def estimate(self, t: float, measurement):
        """Predict to ``t`` with the last applied input, update with the measured ``p``;
        return ``(q_hat, V_c_hat)``."""
        t = check_real("t", t)
        y = as_finite_array("measurement", measurement)
        if y.ndim != 1 or y.size < 4:
            raise ValueError(f"measurement must be a configuration (p_x, p_y, theta_1.."
                             f"theta_N), N >= 2, got shape {y.shape}")
        z = y[:2]
        innovation = np.zeros(2)
        if self.filter is None:
            self._start(z)
        else:
            kf = self.filter
            dt = t - self._t
            if dt <= 0:
                raise ValueError(f"t must increase between estimates, got {t} after {self._t}")
            if self._dt is None or abs(dt - self._dt) > 1e-12:
                kf.F, kf.B, _, kf.Q = transition_matrices(dt, self.process_std)
                self._dt = dt
            kf.predict(u=self._u.reshape(2, 1))
            kf.update(z.reshape(2, 1))
            innovation = kf.y[:, 0].copy()
        self._t = float(t)
        x = self.filter.x[:, 0].copy()
        self.history.append({"t": self._t, "x": x, "P": self.filter.P.copy(),
                             "K": self.filter.K.copy(), "innovation": innovation})
        q_hat = y.copy()
        q_hat[:2] = x[:2]
        return q_hat, x[2:].copy()

    def applied(self, u) -> None:
        """Remember ``u_p``, the commanded velocity of the centre of mass, for the next
        prediction."""
        u = as_finite_array("u", u)
        if u.ndim != 1 or u.size < 4:
            raise ValueError(f"u must be the input (u_px, u_py, u_theta1..), shape (N+2,), got "
                             f"shape {u.shape}")
        self._u = u[:2].copy()
