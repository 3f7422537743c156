"""The project's own exact dual active-set solver (:mod:`.active_set`) as a workspace.

Kept because it measurably wins on the resolvers' tiny problems (three variables, a dozen
rows): compiled, a solve takes well under a microsecond, two orders of magnitude below a call
into an external solver, and it is exact (no tolerances beyond round-off). Its warm start is
the previous solve's active set: re-solving the same problem takes no iteration.
"""

from __future__ import annotations

import numpy as np

from .active_set import (
    FAILED,
    INFEASIBLE,
    ITERATION_LIMIT,
    active_constraints,
    scratch,
    solve_dense,
)
from .problem import TOLERANCES, QPProblem, QPStatus, SolveLimits
from .workspace import RawSolution, Workspace

__all__ = ["ExactWorkspace", "STATUS"]

STATUS = {
    0: QPStatus.SOLVED,
    INFEASIBLE: QPStatus.INFEASIBLE,
    ITERATION_LIMIT: QPStatus.ITERATION_LIMIT,
    FAILED: QPStatus.FAILED,
}
"""The solver's status codes as :class:`QPStatus` members."""


def _compile_once() -> None:
    """Compile (or load from the cache) the solver before any timed solve.

    The first call of a compiled function in a process is its compilation, which no time
    budget should count.
    """
    global _COMPILED
    if not _COMPILED:
        one, empty = np.ones(1), np.zeros(0)
        work, iwork = scratch(1, 0, 0)
        solve_dense(np.eye(1), one, -one, one, np.zeros((0, 1)), empty, np.zeros((0, 1)), empty,
                    np.zeros(0, dtype=np.int64), 10, np.zeros(1), np.zeros(1), empty, empty, work,
                    iwork)
        active_constraints(np.zeros(1), empty)
        _COMPILED = True


_COMPILED = False


class ExactWorkspace(Workspace):
    """:func:`~redundancy.backends.active_set.solve_dense` behind the workspace interface.

    Args:
        limits: Iteration cap (active-set changes) and time budget. The solver is bounded by
            its cap, each change costing ``O(k n^2)``.
    """

    name = "exact"

    def __init__(self, limits: SolveLimits | None = None) -> None:
        super().__init__(limits)
        self._warm = np.zeros(0, dtype=np.int64)
        _compile_once()

    def _setup(self, problem: QPProblem) -> None:
        self._warm = np.zeros(0, dtype=np.int64)

    def _update(self, problem: QPProblem) -> None:
        pass

    def _reset(self) -> None:
        self._warm = np.zeros(0, dtype=np.int64)

    def _repair(self, problem: QPProblem, x: np.ndarray) -> tuple:
        """The exact solver is the repair of the others: it only projects onto the bounds."""
        clipped = np.minimum(np.maximum(x, problem.lb), problem.ub)
        if problem.violation(clipped) <= TOLERANCES.verify:
            return clipped, "exact: projected onto the bounds (round-off)", None
        return None, f"exact: left a limit by {problem.violation(x):.2g}", None

    def _solve(self) -> RawSolution:
        p = self._problem
        assert p is not None
        n = p.n
        x, z_box = np.zeros(n), np.zeros(n)
        z, y = np.zeros(p.h.shape[0]), np.zeros(p.b.shape[0])
        work, iwork = scratch(n, p.b.shape[0], p.h.shape[0])
        code, iterations = solve_dense(
            p.H, p.f, p.lb, p.ub, p.G, p.h, p.A, p.b, self._warm, int(self.limits.max_iter),
            x, z_box, z, y, work, iwork,
        )
        self._warm = active_constraints(z_box, z)
        return x, STATUS[int(code)], int(iterations), z, y, z_box
