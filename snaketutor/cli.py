"""The command line: ``python -m snaketutor simulate`` and ``python -m snaketutor table1``.

``simulate`` runs one closed loop (Section 4 of the paper) with every setting of
:class:`snaketutor.mpc.MPCSettings` as a flag, writes the result (``--out run.npz`` or
``run.json``) and the figures (``--plot DIR``: Figs. 4, 5 and 6 of the paper as PNG files).
``table1`` runs the eight cases of Table 1 and prints ours beside the paper's numbers
(``--csv FILE`` writes them). A progress bar goes to stderr (``--quiet`` turns it off); results
go to stdout. Bad flags or values end with a message and exit code 2.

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
import tempfile
import warnings
from pathlib import Path as FilePath

__all__ = ["main", "build_parser"]

_DEFAULTS = None


def _defaults():
    global _DEFAULTS
    if _DEFAULTS is None:
        from .mpc import MPCSettings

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
    ("jit_cache", str, "folder of the JIT's compiled-object cache (default "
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
    from .paths import PATH_SPECS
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
                   help="compile the solver's functions with gcc: auto (default: for ipm and "
                        "rti, where gcc works), on, off")
    o = sim.add_argument_group("output")
    o.add_argument("--out", default=None, metavar="FILE",
                   help="write the result: FILE.npz (reload with SimulationResult.load) or "
                        "FILE.json")
    o.add_argument("--plot", default=None, metavar="DIR",
                   help="write fig4_angles_velocities.png, fig5_link_errors.png and "
                        "fig6_snapshots.png into DIR (created if needed)")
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
    tab.add_argument("--csv", default=None, metavar="FILE", help="also write the table as CSV")
    tab.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    _add_limit_flag(tab)
    parser.subcommands = {"simulate": sim, "table1": tab}   # for errors named by subcommand
    return parser


def _settings_from(args) -> dict:
    from .mpc import MPCSettings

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
            *([("smallest clearance from the obstacles [m]", f"{metrics['min_clearance']:.4f}"),
               ("samples overlapping an obstacle", f"{metrics['collision_samples']}")]
              if "min_clearance" in metrics else []),
            ("wall time [s]", f"{metrics.get('wall_time', float('nan')):.1f}")]
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}", file=stream)


def _simulate(args, parser, stdout, stderr) -> int:
    import numpy as np

    from .limits import override
    from .mpc import ShapeMPC
    from .obstacles import load_obstacles
    from .paths import path_from_spec
    from .progress import TextProgress
    from .simulation import FAILURE_WARNING_FRACTION, simulate

    sim_parser = parser.subcommands["simulate"]
    if args.out is not None and FilePath(args.out).suffix not in (".npz", ".json"):
        sim_parser.error(f"argument --out: {args.out!r} must end in .npz or .json")
    for flag, target, folder in (("--out", args.out, False), ("--plot", args.plot, True)):
        if target is not None and not target.strip():
            sim_parser.error(f"argument {flag}: must name a {'folder' if folder else 'file'}, "
                             "got an empty name")
        if target is not None:
            why = _unwritable(FilePath(target), folder)
            if why:
                sim_parser.error(f"argument {flag}: {target!r} cannot be written ({why}); "
                                 "checked before the run")
    if not 0 < args.joint_limit < 180:
        sim_parser.error(f"argument --joint-limit: must be between 0 and 180 degrees, got "
                         f"{args.joint_limit:g}")
    _degrees(sim_parser, "--angular-rate-limit", args.angular_rate_limit, positive=True)
    if args.current_rotate is not None:
        _degrees(sim_parser, "--current-rotate", args.current_rotate)
    limits = _limits_from(args, sim_parser)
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
    if args.out is not None:
        out = FilePath(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.suffix == ".npz":
            result.save(out)
        else:
            out.write_text(result.to_json(), encoding="utf-8")
        print(f"wrote {out}", file=stdout)
    if args.plot is not None:
        for name in _plot(result, FilePath(args.plot)):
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


def _unwritable(target: FilePath, folder: bool) -> str:
    """Why ``target`` (a file, or with ``folder`` a folder to write files into) cannot be
    written; empty when it can. Nothing is left behind by the check."""
    place = target if folder else target.parent
    existing = place
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a folder"
    if not os.access(existing, os.W_OK | os.X_OK):
        return f"{existing} is not writable"
    if not folder and target.exists() and not os.access(target, os.W_OK):
        return f"{target} exists and is not writable"
    if folder and target.exists() and not target.is_dir():
        return f"{target} exists and is not a folder"
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        return f"{existing}: {exc.strerror}"
    return ""


def _plot(result, folder: FilePath) -> list[FilePath]:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from .figures import figure4_angles_velocities, figure5_link_errors, figure6_snapshots
    from .scenario import SNAPSHOT_TIMES

    folder.mkdir(parents=True, exist_ok=True)
    end = float(result.t[-1])
    times = [t for t in SNAPSHOT_TIMES if t <= end]       # the paper's times, if the run has them
    if len(times) < 2:
        times = [end * f for f in (0.2, 0.45, 0.7, 0.95)]
    written = []
    for name, make in (("fig4_angles_velocities.png", figure4_angles_velocities),
                       ("fig5_link_errors.png", figure5_link_errors),
                       ("fig6_snapshots.png", lambda r: figure6_snapshots(r, times).figure)):
        fig = make(result)
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        written.append(folder / name)
    return written


def _table1(args, parser, stdout, stderr) -> int:
    from .limits import override
    from .progress import TextProgress
    from .studies.table1 import table1
    from .tables import format_table1, write_table1_csv

    tab_parser = parser.subcommands["table1"]
    limits = _limits_from(args, tab_parser)
    progress = None if args.quiet else TextProgress("table1", stream=stderr)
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
        csv_path = FilePath(args.csv)
        csv_path.parent.mkdir(parents=True, exist_ok=True)
        write_table1_csv(rows, csv_path)
        print(f"wrote {csv_path}", file=stdout)
    return 0


def main(argv=None, *, stdout=None, stderr=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    0 on success; 2 for a bad flag or value (argparse's convention), with the message on
    stderr.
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
    parser = build_parser()
    # argparse writes --help to sys.stdout and usage errors to sys.stderr
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            args = parser.parse_args(argv)
            if args.command == "simulate":
                return _simulate(args, parser, stdout, stderr)
            return _table1(args, parser, stdout, stderr)
        except SystemExit as exc:          # argparse: --help (0) or an error (2)
            return int(exc.code) if isinstance(exc.code, int) else (0 if exc.code is None else 2)
