"""The closed loop of Section 4, run and recorded: the MPC in feedback with the kinematic
plant (3).

At every sample ``t_k = k delta`` the MPC is solved from the measured configuration with a
current ESTIMATE, the plan's first input is applied, and the plant integrates the TRUE current
with RK4 over one interval: :class:`snaketutor.loop.ClosedLoop` with a
:class:`snaketutor.plants.KinematicPlant` and one of the estimators of
:mod:`snaketutor.estimators`. The metrics of Table 1 are defined here, once.

References
----------
Section 4 and Table 1 of the paper.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Protocol, runtime_checkable

import numpy as np

from ._files import parse_json
from ._npz import MAX_JSON_DEPTH, read_npz, text_of, write_npz
from ._validation import (
    as_finite_array,
    check_configuration,
    check_instance,
    check_int,
    check_limit,
    check_progress,
    check_real,
    check_text,
    check_times,
    whole_multiple,
)
from .currents import check_current_profile, evaluate_current
from .estimators import ESTIMATORS, make_estimator
from .kalman import KalmanCurrent
from .kinematics import relative_angles
from .limits import using
from .loop import ClosedLoop, Controller, Estimator, Plant, input_after_failure
from .mpc import MPCSettings
from .obstacles import check_obstacles, check_start_clear, clearance, interval_clearances
from .paths import Path, check_path
from .plants import PLANTS, KinematicPlant
from .scenario import PAPER_CURRENT, PAPER_DURATION, STOCHASTIC_STD, paper_initial_state
from .shape_metrics import link_errors as path_link_errors

__all__ = ["simulate", "PathController", "SimulationResult", "closed_loop_metrics",
           "dynamic_metrics", "obstacle_metrics", "ESTIMATES",
           "ACTIVE_TOLERANCE", "STOCHASTIC_STD", "PAPER_CURRENT", "paper_initial_state",
           "input_after_failure", "FAILURE_WARNING_FRACTION", "FailedSolvesWarning",
           "check_result"]

ESTIMATES = tuple(ESTIMATORS)
"""How the MPC's current estimate V_c_hat is formed (Section 4): the names of
:data:`snaketutor.estimators.ESTIMATORS`."""

ACTIVE_TOLERANCE = math.radians(0.1)
"""[rad] a relative-angle constraint counts as active within 0.1 deg of phi_max (our reading)."""

FAILURE_WARNING_FRACTION = 0.25
"""A run in which more than this fraction of the solves failed ends with a
:class:`FailedSolvesWarning` (the command line then exits with code 1): its metrics describe
the fallback inputs more than the controller."""


class FailedSolvesWarning(RuntimeWarning):
    """More than :data:`FAILURE_WARNING_FRACTION` of a run's solves failed."""


@runtime_checkable
class PathController(Controller, Protocol):
    """What :func:`simulate` needs of a controller: the loop's
    :class:`~snaketutor.loop.Controller` (``reset``, ``solve``), and what the scenario and
    its metrics read (:class:`snaketutor.mpc.ShapeMPC` is one; a controller of another kind
    declares the same four members).

    Attributes
    ----------
    path : snaketutor.paths.Path
        The path to follow: the link errors e_p (8a) of Table 1 are measured against it.
    settings : snaketutor.mpc.MPCSettings
        The robot (``n_links``, ``half_length``), the sampling interval ``dt`` and the limits
        the run is measured against (``joint_limit``, ``input_limits``); recorded as the
        result's ``info["settings"]``. A controller that is no MPC still states them in an
        ``MPCSettings`` (its horizon and weights unused).
    obstacles : tuple of snaketutor.obstacles.Disc
        The obstacle field the controller knows (empty: none): the field the run's clearance
        is measured in unless :func:`simulate` is given another.

    Methods
    -------
    describe() -> dict
        The rest of the controller's settings for the result's ``info``, JSON-serialisable
        (:meth:`snaketutor.mpc.ShapeMPC.describe`: its solver, obstacle margin and link
        weights); may be empty.
    """

    path: Path
    settings: MPCSettings
    obstacles: tuple

    def describe(self) -> dict: ...


_PATH_CONTROLLER = ("reset", "solve", "path", "settings", "obstacles", "describe")


def _check_controller(mpc) -> None:
    """``mpc`` when it is a :class:`PathController`; otherwise an error naming ``mpc`` and
    what it lacks."""
    accepts = ("a ShapeMPC, or a controller with the PathController protocol of "
               "snaketutor.simulation (" + ", ".join(_PATH_CONTROLLER) + ")")
    if inspect.isclass(mpc):
        raise TypeError(f"mpc must be {accepts}, got the class {mpc.__name__} itself: pass an "
                        f"instance")
    if not isinstance(mpc, PathController):
        missing = [m for m in _PATH_CONTROLLER
                   if inspect.getattr_static(mpc, m, None) is None]
        raise TypeError(f"mpc must be {accepts}, got {type(mpc).__name__}"
                        + (f" without {', '.join(missing)}" if missing else ""))
    check_instance("mpc.settings", mpc.settings, MPCSettings, "an MPCSettings (the robot, "
                   "delta and the limits the run is measured against)")
    check_path(mpc.path)
    check_obstacles("mpc.obstacles", mpc.obstacles)


def closed_loop_metrics(link_errors, joint_angles, u, solve_times, *, joint_limit,
                        input_limits, active_tolerance: float = ACTIVE_TOLERANCE) -> dict:
    """The columns of Table 1, and a few more, from a recorded closed loop.

    Parameters
    ----------
    link_errors : ndarray, shape (K+1, N)
        e_p at the samples t_k = k delta, k = 0..K (t = 0 included).
    joint_angles : ndarray, shape (K+1, N-1)
        phi at the same samples [rad].
    u : ndarray, shape (K, N+2)
        The applied inputs.
    solve_times : ndarray, shape (K,)
        Wall time of each MPC solve [s] (nan where a solve failed).
    joint_limit : float
        phi_max [rad].
    input_limits : ndarray, shape (N+2,)
        u_max.

    Returns
    -------
    dict with
        ``avg_link_error``: mean of |e_p,i(t_k)| over all links i and samples k (Table 1, col 1);
        ``rms_link_error``: the root mean square of the same numbers;
        ``avg_solve_time`` [s]: mean over the successful solves (Table 1, col 2);
        ``active_constraints``: the number of samples at which some |phi_i| is within
        ``active_tolerance`` of phi_max (Table 1, col 3, our reading);
        ``max_joint_violation`` [rad], ``max_input_violation``: largest excess over the limits
        (0 when satisfied).
    """
    e = as_finite_array("link_errors", link_errors)
    if e.ndim != 2 or e.shape[0] < 1 or e.shape[1] < 2:
        raise ValueError(f"link_errors must have shape (K+1, N), N >= 2, got {e.shape}")
    k1, n = e.shape
    e = np.abs(e)
    phi = np.abs(_shaped("joint_angles", joint_angles, (k1, n - 1), "link_errors"))
    u = _shaped("u", u, (k1 - 1, n + 2), "link_errors")
    times = check_times("solve_times", solve_times, k1 - 1)
    joint_limit = check_real("joint_limit", joint_limit, positive=True)
    limits = _shaped("input_limits", input_limits, (n + 2,), "link_errors")
    if np.any(limits <= 0):
        raise ValueError(f"input_limits must be > 0, got {limits.tolist()}")
    active_tolerance = check_real("active_tolerance", active_tolerance, nonnegative=True)
    active = np.any(phi >= joint_limit - active_tolerance, axis=1)
    return {
        "avg_link_error": float(e.mean()),
        "rms_link_error": float(np.sqrt(np.mean(e ** 2))),
        "avg_solve_time": float(np.nanmean(times)) if np.any(np.isfinite(times)) else float("nan"),
        "median_solve_time": (float(np.nanmedian(times)) if np.any(np.isfinite(times))
                              else float("nan")),
        "active_constraints": int(active.sum()),
        "max_joint_violation": float(np.clip(phi - joint_limit, 0, None).max(initial=0.0)),
        "max_input_violation": float(np.clip(np.abs(u) - limits[None, :], 0,
                                             None).max(initial=0.0)),
    }


def _shaped(name: str, value, shape: tuple, source: str = "") -> np.ndarray:
    """``value`` as a finite float array of exactly ``shape`` (read from ``source``)."""
    arr = as_finite_array(name, value)
    if arr.shape != shape:
        origin = f" (from the shape of {source})" if source else ""
        raise ValueError(f"{name} must have shape {shape}{origin}, got {arr.shape}")
    return arr


@dataclass
class SimulationResult:
    """A recorded closed loop. Arrays are indexed by sample k (t_k = k delta).

    Attributes
    ----------
    t : ndarray, shape (K+1,)
        Sample times [s].
    q : ndarray, shape (K+1, N+2)
        Configurations.
    u : ndarray, shape (K, N+2)
        Applied inputs (u held over [t_k, t_k+1)).
    link_errors : ndarray, shape (K+1, N)
        e_p at every sample.
    joint_angles : ndarray, shape (K+1, N-1)
        phi = D theta [rad].
    estimates : ndarray, shape (K, 2)
        The current estimate used by each solve [m/s] (also :attr:`current_estimates`).
    solve_times : ndarray, shape (K,)
        Wall time of each solve [s]; nan where it failed.
    iterations : ndarray, shape (K,)
        Solver iterations per solve (-1 where it failed).
    failures : list of (int, str)
        (sample, explanation) of every failed solve.
    metrics : dict
        :func:`closed_loop_metrics` of the run (and, in an obstacle field,
        :func:`obstacle_metrics`: the clearance along the motion and at the samples).
    info : dict
        The settings of the run (JSON-serialisable).
    forces : ndarray, shape (K, n_c, N+2), or None
        With a dynamic plant: the low-level controller's generalised forces [N, N, N m, ...]
        at each of its n_c ticks per sample; None for the kinematic plant.
    tracking_errors : ndarray, shape (K, N+2), or None
        With a dynamic plant: ``q(t_k+1) - q_ref(t_k+1)``, the robot's configuration at the
        end of each interval against the plan's; None for the kinematic plant.
    measurements : ndarray, shape (K, 2)
        The measured centre of mass at each solve [m] (the true one without sensor noise).
    position_estimates : ndarray, shape (K, 2)
        The centre of mass handed to the MPC at each solve [m] (a filter's estimate, or the
        measurement).
    true_currents : ndarray, shape (K, 2)
        The true current at each solve's time [m/s].
    covariances : ndarray, shape (K, 4, 4)
        The estimator's covariance of ``(p_x, p_y, V_cx, V_cy)`` at each solve (a filter's);
        nan for estimators without one.

    The last four were added in format 2; left out (None) they are filled as a format-0/1
    file is: the exact centre of mass ``q[:-1, :2]`` for the measurements and the position
    estimates, ``info["current"]`` for the true current, nan for the covariances.
    """

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    link_errors: np.ndarray
    joint_angles: np.ndarray
    estimates: np.ndarray
    solve_times: np.ndarray
    iterations: np.ndarray
    failures: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    measurements: np.ndarray | None = None
    position_estimates: np.ndarray | None = None
    true_currents: np.ndarray | None = None
    covariances: np.ndarray | None = None
    forces: np.ndarray | None = None
    tracking_errors: np.ndarray | None = None

    _ARRAYS = ("t", "q", "u", "link_errors", "joint_angles", "estimates", "solve_times",
               "iterations")
    _ARRAYS_2 = ("measurements", "position_estimates", "true_currents", "covariances")
    #: Arrays a result may lack (then None): those of a dynamic plant. A file without them
    #: loads as a kinematic run.
    _OPTIONAL = ("forces", "tracking_errors")

    def __post_init__(self):
        n_s = len(self.u)
        p = np.asarray(self.q, dtype=float)[:n_s, :2]
        if self.measurements is None:
            self.measurements = p.copy()
        if self.position_estimates is None:
            self.position_estimates = p.copy()
        if self.true_currents is None:
            current = self.info.get("current") if isinstance(self.info, dict) else None
            if isinstance(current, list) and len(current) == 2:
                self.true_currents = np.tile(np.asarray(current, dtype=float), (n_s, 1))
            else:
                self.true_currents = np.full((n_s, 2), np.nan)
        if self.covariances is None:
            self.covariances = np.full((n_s, 4, 4), np.nan)

    @property
    def current_estimates(self) -> np.ndarray:
        """The current estimate handed to the MPC at each solve [m/s], shape (K, 2) (the
        same array as :attr:`estimates`)."""
        return self.estimates

    @property
    def n_links(self) -> int:
        return self.q.shape[1] - 2

    #: The version of the file layout :meth:`save` writes (files without one are version 0,
    #: the same layout as 1; version 2 added the measurements, the position estimates, the
    #: true currents and the covariances; version 3 the SHA-256 checksums of the members).
    FORMAT = 3

    #: [bytes] The most a result's arrays and meta may hold, inflated, unless ``max_bytes``
    #: says otherwise: 128 MiB, some 280 000 samples of the paper's robot with the kinematic
    #: plant (about 470 bytes a sample), 100 000 with the dynamic one (1.3 kB).
    MAX_BYTES = 1 << 27

    def save(self, filename, *, max_bytes: int = MAX_BYTES) -> FilePath:
        """Save to ``.npz`` (arrays, and the rest as JSON) so plots can be redrawn.

        The file is written whole or not at all: to a temporary file in the same folder,
        synced, then renamed onto ``filename``; an error, a full disk or Ctrl-C on the way
        leaves ``filename`` as it was. Its members carry SHA-256 checksums (format 3), which
        :meth:`load` verifies.

        Parameters
        ----------
        filename : str or os.PathLike
            Ending in ``.npz``; its folder must exist.
        max_bytes : int
            The most the file's members may hold (default :attr:`MAX_BYTES`): a larger
            result is refused, since :meth:`load` would refuse it too unless given the same.

        Returns
        -------
        pathlib.Path
            ``filename``.
        """
        filename = FilePath(filename)
        if filename.suffix != ".npz":
            raise ValueError(f"filename must end in .npz, got {str(filename)!r}")
        max_bytes = check_int("max_bytes", max_bytes, minimum=1)
        meta = {"format": self.FORMAT, "failures": self.failures, "metrics": self.metrics,
                "info": self.info}
        arrays = {k: getattr(self, k) for k in (*self._ARRAYS, *self._ARRAYS_2)}
        arrays.update({k: getattr(self, k) for k in self._OPTIONAL
                       if getattr(self, k) is not None})
        arrays["meta"] = np.array(json.dumps(_json_safe(meta), allow_nan=False))
        write_npz(filename, arrays, max_bytes=max_bytes)
        return filename

    @classmethod
    def load(cls, filename, *, max_bytes: int = MAX_BYTES) -> SimulationResult:
        """Load a result written by :meth:`save`, checking every field.

        The file is treated as possibly damaged or hostile: it must be a regular file (a FIFO,
        a device or a folder is refused before it is opened), a zip archive holding only the
        members a result has, each at most as large as it declares and all together at most
        ``max_bytes`` when inflated (checked before anything is inflated); every member's
        CRC-32 and, from format 3 on, its SHA-256 checksum must match; every ``.npy`` header
        must describe plain numbers of exactly the member's length (before any array is
        made), the meta must be JSON nested at most 32 deep, and every field must have its
        type, shape and values.

        Parameters
        ----------
        filename : str or os.PathLike
        max_bytes : int
            The most the members may hold, inflated (default :attr:`MAX_BYTES`).

        Raises
        ------
        FileNotFoundError
            When there is no such file.
        ValueError
            For anything else: not a regular file, not an intact archive, a checksum that does
            not match, another format version, or a field of the wrong type, shape or values;
            the message names the file and what is wrong.

        Notes
        -----
        Formats 0 to 2 (written before the checksums) are read without one: the zip's CRC-32
        of each member is still checked. Formats 0 and 1 have no measurements, position
        estimates, true currents or covariances: they are filled as
        :class:`SimulationResult` documents (the exact centre of mass, ``info["current"]``,
        nan). A metric without a value (the average solve time of a run in which every solve
        failed) is written as null and read as nan. A run in an obstacle field saved before
        the clearance between samples was measured (its ``min_clearance`` was the samples' and
        it has no ``min_sample_clearance``) gets the metrics of :func:`obstacle_metrics`.
        """
        if not isinstance(filename, (str, os.PathLike)):
            raise TypeError(f"filename must be a path, got {type(filename).__name__}")
        max_bytes = check_int("max_bytes", max_bytes, minimum=1)
        names = (*cls._ARRAYS, *cls._ARRAYS_2, *cls._OPTIONAL, "meta")
        try:
            data, verified = read_npz(filename, names=names, max_bytes=max_bytes)
            meta = _read_meta(data)
        except ValueError as exc:
            raise ValueError(f"{filename}: {exc}") from None
        missing = [k for k in (*cls._ARRAYS, "meta") if k not in data]
        if missing:
            raise ValueError(f"{filename}: not a saved SimulationResult (no "
                             f"{', '.join(missing)})")
        version = meta.get("format", 0)
        if isinstance(version, bool) or not isinstance(version, int):
            raise ValueError(f"{filename}: its format must be an integer, got {version!r}")
        if version not in range(cls.FORMAT + 1):
            raise ValueError(f"{filename}: written in format {version!r}, which this version of "
                             f"snaketutor does not read (it reads formats 0 to {cls.FORMAT}: "
                             "save it again with a matching version)")
        if version >= 3 and not verified:
            raise ValueError(f"{filename}: a format-{version} result must carry the checksums "
                             "of its members, and this one has none")
        arrays = {k: data[k] for k in cls._ARRAYS}
        extra = {k: data[k] for k in cls._ARRAYS_2 if k in data} if version >= 2 else {}
        if version >= 2:
            missing = [k for k in cls._ARRAYS_2 if k not in extra]
            if missing:
                raise ValueError(f"{filename}: a format-{version} result needs the fields "
                                 f"{', '.join(missing)}")
        optional = {k: data[k] for k in cls._OPTIONAL if k in data}
        fields = _checked_fields(str(filename), arrays, meta)
        fields.update(_checked_fields_2(str(filename), extra, fields))
        fields.update(_checked_optional(str(filename), optional, fields["q"].shape))
        _upgrade_clearance_metrics(fields)
        return cls(**fields)

    def to_json(self) -> str:
        """The whole result as strict JSON (arrays as nested lists; nan, e.g. the solve time
        of a failed solve, as null)."""
        out = {k: getattr(self, k).tolist() for k in (*self._ARRAYS, *self._ARRAYS_2)}
        out.update({k: getattr(self, k).tolist() for k in self._OPTIONAL
                    if getattr(self, k) is not None})
        out.update(failures=self.failures, metrics=self.metrics, info=self.info)
        return json.dumps(_json_safe(out), allow_nan=False)


def _read_meta(data: dict) -> dict:
    """The meta of a result file: a JSON object, its nesting bounded (ValueError if not)."""
    if "meta" not in data:
        return {}
    meta = parse_json(text_of(data["meta"], "meta field"), max_depth=MAX_JSON_DEPTH)
    if not isinstance(meta, dict):
        raise ValueError(f"its meta field must be a JSON object, got {type(meta).__name__}")
    return meta


def _whole_numbers(source: str, name: str, arr: np.ndarray) -> np.ndarray:
    """``arr`` as int, refusing values that are not whole numbers of a plausible size."""
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            bad = arr[~np.isfinite(arr) | (arr != np.round(arr))][0]
            raise ValueError(f"{source}: field {name!r} must hold whole numbers, got "
                             f"{float(bad)!r}")
    if arr.size and np.max(np.abs(arr.astype(float))) > 2.0 ** 53:
        raise ValueError(f"{source}: field {name!r} holds numbers beyond 2**53")
    return arr.astype(int)


def _checked_metrics(source: str, metrics) -> dict:
    """The metrics of a loaded result: names to numbers, null (no value) read as nan."""
    if not isinstance(metrics, dict):
        raise ValueError(f"{source}: field 'metrics' must be a JSON object, got "
                         f"{type(metrics).__name__}")
    out = {}
    for key, value in metrics.items():
        if value is None:
            value = float("nan")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{source}: field 'metrics' must map names to numbers (or null "
                             f"for no value), got {key!r}: {str(value)[:60]}")
        out[key] = value
    return out


def _checked_fields(source: str, arrays: dict, meta: dict) -> dict:
    """The fields of a loaded result, each checked: types, shapes that agree, finite values."""
    def bad(field, why):
        return ValueError(f"{source}: field {field!r} {why}")

    out = {}
    for name, arr in arrays.items():
        if arr.dtype.kind not in "fiu":
            raise bad(name, f"must be numbers, got dtype {arr.dtype}")
        out[name] = (_whole_numbers(source, name, arr) if name == "iterations"
                     else arr.astype(float))
    t, q = out["t"], out["q"]
    if t.ndim != 1 or t.size < 1:
        raise bad("t", f"must be a 1-D array of sample times, got shape {t.shape}")
    n_s = t.size - 1
    if q.ndim != 2 or q.shape[0] != n_s + 1 or q.shape[1] < 4:
        raise bad("q", f"must have shape ({n_s + 1}, N+2) with N >= 2, got {q.shape}")
    n = q.shape[1] - 2
    shapes = {"u": (n_s, n + 2), "link_errors": (n_s + 1, n), "joint_angles": (n_s + 1, n - 1),
              "estimates": (n_s, 2), "solve_times": (n_s,), "iterations": (n_s,)}
    for name, shape in shapes.items():
        if out[name].shape != shape:
            raise bad(name, f"must have shape {shape} (from t and q), got {out[name].shape}")
    for name in ("t", "q", "u", "link_errors", "joint_angles", "estimates"):
        if not np.all(np.isfinite(out[name])):
            raise bad(name, "must contain only finite numbers (no nan or inf)")
    times = out["solve_times"]
    if np.any(np.isinf(times)) or np.any(times[np.isfinite(times)] < 0):
        raise bad("solve_times", "must be >= 0 [s], or nan for a failed solve")
    if np.any(out["iterations"] < -1):
        raise bad("iterations", "must be >= 0, or -1 for a failed solve")
    if n_s and not np.all(np.diff(t) > 0):
        raise bad("t", "must increase")
    failures = meta.get("failures")
    if not isinstance(failures, list) or not all(
            isinstance(f, list) and len(f) == 2 and isinstance(f[0], int)
            and not isinstance(f[0], bool) and 0 <= f[0] < n_s and isinstance(f[1], str)
            for f in failures):
        raise bad("failures", f"must be a list of [sample, explanation] pairs with samples "
                              f"0..{n_s - 1}, got {str(failures)[:80]}")
    if not isinstance(meta.get("info"), dict):
        raise bad("info", f"must be a JSON object, got {type(meta.get('info')).__name__}")
    return dict(out, failures=[tuple(f) for f in failures],
                metrics=_checked_metrics(source, meta.get("metrics")), info=meta["info"])


def _checked_fields_2(source: str, arrays: dict, fields: dict) -> dict:
    """The format-2 fields of a loaded result, checked against the others (empty for an older
    file: the result fills them)."""
    n_s = fields["u"].shape[0]
    shapes = {"measurements": (n_s, 2), "position_estimates": (n_s, 2),
              "true_currents": (n_s, 2), "covariances": (n_s, 4, 4)}
    out = {}
    for name, arr in arrays.items():
        if arr.dtype.kind not in "fiu":
            raise ValueError(f"{source}: field {name!r} must be numbers, got dtype {arr.dtype}")
        arr = arr.astype(float)
        if arr.shape != shapes[name]:
            raise ValueError(f"{source}: field {name!r} must have shape {shapes[name]} (from "
                             f"t and q), got {arr.shape}")
        if name != "covariances" and not np.all(np.isfinite(arr)):
            raise ValueError(f"{source}: field {name!r} must contain only finite numbers "
                             "(no nan or inf)")
        out[name] = arr
    if "covariances" in out:
        P = out["covariances"]
        known = np.all(np.isfinite(P), axis=(1, 2))
        if np.any(np.isinf(P)) or np.any(~known & ~np.all(np.isnan(P), axis=(1, 2))):
            raise ValueError(f"{source}: field 'covariances' must hold, at each solve, a "
                             "finite matrix or only nan (no estimator covariance)")
        Pk = P[known]
        if Pk.size and (not np.allclose(Pk, np.swapaxes(Pk, 1, 2), atol=1e-12)
                        or np.any(np.diagonal(Pk, axis1=1, axis2=2) < 0)):
            raise ValueError(f"{source}: field 'covariances' must be symmetric with a "
                             "nonnegative diagonal")
    return out


def _checked_optional(source: str, arrays: dict, q_shape: tuple) -> dict:
    """The optional arrays of a loaded result (a dynamic plant's), each checked; absent ones
    are None."""
    n_s, m = q_shape[0] - 1, q_shape[1]
    out = {}
    for name, arr in arrays.items():
        if arr.dtype.kind not in "fiu":
            raise ValueError(f"{source}: field {name!r} must be numbers, got dtype {arr.dtype}")
        arr = arr.astype(float)
        ok = (arr.ndim == 3 and arr.shape[0] == n_s and arr.shape[1] >= 1
              and arr.shape[2] == m) if name == "forces" else arr.shape == (n_s, m)
        if not ok:
            shape = f"({n_s}, n_c, {m})" if name == "forces" else f"({n_s}, {m})"
            raise ValueError(f"{source}: field {name!r} must have shape {shape} (from t and "
                             f"q), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{source}: field {name!r} must contain only finite numbers "
                             "(no nan or inf)")
        out[name] = arr
    return out


def dynamic_metrics(forces, tracking_errors, max_tracking_errors, saturated, *,
                    limits) -> dict:
    """What a dynamic plant adds to :func:`closed_loop_metrics`.

    Returns
    -------
    dict with ``max_tracking_position`` [m] and ``max_tracking_angle`` [rad] (the largest
    ``|q - q_ref|`` at the controller's ticks and the intervals' ends, over p and over theta),
    ``rms_tracking_angle`` [rad] (of the intervals' ends), ``max_force`` [N] and ``max_torque``
    [N m] (the largest generalised forces used), ``rms_force`` [N], ``rms_torque`` [N m] and
    ``saturated_fraction`` (of the ticks' components at their limit) and, when ``limits``
    (the controller's, shape (N+2,)) is given, ``force_limit``, ``torque_limit``.
    """
    F = as_finite_array("forces", forces)
    if F.ndim != 3 or min(F.shape) < 1 or F.shape[2] < 4:
        raise ValueError(f"forces must have shape (K, n_c, N+2) with K, n_c >= 1, got "
                         f"{F.shape}")
    K, m = F.shape[0], F.shape[2]
    worst = _shaped("max_tracking_errors", max_tracking_errors, (K, m), "forces")
    e = _shaped("tracking_errors", tracking_errors, (K, m), "forces")
    saturated = _shaped("saturated", saturated, (K,), "forces")
    if np.any((saturated < 0) | (saturated > 1)):
        raise ValueError("saturated must hold fractions in [0, 1]")
    if limits is not None:
        limits = _shaped("limits", limits, (m,), "forces")
        if np.any(limits <= 0):
            raise ValueError(f"limits must be > 0, got {limits.tolist()}")
    return {
        "max_tracking_position": float(worst[:, :2].max()),
        "max_tracking_angle": float(worst[:, 2:].max()),
        "rms_tracking_angle": float(np.sqrt(np.mean(e[:, 2:] ** 2))),
        "max_force": float(np.abs(F[..., :2]).max()),
        "max_torque": float(np.abs(F[..., 2:]).max()),
        "rms_force": float(np.sqrt(np.mean(F[..., :2] ** 2))),
        "rms_torque": float(np.sqrt(np.mean(F[..., 2:] ** 2))),
        "saturated_fraction": float(np.mean(saturated)),
        **({} if limits is None else {"force_limit": float(limits[0]),
                                      "torque_limit": float(limits[2])}),
    }


def _plant_of(plant, settings, true_current, *, measurement_noise: float, seed: int):
    """The plant of :func:`simulate` and its name: one of :data:`snaketutor.plants.PLANTS`
    built for the controller's robot and sampling interval, or a Plant object (checked against
    them and the true current)."""
    if isinstance(plant, str):
        plant_obj = PLANTS.build(plant, n_links=settings.n_links,
                                 half_length=settings.half_length, dt=settings.dt,
                                 current=true_current, measurement_noise=measurement_noise,
                                 seed=seed)
        return plant_obj, plant
    accepts = f"one of {tuple(PLANTS)} or a Plant object (dt, nu, reset, state, measure, step)"
    if not inspect.isclass(plant) and not isinstance(plant, Plant):
        raise ValueError(f"plant must be {accepts}, got {type(plant).__name__}")
    check_instance("plant", plant, Plant, accepts)
    if measurement_noise > 0:
        raise ValueError("measurement_noise applies to the plants made by name; a Plant "
                         "object measures as it does itself: give measurement_noise = 0")
    dt = plant.dt
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or \
            abs(dt - settings.dt) > 1e-12:
        raise ValueError(f"plant.dt must equal the controller's delta = {settings.dt:g} s, "
                         f"got {dt!r}")
    n = settings.n_links
    if plant.nu != n + 2:
        raise ValueError(f"plant.nu must be the controller's input size N + 2 = {n + 2}, got "
                         f"{plant.nu!r}")
    own = getattr(plant, "current", None)
    constant = not callable(true_current)
    if own is not None and not (own is true_current or (
            constant and not callable(own)
            and np.allclose(np.asarray(own, dtype=float), true_current))):
        shown = own if callable(own) else list(np.asarray(own, dtype=float))
        raise ValueError(f"plant's current {shown} differs from current = "
                         f"{true_current if callable(true_current) else true_current.tolist()}"
                         ": give both the same TRUE current")
    return plant, type(plant).__name__


def obstacle_metrics(q, obstacles, half_length, *, ticks=None) -> dict:
    """The clearance of a recorded run from an obstacle field (beyond the paper).

    Between two samples the kinematic plant (3), its input held, moves the configuration on a
    straight line when the current is constant over the interval (a constant one, or
    :class:`snaketutor.currents.StepCurrent`, which steps at sample times); along it the
    clearance is computed by :func:`snaketutor.obstacles.interval_clearances`, at most
    :data:`snaketutor.obstacles.MOTION_TOLERANCE` below the true minimum. For a current that
    changes within an interval the same straight line between the recorded samples is used.

    Parameters
    ----------
    q : ndarray, shape (K+1, N+2)
        The configurations at the samples.
    obstacles : sequence of Disc
    half_length : float
        l [m].
    ticks : sequence of ndarray, shape (n_c + 1, N+2), optional
        Per interval, the configurations at finer times (a dynamic plant's controller ticks):
        the motion is then taken straight between those.

    Returns
    -------
    dict with ``min_clearance`` [m] along the motion, ``min_sample_clearance`` [m] at the
    samples, ``collision_samples`` (samples with clearance < 0) and ``collision_intervals``
    (intervals along which some link overlaps a disc).
    """
    q = as_finite_array("q", q)
    if q.ndim != 2 or len(q) < 2:
        raise ValueError(f"q must have shape (K+1, N+2) with K >= 1 intervals, got {q.shape}")
    at = clearance(q, obstacles, half_length)
    if ticks is None:
        along = interval_clearances(q, obstacles, half_length)
    else:
        if not isinstance(ticks, (list, tuple, np.ndarray)) or len(ticks) != len(q) - 1:
            raise ValueError(f"ticks must be a sequence of {len(q) - 1} arrays (one per "
                             f"interval, each of shape (n_c + 1, {q.shape[1]})), got "
                             f"{type(ticks).__name__}")
        along = np.empty(len(ticks))
        for k, t in enumerate(ticks):
            t = as_finite_array(f"ticks[{k}]", t)
            if t.ndim != 2 or len(t) < 2 or t.shape[1] != q.shape[1]:
                raise ValueError(f"ticks[{k}] must have shape (n_c + 1, {q.shape[1]}) with "
                                 f"n_c >= 1 and as many columns as q, got {t.shape}")
            along[k] = interval_clearances(t, obstacles, half_length).min()
        along = np.minimum(along, np.minimum(at[:-1], at[1:]))
    return {"min_clearance": float(along.min()), "min_sample_clearance": float(at.min()),
            "collision_samples": int(np.sum(at < 0)),
            "collision_intervals": int(np.sum(along < 0))}


def _upgrade_clearance_metrics(fields: dict) -> None:
    """A result saved before the clearance between samples was measured: its
    ``min_clearance`` was the samples' (now ``min_sample_clearance``); the motion's is
    computed from its configurations and field, as :func:`simulate` does today."""
    metrics, info = fields["metrics"], fields["info"]
    if "min_clearance" not in metrics or "min_sample_clearance" in metrics:
        return
    try:
        field_ = check_obstacles("obstacles", info.get("obstacles"))
        l = float(info["settings"]["half_length"])
    except (TypeError, ValueError, KeyError):
        return                                  # no field to measure against: as saved
    if field_ and l > 0:
        metrics.update(obstacle_metrics(fields["q"], field_, l))


def _json_safe(value):
    """``value`` with every non-finite float replaced by None (JSON has no nan/inf)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def simulate(mpc: PathController, q0=None, duration: float = PAPER_DURATION,
             current=PAPER_CURRENT,
             estimate="known", seed: int = 0, progress=None, obstacles=None, *,
             measurement_noise: float = 0.0, plant="kinematic",
             limits=None) -> SimulationResult:
    """Run the MPC in closed loop with the kinematic plant, as in Section 4 (or with the
    robot's dynamics under a low-level controller, ``plant="dynamic"``).

    Parameters
    ----------
    mpc : ShapeMPC or PathController
        The controller (built once; re-solved every sample, warm-started): the paper's
        :class:`snaketutor.mpc.ShapeMPC`, or any controller with the :class:`PathController`
        protocol (the loop's ``reset`` and ``solve``, and the ``path``, ``settings``,
        ``obstacles`` and ``describe()`` the scenario reads). Its ``solve`` may raise a
        :class:`snaketutor.loop.ControllerError`, recorded as a failed solve.
    q0 : array_like, shape (N+2,), optional
        Initial configuration; default the paper's, p = (-1, -1) m and all angles zero.
    duration : float
        [s], a whole multiple of the MPC's delta (default 15 s: our reading of the paper,
        whose snapshots run to t = 13 s).
    current : (float, float) or callable
        The TRUE current V_c [m/s] that the plant integrates: a constant pair, or a function
        of time ``current(t) -> (V_cx, V_cy)`` (e.g. :class:`snaketutor.currents.StepCurrent`).
    estimate : {"known", "stochastic", "unknown", "kalman"} or Estimator
        The MPC's estimate: V_c itself; a fresh draw from N(V_c, 0.04^2 I_2) at every sample
        from a generator seeded by ``seed``; zero; or a Kalman filter on the measured
        positions and the applied inputs (:class:`snaketutor.kalman.KalmanCurrent`, assuming
        the sensor's ``measurement_noise``) -- :mod:`snaketutor.estimators`. Or any object
        with the :class:`snaketutor.loop.Estimator` methods (e.g. a ``KalmanCurrent`` tuned
        by hand).
    seed : int
        Seed of the stochastic estimate and of the measurement noise, two independent streams
        (the same seed gives identical results).
    progress : callable, optional
        Called as ``progress(k, K)`` after every sample (e.g. to drive a progress bar).
    obstacles : sequence of snaketutor.obstacles.Disc, optional
        The obstacle field the run's clearance is measured against (beyond the paper); default
        the MPC's own ``mpc.obstacles``. Give it to measure a controller that does not know
        the obstacles (the head-only or the unconstrained shape MPC) in the same field. With
        obstacles, ``metrics`` has (:func:`obstacle_metrics`) ``min_clearance`` [m], the
        smallest clearance along the whole motion, between the samples too;
        ``min_sample_clearance`` [m], the smallest at the samples;
        ``collision_samples``, the samples with clearance < 0; and ``collision_intervals``,
        the intervals during which some link overlaps a disc. ``q0`` must be clear of every
        obstacle.
    measurement_noise : float
        sigma [m] >= 0, default 0: the controller measures the centre of mass with Gaussian
        noise of this standard deviation in each coordinate, the joint angles exactly
        (:class:`snaketutor.plants.KinematicPlant`). The "known", "stochastic" and "unknown"
        estimates hand the MPC the raw measurement.
    plant : {"kinematic", "dynamic"} or Plant
        The system the MPC acts on: the kinematic model (3), as in the paper; the underwater
        snake robot's dynamics (:class:`snaketutor.dynamics.SnakeDynamics`, the MPC's N and
        l, the literature's parameters) under the computed-torque controller that tracks the
        plan (:class:`snaketutor.plants.DynamicPlant` with its defaults); or any object with
        the :class:`snaketutor.loop.Plant` protocol and the MPC's delta (a
        :class:`~snaketutor.plants.DynamicPlant` with other gains, limits or parameters). A
        plant with a ``current`` must have ``current`` as its true current. A plant with a
        ``last_step`` (:class:`~snaketutor.plants.DynamicStep`) has its forces and tracking
        errors recorded. The Kalman filter (``estimate="kalman"`` or a
        :class:`~snaketutor.kalman.KalmanCurrent`) needs the kinematic plant: its model is (3),
        and with any other plant it is refused (see Raises).
    limits : snaketutor.limits.Limits, optional
        The bounds on the work of this call (default the active ones,
        :func:`snaketutor.limits.active_limits`): ``duration / delta`` samples at most
        ``max_samples``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    TypeError, ValueError
        For an argument that is not accepted (checked before the first sample; the message
        names it), for more samples than the limit ``max_samples``, and for the Kalman filter
        with a plant that is not a :class:`~snaketutor.plants.KinematicPlant`: the filter's
        model (3) takes the commanded velocity ``u_p`` as the centre of mass's rate, while the
        dynamic plant's low-level controller realises the plan's reference, so the current is
        not observable as the filter models it (measured on the paper's setting: 148 of 150
        solves failed, the joints reached 134-156 deg).

    Warns
    -----
    FailedSolvesWarning
        When more than :data:`FAILURE_WARNING_FRACTION` of the solves failed.

    Notes
    -----
    A failed solve does not end the run: the next input of the last successful plan is applied
    (the plan shifted by the number of samples since it was made; its last input when it runs
    out), the failure is recorded in ``result.failures`` and a warning is issued. Before the
    first successful plan there is no plan to fall back on: the input is zero (the robot drifts
    with the current).
    """
    with using(limits):
        return _simulate(mpc, q0, duration, current, estimate, seed, progress, obstacles,
                         measurement_noise, plant)


def _simulate(mpc, q0, duration, current, estimate, seed, progress, obstacles,
              measurement_noise, plant) -> SimulationResult:
    _check_controller(mpc)
    s = mpc.settings
    n = s.n_links
    q = paper_initial_state(n) if q0 is None else check_configuration("q0", q0, n)
    duration = check_real("duration", duration, positive=True)
    K = check_limit("max_samples", "duration", whole_multiple("duration", duration, s.dt),
                    what="duration / dt samples")
    true_current = check_current_profile("current", current)
    seed = check_int("seed", seed, minimum=0)
    noise = check_real("measurement_noise", measurement_noise, nonnegative=True)
    check_progress(progress)
    field_ = mpc.obstacles if obstacles is None else check_obstacles("obstacles", obstacles)
    check_start_clear("q0", q, field_, s.half_length)
    if isinstance(estimate, str):
        estimator = make_estimator(estimate, true_current, seed, measurement_noise=noise)
        estimate_name = estimate
    else:
        accepts = f"one of {ESTIMATES} or an Estimator object (reset, estimate, applied)"
        if not inspect.isclass(estimate) and not isinstance(estimate, Estimator):
            raise ValueError(f"estimate must be {accepts}, got {estimate!r}"[:300])
        estimator = check_instance("estimate", estimate, Estimator, accepts)
        estimate_name = str(getattr(estimate, "name", type(estimate).__name__))
    kinematic = PLANTS.check(plant).kinematic if isinstance(plant, str) else \
        isinstance(plant, KinematicPlant)
    if isinstance(estimator, KalmanCurrent) and not kinematic:
        shown = plant if isinstance(plant, str) else type(plant).__name__
        raise ValueError(
            f"estimate={estimate_name!r} (the Kalman filter) works with the kinematic plant "
            f"only, not with plant={shown!r}: the filter's model (3) takes the commanded "
            "velocity u_p as the rate of the centre of mass, while the dynamic plant's "
            "low-level controller realises the plan's reference, so the current is not "
            "observable as the filter models it (on the paper's setting 148 of 150 solves "
            "failed). Use plant='kinematic', or estimate='known', 'stochastic' or 'unknown'.")
    plant, plant_name = _plant_of(plant, s, true_current, measurement_noise=noise, seed=seed)
    loop = ClosedLoop(mpc, plant, estimator, q)

    def warn(sample):
        if sample.failure is not None:
            warnings.warn(f"t = {sample.t:.2f} s: {sample.failure}; applying the previous "
                          f"plan's next input", RuntimeWarning, stacklevel=5)

    steps = []
    observers = [warn]
    if hasattr(plant, "last_step"):
        observers.append(lambda sample: steps.append(plant.last_step))
    wall = time.perf_counter()
    samples = loop.run(K, observers=observers, progress=progress)
    wall = time.perf_counter() - wall

    qs = np.vstack([q] + [smp.q_next for smp in samples])
    us = np.array([smp.u for smp in samples])
    estimates = np.array([smp.current_estimate for smp in samples])
    solve_times = np.array([smp.solve_time for smp in samples])
    iterations = np.array([smp.iterations for smp in samples], dtype=int)
    failures = [(smp.k, str(smp.failure)) for smp in samples if smp.failure is not None]
    measured = np.array([smp.measurement[:2] for smp in samples])
    positions = np.array([smp.q_estimate[:2] for smp in samples], dtype=float)
    currents = np.array([evaluate_current(true_current, smp.t) if callable(true_current)
                         else true_current for smp in samples])
    covariances = np.array([np.full((4, 4), np.nan) if smp.covariance is None
                            or np.shape(smp.covariance) != (4, 4) else smp.covariance
                            for smp in samples])
    link_errors = np.asarray(path_link_errors(mpc.path, qs, s.half_length, n), dtype=float)
    joint_angles = relative_angles(qs[:, 2:])
    metrics = closed_loop_metrics(link_errors, joint_angles, us, solve_times,
                                  joint_limit=s.joint_limit, input_limits=s.input_limits)
    metrics["wall_time"] = wall
    metrics["failures"] = len(failures)
    if len(failures) > FAILURE_WARNING_FRACTION * K:
        warnings.warn(f"{len(failures)} of the {K} solves failed (more than "
                      f"{FAILURE_WARNING_FRACTION:.0%}): the run's metrics describe the "
                      f"fallback inputs more than the controller; the first failure, at "
                      f"t = {failures[0][0] * s.dt:.2f} s: "
                      f"{failures[0][1].splitlines()[0]}", FailedSolvesWarning, stacklevel=3)
    if field_:                                       # beyond the paper: Fig. 1's clearance
        ticks = [st.q for st in steps] if steps else None
        metrics.update(obstacle_metrics(qs, field_, s.half_length, ticks=ticks))
    info = {
        "path": str(mpc.path.expr), "settings": dataclasses.asdict(s), "duration": duration,
        "current": (repr(true_current) if callable(true_current)
                    else true_current.tolist()),
        "estimate": estimate_name, "seed": seed, **mpc.describe(),
    }
    if noise > 0:
        info["measurement_noise"] = noise
    if callable(true_current) and hasattr(true_current, "describe"):
        info["current_profile"] = str(true_current.describe())
    if not isinstance(estimate, str):
        info["estimator"] = repr(estimate)[:200]
    forces = tracking = None
    if plant_name != "kinematic":
        info["plant"] = plant_name
        if hasattr(plant, "describe"):
            info["plant_settings"] = plant.describe()
    if steps:
        forces = np.array([st.forces for st in steps])
        tracking = np.array([st.tracking_error for st in steps])
        metrics.update(dynamic_metrics(forces, tracking,
                                       [st.max_tracking_error for st in steps],
                                       [st.saturated for st in steps],
                                       limits=getattr(getattr(plant, "controller", None),
                                                      "limits", None)))
    if field_:
        info["obstacles"] = [o.to_dict() for o in field_]
        info.setdefault("obstacle_margin", None)      # a controller that knows no obstacles
    info = json.loads(json.dumps(info))   # plain JSON types, so a loaded result compares equal
    return SimulationResult(t=s.dt * np.arange(K + 1), q=qs, u=us, link_errors=link_errors,
                            joint_angles=joint_angles, estimates=estimates,
                            solve_times=solve_times, iterations=iterations, failures=failures,
                            metrics=metrics, info=info, measurements=measured,
                            position_estimates=positions, true_currents=currents,
                            covariances=covariances, forces=forces,
                            tracking_errors=tracking)


def check_result(name: str, result, *, dynamic: bool = False) -> SimulationResult:
    """``result`` when it is a :class:`SimulationResult` (with ``dynamic``: of a dynamic
    plant, with its forces and tracking errors); otherwise an error naming ``name``."""
    check_text("name", name)
    check_instance(name, result, SimulationResult, "a SimulationResult (what simulate "
                   "returns)")
    if dynamic and (result.forces is None or result.tracking_errors is None):
        raise ValueError(f"{name} must be a run of the dynamic plant (simulate(..., "
                         f"plant='dynamic'): with forces and tracking errors)")
    return result
