"""Tests of the command line ``python -m snaketutor`` (in process through ``main(argv)``, and
once through a real subprocess): flags, outputs, and exit code 2 for bad input."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from snaketutor.cli import build_parser, main
from snaketutor.mpc import ShapeMPC
from snaketutor.mpc_settings import MPCSettings
from snaketutor.paths import Sinusoid
from snaketutor.results import SimulationResult
from snaketutor.simulation import simulate
from snaketutor.solvers import SolverOptions

FAST = ["--horizon", "0.3", "--duration", "1", "--quiet"]


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_every_mpc_setting_has_a_flag():
    flags = {a.dest for a in build_parser().subcommands["simulate"]._actions}
    fields = {f.name for f in MPCSettings.__dataclass_fields__.values()} - {"solver_options"}
    assert fields <= flags
    assert set(SolverOptions.field_names()) <= flags


def test_help_explains_the_flags():
    code, out, err = run(["simulate", "--help"])
    assert code == 0
    out = " ".join(out.split())                      # argparse wraps the lines
    for text in ("--path", "sinusoid", "any potential Phi(x, y) in Python syntax", "--estimate",
                 "--joint-limit", "phi_max [deg]", "--out", ".npz", "--plot", "--seed", "--R",
                 "(13c)", "--current", "[m/s]", "--duration", "--half-length"):
        assert text in out, text
    code, out, _ = run(["table1", "--help"])
    assert code == 0 and "--csv" in out and "T0.2" in out
    code, out, _ = run(["--help"])
    assert code == 0 and "simulate" in out and "table1" in out


def test_simulate_prints_metrics_equal_to_the_package(tmp_path):
    code, out, err = run(["simulate", *FAST, "--out", str(tmp_path / "r.npz")])
    assert code == 0, err
    direct = simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=1.0)
    assert f"{direct.metrics['avg_link_error']:.5f}" in out
    loaded = SimulationResult.load(tmp_path / "r.npz")
    np.testing.assert_array_equal(loaded.q, direct.q)
    assert f"wrote {tmp_path / 'r.npz'}" in out


def test_simulate_flags_reach_the_settings(tmp_path):
    out_file = tmp_path / "sub" / "r.json"
    code, out, err = run(["simulate", "--horizon", "0.2", "--duration", "0.5", "--quiet",
                          "--joint-limit", "20", "--angular-rate-limit", "30",
                          "--linear-rate-limit", "0.8", "--half-length", "0.15", "--w-N", "2",
                          "--k", "1.5", "--h", "-1", "--Q", "1,1,1,1,1,10", "--F", "2,2,2,2,2,2",
                          "--R", "0.1,0.1,1,1,1,1,1,1", "--tol", "1e-7", "--max-iter", "200",
                          "--current", "-0.1", "0.05", "--estimate", "stochastic", "--seed", "7",
                          "--path", "line:0.5,0.2", "--out", str(out_file)])
    assert code == 0, err
    data = json.loads(out_file.read_text())
    s = data["info"]["settings"]
    assert s["joint_limit"] == pytest.approx(math.radians(20))
    assert s["angular_rate_limit"] == pytest.approx(math.radians(30))
    assert (s["linear_rate_limit"], s["half_length"], s["w_N"], s["k"], s["h"]) == \
        (0.8, 0.15, 2.0, 1.5, -1)
    assert s["Q"] == [1, 1, 1, 1, 1, 10] and s["F"] == [2] * 6 and s["R"][:2] == [0.1, 0.1]
    o = s["solver_options"]
    assert (o["tol"], o["max_iter"], s["horizon"]) == (1e-7, 200, 0.2)
    assert data["info"]["current"] == [-0.1, 0.05] and data["info"]["seed"] == 7
    assert data["info"]["estimate"] == "stochastic"
    assert "x" in data["info"]["path"] and len(data["t"]) == 6


def test_simulate_with_an_expression_q0_and_json_metrics():
    code, out, err = run(["simulate", *FAST, "--path", "y - 0.5*sin(1.5*x)", "--json",
                          "--q0=-1,-0.5,0,0,0,0,0,0"])
    assert code == 0, err
    metrics = json.loads(out)
    assert metrics["failures"] == 0 and metrics["avg_link_error"] > 0


def test_simulate_writes_the_figures(tmp_path):
    code, out, err = run(["simulate", *FAST, "--plot", str(tmp_path / "figs")])
    assert code == 0, err
    for name in ("fig4_angles_velocities.png", "fig5_link_errors.png", "fig6_snapshots.png"):
        file = tmp_path / "figs" / name
        assert file.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and file.stat().st_size > 5000


def test_progress_bar_goes_to_stderr():
    code, out, err = run(["simulate", "--horizon", "0.2", "--duration", "0.5"])
    assert code == 0
    assert "100% (5/5)" in err and "%" not in out.replace("%)", "")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["simulate", "--bogus"], "unrecognized arguments: --bogus"),
        (["simulate", "--horizon", "abc"], "argument --horizon: 'abc' is not a number"),
        (["simulate", "--horizon", "1.05"], "horizon must be a positive whole multiple of dt"),
        (["simulate", "--estimate", "perfect"], "argument --estimate: invalid choice"),
        (["simulate", "--path", "abs(x)"], "argument --path: expression refused"),
        (["simulate", "--path", "circle:1,2"], "circle takes"),
        (["simulate", "--Q", "1,a"], "argument --Q: '1,a' is not a comma-separated list"),
        (["simulate", "--Q", "1,1,1"], "Q must have 6 entries"),
        (["simulate", "--out", "r.txt"], "must end in .npz or .json"),
        (["simulate", "--duration", "0.25"], "duration must be a positive whole multiple"),
        (["simulate", "--h", "0"], "argument --h: invalid choice"),
        (["simulate", "--q0", "1,2"], "q0 must have length"),
        (["simulate", "--current", "0.1"], "argument --current: expected 2 arguments"),
        (["table1", "--cases", "T3"], "unknown case 'T3'"),
        (["table1", "--duration", "-1"], "duration must be > 0"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        ([], "the following arguments are required"),
    ],
)
def test_bad_input_exits_with_code_2_and_a_message(argv, message):
    code, out, err = run(argv)
    assert code == 2
    assert message in err
    assert "usage:" in err


def test_table1_prints_ours_beside_the_papers_and_writes_csv(tmp_path):
    code, out, err = run(["table1", "--cases", "T0.2,unknown", "--duration", "1", "--quiet",
                          "--csv", str(tmp_path / "t.csv")])
    assert code == 0, err
    assert "T_mpc = 0.2 s" in out and "Unknown current" in out
    assert "0.00703" in out and "0.01928" in out and "51" in out
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["key"] for r in rows] == ["T0.2", "unknown"]
    direct = simulate(ShapeMPC(Sinusoid(), horizon=0.2), duration=1.0)
    assert float(rows[0]["avg_link_error"]) == pytest.approx(direct.metrics["avg_link_error"],
                                                             rel=1e-12)


def test_module_runs_as_a_subprocess(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "snaketutor", "simulate", "--horizon", "0.2",
                           "--duration", "0.3", "--out", str(tmp_path / "r.json")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "average link error (Table 1)" in proc.stdout and "100% (3/3)" in proc.stderr
    assert len(json.loads((tmp_path / "r.json").read_text())["t"]) == 4
    bad = subprocess.run([sys.executable, "-m", "snaketutor", "simulate", "--nope"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unrecognized arguments: --nope" in bad.stderr


def test_solver_flag_selects_the_back_end(tmp_path):
    out_file = tmp_path / "r.json"
    code, out, err = run(["simulate", *FAST, "--solver", "opti", "--out", str(out_file)])
    assert code == 0, err
    data = json.loads(out_file.read_text())
    assert data["info"]["solver"] == "opti"
    reference = simulate(ShapeMPC(Sinusoid(), horizon=0.3, solver="ipopt"), duration=1.0)
    # a different back-end, the same problem: the same closed loop within solver tolerance
    np.testing.assert_allclose(np.asarray(data["q"]), reference.q, atol=1e-6)
    code, _, err = run(["simulate", *FAST, "--solver", "snopt"])
    assert code == 2 and "--solver" in err
    for jit in ("off", "auto"):                 # the default back-end, interpreted or compiled
        code, _, err = run(["simulate", *FAST, "--jit", jit, "--out", str(out_file)])
        assert code == 0, err
        data = json.loads(out_file.read_text())
        assert data["info"]["solver"] == "ipm"
        np.testing.assert_allclose(np.asarray(data["q"]), reference.q, atol=1e-6)
    code, _, err = run(["simulate", *FAST, "--jit", "maybe"])
    assert code == 2 and "--jit" in err


def test_unwritable_outputs_are_refused_before_the_run(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for flag, target in (("--out", str(blocker / "run.npz")), ("--plot", str(blocker / "figs")),
                         ("--plot", str(blocker))):
        code, out, err = run(["simulate", *FAST, flag, target])
        assert code == 2 and "cannot be written" in err and "checked before the run" in err
        assert "average link error" not in out                  # nothing was run
    assert blocker.read_text() == ""


def test_every_destination_is_checked_before_the_run(tmp_path):
    """A folder where a file goes, a figure's name taken by a folder, a CSV that cannot be
    written: exit 2 naming the flag, before any work (nothing run, nothing written)."""
    folder = tmp_path / "existing"
    folder.mkdir()
    (tmp_path / "looks.npz").mkdir()
    figs = tmp_path / "figs"
    (figs / "fig5_link_errors.png").mkdir(parents=True)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for argv, flag, why in (
            (["simulate", *FAST, "--out", str(tmp_path / "looks.npz")], "--out", "a folder"),
            (["simulate", *FAST, "--plot", str(figs)], "--plot", "is a folder"),
            (["table1", "--quiet", "--cases", "T0.2", "--csv", str(folder)], "--csv",
             "exists and is a folder"),
            (["table1", "--quiet", "--cases", "T0.2", "--csv", str(blocker / "t.csv")], "--csv",
             "is not a folder")):
        code, out, err = run(argv)
        assert code == 2, err
        assert f"argument {flag}: " in err and why in err and "checked before the run" in err
        assert "average link error" not in out and "T_mpc" not in out      # nothing was run
    assert sorted(p.name for p in tmp_path.rglob("*")) == [
        "a-file", "existing", "fig5_link_errors.png", "figs", "looks.npz"]


def test_an_existing_output_is_replaced_whole(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("old")
    code, out, err = run(["simulate", *FAST, "--out", str(target)])
    assert code == 0, err
    assert len(json.loads(target.read_text())["t"]) == 11
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]


def test_the_jit_cache_flag_is_made_absolute_and_refused_empty(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = build_parser().parse_args(["simulate", "--jit-cache", "rel/cache"])
    assert args.jit_cache == str(tmp_path / "rel" / "cache")
    code, _, err = run(["simulate", *FAST, "--jit-cache="])
    assert code == 2 and "argument --jit-cache: expected a folder name, got an empty one" in err


def test_a_run_in_which_every_solve_failed_exits_non_zero():
    code, out, err = run(["simulate", *FAST, "--max-iter", "1", "--solver", "ipopt"])
    assert code == 1
    assert "every one of the 10 solves failed" in err and "iteration limit" in err


def test_the_joint_limit_flag_speaks_degrees():
    code, _, err = run(["simulate", *FAST, "--joint-limit", "200"])
    assert code == 2 and "between 0 and 180 degrees, got 200" in err


def test_a_negative_seed_is_refused_by_name():
    code, _, err = run(["simulate", *FAST, "--seed", "-1"])
    assert code == 2 and "seed must be an integer >= 0" in err


def test_simulate_with_the_filter_a_step_and_noise(tmp_path):
    argv = ["simulate", "--horizon", "0.3", "--duration", "2", "--quiet",
            "--estimate", "kalman", "--measurement-noise", "0.01",
            "--current-step", "1:0.25,-0.2", "--out", str(tmp_path / "k.npz")]
    code, out, err = run(argv)
    assert code == 0, err
    assert "a step from (-0.2, 0.1) to (0.25, -0.2) m/s at t = 1 s" in out
    assert "position noise 0.01 m" in out and "current estimate's error" in out
    from snaketutor.currents import StepCurrent
    direct = simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=2.0,
                      current=StepCurrent(1.0, (0.25, -0.2)), estimate="kalman",
                      measurement_noise=0.01)
    loaded = SimulationResult.load(tmp_path / "k.npz")
    np.testing.assert_array_equal(loaded.q, direct.q)
    np.testing.assert_array_equal(loaded.current_estimates, direct.current_estimates)
    code, out, err = run(["simulate", *FAST, "--estimate", "kalman", "--process-std", "1",
                          "--current-rotate", "6", "--json"])
    assert code == 0, err
    assert json.loads(out)["failures"] == 0
    code, out, err = run(["simulate", *FAST, "--current-tide", "0.1,0,5"])
    assert code == 0, err


@pytest.mark.parametrize("argv, message", [
    (["--measurement-noise", "-0.01"], "--measurement-noise: must be >= 0"),
    (["--current-step", "6"], "--current-step: current-step must be T:VX,VY"),
    (["--current-tide", "0.1,5"], "--current-tide: expected AX,AY,PERIOD"),
    (["--process-std", "1"], "--process-std: only with --estimate kalman"),
    (["--estimate", "kalmann"], "invalid choice: 'kalmann'"),
    (["--current-step", "6:1,1", "--current-rotate", "3"], "not allowed with argument"),
])
def test_bad_estimation_flags_exit_with_code_2(argv, message):
    code, out, err = run(["simulate", *FAST, *argv])
    assert code == 2
    assert message in err


def test_the_figures_of_a_run_with_a_changing_current(tmp_path):
    code, out, err = run(["simulate", *FAST, "--current-step", "0.5:0.25,-0.2",
                          "--plot", str(tmp_path)])
    assert code == 0, err
    assert (tmp_path / "fig4_angles_velocities.png").stat().st_size > 1000


# ------------------------------------------------------------------------ obstacles
def _field(tmp_path, discs):
    f = tmp_path / "field.json"
    f.write_text(json.dumps(discs))
    return str(f)


def test_obstacles_flag_constrains_the_mpc_and_measures_clearance(tmp_path):
    from snaketutor.obstacle_motion import motion_clearance
    from snaketutor.obstacles import Disc, clearance
    discs = [{"center": [-0.3, -0.75], "radius": 0.1}]
    out_file = tmp_path / "run.npz"
    code, out, err = run(["simulate", *FAST, "--obstacles", _field(tmp_path, discs),
                          "--solver", "ipopt", "--out", str(out_file)])
    assert code == 0, err
    r = SimulationResult.load(out_file)
    field = [Disc((-0.3, -0.75), 0.1)]
    along, at = motion_clearance(r.q, field, 0.2), clearance(r.q, field, 0.2).min()
    assert r.metrics["min_clearance"] == along >= 0.05 - 1e-6
    assert r.metrics["min_sample_clearance"] == at >= along
    assert f"smallest clearance along the motion [m]  {along:.4f}" in out
    assert f"smallest clearance at the samples [m]    {at:.4f}" in out
    assert r.info["obstacles"] == discs and r.info["obstacle_margin"] == 0.05
    code, out, err = run(["simulate", *FAST, "--obstacles", _field(tmp_path, discs),
                          "--measure-only", "--link-weights", "head", "--json"])
    assert code == 0, err
    assert json.loads(out)["collision_samples"] >= 0


@pytest.mark.parametrize("content, message", [
    ("{", "argument --obstacles: .*field.json: not valid JSON"),
    ('{"center": [0, 0], "radius": 1}', "must be a JSON list of discs"),
    ('[{"center": [0, 0], "radius": 0}]', "radius must be > 0"),
    ('[{"center": [0, "a"], "radius": 1}]', "center must be"),
    ('[{"center": [-2.0, -1.0], "radius": 0.1}]', "q0 overlaps obstacle 0"),
])
def test_malformed_obstacle_files_are_refused(tmp_path, content, message):
    f = tmp_path / "field.json"
    f.write_text(content)
    code, out, err = run(["simulate", *FAST, "--obstacles", str(f)])
    assert code == 2 and "usage:" in err
    assert __import__("re").search(message, err), err


def test_obstacle_flags_need_a_file(tmp_path):
    code, _, err = run(["simulate", *FAST, "--measure-only"])
    assert code == 2 and "need --obstacles FILE" in err
    code, _, err = run(["simulate", *FAST, "--obstacles", str(tmp_path / "none.json")])
    assert code == 2 and "no such file" in err
