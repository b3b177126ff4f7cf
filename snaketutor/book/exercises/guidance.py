"""Self-checks of the guidance: the vector field (9) and the Lyapunov rate (10b).

:func:`check_guidance_vector` checks a student's field on the path (tangent, in the direction of
travel ``h``, of the length ``||grad Phi||``) and off it (the convergence term ``-k e grad Phi``);
:func:`check_lyapunov_rate` checks a student's ``Vdot = -k ||grad Phi||^2 e^2``. The points
on the path are found by Newton's method from seeded random starts, so any path can be used.

References
----------
(9) and (10) in the paper; :mod:`snaketutor.guidance`.
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from ..._validation import check_int
from ...guidance import check_direction, check_gain, guidance_vector, lyapunov_rate
from ...paper import PAPER
from ...paths import Path, check_path
from .checking import (
    ATOL,
    MAX_SAMPLES,
    RTOL,
    CheckPassed,
    ExerciseError,
    as_float_array,
    ask,
    check_answer,
    close,
    num,
    vec,
)

__all__ = ["check_guidance_vector", "check_lyapunov_rate"]


def _positional_arity(fn) -> int | None:
    """Number of positional parameters of ``fn`` (None if it takes *args or is opaque)."""
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return None
    count = 0
    for p in params:
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            return None
        if p.kind in (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD):
            count += 1
    return count


def _as_scalar(value, what: str) -> float:
    arr = as_float_array(value, what)
    if arr.size != 1:
        raise ExerciseError(f"{what} must be one number, got an array of shape {arr.shape}")
    return float(arr.ravel()[0])


def _as_pair(value, what: str, names=("chi_x", "chi_y")) -> tuple[float, float]:
    """A 2-vector answer (a pair, a list or an array of length 2) as two floats."""
    try:
        items = list(value)
    except TypeError:
        items = None
    if items is None or len(items) != 2:
        arr = as_float_array(value, what)
        if arr.size != 2:
            raise ExerciseError(
                f"{what} must be the pair ({names[0]}, {names[1]}), got shape {arr.shape}"
            )
        items = list(arr.ravel())
    return (_as_scalar(items[0], f"{what}'s {names[0]}"),
            _as_scalar(items[1], f"{what}'s {names[1]}"))


def _points_on_path(path: Path, rng, count: int, window: float = 3.0) -> list[tuple[float, float]]:
    """Points with ``Phi = 0`` found by Newton's method along the gradient from random starts."""
    found: list[tuple[float, float]] = []
    for _ in range(40 * count):
        if len(found) == count:
            break
        x, y = rng.uniform(-window, window, size=2)
        for _ in range(60):
            phi, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
            g2 = gx * gx + gy * gy
            if g2 < 1e-12 or abs(x) > 10 * window or abs(y) > 10 * window:
                break
            x, y = x - phi * gx / g2, y - phi * gy / g2
            if abs(phi) < 1e-14:
                break
        phi, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        if abs(phi) < 1e-12 and gx * gx + gy * gy > 1e-6 and max(abs(x), abs(y)) <= 2 * window:
            found.append((x, y))
    if len(found) < min(count, 2):
        raise ValueError(f"could not find points on the path {path!r} near the window "
                         f"[-{window}, {window}]^2 to check the answer at")
    return found


def _points_off_path(path: Path, rng, count: int, window: float = 3.0):
    """Random points with ``|Phi| > 0.05`` (clearly off the path) and a non-zero gradient."""
    pts = []
    while len(pts) < count:
        x, y = rng.uniform(-window, window, size=2)
        phi, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        if abs(phi) > 0.05 and gx * gx + gy * gy > 1e-4:
            pts.append((float(x), float(y)))
    return pts


def _where(x: float, y: float) -> str:
    return f"(x, y) = ({num(x)}, {num(y)})"


def _field_caller(fn, path: Path):
    """(call(x, y, k, h), takes_gains) for fn(x, y), fn(x, y, k, h) or fn(path, x, y, k, h)."""
    arity = _positional_arity(fn)
    if arity == 5:
        return (lambda x, y, k, h: ask(fn, (path, x, y, k, h),
                                       f"fn(path, {num(x)}, {num(y)}, k={num(k)}, h={h:g})")), True
    if arity == 4:
        return (lambda x, y, k, h: ask(fn, (x, y, k, h),
                                       f"fn({num(x)}, {num(y)}, k={num(k)}, h={h:g})")), True
    if arity in (2, None):
        return (lambda x, y, k, h: ask(fn, (x, y), f"fn({num(x)}, {num(y)})")), False
    raise TypeError(
        "fn must take (x, y), (x, y, k, h) or (path, x, y, k, h) -- like "
        f"snaketutor.guidance.guidance_vector -- but it takes {arity} positional arguments"
    )


def check_guidance_vector(fn, path: Path, k: float = PAPER.k, h: int = PAPER.h, *,
                          samples: int = 6,
                          seed: int = 0) -> CheckPassed:
    """Check your guidance field ``chi = h R(pi/2) grad Phi - k e grad Phi`` ((9) in the paper).

    The field is checked on the path, where it must be tangent to it (``chi . grad Phi = 0``),
    point in the direction of travel ``h`` and have the length ``||grad Phi||``; and off the
    path, where its convergence term ``-k e grad Phi`` (``e = Phi``) must pull the point back.

    Parameters
    ----------
    fn : callable
        Your field, as ``fn(x, y)`` (for the ``k`` and ``h`` given here), ``fn(x, y, k, h)``
        or ``fn(path, x, y, k, h)`` (as :func:`snaketutor.guidance.guidance_vector`); it is
        called with floats and returns the pair ``(chi_x, chi_y)``. A function that takes
        ``k`` and ``h`` is also checked with the other direction ``-h`` and with ``k / 2``.
    path : Path
        The path, e.g. ``Sinusoid()``.
    k : float, default 2.7
        The guidance gain, ``> 0`` (the paper's 2.7).
    h : {-1, 1}, default -1
        The direction of travel (for the paper's sinusoid, -1 travels towards +x).
    samples : int, default 6
        Points on the path and points off it.
    seed : int, default 0
        Seed of the random points.

    Returns
    -------
    CheckPassed

    Raises
    ------
    ExerciseError
        Saying what is wrong: "your field is not tangent to the path at (x, y) = ...", "wrong
        direction of travel h", "the convergence term has the wrong sign", "your convergence
        term has the gain 1 instead of k = 2.7", or where the field differs.

    References
    ----------
    (9) in the paper; :func:`snaketutor.guidance.guidance_vector`.

    Examples
    --------
    >>> import numpy as np
    >>> from snaketutor.paths import Sinusoid
    >>> path = Sinusoid()                      # Phi = y - sin x, grad Phi = (-cos x, 1)
    >>> def chi(x, y):
    ...     e, gx, gy = y - np.sin(x), -np.cos(x), 1.0
    ...     h, k = -1, 2.7
    ...     return -h * gy - k * e * gx, h * gx - k * e * gy
    >>> check_guidance_vector(chi, path)
    Correct: your field agrees with (9) at 6 points on the path and 6 off it (k = 2.7, h = -1).
    >>> def chi_plus(x, y):                    # + k e grad Phi: pushes away from the path
    ...     e, gx, gy = y - np.sin(x), -np.cos(x), 1.0
    ...     return 1.0 + 2.7 * e * gx, -gx + 2.7 * e * gy
    >>> check_guidance_vector(chi_plus, path)
    Traceback (most recent call last):
    ...
    snaketutor.book.exercises.ExerciseError: the convergence term has the wrong sign: ...
    """
    check_answer("fn", fn)
    check_path(path)
    k = check_gain(k)
    h = check_direction(h)
    samples = check_int("samples", samples, minimum=1, maximum=MAX_SAMPLES)
    call, takes_gains = _field_caller(fn, path)
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
    on = _points_on_path(path, rng, samples)
    off = _points_off_path(path, rng, samples)
    cases = [(k, h)] + ([(k, -h), (0.5 * k, h)] if takes_gains else [])
    for kk, hh in cases:
        _check_field(call, path, kk, hh, on, off, takes_gains)
    extra = " (and with -h and k/2)" if takes_gains else ""
    return CheckPassed(
        f"Correct: your field agrees with (9) at {len(on)} points on the path and {len(off)} "
        f"off it (k = {num(k)}, h = {h:g}){extra}."
    )


def _check_field(call, path, k, h, on, off, takes_gains) -> None:
    settings = f" (k = {num(k)}, h = {h:g})" if takes_gains else ""
    for x, y in on:  # on the path only the tangential term h R(pi/2) grad Phi is left
        cx, cy = _as_pair(call(x, y, k, h), "your field")
        _, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        gnorm = math.hypot(gx, gy)
        tx, ty = -gy / gnorm, gx / gnorm          # R(pi/2) grad Phi / ||grad Phi||
        normal = (cx * gx + cy * gy) / gnorm      # component along grad Phi
        along = cx * tx + cy * ty                  # component along R(pi/2) grad Phi
        size = max(math.hypot(cx, cy), gnorm)
        if abs(normal) > 1e-6 * size + ATOL:
            for hh in (h, -h):  # a convergence term that does not vanish on the path?
                nx, ny = cx - (-hh * gy), cy - hh * gx
                if close((nx, ny), (-k * gx, -k * gy)) or close((nx, ny), (k * gx, k * gy)):
                    raise ExerciseError(
                        "your convergence term is not scaled by the error: (9) has -k e grad "
                        f"Phi with e = Phi(x, y), which vanishes on the path, but at "
                        f"{_where(x, y)} on the path yours is {vec((nx, ny))}{settings}"
                    )
            raise ExerciseError(
                f"your field is not tangent to the path at {_where(x, y)}{settings}: there "
                f"Phi = 0, so chi = h R(pi/2) grad Phi must be perpendicular to grad Phi = "
                f"{vec((gx, gy))}, but your chi = {vec((cx, cy))} has chi . grad Phi = "
                f"{num(normal * gnorm)}"
            )
        if along * h < 0:
            raise ExerciseError(
                f"wrong direction of travel h: at {_where(x, y)} on the path your field points "
                f"along {'-' if h > 0 else '+'}R(pi/2) grad Phi, the direction of h = {-h:g}, "
                f"but h = {h:g} was asked for{settings}"
            )
        if not math.isclose(abs(along), gnorm, rel_tol=1e-6):
            raise ExerciseError(
                f"on the path at {_where(x, y)} your field has the length {num(abs(along))}, "
                f"but h R(pi/2) grad Phi has the length ||grad Phi|| = {num(gnorm)}"
                f"{settings}: (9) does not normalise the gradient"
            )
    for x, y in off:  # off the path: the convergence term -k e grad Phi
        cx, cy = _as_pair(call(x, y, k, h), "your field")
        e, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        rx, ry = (float(v) for v in guidance_vector(path, x, y, k, h))
        if close((cx, cy), (rx, ry)):
            continue
        # the student's convergence part, with the (already checked) tangential part removed
        nx, ny = cx - (-h * gy), cy - h * gx
        g2 = gx * gx + gy * gy
        gain = -(nx * gx + ny * gy) / (e * g2)      # best k_s in  n = -k_s e grad Phi
        fits = close((nx, ny), (-gain * e * gx, -gain * e * gy))
        where = f" at {_where(x, y)}, where e = Phi = {num(e)}{settings}"
        if fits and math.isclose(gain, -k, rel_tol=1e-6):
            raise ExerciseError(
                "the convergence term has the wrong sign: (9) has -k e grad Phi, which points "
                "down the potential towards the path; yours (+k e grad Phi) pushes the point "
                "away from it" + where
            )
        if fits and abs(gain) < 1e-9:
            raise ExerciseError(
                "your field has no convergence term: off the path (9) adds -k e grad Phi, "
                "which brings the point back to the path" + where
            )
        if fits:
            raise ExerciseError(
                f"your convergence term has the gain {num(gain)} instead of k = {num(k)}: "
                f"(9) has -k e grad Phi" + where
            )
        if close((nx, ny), (-k * gx, -k * gy)):
            raise ExerciseError(
                "your convergence term is not scaled by the error: (9) has -k e grad Phi with "
                "e = Phi(x, y), which vanishes on the path" + where
            )
        raise ExerciseError(
            f"your field differs from (9) off the path{where}: expected chi = {vec((rx, ry))}, "
            f"got {vec((cx, cy))}"
        )


def check_lyapunov_rate(fn, path: Path, k: float = PAPER.k, *, samples: int = 8,
                        seed: int = 0) -> CheckPassed:
    """Check your ``Vdot = -k ||grad Phi||^2 e^2`` ((10b) in the paper) along the field (9).

    Parameters
    ----------
    fn : callable
        Your rate, as ``fn(x, y)`` (for the ``k`` given here) or ``fn(x, y, k)`` (then also
        checked with ``2 k``); called with floats, it returns one number.
    path : Path
        The path.
    k : float, default 2.7
        The guidance gain, ``> 0``.
    samples : int, default 8
        Points off the path (and half as many on it).
    seed : int, default 0
        Seed of the random points.

    Returns
    -------
    CheckPassed

    Raises
    ------
    ExerciseError
        Saying what is wrong: "your Vdot is positive at ...", "your Vdot is not zero on the
        path", "twice (10b)", "||grad Phi|| where (10b) has ||grad Phi||^2", "e where (10b)
        has e^2", "the gain k is missing", or where it differs.

    References
    ----------
    (10) in the paper; :func:`snaketutor.guidance.lyapunov_rate`.

    Examples
    --------
    >>> import numpy as np
    >>> from snaketutor.paths import Sinusoid
    >>> def vdot(x, y):
    ...     e, gx, gy = y - np.sin(x), -np.cos(x), 1.0
    ...     return -2.7 * (gx**2 + gy**2) * e**2
    >>> check_lyapunov_rate(vdot, Sinusoid())
    Correct: your Vdot agrees with (10b) at 8 points off the path and 4 on it (k = 2.7).
    >>> check_lyapunov_rate(lambda x, y: 2 * vdot(x, y), Sinusoid())
    Traceback (most recent call last):
    ...
    snaketutor.book.exercises.ExerciseError: your Vdot is 2 times (10b): ...
    """
    check_answer("fn", fn)
    check_path(path)
    k = check_gain(k)
    samples = check_int("samples", samples, minimum=1, maximum=MAX_SAMPLES)
    arity = _positional_arity(fn)
    takes_k = arity == 3
    if arity not in (2, 3, None):
        raise TypeError(f"fn must take (x, y) or (x, y, k), but it takes {arity} "
                        "positional arguments")
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
    on = _points_on_path(path, rng, max(2, samples // 2))
    off = _points_off_path(path, rng, samples)
    for kk in ([k, 2 * k] if takes_k else [k]):
        def call(x, y, kk=kk):
            args = (x, y, kk) if takes_k else (x, y)
            shown = f"fn({num(x)}, {num(y)}" + (f", {num(kk)})" if takes_k else ")")
            return _as_scalar(ask(fn, args, shown), "your Vdot")
        _check_rate(call, path, kk, on, off, takes_k)
    extra = " (and with 2 k)" if takes_k else ""
    return CheckPassed(
        f"Correct: your Vdot agrees with (10b) at {len(off)} points off the path and {len(on)} "
        f"on it (k = {num(k)}){extra}."
    )


def _check_rate(call, path, k, on, off, takes_k) -> None:
    setting = f" (k = {num(k)})" if takes_k else ""
    for x, y in on:
        v = call(x, y)
        if abs(v) > 1e-9:
            raise ExerciseError(
                f"your Vdot is not zero on the path at {_where(x, y)} (Phi = 0 there): got "
                f"{num(v)}, but V = e^2/2 has a minimum on the path{setting}"
            )
    values = [(x, y, call(x, y)) for x, y in off]
    refs = [float(lyapunov_rate(path, x, y, k)) for x, y, _ in values]
    got = np.array([v for *_, v in values])
    ref = np.array(refs)
    if not close(got, ref):
        parts = [path.phi_and_grad(x, y) for x, y, _ in values]
        e = np.array([float(p[0]) for p in parts])
        g2 = np.array([float(p[1]) ** 2 + float(p[2]) ** 2 for p in parts])
        wrong = {
            "your Vdot has the wrong sign: along the field (9), V = e^2/2 decreases, "
            "Vdot = -k ||grad Phi||^2 e^2 <= 0": -ref,
            "you used ||grad Phi|| where (10b) has ||grad Phi||^2 (Vdot = e grad Phi^T chi "
            "and grad Phi^T grad Phi = ||grad Phi||^2)": -k * np.sqrt(g2) * e**2,
            "you used e where (10b) has e^2: Vdot = e edot, and edot = -k ||grad Phi||^2 e":
                -k * g2 * e,
            "the gain k is missing: (10b) is Vdot = -k ||grad Phi||^2 e^2": -g2 * e**2,
        }
        for message, w in wrong.items():
            if close(got, w):
                raise ExerciseError(message + setting)
        ratio = got / ref
        if np.allclose(ratio, ratio[0], rtol=1e-6) and not math.isclose(ratio[0], 1.0):
            factor = float(ratio[0])
            hint = (" -- with V = e^2/2, Vdot = e edot (not 2 e edot)" if math.isclose(factor, 2.0)
                    else " -- V = e^2/2 gives Vdot = e edot" if math.isclose(factor, 0.5) else "")
            raise ExerciseError(f"your Vdot is {num(factor)} times (10b): Vdot = -k ||grad Phi||^2 "
                                f"e^2{hint}{setting}")
        positive = np.flatnonzero(got > ATOL)
        if positive.size:
            x, y, v = values[int(positive[0])]
            raise ExerciseError(
                f"your Vdot is positive at {_where(x, y)}: {num(v)} > 0, but along the guidance "
                f"field V = e^2/2 must decrease (Vdot = -k ||grad Phi||^2 e^2 <= 0){setting}"
            )
        i = int(np.argmax(~np.isclose(got, ref, rtol=RTOL, atol=ATOL)))
        x, y, v = values[i]
        raise ExerciseError(
            f"your Vdot differs from (10b) at {_where(x, y)}: expected {num(ref[i])}, got "
            f"{num(v)}{setting}"
        )
