"""Self-checks for the book's exercises: your answer against the package, in words.

Each ``check_*`` function takes a student's answer (a function or a value), evaluates it at
several seeded points against the package's implementation of the same equation of the paper,
and either returns a short success message or raises :class:`ExerciseError` with a message that
says *what* is wrong ("your K has the wrong sign in row 2", "your field is not tangent to the
path at (x, y) = (0.5, 0.479)", "you used the full link length 2 l"), never a bare
``AssertionError``. Typical mistakes are recognised by comparing the answer with deliberately
wrong variants of the formula.

A chapter's solution cell calls the check on the reference solution, so the build checks both
the solution and the checker::

    from snaketutor.book.exercises import check_k_matrix
    check_k_matrix(my_K)            # -> "Correct: ..." or ExerciseError("...")

The points are drawn from ``numpy.random.default_rng(seed)`` (``seed=0`` by default), so a
message is the same at every run.

The checks live in one module per topic; import them from here:

- ``kinematics`` -- ``check_k_matrix`` and ``check_link_positions``
- ``guidance``   -- ``check_guidance_vector`` and ``check_lyapunov_rate``
- ``model``      -- ``check_rk4_step``
- ``estimation`` -- ``check_scalar_gain`` and ``check_filter_tuning``
- ``dynamics``   -- ``check_mass_matrix``
- ``obstacles``  -- ``check_segment_distance`` (beyond the paper)
- ``checking``   -- ``ExerciseError``, ``CheckPassed`` and what every check shares (tolerances,
  numbers in messages, calling the student's function)

(each ``snaketutor.book.exercises.<module>``).

References
----------
(4) ``check_link_positions``, text below (4) ``check_k_matrix``, (9) ``check_guidance_vector``,
(10b) ``check_lyapunov_rate`` and Section 4 (RK4) ``check_rk4_step`` in the paper; (5)
``check_mass_matrix`` (the links' dynamics, beyond the paper).
"""

from .checking import CheckPassed, ExerciseError
from .dynamics import check_mass_matrix
from .estimation import check_filter_tuning, check_scalar_gain
from .guidance import check_guidance_vector, check_lyapunov_rate
from .kinematics import check_k_matrix, check_link_positions
from .model import check_rk4_step
from .obstacles import check_segment_distance

__all__ = [
    "ExerciseError",
    "CheckPassed",
    "check_mass_matrix",
    "check_k_matrix",
    "check_link_positions",
    "check_guidance_vector",
    "check_lyapunov_rate",
    "check_rk4_step",
    "check_scalar_gain",
    "check_filter_tuning",
    "check_segment_distance",
]
