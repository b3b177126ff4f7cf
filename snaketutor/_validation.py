"""Argument checks shared by the public functions.

Every public function of the package checks its input here, at the boundary, so that a
wrong argument is reported by name with what it accepts -- never as a broadcasting error
from deep inside numpy or a CasADi traceback.
"""

from __future__ import annotations

import functools
import inspect
import numbers
import warnings

import casadi as ca
import numpy as np

from .limits import ENVIRONMENT_VARIABLE, active_limits

SYMBOLIC_TYPES = (ca.SX, ca.MX)

BOOLS = (bool, np.bool_)
"""Booleans: never accepted where a number is asked for (True is not 1 m/s)."""


def renamed(**old_names: str):
    """Keep renamed keywords working for one release: ``@renamed(l="half_length")``.

    The decorated function accepts ``l=`` as ``half_length=``, with a ``DeprecationWarning``
    that names both; giving both is a ``TypeError``. Positional calls are not affected. The
    signature and the docstring are the function's own (``functools.wraps``).
    """
    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            if kwargs:
                for old, new in old_names.items():
                    if old in kwargs:
                        if new in kwargs:
                            raise TypeError(f"{func.__name__}() got both {old}= and {new}=: "
                                            f"{old} is the old name of {new}")
                        warnings.warn(f"{func.__qualname__}: the keyword {old}= is now "
                                      f"{new}= (the old name is kept for one release)",
                                      DeprecationWarning, stacklevel=2)
                        kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)
        return wrapper
    return decorate


def _beyond(value, maximum) -> str:
    """``value`` as a message shows it: short (``:g``), unless that would read as the limit
    itself (1.0000001e9 is not "1e+09")."""
    short = f"{float(value):g}"
    return repr(float(value)) if short in (f"{maximum:g}", f"{-maximum:g}") else short

def is_symbolic(*values) -> bool:
    """True when any of ``values`` is a CasADi SX or MX expression."""
    return any(isinstance(v, SYMBOLIC_TYPES) for v in values)


def check_int(name: str, value, minimum: int | None = None,
              maximum: int | None = None) -> int:
    """Return ``value`` as an ``int``; raise if it is not an integer (>= ``minimum``,
    <= ``maximum``)."""
    if isinstance(value, BOOLS) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {_shown(value)} "
                        f"({type(value).__name__})")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}, got {value}")
    return value


def _shown(value) -> str:
    """``repr(value)``, cut to 60 characters (a message must not print a huge array)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check_limit(limit: str, name: str, value: int, *, what: str = "") -> int:
    """Return ``value`` when it is within the active limit ``limit`` of
    :class:`snaketutor.limits.Limits`; raise a ValueError naming ``name``, the value and the
    limit otherwise. ``what`` says what is counted when it is not the argument itself (e.g.
    ``"duration / dt"``)."""
    bound = getattr(active_limits(), limit)
    if value > bound:
        shown = f"{name} = {value}" if not what else f"{name}: {what} = {value}"
        raise ValueError(f"{shown} is beyond the limit {limit} = {bound} "
                         f"(snaketutor.limits.Limits); if you mean it, raise the limit: "
                         f"limits=Limits({limit}=...), snaketutor.limits.override({limit}=...) "
                         f"or the environment variable {ENVIRONMENT_VARIABLE}")
    return value


def check_links(name: str, value, minimum: int = 2) -> int:
    """A number of links N: an integer >= ``minimum`` within the limit ``max_links``."""
    return check_limit("max_links", name, check_int(name, value, minimum=minimum))


def check_chain(name: str, value, *, dims: int = 1) -> int:
    """A number of links that sizes a vector (``dims=1``) or a matrix (``dims=2``), not a
    model that is built (that is :func:`check_links`): an integer >= 2 whose ``value ** dims``
    entries are within the limit ``max_grid_points``."""
    n = check_int(name, value, minimum=2)
    check_limit("max_grid_points", name, n ** dims,
                what=f"{name} x {name} matrix entries" if dims == 2 else "entries")
    return n


def check_instance(name: str, value, kind, accepts: str):
    """``value`` when it is an instance of ``kind`` (a class, a tuple of classes or a
    runtime-checkable protocol); a class instead of an instance, or anything else, is refused
    naming ``name`` and ``accepts`` (what the argument takes, in words)."""
    if inspect.isclass(value):
        raise TypeError(f"{name} must be {accepts}, got the class {value.__name__} itself: "
                        f"pass an instance, e.g. {value.__name__}(...)")
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be {accepts}, got {_shown(value)} "
                        f"({type(value).__name__})")
    return value


def check_callable(name: str, value, n_args: int, form: str, accepts: str = ""):
    """``value`` when it can be called with ``n_args`` positional arguments (``form`` shows
    the call, e.g. ``"progress(done, total)"``; ``accepts`` says what the argument takes,
    default ``"a callable " + form``); a class, a non-callable or a callable of another arity
    is refused before it is ever called. A callable whose signature cannot be read (some
    built-ins) is accepted."""
    accepts = accepts or f"a callable {form}"
    if inspect.isclass(value):
        raise TypeError(f"{name} must be {accepts}, got the class {value.__name__} itself: "
                        f"pass an instance or a function")
    if not callable(value):
        raise TypeError(f"{name} must be {accepts}, got {_shown(value)} "
                        f"({type(value).__name__})")
    try:
        signature = inspect.signature(value)
    except (TypeError, ValueError):
        return value
    try:
        signature.bind(*range(n_args))
    except TypeError as exc:
        raise TypeError(f"{name} must be {accepts}, taking {n_args} positional "
                        f"argument{'s' if n_args != 1 else ''}; {_callable_name(value)}"
                        f"{signature} cannot be called so ({exc})") from None
    return value


def _callable_name(value) -> str:
    return getattr(value, "__name__", type(value).__name__)


def check_text(name: str, value, *, empty: bool = False) -> str:
    """``value`` when it is a string (a non-empty one unless ``empty``)."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be text (a str), got {_shown(value)} "
                        f"({type(value).__name__})")
    if not empty and not value.strip():
        raise ValueError(f"{name} must not be empty")
    return value


def check_flag(name: str, value) -> bool:
    """``value`` when it is a boolean (True or False)."""
    if not isinstance(value, BOOLS):
        raise TypeError(f"{name} must be True or False, got {_shown(value)} "
                        f"({type(value).__name__})")
    return bool(value)


MAX_MAGNITUDE = 1e9
"""The largest magnitude any number given to the package may have (lengths [m], times [s],
weights, gains, coordinates): larger ones are refused rather than overflowing to inf inside."""


MIN_LENGTH = 1e-6
"""[m] the shortest link half-length accepted: a micrometre (the squares of shorter lengths
lose their digits, and below 1e-162 m they vanish)."""

MAX_LENGTH = 1e4
"""[m] the longest link half-length accepted: 10 km (a link's squared length stays within
the largest magnitude the geometry accepts)."""


def check_length(name: str, value) -> float:
    """Return a link's half-length ``value`` [m] as a float: finite, between
    :data:`MIN_LENGTH` and :data:`MAX_LENGTH`."""
    value = check_real(name, value, positive=True)
    if not MIN_LENGTH <= value <= MAX_LENGTH:
        raise ValueError(f"{name} must be a length between {MIN_LENGTH:g} m and "
                         f"{MAX_LENGTH:g} m, got {value}")
    return value


def check_real(name: str, value, *, positive: bool = False, nonnegative: bool = False,
               maximum: float = MAX_MAGNITUDE) -> float:
    """Return ``value`` as a finite ``float``; optionally require it to be > 0 or >= 0; its
    magnitude must be at most ``maximum``."""
    if isinstance(value, BOOLS) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {_shown(value)} "
                        f"({type(value).__name__})")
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
                    maximum: float = MAX_MAGNITUDE, finite: bool = True) -> np.ndarray:
    """Convert ``value`` to a float array, refusing non-numeric, complex, ragged and non-finite
    entries and entries larger than ``maximum`` in magnitude (with ``finite=False`` nan and inf
    are kept: for arguments that document them as ignored).

    With ``last_dim`` the array must have at least one axis whose last length is ``last_dim``.
    """
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}")
    if holds_bool(value):
        raise TypeError(f"{name} must be real numbers, got booleans (True is not 1): "
                        f"{_shown(value)}")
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
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite values (no nan or inf)")
    kept = arr if finite else arr[np.isfinite(arr)]
    if kept.size and np.abs(kept).max() > maximum:
        raise ValueError(f"{name} must contain values of at most {maximum:g} in magnitude, got "
                         f"{_beyond(np.abs(kept).max(), maximum)}")
    return arr


def holds_bool(value, depth: int = 0) -> bool:
    """Whether an array or a (nested) sequence holds booleans."""
    if isinstance(value, BOOLS):
        return True
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "b":
            return True
        return value.dtype.kind == "O" and any(holds_bool(v, depth + 1) for v in value.flat)
    if isinstance(value, (list, tuple)) and depth < 32:
        return any(holds_bool(v, depth + 1) for v in value)
    return False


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
    """``progress`` must be None or a callable ``progress(done, total)`` (checked before a
    run starts: a class, or a function of another arity, is refused at once)."""
    if progress is not None:
        check_callable("progress", progress, 2, "progress(done, total)",
                       "None or a callable progress(done, total)")


def check_window(name: str, window) -> tuple[float, float, float, float]:
    """A plotting or sampling window ``(x_min, x_max, y_min, y_max)`` [m]: four finite real
    numbers with ``x_min < x_max`` and ``y_min < y_max``."""
    arr = as_finite_array(name, window)
    if arr.shape != (4,):
        raise ValueError(f"{name} must be (x_min, x_max, y_min, y_max) in metres, got shape "
                         f"{arr.shape}")
    x0, x1, y0, y1 = (float(v) for v in arr)
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"{name} must have x_min < x_max and y_min < y_max, got "
                         f"{(x0, x1, y0, y1)}")
    return x0, x1, y0, y1


def check_resolution(name: str, value, *, minimum: int = 2, dims: int = 2) -> int:
    """A grid resolution: an integer >= ``minimum`` whose ``value ** dims`` points are within
    the limit ``max_grid_points``."""
    value = check_int(name, value, minimum=minimum)
    check_limit("max_grid_points", name, value ** dims,
                what=f"{name}^{dims} grid points" if dims > 1 else "grid points")
    return value


def check_figsize(name: str, value):
    """A figure size ``(width, height)`` in inches, each in [0.5, 100] (a smaller figure holds
    no axes: matplotlib's layout then divides by almost nothing)."""
    arr = as_finite_array(name, value)
    if arr.shape != (2,) or not np.all(arr >= 0.5) or np.any(arr > 100):
        raise ValueError(f"{name} must be (width, height) in inches, each >= 0.5 and <= 100, "
                         f"got {_shown(value)}")
    return float(arr[0]), float(arr[1])


def check_sequence(name: str, value, check=None, *, minimum: int = 1,
                   item: str = "item") -> list:
    """``value`` as a list (a list, a tuple, a range or another iterable that is not text or
    a mapping) of at least ``minimum`` items, each passed through ``check(f"{name}[i]", item)``
    when given."""
    if value is None or isinstance(value, (str, bytes, dict)) or inspect.isclass(value) or \
            not hasattr(value, "__iter__"):
        raise TypeError(f"{name} must be a sequence (a list or a tuple), got "
                        f"{_shown(value)} ({type(value).__name__})")
    items = list(value)
    if len(items) < minimum:
        count = "one" if minimum == 1 else str(minimum)
        raise ValueError(f"{name} must hold at least {count} {item}"
                         f"{'s' if minimum != 1 else ''}, got {len(items)}")
    if check is not None:
        items = [check(f"{name}[{i}]", v) for i, v in enumerate(items)]
    return items


def check_times(name: str, value, n: int | None = None) -> np.ndarray:
    """Solve or wall times [s] as a float array (of shape ``(n,)`` when given): each finite
    and >= 0, or nan for a solve that failed."""
    if value is None or isinstance(value, (str, bytes)) or holds_bool(value):
        raise TypeError(f"{name} must be an array of times [s] (nan for a failed solve), "
                        f"got {_shown(value)}")
    try:
        raw = np.asarray(value)
        if raw.dtype.kind == "c":
            raise TypeError(f"{name} must be real numbers, got complex values")
        arr = raw.astype(float)
    except (TypeError, ValueError) as exc:
        if "complex" in str(exc):
            raise
        raise TypeError(f"{name} must be an array of times [s] (nan for a failed solve), "
                        f"got {_shown(value)}") from None
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        raise ValueError(f"{name} must have shape {(n,) if n is not None else '(K,)'}, got "
                         f"{arr.shape}")
    finite = arr[np.isfinite(arr)]
    if np.any(np.isinf(arr)) or np.any(finite < 0) or np.any(finite > MAX_MAGNITUDE):
        raise ValueError(f"{name} must be >= 0 [s] and finite, or nan for a failed solve")
    return arr
