"""One name per concept in the book's functions too: ``half_length`` and ``n_links``.

Every public function of :mod:`snaketutor.book` that took the formulas' short keywords ``l``
(half a link's length) or ``n`` (the number of links) now takes the long ones; the old
keyword keeps working for one release (``snaketutor._validation.renamed``), with a
``DeprecationWarning`` that names both, and gives what the new keyword gives.
"""

from __future__ import annotations

import inspect
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import ipywidgets as widgets  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from snaketutor.book.draw import robot, sketches  # noqa: E402
from snaketutor.book.exercises import kinematics as exercises  # noqa: E402
from snaketutor.book.kinematics import (  # noqa: E402
    draw_wave_robot,
    kinematics_explorer,
    kinematics_grid,
    kinematics_static_explorer,
    robot_gallery,
)
from snaketutor.book.mpc import draw_prediction  # noqa: E402
from snaketutor.book.mpc_intro import draw_shape_tradeoff  # noqa: E402
from snaketutor.book.toolkit import svg  # noqa: E402
from snaketutor.book.toolkit.results import result_window  # noqa: E402
from snaketutor.kinematics import k_matrix, link_positions  # noqa: E402
from snaketutor.paths import Sinusoid  # noqa: E402

Q = np.r_[0.2, -0.1, 0.3, -0.2, 0.1, 0.4]                 # four links
QDOT = np.r_[0.1, 0.2, -0.3, 0.1, 0.2, -0.1]
PLAN = np.array([Q + 0.05 * j for j in range(4)])         # M = 3 stages
WINDOW = (-1.5, 1.5, -1.0, 1.0)


def _ax():
    return plt.figure().add_subplot()


def _panel():
    return svg.plane_panel(WINDOW, 400, left=40, right=10, bottom_extra=0)[0]


#: (function, its positional arguments, the keywords beside the renamed one, old -> new, value)
CASES = [
    (robot.draw_robot, lambda: (_ax(), Q), {}, "l", 0.3),
    (robot.draw_link_velocities, lambda: (_ax(), Q, QDOT), {}, "l", 0.3),
    (robot.draw_offsets, lambda: (_ax(), Q), {}, "l", 0.3),
    (robot.draw_link_ends, lambda: (_ax(), Q), {}, "l", 0.3),
    (robot.wave_configuration, lambda: (), {"amplitude": 0.2}, "n", 5),
    (sketches.link_sketch, lambda: (), {}, "l", 0.7),
    (sketches.chain_sketch, lambda: (), {}, "l", 0.5),
    (robot_gallery, lambda: ({"a": Q},), {}, "l", 0.3),
    (kinematics_grid, lambda: (), {"half_length": 0.1}, "n", 3),
    (kinematics_grid, lambda: (), {"n_links": 3}, "l", 0.1),
    (kinematics_static_explorer, lambda: (),
     dict(n_links=(3,), amplitude_deg=(10.0,), phase_deg=(0.0,), phase_step_deg=(60.0,),
          heading_deg=(0.0,), uid="kin"), "l", (0.2, 0.3)),
    (draw_wave_robot, lambda: (4,),
     dict(amplitude_deg=20.0, phase_deg=90.0, phase_step_deg=60.0, heading_deg=0.0),
     "l", 0.25),
    (kinematics_explorer, lambda: (), {"n_links": 5}, "l", 0.3),
    (exercises.check_k_matrix, lambda: (k_matrix(4),), {}, "n", 4),
    (exercises.check_link_positions, lambda: (link_positions,), {"half_length": 0.3}, "n", 4),
    (exercises.check_link_positions, lambda: (link_positions,), {"n_links": 3}, "l", 0.3),
    (svg.robot_layer, lambda: (Q,), {"panel": _panel()}, "l", 0.2),
    (svg.robot_svg, lambda: (Q,), {"window": WINDOW}, "l", 0.2),
    (result_window, lambda: (SimpleNamespace(q=PLAN), [0, 3]), {}, "l", 0.2),
    (draw_prediction, lambda: (_ax(), Sinusoid(), PLAN), {"k": 2.7, "h": -1, "every": 2},
     "l", 0.2),
    (draw_shape_tradeoff, lambda: (_ax(), Sinusoid(), PLAN, np.diff(PLAN, axis=0) / 0.1,
                                   (-0.2, 0.1)), {"k": 2.7, "h": -1}, "l", 0.2),
]
NEW = {"l": "half_length", "n": "n_links"}


def _drawn(ax: Axes) -> list:
    """What an axes shows: its lines, arrows and texts, as plain values."""
    out = [line.get_xydata().tolist() for line in ax.lines]
    out += [(np.asarray(c.get_offsets()).tolist(), np.asarray(getattr(c, "U", [])).tolist(),
             np.asarray(getattr(c, "V", [])).tolist()) for c in ax.collections]
    return out + [(t.get_position(), t.get_text()) for t in ax.texts] + [ax.get_title()]


def _seen(value):
    """A comparable form of what a function returned (a drawing by what it draws)."""
    if isinstance(value, Axes):
        return _drawn(value)
    if isinstance(value, Figure):
        return [_drawn(ax) for ax in value.axes] + [value.get_suptitle()]
    if isinstance(value, widgets.VBox):
        return [(w.description, w.value) for column in value.children[0].children
                for w in column.children]
    if isinstance(value, dict):
        return {k: _seen(v) for k, v in value.items()}
    if isinstance(value, (np.ndarray, tuple)):
        return np.asarray(value).tolist()
    return value


@pytest.mark.parametrize("func, args, kwargs, old, value", CASES,
                         ids=[f"{c[0].__name__}-{c[3]}" for c in CASES])
def test_the_old_keyword_still_works_with_a_warning_naming_the_new_one(func, args, kwargs,
                                                                       old, value):
    new = NEW[old]
    names = list(inspect.signature(func).parameters)
    assert new in names and old not in names
    expected = _seen(func(*args(), **kwargs, **{new: value}))
    plt.close("all")
    with pytest.warns(DeprecationWarning,
                      match=rf"^{func.__qualname__}: the keyword {old}= is now {new}= "
                            r"\(the old name is kept for one release\)"):
        got = _seen(func(*args(), **kwargs, **{old: value}))
    plt.close("all")
    assert got == expected                                # the same code path twice
    with pytest.raises(TypeError, match=rf"got both {old}= and {new}="):
        func(*args(), **kwargs, **{old: value, new: value})
    plt.close("all")


def test_every_public_signature_of_the_book_has_the_long_names():
    """No public function of snaketutor.book takes l or n any more (the cases above are
    all of them)."""
    import importlib
    import pkgutil

    import snaketutor.book as book

    short = []
    for info in pkgutil.walk_packages(book.__path__, "snaketutor.book."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or not inspect.isfunction(obj) or \
                    obj.__module__ != module.__name__:
                continue
            params = set(inspect.signature(obj).parameters)
            if params & {"l", "n"}:
                short.append(f"{module.__name__}.{name}")
    assert short == []
    renamed = {f"{c[0].__module__}.{c[0].__name__}" for c in CASES}
    assert len(renamed) == 19
