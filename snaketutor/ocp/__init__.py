"""Optimal control problems, stage-wise: the object every solver of :mod:`snaketutor.solvers`
consumes, and the one transcription of its horizon.

- :mod:`snaketutor.ocp.problem`: :class:`~snaketutor.ocp.problem.StageOCP` (dimensions, stage
  functions, named constraint groups, parameter blocks, capability flags) and its parts;
- :mod:`snaketutor.ocp.transcription`: :func:`~snaketutor.ocp.transcription.walk_horizon`, the
  only place the horizon is laid out, and
  :class:`~snaketutor.ocp.transcription.Transcription`, the problem as one NLP for CasADi's
  ``nlpsol``;
- :mod:`snaketutor.ocp.shape`: the paper's OCP (11)-(13) built as a StageOCP (it imports the
  model; nothing here imports it, so a solver never does).

References
----------
(11)-(13) in the paper.
"""

from __future__ import annotations

from .problem import (
    DYNAMICS,
    GROUP_KINDS,
    INITIAL_STATE,
    Capabilities,
    ConstraintGroup,
    Parameter,
    StageOCP,
)
from .transcription import GroupRows, Transcription, transcribe, walk_horizon

__all__ = ["StageOCP", "ConstraintGroup", "Parameter", "Capabilities", "DYNAMICS",
           "INITIAL_STATE", "GROUP_KINDS", "Transcription", "GroupRows", "walk_horizon",
           "transcribe"]
