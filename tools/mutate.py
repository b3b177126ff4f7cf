"""Mutation testing (mutmut) of the paper-concept modules, one module after the other.

Usage (inside the project's environment; ``python3 tasks.py mutate`` sets it up and installs
mutmut from tools/requirements-mutate.txt, pinned):

    python tools/mutate.py [MODULE ...] [--max-children N] [--survivors] [--fresh]
                           [--sample N [--seed S]]

Each named module (``paths shape_metrics``; ``solvers/ipm`` or ``solvers.ipm`` for a
subpackage's module; by default MUTATE_DEFAULT) is mutated with single-token mutants and each
mutant is tested against the tests that exercise the module (MUTATION_TESTS) and the module's
doctests. ``--max-children N`` sets the parallel workers (default: the cores), ``--fresh``
forgets earlier results (by default killed mutants keep their verdict and only the others
are tested again), ``--survivors`` prints the diff of every surviving mutant, ``--sample N
[--seed S]`` tests only N of each module's mutants drawn at random (for a module whose full
run takes hours; the table then counts those N). Results and caches stay in
mutants/<module>/ (ignored by git, pytest and ruff). Prints a table of mutants killed and
survived per module.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# The paper-concept modules, each with the test files that exercise it (its doctests are added);
# a module of a subpackage is named by its path, "solvers/ipm". The entries are pytest's
# arguments: files, node ids or "-k EXPRESSION" (a file's fast tests only). mutmut runs, for
# every mutant, only those of these tests that call the mutated function. (Changing a module's
# entry makes mutmut forget all of that module's results: the next run tests every mutant.)
MUTATION_TESTS = {
    "kinematics": ["tests/test_kinematics.py", "tests/test_kinematics_figures.py",
                   "tests/test_symbolic.py"],
    "symbolic": ["tests/test_symbolic.py", "tests/test_kinematics.py", "tests/test_guidance.py"],
    "paths": ["tests/test_paths.py", "tests/test_guidance.py"],
    "expressions": ["tests/test_paths.py", "tests/test_guidance.py"],
    "guidance": ["tests/test_guidance.py"],
    "model": ["tests/test_model.py"],
    "shape_metrics": ["tests/test_shape_metrics.py"],
    "obstacles": ["tests/test_obstacles.py"],
    "obstacle_motion": ["tests/test_obstacles.py"],
    # slow to test (their tests run closed loops or build and solve MPC problems): only when
    # named
    "mpc": ["tests/test_mpc.py"],
    "mpc_settings": ["tests/test_mpc.py"],
    "mpc_plans": ["tests/test_mpc.py"],
    "simulation": ["tests/test_simulation.py"],
    "loop": ["tests/test_loop.py"],
    "currents": ["tests/test_estimation.py"],
    "estimators": ["tests/test_loop.py", "tests/test_estimation.py"],
    "kalman": ["tests/test_estimation.py"],
    # the plants: test_loop (the kinematic plant) and test_dynamics' tests of the dynamic
    # plant (not its closed loops and studies)
    "plants": ["tests/test_loop.py", "tests/test_plants.py",
               *(f"tests/test_dynamics.py::test_{name}" for name in (
        "the_dynamic_plant_is_its_controller_and_robot_tick_by_tick",
        "the_dynamic_plants_default_controller_and_its_refusals",
        "a_diverging_low_level_loop_is_reported_not_carried_on",
        "the_dynamic_plant_refuses_a_plan_it_cannot_follow_and_stays_put",
        "bad_plant_settings_are_named", "the_dynamic_plant_refuses_what_it_does_not_model",
        "a_stiff_low_level_loop_makes_the_plant_kinematic"))],
    # the dynamics: test_dynamics without its closed loops, study and explorer (plants',
    # simulation's and the widgets' business, minutes a mutant)
    "dynamics": ["tests/test_dynamics.py", "-k", "not (dynamic_loop_follows or "
                 "dynamic_result_saves or gap_study or dynamic_explorer)"],
    # the structured interior point: test_backends' tests of it by name, not the closed loops
    # and random scenarios that compare every back-end (minutes a mutant), nor hpipm's
    "solvers/ipm": ["tests/test_backends.py", "-k",
                    "ipm and not (closed_loop or random_scenarios or hpipm)"],
}
MUTATE_DEFAULT = ("kinematics", "symbolic", "paths", "expressions", "guidance", "model",
                  "shape_metrics", "obstacles", "obstacle_motion")
MUTANTS = ROOT / "mutants"


def main(args: list[str]) -> None:
    """mutmut over each named module, one after the other; the table."""
    parser = argparse.ArgumentParser(prog="python3 tasks.py mutate",
                                     description="Mutation testing (mutmut) of the modules.")
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help=f"default: {' '.join(MUTATE_DEFAULT)}; "
                             f"known: {' '.join(MUTATION_TESTS)}")
    parser.add_argument("--max-children", type=int, default=os.cpu_count() or 2, metavar="N",
                        help="parallel workers (default: the number of cores)")
    parser.add_argument("--fresh", action="store_true",
                        help="forget earlier results and test every mutant again")
    parser.add_argument("--survivors", action="store_true",
                        help="print the diff of every surviving mutant")
    parser.add_argument("--sample", type=int, default=None, metavar="N",
                        help="test only N of each module's mutants, drawn at random (seeded "
                             "by --seed); the table counts those N")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="the seed of --sample's draw (default 0)")
    opts = parser.parse_args(args)
    modules = [m.replace(".", "/") for m in opts.modules]     # solvers.ipm = solvers/ipm
    unknown = [m for m in modules if m not in MUTATION_TESTS]
    if unknown:
        sys.exit(f"mutate: no module {', '.join(unknown)}; known: {', '.join(MUTATION_TESTS)}")
    if opts.max_children < 1:
        sys.exit("mutate: --max-children must be at least 1")
    if opts.sample is not None and opts.sample < 1:
        sys.exit("mutate: --sample must be at least 1")
    rows = []
    for module in modules or MUTATE_DEFAULT:
        started = time.monotonic()
        work = _prepare_mutation_run(module, fresh=opts.fresh)
        names = [] if opts.sample is None else _sample_mutants(work, module, opts.sample,
                                                               opts.seed)
        what = f"a sample of {len(names)} mutants (seed {opts.seed}) of " if names else ""
        print(f"\n== mutmut: {what}snaketutor/{module}.py against "
              f"{' '.join(MUTATION_TESTS[module])} (+ its doctests) ==", flush=True)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # the mutants must win
        mutmut = Path(sys.executable).parent / "mutmut"
        subprocess.run([str(mutmut), "run", "--max-children", str(opts.max_children), *names],
                       cwd=work, env=env, check=False)
        counts, survivors = _mutation_counts(work, module, only=names or None)
        counts["minutes"] = (time.monotonic() - started) / 60
        rows.append((module + (f" ({len(names)})" if names else ""), counts))
        if opts.survivors:
            for name in survivors:
                subprocess.run([str(mutmut), "show", name], cwd=work, env=env, check=False)
        elif survivors:
            print(f"{len(survivors)} survivors; see each with: cd {work.relative_to(ROOT)} && "
                  f"{mutmut} show NAME (or rerun with --survivors):")
            print("  " + "\n  ".join(survivors))
    _print_mutation_table(rows)


def _sample_mutants(work: Path, module: str, n: int, seed: int) -> list[str]:
    """``n`` of the module's mutant names (all of them when it has fewer), drawn at random
    with ``seed`` from the mutants mutmut makes of the source as it is now."""
    from mutmut.configuration import reset_config
    from mutmut.mutation.file_mutation import mutate_file_contents
    from mutmut.utils.format_utils import get_mutant_name

    target = Path("snaketutor") / f"{module}.py"
    here = Path.cwd()
    os.chdir(work)                  # mutmut reads its configuration from the working folder
    try:
        reset_config()
        mutated = mutate_file_contents(str(target), (ROOT / target).read_text())
    finally:
        os.chdir(here)
        reset_config()
    names = sorted(get_mutant_name(target, name) for name in mutated.mutant_names)
    return sorted(random.Random(seed).sample(names, min(n, len(names))))


def _prepare_mutation_run(module: str, *, fresh: bool) -> Path:
    """mutants/<module>/: the source and tests (links) and a pyproject.toml with [tool.mutmut].

    mutmut copies the source into mutants/<module>/mutants/ once; the other modules' copies
    are refreshed here when they changed. Killed mutants keep their verdict; every other one
    is tested again (tests may have been added since)."""
    work = MUTANTS / module.replace("/", ".")
    if fresh:
        shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True, exist_ok=True)
    for name in ("snaketutor", "tests"):
        link = work / name
        if not link.exists():
            link.symlink_to(ROOT / name, target_is_directory=True)
    target = f"snaketutor/{module}.py"
    doctests = _doctest_ids(target)
    selection = [*MUTATION_TESTS[module], *doctests]
    config = (
        "\n\n# Written by tasks.py mutate for this run only.\n[tool.mutmut]\n"
        'source_paths = ["snaketutor"]\n'
        f'only_mutate = ["{target}"]\n'
        f"pytest_add_cli_args_test_selection = {json.dumps(selection)}\n"
        # reproducible examples (hypothesis), no cache folder
        'pytest_add_cli_args = ["--hypothesis-seed=0", "-p", "no:cacheprovider"]\n'
        "use_git_change_detection = false\n"
        'on_dependency_change = "ignore"\n'
    )
    text = (ROOT / "pyproject.toml").read_text() + config
    if not (work / "pyproject.toml").exists() or (work / "pyproject.toml").read_text() != text:
        (work / "pyproject.toml").write_text(text)
    copy = work / "mutants"
    for source in (ROOT / "snaketutor").rglob("*"):
        rel = source.relative_to(ROOT)
        if "__pycache__" in rel.parts or not source.is_file() or rel.as_posix() == target:
            continue
        dest = copy / rel
        if dest.exists() and dest.read_bytes() != source.read_bytes():
            shutil.copy2(source, dest)      # a changed module that is not being mutated
    # mutmut learns which tests call which function once per test and keeps it: a test whose
    # fixture changed (a robot built once per module, then once per test) would keep running
    # for the functions it called then. Forgotten here, so every run maps the tests afresh
    # (one run of the selection; the verdicts are kept).
    (copy / "mutmut-stats.json").unlink(missing_ok=True)
    meta = copy / (target + ".meta")
    if meta.exists():
        data = json.loads(meta.read_text())
        data["exit_code_by_key"] = {k: (v if v in (1, 3) else None)
                                    for k, v in data["exit_code_by_key"].items()}
        meta.write_text(json.dumps(data, indent=4))
    return work


def _doctest_ids(target: str) -> list[str]:
    """The pytest ids of the doctests of one source file (collected from the real tree)."""
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                          "-p", "no:cacheprovider", target],
                         cwd=ROOT, capture_output=True, text=True, check=False).stdout
    return [line.strip() for line in out.splitlines() if line.startswith(target + "::")]


def _mutation_counts(work: Path, module: str, only=None):
    """({status: count}, [surviving mutant names]) from mutmut's record of one module (of the
    mutants ``only`` when given)."""
    from mutmut.stats import status_by_exit_code

    meta = work / "mutants" / "snaketutor" / f"{module}.py.meta"
    codes = json.loads(meta.read_text())["exit_code_by_key"] if meta.exists() else {}
    if only is not None:
        codes = {name: codes.get(name) for name in only}
    counts = {"mutants": len(codes), "killed": 0, "survived": 0, "timeout": 0, "other": 0}
    survivors = []
    for name, code in sorted(codes.items()):
        status = status_by_exit_code[code]
        if status in ("killed", "caught by type check"):
            counts["killed"] += 1
        elif status == "timeout":
            counts["timeout"] += 1
        elif status == "survived":
            counts["survived"] += 1
            survivors.append(name)
        else:                               # no tests, not checked, suspicious, segfault
            counts["other"] += 1
            survivors.append(name)
    return counts, survivors


def _print_mutation_table(rows) -> None:
    print("\nmodule               mutants  killed  survived  timeout  other  score   minutes")
    for module, c in rows:
        checked = c["killed"] + c["survived"] + c["timeout"] + c["other"]
        score = 100 * (c["killed"] + c["timeout"]) / checked if checked else float("nan")
        print(f"{module:<20} {c['mutants']:>7}  {c['killed']:>6}  {c['survived']:>8}  "
              f"{c['timeout']:>7}  {c['other']:>5}  {score:5.1f} %  {c['minutes']:7.1f}")
    print("score = (killed + timeout) / mutants; other = no test reached it, or not checked")


if __name__ == "__main__":
    main(sys.argv[1:])
