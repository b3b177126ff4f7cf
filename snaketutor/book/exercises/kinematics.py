"""Self-checks of the kinematics: the matrix ``K`` and the forward kinematics (4).

:func:`check_k_matrix` compares a student's ``K = A^T (D D^T)^{-1} D`` (or a function ``N -> K``)
with the package's, and :func:`check_link_positions` a student's ``fk(q, l) -> (X, Y)`` with
(4) at seeded random configurations; both recognise typical slips (a transposed ``K``, a sign,
the full link length ``2 l`` ...) and name them.

References
----------
The text below (4) and (4) in the paper; :mod:`snaketutor.kinematics`.
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_chain, check_int, check_length, renamed
from ...kinematics import addition_matrix, difference_matrix, k_matrix, link_positions
from ...paper import PAPER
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

__all__ = ["check_k_matrix", "check_link_positions"]


def _k_mistakes(n: int) -> dict[str, np.ndarray]:
    A, D = addition_matrix(n), difference_matrix(n)
    DDt = D @ D.T
    return {
        "you computed K^T (rows and columns swapped, which is also what swapping A and D gives): "
        "K = A^T (D D^T)^{-1} D, and (4) uses its transpose K^T": k_matrix(n).T,
        "your K has the wrong sign everywhere: it equals -K, and K = A^T (D D^T)^{-1} D":
            -k_matrix(n),
        "you multiplied by D D^T instead of its inverse: K = A^T (D D^T)^{-1} D": A.T @ DDt @ D,
        "you used (A A^T)^{-1} where K has (D D^T)^{-1}: K = A^T (D D^T)^{-1} D":
            A.T @ np.linalg.solve(A @ A.T, D),
    }


def _diagnose_k(answer, n: int, *, given: bool = False) -> None:
    """Raise an ExerciseError saying what is wrong with the K ``answer`` for N = ``n``;
    ``given``: N is the check's argument ``n_links`` (a matrix answer), which a shape error
    names."""
    K = k_matrix(n)
    where = f" for N = {n}"
    Ks = as_float_array(answer, f"your K{where}")
    if Ks.shape != (n, n):
        if given:
            where = f" for N = {n} (check_k_matrix's n_links)"
        hint = ""
        if Ks.shape == (n - 1, n):
            hint = " ((N-1) x N is the shape of A and D; K = A^T (D D^T)^{-1} D is N x N)"
        elif Ks.shape == (n - 1, n - 1):
            hint = " ((N-1) x (N-1) is the shape of D D^T; K = A^T (D D^T)^{-1} D is N x N)"
        raise ExerciseError(f"wrong shape: expected {(n, n)}{where}, got {Ks.shape}{hint}")
    if close(Ks, K):
        return
    for message, wrong in _k_mistakes(n).items():
        if close(Ks, wrong):
            raise ExerciseError(message + where)
    row_ok = [close(Ks[i], K[i]) for i in range(n)]
    row_negated = [not row_ok[i] and close(Ks[i], -K[i]) for i in range(n)]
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
        f"expected {num(K[i, j])}, got {num(Ks[i, j])} (rows and columns counted from 1)"
    )


@renamed(n="n_links")
def check_k_matrix(K_or_function, n_links: int = PAPER.n_links) -> CheckPassed:
    """Check a matrix ``K = A^T (D D^T)^{-1} D``, or a function ``N -> K``.

    Parameters
    ----------
    K_or_function : array_like, shape (N, N), or callable
        Your ``K`` for ``N = n_links`` links, or your function ``K(N)``, which is then checked
        for ``N = n_links`` and for ``N = 2, 3, 5`` (a function must work for every ``N``).
    n_links : int, default 6
        N, the number of links the matrix is for (``N >= 2``).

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
        If ``n_links`` is not an integer ``>= 2``.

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
    snaketutor.book.exercises.ExerciseError: your K has the wrong sign in row 2 for N = 6: the other
    rows are right
    """
    n = check_chain("n_links", n_links, dims=2)
    if callable(K_or_function):
        sizes = [n] + [m for m in (2, 3, 5) if m != n]
        for m in sizes:
            _diagnose_k(ask(K_or_function, (m,), f"K({m})"), m)
        listed = ", ".join(str(m) for m in sizes)
        return CheckPassed(f"Correct: your function gives K = A^T (D D^T)^{{-1}} D "
                           f"for N = {listed}.")
    _diagnose_k(K_or_function, n, given=True)
    return CheckPassed(f"Correct: your K equals A^T (D D^T)^{{-1}} D for N = {n}.")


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
        "you used K instead of K^T: (4) is X = -l K^T cos(theta) + 1 p_x":
            (-l * K @ c + e * px, -l * K @ s + e * py),
        "you left out + 1 p: (4) adds the centre of mass to every link, "
        "X = -l K^T cos(theta) + 1 p_x and Y = -l K^T sin(theta) + 1 p_y (1: the vector of ones)":
            (-l * K.T @ c, -l * K.T @ s),
        "the sign of the l K^T term is wrong: (4) is X = -l K^T cos(theta) + 1 p_x":
            (l * K.T @ c + e * px, l * K.T @ s + e * py),
        "cos and sin are swapped: X uses cos(theta) and Y uses sin(theta) in (4)":
            (-l * K.T @ s + e * px, -l * K.T @ c + e * py),
        "you returned (Y, X): return the pair in the order (X, Y)": (right[1], right[0]),
        "your links are in reverse order: index 0 is the tail link (link 1), index N-1 the head":
            (right[0][::-1], right[1][::-1]),
    }


@renamed(n="n_links", l="half_length")
def check_link_positions(fn, n_links: int = PAPER.n_links,
                         half_length: float = PAPER.half_length, *, samples: int = 5,
                         seed: int = 0) -> CheckPassed:
    """Check your forward kinematics ``fn(q, l) -> (X, Y)`` against (4) in the paper.

    ``X = -l K^T cos(theta) + e p_x`` and ``Y = -l K^T sin(theta) + e p_y``: the centres of the
    links, tail (index 0) to head (index N-1), for ``q = (p_x, p_y, theta_1, ..., theta_N)``.

    Parameters
    ----------
    fn : callable
        Your function ``fn(q, l)``: ``q`` a numpy array of length ``N + 2``, ``l`` half the
        length of a link [m]; it returns the pair ``(X, Y)`` of arrays of length ``N``.
    n_links : int, default 6
        N, the number of links; ``fn`` is also checked with 3 links (it must work for every
        ``N``).
    half_length : float, default 0.2
        The ``l`` your function is called with: half the length of a link [m], ``> 0``.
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
        "you left out + 1 p", "the sign of the l K^T term is wrong", "cos and sin are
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
    snaketutor.book.exercises.ExerciseError: you left out + 1 p: (4) adds the centre of mass ...
    """
    check_answer("fn", fn, "fn(q, l)")
    n = check_chain("n_links", n_links)
    l = check_length("half_length", half_length)
    samples = check_int("samples", samples, minimum=1, maximum=MAX_SAMPLES)
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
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
    described = f"fn(q, l={num(l)}) with q = {vec(q)}"
    out = ask(fn, (q_arg, l), described)
    try:
        X, Y = out
    except (TypeError, ValueError):
        raise ExerciseError(
            f"your function must return the pair (X, Y), got {type(out).__name__} {out!r:.80}"
        ) from None
    X = as_float_array(X, "your X").ravel() if np.size(X) == n else as_float_array(X, "your X")
    Y = as_float_array(Y, "your Y").ravel() if np.size(Y) == n else as_float_array(Y, "your Y")
    for name, arr in (("X", X), ("Y", Y)):
        if arr.shape != (n,):
            raise ExerciseError(
                f"your {name} has shape {arr.shape}, expected ({n},): one entry per link, "
                f"for N = {n} links (q has length N + 2 = {n + 2})"
            )
    variants = _fk_variants(q, l)
    Xr, Yr = variants.pop("right")
    x_ok, y_ok = close(X, Xr), close(Y, Yr)
    if x_ok and y_ok:
        return
    for message, (Xw, Yw) in variants.items():
        if close(X, Xw) and close(Y, Yw):
            raise ExerciseError(message)
    # one coordinate right, or each wrong in its own recognisable way
    parts = []
    for name, arr, ok, idx in (("X", X, x_ok, 0), ("Y", Y, y_ok, 1)):
        if ok:
            continue
        known = [m for m, pair in variants.items() if close(arr, pair[idx])]
        if known:
            parts.append(f"your {name}: {known[0]}")
        else:
            ref = (Xr, Yr)[idx]
            i = int(np.argmax(~np.isclose(arr, ref, rtol=RTOL, atol=ATOL)))
            eq = "(4a)" if name == "X" else "(4b)"
            parts.append(
                f"your {name} differs from {eq} at link {i + 1} (counted from the tail): "
                f"expected {num(ref[i])}, got {num(arr[i])}"
            )
    good = "X" if x_ok else ("Y" if y_ok else None)
    prefix = f"your {good} is right, but " if good else ""
    raise ExerciseError(prefix + "; ".join(parts) + f" -- at q = {vec(q)}, l = {num(l)}")
