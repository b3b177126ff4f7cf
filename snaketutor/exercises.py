"""Self-checks for the book's exercises: your answer against the package, in words.

Each ``check_*`` function takes a student's answer (a function or a value), evaluates it at
several seeded points against the package's implementation of the same equation of the paper,
and either returns a short success message or raises :class:`ExerciseError` with a message that
says *what* is wrong ("your K has the wrong sign in row 2", "your field is not tangent to the
path at (x, y) = (0.5, 0.479)", "you used the full link length 2 l"), never a bare
``AssertionError``. Typical mistakes are recognised by comparing the answer with deliberately
wrong variants of the formula.

A chapter's solution cell calls the check on the reference solution, so the build checks both
the solution and the checker::

    from snaketutor.exercises import check_k_matrix
    check_k_matrix(my_K)            # -> "Correct: ..." or ExerciseError("...")

The points are drawn from ``numpy.random.default_rng(seed)`` (``seed=0`` by default), so a
message is the same at every run.

References
----------
(4) ``check_link_positions``, text below (4) ``check_k_matrix``, (9) ``check_guidance_vector``,
(10b) ``check_lyapunov_rate`` and Section 4 (RK4) ``check_rk4_step`` in the paper.
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from ._validation import check_int, check_real
from .guidance import check_direction, check_gain, guidance_vector, lyapunov_rate
from .kinematics import addition_matrix, difference_matrix, k_matrix, link_positions
from .model import kinematic_model, rk4_step
from .paths import Path, check_path

__all__ = [
    "ExerciseError",
    "CheckPassed",
    "check_k_matrix",
    "check_link_positions",
    "check_guidance_vector",
    "check_lyapunov_rate",
    "check_rk4_step",
]

RTOL = 1e-8   # relative tolerance of every comparison (answers are exact formulas)
ATOL = 1e-10  # absolute tolerance, for entries that are zero


class ExerciseError(AssertionError):
    """An exercise answer is wrong; the message says what is wrong, in words.

    A subclass of ``AssertionError``, so a failed check reads like a failed ``assert`` in a
    notebook and in pytest, but its message is always specific.
    """


class CheckPassed(str):
    """The message of a passed check (a ``str`` that shows without quotes in a notebook).

    Examples
    --------
    >>> CheckPassed("Correct.")
    Correct.
    """

    def __repr__(self) -> str:
        return str(self)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------

def _g(value) -> str:
    """A number in 4 significant digits, without numpy's ``np.float64(...)`` wrapper."""
    value = float(value)
    if value == 0.0:
        return "0"
    return f"{value:.4g}"


def _vec(values) -> str:
    return "(" + ", ".join(_g(v) for v in np.ravel(values)) + ")"


def _close(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=RTOL, atol=ATOL))


def _check_callable(name: str, fn) -> None:
    if not callable(fn):
        raise TypeError(f"{name} must be a function (your answer), got {type(fn).__name__}")


def _call(fn, args, described: str):
    """Call the student's function; turn any exception into a message naming the call."""
    try:
        return fn(*args)
    except ExerciseError:
        raise
    except Exception as exc:  # the student's code may raise anything: report it in words
        raise ExerciseError(
            f"your function raised {type(exc).__name__}: {exc} -- when called as {described}"
        ) from exc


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


def _as_float_array(value, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ExerciseError(
            f"{what} is not an array of numbers: got {type(value).__name__} {value!r:.80}"
        ) from None
    if not np.all(np.isfinite(arr)):
        raise ExerciseError(f"{what} contains nan or inf: {arr!r:.200}")
    return arr


def _as_scalar(value, what: str) -> float:
    arr = _as_float_array(value, what)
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
        arr = _as_float_array(value, what)
        if arr.size != 2:
            raise ExerciseError(
                f"{what} must be the pair ({names[0]}, {names[1]}), got shape {arr.shape}"
            )
        items = list(arr.ravel())
    return _as_scalar(items[0], f"{what}'s {names[0]}"), _as_scalar(items[1], f"{what}'s {names[1]}")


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
    return f"(x, y) = ({_g(x)}, {_g(y)})"


# --------------------------------------------------------------------------------------------
# K = A^T (D D^T)^{-1} D
# --------------------------------------------------------------------------------------------

def _k_mistakes(n: int) -> dict[str, np.ndarray]:
    A, D = addition_matrix(n), difference_matrix(n)
    DDt = D @ D.T
    return {
        "you computed K^T (rows and columns swapped, which is also what swapping A and D gives): "
        "K = A^T (D D^T)^{-1} D, and (4) uses its transpose K^T": k_matrix(n).T,
        "your K has the wrong sign everywhere: it equals -K, and K = A^T (D D^T)^{-1} D": -k_matrix(n),
        "you multiplied by D D^T instead of its inverse: K = A^T (D D^T)^{-1} D": A.T @ DDt @ D,
        "you used (A A^T)^{-1} where K has (D D^T)^{-1}: K = A^T (D D^T)^{-1} D":
            A.T @ np.linalg.solve(A @ A.T, D),
    }


def _diagnose_k(answer, n: int) -> None:
    K = k_matrix(n)
    where = f" for N = {n}"
    Ks = _as_float_array(answer, f"your K{where}")
    if Ks.shape != (n, n):
        hint = ""
        if Ks.shape == (n - 1, n):
            hint = " ((N-1) x N is the shape of A and D; K = A^T (D D^T)^{-1} D is N x N)"
        elif Ks.shape == (n - 1, n - 1):
            hint = " ((N-1) x (N-1) is the shape of D D^T; K = A^T (D D^T)^{-1} D is N x N)"
        raise ExerciseError(f"wrong shape: expected {(n, n)}{where}, got {Ks.shape}{hint}")
    if _close(Ks, K):
        return
    for message, wrong in _k_mistakes(n).items():
        if _close(Ks, wrong):
            raise ExerciseError(message + where)
    row_ok = [_close(Ks[i], K[i]) for i in range(n)]
    row_negated = [not row_ok[i] and _close(Ks[i], -K[i]) for i in range(n)]
    bad_rows = [i for i in range(n) if not row_ok[i]]
    if bad_rows and all(row_negated[i] for i in bad_rows):
        rows = " and ".join(str(i + 1) for i in bad_rows)
        raise ExerciseError(
            f"your K has the wrong sign in row{'s' if len(bad_rows) > 1 else ''} {rows}{where}: "
            f"the other rows are right"
        )
    diff = ~np.isclose(Ks, K, rtol=RTOL, atol=ATOL)
    i, j = (int(v) for v in np.argwhere(diff)[0])
    raise ExerciseError(
        f"row {i + 1} differs from K = A^T (DD^T)^{{-1}} D at column {j + 1}{where}: "
        f"expected {_g(K[i, j])}, got {_g(Ks[i, j])} (rows and columns counted from 1)"
    )


def check_k_matrix(K_or_function, n: int = 6) -> CheckPassed:
    """Check a matrix ``K = A^T (D D^T)^{-1} D``, or a function ``n -> K``.

    Parameters
    ----------
    K_or_function : array_like, shape (n, n), or callable
        Your ``K`` for ``N = n`` links, or your function ``K(N)``, which is then checked for
        ``N = n`` and for ``N = 2, 3, 5`` (a function must work for every ``N``).
    n : int, default 6
        The number of links the matrix is for (``n >= 2``).

    Returns
    -------
    CheckPassed
        A success message.

    Raises
    ------
    ExerciseError
        Saying what is wrong: "wrong shape: expected (6, 6), got (5, 6)", "your K has the wrong
        sign in row 2", "you computed K^T", "row 3 differs from K = A^T (DD^T)^{-1} D at
        column 2: expected ..., got ...".
    TypeError, ValueError
        If ``n`` is not an integer ``>= 2``.

    References
    ----------
    The text below (4) in the paper; :func:`snaketutor.kinematics.k_matrix`.

    Examples
    --------
    >>> import numpy as np
    >>> from snaketutor.kinematics import addition_matrix, difference_matrix
    >>> A, D = addition_matrix(6), difference_matrix(6)
    >>> check_k_matrix(A.T @ np.linalg.inv(D @ D.T) @ D)
    Correct: your K equals A^T (D D^T)^{-1} D for N = 6.
    >>> wrong = A.T @ np.linalg.inv(D @ D.T) @ D
    >>> wrong[1] *= -1
    >>> check_k_matrix(wrong)
    Traceback (most recent call last):
    ...
    snaketutor.exercises.ExerciseError: your K has the wrong sign in row 2 for N = 6: the other rows are right
    """
    n = check_int("n", n, minimum=2)
    if callable(K_or_function):
        sizes = [n] + [m for m in (2, 3, 5) if m != n]
        for m in sizes:
            _diagnose_k(_call(K_or_function, (m,), f"K({m})"), m)
        listed = ", ".join(str(m) for m in sizes)
        return CheckPassed(f"Correct: your function gives K = A^T (D D^T)^{{-1}} D for N = {listed}.")
    _diagnose_k(K_or_function, n)
    return CheckPassed(f"Correct: your K equals A^T (D D^T)^{{-1}} D for N = {n}.")


# --------------------------------------------------------------------------------------------
# forward kinematics (4)
# --------------------------------------------------------------------------------------------

def _fk_variants(q: np.ndarray, l: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The package's (4) and typical wrong versions of it, as (X, Y) pairs."""
    n = q.size - 2
    K = k_matrix(n)
    px, py, th = q[0], q[1], q[2:]
    c, s = np.cos(th), np.sin(th)
    e = np.ones(n)
    right = link_positions(q, l)  # the package's (4)
    return {
        "right": right,
        "you used the full link length 2 l: in (4) l is HALF the length of a link":
            (-2 * l * K.T @ c + e * px, -2 * l * K.T @ s + e * py),
        "you used l / 2: in (4) l is already half the length of a link":
            (-0.5 * l * K.T @ c + e * px, -0.5 * l * K.T @ s + e * py),
        "you used K instead of K^T: (4) is X = -l K^T cos(theta) + e p_x":
            (-l * K @ c + e * px, -l * K @ s + e * py),
        "you left out + e p: (4) adds the centre of mass, X = -l K^T cos(theta) + e p_x and "
        "Y = -l K^T sin(theta) + e p_y":
            (-l * K.T @ c, -l * K.T @ s),
        "the sign of the l K^T term is wrong: (4) is X = -l K^T cos(theta) + e p_x":
            (l * K.T @ c + e * px, l * K.T @ s + e * py),
        "cos and sin are swapped: X uses cos(theta) and Y uses sin(theta) in (4)":
            (-l * K.T @ s + e * px, -l * K.T @ c + e * py),
        "you returned (Y, X): return the pair in the order (X, Y)": (right[1], right[0]),
        "your links are in reverse order: index 0 is the tail link (link 1), index N-1 the head":
            (right[0][::-1], right[1][::-1]),
    }


def check_link_positions(fn, n: int = 6, l: float = 0.2, *, samples: int = 5,
                         seed: int = 0) -> CheckPassed:
    """Check your forward kinematics ``fn(q, l) -> (X, Y)`` against (4) in the paper.

    ``X = -l K^T cos(theta) + e p_x`` and ``Y = -l K^T sin(theta) + e p_y``: the centres of the
    links, tail (index 0) to head (index N-1), for ``q = (p_x, p_y, theta_1, ..., theta_N)``.

    Parameters
    ----------
    fn : callable
        Your function ``fn(q, l)``: ``q`` a numpy array of length ``N + 2``, ``l`` half the
        length of a link [m]; it returns the pair ``(X, Y)`` of arrays of length ``N``.
    n : int, default 6
        Number of links; ``fn`` is also checked with 3 links (it must work for every ``N``).
    l : float, default 0.2
        Half the length of a link [m], ``> 0``.
    samples : int, default 5
        Random configurations per number of links.
    seed : int, default 0
        Seed of the random configurations.

    Returns
    -------
    CheckPassed

    Raises
    ------
    ExerciseError
        Saying what is wrong: "you used the full link length 2 l", "you used K instead of K^T",
        "you left out + e p", "the sign of the l K^T term is wrong", "cos and sin are
        swapped", ..., or where the first wrong entry is.

    References
    ----------
    (4) in the paper; :func:`snaketutor.kinematics.link_positions`.

    Examples
    --------
    >>> import numpy as np
    >>> from snaketutor.kinematics import k_matrix
    >>> def fk(q, l):
    ...     K = k_matrix(len(q) - 2)
    ...     return -l * K.T @ np.cos(q[2:]) + q[0], -l * K.T @ np.sin(q[2:]) + q[1]
    >>> check_link_positions(fk)
    Correct: your forward kinematics agree with (4) at 10 random configurations (N = 6 and 3).
    >>> def fk_no_p(q, l):
    ...     K = k_matrix(len(q) - 2)
    ...     return -l * K.T @ np.cos(q[2:]), -l * K.T @ np.sin(q[2:])
    >>> check_link_positions(fk_no_p)
    Traceback (most recent call last):
    ...
    snaketutor.exercises.ExerciseError: you left out + e p: (4) adds the centre of mass, ...
    """
    _check_callable("fn", fn)
    n = check_int("n", n, minimum=2)
    l = check_real("l", l, positive=True)
    samples = check_int("samples", samples, minimum=1)
    rng = np.random.default_rng(seed)
    sizes = [n] + ([3] if n != 3 else [2])
    count = 0
    for m in sizes:
        for _ in range(samples):
            # p away from 0 and angles of a generic shape, so that mistakes cannot hide
            q = np.concatenate([rng.uniform(0.5, 2.0, 2) * rng.choice([-1, 1], 2),
                                rng.uniform(-1.2, 1.2, m)])
            _check_fk_at(fn, q.copy(), q, l)
            count += 1
    listed = " and ".join(str(m) for m in sizes)
    return CheckPassed(
        f"Correct: your forward kinematics agree with (4) at {count} random configurations "
        f"(N = {listed})."
    )


def _check_fk_at(fn, q_arg: np.ndarray, q: np.ndarray, l: float) -> None:
    n = q.size - 2
    described = f"fn(q, l={_g(l)}) with q = {_vec(q)}"
    out = _call(fn, (q_arg, l), described)
    try:
        X, Y = out
    except (TypeError, ValueError):
        raise ExerciseError(
            f"your function must return the pair (X, Y), got {type(out).__name__} {out!r:.80}"
        ) from None
    X = _as_float_array(X, "your X").ravel() if np.size(X) == n else _as_float_array(X, "your X")
    Y = _as_float_array(Y, "your Y").ravel() if np.size(Y) == n else _as_float_array(Y, "your Y")
    for name, arr in (("X", X), ("Y", Y)):
        if arr.shape != (n,):
            raise ExerciseError(
                f"your {name} has shape {arr.shape}, expected ({n},): one entry per link, "
                f"for N = {n} links (q has length N + 2 = {n + 2})"
            )
    variants = _fk_variants(q, l)
    Xr, Yr = variants.pop("right")
    x_ok, y_ok = _close(X, Xr), _close(Y, Yr)
    if x_ok and y_ok:
        return
    for message, (Xw, Yw) in variants.items():
        if _close(X, Xw) and _close(Y, Yw):
            raise ExerciseError(message)
    # one coordinate right, or each wrong in its own recognisable way
    parts = []
    for name, arr, ok, idx in (("X", X, x_ok, 0), ("Y", Y, y_ok, 1)):
        if ok:
            continue
        known = [m for m, pair in variants.items() if _close(arr, pair[idx])]
        if known:
            parts.append(f"your {name}: {known[0]}")
        else:
            ref = (Xr, Yr)[idx]
            i = int(np.argmax(~np.isclose(arr, ref, rtol=RTOL, atol=ATOL)))
            eq = "(4a)" if name == "X" else "(4b)"
            parts.append(
                f"your {name} differs from {eq} at link {i + 1} (counted from the tail): "
                f"expected {_g(ref[i])}, got {_g(arr[i])}"
            )
    good = "X" if x_ok else ("Y" if y_ok else None)
    prefix = f"your {good} is right, but " if good else ""
    raise ExerciseError(prefix + "; ".join(parts) + f" -- at q = {_vec(q)}, l = {_g(l)}")


# --------------------------------------------------------------------------------------------
# the guidance field (9)
# --------------------------------------------------------------------------------------------

def _field_caller(fn, path: Path):
    """(call(x, y, k, h), takes_gains) for fn(x, y), fn(x, y, k, h) or fn(path, x, y, k, h)."""
    arity = _positional_arity(fn)
    if arity == 5:
        return (lambda x, y, k, h: _call(fn, (path, x, y, k, h),
                                         f"fn(path, {_g(x)}, {_g(y)}, k={_g(k)}, h={h:g})")), True
    if arity == 4:
        return (lambda x, y, k, h: _call(fn, (x, y, k, h),
                                         f"fn({_g(x)}, {_g(y)}, k={_g(k)}, h={h:g})")), True
    if arity in (2, None):
        return (lambda x, y, k, h: _call(fn, (x, y), f"fn({_g(x)}, {_g(y)})")), False
    raise TypeError(
        "fn must take (x, y), (x, y, k, h) or (path, x, y, k, h) -- like "
        f"snaketutor.guidance.guidance_vector -- but it takes {arity} positional arguments"
    )


def check_guidance_vector(fn, path: Path, k: float = 2.7, h: int = -1, *, samples: int = 6,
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
    snaketutor.exercises.ExerciseError: the convergence term has the wrong sign: ...
    """
    _check_callable("fn", fn)
    check_path(path)
    k = check_gain(k)
    h = check_direction(h)
    samples = check_int("samples", samples, minimum=1)
    call, takes_gains = _field_caller(fn, path)
    rng = np.random.default_rng(seed)
    on = _points_on_path(path, rng, samples)
    off = _points_off_path(path, rng, samples)
    cases = [(k, h)] + ([(k, -h), (0.5 * k, h)] if takes_gains else [])
    for kk, hh in cases:
        _check_field(call, path, kk, hh, on, off, takes_gains)
    extra = " (and with -h and k/2)" if takes_gains else ""
    return CheckPassed(
        f"Correct: your field agrees with (9) at {len(on)} points on the path and {len(off)} "
        f"off it (k = {_g(k)}, h = {h:g}){extra}."
    )


def _check_field(call, path, k, h, on, off, takes_gains) -> None:
    settings = f" (k = {_g(k)}, h = {h:g})" if takes_gains else ""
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
                if _close((nx, ny), (-k * gx, -k * gy)) or _close((nx, ny), (k * gx, k * gy)):
                    raise ExerciseError(
                        "your convergence term is not scaled by the error: (9) has -k e grad "
                        f"Phi with e = Phi(x, y), which vanishes on the path, but at "
                        f"{_where(x, y)} on the path yours is {_vec((nx, ny))}{settings}"
                    )
            raise ExerciseError(
                f"your field is not tangent to the path at {_where(x, y)}{settings}: there "
                f"Phi = 0, so chi = h R(pi/2) grad Phi must be perpendicular to grad Phi = "
                f"{_vec((gx, gy))}, but your chi = {_vec((cx, cy))} has chi . grad Phi = "
                f"{_g(normal * gnorm)}"
            )
        if along * h < 0:
            raise ExerciseError(
                f"wrong direction of travel h: at {_where(x, y)} on the path your field points "
                f"along {'-' if h > 0 else '+'}R(pi/2) grad Phi, the direction of h = {-h:g}, "
                f"but h = {h:g} was asked for{settings}"
            )
        if not math.isclose(abs(along), gnorm, rel_tol=1e-6):
            raise ExerciseError(
                f"on the path at {_where(x, y)} your field has the length {_g(abs(along))}, "
                f"but h R(pi/2) grad Phi has the length ||grad Phi|| = {_g(gnorm)}"
                f"{settings}: (9) does not normalise the gradient"
            )
    for x, y in off:  # off the path: the convergence term -k e grad Phi
        cx, cy = _as_pair(call(x, y, k, h), "your field")
        e, gx, gy = (float(v) for v in path.phi_and_grad(x, y))
        rx, ry = (float(v) for v in guidance_vector(path, x, y, k, h))
        if _close((cx, cy), (rx, ry)):
            continue
        # the student's convergence part, with the (already checked) tangential part removed
        nx, ny = cx - (-h * gy), cy - h * gx
        g2 = gx * gx + gy * gy
        gain = -(nx * gx + ny * gy) / (e * g2)      # best k_s in  n = -k_s e grad Phi
        fits = _close((nx, ny), (-gain * e * gx, -gain * e * gy))
        where = f" at {_where(x, y)}, where e = Phi = {_g(e)}{settings}"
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
                f"your convergence term has the gain {_g(gain)} instead of k = {_g(k)}: "
                f"(9) has -k e grad Phi" + where
            )
        if _close((nx, ny), (-k * gx, -k * gy)):
            raise ExerciseError(
                "your convergence term is not scaled by the error: (9) has -k e grad Phi with "
                "e = Phi(x, y), which vanishes on the path" + where
            )
        raise ExerciseError(
            f"your field differs from (9) off the path{where}: expected chi = {_vec((rx, ry))}, "
            f"got {_vec((cx, cy))}"
        )


# --------------------------------------------------------------------------------------------
# the Lyapunov rate (10b)
# --------------------------------------------------------------------------------------------

def check_lyapunov_rate(fn, path: Path, k: float = 2.7, *, samples: int = 8,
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
    snaketutor.exercises.ExerciseError: your Vdot is 2 times (10b): ...
    """
    _check_callable("fn", fn)
    check_path(path)
    k = check_gain(k)
    samples = check_int("samples", samples, minimum=1)
    arity = _positional_arity(fn)
    takes_k = arity == 3
    if arity not in (2, 3, None):
        raise TypeError(f"fn must take (x, y) or (x, y, k), but it takes {arity} positional arguments")
    rng = np.random.default_rng(seed)
    on = _points_on_path(path, rng, max(2, samples // 2))
    off = _points_off_path(path, rng, samples)
    for kk in ([k, 2 * k] if takes_k else [k]):
        def call(x, y, kk=kk):
            args = (x, y, kk) if takes_k else (x, y)
            shown = f"fn({_g(x)}, {_g(y)}" + (f", {_g(kk)})" if takes_k else ")")
            return _as_scalar(_call(fn, args, shown), "your Vdot")
        _check_rate(call, path, kk, on, off, takes_k)
    extra = " (and with 2 k)" if takes_k else ""
    return CheckPassed(
        f"Correct: your Vdot agrees with (10b) at {len(off)} points off the path and {len(on)} "
        f"on it (k = {_g(k)}){extra}."
    )


def _check_rate(call, path, k, on, off, takes_k) -> None:
    setting = f" (k = {_g(k)})" if takes_k else ""
    for x, y in on:
        v = call(x, y)
        if abs(v) > 1e-9:
            raise ExerciseError(
                f"your Vdot is not zero on the path at {_where(x, y)} (Phi = 0 there): got "
                f"{_g(v)}, but V = e^2/2 has a minimum on the path{setting}"
            )
    values = [(x, y, call(x, y)) for x, y in off]
    refs = [float(lyapunov_rate(path, x, y, k)) for x, y, _ in values]
    got = np.array([v for *_, v in values])
    ref = np.array(refs)
    if not _close(got, ref):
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
            if _close(got, w):
                raise ExerciseError(message + setting)
        ratio = got / ref
        if np.allclose(ratio, ratio[0], rtol=1e-6) and not math.isclose(ratio[0], 1.0):
            factor = float(ratio[0])
            hint = (" -- with V = e^2/2, Vdot = e edot (not 2 e edot)" if math.isclose(factor, 2.0)
                    else " -- V = e^2/2 gives Vdot = e edot" if math.isclose(factor, 0.5) else "")
            raise ExerciseError(f"your Vdot is {_g(factor)} times (10b): Vdot = -k ||grad Phi||^2 "
                                f"e^2{hint}{setting}")
        positive = np.flatnonzero(got > ATOL)
        if positive.size:
            x, y, v = values[int(positive[0])]
            raise ExerciseError(
                f"your Vdot is positive at {_where(x, y)}: {_g(v)} > 0, but along the guidance "
                f"field V = e^2/2 must decrease (Vdot = -k ||grad Phi||^2 e^2 <= 0){setting}"
            )
        i = int(np.argmax(~np.isclose(got, ref, rtol=RTOL, atol=ATOL)))
        x, y, v = values[i]
        raise ExerciseError(
            f"your Vdot differs from (10b) at {_where(x, y)}: expected {_g(ref[i])}, got "
            f"{_g(v)}{setting}"
        )


# --------------------------------------------------------------------------------------------
# one RK4 step
# --------------------------------------------------------------------------------------------

def _rk_variants(f, q, u, dt):
    """The package's RK4 step and typical wrong versions of it."""
    k1 = f(q, u)
    k2 = f(q + 0.5 * dt * k1, u)
    k3 = f(q + 0.5 * dt * k2, u)
    k4 = f(q + dt * k3, u)
    right = rk4_step(f, q, u, dt)  # the package's step
    full2 = f(q + dt * k1, u)
    full3 = f(q + dt * full2, u)
    full4 = f(q + dt * full3, u)
    return right, {
        "you took an explicit Euler step q + dt f(q, u), not RK4: RK4 averages four slopes, "
        "(k1 + 2 k2 + 2 k3 + k4) / 6": q + dt * k1,
        "you took a midpoint (RK2) step q + dt k2, not RK4: add k3 and k4 and average "
        "(k1 + 2 k2 + 2 k3 + k4) / 6": q + dt * k2,
        "your weights are wrong: RK4 is q + dt/6 (k1 + 2 k2 + 2 k3 + k4), not the plain "
        "mean of the four slopes": q + dt / 4 * (k1 + k2 + k3 + k4),
        "your stages k2 and k3 use a full step: k2 = f(q + dt/2 k1), k3 = f(q + dt/2 k2), "
        "only k4 = f(q + dt k3) uses the full step":
            q + dt / 6 * (k1 + 2 * full2 + 2 * full3 + full4),
        "your k3 is evaluated with k1 instead of k2: k3 = f(q + dt/2 k2)":
            q + dt / 6 * (k1 + 2 * k2 + 2 * f(q + 0.5 * dt * k1, u)
                          + f(q + dt * f(q + 0.5 * dt * k1, u), u)),
        "you returned the increment dt/6 (k1 + 2 k2 + 2 k3 + k4) without adding q":
            dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
        "you forgot the step length dt in q+ = q + dt/6 (k1 + 2 k2 + 2 k3 + k4)":
            q + 1 / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
    }


def _rk_problems(rng):
    """(name, f, q, u) test problems: nonlinear, linear, and the paper's model (3)."""
    A = np.array([[0.0, 1.0, 0.0], [-2.0, -0.3, 0.5], [0.1, 0.0, -1.0]])
    B = np.array([[0.0], [1.0], [0.5]])
    current = (-0.2, 0.1)
    return [
        ("a pendulum with an input, q' = (q_2, -sin q_1 + u)",
         lambda q, u: np.array([q[1], -np.sin(q[0]) + u[0]]),
         rng.uniform(-1.0, 1.0, 2), np.array([0.3])),
        ("a linear system q' = A q + B u",
         lambda q, u: A @ q + B @ u, rng.uniform(-1.0, 1.0, 3), np.array([-0.4])),
        ("the kinematic model (3) with the paper's current",
         lambda q, u: kinematic_model(q, u, current),
         rng.uniform(-1.0, 1.0, 5), rng.uniform(-0.5, 0.5, 5)),
    ]


def check_rk4_step(fn, *, seed: int = 0) -> CheckPassed:
    """Check your classical Runge-Kutta step ``fn(f, q, u, dt) -> q+``.

    ``k1 = f(q, u)``, ``k2 = f(q + dt/2 k1, u)``, ``k3 = f(q + dt/2 k2, u)``,
    ``k4 = f(q + dt k3, u)``, ``q+ = q + dt/6 (k1 + 2 k2 + 2 k3 + k4)``, with ``u`` held
    constant over the step: the paper integrates (3) and discretises (11b) with it.

    Parameters
    ----------
    fn : callable
        Your step, called as ``fn(f, q, u, dt)`` with ``f(q, u)`` the right-hand side, ``q``
        and ``u`` numpy arrays and ``dt`` a float [s]; it returns the new state, an array of
        the shape of ``q``. It is checked on a pendulum, a linear system and the paper's
        kinematic model (3), with two step lengths each, and must not change ``q`` in place.
    seed : int, default 0
        Seed of the random initial states.

    Returns
    -------
    CheckPassed

    Raises
    ------
    ExerciseError
        Saying what is wrong: "you took an explicit Euler step", "a midpoint (RK2) step",
        "your weights are wrong", "your stages k2 and k3 use a full step", "you returned the
        increment ... without adding q", "your step changed q in place", or how far it is
        from RK4, with the order of accuracy it shows.

    References
    ----------
    Section 4 of the paper; :func:`snaketutor.model.rk4_step`.

    Examples
    --------
    >>> def rk4(f, q, u, dt):
    ...     k1 = f(q, u)
    ...     k2 = f(q + dt / 2 * k1, u)
    ...     k3 = f(q + dt / 2 * k2, u)
    ...     k4 = f(q + dt * k3, u)
    ...     return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    >>> check_rk4_step(rk4)
    Correct: your step agrees with RK4 on 3 problems with 2 step lengths each.
    >>> check_rk4_step(lambda f, q, u, dt: q + dt * f(q, u))
    Traceback (most recent call last):
    ...
    snaketutor.exercises.ExerciseError: you took an explicit Euler step q + dt f(q, u), not RK4: ...
    """
    _check_callable("fn", fn)
    rng = np.random.default_rng(seed)
    problems = _rk_problems(rng)
    steps = (0.1, 0.05)
    for name, f, q, u in problems:
        for dt in steps:
            q_arg = q.copy()
            out = _call(fn, (f, q_arg, u.copy(), dt), f"fn(f, q, u, dt={_g(dt)}) on {name}")
            if not np.array_equal(q_arg, q):
                raise ExerciseError(
                    f"your step changed q in place (on {name}): return a new array, e.g. "
                    f"q + dt / 6 * (...), instead of updating q with +="
                )
            got = _as_float_array(out, "your new state")
            if got.shape != q.shape:
                raise ExerciseError(
                    f"your step returned shape {got.shape}, expected {q.shape} (that of q), "
                    f"on {name}"
                )
            right, wrong = _rk_variants(f, q, u, dt)
            if _close(got, right):
                continue
            for message, w in wrong.items():
                if _close(got, w):
                    raise ExerciseError(f"{message} (seen on {name}, dt = {_g(dt)})")
            order = _observed_order(fn, f, q, u)
            raise ExerciseError(
                f"your step differs from RK4 on {name} with dt = {_g(dt)}: expected "
                f"{_vec(right)}, got {_vec(got)}" + (
                    f"; its local error shrinks like dt^{order + 1:.2g} when dt is halved, "
                    f"that of a method of order {order:.2g} (RK4 has order 4)"
                    if order is not None else "")
            )
    return CheckPassed(
        f"Correct: your step agrees with RK4 on {len(problems)} problems with {len(steps)} "
        f"step lengths each."
    )


def _observed_order(fn, f, q, u) -> float | None:
    """Order p of the student's step from its local errors at dt and dt/2 (error ~ dt^(p+1))."""
    errors = []
    for dt in (0.2, 0.1):
        exact = q
        for _ in range(200):  # the package's RK4 with 200 sub-steps as the exact solution
            exact = rk4_step(f, exact, u, dt / 200)
        try:
            got = np.asarray(fn(f, q.copy(), u.copy(), dt), dtype=float)
        except Exception:  # noqa: BLE001 - only an estimate for the message
            return None
        if got.shape != q.shape:
            return None
        errors.append(float(np.linalg.norm(got - exact)))
    if errors[1] <= 0 or errors[0] <= 0:
        return None
    return math.log2(errors[0] / errors[1]) - 1.0
