"""A recorded closed loop and its file: :class:`SimulationResult`, what
:func:`snaketutor.simulation.simulate` returns, saved to and loaded from ``.npz`` with every
field checked (:meth:`SimulationResult.save`, :meth:`SimulationResult.load`), and
:func:`check_result`, the one check of a result handed to a figure or a study.

The arrays are collected by the recorders of :mod:`snaketutor.recorders`; the metrics are
those of :mod:`snaketutor.simulation` (and :func:`snaketutor.obstacle_motion.obstacle_metrics`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np

from ._files import parse_json
from ._npz import MAX_JSON_DEPTH, read_npz, text_of, write_npz
from ._validation import check_instance, check_int, check_text
from .obstacle_motion import obstacle_metrics
from .obstacles import check_obstacles

__all__ = ["SimulationResult", "check_result"]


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
        :func:`snaketutor.simulation.closed_loop_metrics` of the run (and, in an obstacle
        field, :func:`snaketutor.obstacle_motion.obstacle_metrics`: the clearance along the motion
        and at the samples).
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
        it has no ``min_sample_clearance``) gets the metrics of
        :func:`snaketutor.obstacle_motion.obstacle_metrics`.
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


def _upgrade_clearance_metrics(fields: dict) -> None:
    """A result saved before the clearance between samples was measured: its
    ``min_clearance`` was the samples' (now ``min_sample_clearance``); the motion's is
    computed from its configurations and field, as :func:`snaketutor.simulation.simulate`
    does today."""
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
