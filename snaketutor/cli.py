"""The command line: ``python -m snaketutor simulate`` and ``python -m snaketutor table1``.

``simulate`` runs one closed loop (Section 4 of the paper) with every setting of
:class:`snaketutor.mpc_settings.MPCSettings` as a flag, writes the result (``--out run.npz`` or
``run.json``) and the figures (``--plot DIR``: Figs. 4, 5 and 6 of the paper as PNG files).
``table1`` runs the eight cases of Table 1 and prints ours beside the paper's numbers
(``--csv FILE`` writes them). A progress bar goes to stderr (``--quiet`` turns it off); results
go to stdout. Bad flags or values end with a message and exit code 2; so does an output that
cannot be written (a folder where the file should go, a folder that is not writable), checked
before the run starts.

Every output is written whole or not at all: an existing file is replaced only once its new
version is complete, and the files of one run (``--out`` and the figures of ``--plot``) are
renamed into place together at the end. Ctrl-C leaves either all of them or none, ends with
one line on stderr saying which, and exit code 130.

Examples
--------
::

    python -m snaketutor simulate --horizon 1 --duration 10 --out run.npz --plot figures/
    python -m snaketutor simulate --path "y - 0.5*sin(1.5*x)" --estimate unknown
    python -m snaketutor simulate --estimate kalman --measurement-noise 0.01 \
        --current-step 6:0.25,-0.2
    python -m snaketutor simulate --obstacles field.json --duration 15
    python -m snaketutor table1 --csv table1.csv
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import re
import sys
import warnings
from pathlib import Path as FilePath

from ._files import FileBatch, unwritable_reason

__all__ = ["main", "build_parser"]

#: The figures ``--plot DIR`` writes, in order.
FIGURE_FILES = ("fig4_angles_velocities.png", "fig5_link_errors.png", "fig6_snapshots.png")

_DEFAULTS = None


def _defaults():
    global _DEFAULTS
    if _DEFAULTS is None:
        from .mpc_settings import MPCSettings

        _DEFAULTS = MPCSettings()
    return _DEFAULTS


def _floats(text: str) -> tuple[float, ...]:
    """``"1,1,1"`` -> (1.0, 1.0, 1.0), for the weight flags."""
    try:
        values = tuple(float(v) for v in text.replace(" ", "").split(",") if v != "")
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of numbers (e.g. 1,1,1,1,1,15)") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def _folder(text: str) -> str:
    """A folder name, made absolute (so it means the same wherever the work runs)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a folder name, got an empty one")
    return os.path.abspath(text)


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


#: (SolverOptions field, flag type, help) of every solver option
_SOLVER_FLAGS = (
    ("tol", _float, "the back-ends' convergence tolerance"),
    ("max_iter", int, "iteration limit of the NLP solvers (ipopt, fatrop, sqpmethod)"),
    ("ipm_max_iter", int, "iteration limit of the structured interior point before ipopt takes "
                          "over"),
    ("qp_max_iter", int, "iteration limit of the real-time iteration's QP solver"),
    ("ipopt_warm_mu", _float, "ipopt's initial barrier parameter when warm-started"),
    ("fatrop_warm_mu", _float, "fatrop's initial barrier parameter when warm-started"),
    ("jit_cache", _folder, "folder of the JIT's compiled-object cache (default "
                       "$SNAKETUTOR_JIT_CACHE or ~/.cache/snaketutor/jit)"),
)


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    pass


def _add_limit_flag(sub) -> None:
    from .limits import Limits

    sub.add_argument("--limit", action="append", default=[], metavar="NAME=VALUE",
                     help="raise (or lower) a bound on the work of the run, e.g. "
                          "max_samples=60000; NAME one of " + ", ".join(Limits.field_names())
                          + " (snaketutor.limits.Limits, where the defaults are explained)")


def _limits_from(args, sub_parser):
    """The limits of the run: the active ones with every ``--limit NAME=VALUE`` applied."""
    from .limits import active_limits, limits_from_text

    if any(not entry.strip() for entry in args.limit):
        sub_parser.error("argument --limit: expected NAME=VALUE, got an empty value")
    try:
        return limits_from_text(",".join(args.limit), "argument --limit",
                                base=active_limits())
    except (TypeError, ValueError) as exc:
        sub_parser.error(str(exc))


def _with_flag(message: str, sub_parser) -> str:
    """A package error as the command line reports it: prefixed ``argument --flag:`` when it
    begins with the name of a setting that has a flag (``horizon must be ...``)."""
    word = re.match(r"[A-Za-z_][A-Za-z0-9_]*", message)     # "Q[0] = ..." names Q
    first = word.group(0) if word else ""
    for action in sub_parser._actions:
        if action.dest == first and action.option_strings:
            return f"argument {action.option_strings[0]}: {message}"
    return message


def _degrees(sub_parser, flag: str, value: float, *, positive: bool = False,
             below: float | None = None) -> None:
    """A flag in degrees checked in degrees (before it becomes radians)."""
    if positive and not value > 0:
        sub_parser.error(f"argument {flag}: must be > 0 degrees, got {value:g}")
    if below is not None and not value < below:
        sub_parser.error(f"argument {flag}: must be below {below:g} degrees, got {value:g}")
    if abs(value) > 1e9:
        sub_parser.error(f"argument {flag}: must be at most 1e+09 degrees in magnitude, got "
                         f"{value:g}")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m snaketutor`` (two subcommands)."""
    from .path_registry import PATH_SPECS
    from .scenario import PAPER_CURRENT, PAPER_DURATION
    from .simulation import ESTIMATES
    from .solvers import BACKENDS, DEFAULT_SOLVER, SolverOptions
    from .studies.table1 import CASE_KEYS

    d = _defaults()
    parser = argparse.ArgumentParser(
        prog="python -m snaketutor",
        description="Closed-loop runs of the shape-fitting MPC of 'MPC Path Following with "
                    "Macroscopic Shape Adjustment for AIAUVs' (Section 4, Table 1).",
        formatter_class=_Formatter)
    sub = parser.add_subparsers(dest="command", metavar="{simulate,table1}", required=True)

    sim = sub.add_parser(
        "simulate", formatter_class=_Formatter,
        help="run one closed loop, print its metrics, optionally save it and plot it",
        description="Run the MPC (11)-(13) in closed loop with the kinematic plant (3) and print "
                    "the metrics of Table 1. Defaults are the paper's settings (Section 4); the "
                    "ones the paper does not state (--half-length, --duration and the solver "
                    "options) are ours.")
    g = sim.add_argument_group("the path and the run")
    g.add_argument("--path", default="sinusoid", metavar="SPEC",
                   help="the path: " + "; ".join(f"'{k}' = {v}" for k, v in PATH_SPECS.items())
                        + "; or any potential Phi(x, y) in Python syntax, e.g. "
                          "'y - 0.5*sin(1.5*x)'")
    g.add_argument("--current", nargs=2, type=_float, default=list(PAPER_CURRENT),
                   metavar=("VCX", "VCY"), help="the true ocean current V_c [m/s]")
    changing = g.add_mutually_exclusive_group()
    changing.add_argument("--current-step", default=None, metavar="T:VX,VY",
                          help="the current steps from --current to (VX, VY) [m/s] at t = T "
                               "[s], e.g. 6:0.25,-0.2")
    changing.add_argument("--current-rotate", type=_float, default=None, metavar="DEG_S",
                          help="the current keeps the speed of --current and turns at "
                               "DEG_S [deg/s]")
    changing.add_argument("--current-tide", type=_floats, default=None, metavar="AX,AY,PERIOD",
                          help="the current is --current + (AX, AY) sin(2 pi t / PERIOD), "
                               "PERIOD in s")
    g.add_argument("--estimate", choices=ESTIMATES, default="known",
                   help="the MPC's current estimate: V_c itself, a fresh draw from "
                        "N(V_c, 0.04^2 I) at every step, zero, or a Kalman filter on the "
                        "measured positions and the applied inputs")
    g.add_argument("--measurement-noise", type=_float, default=0.0, metavar="SIGMA",
                   help="standard deviation [m] of the noise on the measured centre of mass "
                        "(the joint angles are measured exactly)")
    g.add_argument("--process-std", type=_float, default=None, metavar="SIGMA_A",
                   help="with --estimate kalman: the filter's process noise [m/s^2], how fast "
                        "it believes the current may change (default 0.2)")
    g.add_argument("--seed", type=int, default=0,
                   help="seed of the stochastic estimate and of the measurement noise")
    g.add_argument("--duration", type=_float, default=PAPER_DURATION,
                   help="simulated time [s], a multiple of --dt (15 s is our reading)")
    g.add_argument("--q0", type=_floats, default=None, metavar="PX,PY,TH1,...",
                   help="initial configuration (p_x, p_y [m], theta_1..theta_N [rad]), "
                        "comma-separated; write --q0=-1,-1,0,... when it starts with a minus; "
                        "default the paper's p = (-1, -1), all angles 0")
    ob = sim.add_argument_group("obstacles (beyond the paper: its Fig. 1 in closed loop)")
    ob.add_argument("--obstacles", default=None, metavar="FILE.json",
                    help='discs to avoid, a JSON list of {"center": [x, y], "radius": r} [m]: '
                         "constraints of the MPC, and the run's clearance measured")
    ob.add_argument("--obstacle-margin", type=_float, default=None, metavar="M",
                    help="[m] the clearance the MPC keeps from every disc "
                         "(default: snaketutor.obstacles.OBSTACLE_MARGIN)")
    ob.add_argument("--measure-only", action="store_true",
                    help="measure the clearance from --obstacles without constraining the MPC")
    ob.add_argument("--link-weights", choices=("paper", "head"), default="paper",
                    help="Q and F: the paper's (13a)/(13b), or head-only following")
    m = sim.add_argument_group("MPC settings (MPCSettings fields; (13) and Section 4)")
    m.add_argument("--n-links", type=int, default=d.n_links, help="N, the number of links")
    m.add_argument("--half-length", type=_float, default=d.half_length,
                   help="l [m], half a link's length (not stated in the paper)")
    m.add_argument("--horizon", type=_float, default=d.horizon, help="T_mpc [s]")
    m.add_argument("--dt", type=_float, default=d.dt, help="delta_mpc [s], the sampling interval")
    m.add_argument("--Q", type=_floats, default=None, metavar="W1,...,WN",
                   help="diagonal of Q (12a), tail first; default (13a): 1,...,1,15")
    m.add_argument("--F", type=_floats, default=None, metavar="W1,...,WN",
                   help="diagonal of the terminal weight F (12b); default (13b): 1,...,1,15")
    m.add_argument("--R", type=_floats, default=None, metavar="W1,...,WN+2",
                   help="diagonal of R (12a), N + 2 entries; default (13c): 0.01,0.01 then "
                        "30*pi/180 for every link")
    m.add_argument("--w-N", type=_float, default=d.w_N, dest="w_N",
                   help="w_N, the weight of the head-velocity term (12a)")
    m.add_argument("--k", type=_float, default=d.k, help="k, the guidance gain of (9)")
    m.add_argument("--h", type=int, choices=(-1, 1), default=d.h,
                   help="h, the direction of travel in (9) (-1: towards +x on the sinusoid)")
    m.add_argument("--joint-limit", type=_float, default=math.degrees(d.joint_limit),
                   help="phi_max [deg] of (11c)")
    m.add_argument("--angular-rate-limit", type=_float,
                   default=math.degrees(d.angular_rate_limit),
                   help="limit on every link-angle rate [deg/s] of (11d)")
    m.add_argument("--linear-rate-limit", type=_float, default=d.linear_rate_limit,
                   help="limit on u_px and u_py [m/s] of (11d)")
    o = SolverOptions()
    n = sim.add_argument_group("solver options (SolverOptions fields; ours, not the paper's)")
    for name, kind, words in _SOLVER_FLAGS:
        n.add_argument(f"--{name.replace('_', '-')}", type=kind, default=getattr(o, name),
                       dest=name, help=words)
    m.add_argument("--solver", choices=list(BACKENDS), default=DEFAULT_SOLVER,
                   help="the back-end that solves (11)-(13): "
                        + "; ".join(f"{k}: {v.description}" for k, v in BACKENDS.items()))
    m.add_argument("--jit", choices=("auto", "on", "off"), default="auto",
                   help="compile the solver's functions with gcc: auto (default: for "
                        + " and ".join(n for n in BACKENDS.names() if BACKENDS[n].jit_default)
                        + ", where gcc works), on, off")
    o = sim.add_argument_group("output")
    o.add_argument("--out", default=None, metavar="FILE",
                   help="write the result: FILE.npz (reload with SimulationResult.load) or "
                        "FILE.json; an existing file is replaced")
    o.add_argument("--plot", default=None, metavar="DIR",
                   help=f"write {', '.join(FIGURE_FILES[:-1])} and {FIGURE_FILES[-1]} into DIR "
                        "(created if needed; existing figures of these names are replaced)")
    o.add_argument("--json", action="store_true", help="print the metrics as JSON")
    o.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    _add_limit_flag(sim)

    tab = sub.add_parser(
        "table1", formatter_class=_Formatter,
        help="run the eight cases of Table 1; print ours beside the paper's numbers",
        description="Run the cases of the paper's Table 1 (horizons 0.2 to 2.5 s with the "
                    "current known; known, stochastic and unknown current at 2 s) and print our "
                    "average link error, average solve time and number of active joint-angle "
                    "constraints beside the paper's. Takes some seconds per case.")
    tab.add_argument("--cases", type=lambda s: [c for c in s.split(",") if c], default=None,
                     metavar="KEY,...", help="only these cases, of: " + ", ".join(CASE_KEYS))
    tab.add_argument("--duration", type=_float, default=PAPER_DURATION,
                     help="simulated time per case [s]")
    tab.add_argument("--seed", type=int, default=0, help="seed of the stochastic estimate")
    tab.add_argument("--half-length", type=_float, default=d.half_length,
                     help="l [m] (not stated in the paper)")
    tab.add_argument("--csv", default=None, metavar="FILE",
                     help="also write the table as CSV (an existing file is replaced)")
    tab.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    _add_limit_flag(tab)
    parser.subcommands = {"simulate": sim, "table1": tab}   # for errors named by subcommand
    return parser


def _settings_from(args) -> dict:
    from .mpc_settings import MPCSettings

    names = {f.name for f in dataclasses.fields(MPCSettings)} - {"solver_options"}
    settings = {n: getattr(args, n) for n in names}
    settings.update({name: getattr(args, name) for name, _, _ in _SOLVER_FLAGS})
    settings["joint_limit"] = math.radians(args.joint_limit)
    settings["angular_rate_limit"] = math.radians(args.angular_rate_limit)
    return settings


def _print_metrics(metrics: dict, stream) -> None:
    rows = [("average link error (Table 1)", f"{metrics['avg_link_error']:.5f}"),
            ("RMS link error", f"{metrics['rms_link_error']:.5f}"),
            ("average solve time [s]", f"{metrics['avg_solve_time']:.4f}"),
            ("active joint-angle constraints", f"{metrics['active_constraints']}"),
            ("largest joint-angle violation [rad]", f"{metrics['max_joint_violation']:.2e}"),
            ("largest input violation", f"{metrics['max_input_violation']:.2e}"),
            ("failed solves", f"{metrics.get('failures', 0)}"),
            *([("smallest clearance along the motion [m]", f"{metrics['min_clearance']:.4f}"),
               ("smallest clearance at the samples [m]",
                f"{metrics['min_sample_clearance']:.4f}"),
               ("samples overlapping an obstacle", f"{metrics['collision_samples']}"),
               ("intervals overlapping an obstacle", f"{metrics['collision_intervals']}")]
              if "min_clearance" in metrics else []),
            ("wall time [s]", f"{metrics.get('wall_time', float('nan')):.1f}")]
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}", file=stream)


@dataclasses.dataclass
class _Session:
    """What a command has shown and written so far (for the message after Ctrl-C)."""

    progress: object = None
    written: list = dataclasses.field(default_factory=list)


def _check_destinations(sub_parser, outputs) -> None:
    """Exit with a usage error (code 2) naming the flag when any output cannot be written:
    ``outputs`` holds (flag, value, files to be written there, whether it is a folder)."""
    for flag, value, files, folder in outputs:
        why = unwritable_reason(value, folder=folder)
        for name in files if not why else ():
            why = unwritable_reason(FilePath(value) / name)
            if why:
                break
        if why:
            sub_parser.error(f"argument {flag}: {value!r} cannot be written ({why}); "
                             "checked before the run")


def _simulate(args, parser, stdout, stderr, session) -> int:
    import numpy as np

    from .limits import override
    from .mpc import ShapeMPC
    from .obstacles import load_obstacles
    from .path_registry import path_from_spec
    from .progress import TextProgress
    from .simulation import FAILURE_WARNING_FRACTION, simulate

    sim_parser = parser.subcommands["simulate"]
    if args.out is not None and FilePath(args.out).suffix not in (".npz", ".json"):
        sim_parser.error(f"argument --out: {args.out!r} must end in .npz or .json")
    for flag, target in (("--out", args.out), ("--plot", args.plot)):
        if target is not None and not target.strip():
            sim_parser.error(f"argument {flag}: must name a "
                             f"{'folder' if flag == '--plot' else 'file'}, got an empty name")
    _check_destinations(sim_parser, [
        (flag, value, files, folder) for flag, value, files, folder in (
            ("--out", args.out, (), False), ("--plot", args.plot, FIGURE_FILES, True))
        if value is not None])
    if not 0 < args.joint_limit < 180:
        sim_parser.error(f"argument --joint-limit: must be between 0 and 180 degrees, got "
                         f"{args.joint_limit:g}")
    _degrees(sim_parser, "--angular-rate-limit", args.angular_rate_limit, positive=True)
    if args.current_rotate is not None:
        _degrees(sim_parser, "--current-rotate", args.current_rotate)
    limits = _limits_from(args, sim_parser)
    if args.plot is not None:
        try:
            _plotting()                    # before the run: a broken matplotlib shows now
        except ImportError as exc:
            sim_parser.error(f"argument --plot: {exc}")
    try:
        path = path_from_spec(args.path)
    except (ValueError, TypeError) as exc:
        sim_parser.error(f"argument --path: {exc}")
    field, extra = (), {}
    if args.obstacles is not None:
        try:
            field = load_obstacles(args.obstacles)
        except FileNotFoundError:
            sim_parser.error(f"argument --obstacles: no such file {args.obstacles!r}")
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            sim_parser.error(f"argument --obstacles: {exc}")
        if not args.measure_only:
            extra["obstacles"] = field
    elif args.measure_only or args.obstacle_margin is not None:
        sim_parser.error("arguments --measure-only and --obstacle-margin need --obstacles FILE")
    if args.obstacle_margin is not None:
        extra["obstacle_margin"] = args.obstacle_margin
    if args.link_weights != "paper":
        extra["link_weights"] = args.link_weights
    try:
        jit = {"auto": None, "on": True, "off": False}[args.jit]
        current, estimate = _current_and_estimate(args, sim_parser)
        with override(limits):
            mpc = ShapeMPC(path, solver=args.solver, jit=jit, **_settings_from(args), **extra)
            q0 = None if args.q0 is None else np.asarray(args.q0, dtype=float)
            progress = None if args.quiet else TextProgress("simulate", stream=stderr)
            session.progress = progress
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", RuntimeWarning)
                result = simulate(mpc, q0, args.duration, current, estimate=estimate,
                                  seed=args.seed, progress=progress,
                                  measurement_noise=args.measurement_noise,
                                  obstacles=field or None)
    except (ValueError, TypeError) as exc:
        sim_parser.error(_with_flag(str(exc), sim_parser))
    for w in caught:
        print(f"warning: {str(w.message).splitlines()[0]}", file=stderr)
    n_solves = len(result.solve_times)
    if n_solves and len(result.failures) == n_solves:
        first = result.failures[0][1].splitlines()[0]
        print(f"error: every one of the {n_solves} solves failed, so the run says nothing "
              f"about the controller; the first failure: {first}", file=stderr)
        return 1
    too_many = len(result.failures) > FAILURE_WARNING_FRACTION * n_solves
    if args.json:
        print(json.dumps(result.metrics, indent=2), file=stdout)
    else:
        described = (current.describe() if callable(current)
                     else f"{tuple(args.current)} m/s")
        noise = (f", position noise {args.measurement_noise:g} m"
                 if args.measurement_noise else "")
        print(f"path {path.name}: Phi = {path.expr}; T = {mpc.settings.horizon:g} s, "
              f"{args.estimate} estimate of the current {described}{noise}, "
              f"{args.duration:g} s", file=stdout)
        _print_metrics(result.metrics, stdout)
        if args.estimate == "kalman":
            late = result.t[:-1] >= result.t[-1] / 2
            err = np.abs(result.current_estimates - result.true_currents)[late]
            print(f"current estimate's error over the second half [m/s]: mean "
                  f"{err.mean():.4f}, largest {err.max():.4f}", file=stdout)
    with FileBatch() as batch:           # every output in place together, or none
        if args.out is not None:
            staged = batch.stage(args.out)
            if staged.suffix == ".npz":
                result.save(staged)
            else:
                staged.write_text(result.to_json(), encoding="utf-8")
        if args.plot is not None:
            _plot(result, FilePath(args.plot), batch)
    session.written.extend(batch.written)
    for name in batch.written:
        print(f"wrote {name}", file=stdout)
    if too_many:
        print(f"error: {len(result.failures)} of the {n_solves} solves failed (more than "
              f"{FAILURE_WARNING_FRACTION:.0%}), so the metrics describe the fallback inputs "
              "more than the controller (exit code 1)", file=stderr)
        return 1
    return 0


def _current_and_estimate(args, sim_parser):
    """The true current (a pair or a profile of :mod:`snaketutor.currents`) and the estimate
    (a name, or a tuned :class:`snaketutor.kalman.KalmanCurrent`) from the flags."""
    from .currents import RotatingCurrent, TidalCurrent, parse_current_step
    from .kalman import KalmanCurrent

    base = tuple(args.current)
    current = base
    if args.current_step is not None:
        try:
            current = parse_current_step(args.current_step, before=base)
        except ValueError as exc:
            sim_parser.error(f"argument --current-step: {exc}")
    elif args.current_rotate is not None:
        current = RotatingCurrent(speed=math.hypot(*base), rate=math.radians(args.current_rotate),
                                  angle0=math.atan2(base[1], base[0]))
    elif args.current_tide is not None:
        if len(args.current_tide) != 3:
            sim_parser.error("argument --current-tide: expected AX,AY,PERIOD (three numbers), "
                             f"got {len(args.current_tide)}")
        ax, ay, period = args.current_tide
        if period <= 0:
            sim_parser.error(f"argument --current-tide: PERIOD must be > 0, got {period:g}")
        current = TidalCurrent(mean=base, amplitude=(ax, ay), period=period)
    if args.measurement_noise < 0:
        sim_parser.error(f"argument --measurement-noise: must be >= 0 [m], got "
                         f"{args.measurement_noise:g}")
    if args.process_std is None:
        return current, args.estimate
    if args.estimate != "kalman":
        sim_parser.error("argument --process-std: only with --estimate kalman")
    if args.process_std < 0:
        sim_parser.error(f"argument --process-std: must be >= 0, got {args.process_std:g}")
    return current, KalmanCurrent(process_std=args.process_std,
                                  measurement_noise=args.measurement_noise)


def _plotting():
    """matplotlib (without a display) and the figures of ``--plot``: the book's, imported here
    only (``pip install snaketutor`` runs everything else without them).

    Raises
    ------
    ImportError
        Saying which extra to install, when the book's stack is missing.
    """
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt

        from .book.closed_loop import figures
    except ImportError as exc:
        raise ImportError(f"drawing the figures needs the book's extra ({exc}): pip install "
                          "snaketutor[book]") from exc

    return plt, figures


def _plot(result, folder: FilePath, batch: FileBatch) -> None:
    """Draw Figs. 4, 5 and 6 of ``result`` into the files :data:`FIGURE_FILES` of ``folder``,
    staged in ``batch``."""
    from .scenario import SNAPSHOT_TIMES

    plt, figures = _plotting()

    end = float(result.t[-1])
    times = [t for t in SNAPSHOT_TIMES if t <= end]       # the paper's times, if the run has them
    if len(times) < 2:
        times = [end * f for f in (0.2, 0.45, 0.7, 0.95)]
    makers = (figures.figure4_angles_velocities, figures.figure5_link_errors,
              lambda r: figures.figure6_snapshots(r, times).figure)
    for name, make in zip(FIGURE_FILES, makers, strict=True):
        fig = make(result)
        try:
            fig.savefig(batch.stage(folder / name), dpi=110, format="png")
        finally:
            plt.close(fig)


def _table1(args, parser, stdout, stderr, session) -> int:
    from .limits import override
    from .progress import TextProgress
    from .studies.table1 import table1
    from .tables import format_table1, write_table1_csv

    tab_parser = parser.subcommands["table1"]
    if args.csv is not None:
        _check_destinations(tab_parser, [("--csv", args.csv, (), False)])
    limits = _limits_from(args, tab_parser)
    progress = None if args.quiet else TextProgress("table1", stream=stderr)
    session.progress = progress
    try:
        with override(limits):
            rows = table1(progress, cases=args.cases, duration=args.duration, seed=args.seed,
                          half_length=args.half_length, keep_results=False)
    except (ValueError, TypeError) as exc:
        tab_parser.error(_with_flag(str(exc), tab_parser))
    print(format_table1(rows), file=stdout)
    print(f"\n(our numbers: {args.duration:g} s per case; solve times are wall times on this "
          f"machine)", file=stdout)
    if args.csv is not None:
        with FileBatch() as batch:
            write_table1_csv(rows, batch.stage(args.csv))
        session.written.extend(batch.written)
        print(f"wrote {args.csv}", file=stdout)
    return 0


def main(argv=None, *, stdout=None, stderr=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    0 on success; 2 for a bad flag or value (argparse's convention), or an output that
    cannot be written, with the message on stderr, before any work; 1 for a run in which
    every solve failed; 130 after Ctrl-C, with one line on stderr saying what was written
    (all of a run's outputs, or none).
    """
    for name, stream in (("stdout", stdout), ("stderr", stderr)):
        if stream is not None and not callable(getattr(stream, "write", None)):
            raise TypeError(f"{name} must be None or a text stream with a write method, got "
                            f"{type(stream).__name__}")
    if argv is not None and (not isinstance(argv, (list, tuple)) or not all(
            isinstance(a, str) for a in argv)):
        raise TypeError(f"argv must be None or a list of strings (the arguments after the "
                        f"program's name), got {str(argv)[:60]!r}")
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    session = _Session()
    try:
        # argparse writes --help to sys.stdout and usage errors to sys.stderr
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                parser = build_parser()
                args = parser.parse_args(argv)
                if args.command == "simulate":
                    return _simulate(args, parser, stdout, stderr, session)
                return _table1(args, parser, stdout, stderr, session)
            except SystemExit as exc:          # argparse: --help (0) or an error (2)
                return (int(exc.code) if isinstance(exc.code, int)
                        else (0 if exc.code is None else 2))
    except KeyboardInterrupt:
        written = ", ".join(str(p) for p in session.written)
        what = f"the files written are complete: {written}" if written else "no file was written"
        bar = session.progress
        newline = "\n" if bar is not None and bar.unfinished else ""
        print(f"{newline}interrupted (Ctrl-C); {what}", file=stderr)
        return 130
