"""The do-mpc version of the OCP (benchmarks/dompc_shape.py) solves ShapeMPC's problem.

do-mpc is pinned in requirements.txt for the benchmark and these tests, which run in every
test run (nothing skips them). The last test checks that neither the package nor the book
imports it.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dompc_shape():
    spec = importlib.util.spec_from_file_location("dompc_shape",
                                                  ROOT / "benchmarks" / "dompc_shape.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_first_solve_matches_shapempc(dompc_shape):
    from snaketutor.mpc import ShapeMPC
    from snaketutor.paths import Sinusoid
    from snaketutor.scenario import PAPER_CURRENT, paper_initial_state

    ref = ShapeMPC(Sinusoid(), horizon=1.0)
    dmpc = dompc_shape.DoMPCShape(Sinusoid(), ref.settings)
    q0, current = paper_initial_state(), np.array(PAPER_CURRENT)
    plan = ref.solve(q0, current=current)
    u0, solve_time, iterations, success = dmpc.solve(q0, current)
    assert success and iterations > 0 and solve_time > 0
    assert u0.shape == plan.u[0].shape
    np.testing.assert_allclose(u0, plan.u[0], atol=1e-6)
    # (11d), up to ipopt's bound relaxation (1e-8)
    assert np.all(np.abs(u0) <= ref.settings.input_limits + 1e-7)


def test_closed_loop_agrees_at_a_tight_tolerance(dompc_shape):
    r = dompc_shape.check_agreement(steps=15, tol=1e-12)
    assert r["failed_solves_dompc"] == 0
    assert r["max_du0_first"] < 1e-9
    assert r["max_du0"] < 1e-6
    assert r["rel_error_difference"] < 1e-6
    assert r["max_joint_violation_dompc"] < 1e-7      # (11c), up to ipopt's bound relaxation


def test_package_and_book_do_not_import_dompc():
    import snaketutor

    modules = sorted(p.stem for p in Path(snaketutor.__file__).parent.glob("*.py")
                     if p.stem != "__main__")
    code = ("import importlib, sys\n"
            f"for m in {modules!r}:\n"
            "    importlib.import_module('snaketutor' if m == '__init__' else 'snaketutor.' + m)\n"
            "print('do_mpc' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"
    for chapter in (ROOT / "book").rglob("*.md"):
        text = chapter.read_text(encoding="utf-8")
        assert "import do_mpc" not in text and "from do_mpc" not in text, chapter
