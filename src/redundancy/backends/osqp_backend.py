"""OSQP (ADMM) on the dense sparsity pattern, set up once, values updated, warm-started.

Bounds are rows of the constraint matrix (OSQP has no separate bounds). The pattern stores
every entry, zeros included, so later value updates keep it; a change of dimensions sets the
solver up again. Polishing refines the ADMM answer to an active-set solution; the layer's
verification then holds it to the project's tolerance. On small problems termination is
checked every iteration, so a warm re-solve of the same problem stops after one; ADMM gets ten
times the iteration cap of the active-set solvers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .problem import TOLERANCES, QPProblem, QPStatus
from .workspace import RawSolution, Workspace

__all__ = ["OsqpWorkspace"]

_STATUS = {1: QPStatus.SOLVED, 2: QPStatus.SOLVED, 3: QPStatus.INFEASIBLE,
           4: QPStatus.INFEASIBLE, 7: QPStatus.ITERATION_LIMIT, 8: QPStatus.TIME_LIMIT}
"""OSQP's ``SolverStatus`` values (1.x): solved (also inaccurately: the layer verifies),
primal infeasible, iteration and time limits."""


class OsqpWorkspace(Workspace):
    """OSQP with persistent workspace (module docstring)."""

    name = "osqp"
    prints = True  # OSQP 1.x prints its polish outcome even with verbose=False

    def __init__(self, limits=None) -> None:  # noqa: ANN001
        super().__init__(limits)
        import osqp
        from scipy import sparse

        self._osqp = osqp
        self._sparse = sparse
        self._solver: Any = None

    def _reset(self) -> None:
        self._solver = None

    def _matrices(self, p: QPProblem):  # noqa: ANN202
        n = p.n
        full = np.vstack([np.eye(n), p.G, p.A])
        lower = np.concatenate([p.lb, np.full(p.h.shape[0], -np.inf), p.b])
        upper = np.concatenate([p.ub, p.h, p.b])
        return full, lower, upper

    def _setup(self, problem: QPProblem) -> None:
        self._solver = None

    def _update(self, problem: QPProblem) -> None:
        pass

    def _solve(self) -> RawSolution:
        p = self._problem
        assert p is not None
        sparse = self._sparse
        n = p.n
        full, lower, upper = self._matrices(p)
        m = full.shape[0]
        rows_p = np.concatenate([np.arange(j + 1) for j in range(n)])
        cols_p = np.concatenate([np.full(j + 1, j) for j in range(n)])
        small = n <= TOLERANCES.small
        eps = TOLERANCES.solver if small else TOLERANCES.admm
        if self._solver is None:
            p_ptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])
            P = sparse.csc_matrix((p.H[rows_p, cols_p], rows_p, p_ptr), shape=(n, n))
            A = sparse.csc_matrix(
                (full.T.ravel(), np.tile(np.arange(m), n), np.arange(n + 1) * m), shape=(m, n)
            )
            solver = self._osqp.OSQP()
            solver.setup(
                P, p.f, A, lower, upper, eps_abs=eps, eps_rel=eps,
                polishing=True, verbose=False, warm_starting=True,
                check_termination=1 if small else 25,
                max_iter=10 * int(self.limits.max_iter),
                time_limit=float(self.limits.time_budget),
            )
            self._solver = solver
        else:
            self._solver.update(Px=p.H[rows_p, cols_p], Ax=full.T.ravel(), q=p.f, l=lower,
                                u=upper)
        res = self._solver.solve(raise_error=False)
        code = int(res.info.status_val)
        status = _STATUS.get(code, QPStatus.FAILED)
        x = np.asarray(res.x, dtype=float) if res.x is not None else np.zeros(n)
        lam = np.asarray(res.y, dtype=float) if res.y is not None else np.zeros(m)
        k = p.h.shape[0]
        return (x.copy(), status, int(res.info.iter), np.maximum(lam[n : n + k], 0.0),
                lam[n + k :], lam[:n])
