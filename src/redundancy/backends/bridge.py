"""One call that solves a QP from the resolvers' kernels, compiled or interpreted.

:func:`qp_solve` is the only place where a kernel meets a solver. Compiled kernels (numba)
call its compiled implementation, which is the project's exact dual active-set solver
(:func:`~.active_set.solve_dense`); the same kernels run interpreted when
the caller chose another backend, and then :func:`qp_solve` hands the problem to that
:class:`~.workspace.Workspace` (with its warm start, bounds, verification and repair). So each
algorithm that solves QPs (the task-exact two-level step, damped least squares with limits) is
written once, whatever the backend.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit, overload
from .active_set import active_constraints, solve_dense
from .exact import STATUS
from .problem import QPProblem, QPStatus
from .workspace import Workspace

__all__ = ["CODES", "qp_solve"]

CODES = {status: code for code, status in STATUS.items()}
""":class:`QPStatus` -> the integer codes kernels use (0 is solved)."""
_TIME_LIMIT = 4
CODES[QPStatus.TIME_LIMIT] = _TIME_LIMIT


@njit
def _exact(
    H: np.ndarray, f: np.ndarray, lb: np.ndarray, ub: np.ndarray, G: np.ndarray, h: np.ndarray,
    A: np.ndarray, b: np.ndarray, warm: np.ndarray, max_iter: int,
) -> tuple[np.ndarray, int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    n = f.shape[0]
    x = np.zeros(n)
    z_box = np.zeros(n)
    z = np.zeros(h.shape[0])
    y = np.zeros(b.shape[0])
    code, iterations = solve_dense(H, f, lb, ub, G, h, A, b, warm, max_iter, x, z_box, z, y)
    return x, code, iterations, z_box, z, y, active_constraints(z_box, z)


def qp_solve(
    workspace: object,
    H: np.ndarray,
    f: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    warm: np.ndarray,
    max_iter: int,
) -> tuple[np.ndarray, int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve ``min 1/2 x'Hx + f'x  s.t.  lb <= x <= ub, G x <= h, A x = b``.

    Args:
        workspace: A :class:`Workspace` to solve with, or anything else (compiled callers pass
            ``0``) for the exact solver.
        H: ``(n, n)`` Hessian (positive definite).
        f: ``(n,)`` linear cost.
        lb: ``(n,)`` lower bounds.
        ub: ``(n,)`` upper bounds.
        G: ``(k, n)`` inequality rows.
        h: ``(k,)`` their right-hand sides.
        A: ``(me, n)`` equality rows.
        b: ``(me,)`` their right-hand sides.
        warm: Inequality constraints active at the previous solve, numbered as
            :func:`~.active_set.solve_dense` numbers them (the exact solver's warm start; other
            workspaces keep their own).
        max_iter: Iteration cap of the exact solver.

    Returns:
        ``(x, code, iterations, z_box, z, y, active)``: code 0 when solved (then ``x`` is
        verified), ``z_box`` > 0 at upper and < 0 at lower bounds, ``z`` and ``y`` the row and
        equality multipliers, ``active`` the constraints active at the solution (the next warm
        start).
    """
    if not isinstance(workspace, Workspace):
        return _exact(H, f, lb, ub, G, h, A, b, warm, max_iter)
    solution = workspace.solve_problem(QPProblem(H, f, G, h, A, b, lb, ub))
    code = CODES.get(solution.status, 3)
    n = f.shape[0]
    z_box = solution.z_box if solution.z_box.shape[0] == n else np.zeros(n)
    return (solution.x, code, solution.iterations, z_box, solution.z, solution.y,
            np.zeros(0, dtype=np.int64))


@overload(qp_solve)
def _qp_solve_compiled(workspace, H, f, lb, ub, G, h, A, b, warm, max_iter):  # noqa: ANN001, ANN202
    def implementation(workspace, H, f, lb, ub, G, h, A, b, warm, max_iter):  # noqa: ANN001, ANN202
        return _exact(H, f, lb, ub, G, h, A, b, warm, max_iter)

    return implementation

