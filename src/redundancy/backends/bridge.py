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
from .active_set import active_into, scratch_size, solve_dense
from .exact import STATUS
from .problem import QPProblem, QPStatus
from .workspace import Workspace

__all__ = ["CODES", "qp_scratch_size", "qp_solve"]

CODES = {status: code for code, status in STATUS.items()}
""":class:`QPStatus` -> the integer codes kernels use (0 is solved)."""
_TIME_LIMIT = 4
CODES[QPStatus.TIME_LIMIT] = _TIME_LIMIT


@njit(inline="always")
def _exact(
    H: np.ndarray, f: np.ndarray, lb: np.ndarray, ub: np.ndarray, G: np.ndarray, h: np.ndarray,
    A: np.ndarray, b: np.ndarray, warm: np.ndarray, max_iter: int, x: np.ndarray,
    z_box: np.ndarray, z: np.ndarray, work: np.ndarray, iwork: np.ndarray,
) -> tuple[int, int, np.ndarray]:
    n, k, me = f.shape[0], h.shape[0], b.shape[0]
    active = iwork[: n + k]
    code, iterations = solve_dense(H, f, lb, ub, G, h, A, b, warm, max_iter, x, z_box, z,
                                   work[:me], work[me:], iwork[n + k :])
    return code, iterations, active[: active_into(z_box, z, active)]


@njit
def qp_scratch_size(n: int, me: int, k: int) -> tuple[int, int]:
    """Floats and integers of scratch one :func:`qp_solve` needs (its only memory)."""
    floats, ints = scratch_size(n, me, k)
    return floats + me, ints + n + k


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
    x: np.ndarray,
    z_box: np.ndarray,
    z: np.ndarray,
    work: np.ndarray,
    iwork: np.ndarray,
) -> tuple[int, int, np.ndarray]:
    """Solve ``min 1/2 x'Hx + f'x  s.t.  lb <= x <= ub, G x <= h, A x = b``, into ``x``.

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
            workspaces keep their own). It may be a view of ``iwork``'s first ``n + k``
            entries: it is read before the answer is written.
        max_iter: Iteration cap of the exact solver.
        x: ``(n,)`` output: the solution (verified when solved).
        z_box: ``(n,)`` output: bound multipliers, > 0 at upper and < 0 at lower bounds.
        z: ``(k,)`` output: row multipliers.
        work: Float scratch of at least :func:`qp_scratch_size` floats.
        iwork: Integer scratch of at least :func:`qp_scratch_size` integers.

    Returns:
        ``(code, iterations, active)``: code 0 when solved, and the constraints active at the
        solution (the next warm start), a view of ``iwork``.
    """
    if not isinstance(workspace, Workspace):
        return _exact(H, f, lb, ub, G, h, A, b, warm, max_iter, x, z_box, z, work, iwork)
    solution = workspace.solve_problem(QPProblem(H, f, G, h, A, b, lb, ub))
    n = f.shape[0]
    x[:] = solution.x
    z_box[:] = solution.z_box if solution.z_box.shape[0] == n else 0.0
    z[:] = solution.z if solution.z.shape[0] == z.shape[0] else 0.0
    return CODES.get(solution.status, 3), solution.iterations, iwork[:0]


@overload(qp_solve, inline="always")
def _qp_solve_compiled(  # noqa: ANN202
    workspace, H, f, lb, ub, G, h, A, b, warm, max_iter, x, z_box, z, work, iwork  # noqa: ANN001
):
    def implementation(  # noqa: ANN202
        workspace, H, f, lb, ub, G, h, A, b, warm, max_iter, x, z_box, z, work, iwork  # noqa: ANN001
    ):
        return _exact(H, f, lb, ub, G, h, A, b, warm, max_iter, x, z_box, z, work, iwork)

    return implementation
