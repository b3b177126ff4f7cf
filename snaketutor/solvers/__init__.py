"""Solvers of the shape MPC's OCP (11)-(13): every back-end solves the SAME problem.

- :mod:`snaketutor.solvers.base`: the protocol (:class:`Backend`, :class:`SolveRequest`,
  :class:`Solution`, :class:`SolveStatus`, :class:`SolverOptions`) and the registry type;
- :mod:`snaketutor.solvers.nlpsol`: the NLP written for CasADi's ``nlpsol`` (ipopt, fatrop, SQP);
- :mod:`snaketutor.solvers.opti`: CasADi Opti, the paper's own tool;
- :mod:`snaketutor.solvers.banded`: the OCP with its inputs eliminated, in banded form;
- :mod:`snaketutor.solvers.ipm`: the interior-point method written for that form (the default);
- :mod:`snaketutor.solvers.rti`: the real-time iteration, one Gauss-Newton QP per sample.

JIT compilation with gcc and its on-disk object cache live in ``snaketutor._jit``.

:data:`BACKENDS` is the registry: ``name -> BackendSpec`` (its factory, a description, whether
it is compiled by default). A new back-end is one new module with a :class:`Backend` subclass
and one ``BACKENDS.register(...)`` line below.

References
----------
Andersson et al. (2019) for CasADi; Waechter and Biegler (2006) for ipopt; Vanroye et al. (2023)
for fatrop; Frison and Diehl (2020) for HPIPM; Diehl et al. (2005) for the real-time iteration.
"""

from __future__ import annotations

from .._jit import JITUnavailableWarning
from .base import (
    Backend,
    BackendSpec,
    LimitMultipliers,
    Multipliers,
    NLPMultipliers,
    Registry,
    Solution,
    SolveRequest,
    SolveStatus,
    Staged,
)
from .ipm import IPM_OPTIONS, IpmBackend
from .nlpsol import (
    FATROP_OPTIONS,
    IPOPT_OPTIONS,
    ColdIpopt,
    FatropBackend,
    IpoptBackend,
    SQPBackend,
    ipopt_message,
    ipopt_succeeded,
)
from .opti import OptiBackend
from .options import compose_options
from .rti import RTI_OPTIONS, RTIBackend

__all__ = ["BACKENDS", "Backend", "BackendSpec", "Registry", "Staged", "SolveRequest",
           "Solution", "SolveStatus", "SolverOptions", "Multipliers", "NLPMultipliers",
           "LimitMultipliers", "JITUnavailableWarning", "DEFAULT_SOLVER", "ipopt_succeeded",
           "ipopt_message"]

DEFAULT_SOLVER = "ipm"
"""The back-end :class:`~snaketutor.mpc.ShapeMPC` uses unless told otherwise."""

BACKENDS = Registry()
"""The back-ends by name (``name -> BackendSpec``), in the order of the book's ladder."""

BACKENDS.register_helper("ipopt-cold", ColdIpopt, "one cold ipopt solve: the first solve of a "
                         "run, and a fallback")
BACKENDS.register("ipm", IpmBackend, "interior point written for this OCP: banded Newton "
                  "systems, warm start (default)", jit_default=True, nonlinear=True,
                  options=IPM_OPTIONS, requires=frozenset({"eliminable_inputs"}),
                  cold_start="ipopt-cold", fallback="ipopt-cold")
BACKENDS.register("ipopt", IpoptBackend, "nlpsol + ipopt on SX, stage-interleaved, primal-dual "
                  "warm start", nonlinear=True, options=IPOPT_OPTIONS)
BACKENDS.register("fatrop", FatropBackend, "fatrop (structure-exploiting interior point), "
                  "stage-wise, primal-dual warm start", nonlinear=True, options=FATROP_OPTIONS)
BACKENDS.register("sqp", SQPBackend, "SQP (sqpmethod), exact Hessian, qrqp QPs, primal warm "
                  "start", nonlinear=True, cold_start="ipopt-cold")
BACKENDS.register("rti", RTIBackend, "real-time iteration: one Gauss-Newton QP per sample "
                  "(banded IPM), not converged", jit_default=True, converged=False,
                  options=RTI_OPTIONS, cold_start="ipopt-cold",
                  requires=frozenset({"eliminable_inputs", "least_squares"}))
BACKENDS.register("rti-hpipm", RTIBackend, "real-time iteration, the QP solved by HPIPM, not "
                  "converged", converged=False, preset={"qp": "hpipm"}, cold_start="ipopt-cold",
                  requires=frozenset({"least_squares"}))
BACKENDS.register("rti-qrqp", RTIBackend, "real-time iteration, the QP solved exactly by qrqp "
                  "(active set; slow, for checks), not converged", converged=False,
                  preset={"qp": "qrqp"}, cold_start="ipopt-cold",
                  requires=frozenset({"least_squares"}))
BACKENDS.register("opti", OptiBackend, "Opti + ipopt on an expanded SX graph, primal warm "
                  "start", compiles=False, preset={"expand": True, "warm_start": True})
BACKENDS.register("opti-mx", OptiBackend, "Opti + ipopt on MX, cold start every solve (the "
                  "paper-faithful baseline)", compiles=False,
                  preset={"expand": False, "warm_start": False})

SolverOptions = compose_options(BACKENDS.option_groups())
"""The back-ends' numerical options, one frozen dataclass composed from what each back-end
declares (:mod:`snaketutor.solvers.options`): ``SolverOptions(tol=1e-10)``."""
