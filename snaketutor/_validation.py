"""Argument checks shared by the public functions.

Every public function of the package checks its input here, at the boundary, so that a
wrong argument is reported by name with what it accepts -- never as a broadcasting error
from deep inside numpy or a CasADi traceback.
"""

from __future__ import annotations

import numbers
import warnings

import casadi as ca
import numpy as np

SYMBOLIC_TYPES = (ca.SX, ca.MX)



def _beyond(value, maximum) -> str:
    """``value`` as a message shows it: short (``:g``), unless that would read as the limit
    itself (1.0000001e9 is not "1e+09")."""
    short = f"{float(value):g}"
    return repr(float(value)) if short in (f"{maximum:g}", f"{-maximum:g}") else short

def is_symbolic(*values) -> bool:
    """True when any of ``values`` is a CasADi SX or MX expression."""
    return any(isinstance(v, SYMBOLIC_TYPES) for v in values)


def check_int(name: str, value, minimum: int | None = None) -> int:
    """Return ``value`` as an ``int``; raise if it is not an integer (>= ``minimum``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    return value


MAX_MAGNITUDE = 1e9
"""The largest magnitude any number given to the package may have (lengths [m], times [s],
weights, gains, coordinates): larger ones are refused rather than overflowing to inf inside."""


def check_real(name: str, value, *, positive: bool = False, nonnegative: bool = False,
               maximum: float = MAX_MAGNITUDE) -> float:
    """Return ``value`` as a finite ``float``; optionally require it to be > 0 or >= 0; its
    magnitude must be at most ``maximum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value}")
    if nonnegative and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value}")
    if abs(value) > maximum:
        raise ValueError(f"{name} must be at most {maximum:g} in magnitude, got "
                         f"{_beyond(value, maximum)}")
    return value


def as_finite_array(name: str, value, *, last_dim: int | None = None,
                    maximum: float = MAX_MAGNITUDE) -> np.ndarray:
    """Convert ``value`` to a float array, refusing non-numeric, complex, ragged and non-finite
    entries and entries larger than ``maximum`` in magnitude.

    With ``last_dim`` the array must have at least one axis whose last length is ``last_dim``.
    """
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}")
    try:
        if np.iscomplexobj(value):
            raise np.exceptions.ComplexWarning
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            arr = np.asarray(value, dtype=float)
    except np.exceptions.ComplexWarning:
        raise TypeError(f"{name} must be real numbers, got complex values") from None
    except (TypeError, ValueError) as exc:
        ragged = "inhomogeneous" in str(exc)
        raise TypeError(f"{name} must be an array of real numbers"
                        + (" (its rows have different lengths)" if ragged else "")
                        + f", got {str(value)[:60]}") from None
    if last_dim is not None and (arr.ndim == 0 or arr.shape[-1] != last_dim):
        raise ValueError(
            f"{name} must have length {last_dim} along its last axis, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite values (no nan or inf)")
    if arr.size and np.abs(arr).max() > maximum:
        raise ValueError(f"{name} must contain values of at most {maximum:g} in magnitude, got "
                         f"{_beyond(np.abs(arr).max(), maximum)}")
    return arr


def check_broadcast(names: tuple[str, str], a: np.ndarray, b: np.ndarray) -> tuple:
    """The broadcast shape of two arrays, or a ValueError naming both and their shapes."""
    try:
        return np.broadcast_shapes(np.shape(a), np.shape(b))
    except ValueError:
        raise ValueError(f"{names[0]} and {names[1]} must have the same shape or shapes that "
                         f"broadcast, got {np.shape(a)} and {np.shape(b)}") from None


def symbolic_length(name: str, value, expected: int | None = None) -> int:
    """Check that a CasADi expression is a vector (n x 1 or 1 x n); return its length."""
    rows, cols = value.shape
    if min(rows, cols) != 1:
        raise ValueError(f"{name} must be a CasADi vector (n x 1), got shape {value.shape}")
    n = rows * cols
    if expected is not None and n != expected:
        raise ValueError(f"{name} must have length {expected}, got a CasADi vector of length {n}")
    return n


def check_current(name: str, value) -> np.ndarray:
    """A current pair ``(V_cx, V_cy)`` [m/s] as a finite float array of shape (2,)."""
    arr = as_finite_array(name, value)
    if arr.shape != (2,):
        raise ValueError(f"{name} must be (V_cx, V_cy) in m/s, got shape {arr.shape}")
    return arr


def check_configuration(name: str, value, n_links: int) -> np.ndarray:
    """A configuration ``(p_x, p_y, theta_1..theta_N)`` as a finite float array (N+2,)."""
    arr = as_finite_array(name, value)
    if arr.shape != (n_links + 2,):
        raise ValueError(f"{name} must have length n_links + 2 = {n_links + 2}, got shape "
                         f"{arr.shape}")
    return arr


def whole_multiple(name: str, value: float, step: float, step_name: str = "dt") -> int:
    """``value / step`` as a positive integer; raise when ``value`` is not a whole multiple."""
    count = round(value / step)
    if count < 1 or abs(count * step - value) > 1e-9 * max(value, 1.0):
        raise ValueError(f"{name} must be a positive whole multiple of {step_name} = {step:g} s, "
                         f"got {name} = {value:g} s ({name}/{step_name} = {value / step:.6g})")
    return count


def check_progress(progress) -> None:
    """``progress`` must be None or a callable ``progress(done, total)``."""
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be None or a callable progress(done, total), got "
                        f"{type(progress).__name__}")
