"""Any QP solver that qpsolvers offers and that is installed (stateless: rebuilt every call).

qpsolvers builds the solver's problem on every call, so this backend does not warm-start; it
is the way to try a solver the project does not wrap itself. Absent bounds are passed as
``1e20``.
"""

from __future__ import annotations

import warnings

import numpy as np

from .problem import TOLERANCES, QPProblem, QPStatus, SolveLimits
from .workspace import RawSolution, Workspace

__all__ = ["QpsolversWorkspace", "qpsolvers_solvers"]

_BIG = 1e20


def qpsolvers_solvers() -> list[str]:
    """Names of the qpsolvers back-ends installed here (``[]`` without qpsolvers)."""
    try:
        import qpsolvers
    except ImportError:
        return []
    return sorted(qpsolvers.available_solvers)


class QpsolversWorkspace(Workspace):
    """``qpsolvers.solve_problem`` with the named solver (module docstring).

    Args:
        solver: A name from :func:`qpsolvers_solvers`.
        limits: Iteration cap (where the solver takes one) and time budget.
    """

    warm_starts = False
    prints = True  # the solvers behind qpsolvers may print from C (OSQP's polish line)

    def __init__(self, solver: str, limits: SolveLimits | None = None) -> None:
        super().__init__(limits)
        import qpsolvers

        self._qpsolvers = qpsolvers
        self.solver = solver
        self.name = f"qpsolvers:{solver}"
        tol = TOLERANCES.solver
        cap = int(self.limits.max_iter)
        self._settings: dict = {
            "osqp": {"eps_abs": TOLERANCES.admm, "eps_rel": TOLERANCES.admm, "verbose": False,
                     "max_iter": 4 * cap, "polishing": True},
            "proxqp": {"eps_abs": TOLERANCES.proximal, "eps_rel": 0.0, "max_iter": cap},
            "daqp": {"primal_tol": tol, "iter_limit": cap},
        }.get(solver, {})

    def _setup(self, problem: QPProblem) -> None:
        pass

    def _solve(self) -> RawSolution:
        p = self._problem
        assert p is not None
        qp = self._qpsolvers
        n = p.n
        H, G, A = p.H, p.G, p.A
        if self.solver in qp.sparse_solvers and self.solver not in qp.dense_solvers:
            from scipy import sparse

            H, G, A = sparse.csc_matrix(H), sparse.csc_matrix(G), sparse.csc_matrix(A)
        k, me = p.h.shape[0], p.b.shape[0]
        problem = qp.Problem(
            H, p.f, G if k else None, np.minimum(p.h, _BIG) if k else None,
            A if me else None, p.b if me else None,
            lb=np.maximum(p.lb, -_BIG), ub=np.minimum(p.ub, _BIG),
        )
        settings = dict(self._settings)
        if n <= TOLERANCES.small:  # small problems are solved to the active-set accuracy
            for key in ("eps_abs", "eps_rel"):
                if key in settings and settings[key]:
                    settings[key] = TOLERANCES.solver
        with warnings.catch_warnings():  # failures are reported through the result
            warnings.simplefilter("ignore")
            solution = qp.solve_problem(problem, self.solver, **settings)
        if not solution.found or solution.x is None:
            return np.zeros(n), QPStatus.FAILED, -1, np.zeros(k), np.zeros(me), np.zeros(n)
        z = solution.z if solution.z is not None else np.zeros(k)
        y = solution.y if solution.y is not None else np.zeros(me)
        z_box = solution.z_box if solution.z_box is not None else np.zeros(n)
        return np.asarray(solution.x, dtype=float), QPStatus.SOLVED, -1, z, y, z_box
