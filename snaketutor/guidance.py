"""The guidance vector field (9) and its Lyapunov function (10), for numpy and CasADi.

For a path ``P = {Phi = 0}`` ((6)) the field

    chi(xi) = h R(pi/2) grad Phi(xi) - k e(xi) grad Phi(xi),   e = Phi        ((9) in the paper)

has a tangential part ``h R(pi/2) grad Phi`` (perpendicular to the gradient, so along the level
sets of ``Phi``: it travels the path) and a normal part ``-k Phi grad Phi`` (down the potential
towards the path). Along its integral curves ``xi' = chi`` the Lyapunov function ``V = e^2 / 2``
decreases at the rate ``Vdot = -k ||grad Phi||^2 e^2`` ((10)).

Direction: ``R(pi/2) (a, b) = (-b, a)``. For the paper's ``Phi = y - sin x``,
``grad Phi = (-cos x, 1)`` and ``h R(pi/2) grad Phi = h (-1, -cos x)``: ``h = -1`` travels the
sinusoid towards ``+x``, ``h = +1`` towards ``-x``.

References
----------
(8), (9) and (10) in the paper; Yao and Cao (2020); Kapitanyuk et al. (2018).
"""

from __future__ import annotations

import math
import numbers

import casadi as ca
import numpy as np

from ._validation import SYMBOLIC_TYPES, as_finite_array, check_limit, check_real
from .model import rk4_step
from .paths import check_path

__all__ = [
    "rotation_matrix",
    "guidance_vector",
    "lyapunov_function",
    "lyapunov_rate",
    "integral_curve",
    "DivergedError",
    "check_gain",
    "check_direction",
]


def rotation_matrix(alpha):
    """The 2D rotation matrix ``R(alpha)`` of Section 2.1 of the paper.

    Parameters
    ----------
    alpha : float, array_like or CasADi SX/MX scalar
        Angle [rad].

    Returns
    -------
    ndarray, shape (..., 2, 2), or CasADi 2 x 2 matrix
        ``[[cos a, -sin a], [sin a, cos a]]``.

    References
    ----------
    Section 2.1 and (9) (with ``alpha = pi/2``) in the paper.

    Examples
    --------
    >>> rotation_matrix(np.pi / 2).round(12) @ np.array([1.0, 2.0])
    array([-2.,  1.])
    """
    if isinstance(alpha, SYMBOLIC_TYPES):
        if alpha.numel() != 1:
            raise ValueError(f"alpha must be a CasADi scalar, got shape {alpha.shape}")
        c, s = ca.cos(alpha), ca.sin(alpha)
        return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))
    a = as_finite_array("alpha", alpha)
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def check_gain(k) -> float:
    """``k`` as a float; raise unless it is a finite real number ``> 0`` (the gain of (9))."""
    if isinstance(k, SYMBOLIC_TYPES):
        raise TypeError("k must be a real number > 0 (the guidance gain of (9)), "
                        "not a CasADi symbol")
    return check_real("k", k, positive=True)


def check_direction(h) -> float:
    """``h`` as ``1.0`` or ``-1.0``; raise for anything else (0, 2, True, nan...)."""
    if isinstance(h, bool) or not isinstance(h, numbers.Real):
        raise TypeError(
            f"h must be 1 or -1 (the direction of travel in (9)), got {h!r} ({type(h).__name__})"
        )
    if h not in (1, -1):
        raise ValueError(
            f"h must be 1 or -1 (the direction of travel in (9)), got {h!r}; "
            "for the paper's sinusoid h = -1 travels towards +x"
        )
    return float(h)


def guidance_vector(path, x, y, k, h):
    """The guidance vector field ``chi = h R(pi/2) grad Phi - k Phi grad Phi``, (9) in the paper.

    With ``grad Phi = (Phi_x, Phi_y)`` and ``R(pi/2) (a, b) = (-b, a)``:
    ``chi_x = -h Phi_y - k Phi Phi_x`` and ``chi_y = h Phi_x - k Phi Phi_y``.

    Parameters
    ----------
    path : Path
        The path (its potential ``Phi``).
    x, y : float, array_like or CasADi SX/MX
        Where to evaluate the field [m] (numpy inputs broadcast).
    k : float
        Guidance gain ``k > 0`` [1/(s m^2)-ish: ``k Phi grad Phi`` must be a velocity]; the
        paper uses ``k = 2.7``.
    h : {1, -1}
        Direction of travel along the path.

    Returns
    -------
    chi_x, chi_y : floats, ndarrays (broadcast shape) or CasADi expressions
        The desired velocity [m/s].

    Raises
    ------
    TypeError, ValueError
        For a ``path`` that is not a :class:`~snaketutor.paths.Path`, ``k <= 0`` or not finite,
        ``h`` not 1 or -1, non-finite points.

    References
    ----------
    (9) in the paper.

    Examples
    --------
    On the paper's path, at the origin, ``h = -1`` points along the path towards ``+x``:

    >>> from snaketutor.paths import Sinusoid
    >>> [float(c) for c in guidance_vector(Sinusoid(), 0.0, 0.0, k=2.7, h=-1)]
    [1.0, 1.0]
    """
    check_path(path)
    k = check_gain(k)
    h = check_direction(h)
    phi, gx, gy = path.phi_and_grad(x, y)
    # chi = h R(pi/2) grad Phi - k e grad Phi, R(pi/2)(a, b) = (-b, a)   (9)
    chi_x = -h * gy - k * phi * gx
    chi_y = h * gx - k * phi * gy
    return chi_x, chi_y


def lyapunov_function(path, x, y):
    """``V = e^2 / 2`` with ``e = Phi(x, y)``, the Lyapunov function of (10) in the paper."""
    check_path(path)
    phi = path.phi(x, y)
    return 0.5 * phi * phi


def lyapunov_rate(path, x, y, k):
    """``Vdot = -k ||grad Phi||^2 e^2`` along the integral curves of (9), (10b) in the paper.

    Parameters
    ----------
    path : Path
    x, y : float, array_like or CasADi SX/MX
    k : float
        Guidance gain, ``> 0``.

    Returns
    -------
    float, ndarray or CasADi expression
        ``dV/dt`` [m^2/s-ish]; never positive, zero exactly on the path and where
        ``grad Phi = 0``. It does not depend on ``h``.

    References
    ----------
    (10b) in the paper; :func:`snaketutor.symbolic.derive_lyapunov` derives it.

    Examples
    --------
    >>> from snaketutor.paths import Sinusoid
    >>> float(lyapunov_rate(Sinusoid(), 0.0, 1.0, k=2.0))   # -2 * (1 + 1) * 1
    -4.0
    """
    check_path(path)
    k = check_gain(k)
    phi, gx, gy = path.phi_and_grad(x, y)
    return -k * (gx * gx + gy * gy) * phi * phi   # (10b)


class DivergedError(ValueError, FloatingPointError):
    """An integral curve of the guidance field left every reasonable bound (too long a step)."""


def integral_curve(path, xi0, k, h, duration, dt):
    """Integrate ``xi' = chi(xi)`` ((9)) with RK4 from ``xi0``.

    Parameters
    ----------
    path : Path
    xi0 : array_like, shape (2,) or (m, 2)
        Start point(s) [m]; several starts are integrated together.
    k : float
        Gain ``> 0``.
    h : {1, -1}
        Direction of travel.
    duration : float
        Length of the time interval [s], ``> 0``.
    dt : float
        Largest step [s], ``> 0``: the interval is cut into ``n = ceil(duration / dt)`` equal
        steps of ``duration / n`` (exactly ``dt`` when it divides ``duration``).

    Returns
    -------
    t : ndarray, shape (n+1,)
        Times [s].
    xi : ndarray, shape (n+1, 2) or (n+1, m, 2)
        Points of the curve(s) [m].

    References
    ----------
    (9) in the paper; :func:`snaketutor.model.rk4_step`.

    Examples
    --------
    >>> from snaketutor.paths import Sinusoid
    >>> t, xi = integral_curve(Sinusoid(), (-1.0, -1.0), k=2.7, h=-1, duration=5.0, dt=0.01)
    >>> bool(abs(Sinusoid().phi(*xi[-1])) < 1e-5)
    True
    """
    check_path(path)
    k = check_gain(k)
    h = check_direction(h)
    duration = check_real("duration", duration, positive=True)
    dt = check_real("dt", dt, positive=True)
    xi0 = as_finite_array("xi0", xi0, last_dim=2)
    if xi0.ndim > 2:
        raise ValueError(f"xi0 must have shape (2,) or (m, 2), got {xi0.shape}")
    ratio = duration / dt
    n = check_limit("max_integration_steps", "dt",
                    max(1, math.ceil(ratio - 1e-9)) if math.isfinite(ratio) else math.inf,
                    what="duration / dt steps")
    step = duration / n

    def field(xi, _u):
        cx, cy = guidance_vector(path, xi[..., 0], xi[..., 1], k, h)
        return np.stack([cx, cy], axis=-1)

    xi = np.empty((n + 1, *xi0.shape))
    xi[0] = xi0
    bound = 1e6 * (1.0 + float(np.abs(xi0).max()))   # [m] far beyond any convergent curve
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(n):
            try:
                nxt = rk4_step(field, xi[i], None, step)
                finite = bool(np.all(np.abs(nxt) <= bound))
            except ValueError:  # a stage point overflowed: guidance_vector refuses it
                finite = False
            if not finite:
                raise DivergedError(
                    f"the integral curve diverged at t = {(i + 1) * step:.3g} s (it left "
                    f"|xi| <= {bound:g} m): the step {step:.3g} s is too long for k = {k:g} "
                    "from this start (RK4 is stable for about k |grad Phi|^2 dt < 2.8); "
                    "reduce dt"
                )
            xi[i + 1] = nxt
    return np.linspace(0.0, duration, n + 1), xi
