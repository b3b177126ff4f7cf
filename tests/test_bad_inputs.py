"""Every public function names the argument it refuses and says what it accepts: never a
broadcasting error or a cast warning from deep inside numpy."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import snaketutor.guidance as G
import snaketutor.kinematics as K
import snaketutor.model as M
import snaketutor.shape_metrics as S
from snaketutor.paths import Circle, Sinusoid

PATH = Sinusoid()
Q = np.zeros(8)

#: (label, call taking the bad value, the argument's name as the message must say it)
CALLS = [
    ("link_positions", lambda v: K.link_positions(v, 0.2), "q"),
    ("link_velocities q", lambda v: K.link_velocities(v, Q, 0.2), "q"),
    ("link_velocities qdot", lambda v: K.link_velocities(Q, v, 0.2), "qdot"),
    ("relative_angles", K.relative_angles, "theta"),
    ("head_position", lambda v: K.head_position(v, 0.2), "q"),
    ("link_ends", lambda v: K.link_ends(v, 0.2), "q"),
    ("guidance_vector", lambda v: G.guidance_vector(PATH, v, 0.0, 2.7, -1), "x"),
    ("lyapunov_rate", lambda v: G.lyapunov_rate(PATH, 0.0, v, 2.7), "y"),
    ("integral_curve", lambda v: G.integral_curve(PATH, v, 2.7, -1, 1.0, 0.1), "xi0"),
    ("kinematic_model q", lambda v: M.kinematic_model(v, Q), "q"),
    ("kinematic_model u", lambda v: M.kinematic_model(Q, v), "u"),
    ("kinematic_model current", lambda v: M.kinematic_model(Q, Q, v), "current"),
    ("simulate_open_loop", lambda v: M.simulate_open_loop(Q, v, 0.1), "inputs"),
    ("link_errors", lambda v: S.link_errors(PATH, v, 0.2), "q"),
    ("link_areas", lambda v: S.link_areas(PATH, v, 0.2), "q"),
    ("chord_configuration", lambda v: S.chord_configuration(PATH, v, 6, 0.2), "start"),
    ("Path.phi", lambda v: PATH.phi(v, 0.0), "x"),
    ("Circle center", lambda v: Circle(2.0, center=v), "center"),
]

BAD = {
    "ragged": [[0.0] * 8, [0.0] * 7],
    "text": "abc",
    "nothing": None,
    "complex": np.zeros(8) + 1j,
    "nan": np.full(8, np.nan),
    "huge": np.full(8, 1e300),
}


@pytest.mark.parametrize("label, call, name", CALLS, ids=[c[0] for c in CALLS])
@pytest.mark.parametrize("kind", list(BAD))
def test_bad_input_is_refused_by_name(label, call, name, kind):
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # no ComplexWarning, no overflow warning
        with pytest.raises((TypeError, ValueError)) as info:
            call(BAD[kind])
    msg = str(info.value)
    assert msg.startswith(name) or f" {name} " in msg or f"{name}'" in msg or \
        f"({name}" in msg, f"{label} with {kind} input: the message does not name {name!r}: {msg}"
    assert "inhomogeneous" not in msg and "broadcast together" not in msg, msg


def test_a_number_just_beyond_the_limit_is_not_shown_as_the_limit():
    from snaketutor._validation import as_finite_array, check_real

    with pytest.raises(ValueError, match=r"at most 1e\+09 in magnitude, got 1000000100\.0$"):
        check_real("x", 1.0000001e9)
    with pytest.raises(ValueError, match=r"at most 1e\+09 in magnitude, got 1000000100\.0$"):
        as_finite_array("y", [0.0, -1.0000001e9])
    with pytest.raises(ValueError, match=r"at most 1e\+09 in magnitude, got -2e\+09$"):
        check_real("x", -2e9)

