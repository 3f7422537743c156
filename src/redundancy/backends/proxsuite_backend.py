"""ProxQP (proxsuite) dense, with a persistent workspace warm-started from its last result.

Bounds go in as inequality rows, not through ProxQP's box-constraint mode: with the box flag
proxsuite 0.8 can loop without end on some of the resolvers' problems (observed: 425 s on one
step), while the same QP with the bounds as rows solves at once. ``max_iter`` and
``max_iter_in`` cap the outer and inner iterations. Absent bounds are ``1e20`` (ProxQP's
convention for infinity).
"""

from __future__ import annotations

import numpy as np

from .problem import TOLERANCES, QPProblem, QPStatus
from .workspace import RawSolution, Workspace

__all__ = ["ProxsuiteWorkspace"]

PROXQP_INF = 1e20


OUTER_ITERATIONS = 100
INNER_ITERATIONS = 10
"""Caps on ProxQP's outer iterations (also at most ``SolveLimits.max_iter``) and on its inner
(proximal) iterations per outer one, for small problems (``n <= TOLERANCES.small``: the
resolvers'; larger ones, the MPC's, need more inner iterations and keep ``max_iter`` for both).
Proxsuite takes no wall-time limit, so the caps are what bounds a solve: with both at
``max_iter`` (1000), warm-started solves near the joint limits ran up to 10^6 inner
iterations, 1-26 s for one ``qp-dls`` step in ``benchmarks/stress_resolvers.py``; with 50
inner ones still 1-2 s. At most 1000 inner iterations stay within tens of milliseconds; a
solve that needs more returns FAILED with the safe zero velocity, like any over-budget
solve."""


class ProxsuiteWorkspace(Workspace):
    """proxsuite's dense ProxQP (module docstring)."""

    name = "proxsuite"

    def __init__(self, limits=None) -> None:  # noqa: ANN001
        super().__init__(limits)
        import proxsuite

        self._proxqp = proxsuite.proxqp
        self._qp = None
        self._solved = False

    def _reset(self) -> None:
        self._qp = None
        self._solved = False

    def _data(self, p: QPProblem):  # noqa: ANN202
        n = p.n
        eye = np.eye(n)
        C = np.vstack([eye, p.G]) if p.h.shape[0] else eye
        upper = np.minimum(np.concatenate([p.ub, p.h]), PROXQP_INF)
        lower = np.maximum(np.concatenate([p.lb, np.full(p.h.shape[0], -PROXQP_INF)]),
                           -PROXQP_INF)
        A = p.A if p.b.shape[0] else None
        b = p.b if p.b.shape[0] else None
        return A, b, np.ascontiguousarray(C), lower, upper

    def _setup(self, problem: QPProblem) -> None:
        self._qp = None
        self._solved = False

    def _update(self, problem: QPProblem) -> None:
        pass

    def _solve(self) -> RawSolution:
        p = self._problem
        assert p is not None
        A, b, C, lower, upper = self._data(p)
        if self._qp is None:
            qp = self._proxqp.dense.QP(p.n, p.b.shape[0], C.shape[0], False)
            small = p.n <= TOLERANCES.small
            qp.settings.eps_abs = TOLERANCES.solver if small else TOLERANCES.proximal
            qp.settings.eps_rel = 0.0
            qp.settings.verbose = False
            cap = int(self.limits.max_iter)
            qp.settings.max_iter = min(cap, OUTER_ITERATIONS) if small else cap
            qp.settings.max_iter_in = INNER_ITERATIONS if small else cap
            qp.init(p.H, p.f, A, b, C, lower, upper)
            self._qp = qp
        else:
            qp = self._qp
            # A previous result exists: warm start from it (proxsuite 0.8 crashes otherwise).
            qp.settings.initial_guess = self._proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.update(p.H, p.f, A, b, C, lower, upper)
        qp.solve()
        res = qp.results
        solved = res.info.status == self._proxqp.QPSolverOutput.PROXQP_SOLVED
        status = QPStatus.SOLVED if solved else (
            QPStatus.ITERATION_LIMIT
            if res.info.status == self._proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED
            else QPStatus.INFEASIBLE
        )
        n = p.n
        z = np.asarray(res.z, dtype=float)
        y = np.asarray(res.y, dtype=float) if p.b.shape[0] else np.zeros(0)
        return (np.asarray(res.x, dtype=float).copy(), status, int(res.info.iter),
                np.maximum(z[n:], 0.0), y, z[:n])
