"""Any QP solver that qpsolvers offers and that is installed."""

from __future__ import annotations

import warnings

import numpy as np

from .base import Backend, QPResult, failed

__all__ = ["QpsolversBackend", "qpsolvers_solvers"]


def qpsolvers_solvers() -> list[str]:
    """Names of the qpsolvers back-ends installed here (``[]`` without qpsolvers)."""
    try:
        import qpsolvers
    except ImportError:
        return []
    return sorted(qpsolvers.available_solvers)


class QpsolversBackend(Backend):
    """``qpsolvers.solve_problem`` with the named solver (rebuilds the solver every call).

    Args:
        solver: A name from :func:`qpsolvers_solvers`.
    """

    def __init__(self, solver: str) -> None:
        import qpsolvers

        self._qpsolvers = qpsolvers
        self.solver = solver
        self.name = f"qpsolvers:{solver}"
        self._settings: dict = {}
        if solver == "osqp":
            self._settings = {"eps_abs": 1e-9, "eps_rel": 1e-9, "verbose": False}
        elif solver == "proxqp":
            self._settings = {"eps_abs": 1e-9, "eps_rel": 0.0}

    def solve(self, H, f, G, h, lb, ub, A=None, b=None) -> QPResult:  # noqa: D102
        n = f.shape[0]
        eq = A is not None and A.shape[0] > 0
        if (
            self.solver in self._qpsolvers.sparse_solvers
            and self.solver not in self._qpsolvers.dense_solvers
        ):
            from scipy import sparse

            H, G = sparse.csc_matrix(H), sparse.csc_matrix(G)
            if eq:
                A = sparse.csc_matrix(A)
        problem = self._qpsolvers.Problem(
            H,
            f,
            G if h.shape[0] else None,
            h if h.shape[0] else None,
            A if eq else None,
            np.asarray(b, dtype=float) if eq else None,
            lb=np.where(np.isfinite(lb), lb, -1e20),
            ub=np.where(np.isfinite(ub), ub, 1e20),
        )
        try:
            with warnings.catch_warnings():  # failures are reported through the result
                warnings.simplefilter("ignore")
                solution = self._qpsolvers.solve_problem(problem, self.solver, **self._settings)
        except Exception:  # qpsolvers re-raises the solvers' own exception types
            return failed(n)
        if not solution.found or solution.x is None or not np.all(np.isfinite(solution.x)):
            return failed(n)
        return QPResult(np.asarray(solution.x, dtype=float), True, -1)
